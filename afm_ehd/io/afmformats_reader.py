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

Every error of afmformats (whose exceptions derive from ``BaseException``,
so ``except Exception`` would miss them) and of the libraries under it is
translated here into the package's own, naming the file (and the curve and
segment when known): :class:`UnknownFormatError` (afmformats recognises no
format in the file), :class:`UnsupportedSegmentError` (a segment that is
not approach, pause or retract, e.g. a JPK modulation segment),
:class:`CurveDataError` (empty, truncated or damaged files, missing
calibration, segments with fewer than :data:`MIN_SEGMENT_SAMPLES`
samples, NaNs, a segment moving the wrong way). Interrupts
(``KeyboardInterrupt``, ``SystemExit``) and ``MemoryError`` pass unchanged.
"""
from __future__ import annotations

import logging
import math
import os
import zipfile
from contextlib import contextmanager

import numpy as np

from ..measurements import (SEGMENT_NAMES, CurveDataError, CurveMetadata, ForceCurve, ForceMap, OptionalDependencyError,
                            UnknownFormatError, UnsupportedSegmentError)
from ._jpk import JPK_SUFFIXES, SUPPORTED_STYLES, jpk_layout

__all__ = ["read_afmformats", "afmformats_suffixes", "MIN_SEGMENT_SAMPLES"]

#: fewest samples an approach or retract segment may have: fewer is a broken recording (JPK files of aborted
#: curves hold a 1-sample approach), which would otherwise reach preprocess and be blamed on a missing contact
MIN_SEGMENT_SAMPLES = 10

#: ZIP containers among afmformats' suffixes (a truncated one has no central directory)
_ZIP_SUFFIXES = JPK_SUFFIXES + (".zip",)

#: the longest piece of a foreign message quoted (some libraries put the whole file content in theirs)
_QUOTE = 160

#: loggers of afmformats and the libraries it reads with
_LOGGERS = ("afmformats", "igor2")

#: passed on unchanged: not failures of a file
_PASS = (KeyboardInterrupt, SystemExit, GeneratorExit, MemoryError)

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


def _quote(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "no message"
    if len(text) > _QUOTE:
        text = text[:_QUOTE] + " ..."
    return f"{type(exc).__name__}: {text}"


def _translate(exc: BaseException, path: str, curve: str) -> Exception:
    """The package's own error for anything afmformats (or a library under it) raised on ``path``."""
    if isinstance(exc, CurveDataError):
        if exc.path is None:
            exc.path = path
        return exc
    if isinstance(exc, (UnknownFormatError, FileNotFoundError, PermissionError, IsADirectoryError)):
        return exc
    afmformats = _import()
    errors = afmformats.errors
    base = os.path.basename(path)
    if isinstance(exc, errors.MissingMetaDataError):
        return CurveDataError(curve, "spring_constant/sensitivity",
                              f"the file does not store them ({_quote(exc)}); pass spring_constant= [N/m] and "
                              "sensitivity= [m/V] to read_curves", path=path)
    if isinstance(exc, (errors.FileFormatNotSupportedError, errors.InvalidFileFormatError)):
        return UnknownFormatError(path, f"{base}: afmformats recognises no force-curve format in it ({_quote(exc)}); "
                                        "it may be another kind of file with a force-curve suffix, or damaged",
                                  ("afmformats",))
    what = ("afmformats cannot read its metadata" if isinstance(exc, errors.FileFormatMetaDataError)
            else "afmformats cannot read it")
    return CurveDataError(curve, "file", f"{what} ({_quote(exc)}): the file is truncated, damaged or of a variant "
                                         "afmformats does not know", path=path)


@contextmanager
def _translated(path: str, curve: str):
    # afmformats (and igor2 under it) log a traceback or the raw bytes before raising; the error below is the
    # one report. A handler on their loggers keeps logging's last-resort handler from printing them to stderr.
    quiet = logging.NullHandler()
    loggers = [logging.getLogger(n) for n in _LOGGERS]
    for logger in loggers:
        logger.addHandler(quiet)
    try:
        yield
    except _PASS:
        raise
    except BaseException as exc:  # noqa: BLE001 -- afmformats' errors derive from BaseException
        new = _translate(exc, path, curve)
        if new is exc:
            raise
        raise new from None
    finally:
        for logger in loggers:
            logger.removeHandler(quiet)


def _check_file(path: str) -> None:
    """Refusals afmformats would give without a useful word: empty, truncated ZIP, JPK segments it cannot map."""
    base = os.path.basename(path)
    whole = f"{base}[*]"
    if os.path.getsize(path) == 0:
        raise CurveDataError(whole, "file", "the file is empty (0 bytes)", path=path)
    lower = base.lower()
    if not lower.endswith(_ZIP_SUFFIXES):
        return
    if not zipfile.is_zipfile(path):
        raise CurveDataError(whole, "file", f"not a complete ZIP archive ({os.path.getsize(path)} bytes), which "
                                            f"{os.path.splitext(base)[1] or 'this'} files are: the file is truncated "
                                            "or damaged", path=path)
    if not lower.endswith(JPK_SUFFIXES):
        return
    try:
        layout = jpk_layout(path)
    except (zipfile.BadZipFile, KeyError, OSError, ValueError, EOFError) as exc:
        raise CurveDataError(whole, "file", f"its ZIP archive cannot be read ({_quote(exc)}): the file is "
                                            "truncated or damaged", path=path) from None
    _check_layout(path, layout)


def _check_layout(path: str, layout: dict) -> None:
    """Refuse, naming the segment, a JPK file whose first curve has segments no modality has (``jpk_layout``'s
    ``segments``: ``number`` and ``style`` of each)."""
    base = os.path.basename(path)
    styles = tuple(seg["style"] for seg in layout["segments"])
    if not layout["segments"] or None in styles or styles in SUPPORTED_STYLES:
        return  # nothing to say beforehand (maps without styles, supported layouts): afmformats decides
    curve = f"{base}[0]"
    known = {"extend", "retract", "pause"}
    odd = next((seg for seg in layout["segments"] if seg["style"] not in known), None)
    orders = "; ".join(" + ".join(o) for o in SUPPORTED_STYLES)
    if odd is not None:
        raise UnsupportedSegmentError(curve, f"{odd['number']} ({odd['style']})",
                                      f"a {odd['style']!s} segment, which this package does not analyse (segments "
                                      f"in the file: {', '.join(styles)}; readable: {orders})", path=path)
    raise UnsupportedSegmentError(curve, ", ".join(f"{seg['number']} ({seg['style']})" for seg in layout["segments"]),
                                  f"segments in an order no modality has (readable: {orders})", path=path)


def _check_segments(name, path, codes) -> None:
    present, counts = np.unique(codes, return_counts=True)
    for code, n in zip(present.tolist(), counts.tolist()):
        seg = SEGMENT_NAMES[code]
        if seg != "dwell" and n < MIN_SEGMENT_SAMPLES:
            raise CurveDataError(name, "segment", f"holds {n} sample{'s' if n != 1 else ''}, "
                                                  f"fewer than the {MIN_SEGMENT_SAMPLES} a segment needs: a broken "
                                                  "or aborted recording", path=path, segment=seg)
    for seg, code in (("approach", 0), ("retract", 2)):
        if code not in present:
            raise CurveDataError(name, "segment", f"the file gives no {seg} segment (segments: "
                                                  f"{[SEGMENT_NAMES[c] for c in present.tolist()]})", path=path,
                                 segment=seg)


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
        extra_segs = sorted(set(seg.tolist()) - set(range(len(mapping or ()))))
        raise UnsupportedSegmentError(name, ", ".join(map(str, extra_segs)) or "all",
                                      f"afmformats gives segments {sorted(set(seg.tolist()))} for the modality "
                                      f"{modality!r}; this reader maps "
                                      + "; ".join(f"{m}: {len(v)} segments" for m, v in _SEGMENTS.items()),
                                      path=path)
    cols["segment"] = np.asarray(mapping, dtype=np.int8)[seg]
    _check_segments(name, path, cols["segment"])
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
    try:
        return ForceCurve(cols, meta)
    except CurveDataError as exc:
        exc.path = path
        raise
    except (TypeError, ValueError) as exc:  # metadata the file holds out of range (CurveMetadata's checks)
        raise CurveDataError(name, "metadata", f"the file's metadata cannot be used: {_quote(exc)}",
                             path=path) from None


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
    FileNotFoundError
        No such file.
    UnknownFormatError
        afmformats recognises no format in the file.
    UnsupportedSegmentError
        A segment that is not an approach, pause or retract (e.g. JPK
        modulation segments), or more segments than the file's modality has.
    CurveDataError
        The file is empty, truncated or damaged; it lacks the spring
        constant or sensitivity and none was given; a column the package
        needs is missing; an approach or retract segment has fewer than
        :data:`MIN_SEGMENT_SAMPLES` samples, holds NaN or moves the wrong
        way. ``path``, ``curve`` and ``segment`` say where.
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
    _check_file(path)
    whole = f"{os.path.basename(path)}[*]"
    with _translated(path, whole):
        # every modality: asking for "force-distance" would make afmformats skip creep-compliance and
        # stress-relaxation curves without a word
        group = afmformats.load_data(path, meta_override=override)
    user = {"probe_radius": probe_radius, "medium": medium, "temperature": temperature}
    curves = []
    for i, d in enumerate(group):
        # afmformats reads the columns lazily: a damaged data channel fails here, not in load_data
        with _translated(path, f"{os.path.basename(path)}[{i}]"):
            curves.append(_curve(d, path, i, user))
    shape = None
    if curves:
        with _translated(path, whole):
            md = group[0].metadata
            if md.get("grid shape x") and md.get("grid shape y"):
                shape = (int(md["grid shape x"]), int(md["grid shape y"]))
    if not curves:
        raise CurveDataError(whole, "file", "afmformats finds no force curve in it", path=path)
    return ForceMap(curves, shape)
