"""Static aerodynamic coefficients of a deck section and their slopes against the angle of attack (thesis eqs.
1.19-1.22), all referred to the deck width B inside the code.

Forces per unit length: drag ``F_y = q B CD``, lift ``F_z = q B CL``, moment ``M = q B^2 CM`` with
``q = rho U^2 / 2``. Coefficients measured on another reference length ``L`` (drag is often referred to the depth D)
are converted at construction: a force coefficient times ``L / B``, a moment coefficient times ``(L / B)^2``.
Slopes ``KD = dCD/dalpha``, ``KL``, ``KM`` are per radian.
"""

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from buffet.aero.interpolation import check_axis, describe_outside, interpolate_held, warn_held

COEFFICIENTS = ("CD", "CL", "CM")
SLOPES = ("KD", "KL", "KM")
#: The mean angle the aerodynamic forces of the dynamic problem are linearised about: the static equilibrium under
#: the mean wind (the local rotation theta_0 at every wind node), or the undeformed deck with the coefficients as
#: given (what the IABSE TG3.1 steps specify).
LINEARISATIONS = ("static_equilibrium", "undeformed")


@dataclass(frozen=True)
class StaticValues:
    """Static coefficients and slopes at given angles of attack, referred to B (floats, or arrays like alpha)."""

    CD: np.ndarray
    CL: np.ndarray
    CM: np.ndarray
    KD: np.ndarray
    KL: np.ndarray
    KM: np.ndarray


def _positive_length(value, name):
    if np.ndim(value) != 0 or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite length > 0 [m], got {value!r}")
    return float(value)


def _read_only(array):
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class StaticCoefficients:
    """Static coefficients referred to B: a linear model about alpha = 0, or tables against alpha.

    Prefer the constructors :meth:`linear`, :meth:`table` and :meth:`from_benchmark`, which state the reference
    length of each coefficient; the fields themselves are referred to ``B``.

    Parameters
    ----------
    B : float
        [m] Deck width, the reference length of every field.
    alpha : ndarray or None
        [rad] Strictly increasing angles of a table, shape ``(n_a,)``; None for the linear model
        ``C(alpha) = C + K alpha`` (thesis eqs. 1.20-1.22) with constant slopes.
    CD, CL, CM, KD, KL, KM : ndarray
        [-] and [1/rad]: shape ``(n_a,)`` for a table, scalars for the linear model.
    """

    B: float
    alpha: np.ndarray | None
    CD: np.ndarray
    CL: np.ndarray
    CM: np.ndarray
    KD: np.ndarray
    KL: np.ndarray
    KM: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "B", _positive_length(self.B, "StaticCoefficients.B"))
        alpha = None if self.alpha is None else _read_only(check_axis(self.alpha, "StaticCoefficients.alpha"))
        expected = () if alpha is None else alpha.shape
        for name in COEFFICIENTS + SLOPES:
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != expected:
                raise ValueError(
                    f"StaticCoefficients.{name} has shape {value.shape}, expected {expected} "
                    f"({'a scalar for the linear model' if alpha is None else 'one value per alpha'})"
                )
            if not np.all(np.isfinite(value)):
                raise ValueError(f"StaticCoefficients.{name} must be finite, got {value.tolist()}")
            object.__setattr__(self, name, _read_only(value))
        object.__setattr__(self, "alpha", alpha)

    @classmethod
    def linear(cls, *, B, CD, CL, CM, KD, KL, KM, drag_reference, lift_reference, moment_reference):
        """Coefficients and slopes at alpha = 0, each referred to the stated length, for ``C + K alpha``.

        Parameters
        ----------
        B : float
            [m] Deck width (the internal reference length).
        CD, KD : float
            [-], [1/rad] Drag coefficient and slope, referred to ``drag_reference``.
        CL, KL : float
            [-], [1/rad] Lift coefficient and slope, referred to ``lift_reference``.
        CM, KM : float
            [-], [1/rad] Moment coefficient and slope, referred to ``moment_reference`` (moment to its square).
        drag_reference, lift_reference, moment_reference : float
            [m] Reference lengths (the IABSE benchmark: D for drag, B for lift and moment).
        """
        B = _positive_length(B, "B")
        drag = _positive_length(drag_reference, "drag_reference") / B
        lift = _positive_length(lift_reference, "lift_reference") / B
        moment = (_positive_length(moment_reference, "moment_reference") / B) ** 2
        return cls(B, None, CD * drag, CL * lift, CM * moment, KD * drag, KL * lift, KM * moment)

    @classmethod
    def table(cls, *, B, alpha, CD, CL, CM, drag_reference, lift_reference, moment_reference, slopes=None):
        """Tables against the angle of attack ``alpha`` [rad], each referred to the stated length.

        The slopes are taken from the tables: ``numpy.gradient`` (second-order central differences inside,
        one-sided at the ends) unless ``slopes = {"KD": ..., "KL": ..., "KM": ...}`` gives them, referred to the
        same lengths as their coefficients. Between points values and slopes are linear in alpha; beyond the
        table both are held at the end values with an ExtrapolationWarning.
        """
        B = _positive_length(B, "B")
        alpha = check_axis(alpha, "alpha")
        scale = {
            "D": _positive_length(drag_reference, "drag_reference") / B,
            "L": _positive_length(lift_reference, "lift_reference") / B,
            "M": (_positive_length(moment_reference, "moment_reference") / B) ** 2,
        }
        coefficients = {"CD": CD, "CL": CL, "CM": CM}
        for name, value in coefficients.items():
            if np.shape(value) != alpha.shape:
                raise ValueError(f"{name} has shape {np.shape(value)}, expected {alpha.shape} (one value per alpha)")
        if slopes is None:
            slopes = {
                f"K{name[1]}": np.gradient(np.asarray(value, float), alpha) for name, value in coefficients.items()
            }
        elif set(slopes) != set(SLOPES):
            raise ValueError(f"slopes must have exactly the keys {SLOPES}, got {sorted(slopes)}")
        return cls(
            B,
            alpha,
            *(np.asarray(coefficients[name], float) * scale[name[1]] for name in COEFFICIENTS),
            *(np.asarray(slopes[name], float) * scale[name[1]] for name in SLOPES),
        )

    @classmethod
    def from_benchmark(cls, static_coefficients: Mapping, *, B, D):
        """From the ``aerodynamics.static_coefficients`` object of an IABSE TG3.1 benchmark JSON file.

        Keys ``CD, dCD_dalpha`` (referred to D), ``CL, dCL_dalpha, CM, dCM_dalpha`` (to B); the text keys
        ``reference_lengths`` and ``sign_note`` are allowed; anything else is an error.
        """
        numbers = {"CD": "CD", "dCD_dalpha": "KD", "CL": "CL", "dCL_dalpha": "KL", "CM": "CM", "dCM_dalpha": "KM"}
        unknown = sorted(set(static_coefficients) - set(numbers) - {"reference_lengths", "sign_note"})
        missing = sorted(set(numbers) - set(static_coefficients))
        if unknown:
            raise ValueError(f"static_coefficients: unknown keys {unknown}; expected {sorted(numbers)}")
        if missing:
            raise ValueError(f"static_coefficients: missing keys {missing}")
        given = {ours: float(static_coefficients[key]) for key, ours in numbers.items()}
        return cls.linear(B=B, drag_reference=D, lift_reference=B, moment_reference=B, **given)

    def at(self, alpha) -> StaticValues:
        """Coefficients and slopes referred to B at the angle(s) of attack ``alpha`` [rad].

        Returns floats for a scalar ``alpha``, arrays of ``alpha``'s shape otherwise.
        """
        alpha_array = np.asarray(alpha, dtype=float)
        if not np.all(np.isfinite(alpha_array)):
            raise ValueError(f"alpha must be finite [rad], got {alpha!r}")
        if self.alpha is None:
            values = {name: getattr(self, name) + getattr(self, "K" + name[1]) * alpha_array for name in COEFFICIENTS}
            values.update({name: getattr(self, name) + 0.0 * alpha_array for name in SLOPES})
        else:
            flat = alpha_array.reshape(-1)
            stacked = np.stack([getattr(self, name) for name in COEFFICIENTS + SLOPES], axis=1)
            interpolated, outside = interpolate_held(self.alpha, stacked, flat)
            if np.any(outside):
                warn_held("static coefficients", [describe_outside(flat, outside, self.alpha, "alpha")])
            values = {
                name: interpolated[:, i].reshape(alpha_array.shape) for i, name in enumerate(COEFFICIENTS + SLOPES)
            }
        if alpha_array.ndim == 0:
            values = {name: float(value) for name, value in values.items()}
        return StaticValues(**values)
