"""Measured force curves: raw columns, metadata and a processing history.

Conventions (stated once, used everywhere in the package)
---------------------------------------------------------
* ``base_height`` [m]: height of the cantilever base (piezo) above an
  arbitrary reference; it **decreases on approach** and increases on retract.
* ``deflection`` d [m]: cantilever deflection, **positive when the tip is
  pushed away from the sample** (repulsion). The tip sits at
  ``base_height + d``.
* force ``F = k d`` [N], **repulsive positive**, as in the forward model.
* separation ``D = base_height - Z_contact + d`` [m], where ``Z_contact`` is
  the base height at which the undeflected tip would touch the wall.

Segments are coded per sample in the ``segment`` column: 0 = approach,
1 = dwell, 2 = retract, 3 = modulation (:data:`SEGMENT_NAMES`); they appear
in the order approach, dwell, modulation, retract, each at most once, each
contiguous. The modulation block (sinusoidal z-modulation in contact, read
from JPK microrheology files) may hold several modulation segments and the
pauses between them; a raw ``modulation_index`` column and
``metadata.extra["modulation"]`` tell them apart
(:func:`afm_ehd.measurements.modulation.modulation_segments`; reader:
:mod:`afm_ehd.io.jpk_modulation`).

A curve's *raw* columns are those it was created with (read-only arrays,
never modified). Every processing step returns a new curve with added
*derived* columns and one more :class:`Step` in ``history`` (step name,
parameters, columns added) -- the convention of afmformats and nanite.
"""
from __future__ import annotations

import dataclasses
import json
import math
import numbers
import warnings
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..physics._checks import shown
from ..physics.units import PLAUSIBLE, UnitWarning, _outside_package, warn_if_implausible
from .errors import CurveDataError

__all__ = ["SEGMENT_NAMES", "SIGNALS", "CurveMetadata", "Step", "ForceCurve"]

SEGMENT_NAMES = ("approach", "dwell", "retract", "modulation")
#: order in which the segment codes may appear (modulation between dwell and retract)
_SEGMENT_RANK = np.array([0, 1, 3, 2], dtype=np.int8)
#: raw signal columns and their units: a curve holds at least one of them
SIGNALS = {"deflection": "m", "deflection_voltage": "V", "force": "N"}
UNITS = {"segment": "", "time": "s", "base_height": "m", "base_height_command": "m", **SIGNALS,
         "deflection_corrected": "m", "baseline": "m", "separation": "m", "force_hydrodynamic": "N",
         "force_static": "N", "modulation_index": ""}


def _opt_positive(name, value, unit):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number [{unit}] or None, got {type(value).__name__} {shown(value)}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0 {unit} (or None if unknown), got {shown(value)}")
    return value


@dataclass(frozen=True)
class CurveMetadata:
    """What is known about how a curve was recorded. ``None`` means unknown.

    Parameters
    ----------
    spring_constant : float, optional
        Cantilever spring constant k [N/m].
    sensitivity : float, optional
        Deflection sensitivity (InvOLS) [m/V].
    probe_radius : float, optional
        Colloidal probe radius R [m].
    approach_speed, retract_speed : float, optional
        Nominal piezo speeds [m/s] as set on the instrument (the measured
        ones come from :func:`afm_ehd.analysis.forcecurves.estimate_speed`).
    medium : str, optional
        The liquid, free text.
    temperature : float, optional
        Temperature [K].
    source_file : str, optional
        File the curve was read from.
    index : int
        Index of the curve in its file (0 for single-curve files).
    position : (float, float), optional
        Lateral position (x, y) [m] of the curve in a force map.
    grid_index : (int, int), optional
        (ix, iy) of the curve in a force map's grid.
    extra : mapping
        Further instrument metadata, JSON-compatible values (stored as
        sorted key/value pairs so the record stays immutable).
    """

    spring_constant: float | None = None
    sensitivity: float | None = None
    probe_radius: float | None = None
    approach_speed: float | None = None
    retract_speed: float | None = None
    medium: str | None = None
    temperature: float | None = None
    source_file: str | None = None
    index: int = 0
    position: tuple | None = None
    grid_index: tuple | None = None
    extra: tuple = ()

    def __post_init__(self):
        for name, unit in (("spring_constant", "N/m"), ("sensitivity", "m/V"), ("probe_radius", "m"),
                           ("approach_speed", "m/s"), ("retract_speed", "m/s"), ("temperature", "K")):
            object.__setattr__(self, name, _opt_positive(name, getattr(self, name), unit))
        # SI plausibility as for Scene (UnitWarning): a sensitivity typed in nm/V, a radius in um, a speed in um/s
        for name, kind in (("spring_constant", None), ("sensitivity", None), ("probe_radius", "radius"),
                           ("approach_speed", "speed"), ("retract_speed", "speed"), ("temperature", None)):
            if getattr(self, name) is not None:
                warn_if_implausible("CurveMetadata", name, getattr(self, name), kind=kind)
        if isinstance(self.index, bool) or not isinstance(self.index, numbers.Integral) or self.index < 0:
            raise ValueError(f"index must be an integer >= 0, got {shown(self.index)}")
        object.__setattr__(self, "index", int(self.index))
        if self.position is not None:
            pos = tuple(float(v) for v in self.position)
            if len(pos) != 2 or not all(math.isfinite(v) for v in pos):
                raise ValueError(f"position must be a finite (x, y) pair [m] or None, got {shown(self.position)}")
            object.__setattr__(self, "position", pos)
        if self.grid_index is not None:
            gi = tuple(int(v) for v in self.grid_index)
            if len(gi) != 2 or min(gi) < 0:
                raise ValueError(f"grid_index must be an (ix, iy) pair of integers >= 0 or None, got {shown(self.grid_index)}")
            object.__setattr__(self, "grid_index", gi)
        for name in ("medium", "source_file"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, str(v))
        extra = dict(self.extra) if not isinstance(self.extra, tuple) or all(
            isinstance(p, tuple) and len(p) == 2 for p in self.extra) else None
        if extra is None:
            raise TypeError(f"extra must be a mapping, got {self.extra!r}")
        try:
            json.dumps(extra, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"extra metadata must be JSON-compatible (str, finite numbers, lists, dicts): {exc}") from None
        object.__setattr__(self, "extra", tuple(sorted(extra.items())))

    @property
    def extra_dict(self) -> dict:
        """``extra`` as a dictionary."""
        return dict(self.extra)

    def to_dict(self) -> dict:
        """JSON-compatible mapping; :meth:`from_dict` rebuilds the same record."""
        d = dataclasses.asdict(self)
        d["extra"] = self.extra_dict
        d["position"] = list(self.position) if self.position is not None else None
        d["grid_index"] = list(self.grid_index) if self.grid_index is not None else None
        return d

    @classmethod
    def from_dict(cls, data: Mapping) -> "CurveMetadata":
        data = dict(data)
        data["extra"] = tuple(sorted(dict(data.get("extra") or {}).items()))
        return cls(**data)


@dataclass(frozen=True)
class Step:
    """One processing step in a curve's history.

    Parameters
    ----------
    name : str
        Name of the function that made it (e.g. ``"subtract_baseline"``).
    parameters : dict
        Its parameters and the figures it determined (JSON-compatible).
    columns : tuple of str
        Columns it added or replaced.
    """

    name: str
    parameters: dict = field(default_factory=dict)
    columns: tuple = ()

    def to_dict(self) -> dict:
        return {"name": self.name, "parameters": self.parameters, "columns": list(self.columns)}


def _json_safe(obj):
    """Parameters as plain JSON types (numpy scalars and arrays become floats and lists)."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f" and np.all(np.isfinite(obj)):
            return obj.tolist()  # fast path: plain floats already
        return _json_safe(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def _segment_codes(name, seg) -> np.ndarray:
    seg = np.asarray(seg)
    if seg.dtype.kind in "USO":
        lookup = {n: i for i, n in enumerate(SEGMENT_NAMES)}
        bad = [s for s in np.unique(seg.astype(str)) if s not in lookup]
        if bad:
            raise CurveDataError(name, "segment", f"unknown segment name(s) {bad}; allowed: {list(SEGMENT_NAMES)}")
        codes = np.array([lookup[s] for s in seg.astype(str)], dtype=np.int8)
    elif seg.dtype.kind in "iu":
        if seg.size and (seg.min() < 0 or seg.max() > 3):
            raise CurveDataError(name, "segment", f"segment codes must be 0 (approach), 1 (dwell), 2 (retract) or 3 "
                                                  f"(modulation), found "
                                                  f"{sorted(set(np.unique(seg).tolist()) - {0, 1, 2, 3})}")
        codes = seg.astype(np.int8)
    else:
        raise CurveDataError(name, "segment", f"segment must hold names {list(SEGMENT_NAMES)} or codes 0-3, "
                                              f"got dtype {seg.dtype}")
    back = np.diff(_SEGMENT_RANK[codes]) < 0 if codes.size else np.zeros(0, dtype=bool)
    if back.any():
        i = int(np.nonzero(back)[0][0])
        raise CurveDataError(name, "segment", f"segments must come in the order approach, dwell, modulation, retract, "
                                              f"each once; "
                                              f"sample {i + 1} goes back from {SEGMENT_NAMES[codes[i]]} to "
                                              f"{SEGMENT_NAMES[codes[i + 1]]}")
    return codes


def _segment_of(seg, i):
    """Name of the segment sample ``i`` lies in (None when the segment column cannot tell)."""
    try:
        v = np.asarray(seg)[i]
    except (IndexError, TypeError, ValueError):
        return None
    if isinstance(v, (str, np.str_)):
        return str(v) if str(v) in SEGMENT_NAMES else None
    try:
        return SEGMENT_NAMES[int(v)]
    except (IndexError, TypeError, ValueError):
        return None


def _check_monotonic(name, seg_name, z) -> None:
    """The base height must move one way in approach (down) and retract (up), within its noise."""
    if z.size < 2:
        return
    sign = -1.0 if seg_name == "approach" else 1.0
    travel = sign * (z[-1] - z[0])
    span = float(np.ptp(z))
    if travel <= 0:
        raise CurveDataError(name, "base_height", f"the {seg_name} segment moves the wrong way (base height goes from "
                                                  f"{shown(z[0])} to {shown(z[-1])} m; it must {'fall' if sign < 0 else 'rise'} "
                                                  "on " + seg_name + ")", segment=seg_name)
    zz = sign * z
    # largest step back against the direction of travel, compared with the sensor noise
    back = float(np.max(np.maximum.accumulate(zz) - zz))
    if z.size >= 4:
        d2 = np.diff(z, 2)
        noise = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    else:
        noise = 0.0
    tol = max(0.02 * span, 8.0 * noise)
    if back > tol:
        raise CurveDataError(name, "base_height", f"the {seg_name} segment is not monotonic: the base height turns back "
                                                  f"by {back:.3g} m (allowed {tol:.3g} m: 2 % of its {span:.3g} m "
                                                  "range or 8 x the sensor noise); split it into approach and retract", segment=seg_name)


#: the piezo speed measured from base_height and time may differ from the instrument's nominal one by this factor
#: (closed-loop ramps, the first samples of a segment) before time stamps are taken for another unit (ms)
SPEED_MISMATCH = 5.0
#: A ramp (approach or retract) slower than this [m/s] and longer than :data:`LONG_RAMP` reads as time stamps in ms
#: where nothing else tells the time unit: in ms, every AFM ramp of 10 um/s or slower lasting 0.1 s or more. The
#: piezo ramps of AFM force curves run at 0.1-100 um/s (the shipped curves: 2-50 um/s, 0.03-3 s); one at under
#: 10 nm/s for minutes would drift by more than it moves the stage per second.
SLOW_RAMP = 1e-8
#: see :data:`SLOW_RAMP` [s]
LONG_RAMP = 100.0


def _warn_implausible_columns(name, cols, slices, metadata) -> None:
    """UnitWarning for raw columns in another unit than SI: heights or deflections in nm, time stamps in ms."""
    where = f"ForceCurve {name}"
    z = cols["base_height"]
    warn_if_implausible(where, "base_height range", float(np.ptp(z)), kind="gap")
    if "deflection" in cols:
        warn_if_implausible(where, "deflection range", float(np.ptp(cols["deflection"])), kind="gap")
    if "force" in cols:
        warn_if_implausible(where, "force range", float(np.ptp(cols["force"])), kind="force")
    if "time" not in cols:
        return
    t = cols["time"]
    slipped = False
    unguided = []   # (segment, speed [m/s], duration [s]) of the ramps with no nominal speed
    for seg, nominal in (("approach", metadata.approach_speed), ("retract", metadata.retract_speed)):
        sl = slices.get(seg)
        if sl is None or sl.stop - sl.start < 2:
            continue
        dt = float(t[sl.stop - 1] - t[sl.start])
        speed = abs(float(z[sl.stop - 1] - z[sl.start])) / dt
        if nominal is None:
            unguided.append((seg, speed, dt))
        if nominal is not None and speed > 0 and not 1 / SPEED_MISMATCH <= speed / nominal <= SPEED_MISMATCH:
            warnings.warn(f"{where}: the {seg} moves at {speed:.4g} m/s by its base_height and time columns, the "
                          f"instrument's nominal {seg}_speed is {nominal:.4g} m/s ({speed / nominal:.3g} x): time "
                          "stamps in ms or heights in nm? afm_ehd takes SI units only (docs/units.md)", UnitWarning,
                          stacklevel=_outside_package())
            slipped = True
        else:
            warn_if_implausible(where, f"{seg} speed (base_height / time)", speed, kind="speed")
    if t.size > 1 and not slipped:       # one warning per slip: the nominal speed has named it already
        _warn_implausible_sampling(where, t, slices, metadata.extra_dict, unguided)


def _warn_implausible_sampling(where, t, slices, extra, unguided=()) -> None:
    """UnitWarning for time stamps in another unit: against the file's sampling rates, else the SI range.

    A time column in ms slows every speed 1000x, and the drag removed with it
    (the drag is proportional to dD/dt), without any other sign. Without
    sampling rates, a sampling interval over 0.5 s (ms stamps of a curve
    sampled slower than 2 kHz) tells it; stamps of a faster curve read as an
    interval an instrument can have, and the ramps without a nominal speed
    (``unguided``: segment, speed [m/s], duration [s]) tell it instead when
    one is both slower than :data:`SLOW_RAMP` and longer than :data:`LONG_RAMP`.
    """
    checked = False
    for seg in ("approach", "retract"):
        rate, sl = extra.get(f"rate {seg}"), slices.get(seg)
        if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not (math.isfinite(rate) and rate > 0) \
                or sl is None or sl.stop - sl.start < 3:
            continue
        checked = True
        measured = 1.0 / float(np.median(np.diff(t[sl])))
        if not 1 / SPEED_MISMATCH <= measured / rate <= SPEED_MISMATCH:
            warnings.warn(f"{where}: the {seg} is sampled at {measured:.4g} Hz by its time column, the file's "
                          f"'rate {seg}' is {float(rate):.4g} Hz ({measured / rate:.3g} x): time stamps in ms (or us)? "
                          "afm_ehd takes SI units only (docs/units.md)", UnitWarning, stacklevel=_outside_package())
            return
    if not checked:
        step = float(np.median(np.diff(t)))
        lo, hi = PLAUSIBLE["time_step"][:2]
        if not lo <= step <= hi:
            warn_if_implausible(where, "time step (median interval of time)", step, kind="time_step")
            return
        for seg, speed, duration in unguided:
            if 0 < speed < SLOW_RAMP and duration > LONG_RAMP:
                warnings.warn(f"{where}: the {seg} moves {speed:.4g} m/s for {duration:.4g} s by its base_height and "
                              f"time columns, an AFM ramp slower than {SLOW_RAMP:g} m/s for over {LONG_RAMP:g} s: "
                              f"time stamps in ms? (in ms it is {speed * 1e3:.4g} m/s for {duration * 1e-3:.4g} s, "
                              f"sampled at {1e3 / step:.4g} Hz) afm_ehd takes SI units only (docs/units.md)",
                              UnitWarning, stacklevel=_outside_package())
                return


class ForceCurve:
    """One measured force curve (approach, optional dwell and modulation, retract).

    Parameters
    ----------
    columns : mapping of str to array
        Raw columns of equal length: ``segment`` (names or codes, see
        :data:`SEGMENT_NAMES`), ``base_height`` [m], at least one signal of
        :data:`SIGNALS` (``deflection`` [m], ``deflection_voltage`` [V],
        ``force`` [N]), optionally ``time`` [s] and further numeric columns.
    metadata : CurveMetadata or mapping, optional
        Spring constant, sensitivity, probe radius, ...
    history : sequence of Step
        Processing steps already applied (for curves read back from files).
    raw : sequence of str, optional
        Which of ``columns`` are raw (default: all). Only for readers
        restoring a processed curve.
    units : mapping, optional
        Units of extra columns.

    Raises
    ------
    CurveDataError
        Missing ``segment``, ``base_height`` or signal column, unequal
        lengths, NaN or infinity, segments out of order, a non-monotonic
        approach or retract. The message names the curve and the column.
    """

    __slots__ = ("_columns", "metadata", "raw", "history", "units", "_slices")

    def __init__(self, columns: Mapping, metadata=None, *, history=(), raw=None, units=None):
        if metadata is None:
            metadata = CurveMetadata()
        elif isinstance(metadata, Mapping):
            metadata = CurveMetadata(**metadata)
        elif not isinstance(metadata, CurveMetadata):
            raise TypeError(f"metadata must be a CurveMetadata or a mapping, got {type(metadata).__name__}")
        self.metadata = metadata
        name = self.name
        if not isinstance(columns, Mapping):
            raise TypeError(f"curve {name}: columns must be a mapping of column name to array, got "
                            f"{type(columns).__name__}")
        for required in ("segment", "base_height"):
            if required not in columns:
                raise CurveDataError(name, required, f"column missing (have {sorted(columns)})")
        if not any(s in columns for s in SIGNALS):
            raise CurveDataError(name, "deflection", f"no signal column: give one of {list(SIGNALS)} "
                                                     f"(have {sorted(columns)})")
        cols = {}
        n = None
        for key, values in columns.items():
            if key == "segment":
                arr = _segment_codes(name, values)
            else:
                try:
                    arr = np.array(values, dtype=np.float64)
                except (TypeError, ValueError):
                    raise CurveDataError(name, key, "must hold real numbers") from None
                if arr.ndim != 1:
                    raise CurveDataError(name, key, f"must be one-dimensional, got shape {arr.shape}")
                bad = ~np.isfinite(arr)
                if bad.any():
                    i = int(np.nonzero(bad)[0][0])
                    raise CurveDataError(name, key, f"{int(bad.sum())} non-finite value(s), first at sample {i} "
                                                    f"({shown(arr[i])}); nothing is dropped silently: remove or fill "
                                                    "them before building the curve",
                                         segment=_segment_of(columns.get("segment"), i))
            if n is None:
                n = arr.size
            elif arr.size != n:
                raise CurveDataError(name, key, f"has {arr.size} samples, other columns {n}")
            arr.setflags(write=False)
            cols[str(key)] = arr
        if n == 0:
            raise CurveDataError(name, "segment", "the curve holds no samples")
        self._columns = cols
        self._slices = None
        self.raw = tuple(cols) if raw is None else tuple(raw)
        self.history = tuple(history)
        self.units = {**UNITS, **(dict(units) if units else {})}
        if "time" in cols and np.any(np.diff(cols["time"]) <= 0):
            i = int(np.nonzero(np.diff(cols["time"]) <= 0)[0][0])
            raise CurveDataError(name, "time", f"must increase strictly; sample {i + 1} ({shown(cols['time'][i + 1])} s) "
                                               f"follows {shown(cols['time'][i])} s",
                                 segment=_segment_of(cols["segment"], i + 1))
        if raw is None:
            for seg, sl in self.segment_slices().items():
                if seg in ("approach", "retract"):
                    _check_monotonic(name, seg, cols["base_height"][sl])
            _warn_implausible_columns(name, cols, self.segment_slices(), metadata)

    # -- access ------------------------------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """``source_file[index]``, or ``curve index`` when the source is unknown."""
        m = self.metadata
        return f"{m.source_file}[{m.index}]" if m.source_file else f"curve {m.index}"

    @property
    def columns(self) -> tuple:
        return tuple(self._columns)

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self._columns[key]
        except KeyError:
            raise KeyError(f"curve {self.name} has no column {key!r}; it has {list(self._columns)}") from None

    def __contains__(self, key) -> bool:
        return key in self._columns

    def __len__(self) -> int:
        return self._columns["segment"].size

    def __repr__(self) -> str:
        segs = ", ".join(f"{k}: {s.stop - s.start}" for k, s in self.segment_slices().items())
        return f"<ForceCurve {self.name} ({segs}) columns={list(self._columns)} steps={[s.name for s in self.history]}>"

    def segment_slices(self) -> dict:
        """``{segment name: slice}`` for the segments present, in order."""
        if self._slices is not None:
            return dict(self._slices)
        codes = self._columns["segment"]
        out = {}
        edges = np.flatnonzero(np.diff(codes)) + 1
        starts = np.concatenate([[0], edges])
        stops = np.concatenate([edges, [codes.size]])
        for a, b in zip(starts, stops):
            out[SEGMENT_NAMES[codes[a]]] = slice(int(a), int(b))
        self._slices = out  # the segment column is raw, so this never changes
        return dict(out)

    def segment(self, name: str) -> dict:
        """Columns of one segment (read-only views)."""
        sl = self.segment_slices()
        if name not in sl:
            raise CurveDataError(self.name, "segment", f"no {name!r} segment (has {list(sl)})")
        return {k: v[sl[name]] for k, v in self._columns.items()}

    def require(self, field_name: str, purpose: str) -> float:
        """A metadata value, or :class:`CurveDataError` naming the curve and the field."""
        value = getattr(self.metadata, field_name)
        if value is None:
            raise CurveDataError(self.name, field_name, f"unknown, needed {purpose}; set it with "
                                                        f"curve.with_metadata({field_name}=...)")
        return value

    # -- derivation --------------------------------------------------------------------------------------------------
    def with_columns(self, step: str, parameters: Mapping, **new) -> "ForceCurve":
        """A new curve with derived columns added and the step recorded.

        Raw columns cannot be replaced (:class:`CurveDataError`); derived
        ones can (the history keeps both steps).
        """
        for key in new:
            if key in self.raw:
                raise CurveDataError(self.name, key, f"is a raw column and is never modified (step {step!r})")
        cols = dict(self._columns)
        for key, values in new.items():
            arr = np.array(values, dtype=np.int8 if key == "segment" else np.float64)
            if arr.shape != (len(self),):
                raise CurveDataError(self.name, key, f"derived column has shape {arr.shape}, the curve {len(self)} samples")
            arr.setflags(write=False)
            cols[key] = arr
        return self._derive(cols, self.metadata, Step(step, _json_safe(dict(parameters)), tuple(new)))

    def with_metadata(self, **changes) -> "ForceCurve":
        """A new curve with metadata entries set (recorded as a ``metadata`` step)."""
        meta = dataclasses.replace(self.metadata, **changes)
        return self._derive(dict(self._columns), meta, Step("metadata", _json_safe(changes), ()))

    def with_step(self, step: str, parameters: Mapping) -> "ForceCurve":
        """A new curve with a step recorded that adds no column (e.g. a speed estimate)."""
        return self._derive(dict(self._columns), self.metadata, Step(step, _json_safe(dict(parameters)), ()))

    def _derive(self, cols, meta, step) -> "ForceCurve":
        new = object.__new__(ForceCurve)
        new._columns = cols
        new._slices = self._slices if cols["segment"] is self._columns["segment"] else None
        new.metadata = meta
        new.raw = self.raw
        new.history = self.history + (step,)
        new.units = self.units
        return new

    def last_step(self, name: str) -> Step:
        """The most recent step called ``name``, or CurveDataError if none was applied."""
        for s in reversed(self.history):
            if s.name == name:
                return s
        raise CurveDataError(self.name, name, f"step {name!r} has not been applied (history: "
                                              f"{[s.name for s in self.history]})")

    def to_dataframe(self):
        """All columns as a pandas DataFrame (``segment`` as names); units and metadata in ``attrs``."""
        import pandas as pd

        cols = {k: (np.asarray(SEGMENT_NAMES)[v] if k == "segment" else np.array(v)) for k, v in self._columns.items()}
        df = pd.DataFrame(cols)
        df.attrs["units"] = {k: self.units.get(k, "") for k in cols}
        df.attrs["metadata"] = self.metadata.to_dict()
        df.attrs["history"] = [s.to_dict() for s in self.history]
        return df

    def info(self) -> dict:
        """JSON-compatible description (metadata, raw columns, history, units) used by the file layouts."""
        return {"metadata": self.metadata.to_dict(), "columns": list(self._columns), "raw": list(self.raw),
                "history": [s.to_dict() for s in self.history],
                "units": {k: self.units.get(k, "") for k in self._columns}}

    @classmethod
    def from_info(cls, info: Mapping, columns: Mapping) -> "ForceCurve":
        """Rebuild a curve from :meth:`info` and its columns (the inverse used by readers)."""
        meta = CurveMetadata.from_dict(info["metadata"])
        raw = list(info["raw"])
        curve = cls({k: columns[k] for k in raw}, meta, units=info.get("units"))
        derived = [k for k in info["columns"] if k not in raw]
        cols = dict(curve._columns)
        for k in derived:
            arr = np.array(columns[k], dtype=np.int8 if k == "segment" else np.float64)
            arr.setflags(write=False)
            cols[k] = arr
        curve._columns = {k: cols[k] for k in info["columns"]}
        curve._slices = None
        curve.history = tuple(Step(s["name"], s["parameters"], tuple(s["columns"])) for s in info["history"])
        return curve
