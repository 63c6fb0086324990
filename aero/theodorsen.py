"""Theodorsen's circulation function and the flat-plate flutter derivatives (thesis eqs. 1.45-1.52).

Theodorsen, T. (1935), "General theory of aerodynamic instability and the mechanism of flutter", NACA Report 496.
"""

from dataclasses import dataclass

import numpy as np

from buffet.structure._lazy import lazy_module
from buffet.aero.derivatives import check_alpha
from buffet.aero.notation import POLIMI_NAMES
from buffet.aero.reduced import check_reduced_velocity

special = lazy_module("scipy.special")


def theodorsen_function(k):
    """Theodorsen's circulation function ``C(k) = F(k) + i G(k)`` (thesis eqs. 1.47-1.48).

    ``C(k) = H1^(2)(k) / (H1^(2)(k) + i H0^(2)(k))`` with Hankel functions of the second kind, for motion
    ``exp(i omega t)``; equal to the thesis's Bessel form ``F = [J1 (J1 + Y0) + Y1 (Y1 - J0)] / den``,
    ``G = -(J1 J0 + Y1 Y0) / den``, ``den = (J1 + Y0)^2 + (Y1 - J0)^2``.

    Parameters
    ----------
    k : array_like
        [-] Reduced frequency ``k = omega b / U`` with the half-chord ``b = B / 2`` (``k = pi / V*``), ``k >= 0``.

    Returns
    -------
    ndarray of complex
        [-] ``C(k)``; ``C(0) = 1`` (the steady limit), ``C -> 1/2`` as ``k -> inf``.
    """
    k = np.asarray(k, dtype=float)
    bad = ~(np.isfinite(k) & (k >= 0))
    if np.any(bad):
        raise ValueError(f"Theodorsen's k must be finite and >= 0, got {float(k[bad].ravel()[0])!r}")
    positive = np.where(k > 0, k, 1.0)
    h1, h0 = special.hankel2(1, positive), special.hankel2(0, positive)
    return np.where(k > 0, h1 / (h1 + 1j * h0), 1.0 + 0j)


@dataclass(frozen=True)
class TheodorsenFlatPlate:
    """Flutter derivatives of a thin flat plate in potential flow (Theodorsen 1935), PoliMi notation.

    With ``F + iG = C(k)``, ``k = pi / V*``, ``K = 2 pi / V*`` (``G/K = V* G / (2 pi)``)::

        h1 = 2 pi F             h2 = -2 pi (1/4 + F/4 + G/K)   h3 = 2 pi (F - G K/4)              h4 = 1 + 4 G/K
        a1 = (pi/2) F           a2 = (pi/2) (1/4 - F/4 - G/K)  a3 = (pi/2) (F - G K/4) + pi K^2/64  a4 = G/K

    and h5 = h6 = a5 = a6 = p1..p6 = 0. The mean angle ``alpha`` does not enter (linear thin-aerofoil theory).

    Parameters
    ----------
    moment_apparent_inertia : bool
        Keep the apparent-inertia term ``pi K^2 / 64`` of a3 (default). The thesis's eq. 1.52 and the IABSE TG3.1
        benchmark leave it out: its published step-1.1a impedance is reproduced only with False (the lift's
        apparent mass, the 1 in h4, is kept there). The term is an added torsional inertia ``pi rho B^4 / 128``
        per unit length, about 1 % of the Great Belt section's.

    Derivation (z up, lift up, theta nose-up, pitch about mid-chord, ``b = B/2``). Theodorsen's forces
    (thesis eqs. 1.45-1.46) are ``L = pi rho b^2 (-z'' + U theta') + 2 pi rho U b C (-z' + U theta + b theta'/2)``
    and ``M = -pi rho b^3 U theta'/2 - pi rho b^4 theta''/8 + (b/2) L_c``, ``L_c`` the circulatory (C) part of L.
    For harmonic motion ``x = x0 exp(i omega t)``: ``x'' = -omega^2 x`` and ``i x = x'/omega``, so
    ``C z' = F z' - G omega z`` and ``C theta = F theta + G theta'/omega``. Dividing L by ``q B = rho U^2 B / 2``
    and matching eq. 1.37 term by term: ``z'`` gives h1 = 2 pi F; ``z`` gives ``2 pi (K^2/4 + G K)/B = h4 (pi/2)
    K^2 / B``; ``theta`` gives h3 = 2 pi (F - G K/4); ``theta'`` gives ``-h2 B/U = 2 pi (B/(4U) + G/omega +
    F B/(4U))``. Dividing M by ``q B^2`` and matching eq. 1.38 gives the a*; the apparent inertia
    ``-pi rho b^4 theta''/8 = pi rho B^4 omega^2 theta / 128`` contributes ``pi K^2 / 64`` to a3 (the garbled
    eq. 1.52 drops it).
    """

    moment_apparent_inertia: bool = True

    def __post_init__(self):
        if not isinstance(self.moment_apparent_inertia, bool):
            raise TypeError(
                f"TheodorsenFlatPlate.moment_apparent_inertia must be a bool, got {self.moment_apparent_inertia!r}"
            )

    def values(self, reduced_velocity, alpha: float = 0.0) -> np.ndarray:
        """[-] Derivatives at ``reduced_velocity`` [-], shape ``(n_v, 18)`` in ``POLIMI_NAMES`` order."""
        v_star = check_reduced_velocity(reduced_velocity)
        check_alpha(alpha)
        c = theodorsen_function(np.pi / v_star)
        F, G = c.real, c.imag
        K = 2.0 * np.pi / v_star
        g_over_k = G / K
        derivatives = dict.fromkeys(POLIMI_NAMES, np.zeros_like(v_star))
        derivatives.update(
            h1=2.0 * np.pi * F,
            h2=-2.0 * np.pi * (0.25 + F / 4.0 + g_over_k),
            h3=2.0 * np.pi * (F - G * K / 4.0),
            h4=1.0 + 4.0 * g_over_k,
            a1=np.pi / 2.0 * F,
            a2=np.pi / 2.0 * (0.25 - F / 4.0 - g_over_k),
            a3=np.pi / 2.0 * (F - G * K / 4.0) + (np.pi * K**2 / 64.0 if self.moment_apparent_inertia else 0.0),
            a4=g_over_k,
        )
        return np.stack([derivatives[name] for name in POLIMI_NAMES], axis=1)
