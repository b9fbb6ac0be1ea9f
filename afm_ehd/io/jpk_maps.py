r"""JPK force maps and QI data read curve by curve, without holding the map in memory (``read_curves(path, lazy=True)``).

A JPK map (``.jpk-force-map``, ``.jpk-qi-data``, ``.jpk-qi-series``) is a ZIP
archive with one folder per curve, ``index/<i>/``: its header
(``header.properties``), and per segment ``segments/<n>/`` a header
(``segment-header.properties``) and one file per channel
(``channels/<name>.dat``, big-endian integers). Channel encodings and
conversions, and the segments' settings, are in
``shared-data/header.properties`` (``lcd-info.<k>.*``,
``force-segment-header-info.<k>.*``), which a segment header names with
``channel.<name>.lcd-info.*=<k>`` and ``force-segment-header.force-segment-header-info.*=<k>``.
A single curve (``.jpk-force``) has the same segments at the top.

:func:`read_jpk_lazy` opens the archive (its central directory only) and
returns a :class:`~afm_ehd.measurements.ForceMap` whose curves are read from
the archive on access (``fmap[i]``, iteration): one curve's headers and
channels at a time, so memory stays that of one curve whatever the size of
the file (plus the archive's directory, ~0.3 kB a curve).

The curves are those of the eager reader (:func:`read_afmformats`, through
afmformats) bit for bit, arrays and metadata: this module follows
afmformats' JPK recipe (afmformats 0.18, ``formats/fmt_jpk``) step by step --
the headers of a segment merged as afmformats merges them (curve header,
segment header, the shared entries its ``.*`` keys point to, then the file's
top header; numbers parsed as floats, NaN dropped), raw counts scaled by the
encoder and then by each conversion in the same order of floating-point
operations, heights from the ``nominal`` slot of the first of
``capacitiveSensorHeight`` / ``measuredHeight`` / ``strainGaugeHeight``
present, the piezo height from the ``calibrated`` slot of ``height``, time
as ``linspace`` per segment, and the metadata afmformats derives (speeds,
rates, setpoint, curve id, date and time, grid index from the position).
The curve is then built by the same function as the eager read's
(``afmformats_reader._curve``), with the same checks. afmformats is not
needed. ``tests/test_jpk_maps.py`` compares the two on the real QI file of
``tests/data`` and on bigger maps made from it.

Why not through afmformats: it keeps every curve's metadata from the start
and, for maps, searches the archive's whole file list for every segment and
channel it reads (time quadratic in the number of curves: 49 s CPU for a
1000-curve, 13 MB QI map; see docs/benchmarks.md).
"""
from __future__ import annotations

import os
import re
import zipfile
from array import array

import numpy as np

from ..measurements import CurveDataError, ForceMap
from ..measurements.forcemap import LazyCurves
from ._jpk import parse_properties
from ._zip_index import ZipIndex

__all__ = ["read_jpk_lazy", "JpkCurves"]

_MEMBER = re.compile(r"^(?:index/(\d+)/)?(?:(header\.properties)|segments/(\d+)/(?:(segment-header\.properties)|"
                     r"channels/([^/]+)))$")

#: afmformats' columns -> JPK channels (``jpk_data.JPK_COLUMNS``), calibration slot, unit
_COLUMNS = {"force": (("vDeflection",), "force", "N"),
            "height (measured)": (("strainGaugeHeight", "capacitiveSensorHeight", "measuredHeight"), "nominal", "m"),
            "height (piezo)": (("height", "head-height"), "calibrated", "m")}
_CHANNELS = frozenset(ch for chs, _, _ in _COLUMNS.values() for ch in chs)
_DTYPES = {"signedshort": ">i2", "unsignedshort": ">u2", "signedinteger": ">i4", "unsignedinteger": ">u4",
           "signedlong": ">i8"}

#: afmformats' ``jpk_meta_primary.json`` and ``jpk_meta_secondary.json`` (metadata key -> header keys, first found)
_MAPS = ("force-scan-map", "force-scan-series", "quantitative-imaging-map", "quantitative-imaging-series")
_PRIMARY = {
    "sensitivity": ("channel.vDeflection.conversion-set.conversion.distance.scaling.multiplier",),
    "spring constant": ("channel.vDeflection.conversion-set.conversion.force.scaling.multiplier",),
    "feedback mode": ("force-segment-header.settings.feedback-mode.name",),
    "duration": ("force-segment-header.duration",),
    "point count": ("force-segment-header.num-points",),
    "session id": ("force-segment-header.approach-id",),
    **{f"grid {what} {ax}": tuple(f"{m}.position-pattern.grid.{key}" for m in _MAPS)
       for what, keys in (("center", ("xcenter", "ycenter")), ("shape", ("ilength", "jlength")),
                          ("size", ("ulength", "vlength"))) for ax, key in zip("xy", keys)},
    "instrument": tuple(f"{m}.description.instrument" for m in _MAPS),
    "position x": tuple(f"{m}.header.position.x" for m in _MAPS),
    "position y": tuple(f"{m}.header.position.y" for m in _MAPS),
    "software version": tuple(f"{m}.description.source-software" for m in _MAPS),
}
_SECONDARY = {
    "curve type": ("force-segment-header.settings.style",),
    "position index": tuple(f"{m}.header.position-index" for m in _MAPS),
    "segment duration": ("force-segment-header.settings.segment-settings.duration",),
    "segment pause type": ("force-segment-header.settings.segment-settings.type",),
    "setpoint [V]": ("force-segment-header.settings.segment-settings.setpoint",),
    "time stamp": ("force-segment-header.time-stamp",),
    "z end": ("force-segment-header.settings.segment-settings.z-end",),
    "z start": ("force-segment-header.settings.segment-settings.z-start",),
}
_INT_KEYS = ("grid shape x", "grid shape y", "grid index x", "grid index y", "point count")
_STR_KEYS = ("feedback mode", "session id", "instrument", "software version", "software", "imaging mode", "curve id",
             "date", "time", "format")
_FEEDBACK = ("contact", "force-modulation")
_CURSEG = {"extend": "approach", "pause": "intermediate", "retract": "retract"}


#: a NaN in a header: afmformats drops the key (after merging the headers)
_NAN = object()


def _floats(props: dict) -> dict:
    """``props`` with every value ``float()`` reads as a float (NaN as :data:`_NAN`), the others as they are."""
    out = {}
    for key, value in props.items():
        try:
            f = float(value)
        except ValueError:
            out[key] = value
        else:
            out[key] = _NAN if f != f else f
    return out


def _fint(value):
    # afmformats.parse_funcs.fint
    if isinstance(value, str):
        low = value.lower()
        return 0 if low == "false" else 1 if low == "true" else int(float(low))
    return int(float(value))


def _parse_time(text: str) -> str:
    # afmformats.meta.parse_time: "HH:MM:SS.S", trailing zeros of the fraction dropped
    text = text.replace("\\", "")
    if text.count(" "):
        text, ap = text.split()
        if ap == "PM":
            parts = text.split(":")
            parts[0] = str(int(parts[0]) + 12)
            text = ":".join(parts)
    hh, mm, ss = text.split(":")
    if ss.count("."):
        ss0, ss1 = ss.split(".")
        ss1 = ("." + ss1).rstrip(".0")
    else:
        ss0, ss1 = ss, ""
    return ":".join([f"{int(hh):02d}", f"{int(mm):02d}", f"{int(ss0):02d}" + ss1])


def _grid_index(pos, size, center, npx):
    # afmformats.meta.MetaData._convert_position_to_index
    x, dx = np.linspace(center - size / 2, center + size / 2, npx, endpoint=False, retstep=True)
    x += dx / 2
    return np.nanargmin(np.abs(x - pos))


class _Meta(dict):
    """afmformats' ``MetaData`` for the keys the JPK recipe sets: values parsed by key, NaN dropped, grid index
    completed from the position once the grid is known."""

    def __setitem__(self, key, value):
        if key == "time":
            value = _parse_time(value)
        if isinstance(value, float) and np.isnan(value):
            return
        if key in _INT_KEYS or key == "enum":
            value = _fint(value)
        elif key in _STR_KEYS:
            if key == "feedback mode" and value not in _FEEDBACK:
                raise ValueError(f"Invalid value '{value}', must be in {list(_FEEDBACK)}!")
            value = str(value)
        else:
            value = float(value)
        super().__setitem__(key, value)
        for ax in "xy":
            if f"grid index {ax}" not in self and all(f"{k} {ax}" in self for k in ("grid center", "grid shape",
                                                                                     "grid size", "position")):
                super().__setitem__(f"grid index {ax}", _grid_index(self[f"position {ax}"], self[f"grid size {ax}"],
                                                                    self[f"grid center {ax}"],
                                                                    self[f"grid shape {ax}"]))

    def update(self, other):
        for k, v in other.items():
            self[k] = v


class _Data:
    """What ``afmformats_reader._curve`` needs of an afmformats curve: ``columns``, ``[column]``, ``metadata``,
    ``modality``."""

    columns = ["force", "height (measured)", "height (piezo)", "segment", "time"]

    def __init__(self, columns, metadata, modality):
        self._columns, self.metadata, self.modality = columns, metadata, modality

    def __getitem__(self, key):
        value = self._columns[key]
        if isinstance(value, Exception):
            raise value
        return value


class JpkCurves:
    """The curves of a JPK archive, read one at a time (``reader(i) -> ForceCurve``); holds the archive open.

    Parameters
    ----------
    path : str
        The file.
    spring_constant, sensitivity : float, optional
        Override the file's calibration (as afmformats' ``meta_override``:
        the force and deflection are recomputed from the volts).
    probe_radius, medium, temperature : optional
        Stored in each curve's metadata.
    """

    def __init__(self, path, *, spring_constant=None, sensitivity=None, probe_radius=None, medium=None,
                 temperature=None):
        self.path = os.fspath(path)
        self._user = {"probe_radius": probe_radius, "medium": medium, "temperature": temperature}
        self._override = {}
        if spring_constant is not None:
            self._override["spring constant"] = float(spring_constant)
        if sensitivity is not None:
            self._override["sensitivity"] = float(sensitivity)
        self._files: dict = {}  # channel file name -> its number in the member keys
        self._index = ZipIndex(self.path, self._key)
        # the curves from the member keys (sorted: by curve number, segment, file): per curve its number in the
        # archive and its layout, per segment (in order) its channel files (sorted) -- layouts shared by curves
        names = {v: k for k, v in self._files.items()}
        layouts: dict = {}
        self._numbers, self._layout_of, self._layouts = array("q"), array("l"), []
        self.indexed = False
        current, segs = None, {}

        def done():
            if current is not None and segs:
                layout = tuple((n, tuple(sorted(f))) for n, f in sorted(segs.items()))
                if layout not in layouts:
                    layouts[layout] = len(self._layouts)
                    self._layouts.append(layout)
                self._numbers.append(current)
                self._layout_of.append(layouts[layout])

        keys = self._index._keys
        for key in (k for start in range(0, keys.size, 65536) for k in keys[start:start + 65536].tolist()):
            if key < 0:
                continue
            number, seg, file = key >> 24, ((key >> 12) & 0xFFF) - 1, (key & 0xFFF) - 1
            if number != current:
                done()
                current, segs = number, {}
            if seg >= 0 and file == -1:
                segs.setdefault(seg, [])
            elif seg >= 0:
                segs.setdefault(seg, []).append(names[file])
        done()
        self.indexed = self._indexed
        self._general = self._props("header.properties")
        shared = self._props("shared-data/header.properties", missing_ok=True)
        # the shared entries a ".*" key points to: (mediator, number) -> [(rest of the key, value)], sorted keys
        self._shared: dict = {}
        for key in sorted(shared):
            parts = key.split(".")
            if len(parts) > 2:
                self._shared.setdefault((parts[0], parts[1]), []).append((".".join(parts[2:]),
                                                                          _floats({0: shared[key]})[0]))
        self._general_conv = _floats(self._general)
        self.format = "JPK Instruments ({})".format("binary FD data" if self.path.lower().endswith(".jpk-force")
                                                   else "binary QMap data")
        self.modality = None
        if len(self):
            # segments no modality has (modulation, ...): refused naming the segment, as by the eager read
            from .afmformats_reader import _check_layout

            number, segs = self.curve(0)
            header = self._curve_header(number)
            _check_layout(self.path, {"segments": [
                {"number": n, "style": self._segment_props(number, n, header).get("force-segment-header.settings.style")}
                for n, _ in segs]})
            self.modality = self._imaging_mode()

    # -- the archive --------------------------------------------------------------------------------------------
    _indexed = False

    def _key(self, name):
        """The member key of ``name`` (None: a member this reader does not read)."""
        if name == "header.properties":
            return -1
        if name == "shared-data/header.properties":
            return -2
        m = _MEMBER.match(name)
        if m is None:
            return None
        number, head, seg, seg_head, file = m.groups()
        if number is not None:
            self._indexed = True
        number = int(number) if number is not None else 0
        if head is not None:
            return number << 24
        if seg_head is not None:
            return (number << 24) | ((int(seg) + 1) << 12)
        if file.split(".")[0] not in _CHANNELS:
            return None  # a channel no column is read from (e.g. smoothedMeasuredHeight)
        fid = self._files.setdefault(file, len(self._files))
        if fid >= 0xFFE or int(seg) >= 0xFFE:
            raise ValueError(f"{name}: more than 4094 segments or channel files in a curve")
        return (number << 24) | ((int(seg) + 1) << 12) | (fid + 1)

    def _read(self, name) -> bytes:
        key = self._key(name) if not name.endswith(".dat") or name.rsplit("/", 1)[-1] in self._files else None
        if key is None:
            raise KeyError(f"no member {name} in the archive")
        return self._index.read(key, name)

    def close(self) -> None:
        """Close the file (it is opened again on the next access)."""
        self._index.close()

    def _props(self, name, missing_ok=False) -> dict:
        try:
            text = self._read(name)
        except KeyError:
            if missing_ok:
                return {}
            raise
        return parse_properties(text.decode("latin-1"))

    def __len__(self) -> int:
        return len(self._numbers)

    def curve(self, i):
        """Number in the archive and layout (per segment: number, channel files) of curve ``i`` (file order)."""
        return self._numbers[i], self._layouts[self._layout_of[i]]

    # -- afmformats' recipe ---------------------------------------------------------------------------------------
    def _root(self, number) -> str:
        return f"index/{number}/" if self.indexed else ""

    def _segment_props(self, number, segment, curve_header) -> dict:
        # JPKReader._get_index_segment_properties: curve header, segment header, the shared entries its ".*" keys
        # point to, top header; then numbers as floats, NaN dropped; then the calibration given by the user. The
        # float conversion is done per source here (the curve's and the top header's once), which gives the same.
        curve_raw, curve_conv = curve_header
        seg_raw = self._props(f"{self._root(number)}segments/{segment}/segment-header.properties")
        raw = {**curve_raw, **seg_raw}
        prop = {**curve_conv, **_floats(seg_raw)}
        for key in sorted(raw):
            if key.count(".*"):
                mediator = ".".join(key.split(".")[-2:-1])
                head = key.rsplit(".", 2)[0]
                for var, value in self._shared.get((mediator, raw[key]), ()):
                    prop[f"{head}.{var}"] = value
        prop.update(self._general_conv)
        for key in [k for k, v in prop.items() if v is _NAN]:
            del prop[key]
        for key, slot, base, unit in (("spring constant", "force", "distance", "N"),
                                      ("sensitivity", "distance", "volts", "m")):
            if key in self._override:
                conv = f"channel.vDeflection.conversion-set.conversion.{slot}"
                prop[f"{conv}.scaling.multiplier"] = self._override[key]
                prop[f"{conv}.scaling.offset"] = 0
                prop[f"{conv}.scaling.unit"] = unit
                prop[f"{conv}.base-calibration-slot"] = base
        return prop

    def _curve_header(self, number):
        raw = self._props(f"{self._root(number)}header.properties") if self.indexed else self._general
        return raw, _floats(raw)

    @staticmethod
    def _lookup(prop, recipe) -> dict:
        out = {}
        for key, variants in recipe.items():
            for v in variants:
                if v in prop:
                    out[key] = prop[v]
                    break
        return out

    def _imaging_mode(self) -> str:
        # JPKReader.get_imaging_mode: from the first curve's segments
        number, segs = self.curve(0)
        n = len(segs)
        if n == 2:
            return "force-distance"
        header = self._curve_header(number)
        if n in (3, 4):
            want = {3: ("creep-compliance", "constant-force-pause"), 4: ("stress-relaxation", "constant-height-pause")}
            im = self._lookup(self._segment_props(number, segs[n - 2][0], header), _SECONDARY)
            if im.get("curve type") != "pause":
                raise ValueError(f"Segment {n - 2} must be of type 'pause'!")
            if im.get("segment pause type") != want[n][1]:
                raise ValueError(f"Unexpected pause type '{im.get('segment pause type')}'!")
            return want[n][0]
        raise ValueError(f"Unexpected number of segments: {n}!")

    def _segment_meta(self, number, prop, name) -> _Meta:
        # JPKReader.get_metadata(index, segment)
        md = _Meta()
        for key, value in self._lookup(prop, _PRIMARY).items():
            md[key] = value
        missing = [k for k in ("spring constant", "sensitivity") if k not in md]
        if missing:
            raise CurveDataError(name, "spring_constant/sensitivity", f"the file does not store them (missing: "
                                 f"{missing}); pass spring_constant= [N/m] and sensitivity= [m/V] to read_curves", path=self.path)
        md["software"] = "JPK"
        md["enum"] = number
        im = self._lookup(prop, _SECONDARY)
        curseg = _CURSEG[im["curve type"]]
        if curseg in ("approach", "retract"):
            md[f"rate {curseg}"] = md["point count"] / im["segment duration"]
            md[f"speed {curseg}"] = abs(im["z start"] - im["z end"]) / im["segment duration"]
        md[f"duration {curseg}"] = im["segment duration"]
        md["imaging mode"] = self.modality
        session = dict.get(md, "session id") or "_".join(t for t in (md.get("date", ""), md.get("time", "")) if t)
        md["curve id"] = "{}:{:g}".format(session, im["position index"])
        if "setpoint [V]" in im:
            md["setpoint"] = im["setpoint [V]"] * md["spring constant"] * md["sensitivity"]
        if curseg == "approach":
            md["date"], md["time"], _ = im["time stamp"].split()
        for key in _INT_KEYS:
            if key in md:
                md[key] = int(round(md[key]))
        md.update(self._override)
        return md

    @staticmethod
    def _channel(raw, name, prop, slot, unit):
        # jpk_data.load_dat_raw and load_dat_unit, in their order of operations
        def get(*keys):
            for k in keys:
                if k in prop:
                    return prop[k]
            raise KeyError(f"no {keys[0]} in the headers")

        mult = get(f"channel.{name}.data.encoder.scaling.multiplier", f"channel.{name}.encoder.scaling.multiplier")
        off = get(f"channel.{name}.data.encoder.scaling.offset", f"channel.{name}.encoder.scaling.offset")
        enc = get(f"channel.{name}.data.encoder.type", f"channel.{name}.encoder.type")
        if enc not in _DTYPES:
            raise ValueError(f"channel {name} has encoder type {enc!r}; known: {sorted(_DTYPES)}")
        data = np.frombuffer(raw, dtype=np.dtype(_DTYPES[enc])) * mult + off
        conv = f"channel.{name}.conversion-set"
        base = prop[f"{conv}.conversions.base"]
        chain, cur = [], slot
        while cur != base:
            chain.append((prop[f"{conv}.conversion.{cur}.scaling.multiplier"],
                          prop[f"{conv}.conversion.{cur}.scaling.offset"]))
            cur = prop[f"{conv}.conversion.{cur}.base-calibration-slot"]
            if len(chain) > 16:
                raise ValueError(f"channel {name}: the conversions of slot {slot!r} form a loop")
        for c in chain[::-1]:
            data[:] = c[0] * data[:] + c[1]
        got = (prop[f"channel.{name}.data.encoder.scaling.unit.unit"] if base == slot
               else get(f"{conv}.conversion.{slot}.scaling.unit", f"{conv}.conversion.{slot}.scaling.unit.unit"))
        if got != unit:
            raise ValueError(f"channel {name}, slot {slot}: unit {got!r}, expected {unit!r}")
        return data

    def data(self, i) -> _Data:
        """Curve ``i`` as afmformats would give it (columns and metadata), read from the archive now."""
        number, segs = self.curve(i)
        root = self._root(number)
        header = self._curve_header(number)
        props = [self._segment_props(number, s, header) for s, _ in segs]
        name = f"{os.path.basename(self.path)}[{i}]"
        metas = [self._segment_meta(number, p, name) for p in props]
        columns = {}
        for column, (channels, slot, unit) in _COLUMNS.items():
            parts = []
            try:
                for (s, files), prop in zip(segs, props):
                    # the first channel file (in sorted order) that is one of the column's channels
                    file = next((f for f in files if f.split(".")[0] in channels), None)
                    if file is None:
                        raise KeyError(f"segment {s} has no channel {' or '.join(channels)}")
                    raw = self._read(f"{root}segments/{s}/channels/{file}")
                    parts.append(self._channel(raw, file.split(".")[0], prop, slot, unit))
            except (KeyError, ValueError) as exc:
                columns[column] = exc
                continue
            columns[column] = np.concatenate(parts)
        times, start = [], 0
        for md in metas:
            times.append(np.linspace(start, start + md["duration"], md["point count"], endpoint=False))
            start += md["duration"]
        columns["time"] = np.concatenate(times)
        columns["segment"] = np.concatenate([np.ones(md["point count"], dtype=np.uint8) * s
                                             for (s, _), md in zip(segs, metas)])
        # JPKReader.get_metadata(index): the segments' metadata merged from the last, durations and counts summed
        md = _Meta()
        for seg in metas[::-1]:
            seg = _Meta(seg)
            if "duration" in md:
                md["duration"] += seg.pop("duration")
            if "point count" in md:
                md["point count"] += seg.pop("point count")
            md.update(seg)
        if not isinstance(columns["height (piezo)"], Exception):
            md["z range"] = float(np.ptp(columns["height (piezo)"]))
        md["format"] = self.format
        return _Data(columns, md, self.modality)

    def __call__(self, i):
        from .afmformats_reader import _curve, _quote

        name = f"{os.path.basename(self.path)}[{i}]"
        try:
            curve = _curve(self.data(i), self.path, i, self._user)
        except CurveDataError as exc:
            if exc.path is None:
                exc.path = self.path
            raise
        except (KeyError, ValueError, TypeError, IndexError, EOFError, OSError, zipfile.BadZipFile) as exc:
            if isinstance(exc, (FileNotFoundError, PermissionError)):
                raise
            raise CurveDataError(name, "file", f"cannot be read as a JPK curve ({_quote(exc)}): the file is truncated, "
                                               "damaged or of a variant this reader does not know",
                                 path=self.path) from None
        return curve


def read_jpk_lazy(path, *, spring_constant=None, sensitivity=None, probe_radius=None, medium=None,
                  temperature=None) -> ForceMap:
    """A JPK file as a :class:`ForceMap` whose curves are read from the archive on access.

    Parameters and the curves are those of :func:`afm_ehd.io.afmformats_reader.read_afmformats`
    (bit for bit); see the module notes.

    Returns
    -------
    ForceMap
        ``fmap.lazy`` is True; ``fmap[i]`` and iteration read a curve at a
        time; ``fmap.shape`` is the map's grid.

    Raises
    ------
    CurveDataError
        At opening: not a complete ZIP archive, no curve in it, segments this
        package does not analyse (:class:`UnsupportedSegmentError`). On
        access: a curve that cannot be read or fails its checks (naming it).
    """
    from .afmformats_reader import _quote

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such file: {path}")
    whole = f"{os.path.basename(path)}[*]"
    if os.path.getsize(path) == 0:
        raise CurveDataError(whole, "file", "the file is empty (0 bytes)", path=path)
    try:
        reader = JpkCurves(path, spring_constant=spring_constant, sensitivity=sensitivity, probe_radius=probe_radius,
                           medium=medium, temperature=temperature)
    except zipfile.BadZipFile as exc:
        raise CurveDataError(whole, "file", f"not a readable ZIP archive ({exc}), which JPK files are: the file is "
                                            "truncated or damaged", path=path) from None
    except (KeyError, ValueError, EOFError) as exc:
        if isinstance(exc, CurveDataError):
            raise
        raise CurveDataError(whole, "file", f"cannot be read as a JPK archive ({_quote(exc)})", path=path) from None
    if not len(reader):
        raise CurveDataError(whole, "file", "no force curve in it (no segments/<n>/channels/ folder)", path=path)
    first = reader.data(0).metadata
    shape = None
    if first.get("grid shape x") and first.get("grid shape y"):
        shape = (int(first["grid shape x"]), int(first["grid shape y"]))
    return ForceMap(LazyCurves(len(reader), reader), shape)
