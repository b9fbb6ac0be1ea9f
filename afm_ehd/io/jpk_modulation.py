r"""JPK force files with modulation segments (microrheology), read without afmformats.

JPK files (``.jpk-force``: one curve; ``.jpk-force-map``, ``.jpk-qi-data``:
a map) are ZIP archives. Each curve is a list of segments
(``segments/<n>/`` in a single-curve file, ``index/<i>/segments/<n>/`` in a
map), each with a Java-properties header ``segment-header.properties`` and
one binary file per channel (``channels/<name>.dat``). The segment's
*style* (``extend``, ``pause``, ``modulation``, ``retract``) and its settings
(number of points, duration; for a modulation its ``frequency`` [Hz],
``amplitude`` [m] and ``start-phase``) are in the segment header of a
single-curve file and in ``shared-data/header.properties``
(``force-segment-header-info.<n>.*``) of a map.

Channel data are big-endian integers or floats; the header says which
(``data.type``: ``short``, ``integer``/``memory-integer``, ``float``,
``double``; ``encoder.type``: signed or unsigned). A raw value ``r``
becomes volts ``V = multiplier r + offset`` (the *encoder* scaling), and
every further *conversion* of the conversion set (``distance`` [m] and
``force`` [N] for the deflection, ``nominal``/``calibrated``/``absolute``
[m] for the heights) is again ``multiplier x + offset`` applied to the
slot named by its ``base-calibration-slot``. In a single-curve file the
channel's encoder and conversions are under ``channel.<name>.`` of the
segment header; in a map under ``lcd-info.<k>.`` of the shared header, with
``channel.<name>.lcd-info.*=<k>`` in the segment header.

Mapping to :class:`~afm_ehd.measurements.ForceCurve` columns (all raw):

==============================  ============================================
JPK                             afm_ehd
==============================  ============================================
style extend                    segment ``approach``
style pause before modulation   ``dwell`` (a pause before the extend:
                                ``approach``; after the retract: ``retract``)
style modulation                ``modulation``, numbered in the raw column
                                ``modulation_index`` (0, 1, ...); pauses
                                between and after them are in the modulation
                                block with index -1
style retract                   ``retract``
measuredHeight (or              ``base_height`` [m], default conversion
capacitiveSensorHeight,         (usually ``nominal``; JPK's heights fall on
strainGaugeHeight, height)      approach like this package's base height)
height (when a sensor exists)   ``base_height_command`` [m]
vDeflection                     ``deflection`` [m] and ``force`` [N]
                                (``distance`` and ``force`` conversions)
duration / num-points           ``time`` [s], from 0 at the first sample,
                                segments end to end
==============================  ============================================

Per modulation segment, ``metadata.extra["modulation"]`` holds a list of
``{"index", "segment", "frequency" [Hz], "amplitude" [m], "start_phase",
"duration" [s], "num_points", "start" [sample], "stop" [sample]}``;
:func:`modulation_segments` returns them with the samples as slices.
Calibration (``spring_constant`` [N/m], ``sensitivity`` [m/V]) comes from
the deflection's conversions unless given; given values recompute the
deflection and the force from the volts.
"""
from __future__ import annotations

import math
import os
import re
import zipfile

import numpy as np

from ..measurements import CurveDataError, CurveMetadata, ForceCurve, ForceMap, UnknownFormatError
from ..measurements.errors import UnsupportedSegmentError
from ..measurements.modulation import ModulationInfo, modulation_segments
from ._jpk import parse_properties

__all__ = ["read_jpk_modulation", "is_jpk_modulation", "modulation_segments", "without_modulation",
           "ModulationInfo", "parse_properties", "JPK_SUFFIXES"]

JPK_SUFFIXES = (".jpk-force", ".jpk-force-map", ".jpk-qi-data")
#: height channels in order of preference for ``base_height``
_HEIGHTS = ("measuredHeight", "capacitiveSensorHeight", "strainGaugeHeight", "height")
_DTYPES = {("short", True): ">i2", ("short", False): ">u2", ("integer", True): ">i4", ("integer", False): ">u4",
           ("memory-integer", True): ">i4", ("memory-integer", False): ">u4", ("float", True): ">f4",
           ("float", False): ">f4", ("double", True): ">f8", ("double", False): ">f8"}
_SEG_RE = re.compile(r"^(?:index/(\d+)/)?segments/(\d+)/segment-header\.properties$")


def without_modulation(curve: ForceCurve) -> ForceCurve:
    """The curve without its modulation block (approach, dwell, retract only), e.g. for force-curve analyses
    that need even sampling within a segment; its metadata keep the modulation list under
    ``extra["removed_modulation"]``."""
    sl = curve.segment_slices().get("modulation")
    if sl is None:
        return curve
    keep = np.ones(len(curve), dtype=bool)
    keep[sl] = False
    cols = {k: curve[k][keep] for k in curve.raw if k != "modulation_index"}
    extra = curve.metadata.extra_dict
    extra["removed_modulation"] = extra.pop("modulation", [])
    from dataclasses import replace

    return ForceCurve(cols, replace(curve.metadata, extra=extra), units=curve.units)


def _float(props, key, default=math.nan):
    v = props.get(key)
    if v is None:
        return default
    try:
        return float(v)
    except ValueError:
        return default


def _listing(zf) -> dict:
    """``{curve index: {segment number: header path}}`` (curve index 0 for a single-curve file)."""
    curves: dict = {}
    for name in zf.namelist():
        m = _SEG_RE.match(name)
        if m:
            i = int(m.group(1)) if m.group(1) is not None else 0
            curves.setdefault(i, {})[int(m.group(2))] = name
    return curves


def _segment_settings(seg_header: dict, shared: dict, n: int) -> dict:
    """Style and settings of segment ``n`` (from its own header, else from the shared header)."""
    out = {}
    for src, prefix in ((seg_header, "force-segment-header."), (shared, f"force-segment-header-info.{n}.")):
        for key in ("settings.style", "settings.segment-settings.frequency", "settings.segment-settings.amplitude",
                    "settings.segment-settings.start-phase"):
            if key not in out and prefix + key in src:
                out[key] = src[prefix + key]
    return {"style": out.get("settings.style", ""),
            "frequency": _float(out, "settings.segment-settings.frequency"),
            "amplitude": _float(out, "settings.segment-settings.amplitude"),
            "start_phase": _float(out, "settings.segment-settings.start-phase", 0.0)}


def _channel_props(seg_header: dict, shared: dict, channel: str) -> dict:
    """The channel's encoder/conversion properties with the prefix removed."""
    lcd = seg_header.get(f"channel.{channel}.lcd-info.*")
    if lcd is not None:
        prefix, src = f"lcd-info.{lcd}.", shared
        props = {k[len(prefix):]: v for k, v in src.items() if k.startswith(prefix)}
        # map layout: the encoder is lcd-info.<k>.encoder.*, the data file in the segment header
        own = f"channel.{channel}."
        props.update({k[len(own):]: v for k, v in seg_header.items() if k.startswith(own)})
        props = {("data." + k if k.startswith("encoder.") else k): v for k, v in props.items()}
        if "data.type" not in props and "type" in props:
            props["data.type"] = props["type"].replace("-data", "")
        return props
    prefix = f"channel.{channel}."
    return {k[len(prefix):]: v for k, v in seg_header.items() if k.startswith(prefix)}


def _raw(zf, base: str, props: dict, channel: str, path: str) -> np.ndarray:
    fname = props.get("data.file.name")
    if fname is None:
        raise UnknownFormatError(path, f"{path}: channel {channel!r} of {base} names no data file", ("jpk_modulation",))
    dtype_name = props.get("data.type", "float").replace("-data", "")
    signed = not props.get("data.encoder.type", "signed").startswith("unsigned")
    dt = _DTYPES.get((dtype_name, signed))
    if dt is None:
        raise UnknownFormatError(path, f"{path}: channel {channel!r} has data type {dtype_name!r}; known: "
                                       f"{sorted({k[0] for k in _DTYPES})}", ("jpk_modulation",))
    raw = np.frombuffer(zf.read(base + fname), dtype=dt).astype(np.float64)
    if dtype_name in ("float", "double") and "data.encoder.scaling.multiplier" not in props:
        return raw  # already in volts (or the base unit)
    mult = _float(props, "data.encoder.scaling.multiplier", 1.0)
    off = _float(props, "data.encoder.scaling.offset", 0.0)
    return mult * raw + off


def _convert(volts: np.ndarray, props: dict, slot: str) -> np.ndarray:
    """Apply the conversion chain from the base slot to ``slot``."""
    base = props.get("conversion-set.conversions.base", "volts")
    chain = []
    s = slot
    while s != base:
        pre = f"conversion-set.conversion.{s}."
        if props.get(pre + "defined", "false") != "true":
            raise KeyError(s)
        chain.append((_float(props, pre + "scaling.multiplier", 1.0), _float(props, pre + "scaling.offset", 0.0)))
        s = props.get(pre + "base-calibration-slot", base)
        if len(chain) > 10:
            raise KeyError(slot)
    out = volts
    for mult, off in reversed(chain):
        out = mult * out + off
    return out


def _height_slot(props: dict) -> str:
    default = props.get("conversion-set.conversions.default")
    for slot in (default, "nominal", "calibrated", "absolute"):
        if slot and props.get(f"conversion-set.conversion.{slot}.defined") == "true":
            return slot
    return props.get("conversion-set.conversions.base", "volts")


def is_jpk_modulation(path) -> bool:
    """True for a JPK archive with at least one segment of style ``modulation``."""
    # the archive's directory through ZipIndex, which keeps only the members asked for: zipfile would hold ~10 kB
    # a curve of a big map (375 MB for a 500 MB QI file) just to say no
    from ._zip_index import ZipIndex

    names = []

    def keep(name):
        if name == "shared-data/header.properties" or (name.startswith("segments/") and _SEG_RE.match(name)):
            names.append(name)
            return len(names) - 1
        return None

    try:
        index = ZipIndex(os.fspath(path), keep)
        try:
            for key, name in enumerate(names):
                text = index.read(key, name).decode("latin-1")
                if name.startswith("shared-data/"):
                    if re.search(r"^force-segment-header-info\.\d+\.settings\.style=modulation\s*$", text, re.M):
                        return True
                elif "settings.style=modulation" in text:
                    return True
        finally:
            index.close()
    except (zipfile.BadZipFile, OSError, KeyError):
        return False
    return False


def read_jpk_modulation(path, *, spring_constant: float | None = None, sensitivity: float | None = None,
                        probe_radius: float | None = None) -> ForceMap:
    """Read a JPK force file or map with its modulation segments.

    Parameters
    ----------
    path : str or path
        ``.jpk-force``, ``.jpk-force-map`` or ``.jpk-qi-data`` file.
    spring_constant : float, optional
        k [N/m]; default: the file's force conversion of the deflection.
    sensitivity : float, optional
        InvOLS [m/V]; default: the file's distance conversion.
    probe_radius : float, optional
        R [m], stored in the metadata.

    Returns
    -------
    ForceMap
        One curve per map index (grid indices and positions from the
        headers when present), segments as in the module notes.

    Raises
    ------
    FileNotFoundError
        No such file.
    UnknownFormatError
        Not a ZIP archive with JPK segments, or a channel layout not known.
    CurveDataError
        A curve without a deflection or height channel, or without calibration.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such JPK file: {path}")
    try:
        zf = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise UnknownFormatError(path, f"{path} is not a JPK file (not a ZIP archive)", ("jpk_modulation",)) from None
    with zf:
        names = set(zf.namelist())
        shared = parse_properties(zf.read("shared-data/header.properties").decode("latin-1")) \
            if "shared-data/header.properties" in names else {}
        top = parse_properties(zf.read("header.properties").decode("latin-1")) if "header.properties" in names else {}
        listing = _listing(zf)
        if not listing:
            raise UnknownFormatError(path, f"{path}: no segments/<n>/segment-header.properties in the archive",
                                     ("jpk_modulation",))
        nx = int(_float(top, "force-scan-map.position-pattern.grid.ilength", 0) or 0)
        ny = int(_float(top, "force-scan-map.position-pattern.grid.jlength", 0) or 0)
        curves = []
        for i in sorted(listing):
            curves.append(_read_curve(zf, path, i, listing[i], shared, top, spring_constant, sensitivity,
                                      probe_radius, (nx, ny)))
    shape = (nx, ny) if nx and ny and all(c.metadata.grid_index is not None for c in curves) else None
    return ForceMap(curves, shape)


def _read_curve(zf, path, i, segs, shared, top, k_user, s_user, radius, grid):
    in_map = any(p.startswith("index/") for p in segs.values())
    root = f"index/{i}/" if in_map else ""
    curve_header = parse_properties(zf.read(root + "header.properties").decode("latin-1")) \
        if in_map and root + "header.properties" in zf.namelist() else top
    cols = {k: [] for k in ("segment", "time", "base_height", "deflection", "force", "modulation_index", "volts")}
    command = []
    mods = []
    t0 = 0.0
    k_file = s_file = None
    state = "before"  # before extend, approach, dwell, modulation, retract
    start = 0
    for n in sorted(segs):
        hp = segs[n]
        base = hp[: -len("segment-header.properties")]
        hdr = parse_properties(zf.read(hp).decode("latin-1"))
        st = _segment_settings(hdr, shared, n)
        npts = int(_float(hdr, "force-segment-header.num-points", 0))
        if npts == 0:
            continue
        duration = _float(hdr, "force-segment-header.duration")
        chans = hdr.get("channels.list", "").split()
        if "vDeflection" not in chans:
            raise CurveDataError(f"{path}[{i}]", "deflection", f"segment {n} has no vDeflection channel "
                                                               f"(has {chans})")
        hname = next((h for h in _HEIGHTS if h in chans), None)
        if hname is None:
            raise CurveDataError(f"{path}[{i}]", "base_height", f"segment {n} has no height channel (has {chans}; "
                                                                f"known {list(_HEIGHTS)})")
        volts, defl, force, hv, height, cmd, k_seg, s_seg = _segment_signals(zf, path, i, n, hdr, shared, base, hname,
                                                                             chans, k_user, s_user)
        if cmd is not None:
            command.append(cmd)
        k_file, s_file = k_file or k_seg, s_file or s_seg
        code, state = _segment_code(st, state, path, i, n)
        style = st["style"]
        size = min(npts, volts.size, hv.size)
        midx = np.full(size, -1.0)
        if style == "modulation":
            midx[:] = len(mods)
            mods.append({"index": len(mods), "segment": n, "frequency": st["frequency"],
                         "amplitude": st["amplitude"], "start_phase": st["start_phase"],
                         "duration": duration, "num_points": size, "start": start, "stop": start + size})
        dt = duration / npts if math.isfinite(duration) and duration > 0 else 1.0
        cols["segment"].append(np.full(size, code, dtype=np.int8))
        cols["time"].append(t0 + dt * np.arange(size))
        cols["base_height"].append(height[:size])
        cols["deflection"].append(defl[:size])
        cols["force"].append(force[:size])
        cols["modulation_index"].append(midx)
        cols["volts"].append(volts[:size])
        t0 += dt * npts
        start += size
    del cols["volts"]
    columns = {k: np.concatenate(v) for k, v in cols.items()}
    if command and sum(c.size for c in command) == columns["segment"].size:
        columns["base_height_command"] = np.concatenate(command)
    pfx = "force-scan-series.header."
    pos = (_float(curve_header, pfx + "position.x"), _float(curve_header, pfx + "position.y"))
    position = pos if all(math.isfinite(p) for p in pos) else None
    grid_index = _grid_index(top, position, grid) if in_map else None
    extra = {"format": "JPK (afm_ehd.io.jpk_modulation)", "modulation": mods}
    if k_file is not None:
        extra["file_spring_constant"] = k_file
    if s_file is not None:
        extra["file_sensitivity"] = s_file
    meta = CurveMetadata(spring_constant=k_user if k_user is not None else k_file,
                         sensitivity=s_user if s_user is not None else s_file, probe_radius=radius,
                         source_file=os.path.basename(path), index=i, position=position, grid_index=grid_index,
                         extra=extra)
    return ForceCurve(columns, meta)


def _segment_signals(zf, path, i, n, hdr, shared, base, hname, chans, k_user, s_user):
    """Segment ``n``'s deflection [V, m], force [N], height (raw and [m]), the command height [m] (or None)
    and the calibration its conversions carry (spring constant, sensitivity; None where absent)."""
    dprops = _channel_props(hdr, shared, "vDeflection")
    volts = _raw(zf, base, dprops, "vDeflection", path)
    try:
        s_seg = _float(dprops, "conversion-set.conversion.distance.scaling.multiplier") \
            if dprops.get("conversion-set.conversion.distance.defined") == "true" else None
        k_seg = _float(dprops, "conversion-set.conversion.force.scaling.multiplier") \
            if dprops.get("conversion-set.conversion.force.defined") == "true" else None
    except ValueError:
        s_seg = k_seg = None
    sens = s_user if s_user is not None else s_seg
    k = k_user if k_user is not None else k_seg
    if sens is None or k is None:
        raise CurveDataError(f"{path}[{i}]", "spring_constant" if k is None else "sensitivity",
                             "not in the file's deflection conversions; pass spring_constant= and sensitivity=")
    if s_user is None and k_user is None:
        defl = _convert(volts, dprops, "distance")
        force = _convert(volts, dprops, "force")
    else:
        # the file's distance offset (usually 0) is kept; the user's calibration replaces the multipliers
        off = _float(dprops, "conversion-set.conversion.distance.scaling.offset", 0.0)
        defl = sens * volts + off
        force = k * defl
    hprops = _channel_props(hdr, shared, hname)
    hv = _raw(zf, base, hprops, hname, path)
    height = _convert(hv, hprops, _height_slot(hprops))
    command = None
    if hname != "height" and "height" in chans:
        pprops = _channel_props(hdr, shared, "height")
        command = _convert(_raw(zf, base, pprops, "height", path), pprops, _height_slot(pprops))
    return volts, defl, force, hv, height, command, k_seg, s_seg


def _segment_code(st, state, path, i, n):
    """Segment code of segment ``n`` (0 approach, 1 dwell, 2 retract, 3 modulation) and the state after it;
    a modulation after the retract, or without frequency or amplitude, is refused."""
    style = st["style"]
    if style == "extend":
        code, state = 0, "approach"
    elif style == "retract":
        code, state = 2, "retract"
    elif style == "modulation":
        if state == "retract":
            raise CurveDataError(f"{path}[{i}]", "segment", f"modulation segment {n} after the retract "
                                                            "is not supported")
        missing = [k for k in ("frequency", "amplitude") if not math.isfinite(st[k])]
        if missing:  # a sinusoid is known only from its header: without it the segment is no measurement
            raise UnsupportedSegmentError(
                f"{os.path.basename(str(path))}[{i}]", f"{n} (modulation)",
                f"modulation segment {n} has no {' or '.join(missing)} in its header "
                f"(settings.segment-settings.{missing[0]}): it cannot be analysed as an oscillation", path=path)
        code, state = 3, "modulation"
    else:  # pause and anything else at constant height
        code = {"before": 0, "approach": 1, "dwell": 1, "modulation": 3, "retract": 2}[state]
        if state == "approach":
            state = "dwell"
    return code, state


def _grid_index(top, position, grid):
    """(i, j) of a map curve from its position (maps may be scanned back and forth): its cell of the grid of
    ulength x vlength about the centre, or None without a grid or position."""
    if not (grid[0] and grid[1] and position is not None):
        return None
    g = "force-scan-map.position-pattern.grid."
    ij = []
    for p, centre, length, n in ((position[0], "xcenter", "ulength", grid[0]),
                                 (position[1], "ycenter", "vlength", grid[1])):
        c0, ln = _float(top, g + centre), _float(top, g + length)
        if not (math.isfinite(c0) and math.isfinite(ln) and ln > 0):
            return None
        ij.append(min(n - 1, max(0, int(math.floor((p - (c0 - 0.5 * ln)) / (ln / n))))))
    return tuple(ij)

def _register() -> None:
    """Add the reader to :data:`afm_ehd.io.registry.CURVE_FORMATS` (detected by content, before afmformats)."""
    from .registry import CURVE_FORMATS, CurveFormat

    CURVE_FORMATS.setdefault("jpk_modulation", CurveFormat(
        "jpk_modulation", JPK_SUFFIXES, read_jpk_modulation, None, is_jpk_modulation,
        "JPK files with modulation (microrheology) segments, read by afm_ehd itself"))


_register()
