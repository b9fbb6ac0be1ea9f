"""Validation helpers shared by the physics laws and the scene model.

Every check raises with a message that names the parameter, repeats the
offending value and states the allowed range, so a user reading a traceback
in a notebook knows what to change without opening the source.
"""
from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Mapping

import numpy as np


def shown(value) -> str:
    """``repr(value)`` as the user would have typed it: numpy scalars and 0-d arrays as plain numbers.

    (numpy 2 writes ``np.float64(1.0)`` for ``repr(np.float64(1.0))``; messages should say ``1.0``.)
    Tuples and lists are shown element by element.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (tuple, list)):
        inner = ", ".join(shown(v) for v in value)
        if isinstance(value, tuple):
            return f"({inner},)" if len(value) == 1 else f"({inner})"
        return f"[{inner}]"
    return repr(value)


_describe = shown


def real_number(name: str, value) -> float:
    """Return ``value`` as a finite float or raise TypeError/ValueError.

    Accepts Python and numpy real scalars and 0-d real numpy arrays; rejects
    bools, strings, None, complex numbers and sequences (TypeError) and NaN
    or infinity (ValueError).
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {_describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {shown(value)}")
    return value


def positive(name: str, value, unit: str = "") -> float:
    value = real_number(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0{(' ' + unit) if unit else ''}, got {shown(value)}")
    return value


def non_negative(name: str, value, unit: str = "") -> float:
    value = real_number(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0{(' ' + unit) if unit else ''}, got {shown(value)}")
    return value


def gap(h) -> np.ndarray:
    """Local gap(s) ``h`` [m] as a float array; TypeError for non-numbers, ValueError unless finite and > 0."""
    try:
        if h is None or isinstance(h, (str, bytes)):
            raise TypeError
        h = np.asarray(h, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"gap h must be a real number or array of real numbers [m], got {type(h).__name__} "
                        f"{shown(h)}") from None
    ok = (h > 0) & (h < math.inf)
    if not np.all(ok):
        bad = h[~ok].ravel()[0]
        raise ValueError(f"gap h must be finite and > 0 m everywhere (surfaces in contact are outside the model), "
                         f"got {float(bad)!r}")
    return h


def poisson_ratio(name: str, value) -> float:
    value = real_number(name, value)
    if not (-1.0 < value <= 0.5):
        raise ValueError(f"{name} must lie in (-1, 0.5] (0.5 = incompressible), got {shown(value)}")
    return value


def positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {_describe(value)}")
    value = int(value)
    if value < 1:
        raise ValueError(f"{name} must be >= 1, got {shown(value)}")
    return value


def finite_array(name: str, value, *, positive_values: bool = False, allow_empty: bool = False) -> np.ndarray:
    """Return a float array copy; reject NaN/inf, empty and (optionally) non-positive values.

    Non-numeric input (None, strings, bools, complex numbers, ragged
    sequences) raises TypeError naming ``name``.
    """
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__} {_describe(value)}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}: {exc}") from None
    if raw.dtype.kind not in "iuf":
        kind = "bool" if raw.dtype.kind == "b" else str(raw.dtype)
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__} of dtype {kind}")
    arr = np.array(raw, dtype=float)
    if arr.size == 0 and not allow_empty:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ValueError(f"{name} must contain only finite values, found {float(bad)!r}")
    if positive_values and np.any(arr <= 0):
        bad = arr[arr <= 0].ravel()[0]
        raise ValueError(f"{name} must contain only values > 0, found {float(bad)!r}")
    return arr


def from_mapping(cls, data, what: str):
    """Build ``cls(**data)`` from a mapping, checking the keys against ``cls``'s parameters.

    Raises TypeError if ``data`` is not a mapping and ValueError for missing
    or unexpected keys (listing the accepted ones); the constructor's own
    checks then apply to the values.
    """
    if not isinstance(data, Mapping):
        raise TypeError(f"{what} must be given as a mapping of its parameters, got {type(data).__name__} "
                        f"{_describe(data)}")
    params = inspect.signature(cls).parameters
    accepted = [p for p in params if not p.startswith("_")]
    required = [p for p, v in params.items() if v.default is inspect.Parameter.empty]
    extra = sorted(str(k) for k in set(data) - set(accepted))
    missing = [p for p in required if p not in data]
    if extra or missing:
        raise ValueError(f"{what} takes the parameters {accepted}; missing {missing}, unexpected {extra}")
    return cls(**data)


def from_registry(registry: dict, key: str, data: dict, what: str):
    """Rebuild an object from a ``to_dict()`` mapping whose ``key`` entry names its class in ``registry``.

    The mapping is not modified. Raises TypeError if ``data`` is not a
    mapping, and ValueError for an unknown name or for missing or unexpected
    parameters (listing the accepted ones).
    """
    if not isinstance(data, Mapping):
        raise TypeError(f"a {what} must be given as a mapping with a {shown(key)} entry, got {type(data).__name__} "
                        f"{_describe(data)}")
    data = dict(data)
    kind = data.pop(key, None)
    if not isinstance(kind, str) or kind not in registry:
        raise ValueError(f"unknown {what} {shown(kind)}; known: {sorted(registry)}")
    return from_mapping(registry[kind], data, f"{what} {shown(kind)}")
