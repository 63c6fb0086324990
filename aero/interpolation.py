"""Linear interpolation in tables with the end values held beyond them, and the warning that says so.

Every table in ``aero`` (flutter derivatives against V* and the mean angle, static coefficients against the angle
of attack, admittance against f*) is read through :func:`interpolate_held`, so the rule "linear inside, end values
held outside, with an :class:`ExtrapolationWarning`" is written once.
"""

import warnings

import numpy as np


class ExtrapolationWarning(UserWarning):
    """A table was asked for a value beyond its axis; its end value was held."""


def check_axis(axis, name):
    """Return ``axis`` as a float array after checking it is 1-D, finite, strictly increasing, >= 2 points.

    ``name`` names the table and axis in the error, e.g. ``"h1: reduced_velocity"``.
    """
    axis = np.asarray(axis, dtype=float)
    if axis.ndim != 1 or axis.size < 2:
        raise ValueError(f"{name} must be a 1-D array of at least 2 points, got shape {axis.shape}")
    if not np.all(np.isfinite(axis)):
        raise ValueError(f"{name} must be finite, got {axis.tolist()}")
    steps = np.diff(axis)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ValueError(
            f"{name} must be strictly increasing, got {float(axis[i])!r} followed by {float(axis[i + 1])!r} "
            f"(positions {i}, {i + 1})"
        )
    return axis


def interpolate_held(axis, table, x):
    """Linear interpolation along the first axis of ``table`` with the end values held beyond ``axis``.

    Parameters
    ----------
    axis : ndarray
        Strictly increasing abscissae, shape ``(n,)`` (checked by :func:`check_axis`).
    table : ndarray
        Values at the abscissae, shape ``(n, ...)``, real or complex.
    x : ndarray
        Where to interpolate, shape ``(m,)``.

    Returns
    -------
    values : ndarray
        Shape ``(m, ...)``.
    outside : ndarray of bool
        Shape ``(m,)``: True where ``x`` lay beyond the axis and an end value was held.
    """
    x = np.asarray(x, dtype=float)
    outside = (x < axis[0]) | (x > axis[-1])
    held = np.clip(x, axis[0], axis[-1])
    upper = np.clip(np.searchsorted(axis, held, side="right"), 1, axis.size - 1)
    lower = upper - 1
    weight = (held - axis[lower]) / (axis[upper] - axis[lower])
    weight = weight.reshape(weight.shape + (1,) * (np.ndim(table) - 1))
    values = (1.0 - weight) * table[lower] + weight * table[upper]
    return values, outside


def describe_outside(x, outside, axis, axis_name):
    """Text naming the requested values that fell beyond ``axis``, e.g. ``"V* = 0.5 (2 values in [0.5, 1.2])"``."""
    asked = np.asarray(x, dtype=float)[outside]
    if asked.size == 1:
        return f"{axis_name} = {asked[0]:.6g} outside the table [{axis[0]:.6g}, {axis[-1]:.6g}]"
    return (
        f"{axis_name} in [{asked.min():.6g}, {asked.max():.6g}] ({asked.size} values) outside the table "
        f"[{axis[0]:.6g}, {axis[-1]:.6g}]"
    )


def warn_held(what, descriptions):
    """Issue one :class:`ExtrapolationWarning` for a call: ``what`` names the table, ``descriptions`` the faults."""
    if descriptions:
        warnings.warn(
            f"{what}: end values held beyond the table: " + "; ".join(descriptions),
            ExtrapolationWarning,
            stacklevel=3,
        )
