"""Turbulence intensity and integral length scales (thesis section 2.2.2; Eurocode 1, EN 1991-1-4 section 4.4 and
annex B.1).

Length-scale directions here are relative to the mean wind (the thesis's ``x`` is along the wind), not the bridge
axes: ``"longitudinal"`` along the wind, ``"lateral"`` horizontal across it, ``"vertical"`` up.
"""

import numpy as np

from buffet.wind import _checks
from buffet.wind.components import COMPONENTS

INTENSITY_RATIOS = {"u": 1.0, "v": 0.75, "w": 0.50}
"""``I_c / I_u`` per component (thesis eqs. 2.5-2.7): ``I_v ~ 0.75 I_u``, ``I_w ~ 0.50 I_u``."""

LENGTH_SCALE_RATIOS = {
    ("longitudinal", "u"): 1.0,
    ("longitudinal", "v"): 0.25,
    ("longitudinal", "w"): 0.10,
    ("lateral", "u"): 0.30,
    ("vertical", "u"): 0.20,
}
"""``L^direction_component / L^x_u`` (thesis eq. 2.12): ``xLv ~ 0.25 xLu``, ``xLw ~ 0.1 xLu``, ``yLu ~ 0.3 xLu``,
``zLu ~ 0.2 xLu``. The other four of the nine scales of eq. 2.10 have no ratio in the thesis."""

EUROCODE_MAX_HEIGHT = 200.0
"""z_max of EN 1991-1-4 section 4.3.2 [m]: the profiles are not defined above it."""

EUROCODE_REFERENCE_HEIGHT = 200.0
"""z_t of EN 1991-1-4 annex B.1 [m]."""

EUROCODE_REFERENCE_LENGTH = 300.0
"""L_t of EN 1991-1-4 annex B.1 [m]."""


def _eurocode_height(z, z_min):
    z = _checks.positive("z", z)
    z_min = _checks.positive("z_min", z_min)
    if np.any(z > EUROCODE_MAX_HEIGHT):
        raise ValueError(
            f"z must be <= z_max = {EUROCODE_MAX_HEIGHT} m (EN 1991-1-4 4.3.2); got max z {float(z.max())!r} m")
    return np.maximum(z, z_min)


def eurocode_intensity_u(z, roughness_length, z_min, turbulence_factor=1.0, orography_factor=1.0):
    """Along-wind turbulence intensity of Eurocode 1 (thesis eq. 2.8; EN 1991-1-4 eq. 4.7).

    ``I_u(z) = k_I / (c_o(z) ln(z / z0))`` for ``z_min <= z <= z_max``, and ``I_u(z_min)`` below ``z_min``.

    Parameters
    ----------
    z : array_like
        Height above ground [m], 0 < z <= 200 (ValueError above z_max).
    roughness_length : float
        z0 [m], > 0, below z_min.
    z_min : float
        Minimum height of the terrain category [m] (EN 1991-1-4 table 4.1).
    turbulence_factor : float
        k_I [-]; 1.0 is the recommended value of EN 1991-1-4.
    orography_factor : array_like
        c_o(z) [-]; 1.0 for flat terrain.

    Returns
    -------
    numpy.ndarray
        I_u [-].
    """
    height = _eurocode_height(z, z_min)
    z0 = _checks.positive("roughness_length", roughness_length)
    if np.any(z0 >= _checks.positive("z_min", z_min)):
        raise ValueError(f"roughness_length must be below z_min {float(z_min)!r} m; got {float(z0)!r} m")
    k_i = _checks.positive("turbulence_factor", turbulence_factor)
    c_o = _checks.positive("orography_factor", orography_factor)
    return k_i / (c_o * np.log(height / z0))


def intensity(component, intensity_u):
    """Turbulence intensity of a component from ``I_u`` with the ratios of thesis eqs. 2.6-2.7.

    Parameters
    ----------
    component : str
        One of :data:`wind.components.COMPONENTS`.
    intensity_u : array_like
        I_u [-], >= 0.

    Returns
    -------
    numpy.ndarray
        I_component [-]; sigma = I * U [m/s].
    """
    if component not in COMPONENTS:
        raise ValueError(f"unknown turbulence component {component!r}; expected one of {COMPONENTS}")
    return INTENSITY_RATIOS[component] * _checks.nonnegative("intensity_u", intensity_u)


def eurocode_length_scale_u(z, roughness_length, z_min):
    """Along-wind integral length scale of u of Eurocode 1 (thesis eq. 2.11; EN 1991-1-4 eq. B.1).

    ``xL_u(z) = L_t (z / z_t)^alpha`` with ``L_t = 300 m``, ``z_t = 200 m``, ``alpha = 0.67 + 0.05 ln(z0)``
    (z0 in m), for ``z_min <= z <= z_max``; ``xL_u(z_min)`` below ``z_min``.

    Parameters
    ----------
    z : array_like
        Height above ground [m], 0 < z <= 200 (ValueError above).
    roughness_length : float
        z0 [m], > 0.
    z_min : float
        Minimum height of the terrain category [m].

    Returns
    -------
    numpy.ndarray
        xL_u [m].
    """
    height = _eurocode_height(z, z_min)
    z0 = _checks.positive("roughness_length", roughness_length)
    alpha = 0.67 + 0.05 * np.log(z0)
    return EUROCODE_REFERENCE_LENGTH * (height / EUROCODE_REFERENCE_HEIGHT) ** alpha


def length_scale(direction, component, longitudinal_length_scale_u):
    """Integral length scale ``L^direction_component`` from ``xL_u`` with the ratios of thesis eq. 2.12.

    Parameters
    ----------
    direction : str
        ``"longitudinal"``, ``"lateral"`` or ``"vertical"`` (relative to the mean wind).
    component : str
        ``"u"``, ``"v"`` or ``"w"``; the pairs with a ratio are the keys of :data:`LENGTH_SCALE_RATIOS`.
    longitudinal_length_scale_u : array_like
        xL_u [m], > 0.

    Returns
    -------
    numpy.ndarray
        The length scale [m].
    """
    key = (direction, component)
    if key not in LENGTH_SCALE_RATIOS:
        raise ValueError(f"no length-scale ratio for (direction, component) = {key!r}; "
                         f"expected one of {tuple(LENGTH_SCALE_RATIOS)}")
    return LENGTH_SCALE_RATIOS[key] * _checks.positive("longitudinal_length_scale_u", longitudinal_length_scale_u)
