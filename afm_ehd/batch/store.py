"""The batch store: one HDF5 file, one group per finished task, written by one process.

Layout (format ``afm_ehd.batch``, version :data:`FORMAT_VERSION`)::

    /                     attrs: format, format_version, afm_ehd_version, created
    /tasks/<key>          attrs: kind, label, params (JSON), options (JSON), status ("ok" | "failed"),
                                 error_type, error_message, traceback, warnings (JSON), meta (JSON),
                                 timing (JSON), elapsed [s], cpu_time [s], worker, peak_rss [bytes], stored_at,
                                 seq (int: the order of writing), sha256 (written last)
        /<name>           one dataset per array of the record (fletcher32 checksummed)

The ``sha256`` attribute covers the record's arrays, its JSON part, status and
error, and is written after everything else, then the file is flushed. A group
without it, or whose content no longer matches it, is a write torn by a killed
process: readers skip it and :meth:`BatchStore.open` (for writing) deletes it,
so the task runs again.

Opening does not re-read every record (about 1 ms each for a force-curve fit):
the one writer numbers its records (``seq``, one more than the highest in the
file) and writes them one after the other, each flushed before the next is
begun. A killed writer leaves exactly the writes it issued, in order, so if
any part of record ``n`` is in the file, the flush of every earlier record
completed: only the record with the highest ``seq`` can be torn. Opening reads
each record's object header (``sha256`` present? ``seq``, ``stored_at``,
``status``: ~0.1 ms a record) and re-reads and checks in full only the last
one written and those without ``seq`` (stores of the first release, records
written after a write that failed half-way): O(1) records after a kill, none
extra after a clean close, no marker to keep. Replacing a record flushes its
deletion before the new one is written, so HDF5 cannot reuse its space while a
link to it could still be in the file. ``verify=True`` re-reads everything,
for damage of any other kind (a crashed machine, a bad disk or copy); a
damaged record found when read raises :class:`StoreError`.

What a cut flush can do to HDF5's own structures: HDF5 writes the metadata of
a flush in address order, so a kill inside the flush can leave the ``tasks``
group's B-tree pointing at nodes not yet written. Measured over every write
of a few records added and replaced (``tests/test_batch_resume.py``): about a
third of the cuts inside a flush leave a file whose list of records cannot be
read (:class:`StoreError`, "move it aside") and a few per cent lose links to
earlier records (those tasks run again); no cut gave a record another write's
content. Everything before the last flush survives a writer killed between
flushes. A flush takes ~0.4 ms of the ~3 ms a force-curve record takes to
write, so at 30 records a second a kill lands inside one 1 % of the time;
Ctrl-C (SIGINT) never does (Python raises KeyboardInterrupt between HDF5
calls), SIGTERM and SIGKILL can.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time as _time
from dataclasses import dataclass, field

import h5py
import numpy as np
from h5py import h5a, h5o, h5t

from ..physics._checks import shown as _shown
from .._version import __version__
from .._core.errors import AfmEhdError

__all__ = ["BatchStore", "TaskRecord", "StoreError", "FORMAT", "FORMAT_VERSION"]

FORMAT = "afm_ehd.batch"
FORMAT_VERSION = 1
_STATUSES = ("ok", "failed")


class StoreError(AfmEhdError, ValueError):
    """A batch store that cannot be used: not a batch store, damaged beyond repair, or of another format version."""


@dataclass(frozen=True, eq=False)
class TaskRecord:
    """One finished task as stored.

    Attributes
    ----------
    key, kind, label : str
    params : dict
        Scalar parameters of the task (e.g. swept values).
    status : str
        ``"ok"`` or ``"failed"``.
    error_type, error_message, traceback : str
        Empty for a task that succeeded.
    data : dict
        The record: arrays and JSON values (see :mod:`afm_ehd.batch.tasks`).
    timing : dict
        Wall-clock figures of the computation [s] (differ between runs).
    elapsed : float
        Wall time of the task on its worker [s].
    cpu_time : float
        CPU time of the worker process during the task [s] (below ``elapsed`` when the core was shared).
    worker : str
        Where it ran.
    peak_rss : float
        Peak resident memory of the worker process after the task [bytes] (nan if unknown).
    warnings : list of str
        Warnings the task issued (``"Category: message"``).
    """

    key: str
    kind: str
    label: str
    params: dict
    options: dict
    status: str
    error_type: str
    error_message: str
    traceback: str
    data: dict
    timing: dict
    elapsed: float
    cpu_time: float
    worker: str
    peak_rss: float
    warnings: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True, default=_jsonable)


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"record values must be arrays, numbers, strings, None, lists or dicts, got {type(value).__name__}")


def split_record(record: dict) -> tuple[dict, dict, dict]:
    """(arrays, JSON part, timing) of a record; ValueError/TypeError naming a bad entry."""
    if not isinstance(record, dict):
        raise TypeError(f"a task kind must return a dict record, got {type(record).__name__}")
    arrays, meta = {}, {}
    timing = record.get("timing", {})
    if not isinstance(timing, dict):
        raise TypeError(f"record 'timing' must be a dict, got {type(timing).__name__}")
    for name, value in record.items():
        if name == "timing":
            continue
        if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
            raise ValueError(f"record names must be non-empty strings without '/', got {_shown(name)}")
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            if value.dtype.kind not in "biufcU":
                raise TypeError(f"record array {_shown(name)} has dtype {value.dtype}; arrays must be numeric or strings")
            arrays[name] = value
        else:
            meta[name] = value
    return arrays, meta, timing


def _digest(arrays: dict, meta_json: str, status: str, error_type: str, error_message: str) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    for part in (meta_json, status, error_type, error_message):
        h.update(b"\0" + part.encode())
    return h.hexdigest()


def _encode(a: np.ndarray) -> tuple[np.ndarray, bool]:
    # fixed-width bytes so the checksum filter applies (HDF5 filters skip variable-length strings)
    if a.dtype.kind == "U":
        return np.char.encode(a, "utf-8"), True
    return a, False


class BatchStore:
    """Reader and (single) writer of a batch store.

    Use :meth:`open` (``mode="r"`` to read, ``"a"`` to resume or create) as a
    context manager. Writing is meant for one process, the batch client:
    HDF5 refuses a second writer (file locking), which then raises
    :class:`StoreError`.
    """

    def __init__(self, fh: h5py.File, path: str, torn: list, committed: dict):
        self._f = fh
        self.path = path
        #: keys of torn writes found on opening (deleted when opened for writing)
        self.torn = list(torn)
        # key -> (seq or None, stored_at, status) of the committed records
        self._index = dict(committed)
        # the next record's seq; None after a write that failed half-way (later records carry none: always verified)
        self._next_seq = max((m[0] for m in committed.values() if m[0] is not None), default=-1) + 1

    # -- opening -------------------------------------------------------------------------------------------------
    @classmethod
    def open(cls, path, mode: str = "r", *, verify: bool = False) -> "BatchStore":
        """Open (``"r"``), or open-or-create for writing (``"a"``), the store at ``path``.

        Parameters
        ----------
        path : str or path
        mode : {"r", "a"}
        verify : bool
            Re-read and check every record (fletcher32 and SHA-256, about 1 ms
            per force-curve record) instead of only those a killed writer can
            have torn (see the module notes): for a file that may have been
            damaged otherwise (a machine that crashed, a bad copy or disk).

        Raises
        ------
        FileNotFoundError
            ``mode="r"`` and no file.
        StoreError
            The file is not a batch store, has another format version, is
            damaged so that HDF5 cannot open it, or is open for writing elsewhere.
        """
        if mode not in ("r", "a"):
            raise ValueError(f"mode must be 'r' or 'a', got {_shown(mode)}")
        if not isinstance(verify, bool):
            raise TypeError(f"verify must be True or False, got {_shown(verify)}")
        path = os.fspath(path)
        if not isinstance(path, str):
            raise TypeError(f"store path must be a str or path, got {type(path).__name__}")
        if mode == "r" and not os.path.isfile(path):
            raise FileNotFoundError(f"no batch store at {_shown(path)}")
        if os.path.isdir(path):
            raise IsADirectoryError(f"store path {_shown(path)} is a directory")
        new = not os.path.exists(path) or os.path.getsize(path) == 0
        folder = os.path.dirname(os.path.abspath(path))
        if new and not os.path.isdir(folder):
            raise FileNotFoundError(f"the folder {_shown(folder)} of batch store {_shown(path)} does not exist; "
                                    "create it first")
        if not new and not h5py.is_hdf5(path):
            raise StoreError(f"{_shown(path)} is not an HDF5 file, so not an afm_ehd batch store; use a new path")
        try:
            fh = h5py.File(path, "w" if new else mode)
        except OSError as exc:
            raise StoreError(f"cannot open batch store {_shown(path)} ({exc}); if another batch is writing to it, wait for "
                             "it or use another store; otherwise the file is damaged: move it aside and start again")
        try:
            if new:
                fh.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "afm_ehd_version": __version__,
                                 "created": _time.time()})
                fh.create_group("tasks")
                fh.flush()
            cls._check_format(fh, path)
            try:
                committed, torn = cls._survey(fh["tasks"], verify)
                if mode == "a" and torn:
                    for k in torn:
                        del fh["tasks"][k]
                    fh.flush()
            except (OSError, RuntimeError, KeyError) as exc:  # what h5py raises for a damaged group B-tree or heap
                raise StoreError(f"batch store {_shown(path)} is damaged: its list of records cannot be read, or a "
                                 f"torn record not removed ({exc}); move it aside and start again") from exc
        except BaseException:
            fh.close()
            raise
        return cls(fh, path, torn, committed)

    @staticmethod
    def _check_format(fh, path):
        try:
            fmt = fh.attrs.get("format")
            has_tasks = "tasks" in fh
        except (OSError, RuntimeError, KeyError) as exc:  # the root group's own structures are damaged
            raise StoreError(f"batch store {_shown(path)} is damaged ({exc}); move it aside and start again") from exc
        if isinstance(fmt, bytes):
            fmt = fmt.decode()
        if fmt != FORMAT or not has_tasks:
            raise StoreError(f"{_shown(path)} is not an afm_ehd batch store (format {_shown(fmt)}); use a new path")
        version = int(fh.attrs.get("format_version", -1))
        if version != FORMAT_VERSION:
            raise StoreError(f"batch store {_shown(path)} has format version {version}, this afm_ehd reads "
                             f"{FORMAT_VERSION}; use a new store")

    @staticmethod
    def _committed(group) -> bool:
        if "sha256" not in group.attrs:
            return False
        try:
            arrays = {name: BatchStore._read_array(group, name) for name in group}
            a = group.attrs
            return _digest(arrays, _str(a["meta"]), _str(a["status"]), _str(a["error_type"]),
                           _str(a["error_message"])) == _str(a["sha256"])
        except (OSError, KeyError, ValueError):  # fletcher32 mismatch or missing parts
            return False

    @classmethod
    def _survey(cls, tasks, verify: bool) -> tuple[dict, list]:
        """({key: (seq, stored_at, status)} of the committed records, sorted keys of the torn ones) of ``tasks``.

        Only what a killed writer can have left torn is re-read: a record
        without ``sha256``, one without ``seq`` (written by an afm_ehd that
        did not number records, or after a write that failed half-way), and
        the one with the highest ``seq`` (the last written). Every other
        record was committed and flushed before the last one was begun
        (module notes). ``verify`` re-reads them all. The rest costs one
        object-header read per record (~0.1 ms with closing the file;
        benchmarks/bench_store.py).
        """
        marks, torn = {}, []
        tid = tasks.id
        for name in tasks:
            try:
                oid = h5o.open(tid, name.encode())
                if not h5a.exists(oid, b"sha256"):
                    torn.append(name)
                    continue
                seq = int(_scalar_attr(oid, b"seq", "i8")) if h5a.exists(oid, b"seq") else None
                marks[name] = (seq, float(_scalar_attr(oid, b"stored_at", "f8")),
                               _str(_scalar_attr(oid, b"status", "str")))
            except (OSError, KeyError, RuntimeError, ValueError, TypeError):  # an unreadable object header
                torn.append(name)
        last = max((m[0] for m in marks.values() if m[0] is not None), default=None)
        committed = {}
        for name, mark in marks.items():
            if verify or mark[0] is None or mark[0] == last:
                try:
                    good = cls._committed(tasks[name])
                except (OSError, KeyError, RuntimeError):
                    good = False
                if not good:
                    torn.append(name)
                    continue
            committed[name] = mark
        return committed, sorted(torn)

    @staticmethod
    def _read_array(group, name):
        ds = group[name]
        a = ds[()]
        if ds.attrs.get("unicode", False):
            a = np.char.decode(a, "utf-8")
        return a

    def close(self):
        if self._f.id.valid:
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- reading ---------------------------------------------------------------------------------------------------
    def keys(self) -> list[str]:
        """Keys of the committed records (torn writes excluded), in the order they were stored."""
        return sorted(self._index, key=lambda k: self._index[k][1])

    def __contains__(self, key) -> bool:
        return key in self._index

    def __len__(self) -> int:
        return len(self._index)

    def status(self, key: str) -> str:
        """``"ok"`` or ``"failed"`` (KeyError if ``key`` is not a committed record)."""
        if key not in self._index:
            raise KeyError(f"no finished task {_shown(key)} in {_shown(self.path)}")
        return self._index[key][2]

    def record(self, key: str) -> TaskRecord:
        """The stored record of ``key`` (KeyError if absent)."""
        if key not in self:
            raise KeyError(f"no finished task {_shown(key)} in {_shown(self.path)}")
        try:
            g = self._f["tasks"][key]
            a = g.attrs
            data = {name: self._read_array(g, name) for name in g}
            data.update(json.loads(_str(a["meta"])))
            return TaskRecord(key=key, kind=_str(a["kind"]), label=_str(a["label"]),
                              params=json.loads(_str(a["params"])), options=json.loads(_str(a["options"])),
                              status=_str(a["status"]), error_type=_str(a["error_type"]),
                              error_message=_str(a["error_message"]), traceback=_str(a["traceback"]), data=data,
                              timing=json.loads(_str(a["timing"])), elapsed=float(a["elapsed"]),
                              cpu_time=float(a.get("cpu_time", math.nan)), worker=_str(a["worker"]),
                              peak_rss=float(a["peak_rss"]), warnings=json.loads(_str(a["warnings"])))
        except (OSError, RuntimeError, KeyError) as exc:  # fletcher32, or HDF5 structures damaged after the commit
            raise StoreError(f"record {_shown(key)} in {_shown(self.path)} is damaged ({exc}); open the store with "
                             "verify=True (or run_batch(..., verify=True)) to find such records and compute them "
                             "again") from exc

    def load(self, key: str):
        """What the direct call would have returned (a ``Result``, a ``DataFrame``, a dict...).

        Raises KeyError if absent and ValueError for a failed task (naming its error).
        """
        from .tasks import TASK_KINDS

        rec = self.record(key)
        if not rec.ok:
            raise ValueError(f"task {_shown(key)} ({rec.label}) failed: {rec.error_type}: {rec.error_message}")
        spec = TASK_KINDS.get(rec.kind)
        if spec is None or spec.load is None:
            return dict(rec.data)
        return spec.load({**rec.data, "timing": rec.timing})

    def table(self):
        """One row per stored task: key, kind, label, parameters, status, error, elapsed, cpu_time, worker, peak_rss and
        the kind's summary columns (a DataFrame, in the order the tasks finished)."""
        import pandas as pd

        from .tasks import TASK_KINDS

        rows = []
        for key in self.keys():
            rec = self.record(key)
            row = {"key": key, "kind": rec.kind, "label": rec.label, **rec.params, "status": rec.status,
                   "error_type": rec.error_type, "error_message": rec.error_message, "elapsed": rec.elapsed,
                   "cpu_time": rec.cpu_time, "worker": rec.worker, "peak_rss": rec.peak_rss}
            if rec.ok:
                spec = TASK_KINDS.get(rec.kind)
                extra = (spec.row(rec.data) if spec is not None and spec.row is not None else
                         {k: v for k, v in rec.data.items() if v is None or isinstance(v, (str, bool, int, float))})
                for k, v in extra.items():
                    row.setdefault(k, v)
            rows.append(row)
        return pd.DataFrame(rows)

    def failures(self):
        """The rows of :meth:`table` of failed tasks."""
        t = self.table()
        return t[t.status == "failed"].reset_index(drop=True) if len(t) else t

    # -- writing -------------------------------------------------------------------------------------------------
    def write(self, key: str, *, kind: str, label: str, params: dict, options, status: str, record: dict | None,
              error_type: str = "", error_message: str = "", traceback: str = "", elapsed: float = math.nan,
              cpu_time: float = math.nan, worker: str = "", peak_rss: float = math.nan, warnings=()) -> None:
        """Store one finished task and flush; an existing record of ``key`` is replaced."""
        if status not in _STATUSES:
            raise ValueError(f"status must be one of {_STATUSES}, got {_shown(status)}")
        arrays, meta, timing = split_record(record if record is not None else {})
        meta_json = _json(meta)
        tasks = self._f["tasks"]
        if key in tasks:
            del tasks[key]
            # the new record may be written into the old one's space: the old link must be gone from the file first,
            # or a write torn by a kill could leave it pointing at the new bytes while still counting as committed
            self._f.flush()
        if key in self.torn:
            self.torn.remove(key)
        self._index.pop(key, None)
        seq, stored_at = self._next_seq, _time.time()
        self._next_seq = None  # until this record is committed
        g = tasks.create_group(key)
        for name, a in arrays.items():
            enc, uni = _encode(np.ascontiguousarray(a))
            ds = g.create_dataset(name, data=enc, chunks=True, fletcher32=True)
            if uni:
                ds.attrs["unicode"] = True
        g.attrs.update({"kind": kind, "label": label, "params": _json(params), "options": _json(options),
                        "status": status, "error_type": error_type, "error_message": error_message,
                        "traceback": traceback, "warnings": _json(list(warnings)), "meta": meta_json,
                        "timing": _json(timing), "elapsed": float(elapsed), "cpu_time": float(cpu_time),
                        "worker": worker, "peak_rss": float(peak_rss), "stored_at": stored_at,
                        **({} if seq is None else {"seq": np.int64(seq)})})
        self._commit(g, _digest(arrays, meta_json, status, error_type, error_message))
        self._index[key] = (seq, stored_at, status)
        self._next_seq = None if seq is None else seq + 1

    def _commit(self, group, digest: str) -> None:
        # the marker goes last: a process killed before this line leaves a group readers treat as torn
        group.attrs["sha256"] = digest
        self._f.flush()


def _str(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


_VLEN_STR = h5t.py_create(h5py.string_dtype())


def _scalar_attr(oid, name: bytes, kind: str):
    # low-level read of a scalar attribute into a buffer of the type we write (``kind``: "i8", "f8" or "str"): a
    # quarter of the time of h5py's attrs[name], which inspects the stored type first; other types take that path
    aid = h5a.open(oid, name)
    try:
        if kind == "str":
            buf = np.empty((), dtype=object)
            aid.read(buf, mtype=_VLEN_STR)
            return _str(buf[()])
        buf = np.empty((), dtype=kind)
        aid.read(buf)
        return buf[()]
    except (OSError, TypeError, ValueError):
        return h5py.AttributeManager(h5py.Group(oid))[name.decode()]
