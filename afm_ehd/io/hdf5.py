"""Whole result files: :func:`write_result` and :func:`read_result` (exact round trip).

The layout is described in :mod:`afm_ehd.io.writer`; files are checked when
read -- Fletcher-32 checksums of every dataset chunk, HDF5's metadata
checksums, the ``digest`` of the attributes, and the consistency of the
attributes with the datasets -- and refused as damaged if any check fails.
"""
from __future__ import annotations

import json
import math
import os

import h5py
import numpy as np

from .._version import __version__
from ..results.result import CANTILEVER_SERIES, PROFILE_KEYS, SERIES, Result, SolverStats
from ..scene import RigidWall, Scene
from . import _format
from ._files import check_new_path, fspath
from ._format import FORMAT, FORMAT_VERSION
from .writer import ResultWriter
from .._core.errors import AfmEhdError

__all__ = ["ResultFile", "ResultWriter", "read_result", "write_result", "FORMAT", "FORMAT_VERSION"]

_COUPLING_ORDER = ("rigid", "one-way", "two-way")


# -- whole results ---------------------------------------------------------------------------------------------------
def write_result(result: Result, path, *, overwrite: bool = False) -> None:
    """Write ``result`` to the HDF5 file ``path`` (read it back exactly with :func:`read_result`).

    The file is written under a temporary name in the same directory and
    moved into place only once complete, so a failure (or a refused input)
    never leaves a half-written file, and ``overwrite=True`` keeps the old file
    until the new one is whole.

    Parameters
    ----------
    result : Result
    path : str or path-like
    overwrite : bool
        Replace an existing file (never one another run is writing).

    Raises
    ------
    TypeError
        ``result`` is not a Result, ``path`` is not a file name or
        ``overwrite`` is not a bool.
    FileExistsError, IsADirectoryError, FileNotFoundError
        ``path`` exists (without ``overwrite=True``), is a directory, or its
        directory does not exist.
    FileInUseError
        ``overwrite=True`` but another run is writing ``path``.
    OutOfSpaceError
        The disk is full; the old file (if any) is kept and no temporary
        file is left behind.
    """
    if not isinstance(result, Result):
        raise TypeError(f"result must be a Result, got {type(result).__name__}")
    n = result.n_samples
    radii = None if result.profiles is None else result.profiles["r"]
    writer = ResultWriter(path, result.scene, result.component_names, chunk=max(1, min(n, 1 << 16)),
                          profile_radii=radii, overwrite=overwrite, _atomic=True)
    try:
        extra = {k: getattr(result, k) for k in CANTILEVER_SERIES if getattr(result, k) is not None}
        writer.append(result.time, result.apex_height, result.gap, result.deflection, result.force,
                      result.force_components, result.pressure_components, result.regime, **extra)
        if result.profiles is not None:
            p = result.profiles
            writer.append_profile(p["time"], p["pressure"], p["deflection"], p["gap"])
        writer.close(result.stats)
    finally:
        writer.abandon()


class ResultFile:
    """The HDF5 file a run writes as it goes: the :class:`~afm_ehd.results.ResultSink` of
    ``afm_ehd.simulate(..., output=path)``.

    :meth:`reserve` checks ``path`` (the errors :class:`ResultWriter` would
    meet, before the run does any work); :meth:`open` creates the
    :class:`ResultWriter` once the run knows its components and profile radii;
    the appends and :meth:`close` go to it; :meth:`abandon` leaves the file
    incomplete unless it was closed (read it with ``read_result(path,
    allow_incomplete=True)``).

    Parameters
    ----------
    path : str or path-like
        File to create.
    overwrite : bool
        Replace an existing file (see :class:`ResultWriter`).
    """

    def __init__(self, path, overwrite: bool = False):
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path must be a file name (str or path), got {type(path).__name__} {path!r}")
        if not isinstance(overwrite, bool):
            raise TypeError(f"overwrite must be True or False, got {overwrite!r}")
        self.path, self.overwrite = path, overwrite
        self.writer = None

    def reserve(self) -> None:
        check_new_path(self.path, self.overwrite)

    def open(self, scene, component_names, profile_radii) -> None:
        self.writer = ResultWriter(self.path, scene, component_names, overwrite=self.overwrite,
                                   profile_radii=profile_radii)

    def append(self, *args, **kwargs) -> None:
        self.writer.append(*args, **kwargs)

    def append_profile(self, time, pressure, deflection, gap) -> None:
        self.writer.append_profile(time, pressure, deflection, gap)

    def close(self, stats) -> None:
        self.writer.close(stats)

    def abandon(self) -> None:
        if self.writer is not None and not self.writer.closed:
            self.writer.abandon()


class _FileError(AfmEhdError, ValueError):
    """A file-level problem already described with the path (not re-wrapped as 'damaged')."""


def _open_for_reading(path) -> h5py.File:
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a directory, not an afm_ehd result file")
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path} does not exist")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        first = exc
    # A run still writing holds the file's lock (in another process, or this one
    # with different locking flags): allow peeking at what it has flushed so far.
    if "unable to lock file" in str(first).lower() or "locking flag values don't match" in str(first).lower():
        try:
            return h5py.File(path, "r", locking=False)
        except OSError as exc:
            first = exc
    what = "truncated (copied or written incompletely)" if "truncated" in str(first).lower() else "not a readable HDF5 file"
    raise _FileError(f"{path} is {what}: {first}") from None


def read_result(path, allow_incomplete: bool = False) -> Result:
    """Read a :class:`Result` written by :func:`write_result`, :class:`ResultWriter` or ``simulate(output=...)``.

    Arrays, scene, component order, regimes and stats round-trip exactly.

    Parameters
    ----------
    path : str or path-like
    allow_incomplete : bool
        Read a file whose writer never called ``close`` (a run that crashed or
        is still going): every completed append is returned, with stats
        ``message="incomplete"`` (counts 0, tolerance nan, wall time from the
        file's creation to its last write).

    Raises
    ------
    TypeError
        ``path`` is not a file name, or ``allow_incomplete`` is not a bool.
    FileNotFoundError, IsADirectoryError
        ``path`` does not exist or is a directory.
    ValueError
        If the file is not HDF5, is truncated, is not an afm_ehd result, is
        of a newer format, is incomplete and ``allow_incomplete`` is False, or
        is damaged (a checksum that does not match -- of a dataset chunk, of
        HDF5's metadata or of the attributes' digest --, a missing, extra or
        malformed group, dataset or attribute, or stored values that fail
        :class:`Result`'s checks); the message names the file and what is
        wrong.
    """
    path = fspath(path)
    if not isinstance(allow_incomplete, (bool, np.bool_)):
        raise TypeError(f"allow_incomplete must be True or False, got {type(allow_incomplete).__name__} "
                        f"{allow_incomplete!r}")
    try:
        return _read(path, allow_incomplete)
    except _FileError as exc:
        raise ValueError(str(exc)) from None
    except (KeyError, json.JSONDecodeError, TypeError, ValueError, AttributeError, OSError, RuntimeError,
            IndexError, OverflowError) as exc:  # h5py reports bad checksums and broken metadata in several ways
        if isinstance(exc, (FileNotFoundError, IsADirectoryError)):
            raise
        raise ValueError(f"{path} is a damaged afm_ehd result file: {type(exc).__name__}: {exc}") from None


def _dataset(group, name: str, ndim: int = 1):
    obj = group.get(name)
    if not isinstance(obj, h5py.Dataset):
        what = "missing" if obj is None else f"a {type(obj).__name__}, not a dataset"
        raise KeyError(f"{group.name.rstrip('/')}/{name} is {what}")
    if obj.ndim != ndim:
        raise ValueError(f"{obj.name} must be {ndim}-D, has shape {obj.shape}")
    return obj


def _count_attr(attrs, name: str, stored: int, what: str) -> int:
    n = attrs[name]
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or not 0 <= n <= stored:
        shown = int(n) if isinstance(n, np.integer) else n
        raise ValueError(f"attribute {name} = {shown!r} must be an integer between 0 and the {stored} {what} "
                         "stored")
    return int(n)


class _Attrs:
    """Attribute access that names a missing attribute (HDF5's own message may not)."""

    def __init__(self, attrs):
        self._a = attrs

    def __getitem__(self, name):
        if name not in self._a:
            raise KeyError(f"attribute {name} is missing")
        return self._a[name]

    def get(self, name, default=None):
        return self._a.get(name, default)


def _read(path, allow_incomplete):
    with _open_for_reading(path) as f:
        a = _Attrs(f.attrs)
        if a.get("format") != FORMAT:
            fmt = a.get("format")
            fmt = fmt.decode(errors="replace") if isinstance(fmt, bytes) else fmt
            raise _FileError(f"{path} is not an afm_ehd result file (format attribute {fmt!r}, expected {FORMAT!r})")
        version = a["format_version"]
        if isinstance(version, (bool, np.bool_)) or not isinstance(version, (int, np.integer)):
            raise ValueError(f"attribute format_version = {version!r} is not an integer")
        if version > FORMAT_VERSION:
            raise _FileError(f"{path} has result format version {int(version)}, newer than this afm_ehd "
                             f"({__version__}) reads (<= {FORMAT_VERSION}); upgrade afm_ehd")
        checked = version >= 2
        complete = a["complete"]
        if not isinstance(complete, (bool, np.bool_)):
            raise ValueError(f"attribute complete = {complete!r} is not a bool")
        complete = bool(complete)
        datasets = {k: _dataset(f, k) for k in (*SERIES, "regime")}
        stored = min(d.shape[0] for d in datasets.values())
        n = _count_attr(a, "n_samples", stored, "samples")
        if not complete and not allow_incomplete:
            raise _FileError(f"{path} is incomplete: the run writing it never finished (ResultWriter.close was "
                             f"not called; it crashed or is still running). Read the {n} "
                             f"samples saved so far with read_result(path, allow_incomplete=True)")
        scene = Scene.from_dict(json.loads(_scene_json(f, a)))
        names = json.loads(a["component_names"])
        if not isinstance(names, list) or not all(isinstance(k, str) for k in names):
            raise ValueError(f"attribute component_names = {a['component_names']!r} is not a JSON list of names")
        if checked:
            _check_filters(f)
        series = {k: datasets[k][:n] for k in SERIES}
        spring = {}
        if scene.cantilever is not None:
            for k in CANTILEVER_SERIES:
                d = _dataset(f, k)
                if d.shape[0] < n:
                    raise ValueError(f"{d.name} stores {d.shape[0]} samples, fewer than n_samples = {n}")
                spring[k] = d[:n]
        elif checked and any(k in f for k in CANTILEVER_SERIES):
            raise ValueError(f"the file holds cantilever series {[k for k in CANTILEVER_SERIES if k in f]} but its "
                             "scene has no cantilever")
        if checked:
            regime = np.char.decode(datasets["regime"][:n], "ascii") if n else np.array([], dtype="<U1")
        else:
            regime = datasets["regime"].asstr()[:n]
        fc, pc = {}, {}
        for group, out in (("force_components", fc), ("pressure_components", pc)):
            g = f.get(group)
            if not isinstance(g, h5py.Group):
                raise KeyError(f"group /{group} is missing")
            extra = sorted(set(g.keys()) - set(names))
            if checked and extra:
                raise ValueError(f"/{group} holds the datasets {extra} that the attribute component_names "
                                 f"({names}) does not list")
            for k in names:
                d = _dataset(g, k)
                if d.shape[0] < n:
                    raise ValueError(f"{d.name} stores {d.shape[0]} samples, fewer than n_samples = {n}")
                out[k] = d[:n]
        profiles = None
        if "profiles" in f:
            g = f["profiles"]
            if not isinstance(g, h5py.Group):
                raise KeyError("/profiles is not a group")
            ds = {k: _dataset(g, k, 1 if k in ("time", "r") else 2) for k in PROFILE_KEYS}
            m = _count_attr(_Attrs(g.attrs), "n_profiles", min(ds[k].shape[0] for k in PROFILE_KEYS if k != "r"),
                            "profiles")
            profiles = {k: (ds[k][:] if k == "r" else ds[k][:m]) for k in PROFILE_KEYS}
        if complete:
            stats = SolverStats.from_dict(json.loads(a["stats"]))
        else:
            stats = SolverStats(0, 0, 0, 0, max(0.0, float(a["last_write"]) - float(a["created"])),
                                _incomplete_regime(regime, scene), math.nan, "incomplete")
        if checked:  # last, so that a malformed attribute is reported by name first
            _check_digest(f)
    regime = np.array(list(regime), dtype=str) if n else np.array([], dtype="<U1")
    return Result(scene, series["time"], series["apex_height"], series["gap"], series["deflection"],
                  series["force"], fc, pc, regime, profiles, stats, **spring)


def _scene_json(f, a) -> str:
    text = a["scene"]
    if text == _format.SCENE_IN_DATASET:
        d = _dataset(f, "scene")
        return d[:].tobytes().decode("utf-8")
    return text


def _check_digest(f) -> None:
    stored = f.attrs.get("digest")
    n_prof = f["profiles"].attrs.get("n_profiles") if isinstance(f.get("profiles"), h5py.Group) else None
    if isinstance(stored, bytes):
        stored = stored.decode(errors="replace")
    if not isinstance(stored, str):
        raise ValueError("attribute digest is missing")
    if stored != _format.digest(f.attrs, n_prof):
        raise ValueError("the attributes do not match their stored digest (an attribute was changed after "
                         "the file was written)")


def _check_filters(f) -> None:
    """Every dataset of a checked format carries its Fletcher-32 checksums (so none was swapped in without)."""
    missing = []
    f.visititems(lambda name, obj: missing.append(name) if isinstance(obj, h5py.Dataset) and not obj.fletcher32
                 else None)
    if missing:
        raise ValueError(f"datasets without their checksum filter: {missing[:5]}")


def _incomplete_regime(regime, scene: Scene) -> str:
    """The most coupled regime among the saved samples (for an incomplete file's stats)."""
    used = set(regime.tolist())
    for r in reversed(_COUPLING_ORDER):
        if r in used:
            return r
    if isinstance(scene.wall, RigidWall):
        return "rigid"
    try:
        return scene.describe().coupling
    except Exception:  # an estimate only; never fail a read over it
        return "two-way"
