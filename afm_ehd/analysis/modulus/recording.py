r"""Reading a recording: arrays, DataFrames or objects; instrument coordinates; missing samples.

Instrument coordinates
----------------------
The analysis works with the apex height :math:`h` above the wall [m] and the
force :math:`F` [N] (positive = repulsive).  Instruments record other things:

* ``drive_coordinate="piezo_extension"``: the drive is the piezo extension
  :math:`z` [m], growing towards the wall, so :math:`h = h_0 - z` with
  ``gap_offset`` :math:`= h_0` [m] (default 0: ``mean_gap`` is then only
  known up to that offset).  :math:`G^*` keeps its sign convention.
* ``drive_coordinate="base_height"``: the drive is the cantilever base height
  above the wall [m]; the apex sits one deflection higher,
  :math:`h = z_b + \delta`, :math:`\delta = F/k` (with ``spring_constant``
  also for ``"piezo_extension"``: :math:`h = h_0 - z + \delta`).
* ``spring_constant`` :math:`k` [N/m] given: the force channel holds the
  cantilever deflection, in metres, or in volts when ``invols`` [m/V] (the
  inverse optical lever sensitivity) is given: :math:`F = k\,\mathrm{InvOLS}\,V`.
  Positive deflection = bent away from the wall = repulsive.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...physics._checks import shown as _shown
import pandas as pd

from ._checks import (_as_signal, _check_choice, _check_frequency, _check_positive_real, _check_signal,
                      _check_time)

#: Default column / attribute names of a recording.
DEFAULT_COLUMNS: Mapping[str, str] = {
    "time": "time",
    "apex_height": "apex_height",
    "force": "force",
}

DRIVE_COORDINATES = ("apex_height", "piezo_extension", "base_height")
NAN_POLICIES = ("raise", "omit")


def _names(columns: Mapping[str, str] | None) -> dict:
    names = dict(DEFAULT_COLUMNS)
    if columns is not None:
        if not isinstance(columns, Mapping):
            raise TypeError(f"columns must be a mapping like {dict(DEFAULT_COLUMNS)}; got {_shown(columns)}")
        unknown = set(columns) - set(DEFAULT_COLUMNS)
        if unknown:
            raise ValueError(f"columns has unknown keys {sorted(unknown)}; allowed: {sorted(DEFAULT_COLUMNS)}")
        names.update(columns)
    return names


def raw_recording(time: Any, drive: Any, force: Any, columns: Mapping[str, str] | None) -> list:
    """The three raw channels of arrays, a DataFrame, a tuple or an object with attributes."""
    names = _names(columns)
    if drive is None and force is None:
        rec = time
        if isinstance(rec, pd.DataFrame):
            missing = [c for c in names.values() if c not in rec.columns]
            if missing:
                raise ValueError(
                    f"recording DataFrame lacks columns {missing}; has {list(rec.columns)} "
                    "(set columns= to map time/apex_height/force)"
                )
            return [rec[names[k]].to_numpy() for k in ("time", "apex_height", "force")]
        if isinstance(rec, tuple) and len(rec) == 3:
            return list(rec)
        if all(hasattr(rec, names[k]) for k in ("time", "apex_height", "force")):
            return [getattr(rec, names[k]) for k in ("time", "apex_height", "force")]
        raise TypeError(
            "recording must be a DataFrame with columns "
            f"{list(names.values())}, an object with attributes {list(names.values())}, "
            f"a (time, drive, force) tuple, or time/drive/force arrays; got {type(rec).__name__}"
        )
    if drive is None or force is None:
        raise TypeError("pass both drive and force arrays (or a single recording as time)")
    return [time, drive, force]


def carried_frequency(rec: Any) -> float | None:
    """Drive frequency [Hz] a recording carries: ``Result.scene.motion.frequency``,
    ``DataFrame.attrs["frequency"]``, a ``frequency`` attribute or ``metadata["frequency"]``."""
    candidates = []
    if isinstance(rec, pd.DataFrame):
        candidates.append(rec.attrs.get("frequency"))
    else:
        motion = getattr(getattr(rec, "scene", None), "motion", None)
        candidates.append(getattr(motion, "frequency", None))
        candidates.append(getattr(rec, "frequency", None))
        meta = getattr(rec, "metadata", None)
        if isinstance(meta, Mapping):
            candidates.append(meta.get("frequency"))
    for c in candidates:
        if c is not None and not callable(c):
            return _check_frequency(c, "the recording's frequency")
    return None


def get_recording(time: Any, drive: Any, force: Any, columns: Mapping[str, str] | None, *,
                  nan_policy: str = "raise", drive_coordinate: str = "apex_height",
                  gap_offset: float = 0.0, spring_constant: float | None = None,
                  invols: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Validated ``(t [s], h [m], F [N], samples omitted)`` in the analysis coordinates."""
    _check_choice(nan_policy, "nan_policy", NAN_POLICIES)
    _check_choice(drive_coordinate, "drive_coordinate", DRIVE_COORDINATES)
    if isinstance(gap_offset, bool) or not isinstance(gap_offset, (int, float, np.floating, np.integer)) \
            or not math.isfinite(float(gap_offset)):
        raise TypeError(f"gap_offset must be a finite real number [m]; got {_shown(gap_offset)}")
    k = None if spring_constant is None else _check_positive_real(spring_constant, "spring_constant", "N/m")
    s = None if invols is None else _check_positive_real(invols, "invols", "m/V")
    if s is not None and k is None:
        raise ValueError(f"invols = {_shown(invols)} m/V needs spring_constant [N/m] to turn deflection into force")
    if drive_coordinate == "base_height" and k is None:
        raise ValueError("drive_coordinate = 'base_height' needs spring_constant [N/m] (the apex is one "
                         "cantilever deflection above the base)")
    raw = raw_recording(time, drive, force, columns)
    t = _as_signal(raw[0], "time")
    h = _as_signal(raw[1], "drive")
    F = _as_signal(raw[2], "force")
    omitted = 0
    if nan_policy == "omit":
        if h.size != t.size or F.size != t.size:
            _check_signal(h, "drive", t.size)
            _check_signal(F, "force", t.size)
        ok = np.isfinite(t) & np.isfinite(h) & np.isfinite(F)
        omitted = int(t.size - ok.sum())
        if omitted:
            t, h, F = t[ok], h[ok], F[ok]
    _check_time(t)
    _check_signal(h, "drive", t.size)
    _check_signal(F, "force", t.size)
    if k is not None:
        deflection = F * s if s is not None else F  # [m]
        F = k * deflection
        _check_signal(F, "force", t.size)
    if drive_coordinate == "piezo_extension":
        h = float(gap_offset) - h + (F / k if k is not None else 0.0)
    elif drive_coordinate == "base_height":
        h = h + F / k + float(gap_offset)
    return t, h, F, omitted
