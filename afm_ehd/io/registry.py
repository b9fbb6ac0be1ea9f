"""Force-curve file formats, registered by name (like the surface-force laws).

:func:`read_curves` picks the format from the file (by content for the
package's own layouts, by suffix otherwise) unless ``format=`` names one;
:func:`write_curves` writes the package's own layouts. Add a format by
adding a :class:`CurveFormat` to :data:`CURVE_FORMATS`.

This is the readers' boundary: whatever a reader or a library under it
raises leaves :func:`read_curves` as one of the package's errors naming the
file (:class:`UnknownFormatError`, :class:`CurveDataError` or its subclass
:class:`UnsupportedSegmentError`), ``FileNotFoundError`` /
``PermissionError`` / ``IsADirectoryError``, or an interrupt. So
``except ValueError`` (or ``except Exception``) around a read is enough for
a batch to go on past a bad file.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Callable

from ..measurements import CurveDataError, ForceMap, OptionalDependencyError, UnknownFormatError
from .afmformats_reader import read_afmformats
from .checksums import check_userblock, hdf5_format
from .curves_csv import is_curves_csv, read_curves_csv, write_curves_csv
from .curves_hdf5 import is_curves_hdf5, read_curves_hdf5, write_curves_hdf5
from ._jpk import JPK_SUFFIXES
from .jpk_maps import read_jpk_lazy
from .nanoscope import NANOSCOPE_SUFFIXES, read_nanoscope

__all__ = ["CurveFormat", "CURVE_FORMATS", "read_curves", "write_curves", "curve_suffix"]

#: suffixes afmformats reads (kept here so detection works without afmformats installed)
_INSTRUMENT_SUFFIXES = (".jpk-force", ".jpk-force-map", ".jpk-qi-data", ".jpk-qi-series", ".ibw", ".csv", ".txt",
                        ".tab", ".h5", ".zip")


@dataclass(frozen=True)
class CurveFormat:
    """A registered force-curve format.

    Parameters
    ----------
    name : str
        Registry key.
    suffixes : tuple of str
        File suffixes it may read.
    reader : callable
        ``reader(path, **options) -> ForceMap``.
    writer : callable, optional
        ``writer(curves, path, overwrite=False)``; None for read-only formats.
    detect : callable, optional
        ``detect(path) -> bool`` by content, for suffixes several formats share.
    description : str
        One line for users.
    lazy_reader : callable, optional
        ``lazy_reader(path, **options) -> ForceMap`` whose curves are read on
        access (``read_curves(path, lazy=True)``); None: the format is read
        whole.
    lazy_suffixes : tuple of str
        The suffixes ``lazy_reader`` reads (default: all of ``suffixes``).
    """

    name: str
    suffixes: tuple
    reader: Callable
    writer: Callable | None = None
    detect: Callable | None = None
    description: str = ""
    lazy_reader: Callable | None = None
    lazy_suffixes: tuple | None = None


CURVE_FORMATS: dict[str, CurveFormat] = {f.name: f for f in (
    CurveFormat("afm_ehd_hdf5", (".h5", ".hdf5"), read_curves_hdf5, write_curves_hdf5, is_curves_hdf5,
                "afm_ehd force-curve HDF5 (many curves, exact round trip)"),
    CurveFormat("afm_ehd_csv", (".csv",), read_curves_csv, write_curves_csv, is_curves_csv,
                "afm_ehd force-curve CSV (many curves, exact round trip)"),
    CurveFormat("afmformats", _INSTRUMENT_SUFFIXES, read_afmformats, None, None,
                "instrument files via afmformats: JPK, Igor .ibw, AFM Workshop CSV, NT-MDT text (extra [formats]); "
                "JPK files also curve by curve (lazy=True, no extra needed)", read_jpk_lazy, JPK_SUFFIXES),
    CurveFormat("nanoscope", NANOSCOPE_SUFFIXES, read_nanoscope, None, None,
                "Bruker NanoScope force curves and force volumes (.spm, .pfc, .000, .001, ...; no extra needed)"),
)}


def curve_suffix(path) -> str:
    """The registered suffix a file name ends with (``.000`` for NanoScope's ``.001``, ``.002``, ...), else its
    own lower-case suffix."""
    return _suffix(os.fspath(path))


def _suffix(path: str) -> str:
    base = os.path.basename(path).lower()
    if re.fullmatch(r"\.\d{3}", os.path.splitext(base)[1]):
        return ".000"  # NanoScope numbers its captures .000, .001, ...
    for suf in sorted({s for f in CURVE_FORMATS.values() for s in f.suffixes}, key=len, reverse=True):
        if base.endswith(suf):
            return suf
    return os.path.splitext(base)[1]


def _hdf5_format(path):
    import h5py

    return hdf5_format(h5py, path)


#: afm_ehd files that are not force curves, and what reads them
_NOT_CURVES = {"afm_ehd.result": "an afm_ehd simulation result, not force curves; read it with afm_ehd.read_result",
               "afm_ehd.force_laws": "a force-law file (afm-ehd forcelaw's output), not force curves; read it with "
                                     "afm_ehd.io.read_force_laws, fit it with afm-ehd fit"}

_PASS = (KeyboardInterrupt, SystemExit, GeneratorExit, MemoryError, OptionalDependencyError, FileNotFoundError,
         PermissionError, IsADirectoryError)


def _quote(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "no message"
    return f"{type(exc).__name__}: {text[:160] + ' ...' if len(text) > 160 else text}"


def _read(fmt: CurveFormat, path: str, options: dict, lazy: bool = False) -> ForceMap:
    """``fmt.reader(path, **options)`` (or its lazy reader) with every error the package's own, naming the file."""
    import inspect

    reader = fmt.reader
    if lazy and fmt.lazy_reader is not None and _suffix(path) in (fmt.lazy_suffixes or fmt.suffixes):
        reader = fmt.lazy_reader
    try:
        inspect.signature(reader).bind(path, **options)
    except TypeError as exc:  # unexpected options: the caller's mistake, not the file's
        raise TypeError(f"{fmt.name} reader: {exc}") from None
    try:
        return reader(path, **options)
    except CurveDataError as exc:
        if exc.path is None:
            exc.path = path
        raise
    except (UnknownFormatError, *_PASS):
        raise
    except BaseException as exc:  # noqa: BLE001 -- the boundary: one error type per kind of failure
        base = os.path.basename(path)
        raise CurveDataError(f"{base}[*]", "file", f"cannot be read as {fmt.name} ({_quote(exc)}): the file is "
                                                   "truncated or damaged", path=path) from None


def _detects(fmt: CurveFormat, path: str) -> bool:
    """``fmt.detect(path)``, its errors the package's own: detection reads the file too (a JPK archive's segment
    headers, decompressed), and a damaged file broke it with zlib's raw ``error: Error -3 while decompressing``."""
    try:
        return bool(fmt.detect(path))
    except _PASS:
        raise
    except BaseException as exc:  # noqa: BLE001 -- the boundary, as in _read
        raise CurveDataError(f"{os.path.basename(path)}[*]", "file", f"cannot be read as {fmt.name} "
                                                                      f"({_quote(exc)}): the file is truncated or "
                                                                      "damaged", path=path) from None


def read_curves(path, format: str | None = None, *, lazy: bool = False, **options) -> ForceMap:
    """Read force curves from a file.

    Parameters
    ----------
    path : str or path
        The file.
    format : str, optional
        A key of :data:`CURVE_FORMATS`; default: detected (own layouts by
        content, instrument files by suffix).
    lazy : bool
        Read the curves on access, one at a time, instead of all now: for
        big maps (a 500 MB JPK QI file), memory then stays that of one
        curve. The returned map's ``lazy`` says whether it is: formats that
        can (JPK files: ``.jpk-force-map``, ``.jpk-qi-data``,
        ``.jpk-qi-series``, ``.jpk-force``) are read lazily, the others
        whole as without it. The curves are the same, bit for bit; errors
        of the file as a whole are raised here, those of one curve when it
        is read.
    **options
        Passed to the reader (e.g. ``spring_constant``, ``sensitivity``,
        ``probe_radius`` for instrument files).

    Returns
    -------
    ForceMap

    Raises
    ------
    FileNotFoundError
        No such file.
    UnknownFormatError
        The suffix or ``format`` is not known, no reader recognises the
        content, or the file is another afm_ehd file (a result, force laws).
    UnsupportedSegmentError
        A segment the package cannot analyse (e.g. JPK modulation segments).
    CurveDataError
        The file is empty, truncated or damaged, lacks calibration, or a
        curve fails its checks (too few samples in a segment, NaN, a segment
        moving the wrong way); ``path``, ``curve`` and ``segment`` say where.
    """
    if not isinstance(lazy, bool):  # lazy="no" is truthy: it would have read lazily
        raise TypeError(f"lazy must be True or False, got {lazy!r}")
    path = os.fspath(path)
    if format is not None:
        if format not in CURVE_FORMATS:
            raise UnknownFormatError(path, f"unknown force-curve format {format!r}; known: {sorted(CURVE_FORMATS)}",
                                     tuple(CURVE_FORMATS))
        if not os.path.exists(path):
            raise FileNotFoundError(f"no such force-curve file: {path}")
        return _read(CURVE_FORMATS[format], path, options, lazy)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such force-curve file: {path}")
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a folder, not a force-curve file")
    suffix = _suffix(path)
    base = os.path.basename(path)
    if os.path.getsize(path) == 0:
        raise CurveDataError(f"{base}[*]", "file", "the file is empty (0 bytes)", path=path)
    for fmt in CURVE_FORMATS.values():
        if suffix in fmt.suffixes and fmt.detect is not None and _detects(fmt, path):
            if options:
                raise TypeError(f"{fmt.name} files carry their own metadata; unexpected options {sorted(options)}")
            return _read(fmt, path, {}, lazy)
    if suffix in (".h5", ".hdf5"):
        kind = _hdf5_format(path)
        if kind in _NOT_CURVES:
            raise UnknownFormatError(path, f"{path} is {_NOT_CURVES[kind]}", tuple(CURVE_FORMATS))
        if kind is None and _hdf5_unreadable(path):
            raise CurveDataError(f"{base}[*]", "file", "not a readable HDF5 file (h5py cannot open it): the file is "
                                                       "truncated or damaged", path=path)
    for fmt in CURVE_FORMATS.values():
        if suffix in fmt.suffixes and fmt.detect is None:
            return _read(fmt, path, options, lazy)
    known = sorted({s for f in CURVE_FORMATS.values() for s in f.suffixes})
    raise UnknownFormatError(path, f"{path}: unknown force-curve file type {suffix!r}; known suffixes: {known} "
                                   f"(or pass format= one of {sorted(CURVE_FORMATS)})", tuple(CURVE_FORMATS))


def _hdf5_unreadable(path) -> bool:
    """True if the file starts with HDF5's signature (at offset 0; user blocks aside) and h5py cannot open it."""
    import h5py

    with open(path, "rb") as fh:
        head = fh.read(8)
    if head != b"\x89HDF\r\n\x1a\n" and not check_userblock(path):
        return False
    try:
        with h5py.File(path, "r"):
            return False
    except OSError:
        return True


def write_curves(curves, path, format: str | None = None, *, overwrite: bool = False) -> None:
    """Write curves in one of the package's layouts (by suffix: .h5/.hdf5 or .csv, or ``format=``)."""
    path = os.fspath(path)
    if format is None:
        suffix = _suffix(path)
        format = {".h5": "afm_ehd_hdf5", ".hdf5": "afm_ehd_hdf5", ".csv": "afm_ehd_csv"}.get(suffix)
        if format is None:
            raise UnknownFormatError(path, f"{path}: cannot tell the layout from suffix {suffix!r}; use .h5, .hdf5 "
                                           "or .csv, or pass format='afm_ehd_hdf5' / 'afm_ehd_csv'",
                                     tuple(CURVE_FORMATS))
    fmt = CURVE_FORMATS.get(format)
    if fmt is None or fmt.writer is None:
        writable = sorted(k for k, f in CURVE_FORMATS.items() if f.writer is not None)
        raise UnknownFormatError(path, f"cannot write format {format!r}; writable: {writable}", tuple(CURVE_FORMATS))
    fmt.writer(curves, path, overwrite=overwrite)
