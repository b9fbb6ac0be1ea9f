"""Argument checks shared by the modulus analysis (messages name the parameter and its value)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...physics._checks import shown as _shown

#: Minimum number of samples per drive cycle accepted by every estimator.
MIN_SAMPLES_PER_CYCLE = 8

#: Relative tolerance when comparing a computed samples-per-cycle figure with
#: :data:`MIN_SAMPLES_PER_CYCLE` (80 samples at 10 Hz over 1 s give 7.9999999999999964).
_SPC_RTOL = 1e-9
_CYCLE_EPS = 1e-9  # tolerance (in cycles) when counting whole cycles

# Validation helpers
# --------------------------------------------------------------------------
def _as_signal(x: Any, name: str) -> np.ndarray:
    """Return a fresh 1-D float64 copy of ``x`` (never a view of the input)."""
    if x is None or isinstance(x, (str, bytes, Mapping)):
        raise TypeError(f"{name} must be a 1-D array of real numbers; got {type(x).__name__}")
    try:
        probe = np.asarray(x)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise TypeError(f"{name} must be a 1-D array of real numbers; got {type(x).__name__}") from exc
    if probe.dtype.kind == "c":
        raise TypeError(f"{name} must be real-valued; got complex dtype {probe.dtype}")
    if probe.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a 1-D array of real numbers; got dtype {probe.dtype}")
    arr = np.array(probe, dtype=float, copy=True)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional; got shape {arr.shape}")
    return arr


def _check_time(t: np.ndarray) -> None:
    if t.size < 2:
        raise ValueError(f"time must have at least 2 samples; got {t.size}")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"time must be finite; time[{i}] = {_shown(t[i])}")
    dt = np.diff(t)
    if not (dt > 0).all():
        i = int(np.flatnonzero(~(dt > 0))[0])
        raise ValueError(
            "time must be strictly increasing; "
            f"time[{i}] = {_shown(t[i])} >= time[{i + 1}] = {_shown(t[i + 1])}"
        )


#: Signals must stay within these magnitudes so that their squares (variances,
#: covariances) are representable in double precision; rescale units otherwise.
SIGNAL_RANGE = (1e-150, 1e150)


def _check_signal(y: np.ndarray, name: str, n: int) -> None:
    if y.size != n:
        raise ValueError(f"{name} has length {y.size} but time has length {n}; they must match")
    bad = ~np.isfinite(y)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} must be finite (no NaN/inf); {name}[{i}] = {_shown(float(y[i]))}")
    peak = float(np.max(np.abs(y))) if y.size else 0.0
    lo, hi = SIGNAL_RANGE
    if peak > hi or 0.0 < peak < lo:
        raise ValueError(f"{name} has largest magnitude {_shown(peak)}; values must lie within {lo:g}..{hi:g} (or be "
                         "zero) so that variances stay representable in double precision; rescale the unit")


def _resolve_drift_order(drift_order: Any, n: int) -> int | None:
    """Validated drift order, or ``None`` for "choose from the data"."""
    if drift_order is None or (isinstance(drift_order, str) and drift_order == "auto"):
        return None
    return _check_drift_order(_check_int(drift_order, "drift_order", 0), n)


def _check_choice(value: Any, name: str, allowed: tuple) -> Any:
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}; got {_shown(value)}")
    return value


def _check_positive_real(value: Any, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number > 0 [{unit}]; got {_shown(value)}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0 [{unit}]; got {_shown(value)}")
    return v


def _check_drift_order(d: int, n: int) -> int:
    if d >= n:
        raise ValueError(f"drift_order = {d} needs more than the {n} samples given (drift_order + 1 + "
                         "2 n_harmonics fit parameters); use a lower drift_order")
    return d


def _check_frequency(frequency: Any, name: str = "frequency") -> float:
    if isinstance(frequency, np.ndarray) and frequency.ndim == 0 and frequency.dtype.kind in "iuf":
        frequency = frequency[()]
    if isinstance(frequency, (bool, np.bool_)) or not isinstance(frequency, numbers.Real):
        raise TypeError(f"{name} must be a real number in Hz; got {_shown(frequency)} ({type(frequency).__name__})")
    f = float(frequency)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"{name} must be finite and > 0 Hz; got {_shown(frequency)}")
    return f


def _check_int(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer >= {minimum}; got {_shown(value)}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {_shown(value)}")
    return int(value)


def _check_nonneg_real(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number >= 0; got {_shown(value)}")
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} must be a finite real number >= 0; got {_shown(value)}")
    return v


def _median_dt(t: np.ndarray) -> float:
    """Median sample interval [s] (uniform sampling: the mean, without sorting)."""
    dt = np.diff(t)
    lo, hi = float(dt.min()), float(dt.max())
    if hi - lo <= 1e-9 * hi:
        return float((t[-1] - t[0]) / (t.size - 1))
    return float(np.median(dt))


def _record_cycles(t: np.ndarray, f: float) -> float:
    """Cycles spanned by samples ``t`` (each sample covers one median interval)."""
    return float((t[-1] - t[0] + _median_dt(t)) * f)


def _samples_per_cycle(t: np.ndarray, f: float) -> float:
    return 1.0 / (f * _median_dt(t))


def _check_sampling(t: np.ndarray, f: float) -> tuple[float, float]:
    """Validate samples per cycle and record length; return (spc, cycles)."""
    spc = _samples_per_cycle(t, f)
    # D1: compare with a tolerance, 1 / (f * dt) carries rounding error.
    if spc < MIN_SAMPLES_PER_CYCLE * (1.0 - _SPC_RTOL):
        # Time stamps in ms read as s: 1000 times fewer samples per cycle.
        ms = (f"; if time is in milliseconds, pass it in seconds (time * 1e-3 gives {1e3 * spc:.3g} samples per "
              "cycle)") if 1e3 * spc >= MIN_SAMPLES_PER_CYCLE * (1.0 - _SPC_RTOL) else ""
        raise ValueError(
            f"frequency = {_shown(f)} Hz gives {spc:.3g} samples per cycle with the given time "
            f"sampling; at least {MIN_SAMPLES_PER_CYCLE} samples per cycle are required{ms}"
        )
    cycles = _record_cycles(t, f)
    if cycles < 1.0 - _CYCLE_EPS:
        raise ValueError(
            f"time spans only {cycles:.3g} cycles at frequency = {_shown(f)} Hz; "
            "at least one full cycle is required"
        )
    return spc, cycles


def _max_harmonic(spc: float) -> int:
    """Highest harmonic strictly below the Nyquist frequency."""
    # The tolerance keeps a harmonic a hair below Nyquist (rank deficient) out.
    return max(1, int(math.ceil(spc / 2.0 - 1e-6)) - 1)


def _resolve_harmonics(n_harmonics: Any, spc: float) -> int | None:
    """Validated harmonic count, or ``None`` for "choose from the data"."""
    n_max = _max_harmonic(spc)
    if n_harmonics is None or (isinstance(n_harmonics, str) and n_harmonics == "auto"):
        return None
    n = _check_int(n_harmonics, "n_harmonics", 1)
    if n > n_max:
        raise ValueError(
            f"n_harmonics = {n} exceeds the highest harmonic below the Nyquist frequency "
            f"({n_max} at {spc:.3g} samples per cycle)"
        )
    return n


