"""Instrument files through the optional package ``afmformats`` (extra ``[formats]``).

Formats: JPK (.jpk-force, .jpk-force-map, .jpk-qi-data, .jpk-qi-series),
Igor binary waves from Asylum instruments (.ibw), AFM Workshop CSV (.csv),
NT-MDT text exports (.txt), and the other force-distance formats afmformats
knows.

Column mapping (afmformats -> afm_ehd, all raw, values copied unchanged):

=====================  ===========================  ==============================
afmformats             afm_ehd                      note
=====================  ===========================  ==============================
``height (measured)``  ``base_height`` [m]          the piezo sensor (closed loop)
``height (piezo)``     ``base_height`` [m]          only when no sensor height;
                       or ``base_height_command``   otherwise kept alongside
``force``              ``force`` [N]                repulsive positive
``time``               ``time`` [s]                 when the file has it
``segment``            ``segment``                  by the file's modality:
                                                    force-distance 0 / 1 ->
                                                    approach / retract;
                                                    creep-compliance 0 / 1 / 2
                                                    -> approach / dwell /
                                                    retract; stress-relaxation
                                                    0 + 1 / 2 / 3 -> approach /
                                                    dwell / retract
=====================  ===========================  ==============================

afmformats' heights decrease on approach and its force is repulsive
positive, which are this package's conventions too, so nothing is flipped.
Some files (e.g. some Igor exports) hold approach and retract in one
segment; the reader then splits at the lowest base height and records that
in ``metadata.extra["segments"]``.

Files without calibration (AFM Workshop, NT-MDT) need ``spring_constant``
and ``sensitivity``; afmformats then computes the force from them.
"""
from __future__ import annotations

import math
import os

import numpy as np

from ..measurements import SEGMENT_NAMES, CurveDataError, CurveMetadata, ForceCurve, ForceMap, OptionalDependencyError

__all__ = ["read_afmformats", "afmformats_suffixes"]

_EXTRA_KEYS = ("date", "time", "instrument", "software", "software version", "curve id", "session id",
               "setpoint", "imaging mode", "format", "rate approach", "rate retract", "z range", "duration",
               "feedback mode")


#: afmformats' segment numbers -> afm_ehd segment codes (0 approach, 1 dwell, 2 retract), by imaging modality.
#: Stress-relaxation files begin with a short constant-height segment before the approach; it is part of the
#: approach here (the base does not move back, and its force is baseline).
_SEGMENTS = {
    "force-distance": (0, 2),
    "creep-compliance": (0, 1, 2),
    "stress-relaxation": (0, 0, 1, 2),
}


def _import():
    try:
        import afmformats
    except ImportError:
        raise OptionalDependencyError("afmformats", "formats", "reading instrument files (JPK, Igor, AFM Workshop, "
                                                              "NT-MDT)") from None
    return afmformats


def afmformats_suffixes() -> tuple:
    """File suffixes afmformats reads (empty when it is not installed)."""
    try:
        afmformats = _import()
    except ImportError:
        return ()
    return tuple(afmformats.formats.formats_by_suffix)


def _json_value(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if v is None or isinstance(v, str):
        return v
    return str(v)


def _curve(data, path, index, user_meta) -> ForceCurve:
    md = data.metadata
    name = f"{os.path.basename(path)}[{index}]"
    cols = {}
    if "height (measured)" in data.columns:
        cols["base_height"] = data["height (measured)"]
        if "height (piezo)" in data.columns:
            cols["base_height_command"] = data["height (piezo)"]
    elif "height (piezo)" in data.columns:
        cols["base_height"] = data["height (piezo)"]
    else:
        raise CurveDataError(name, "base_height", f"afmformats gives no height column (has {data.columns})")
    if "force" not in data.columns:
        raise CurveDataError(name, "force", f"afmformats gives no force column (has {data.columns})")
    cols["force"] = data["force"]
    if "time" in data.columns:
        cols["time"] = data["time"]
    seg = np.asarray(data["segment"]).astype(np.int64)
    extra = {k: _json_value(md[k]) for k in _EXTRA_KEYS if k in md}
    extra["segments"] = "from the file"
    if np.all(seg == 0):
        z = np.asarray(cols["base_height"], dtype=float)
        turn = int(np.argmin(z))
        if 0 < turn < z.size - 1 and z[-1] - z[turn] > 0.02 * np.ptp(z):
            seg = np.where(np.arange(z.size) <= turn, 0, 1)
            extra["segments"] = f"split at the lowest base height (sample {turn}): the file gives one segment"
    modality = getattr(data, "modality", "force-distance")
    mapping = _SEGMENTS.get(modality)
    if mapping is None or (seg.size and seg.max() >= len(mapping)):
        raise CurveDataError(name, "segment", f"afmformats gives segments {sorted(set(seg.tolist()))} for the "
                                              f"modality {modality!r}; this reader maps "
                                              + "; ".join(f"{m}: {len(v)} segments" for m, v in _SEGMENTS.items()))
    cols["segment"] = np.asarray(mapping, dtype=np.int8)[seg]
    if modality != "force-distance":
        extra["segments"] = f"{modality}: afmformats segments " + ", ".join(
            f"{i} -> {SEGMENT_NAMES[c]}" for i, c in enumerate(mapping))
    gx, gy = md.get("grid index x"), md.get("grid index y")
    px, py = md.get("position x"), md.get("position y")
    meta = CurveMetadata(
        spring_constant=md.get("spring constant"), sensitivity=md.get("sensitivity"),
        approach_speed=md.get("speed approach") or None, retract_speed=md.get("speed retract") or None,
        source_file=os.path.basename(path), index=index,
        position=(px, py) if px is not None and py is not None else None,
        grid_index=(gx, gy) if gx is not None and gy is not None else None,
        extra=extra, **user_meta)
    return ForceCurve(cols, meta)


def read_afmformats(path, *, spring_constant=None, sensitivity=None, probe_radius=None, medium=None,
                    temperature=None) -> ForceMap:
    """Read the force-distance curves of an instrument file with afmformats.

    Parameters
    ----------
    path : str or path
        The file.
    spring_constant : float, optional
        k [N/m]; overrides the file's value (needed for AFM Workshop and
        NT-MDT files, which do not store it).
    sensitivity : float, optional
        Deflection sensitivity (InvOLS) [m/V]; overrides the file's value
        (needed for AFM Workshop and NT-MDT files).
    probe_radius : float, optional
        Probe radius [m] (instrument files rarely hold it).
    medium : str, optional
        The liquid.
    temperature : float, optional
        Temperature [K].

    Returns
    -------
    ForceMap
        One curve per force-distance curve in the file; the grid shape for
        force maps and QI data.

    Raises
    ------
    OptionalDependencyError
        afmformats is not installed (``pip install "afm_ehd[formats]"``).
    CurveDataError
        The file lacks the spring constant or sensitivity and none was given,
        or a column the package needs.
    """
    afmformats = _import()
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such file: {path}")
    override = {}
    if spring_constant is not None:
        override["spring constant"] = float(spring_constant)
    if sensitivity is not None:
        override["sensitivity"] = float(sensitivity)
    try:
        # every modality: asking for "force-distance" would make afmformats skip creep-compliance and
        # stress-relaxation curves without a word
        group = afmformats.load_data(path, meta_override=override)
    except afmformats.errors.MissingMetaDataError as exc:
        raise CurveDataError(f"{os.path.basename(path)}[*]", "spring_constant/sensitivity",
                             f"the file does not store them ({exc}); pass spring_constant= [N/m] and "
                             "sensitivity= [m/V] to read_curves") from None
    user = {"probe_radius": probe_radius, "medium": medium, "temperature": temperature}
    curves = [_curve(d, path, i, user) for i, d in enumerate(group)]
    shape = None
    if curves:
        md = group[0].metadata
        if md.get("grid shape x") and md.get("grid shape y"):
            shape = (int(md["grid shape x"]), int(md["grid shape y"]))
    return ForceMap(curves, shape)
