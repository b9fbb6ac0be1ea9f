"""Bruker (Veeco) NanoScope force curves and force volumes, read from the file's own header.

A NanoScope file (``.spm``, ``.pfc``, or a numbered ``.000``, ``.001``, ...)
starts with a text header of ``\\Key: value`` lines in sections opened by
``\\*Section name`` (``\\*Force file list`` for force files, ``\\*File list``
for images) and closed by ``\\*File list end``; the binary data follow.
What this reader takes from it:

- ``\\*Ciao force image list`` sections: one per recorded channel; the one
  whose ``\\@4:Image Data`` is ``[DeflectionError]`` (or ``[Deflection]``) is
  the deflection;
- ``Data offset``, ``Data length``: where that channel's samples are;
- ``Samps/line: n_ext n_ret``: samples of the extend (approach) and retract
  segment of each curve;
- ``\\@4:Z scale: V [Sens. DeflSens] (0.000375 V/LSB) 2.5 V``: the hard scale
  in parentheses, volts per stored integer (LSB);
- ``Spring Constant``: k [N/m];
- ``\\@Sens. DeflSens: V 27.39``: the deflection sensitivity [nm/V] (the soft
  scale the Z scale names);
- ``\\@4:Ramp Size: V [Sens. Zsens] (...) 227.2 V`` and
  ``\\@Sens. Zsens: V 13.2 nm/V``: the ramp in volts of the Z piezo times the
  Z sensitivity [nm/V], the base-height travel;
- ``Forward vel.``, ``Reverse vel.``: ramp speeds [V/s of the Z piezo], for
  the time stamps and nominal speeds;
- ``\\Operating mode``, the ``\\*Ciao image list``'s ``Samps/line`` and
  ``Number of lines``: ``Force Volume`` is a grid of ``Samps/line`` x
  ``Number of lines`` curves (one curve otherwise).

The integers are little-endian and signed. ``Bytes/pixel`` in the force
sections says 2 even where NanoScope 9 stores 4-byte integers, so the width is
taken from ``Data length / (curves x (n_ext + n_ret))``, which must come out
as 2 or 4. Each curve's block holds the extend samples then the retract ones,
both ordered from the turning point (full extension, the contact end)
outwards: the extend is therefore reversed here into time order, the retract
is already in it.

Columns (all raw): ``deflection_voltage`` [V] = integer x hard scale (the
sensitivity from the header converts it in ``preprocess``);
``base_height`` [m], the nominal ramp (the file records no sensor height in
the files read here): ``Ramp Size x Zsens`` at the top, falling by
``ramp / n_ext`` per sample on approach and rising by ``ramp / n_ret`` per
sample on retract; ``time`` [s] from the ramp and the speeds when the header
gives no hold or reverse delay. ``metadata.extra["base_height"]`` says so.

Refused, naming the file: image-only files (:class:`UnknownFormatError`),
PeakForce captures (sinusoidal ramps; :class:`UnsupportedSegmentError`), the
skipped-point mode (``Bytes/pixel: 0``), a data block that does not fit the
header, a truncated file (:class:`CurveDataError`).
"""
from __future__ import annotations

import math
import os
import re

import numpy as np

from ..measurements import (CurveDataError, CurveMetadata, ForceCurve, ForceMap, UnknownFormatError,
                            UnsupportedSegmentError)
from .afmformats_reader import MIN_SEGMENT_SAMPLES  # the same floor for every reader (afmformats is imported lazily)


__all__ = ["read_nanoscope", "is_nanoscope", "nanoscope_header", "NANOSCOPE_SUFFIXES"]

#: suffixes: ``.000`` stands for every three-digit suffix (``.001``, ``.002``, ...), which NanoScope numbers
#: its captures with
NANOSCOPE_SUFFIXES = (".spm", ".pfc", ".000")

_MAGIC = (b"\\*Force file list", b"\\*File list")
_END = b"\\*File list end"
#: the header is text before the data; the longest seen are ~80 kB: look no further than this for its end
_HEADER_MAX = 4 << 20

#: CIAO parameter: ``V [Sens. Zsens] (0.0067 V/LSB) 227.2 V`` -> kind, soft-scale name, hard scale, value
_CIAO = re.compile(r"^\s*([VCS])\s*(?:\[([^\]]*)\])?\s*(?:\(([^)]*)\))?\s*(.*?)\s*$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
#: nm-based units of the soft scales (sensitivities) -> metres
_LENGTH = {"nm": 1e-9, "~m": 1e-6, "um": 1e-6, "µm": 1e-6, "pm": 1e-12, "m": 1.0}

_DEFLECTION_TAGS = ("DeflectionError", "Deflection")


def is_nanoscope(path) -> bool:
    """True if the file starts like a NanoScope header (``\\*Force file list`` or ``\\*File list``)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(32)
    except OSError:
        return False
    return head.startswith(_MAGIC)


def nanoscope_header(path) -> list:
    """The header as a list of ``(section name, {key: value})`` in file order.

    Keys keep their ``@`` and group prefix (``"@4:Z scale"``); a key repeated
    within a section keeps its first value. Raises :class:`UnknownFormatError`
    if the file is not a NanoScope file, :class:`CurveDataError` if its header
    has no end.
    """
    path = os.fspath(path)
    base = os.path.basename(path)
    with open(path, "rb") as fh:
        raw = fh.read(_HEADER_MAX)
    if not raw.startswith(_MAGIC):
        raise UnknownFormatError(path, f"{base}: not a NanoScope file (it does not start with '\\*Force file list' "
                                       "or '\\*File list')", ("nanoscope",))
    end = raw.find(_END)
    if end < 0:
        raise CurveDataError(f"{base}[*]", "file", f"the NanoScope header has no '\\*File list end' in its first "
                                                   f"{len(raw)} bytes: the file is truncated or damaged", path=path)
    sections = []
    for line in raw[:end].decode("latin-1").splitlines():
        line = line.strip()
        if line.startswith("\\*"):
            sections.append((line[2:].strip(), {}))
        elif line.startswith("\\") and sections:
            key, sep, value = line[1:].partition(":")
            if re.fullmatch(r"@\d+", key):  # a CIAO group number: "@4:Z scale: V ..."
                name, sep, value = value.partition(":")
                key = f"{key}:{name}"
            if sep:
                sections[-1][1].setdefault(key.strip(), value.strip())
    return sections


def _ciao(value: str):
    """``(soft-scale name or None, hard scale or None, value or None, unit)`` of a CIAO parameter string."""
    m = _CIAO.match(value)
    if not m:
        return None, None, None, ""
    soft, hard, rest = m.group(2), m.group(3), m.group(4)
    hard_scale = None
    if hard:
        nums = _NUMBER.findall(hard.split()[0]) if hard.split() else []
        hard_scale = float(nums[0]) if nums and hard.split()[0] == nums[0] else None
    num = _NUMBER.match(rest)
    val = float(num.group(0)) if num else None
    unit = rest[num.end():].strip() if num else rest
    return (soft.strip() if soft else None), hard_scale, val, unit


class _Header:
    """Look-ups in a parsed header, with errors naming the file and the header field."""

    def __init__(self, sections, path):
        self.sections = sections
        self.path = path
        self.curve = f"{os.path.basename(path)}[*]"

    def all(self, name):
        return [s for n, s in self.sections if n.lower() == name.lower()]

    def first(self, name):
        found = self.all(name)
        return found[0] if found else {}

    def find(self, key):
        """The first value of ``key`` in any section."""
        for _, s in self.sections:
            if key in s:
                return s[key]
        return None

    def missing(self, what):
        return CurveDataError(self.curve, "header", f"the NanoScope header gives no {what}", path=self.path)

    def number(self, section: dict, key: str, what: str) -> float:
        text = section.get(key)
        nums = _NUMBER.findall(text or "")
        if not nums:
            raise self.missing(f"{what} ('\\{key}')")
        return float(nums[0])

    def sensitivity(self, soft_name: str, what: str) -> float:
        """A soft scale ``\\@<soft_name>: V <value> <unit>`` [unit m/V]."""
        text = self.find("@" + soft_name)
        if text is None:
            raise self.missing(f"{what} ('\\@{soft_name}')")
        _, _, value, unit = _ciao(text)
        scale = _LENGTH.get(unit.split("/")[0].strip() if unit else "nm")
        if value is None or scale is None or not (math.isfinite(value) and value > 0):
            raise CurveDataError(self.curve, "header", f"{what} '\\@{soft_name}: {text}' is not a positive length "
                                                       "per volt", path=self.path)
        return value * scale


def _channel_tag(section: dict) -> str:
    m = re.search(r"\[([^\]]*)\]", section.get("@4:Image Data", ""))
    return m.group(1) if m else ""


def _channel_name(section: dict) -> str:
    m = re.search(r'"([^"]*)"', section.get("@4:Image Data", ""))
    return m.group(1) if m else _channel_tag(section)


def _layout(h: _Header, path: str):
    """Number of curves and grid shape (or None) of the file."""
    mode = h.first("Ciao scan list").get("Operating mode", "")
    images = h.all("Ciao image list")
    if "volume" in mode.lower() and images:
        nx = int(h.number(images[0], "Samps/line", "force-volume grid width"))
        ny = int(h.number(images[0], "Number of lines", "force-volume grid height"))
        return nx * ny, (nx, ny)
    return 1, None


def _deflection_scale(raw, width, hard, base, path):
    """Volts per stored integer, and how it was chosen.

    The hard scale is for 16-bit samples: 2**15 x hard is the ADC's range
    (+-12.288 V at 0.000375 V/LSB). 4-byte samples come in two kinds, with
    nothing in the header to tell them apart: single curves of NanoScope 9
    hold the 16-bit values, force volumes hold them x 256 (24-bit
    resolution), which at the 16-bit scale would put the deflection at
    hundreds of volts. So 4-byte samples beyond +-2**15 are taken as 24-bit
    (hard / 256); beyond +-2**23 they fit neither and the file is refused.
    """
    if width == 2:
        return hard, f"{hard:g} V/LSB (16-bit samples)"
    peak = int(np.max(np.abs(raw.astype(np.int64)))) if raw.size else 0
    if peak <= 2 ** 15:
        return hard, f"{hard:g} V/LSB (16-bit values in 4-byte samples, largest |sample| {peak})"
    if peak <= 2 ** 23:
        return hard / 256, (f"{hard / 256:g} V/LSB = hard scale / 256 (24-bit values in 4-byte samples: the largest "
                            f"|sample| {peak} exceeds the 16-bit range)")
    raise CurveDataError(f"{base}[*]", "deflection", f"4-byte samples up to |{peak}| fit neither the 16-bit nor the "
                                                     f"24-bit scale of the hard scale {hard:g} V/LSB", path=path)


def read_nanoscope(path, *, spring_constant=None, sensitivity=None, probe_radius=None, medium=None,
                   temperature=None) -> ForceMap:
    """Read the force curves of a Bruker NanoScope force file (single curve or force volume).

    Parameters
    ----------
    path : str or path
        The file (``.spm``, ``.pfc``, ``.000``, ``.001``, ...).
    spring_constant : float, optional
        k [N/m]; overrides the header's ``Spring Constant``.
    sensitivity : float, optional
        Deflection sensitivity [m/V]; overrides the header's
        ``\\@Sens. DeflSens``.
    probe_radius, medium, temperature : optional
        Stored in each curve's metadata (radius [m], temperature [K]).

    Returns
    -------
    ForceMap
        One curve per recorded ramp (row-major over a force volume's grid,
        ``grid_index`` = (column, line) in the order the file stores them).

    Raises
    ------
    UnknownFormatError
        Not a NanoScope file, or a NanoScope image without force curves.
    UnsupportedSegmentError
        A PeakForce capture (sinusoidal ramps, not approach/retract ramps).
    CurveDataError
        The header lacks a field the curves need, the data block does not
        fit it, or the file is truncated; a curve fails its checks. The
        message names the file, the curve and the header field.
    """
    path = os.fspath(path)
    base = os.path.basename(path)
    h = _Header(nanoscope_header(path), path)
    forces = h.all("Ciao force image list")
    if not forces:
        raise UnknownFormatError(path, f"{base}: a NanoScope image file ({h.sections[0][0]!r} header, "
                                       f"{len(h.all('Ciao image list'))} image channel(s)): it holds no force curve",
                                 ("nanoscope",))
    scan = h.first("Ciao scan list")
    if (scan.get("PeakForce Capture", "").lower() in ("allow", "enabled", "yes")
            or "peak force" in scan.get("Operating mode", "").lower()):
        raise UnsupportedSegmentError(f"{base}[*]", "approach/retract (sinusoidal)",
                                      "a PeakForce capture: its curves are halves of a sinusoidal ramp, which this "
                                      "reader does not convert to base heights; only ramped force curves and force "
                                      "volumes are read", path=path)
    defl = next((s for s in forces if _channel_tag(s) in _DEFLECTION_TAGS), None)
    if defl is None:
        raise CurveDataError(f"{base}[*]", "deflection", "no deflection channel among the force channels "
                                                         f"{[_channel_name(s) for s in forces]}", path=path)
    n_ext, n_ret = _sample_counts(h, defl, base, path)
    n_curves, shape = _layout(h, path)
    offset, width, per_curve = _data_layout(h, defl, n_curves, n_ext, n_ret, base, path)
    soft, hard, _, _ = _ciao(defl.get("@4:Z scale", ""))
    if hard is None or not (math.isfinite(hard) and hard > 0):
        raise h.missing("deflection hard scale ('\\@4:Z scale: V [Sens. DeflSens] (... V/LSB)')")
    if sensitivity is None:
        sensitivity = h.sensitivity(soft or "Sens. DeflSens", "deflection sensitivity")
    if spring_constant is None:
        spring_constant = h.number(defl, "Spring Constant", "spring constant") if "Spring Constant" in defl else None

    ramp, ramp_v, zsens, speeds, holds = _ramp(h, defl, base, path)

    base_height, time, segment = _ramp_axes(ramp, n_ext, n_ret, speeds, holds)

    raw = np.memmap(path, dtype=f"<i{width}", mode="r", offset=offset, shape=(n_curves, per_curve))
    scale, scale_note = _deflection_scale(raw, width, hard, base, path)
    extra = {"instrument": h.find("Microscope") or h.find("Description") or "", "format": "Bruker NanoScope", "date": h.find("Date") or "",
             "software version": h.find("Version") or "", "deflection channel": _channel_name(defl),
             "base_height": f"nominal ramp: Ramp Size {ramp_v:g} V x Zsens {zsens * 1e9:g} nm/V = {ramp * 1e9:g} nm",
             "bytes per sample": width, "deflection scale": scale_note}
    if time is None:
        extra["time column"] = "not given: the header gives a hold or reverse delay, or no ramp speeds"
    user = {"probe_radius": probe_radius, "medium": medium, "temperature": temperature}
    curves = []
    nx = shape[0] if shape else 1
    for i in range(n_curves):
        name = f"{base}[{i}]"
        block = np.asarray(raw[i], dtype=np.float64)
        volts = np.concatenate([block[:n_ext][::-1], block[n_ext:]]) * scale
        cols = {"segment": segment, "base_height": base_height, "deflection_voltage": volts}
        if time is not None:
            cols["time"] = time
        try:
            meta = CurveMetadata(spring_constant=spring_constant, sensitivity=sensitivity,
                                 approach_speed=speeds[0], retract_speed=speeds[1], source_file=base, index=i,
                                 grid_index=(i % nx, i // nx) if shape else None, extra=extra, **user)
            curves.append(ForceCurve(cols, meta))
        except CurveDataError as exc:
            exc.path = path
            raise
        except (TypeError, ValueError) as exc:
            raise CurveDataError(name, "metadata", f"the header's metadata cannot be used: {exc}", path=path) from None
    del raw
    return ForceMap(curves, shape)


def _sample_counts(h, defl, base, path):
    """Extend and retract sample counts of each curve (``\\Samps/line``), each >= MIN_SEGMENT_SAMPLES."""
    counts = [int(float(v)) for v in _NUMBER.findall(defl.get("Samps/line", ""))]
    if len(counts) == 1:
        counts *= 2
    if len(counts) != 2 or min(counts) < 1:
        raise h.missing("extend and retract sample counts ('\\Samps/line: n_ext n_ret')")
    n_ext, n_ret = counts
    for seg, n in (("approach", n_ext), ("retract", n_ret)):
        if n < MIN_SEGMENT_SAMPLES:
            raise CurveDataError(f"{base}[*]", "segment", f"holds {n} sample{'s' if n != 1 else ''} ('\\Samps/line'), "
                                                          f"fewer than the {MIN_SEGMENT_SAMPLES} a segment needs",
                                 path=path, segment=seg)
    return n_ext, n_ret


def _data_layout(h, defl, n_curves, n_ext, n_ret, base, path):
    """Byte offset of the deflection data, bytes per sample (2 or 4) and samples per curve, checked against
    the declared length and the file's size."""
    offset = int(h.number(defl, "Data offset", "data offset"))
    length = int(h.number(defl, "Data length", "data length"))
    declared = int(h.number(defl, "Bytes/pixel", "bytes per sample"))
    if declared == 0:
        raise CurveDataError(f"{base}[*]", "header", "'\\Bytes/pixel: 0': the skipped-point mode, whose samples "
                                                     "this reader cannot place", path=path)
    per_curve = n_ext + n_ret
    width = length // (n_curves * per_curve) if n_curves * per_curve else 0
    if width not in (2, 4) or width * n_curves * per_curve != length:
        raise CurveDataError(f"{base}[*]", "header", f"'\\Data length: {length}' does not hold {n_curves} curve(s) "
                                                     f"of {n_ext} + {n_ret} samples of 2 or 4 bytes", path=path)
    size = os.path.getsize(path)
    if offset + length > size:
        raise CurveDataError(f"{base}[*]", "file", f"the deflection data end at byte {offset + length}, the file "
                                                   f"at {size}: the file is truncated", path=path)
    return offset, width, per_curve


def _ramp(h, defl, base, path):
    """Ramp size [m] (and [V]), Z sensitivity [m/V], the extend and retract speeds [m/s] (None where not
    given) and the hold times [s] of the header."""
    ramp_text = defl.get("@4:Ramp Size") or h.first("Ciao force list").get("@4:Ramp Size Zsweep")
    if ramp_text is None:
        raise h.missing("ramp size ('\\@4:Ramp Size')")
    zsoft, _, ramp_v, _ = _ciao(ramp_text)
    zsens = h.sensitivity(zsoft or "Sens. Zsens", "Z sensitivity")
    if ramp_v is None or not ramp_v > 0:
        raise CurveDataError(f"{base}[*]", "header", f"ramp size '{ramp_text}' is not a positive voltage", path=path)
    ramp = ramp_v * zsens
    force_list = h.first("Ciao force list")
    speeds = []
    for key in ("Forward vel.", "Reverse vel."):
        nums = _NUMBER.findall(force_list.get(key, ""))
        v = float(nums[0]) if nums else math.nan
        speeds.append(v * zsens if math.isfinite(v) and v > 0 else None)
    holds = [float((_NUMBER.findall(force_list.get(k, "")) or ["0"])[0]) for k in ("Reverse delay", "Hold Time")]
    return ramp, ramp_v, zsens, speeds, holds


def _ramp_axes(ramp, n_ext, n_ret, speeds, holds):
    """Base height [m], time [s] (None with a hold or without speeds) and segment codes of every curve."""
    # base height: the nominal ramp, top at `ramp`, in time order (extend reversed from the file's order)
    z_ext = ramp - np.arange(n_ext) * (ramp / n_ext)
    z_ret = ramp - np.arange(n_ret)[::-1] * (ramp / n_ret)
    base_height = np.concatenate([z_ext, z_ret])
    time = None
    if all(speeds) and not any(holds):
        t_ext = np.arange(n_ext) * (ramp / n_ext / speeds[0])
        t_ret = n_ext * (ramp / n_ext / speeds[0]) + np.arange(n_ret) * (ramp / n_ret / speeds[1])
        time = np.concatenate([t_ext, t_ret])
    segment = np.repeat(np.array([0, 2], dtype=np.int8), [n_ext, n_ret])
    return base_height, time, segment
