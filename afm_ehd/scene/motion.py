"""Prescribed motions of the sphere: apex height ``Z(t)`` above the undeformed wall.

=============  ==============================  ===========================
motion         Z(t)                            paper's parameters
=============  ==============================  ===========================
oscillation    ``D + h0 cos(omega t)``         D, h0, omega
approach       ``start - V t``                 start = D + h0, end = D - h0, V = omega h0
recession      ``start + V t``                 start = D - h0, end = D + h0, V = omega h0
=============  ==============================  ===========================

``IndentationModulation`` indents the wall (ramp, hold, then a small sine
about the working depth): the contact-microrheology recording, for
:func:`afm_ehd.simulate_contact`.

The oscillation starts from rest at its highest point, as in the paper, so
its first cycles carry the start-up transient.

Every motion (:class:`MeasuredMotion` too) answers the same questions, so the
solvers never test its name: ``start_time`` [s], ``period`` [s] (None unless
periodic), ``cycle_count`` (what ``samples`` counts per: the cycles, or 1 run),
``characteristic_frequency`` [Hz], ``default_output_times`` (the measured
times, else None) and ``describe_line()``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..physics._checks import shown as _shown
from ..physics import _checks
from ..physics.units import warn_if_implausible

from .measured import MeasuredMotion

__all__ = ["Oscillation", "Approach", "Recession", "MeasuredMotion", "IndentationModulation", "MOTIONS", "motion_from_dict"]


def _times(t) -> np.ndarray:
    """``t`` [s] as a float array; TypeError for non-numbers, ValueError for NaN or infinity."""
    if (type(t) is float or type(t) is np.float64) and math.isfinite(t):  # fast path: the solvers call this every step
        return np.asarray(t)
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"t must be a time or array of times [s], got {type(t).__name__} {_checks.shown(t)}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"t must be finite [s], found {_shown(float(arr[~np.isfinite(arr)].ravel()[0]))}")
    return arr


@dataclass(frozen=True)
class Oscillation:
    """Sinusoidal oscillation of the sphere about a mean gap.

    Parameters
    ----------
    mean_gap : float
        Mean apex height D [m], > 0.
    amplitude : float
        Oscillation amplitude h0 [m], 0 < h0 < D (the sphere must not touch
        the undeformed wall).
    frequency : float
        Frequency f [Hz], > 0 (angular frequency ``omega = 2 pi f``).
    cycles : float
        Number of cycles to simulate, > 0 (default 1).
    """

    mean_gap: float
    amplitude: float
    frequency: float
    cycles: float = 1.0
    name: ClassVar[str] = "oscillation"

    def __post_init__(self):
        D = _checks.positive("mean_gap", self.mean_gap, "m")
        h0 = _checks.positive("amplitude", self.amplitude, "m")
        if h0 >= D:
            raise ValueError(
                f"amplitude must be < mean_gap = {_checks.shown(D)} m (the sphere would touch the wall at D - h0 <= 0), got {_checks.shown(h0)}"
            )
        object.__setattr__(self, "mean_gap", D)
        object.__setattr__(self, "amplitude", h0)
        object.__setattr__(self, "frequency", _checks.positive("frequency", self.frequency, "Hz"))
        warn_if_implausible("Oscillation", "mean_gap", self.mean_gap, "gap")
        warn_if_implausible("Oscillation", "amplitude", self.amplitude)
        warn_if_implausible("Oscillation", "frequency", self.frequency)
        object.__setattr__(self, "cycles", _checks.positive("cycles", self.cycles))

    @classmethod
    def from_paper(cls, D: float, h0: float, omega: float, cycles: float = 1.0) -> "Oscillation":
        """The paper's parameterisation: ``Z = D + h0 cos(omega t)`` with omega in rad/s."""
        omega = _checks.positive("omega", omega, "rad/s")
        return cls(D, h0, omega / (2.0 * math.pi), cycles)

    @property
    def angular_frequency(self) -> float:
        """omega = 2 pi f [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self.cycles / self.frequency

    @property
    def min_gap(self) -> float:
        return self.mean_gap - self.amplitude

    @property
    def max_gap(self) -> float:
        return self.mean_gap + self.amplitude

    @property
    def reference_gap(self) -> float:
        """The paper's D [m]."""
        return self.mean_gap

    @property
    def half_range(self) -> float:
        """The paper's h0 [m]."""
        return self.amplitude

    @property
    def max_speed(self) -> float:
        """Peak sphere speed omega h0 [m/s]."""
        return self.angular_frequency * self.amplitude

    @property
    def time_scale(self) -> float:
        """1 / omega [s], the paper's time scale."""
        return 1.0 / self.angular_frequency

    @property
    def start_time(self) -> float:
        """0.0 [s]: the motion starts at t = 0."""
        return 0.0

    @property
    def period(self) -> float:
        """1 / f [s]."""
        return 1.0 / self.frequency

    @property
    def cycle_count(self) -> float:
        """The simulated cycles (``samples`` counts per cycle)."""
        return self.cycles

    @property
    def characteristic_frequency(self) -> float:
        """The oscillation's frequency f [Hz]."""
        return self.frequency

    @property
    def default_output_times(self) -> None:
        """None: the solvers space their default sample count evenly over each cycle."""
        return None

    def describe_line(self) -> str:
        return f"D = {self.mean_gap:.4g} m, h0 = {self.amplitude:.4g} m, f = {self.frequency:.4g} Hz, {self.cycles:g} cycles"

    def apex_height(self, t):
        """Z(t) [m]."""
        return self.mean_gap + self.amplitude * np.cos(self.angular_frequency * _times(t))

    def apex_velocity(self, t):
        """dZ/dt [m/s]."""
        return -self.max_speed * np.sin(self.angular_frequency * _times(t))

    def to_dict(self) -> dict:
        return {"motion": self.name, "mean_gap": self.mean_gap, "amplitude": self.amplitude,
                "frequency": self.frequency, "cycles": self.cycles}


@dataclass(frozen=True)
class _Ramp:
    start_gap: float
    end_gap: float
    speed: float
    direction: ClassVar[int]  # -1 approach, +1 recession
    name: ClassVar[str]

    def __post_init__(self):
        a = _checks.positive("start_gap", self.start_gap, "m")
        b = _checks.positive("end_gap", self.end_gap, "m")
        if self.direction < 0 and not b < a:
            raise ValueError(f"end_gap must be < start_gap = {_checks.shown(a)} m for an approach, got {_checks.shown(b)}")
        if self.direction > 0 and not b > a:
            raise ValueError(f"end_gap must be > start_gap = {_checks.shown(a)} m for a recession, got {_checks.shown(b)}")
        object.__setattr__(self, "start_gap", a)
        object.__setattr__(self, "end_gap", b)
        object.__setattr__(self, "speed", _checks.positive("speed", self.speed, "m/s"))
        warn_if_implausible(type(self).__name__, "start_gap", self.start_gap, "gap")
        warn_if_implausible(type(self).__name__, "end_gap", self.end_gap, "gap")
        warn_if_implausible(type(self).__name__, "speed", self.speed)

    @classmethod
    def from_paper(cls, D: float, h0: float, omega: float):
        """The paper's parameterisation: between D + h0 and D - h0 at speed omega h0."""
        D = _checks.positive("D", D, "m")
        h0 = _checks.positive("h0", h0, "m")
        if h0 >= D:
            raise ValueError(f"h0 must be < D = {_checks.shown(D)} m (the sphere would touch the wall), got {_checks.shown(h0)}")
        omega = _checks.positive("omega", omega, "rad/s")
        hi, lo = D + h0, D - h0
        return cls(hi, lo, omega * h0) if cls.direction < 0 else cls(lo, hi, omega * h0)

    @property
    def duration(self) -> float:
        return abs(self.end_gap - self.start_gap) / self.speed

    @property
    def min_gap(self) -> float:
        return min(self.start_gap, self.end_gap)

    @property
    def max_gap(self) -> float:
        return max(self.start_gap, self.end_gap)

    @property
    def reference_gap(self) -> float:
        """Mid-range gap, the paper's D [m]."""
        return 0.5 * (self.start_gap + self.end_gap)

    @property
    def half_range(self) -> float:
        """Half the travel, the paper's h0 [m]."""
        return 0.5 * abs(self.end_gap - self.start_gap)

    @property
    def max_speed(self) -> float:
        return self.speed

    @property
    def time_scale(self) -> float:
        """h0 / V [s], the paper's 1/omega."""
        return self.half_range / self.speed

    @property
    def start_time(self) -> float:
        """0.0 [s]: the ramp starts at t = 0."""
        return 0.0

    @property
    def period(self) -> None:
        """None: a ramp is not periodic."""
        return None

    @property
    def cycle_count(self) -> float:
        """1.0: ``samples`` counts per run."""
        return 1.0

    @property
    def characteristic_frequency(self) -> float:
        """``1 / (2 pi time_scale)`` [Hz]."""
        return 1.0 / (2.0 * math.pi * self.time_scale)

    @property
    def default_output_times(self) -> None:
        """None: the solvers space their default sample count evenly over the run."""
        return None

    def describe_line(self) -> str:
        return f"{self.start_gap:.4g} m -> {self.end_gap:.4g} m at {self.speed:.4g} m/s"

    def apex_height(self, t):
        return self.start_gap + self.direction * self.speed * _times(t)

    def apex_velocity(self, t):
        return np.full_like(_times(t), self.direction * self.speed)

    def to_dict(self) -> dict:
        return {"motion": self.name, "start_gap": self.start_gap, "end_gap": self.end_gap, "speed": self.speed}


@dataclass(frozen=True)
class Approach(_Ramp):
    """Sphere approaching the wall at constant speed.

    Parameters
    ----------
    start_gap : float
        Initial apex height [m], > end_gap.
    end_gap : float
        Final apex height [m], > 0.
    speed : float
        Approach speed V [m/s], > 0.
    """

    direction: ClassVar[int] = -1
    name: ClassVar[str] = "approach"


@dataclass(frozen=True)
class Recession(_Ramp):
    """Sphere receding from the wall at constant speed.

    Parameters
    ----------
    start_gap : float
        Initial apex height [m], > 0.
    end_gap : float
        Final apex height [m], > start_gap.
    speed : float
        Recession speed V [m/s], > 0.
    """

    direction: ClassVar[int] = 1
    name: ClassVar[str] = "recession"


@dataclass(frozen=True)
class IndentationModulation:
    """An indentation to a working depth, a hold, then a small sinusoidal modulation (contact microrheology).

    ``Z(t)`` is the apex height above the undeformed wall: a half-cosine ramp
    (smooth start and stop) from ``start_height`` down to ``-depth`` over
    ``approach_time``, a hold at ``-depth`` for ``hold_time`` (the indentation
    relaxes on a viscoelastic wall), then
    ``Z = -depth + amplitude sin(2 pi f (t - modulation_start))`` for ``cycles``
    periods. For :func:`afm_ehd.simulate_contact` with a prescribed apex (no
    cantilever); its frequency (``characteristic_frequency``) is ``f``, so a
    power-law wall's Prony form is fitted about it.

    Parameters
    ----------
    depth : float
        Working indentation [m], > 0 (the apex at ``-depth``).
    amplitude : float
        Modulation amplitude [m], 0 < amplitude < depth (the contact stays closed).
    frequency : float
        Modulation frequency f [Hz], > 0.
    cycles : float
        Modulation periods, > 0 (default 8).
    start_height : float
        Apex height at t = 0 [m], > 0 (off the wall; default 10 nm).
    approach_time, hold_time : float
        Duration of the ramp [s] (> 0, default 0.1 s) and of the hold [s]
        (>= 0, default 0.4 s).
    """

    depth: float
    amplitude: float
    frequency: float
    cycles: float = 8.0
    start_height: float = 10e-9
    approach_time: float = 0.1
    hold_time: float = 0.4
    name: ClassVar[str] = "indentation_modulation"

    def __post_init__(self):
        d = _checks.positive("depth", self.depth, "m")
        a = _checks.positive("amplitude", self.amplitude, "m")
        if a >= d:
            raise ValueError(f"amplitude must be < depth = {_checks.shown(d)} m (the contact would open at "
                             f"-depth + amplitude >= 0), got {_checks.shown(a)}")
        object.__setattr__(self, "depth", d)
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "frequency", _checks.positive("frequency", self.frequency, "Hz"))
        object.__setattr__(self, "cycles", _checks.positive("cycles", self.cycles))
        object.__setattr__(self, "start_height", _checks.positive("start_height", self.start_height, "m"))
        object.__setattr__(self, "approach_time", _checks.positive("approach_time", self.approach_time, "s"))
        object.__setattr__(self, "hold_time", _checks.non_negative("hold_time", self.hold_time, "s"))
        warn_if_implausible("IndentationModulation", "amplitude", self.amplitude)
        warn_if_implausible("IndentationModulation", "frequency", self.frequency)

    @property
    def angular_frequency(self) -> float:
        """omega = 2 pi f [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def modulation_start(self) -> float:
        """Time [s] the modulation starts: ``approach_time + hold_time``."""
        return self.approach_time + self.hold_time

    @property
    def duration(self) -> float:
        """Simulated time [s]: ramp, hold and modulation."""
        return self.modulation_start + self.cycles / self.frequency

    @property
    def min_gap(self) -> float:
        """Lowest apex height [m], ``-(depth + amplitude)``."""
        return -(self.depth + self.amplitude)

    @property
    def max_gap(self) -> float:
        return self.start_height

    @property
    def reference_gap(self) -> float:
        """The modulation's mean apex height ``-depth`` [m]."""
        return -self.depth

    @property
    def half_range(self) -> float:
        """The modulation amplitude [m]."""
        return self.amplitude

    @property
    def max_speed(self) -> float:
        """The larger of the ramp's and the modulation's peak speeds [m/s]."""
        ramp = 0.5 * math.pi * (self.start_height + self.depth) / self.approach_time
        return max(ramp, self.angular_frequency * self.amplitude)

    @property
    def time_scale(self) -> float:
        """1 / omega [s] of the modulation."""
        return 1.0 / self.angular_frequency

    @property
    def start_time(self) -> float:
        """0.0 [s]."""
        return 0.0

    @property
    def period(self) -> None:
        """None: the whole motion (ramp, hold, modulation) is not periodic."""
        return None

    @property
    def cycle_count(self) -> float:
        """1.0: ``samples`` counts per run."""
        return 1.0

    @property
    def characteristic_frequency(self) -> float:
        """The modulation frequency f [Hz]."""
        return self.frequency

    @property
    def default_output_times(self) -> None:
        """None: the solvers space their default sample count evenly over the run."""
        return None

    def describe_line(self) -> str:
        return (f"{self.start_height:.4g} m -> -{self.depth:.4g} m in {self.approach_time:.4g} s, hold "
                f"{self.hold_time:.4g} s, then {self.amplitude:.4g} m at {self.frequency:.4g} Hz, {self.cycles:g} cycles")

    def apex_height(self, t):
        """Z(t) [m]."""
        t = _times(t)
        s, d, ta = self.start_height, self.depth, self.approach_time
        ramp = s - 0.5 * (s + d) * (1.0 - np.cos(math.pi * np.clip(t, 0.0, ta) / ta))
        mod = -d + self.amplitude * np.sin(self.angular_frequency * (t - self.modulation_start))
        return np.where(t < ta, ramp, np.where(t < self.modulation_start, -d, mod))

    def apex_velocity(self, t):
        """dZ/dt [m/s]."""
        t = _times(t)
        s, d, ta = self.start_height, self.depth, self.approach_time
        ramp = -0.5 * math.pi * (s + d) / ta * np.sin(math.pi * np.clip(t, 0.0, ta) / ta)
        mod = self.angular_frequency * self.amplitude * np.cos(self.angular_frequency * (t - self.modulation_start))
        return np.where(t < ta, ramp, np.where(t < self.modulation_start, 0.0, mod))

    def to_dict(self) -> dict:
        return {"motion": self.name, "depth": self.depth, "amplitude": self.amplitude, "frequency": self.frequency,
                "cycles": self.cycles, "start_height": self.start_height, "approach_time": self.approach_time,
                "hold_time": self.hold_time}


MOTIONS: dict[str, type] = {cls.name: cls for cls in (Oscillation, Approach, Recession, MeasuredMotion, IndentationModulation)}


def motion_from_dict(data: dict):
    """Rebuild a motion from :meth:`to_dict` output."""
    return _checks.from_registry(MOTIONS, "motion", data, "motion")
