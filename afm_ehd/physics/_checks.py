"""Validation helpers shared by the physics laws and the scene model.

Every check raises with a message that names the parameter, repeats the
offending value and states the allowed range, so a user reading a traceback
in a notebook knows what to change without opening the source.
"""
from __future__ import annotations

import math
import numbers

import numpy as np


def _describe(value) -> str:
    return repr(value)


def real_number(name: str, value) -> float:
    """Return ``value`` as a finite float or raise TypeError/ValueError."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {_describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def positive(name: str, value, unit: str = "") -> float:
    value = real_number(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0{(' ' + unit) if unit else ''}, got {value!r}")
    return value


def non_negative(name: str, value, unit: str = "") -> float:
    value = real_number(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0{(' ' + unit) if unit else ''}, got {value!r}")
    return value


def poisson_ratio(name: str, value) -> float:
    value = real_number(name, value)
    if not (-1.0 < value <= 0.5):
        raise ValueError(f"{name} must lie in (-1, 0.5] (0.5 = incompressible), got {value!r}")
    return value


def positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {_describe(value)}")
    value = int(value)
    if value < 1:
        raise ValueError(f"{name} must be >= 1, got {value!r}")
    return value


def finite_array(name: str, value, *, positive_values: bool = False, allow_empty: bool = False) -> np.ndarray:
    """Return a float array copy; reject NaN/inf, empty and (optionally) non-positive values."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}") from exc
    if arr.size == 0 and not allow_empty:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ValueError(f"{name} must contain only finite values, found {bad!r}")
    if positive_values and np.any(arr <= 0):
        bad = arr[arr <= 0].ravel()[0]
        raise ValueError(f"{name} must contain only values > 0, found {bad!r}")
    return arr


def from_registry(registry: dict, key: str, data: dict, what: str):
    """Rebuild an object from a ``to_dict()`` mapping whose ``key`` entry names its class in ``registry``.

    The mapping is not modified. Raises ValueError for an unknown name.
    """
    data = dict(data)
    kind = data.pop(key, None)
    if kind not in registry:
        raise ValueError(f"unknown {what} {kind!r}; known: {sorted(registry)}")
    return registry[kind](**data)
