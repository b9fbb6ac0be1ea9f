"""A motion made from samples: the exact trajectory of a measured curve.

``MeasuredMotion(time, height)`` interpolates the samples with a piecewise
cubic Hermite interpolant that preserves monotonicity (PCHIP, Fritsch and
Carlson): once continuously differentiable, the velocity ``Z'(t)`` is its
derivative. It was chosen over a C2 cubic spline because measured
trajectories have kinks -- the start and end of a dwell, the turning point
between approach and retract -- around which a C2 spline rings: it would
invent motion during a dwell and gaps below every sample. PCHIP stays within
the samples' range between neighbours and is third-order accurate on smooth
stretches. Straight stretches (a constant-speed ramp, a
dwell) are reproduced exactly except for the one interval on each side of a
kink, which is rounded off (C1) without overshoot.

Without a cantilever ``height`` is the apex height above the undeformed wall
(the gap on the axis of a rigid wall); with one (``Scene(...,
cantilever=...)``) it is the cantilever's base height. The samples are used
as given: noise in a measured height becomes noise in the velocity, and so
in the drag force -- smooth the trajectory first if that is not wanted.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics._checks import shown as _shown
from ..physics import _checks

__all__ = ["MeasuredMotion", "MIN_SAMPLES"]

#: Fewest samples a measured motion accepts (a cubic piece needs four).
MIN_SAMPLES = 4


class MeasuredMotion:
    """Height prescribed by samples, interpolated by PCHIP.

    Parameters
    ----------
    time : (n,) array_like
        Sample times [s], finite and strictly increasing, n >= 4. The run
        starts at ``time[0]`` (which need not be 0) and ends at ``time[-1]``.
    height : (n,) array_like
        Apex height above the undeformed wall [m] (base height with a
        cantilever), finite. It must vary (a run needs a length scale) and
        may hold dwell segments and approach-then-retract in one run.

    Notes
    -----
    Immutable: the arrays are stored as read-only copies. Equal when the
    samples are equal. ``simulate(..., samples=None)`` outputs at the sample
    times themselves.
    """

    name = "measured"

    def __init__(self, time, height):
        t = _checks.finite_array("time", time)
        z = _checks.finite_array("height", height)
        if t.ndim != 1 or z.ndim != 1:
            raise ValueError(f"time and height must be 1-D, got shapes {t.shape} and {z.shape}")
        if t.size != z.size:
            raise ValueError(f"time and height must have the same length, got {t.size} and {z.size}")
        if t.size < MIN_SAMPLES:
            raise ValueError(f"time must hold at least {MIN_SAMPLES} samples, got {t.size}")
        bad = np.flatnonzero(~(np.diff(t) > 0))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"time must be strictly increasing [s], got time[{i}] = {_shown(float(t[i]))} >= "
                             f"time[{i + 1}] = {_shown(float(t[i + 1]))}")
        if not z.max() > z.min():
            raise ValueError(f"height must vary (all samples are {_shown(float(z[0]))} m): a run needs a travel")
        if not math.isfinite(float(t[-1] - t[0])) or not t[-1] - t[0] > 0:
            raise ValueError("time must span a finite, positive duration")
        t.setflags(write=False)
        z.setflags(write=False)
        from scipy.interpolate import PchipInterpolator

        self._t, self._z = t, z
        self._spline = PchipInterpolator(t, z, extrapolate=True)
        self._dspline = self._spline.derivative()
        # peak speed over the pieces: |Z'| of a cubic piece peaks at its ends or at one interior point
        c = self._dspline.c  # quadratic pieces of Z'
        dt = np.diff(t)
        speeds = [np.abs(self._dspline(t))]
        with np.errstate(divide="ignore", invalid="ignore"):
            s_int = -c[1] / (2.0 * c[0])
        inside = np.isfinite(s_int) & (s_int > 0) & (s_int < dt)
        if np.any(inside):
            speeds.append(np.abs(self._dspline(t[:-1][inside] + s_int[inside])))
        self._max_speed = float(max(a.max() for a in speeds))
        if not self._max_speed > 0:  # pragma: no cover - height varies, so the speed cannot vanish
            raise ValueError("height must vary")

    # -- samples ------------------------------------------------------------------------------------------
    @property
    def time(self) -> np.ndarray:
        """Sample times [s] (read-only)."""
        return self._t

    @property
    def height(self) -> np.ndarray:
        """Sample heights [m] (read-only)."""
        return self._z

    # -- the motion interface ---------------------------------------------------------------------------
    @property
    def start_time(self) -> float:
        return float(self._t[0])

    @property
    def duration(self) -> float:
        """``time[-1] - time[0]`` [s]."""
        return float(self._t[-1] - self._t[0])

    @property
    def min_gap(self) -> float:
        """Smallest sample height [m] (PCHIP never goes below it)."""
        return float(self._z.min())

    @property
    def max_gap(self) -> float:
        return float(self._z.max())

    @property
    def reference_gap(self) -> float:
        """Mid-range height [m]."""
        return 0.5 * (self.min_gap + self.max_gap)

    @property
    def half_range(self) -> float:
        """Half the height range [m]."""
        return 0.5 * (self.max_gap - self.min_gap)

    @property
    def max_speed(self) -> float:
        """Largest |Z'| of the interpolant [m/s]."""
        return self._max_speed

    @property
    def time_scale(self) -> float:
        """half_range / max_speed [s], as for a ramp."""
        return self.half_range / self._max_speed

    def apex_height(self, t):
        """Interpolated height [m] at ``t`` [s]."""
        return self._spline(np.asarray(t, dtype=float))

    def apex_velocity(self, t):
        """Its time derivative [m/s]."""
        return self._dspline(np.asarray(t, dtype=float))

    # -- identity and files -------------------------------------------------------------------------------
    def __eq__(self, other):
        if not isinstance(other, MeasuredMotion):
            return NotImplemented
        return np.array_equal(self._t, other._t) and np.array_equal(self._z, other._z)

    def __hash__(self):
        return hash((self._t.tobytes(), self._z.tobytes()))

    def __repr__(self) -> str:
        return (f"MeasuredMotion({self._t.size} samples, t = {self._t[0]:.4g} .. {self._t[-1]:.4g} s, "
                f"height {self.min_gap:.4g} .. {self.max_gap:.4g} m)")

    def __setattr__(self, name, value):
        if name.startswith("_") and name not in self.__dict__:
            object.__setattr__(self, name, value)
            return
        raise AttributeError(f"MeasuredMotion is immutable (cannot set {_shown(name)})")

    def to_dict(self) -> dict:
        return {"motion": self.name, "time": self._t.tolist(), "height": self._z.tolist()}
