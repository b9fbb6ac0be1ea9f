"""HDF5 files of :class:`~afm_ehd.results.Result`: exact round trip and incremental writing.

Layout (format ``afm_ehd.result``, version :data:`FORMAT_VERSION`)::

    /                    attrs: format, format_version, afm_ehd_version, scene (JSON),
                                component_names (JSON list, in order), n_samples,
                                complete (bool), stats (JSON, once complete),
                                created / last_write (unix time)
    /time, /apex_height, /gap, /deflection, /force        (n,) float64
    /base_height, /cantilever_deflection                  (n,) float64, only with a cantilever
    /regime                                                (n,) UTF-8 strings
    /force_components/<name>, /pressure_components/<name>  (n,) float64
    /profiles            (only if profiles are stored) attrs: n_profiles
        /r (nr,), /time (m,), /pressure, /deflection, /gap (m, nr) float64

Every dataset carries a ``units`` attribute. Datasets are resizable; the
committed sample counts ``n_samples`` / ``n_profiles`` are updated only after
every dataset of an append has been written, so a file whose writer died
mid-append reads back consistently (truncated to the last complete append).
"""
from __future__ import annotations

import json
import math
import os
import time as _time

import h5py
import numpy as np

from .. import __version__
from ..results.result import (CANTILEVER_SERIES, PROFILE_KEYS, PROFILE_UNITS, SERIES, UNITS, Result, SolverStats,
                              _float_array,
                              _increasing, _series, check_component_name, check_components, check_regime)
from ..scene import RigidWall, Scene

__all__ = ["ResultWriter", "read_result", "write_result", "FORMAT", "FORMAT_VERSION"]

FORMAT = "afm_ehd.result"
FORMAT_VERSION = 1
_STR = h5py.string_dtype("utf-8")
_COUPLING_ORDER = ("rigid", "one-way", "two-way")
#: Scene JSON longer than this is stored in the dataset /scene (HDF5 attributes hold at most 64 kB).
_MAX_ATTR = 32_000
_SCENE_IN_DATASET = "@dataset /scene"


def _scene_json(f) -> str:
    text = f.attrs["scene"]
    if text == _SCENE_IN_DATASET:
        return _dataset(f, "scene", 0).asstr()[()]
    return text


def _fspath(path, name: str = "path") -> str:
    try:
        path = os.fspath(path)
    except TypeError:
        raise TypeError(f"{name} must be a str or path-like file name, got {type(path).__name__} {path!r}") from None
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not path:
        raise ValueError(f"{name} must be a non-empty file name")
    return path


def _check_new_path(path, overwrite: bool) -> str:
    """Validate a file to be created: FileExistsError / IsADirectoryError / FileNotFoundError before any work."""
    path = _fspath(path)
    if not isinstance(overwrite, (bool, np.bool_)):
        raise TypeError(f"overwrite must be True or False, got {type(overwrite).__name__} {overwrite!r}")
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a directory")
    if os.path.exists(path) and not overwrite:
        raise FileExistsError(f"{path} already exists; pass overwrite=True to replace it")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise FileNotFoundError(f"cannot create {path}: the directory {parent} does not exist")
    return path


class ResultWriter:
    """Write a result to HDF5 as it is computed, flushing after every append.

    Parameters
    ----------
    path : str or path-like
        File to create.
    scene : Scene
        The scene being simulated.
    component_names : sequence of str
        Force / pressure components, in order (e.g. ``["hydrodynamic",
        "van_der_waals", "double_layer"]``).
    chunk : int
        HDF5 chunk length of the time series, in samples (default 1024).
    profile_radii : (nr,) array or None
        Radii [m] of the radial profiles to be stored with
        :meth:`append_profile`; None for no profiles.
    overwrite : bool
        Replace an existing file (otherwise FileExistsError).

    Notes
    -----
    All arguments are checked before the file is created, and every append is
    checked before anything is written. Until :meth:`close` is called with
    the run's :class:`SolverStats` the file is marked incomplete:
    :func:`read_result` then needs ``allow_incomplete=True``. Leaving a
    ``with`` block closes the file *without* marking it complete unless
    :meth:`close` was called inside it.
    """

    def __init__(self, path, scene: Scene, component_names, *, chunk: int = 1024, profile_radii=None,
                 overwrite: bool = False):
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
        if isinstance(component_names, str):
            raise ValueError(f"component_names must be a sequence of names, got the string {component_names!r}")
        if component_names is None or not hasattr(component_names, "__iter__"):
            raise TypeError(f"component_names must be a sequence of names, got {type(component_names).__name__} "
                            f"{component_names!r}")
        names = [check_component_name("component_names", k) for k in component_names]
        if len(set(names)) != len(names):
            raise ValueError(f"component_names must be unique, got {names}")
        if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
            raise ValueError(f"chunk must be a positive integer (samples per HDF5 chunk), got {chunk!r}")
        radii = None
        if profile_radii is not None:
            radii = _increasing("profile_radii", _float_array("profile_radii", profile_radii, 1))
            if radii.size == 0:
                raise ValueError("profile_radii must hold at least one radius")
            if radii[0] < 0:
                raise ValueError(f"profile_radii must be >= 0 m, got profile_radii[0] = {float(radii[0])!r}")
        scene_json = json.dumps(scene.to_dict())
        path = _check_new_path(path, overwrite)

        self.path = path
        self.scene = scene
        self.component_names = tuple(names)
        self.profile_radii = radii
        self._n = 0
        self._m = 0
        self._last_time = None  # last sample / profile time written: appends must continue after it
        self._last_profile_time = None
        self._closed = False
        self._file = h5py.File(path, "w" if overwrite else "x")
        try:
            self._create(scene_json, int(chunk))
        except BaseException:
            self._file.close()
            os.remove(path)
            raise

    def _create(self, scene_json: str, chunk: int) -> None:
        f = self._file
        now = _time.time()
        if len(scene_json) > _MAX_ATTR:  # a measured motion's samples: attributes hold at most 64 kB
            f.create_dataset("scene", data=scene_json, dtype=_STR)
            scene_json = _SCENE_IN_DATASET
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "afm_ehd_version": __version__,
                        "scene": scene_json, "component_names": json.dumps(list(self.component_names)),
                        "n_samples": 0, "complete": False, "created": now, "last_write": now})

        def series(group, name, unit, dtype=np.float64):
            ds = group.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(chunk,), dtype=dtype)
            ds.attrs["units"] = unit
            return ds

        for name in SERIES + (CANTILEVER_SERIES if self.scene.cantilever is not None else ()):
            series(f, name, UNITS[name])
        series(f, "regime", "", _STR)
        fc = f.create_group("force_components")
        pc = f.create_group("pressure_components")
        for k in self.component_names:
            series(fc, k, "N")
            series(pc, k, "Pa")
        if self.profile_radii is not None:
            g = f.create_group("profiles")
            g.attrs["n_profiles"] = 0
            nr = self.profile_radii.size
            r = g.create_dataset("r", data=self.profile_radii)
            r.attrs["units"] = PROFILE_UNITS["r"]
            t = g.create_dataset("time", shape=(0,), maxshape=(None,), chunks=(64,), dtype=np.float64)
            t.attrs["units"] = PROFILE_UNITS["time"]
            rows = max(1, min(64, (1 << 16) // nr))
            for k in ("pressure", "deflection", "gap"):
                ds = g.create_dataset(k, shape=(0, nr), maxshape=(None, nr), chunks=(rows, nr), dtype=np.float64)
                ds.attrs["units"] = PROFILE_UNITS[k]
        f.flush()

    # -- state ------------------------------------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Samples written so far."""
        return self._n

    @property
    def n_profiles(self) -> int:
        return self._m

    @property
    def closed(self) -> bool:
        return self._closed

    def _check_open(self):
        if self._closed:
            raise ValueError(f"ResultWriter for {self.path} is closed")

    # -- writing ---------------------------------------------------------------------------------------------------
    def append(self, time, apex_height, gap, deflection, force, force_components, pressure_components,
               regime, *, base_height=None, cantilever_deflection=None) -> None:
        """Append a chunk of samples (1-D arrays of equal length; scalars count as one sample).

        ``force_components`` and ``pressure_components`` map each of
        ``component_names`` to an array; ``regime`` is an array of strings or
        one string for the whole chunk. Everything is validated before
        anything is written; the file is flushed afterwards.
        """
        self._check_open()
        def one(v):
            return [v] if np.ndim(v) == 0 else v

        t = _float_array("time", one(time), 1)
        k = t.size
        data = {"time": t}
        for name, value in (("apex_height", apex_height), ("gap", gap), ("deflection", deflection),
                            ("force", force)):
            data[name] = _series(name, one(value), k)
        for name, value in (("base_height", base_height), ("cantilever_deflection", cantilever_deflection)):
            if (value is None) != (self.scene.cantilever is None):
                raise ValueError(f"{name} must be given exactly when the scene has a cantilever")
            if value is not None:
                data[name] = _series(name, one(value), k)
        fc = check_components("force_components", _map(force_components, one), k, self.component_names)
        pc = check_components("pressure_components", _map(pressure_components, one), k, self.component_names)
        reg = check_regime("regime", regime, k)
        _increasing("time", t, self._last_time)
        if k == 0:
            return
        n0, n1 = self._n, self._n + k
        f = self._file
        for name, a in data.items():
            _extend(f[name], n0, n1, a)
        _extend(f["regime"], n0, n1, np.array(reg.tolist(), dtype=object))
        for name in self.component_names:
            _extend(f["force_components"][name], n0, n1, fc[name])
            _extend(f["pressure_components"][name], n0, n1, pc[name])
        f.attrs["n_samples"] = n1
        f.attrs["last_write"] = _time.time()
        f.flush()
        self._n = n1
        self._last_time = float(t[-1])

    def append_profile(self, time, pressure, deflection, gap) -> None:
        """Append radial profiles at one time (``time`` scalar, arrays ``(nr,)``) or
        several (``time`` ``(k,)``, arrays ``(k, nr)``), on ``profile_radii``."""
        self._check_open()
        if self.profile_radii is None:
            raise ValueError("this ResultWriter stores no profiles: create it with profile_radii=...")
        nr = self.profile_radii.size
        single = np.ndim(time) == 0
        t = _float_array("time", [time] if single else time, 1)
        k = t.size
        arrays = {}
        for name, value in (("pressure", pressure), ("deflection", deflection), ("gap", gap)):
            a = _float_array(name, value, 1 if single else 2)
            if single:
                a = a.reshape(1, -1)
            if a.shape != (k, nr):
                raise ValueError(f"{name} must have shape {(nr,) if single else (k, nr)} "
                                 f"(times x profile_radii), got {np.shape(value)}")
            arrays[name] = a
        _increasing("time", t, self._last_profile_time)
        if k == 0:
            return
        g = self._file["profiles"]
        m0, m1 = self._m, self._m + k
        _extend(g["time"], m0, m1, t)
        for name, a in arrays.items():
            _extend(g[name], m0, m1, a)
        g.attrs["n_profiles"] = m1
        self._file.attrs["last_write"] = _time.time()
        self._file.flush()
        self._m = m1
        self._last_profile_time = float(t[-1])

    def close(self, stats: SolverStats) -> None:
        """Write the run's statistics, mark the file complete and close it."""
        self._check_open()
        if not isinstance(stats, SolverStats):
            raise TypeError(f"stats must be a SolverStats, got {type(stats).__name__}")
        f = self._file
        f.attrs["stats"] = json.dumps(stats.to_dict())
        f.attrs["complete"] = True
        f.attrs["last_write"] = _time.time()
        f.flush()
        f.close()
        self._closed = True

    def abandon(self) -> None:
        """Close the file without marking it complete (what leaving a ``with`` block does)."""
        if not self._closed:
            self._file.close()
            self._closed = True

    def __enter__(self) -> "ResultWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.abandon()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"ResultWriter({self.path!r}, {self._n} samples, {self._m} profiles, {state})"


def _map(comps, fn):
    if hasattr(comps, "items"):
        return {k: fn(v) for k, v in comps.items()}
    return comps


def _extend(ds, i0: int, i1: int, values) -> None:
    ds.resize(i1, axis=0)
    ds[i0:i1] = values


# -- whole results ---------------------------------------------------------------------------------------------------
def write_result(result: Result, path, *, overwrite: bool = False) -> None:
    """Write ``result`` to ``path`` (see :meth:`Result.to_hdf5`).

    The file is written under a temporary name in the same directory and
    renamed into place only once complete, so a failure (or a refused input)
    never leaves a half-written file, and ``overwrite=True`` keeps the old file
    until the new one is whole.

    Raises
    ------
    TypeError
        ``result`` is not a Result, ``path`` is not a file name or
        ``overwrite`` is not a bool.
    FileExistsError, IsADirectoryError, FileNotFoundError
        ``path`` exists (without ``overwrite=True``), is a directory, or its
        directory does not exist.
    """
    if not isinstance(result, Result):
        raise TypeError(f"result must be a Result, got {type(result).__name__}")
    path = _check_new_path(path, overwrite)
    n = result.n_samples
    radii = None if result.profiles is None else result.profiles["r"]
    head, tail = os.path.split(os.path.abspath(path))
    tmp = os.path.join(head, f".{tail}.{os.getpid()}.{_time.monotonic_ns()}.partial")
    writer = ResultWriter(tmp, result.scene, result.component_names, chunk=max(1, min(n, 1 << 16)),
                          profile_radii=radii)
    try:
        extra = {k: getattr(result, k) for k in CANTILEVER_SERIES if getattr(result, k) is not None}
        writer.append(result.time, result.apex_height, result.gap, result.deflection, result.force,
                      result.force_components, result.pressure_components, result.regime, **extra)
        if result.profiles is not None:
            p = result.profiles
            writer.append_profile(p["time"], p["pressure"], p["deflection"], p["gap"])
        writer.close(result.stats)
        if os.path.exists(path) and not overwrite:  # created by someone else meanwhile
            raise FileExistsError(f"{path} already exists; pass overwrite=True to replace it")
        os.replace(tmp, path)
    except BaseException:
        writer.abandon()
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class _FileError(ValueError):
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
    # A run still writing in another process holds the HDF5 file lock:
    # allow peeking at what it has flushed so far.
    if "unable to lock file" in str(first).lower():
        try:
            return h5py.File(path, "r", locking=False)
        except OSError as exc:
            first = exc
    what = "truncated (copied or written incompletely)" if "truncated" in str(first).lower() else "not a readable HDF5 file"
    raise _FileError(f"{path} is {what}: {first}") from None


def read_result(path, allow_incomplete: bool = False) -> Result:
    """Read a :class:`Result` written by :meth:`Result.to_hdf5` or :class:`ResultWriter`.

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
        is damaged (a missing or malformed group, dataset or attribute, or
        stored values that fail :class:`Result`'s checks); the message names
        the file and what is wrong.
    """
    path = _fspath(path)
    if not isinstance(allow_incomplete, (bool, np.bool_)):
        raise TypeError(f"allow_incomplete must be True or False, got {type(allow_incomplete).__name__} "
                        f"{allow_incomplete!r}")
    try:
        return _read(path, allow_incomplete)
    except _FileError as exc:
        raise ValueError(str(exc)) from None
    except (KeyError, json.JSONDecodeError, TypeError, ValueError, AttributeError, OSError) as exc:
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


def _read(path, allow_incomplete):
    with _open_for_reading(path) as f:
        a = f.attrs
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
        scene = Scene.from_dict(json.loads(_scene_json(f)))
        names = json.loads(a["component_names"])
        if not isinstance(names, list) or not all(isinstance(k, str) for k in names):
            raise ValueError(f"attribute component_names = {a['component_names']!r} is not a JSON list of names")
        series = {k: datasets[k][:n] for k in SERIES}
        extra = {}
        if scene.cantilever is not None:
            for k in CANTILEVER_SERIES:
                d = _dataset(f, k)
                if d.shape[0] < n:
                    raise ValueError(f"{d.name} stores {d.shape[0]} samples, fewer than n_samples = {n}")
                extra[k] = d[:n]
        regime = datasets["regime"].asstr()[:n]
        fc, pc = {}, {}
        for group, out in (("force_components", fc), ("pressure_components", pc)):
            g = f.get(group)
            if not isinstance(g, h5py.Group):
                raise KeyError(f"group /{group} is missing")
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
            m = _count_attr(g.attrs, "n_profiles", min(ds[k].shape[0] for k in PROFILE_KEYS if k != "r"),
                            "profiles")
            profiles = {k: (ds[k][:] if k == "r" else ds[k][:m]) for k in PROFILE_KEYS}
        if complete:
            stats = SolverStats.from_dict(json.loads(a["stats"]))
        else:
            stats = SolverStats(0, 0, 0, 0, max(0.0, float(a["last_write"]) - float(a["created"])),
                                _incomplete_regime(regime, scene), math.nan, "incomplete")
    regime = np.array(list(regime), dtype=str) if n else np.array([], dtype="<U1")
    return Result(scene, series["time"], series["apex_height"], series["gap"], series["deflection"],
                  series["force"], fc, pc, regime, profiles, stats, **extra)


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
