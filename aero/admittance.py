"""Aerodynamic admittance: the frequency-dependent multiplier of the quasi-steady buffeting coefficients
(thesis eqs. 1.53-1.60).

An :class:`Admittance` gives ``values(reduced_frequency) -> complex (n_f, 3, 2)``: for force row (y, z, theta) and
turbulence column (u, w), the factor ``chi / chi_qs`` by which the quasi-steady buffeting coefficient
(``aero.quasi_steady.quasi_steady_buffeting_coefficients``) is multiplied, so the complex admittance of eq. 1.53 is
``chi* = values * chi_qs``. It multiplies the force AMPLITUDE: its squared modulus multiplies the force PSD.
The argument is the reduced frequency ``f* = f B / U``; Sears' function is a function of ``k = pi f*``.
"""

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from buffet.structure._lazy import lazy_module
from buffet.aero.interpolation import check_axis, describe_outside, interpolate_held, warn_held
from buffet.aero.reduced import check_reduced_frequency
from buffet.aero.theodorsen import theodorsen_function

special = lazy_module("scipy.special")

# Below this 7 f* the closed form of Davenport's function loses digits to cancellation; the series is used.
_DAVENPORT_SERIES_LIMIT = 1e-2


@runtime_checkable
class Admittance(Protocol):
    """Admittance multipliers of the quasi-steady buffeting coefficients (rows y, z, theta; columns u, w)."""

    def values(self, reduced_frequency) -> np.ndarray:
        """[-] Complex multipliers at ``f* = f B / U`` [-], shape ``(n_f, 3, 2)``."""
        ...


def davenport_admittance(reduced_frequency):
    """Davenport's admittance ``A(f*) = 2 (7 f* - 1 + exp(-7 f*)) / (7 f*)^2`` (thesis eq. 1.59).

    Parameters
    ----------
    reduced_frequency : array_like
        [-] ``f* = f B / U >= 0``.

    Returns
    -------
    ndarray
        [-] Real, ``A(0) = 1``, decreasing, ``~ 2 / (7 f*)`` for large f*. Below ``7 f* = 1e-2`` the Taylor series
        ``1 - x/3 + x^2/12 - x^3/60 + x^4/360 - x^5/2520`` (``x = 7 f*``) replaces the closed form, whose
        numerator cancels there.
    """
    x = 7.0 * np.asarray(reduced_frequency, dtype=float)
    small = x < _DAVENPORT_SERIES_LIMIT
    safe = np.where(small, 1.0, x)
    closed = 2.0 * (safe + np.expm1(-safe)) / safe**2
    series = 1.0 + x * (-1 / 3 + x * (1 / 12 + x * (-1 / 60 + x * (1 / 360 - x / 2520))))
    return np.where(small, series, closed)


def sears_function(k):
    """Sears' function ``S(k) = [J0(k) - i J1(k)] C(k) + i J1(k)`` (Sears 1941), for motion ``exp(i omega t)``.

    The lift on a thin aerofoil in a sinusoidal vertical gust, referred to the gust at mid-chord, relative to the
    quasi-steady lift. ``k = omega b / U = pi f*`` [-], ``b = B/2``; ``S(0) = 1``.
    """
    k = np.asarray(k, dtype=float)
    return (special.j0(k) - 1j * special.j1(k)) * theodorsen_function(k) + 1j * special.j1(k)


def liepmann_sears_squared(k):
    """Liepmann's approximation of the squared modulus of Sears' function, ``|S(k)|^2 ~ 1 / (1 + 2 pi k)`` [-]."""
    return 1.0 / (1.0 + 2.0 * np.pi * np.asarray(k, dtype=float))


def _uniform(multiplier):
    """Broadcast one multiplier per frequency to every (force, turbulence) pair: shape (n_f, 3, 2)."""
    return np.broadcast_to(np.asarray(multiplier, dtype=complex)[:, None, None], (multiplier.size, 3, 2)).copy()


@dataclass(frozen=True)
class UnitAdmittance:
    """The quasi-steady limit: every multiplier is 1."""

    def values(self, reduced_frequency) -> np.ndarray:
        return _uniform(np.ones_like(check_reduced_frequency(reduced_frequency)))


@dataclass(frozen=True)
class DavenportAdmittance:
    """Davenport's function (thesis eq. 1.59) for every force and turbulence component (eqs. 1.57-1.58)."""

    def values(self, reduced_frequency) -> np.ndarray:
        return _uniform(davenport_admittance(check_reduced_frequency(reduced_frequency)))


@dataclass(frozen=True)
class SearsAdmittance:
    """Sears' complex function of ``k = pi f*`` for every force and turbulence component."""

    def values(self, reduced_frequency) -> np.ndarray:
        return _uniform(sears_function(np.pi * check_reduced_frequency(reduced_frequency)))


@dataclass(frozen=True)
class LiepmannAdmittance:
    """Liepmann's real approximation of Sears' modulus, ``sqrt(1 / (1 + 2 pi k))``, ``k = pi f*``, for every pair."""

    def values(self, reduced_frequency) -> np.ndarray:
        return _uniform(np.sqrt(liepmann_sears_squared(np.pi * check_reduced_frequency(reduced_frequency))))


@dataclass(frozen=True)
class TabulatedAdmittance:
    """Measured complex multipliers against the reduced frequency, per force and turbulence component.

    Linear in f* (real and imaginary parts); beyond the table the end values are held with an
    ExtrapolationWarning naming the f* asked.

    Parameters
    ----------
    reduced_frequency : array_like
        [-] Strictly increasing ``f*`` axis, shape ``(n,)``.
    multiplier : array_like
        [-] Complex ``chi / chi_qs``, shape ``(n, 3, 2)`` (rows y, z, theta; columns u, w).
    """

    reduced_frequency: np.ndarray
    multiplier: np.ndarray

    def __post_init__(self):
        axis = check_axis(self.reduced_frequency, "TabulatedAdmittance.reduced_frequency")
        if axis[0] < 0:
            raise ValueError(f"TabulatedAdmittance.reduced_frequency must be >= 0, got {float(axis[0])!r}")
        table = np.array(self.multiplier, dtype=complex)
        if table.shape != (axis.size, 3, 2):
            raise ValueError(
                f"TabulatedAdmittance.multiplier has shape {table.shape}, expected {(axis.size, 3, 2)} "
                "(n_f*, forces y z theta, turbulence u w)"
            )
        if not np.all(np.isfinite(table)):
            raise ValueError("TabulatedAdmittance.multiplier must be finite")
        axis.setflags(write=False)
        table.setflags(write=False)
        object.__setattr__(self, "reduced_frequency", axis)
        object.__setattr__(self, "multiplier", table)

    def values(self, reduced_frequency) -> np.ndarray:
        f_star = check_reduced_frequency(reduced_frequency)
        result, outside = interpolate_held(self.reduced_frequency, self.multiplier, f_star)
        if np.any(outside):
            warn_held("admittance", [describe_outside(f_star, outside, self.reduced_frequency, "f*")])
        return result
