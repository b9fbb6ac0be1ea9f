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

``MeasuredMotion(..., interpolation="spline")`` uses a C2 cubic spline
(not-a-knot ends) instead, for samples that are already smooth, e.g. a
sparse subset of a smoothed trajectory: PCHIP's acceleration jumps at every
sample, and a time integrator on a soft wall has to resolve every such jump
with short steps (most of the step rejections of a model run on a smoothed
measured curve), while the spline's acceleration is continuous. It can
overshoot between samples, so its true extrema (not the samples') give
``min_gap`` and ``max_gap``.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics._checks import shown as _shown
from ..physics import _checks

__all__ = ["MeasuredMotion", "MIN_SAMPLES", "INTERPOLATIONS"]

#: Fewest samples a measured motion accepts (a cubic piece needs four).
MIN_SAMPLES = 4
#: Interpolants of the samples: monotone piecewise cubic Hermite (C1), or C2 cubic spline.
INTERPOLATIONS = ("pchip", "spline")


class MeasuredMotion:
    """Height prescribed by samples, interpolated by PCHIP (or a C2 cubic spline).

    Parameters
    ----------
    time : (n,) array_like
        Sample times [s], finite and strictly increasing, n >= 4. The run
        starts at ``time[0]`` (which need not be 0) and ends at ``time[-1]``.
    height : (n,) array_like
        Apex height above the undeformed wall [m] (base height with a
        cantilever), finite. It must vary (a run needs a length scale) and
        may hold dwell segments and approach-then-retract in one run.
    interpolation : {"pchip", "spline"}
        ``"pchip"`` (default): monotone piecewise cubic Hermite, C1, no
        overshoot. ``"spline"``: C2 cubic spline with not-a-knot ends, for
        smooth samples (see the module docstring).

    Notes
    -----
    Immutable: the arrays are stored as read-only copies. Equal when the
    samples are equal. ``simulate(..., samples=None)`` outputs at the sample
    times themselves.
    """

    name = "measured"

    def __init__(self, time, height, interpolation: str = "pchip"):
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {list(INTERPOLATIONS)}, got {_shown(interpolation)}")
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
        from scipy.interpolate import CubicSpline, PchipInterpolator

        self._t, self._z = t, z
        self._interpolation = interpolation
        if interpolation == "pchip":
            self._spline = PchipInterpolator(t, z, extrapolate=True)
        else:
            self._spline = CubicSpline(t, z, bc_type="not-a-knot", extrapolate=True)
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
        # (a Scene refuses an apex interpolant that reaches 0; with a cantilever the base may go below 0)
        self._range = self._spline_range() if interpolation == "spline" else (float(z.min()), float(z.max()))

    def _spline_range(self):
        """(min, max) of the spline: at the samples or where Z' vanishes inside a piece."""
        a, b, c = self._dspline.c  # Z' = a s^2 + b s + c on each piece
        dt = np.diff(self._t)
        disc = b * b - 4.0 * a * c
        s_all = []
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.sqrt(np.maximum(disc, 0.0))
            for s in ((-b + root) / (2.0 * a), (-b - root) / (2.0 * a), -c / b):
                s_all.append(np.where(np.isfinite(s) & (s > 0) & (s < dt) & (disc >= 0), s, np.nan))
        s = np.concatenate(s_all)
        t0 = np.tile(self._t[:-1], 3)
        ok = np.isfinite(s)
        z = np.concatenate([self._z, self._spline(t0[ok] + s[ok])])
        return float(z.min()), float(z.max())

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
        """Smallest height [m] of the interpolant (the smallest sample's for PCHIP, which never goes below it)."""
        return self._range[0]

    @property
    def max_gap(self) -> float:
        return self._range[1]

    @property
    def interpolation(self) -> str:
        """``"pchip"`` or ``"spline"``."""
        return self._interpolation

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

    @property
    def period(self) -> None:
        """None: a measured motion is not treated as periodic."""
        return None

    @property
    def cycle_count(self) -> float:
        """1.0: ``samples`` counts per run."""
        return 1.0

    @property
    def characteristic_frequency(self) -> float:
        """``1 / (2 pi time_scale)`` [Hz], as for a ramp."""
        return 1.0 / (2.0 * math.pi * self.time_scale)

    @property
    def default_output_times(self) -> np.ndarray:
        """The measured times [s] (read-only): a run without ``samples`` reports at them."""
        return self._t

    def describe_line(self) -> str:
        return (f"{self.time.size} samples over {self.duration:.4g} s, height {self.min_gap:.4g} .. {self.max_gap:.4g} m, "
                f"peak speed {self.max_speed:.4g} m/s")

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
        return (self._interpolation == other._interpolation and np.array_equal(self._t, other._t)
                and np.array_equal(self._z, other._z))

    def __hash__(self):
        key = (self._t.tobytes(), self._z.tobytes())
        return hash(key if self._interpolation == "pchip" else key + (self._interpolation,))

    def __repr__(self) -> str:
        kind = "" if self._interpolation == "pchip" else ", spline"
        return (f"MeasuredMotion({self._t.size} samples{kind}, t = {self._t[0]:.4g} .. {self._t[-1]:.4g} s, "
                f"height {self.min_gap:.4g} .. {self.max_gap:.4g} m)")

    def __setattr__(self, name, value):
        if name.startswith("_") and name not in self.__dict__:
            object.__setattr__(self, name, value)
            return
        raise AttributeError(f"MeasuredMotion is immutable (cannot set {_shown(name)})")

    def to_dict(self) -> dict:
        out = {"motion": self.name, "time": self._t.tolist(), "height": self._z.tolist()}
        if self._interpolation != "pchip":  # (files of PCHIP motions stay as they were)
            out["interpolation"] = self._interpolation
        return out
