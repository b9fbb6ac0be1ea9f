"""Writing a result to HDF5 as it is computed: :class:`ResultWriter`.

Layout (format ``afm_ehd.result``, version :data:`~afm_ehd.io.FORMAT_VERSION`)::

    /                    attrs: format, format_version, afm_ehd_version, scene (JSON),
                                component_names (JSON list, in order), n_samples,
                                complete (bool), stats (JSON, once complete),
                                created / last_write (unix time), digest
    /time, /apex_height, /gap, /deflection, /force        (n,) float64
    /base_height, /cantilever_deflection                  (n,) float64, only with a cantilever
    /scene                                                 (bytes,) uint8: the scene's UTF-8 JSON, only when
                                                           it exceeds an attribute's room (a measured
                                                           motion's samples); the attribute then names it
    /regime                                                (n,) ASCII strings
    /force_components/<name>, /pressure_components/<name>  (n,) float64
    /profiles            (only if profiles are stored) attrs: n_profiles
        /r (nr,), /time (m,), /pressure, /deflection, /gap (m, nr) float64

Every dataset carries a ``units`` attribute and a Fletcher-32 checksum per
chunk; ``digest`` is the SHA-256 of the other attributes. Datasets are
resizable; the committed sample counts ``n_samples`` / ``n_profiles`` (and
the digest) are updated only after every dataset of an append has been
written, so a file whose writer died mid-append reads back consistently
(truncated to the last complete append).
"""
from __future__ import annotations

import json
import os
import sys
import time as _time

import h5py
import numpy as np

from .._version import __version__
from ..results.result import (CANTILEVER_SERIES, PROFILE_UNITS, SERIES, UNITS, SolverStats, _float_array, _increasing, _series,
                              check_component_name, check_components, check_regime)
from ..scene import Scene
from . import _format
from ._files import OutputFile
from .errors import OutputFileError

__all__ = ["ResultWriter"]

#: Bytes reserved beyond the data for HDF5's own bookkeeping at each append
#: (chunk index, object headers, attributes); measured growth is far below.
_METADATA_MARGIN = 64 * 1024


def _new_chunks(n0: int, n1: int, chunk: int) -> int:
    return -(-n1 // chunk) - -(-n0 // chunk)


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
        Replace an existing file (otherwise FileExistsError). The new file is
        then written beside it under a temporary name
        (``<name>.<random>.partial``) and moved over it only by :meth:`close`,
        so the old file survives every failure of the new run.

    Raises
    ------
    FileInUseError
        ``overwrite=True`` and another writer holds ``path`` (its file is
        left untouched); also from :meth:`close` if one took it meanwhile.
    OutputLostError
        From :meth:`append`, :meth:`append_profile` or :meth:`close`: the
        file was deleted or replaced by someone else.
    OutOfSpaceError
        No disk space for the next append: the file is left as after the
        previous one (space for each append is reserved before any of it
        is written).

    Notes
    -----
    All arguments are checked before the file is created, and every append is
    checked before anything is written. Until :meth:`close` is called with
    the run's :class:`SolverStats` the file is marked incomplete:
    :func:`read_result` then needs ``allow_incomplete=True``. Leaving a
    ``with`` block closes the file *without* marking it complete unless
    :meth:`close` was called inside it (:meth:`abandon`).
    """

    def __init__(self, path, scene: Scene, component_names, *, chunk: int = 1024, profile_radii=None,
                 overwrite: bool = False, _atomic: bool = False):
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
        self._out = OutputFile(path, overwrite, atomic=_atomic)

        self.path = self._out.path
        self.scene = scene
        self.component_names = tuple(names)
        self.profile_radii = radii
        self._chunk = int(chunk)
        self._profile_rows = 1 if radii is None else max(1, min(64, (1 << 16) // radii.size))
        self._n = 0
        self._m = 0
        self._last_time = None  # last sample / profile time written: appends must continue after it
        self._last_profile_time = None
        self._closed = False
        self._broken = None  # the error that left the file in an unknown state, if any
        self._out_of_space = False
        self._file = self._out.open(lambda name, mode: h5py.File(name, mode, libver=_format.LIBVER,
                                                                 **_no_hdf5_lock()))
        try:
            self._reserve(self._series_bytes(0, 1) + self._profile_bytes(0, 1))
            self._create(scene_json)
        except BaseException:
            _quiet_close(self._file)
            self._closed = True
            self._out.discard()
            if not self._out.temporary:
                _remove(self.path)
            raise

    # -- layout -------------------------------------------------------------------------------------------------
    @property
    def _series_names(self) -> tuple:
        return SERIES + (CANTILEVER_SERIES if self.scene.cantilever is not None else ())

    def _create(self, scene_json: str) -> None:
        f = self._file
        now = _time.time()
        if len(scene_json) > _format.MAX_SCENE_ATTR:  # HDF5 attributes hold at most 64 kB
            f.create_dataset("scene", data=np.frombuffer(scene_json.encode("utf-8"), dtype=np.uint8),
                             fletcher32=True, chunks=True)
            scene_json = _format.SCENE_IN_DATASET
        f.attrs.update({"format": _format.FORMAT, "format_version": _format.FORMAT_VERSION,
                        "afm_ehd_version": __version__, "scene": scene_json,
                        "component_names": json.dumps(list(self.component_names)), "n_samples": 0,
                        "complete": False, "created": now, "last_write": now})
        chunk = self._chunk

        def series(group, name, unit, dtype=np.float64):
            ds = group.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(chunk,), dtype=dtype,
                                      fletcher32=True)
            ds.attrs["units"] = unit
            return ds

        for name in self._series_names:
            series(f, name, UNITS[name])
        series(f, "regime", "", _format.REGIME_DTYPE)
        fc = f.create_group("force_components")
        pc = f.create_group("pressure_components")
        for k in self.component_names:
            series(fc, k, "N")
            series(pc, k, "Pa")
        if self.profile_radii is not None:
            g = f.create_group("profiles")
            g.attrs["n_profiles"] = 0
            nr = self.profile_radii.size
            r = g.create_dataset("r", data=self.profile_radii, chunks=(nr,), fletcher32=True)
            r.attrs["units"] = PROFILE_UNITS["r"]
            t = g.create_dataset("time", shape=(0,), maxshape=(None,), chunks=(64,), dtype=np.float64,
                                 fletcher32=True)
            t.attrs["units"] = PROFILE_UNITS["time"]
            for k in ("pressure", "deflection", "gap"):
                ds = g.create_dataset(k, shape=(0, nr), maxshape=(None, nr), chunks=(self._profile_rows, nr),
                                      dtype=np.float64, fletcher32=True)
                ds.attrs["units"] = PROFILE_UNITS[k]
        self._seal()
        f.flush()

    def _seal(self) -> None:
        """Store the digest of the attributes (last, so that it commits them)."""
        f = self._file
        n_prof = f["profiles"].attrs["n_profiles"] if "profiles" in f else None
        f.attrs["digest"] = _format.digest(f.attrs, n_prof)

    # -- disk space ------------------------------------------------------------------------------------------------
    def _series_bytes(self, n0: int, n1: int) -> int:
        per_sample = 8 * (len(self._series_names) + 2 * len(self.component_names)) + 8  # + the 7-byte regime, padded
        return _new_chunks(n0, n1, self._chunk) * self._chunk * per_sample

    def _profile_bytes(self, m0: int, m1: int) -> int:
        if self.profile_radii is None:
            return 0
        rows = _new_chunks(m0, m1, self._profile_rows) * self._profile_rows
        return rows * 3 * 8 * self.profile_radii.size + _new_chunks(m0, m1, 64) * 64 * 8 + 8 * self.profile_radii.size

    def _reserve(self, data_bytes: int) -> None:
        self._out.reserve(self._file.id.get_filesize(), 2 * data_bytes + _METADATA_MARGIN)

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

    @property
    def work_path(self) -> str:
        """The file being written now: ``path`` itself, or the temporary file that :meth:`close` moves there."""
        return self._out.work

    def _check_open(self):
        if self._closed:
            raise ValueError(f"ResultWriter for {self.path} is closed")
        if self._broken is not None:
            raise OutputFileError(self._broken.errno or 5, f"writing {self.work_path} failed earlier "
                                  f"({self._broken}); this writer cannot continue", self.path)

    def _write(self, data_bytes: int, fn) -> None:
        """Reserve space, check the file is still ours, then run ``fn`` (the HDF5 writes) and flush."""
        self._out.check_identity()
        try:
            self._reserve(data_bytes)
        except OSError:
            self._out_of_space = True
            raise
        try:
            fn()
            self._file.attrs["last_write"] = _time.time()
            self._seal()
            self._file.flush()
        except (KeyboardInterrupt, SystemExit):
            # a signal between two HDF5 calls (Ctrl-C, the batch's SIGTERM): every call before it completed, so
            # the attributes as they stand describe what was written; sealed, or the close that follows (abandon)
            # would leave them unsealed and the file refused as damaged (SIGINT after 'n_samples', before the
            # digest: one CI run in several)
            self._seal()
            raise
        except Exception as exc:  # HDF5 failed half-way: the file's state is unknown
            self._broken = exc if isinstance(exc, OSError) else OSError(5, str(exc))
            raise OutputFileError(getattr(exc, "errno", None) or 5, f"writing {self.work_path} failed: "
                                  f"{type(exc).__name__}: {exc}", self.path) from exc

    # -- writing ---------------------------------------------------------------------------------------------------
    def append(self, time, apex_height, gap, deflection, force, force_components, pressure_components,
               regime, *, base_height=None, cantilever_deflection=None) -> None:
        """Append a chunk of samples (1-D arrays of equal length; scalars count as one sample).

        ``force_components`` and ``pressure_components`` map each of
        ``component_names`` to an array; ``regime`` is an array of strings or
        one string for the whole chunk; ``base_height`` and
        ``cantilever_deflection`` [m] are given exactly when the scene has a
        cantilever. Everything is validated before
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

        def write():
            for name, a in data.items():
                _extend(f[name], n0, n1, a)
            _extend(f["regime"], n0, n1, np.array(reg.tolist(), dtype=_format.REGIME_DTYPE))
            for name in self.component_names:
                _extend(f["force_components"][name], n0, n1, fc[name])
                _extend(f["pressure_components"][name], n0, n1, pc[name])
            f.attrs["n_samples"] = n1

        self._write(self._series_bytes(n0, n1), write)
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

        def write():
            _extend(g["time"], m0, m1, t)
            for name, a in arrays.items():
                _extend(g[name], m0, m1, a)
            g.attrs["n_profiles"] = m1

        self._write(self._profile_bytes(m0, m1), write)
        self._m = m1
        self._last_profile_time = float(t[-1])

    def close(self, stats: SolverStats) -> None:
        """Write the run's statistics, mark the file complete, close it and (for ``overwrite``) move it into place.

        If this raises (OutOfSpaceError, OutputLostError, FileInUseError) the
        writer is left open: :meth:`abandon` it.
        """
        self._check_open()
        if not isinstance(stats, SolverStats):
            raise TypeError(f"stats must be a SolverStats, got {type(stats).__name__}")
        f = self._file

        def write():
            f.attrs["stats"] = json.dumps(stats.to_dict())
            f.attrs["complete"] = True

        self._write(0, write)
        end = int(f.id.get_filesize())  # HDF5's end of allocation; closing only gives space back
        f.close()
        self._closed = True
        try:
            self._out.trim(end)
            self._out.commit()
        except BaseException:
            self._out.discard() if self._out.atomic else self._out.release()
            raise
        self._out.release()

    def abandon(self) -> None:
        """Close the file without marking it complete (what leaving a ``with`` block does).

        A new file stays under ``path`` (readable with
        ``read_result(path, allow_incomplete=True)``). The temporary file of
        ``overwrite`` is removed -- the old file is kept, and a failed
        ``simulate`` hands back its ``partial`` result -- unless the run was
        interrupted (KeyboardInterrupt, SystemExit) after writing samples:
        then it stays as :attr:`work_path` for ``allow_incomplete`` reading.
        """
        if self._closed and self._out._fd is None:
            return
        if not self._closed:
            _quiet_close(self._file)
            self._closed = True
        interrupted = isinstance(sys.exc_info()[1], (KeyboardInterrupt, SystemExit))
        keep = not self._out.atomic and not self._out_of_space and interrupted and (self._n or self._m)
        if self._out.temporary and not keep:
            self._out.discard()
        else:
            self._out.release()

    def __enter__(self) -> "ResultWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.abandon()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"ResultWriter({self.path!r}, {self._n} samples, {self._m} profiles, {state})"


def _no_hdf5_lock() -> dict:
    # the writer holds its own flock on the file (see _files); HDF5's flock on a second
    # descriptor of the same file would conflict with it
    from ._files import fcntl

    return {"locking": False} if fcntl is not None else {}


def _quiet_close(f) -> None:
    try:
        f.close()
    except Exception:  # an HDF5 file whose last write failed may refuse to close cleanly
        pass


def _remove(path: str) -> None:
    try:
        os.remove(path)
    except OSError:
        pass


def _map(comps, fn):
    if hasattr(comps, "items"):
        return {k: fn(v) for k, v in comps.items()}
    return comps


def _extend(ds, i0: int, i1: int, values) -> None:
    ds.resize(i1, axis=0)
    ds[i0:i1] = values

