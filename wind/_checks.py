"""Input checks shared by the wind modules: each error names the field, the value and what was expected."""

from collections.abc import Mapping

import numpy as np


def float_array(name, value, ndim=None, shape=None):
    """``value`` as a finite float64 array, optionally of a given number of dimensions or shape."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric; got {value!r}") from None
    if ndim is not None and array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s); got shape {array.shape}")
    if shape is not None and array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return array


def positive(name, value):
    """``value`` as a float array with every entry > 0."""
    array = float_array(name, value)
    if np.any(array <= 0):
        raise ValueError(f"{name} must be > 0; got {_show(array)}")
    return array


def nonnegative(name, value):
    """``value`` as a float array with every entry >= 0."""
    array = float_array(name, value)
    if np.any(array < 0):
        raise ValueError(f"{name} must be >= 0; got {_show(array)}")
    return array


def exact_keys(name, mapping, expected):
    """Check that ``mapping`` has exactly the keys ``expected`` (no unknown key, none missing)."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{name} must be a mapping keyed by {tuple(expected)}; got {mapping!r}")
    unknown = [key for key in mapping if key not in expected]
    if unknown:
        raise ValueError(f"{name} has unknown key(s) {unknown}; expected exactly {tuple(expected)}")
    missing = [key for key in expected if key not in mapping]
    if missing:
        raise ValueError(f"{name} is missing key(s) {missing}; expected exactly {tuple(expected)}")


def _show(array):
    return repr(array.item()) if array.size == 1 else f"min {array.min()!r} (array of shape {array.shape})"
