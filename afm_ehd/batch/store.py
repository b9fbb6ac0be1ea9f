"""The batch store: one append-only file of checksummed records, written by one process.

Layout (format ``afm_ehd.batch``, version :data:`FORMAT_VERSION`): a sequence
of *frames*, each ::

    magic     8 bytes  MAGIC
    hlen      uint32 (little-endian)   length of the header [bytes]
    plen      uint64                   length of the payload [bytes]
    hsum      32 bytes                 SHA-256 of hlen, plen and the header
    header    hlen bytes of UTF-8 JSON
    payload   plen bytes: the record's arrays, raw, one after the other

The first frame's header is the store's (``{"frame": "store", "format",
"format_version", "afm_ehd_version", "created"}``); every other frame is one
finished task (``"frame": "record"``: key, kind, label, params, options,
status, error, traceback, warnings, the JSON part of the record, timing,
wall_time [s] (``elapsed`` in stores written before it was renamed; read as
wall_time), cpu_time [s], worker, peak_rss [bytes], stored_at, seq, whether a
re-run should retry it, and for each array its name, dtype, shape and length,
with the SHA-256 of the payload). A task stored again (``retry_failed``, a
damaged record recomputed) is appended again; the last frame of a key is its
record.

Why not HDF5: HDF5 updates its B-trees and heaps in place, so a writer
killed inside a flush, or a few damaged bytes, could leave a file whose
list of records could not be read at all. Here nothing written is ever
rewritten, and every frame can be checked on its own:

- a writer killed at any instant leaves the frames it completed and at most
  one incomplete one at the end (*torn*): readers skip it, opening for
  writing cuts it off, and that task runs again;
- damaged bytes cost the frames they fall in: a frame whose header fails
  its checksum is skipped by searching for the next magic, one whose payload
  fails is skipped after its header. Every other record stays readable
  (:meth:`BatchStore.salvage` copies them to a new store and lists what was
  lost; ``run_batch(..., verify=True)`` recomputes exactly the damaged ones).

Opening reads every frame's header and checks the payload of the last one
only (a killed writer can tear only the last);
``verify=True`` checks every payload's SHA-256, and :meth:`BatchStore.record`
checks the payload it reads. Disk space for a frame is reserved
(``posix_fallocate``) before it is written, so a full disk ends a batch with
:class:`~afm_ehd.io.errors.OutOfSpaceError` and the store as it was.
A second writer is refused by an exclusive ``flock``.

The measurements behind these choices (HDF5 stores lost to kills and
damage; the costs of opening, verifying and writing) are in
docs/benchmarks.md, "The batch store".
"""
from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..physics._checks import shown as _shown
from .._version import __version__
from .._core.errors import AfmEhdError
from ._frames import LENGTHS, PREFIX, Damage, Frame, decode_arrays, encode_frame, pread, scan  # noqa: F401 (Damage)

__all__ = ["BatchStore", "TaskRecord", "StoreError", "Damage", "SalvageReport", "FORMAT", "FORMAT_VERSION"]

FORMAT = "afm_ehd.batch"
#: 1: an HDF5 file (afm_ehd <= this release's predecessor); 2: append-only frames
FORMAT_VERSION = 2
_STATUSES = ("ok", "failed")
#: Record frames each frame names (offset and key): a damaged frame's key is known unless as many in a row are damaged
PREVIOUS = 4
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class StoreError(AfmEhdError, ValueError):
    """A batch store that cannot be used: not a batch store, of another format version, in use, or a damaged record."""


@dataclass(frozen=True)
class SalvageReport:
    """What :meth:`BatchStore.salvage` did.

    Attributes
    ----------
    source, target : str
    kept : list of str
        Keys of the intact records copied (in the order stored).
    lost : list of str
        Keys whose last record was damaged (their tasks run again in a batch on ``target``).
    damage : list of Damage
        Every stretch of ``source`` skipped.
    """

    source: str
    target: str
    kept: list
    lost: list
    damage: list

    def __str__(self):
        lines = [f"salvaged {len(self.kept)} records from {self.source} into {self.target}; "
                 f"{len(self.lost)} damaged records lost ({', '.join(self.lost) or 'none'}), "
                 f"{len(self.damage)} damaged stretches skipped"]
        lines += [f"  {d}" for d in self.damage]
        return "\n".join(lines)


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
    wall_time : float
        Wall time of the task on its worker [s] (``elapsed``, its old name, is a deprecated alias).
    cpu_time : float
        CPU time of the worker process during the task [s] (below ``wall_time`` when the core was shared).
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
    wall_time: float
    cpu_time: float
    worker: str
    peak_rss: float
    warnings: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def elapsed(self) -> float:
        """Deprecated alias of :attr:`wall_time`."""
        from .._core.deprecation import deprecated_name

        deprecated_name("TaskRecord.elapsed", "TaskRecord.wall_time", what="durations are named wall_time")
        return self.wall_time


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


# -- the store --------------------------------------------------------------------------------------------------------
class BatchStore:
    """Reader and (single) writer of a batch store.

    Use :meth:`open` (``mode="r"`` to read, ``"a"`` to resume or create) as a
    context manager. Writing is meant for one process, the batch client: an
    exclusive lock refuses a second writer (:class:`StoreError`).

    Attributes
    ----------
    path : str
    torn : list of str
        Keys whose record was torn (a killed writer) or damaged, and which
        have no earlier intact record: they are not in the store, so a batch
        runs them again. (A key's record is its last intact one: a
        replacement torn or damaged leaves the record it replaced.)
    damage : list of Damage
        Every stretch of the file that failed its checks when it was opened.
    """

    def __init__(self, fd: int, path: str, writable: bool, frames: list, damage: list, end: int):
        self._fd = fd
        self.path = path
        self._writable = writable
        self._end = end
        self._index = {}   # key -> Frame of its record, in the order stored
        self.damage = _name_damage(frames, list(damage))
        # a key's record is its last intact frame: a replacement torn by a kill or damaged later leaves the record
        # it replaced (which was whole); a key none of whose frames is intact is torn, and runs again
        for f in frames:
            if f.header.get("frame") == "record":
                self._index.pop(f.header["key"], None)
                self._index[f.header["key"]] = f
        self.torn = sorted({d.key for d in self.damage if d.key is not None and d.key not in self._index})
        self._next_seq = max((int(f.header.get("seq", -1)) for f in frames if f.header.get("frame") == "record"),
                             default=-1) + 1
        self._broken = None
        # (offset, key) of the last PREVIOUS record frames: each frame names them, so that a frame whose own header
        # is damaged is still known by its key (and an older record of that key not taken for the current one)
        self._recent = [(f.offset, f.header["key"]) for f in frames if f.header.get("frame") == "record"][-PREVIOUS:]

    # -- opening -------------------------------------------------------------------------------------------------
    @classmethod
    def open(cls, path, mode: str = "r", *, verify: bool = False) -> "BatchStore":
        """Open (``"r"``), or open-or-create for writing (``"a"``), the store at ``path``.

        Parameters
        ----------
        path : str or path
        mode : {"r", "a"}
        verify : bool
            Check every record's payload (SHA-256, about 1 ms per 270 kB)
            instead of only the last one written (headers are always
            checked): for a file that may have been damaged otherwise (a
            machine that crashed, a bad copy or disk). Damaged records are
            then listed in :attr:`torn` and left out.

        Raises
        ------
        FileNotFoundError
            ``mode="r"`` and no file; the folder of a new store does not exist.
        StoreError
            The file is not a batch store (not even a damaged one: no frame
            passes its checks), has a newer format version or is a store of
            format 1 (HDF5; convert it with :meth:`salvage`), or another
            process is writing it.
        """
        if mode not in ("r", "a"):
            raise ValueError(f"mode must be 'r' or 'a', got {_shown(mode)}")
        if not isinstance(verify, bool):
            raise TypeError(f"verify must be True or False, got {_shown(verify)}")
        path = os.fspath(path)
        if not isinstance(path, str):
            raise TypeError(f"store path must be a str or path, got {type(path).__name__}")
        if mode == "r" and not os.path.isfile(path):
            if os.path.isdir(path):
                raise IsADirectoryError(f"store path {_shown(path)} is a directory")
            raise FileNotFoundError(f"no batch store at {_shown(path)}")
        if os.path.isdir(path):
            raise IsADirectoryError(f"store path {_shown(path)} is a directory")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise FileNotFoundError(f"the folder {_shown(folder)} of batch store {_shown(path)} does not exist; "
                                    "create it first")
        fd = os.open(path, os.O_RDONLY if mode == "r" else os.O_RDWR | os.O_CREAT, 0o666)
        try:
            if mode == "a":
                _lock(fd, path)
            size = os.fstat(fd).st_size
            if size == 0:
                if mode == "r":
                    raise StoreError(f"{_shown(path)} is empty, not an afm_ehd batch store")
                store = cls(fd, path, True, [], [], 0)
                store._append(encode_frame({"frame": "store", "format": FORMAT, "format_version": FORMAT_VERSION,
                                            "afm_ehd_version": __version__, "created": _time.time()}))
                return store
            frames, damage = scan(fd, size, verify)
            cls._check_format(fd, path, frames)
            end = frames[-1].end if frames else 0
            if mode == "a" and end < size:   # cut off what a killed writer left half-written
                os.ftruncate(fd, end)
            store = cls(fd, path, mode == "a", frames, damage, end)
            if mode == "a":
                store._restore_replaced()
            return store
        except BaseException:
            os.close(fd)
            raise

    @staticmethod
    def _check_format(fd, path, frames):
        if not frames:
            start = pread(fd, 8, 0)
            if start == _HDF5_SIGNATURE:
                raise StoreError(f"{_shown(path)} is an HDF5 file, not an afm_ehd batch store of format "
                                 f"{FORMAT_VERSION}; if an earlier afm_ehd wrote it (format 1), convert it with "
                                 "BatchStore.salvage(path, new_path); otherwise use a new path")
            raise StoreError(f"{_shown(path)} is not an afm_ehd batch store (no part of it passes the store's "
                             "checks); use a new path")
        for f in frames:
            if f.header.get("frame") == "store":
                if f.header.get("format") != FORMAT:
                    raise StoreError(f"{_shown(path)} is not an afm_ehd batch store (format "
                                     f"{_shown(f.header.get('format'))}); use a new path")
                version = f.header.get("format_version")
                if version != FORMAT_VERSION:
                    raise StoreError(f"batch store {_shown(path)} has format version {version}, this afm_ehd reads "
                                     f"{FORMAT_VERSION}; use a new store or a newer afm_ehd")
                return

    @classmethod
    def salvage(cls, source, target) -> SalvageReport:
        """Copy every intact record of the (damaged) store ``source`` into the new store ``target``.

        Every record's checksums are checked (as with ``verify=True``); the
        intact ones are copied byte for byte, in the order stored. A store of
        format 1 (HDF5, earlier afm_ehd) is converted: its committed records
        (those whose SHA-256 matches) are copied. ``source`` is not changed.

        Returns
        -------
        SalvageReport
            The keys kept, the keys lost and every damaged stretch skipped.

        Raises
        ------
        FileExistsError
            ``target`` exists.
        StoreError
            ``source`` is not a store, not even a damaged one.
        """
        source, target = os.fspath(source), os.fspath(target)
        if os.path.exists(target):
            raise FileExistsError(f"salvage target {_shown(target)} exists; give a new file name")
        try:
            src = cls.open(source, verify=True)
        except StoreError:
            from ._store_v1 import is_v1, salvage_v1

            if not is_v1(source):
                raise
            return salvage_v1(source, target, cls)
        with src, cls.open(target, "a") as dst:
            for key in src.keys():
                f = src._index[key]
                dst._copy_frame(pread(src._fd, f.end - f.offset, f.offset), f.header)
            return SalvageReport(source, target, dst.keys(), list(src.torn), list(src.damage))

    def close(self):
        if self._fd is not None:
            try:
                if self._writable and self._broken is None:
                    os.fsync(self._fd)
            finally:
                os.close(self._fd)
                self._fd = None

    def __del__(self):
        if getattr(self, "_fd", None) is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- reading ---------------------------------------------------------------------------------------------------
    def keys(self) -> list[str]:
        """Keys of the records (torn and damaged ones excluded), in the order they were stored."""
        return list(self._index)

    def __contains__(self, key) -> bool:
        return key in self._index

    def __len__(self) -> int:
        return len(self._index)

    @property
    def discarded(self) -> int:
        """Records left out on opening: :attr:`torn` keys and damaged stretches whose key could not be read."""
        return len(self.torn) + sum(1 for d in self.damage if d.key is None)

    def _frame(self, key) -> Frame:
        if key not in self._index:
            raise KeyError(f"no finished task {_shown(key)} in {_shown(self.path)}")
        return self._index[key]

    def status(self, key: str) -> str:
        """``"ok"`` or ``"failed"`` (KeyError if ``key`` is not a stored record)."""
        return self._frame(key).header["status"]

    def rerun(self, key: str) -> bool:
        """True if the task failed for a reason outside it (its worker died) and a batch should run it again."""
        h = self._frame(key).header
        return h["status"] == "failed" and bool(h.get("rerun", False))

    def record(self, key: str) -> TaskRecord:
        """The stored record of ``key`` (KeyError if absent; StoreError if its bytes fail their checksum)."""
        f = self._frame(key)
        h = f.header
        payload = pread(self._fd, f.end - f.start, f.start)
        if hashlib.sha256(payload).hexdigest() != h.get("payload_sha256"):
            raise StoreError(f"record {_shown(key)} in {_shown(self.path)} is damaged (its arrays fail their "
                             "SHA-256); open the store with verify=True (or run_batch(..., verify=True)) to find "
                             "such records and compute them again, or copy the intact ones with BatchStore.salvage")
        data = decode_arrays(h, payload)
        data.update(h["meta"])
        return TaskRecord(key=key, kind=h["kind"], label=h["label"], params=h["params"], options=h["options"],
                          status=h["status"], error_type=h["error_type"], error_message=h["error_message"],
                          traceback=h["traceback"], data=data, timing=h["timing"],
                          wall_time=_float(h["wall_time"] if "wall_time" in h else h.get("elapsed")),  # old stores
                          cpu_time=_float(h["cpu_time"]), worker=h["worker"], peak_rss=_float(h["peak_rss"]),
                          warnings=list(h["warnings"]))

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
        """One row per stored task: key, kind, label, parameters, status, error, wall_time, cpu_time, worker, peak_rss and
        the kind's summary columns (a DataFrame, in the order the tasks finished)."""
        import pandas as pd

        from .tasks import TASK_KINDS

        rows = []
        for key in self.keys():
            rec = self.record(key)
            row = {"key": key, "kind": rec.kind, "label": rec.label, **rec.params, "status": rec.status,
                   "error_type": rec.error_type, "error_message": rec.error_message, "wall_time": rec.wall_time,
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
              error_type: str = "", error_message: str = "", traceback: str = "", wall_time: float = math.nan,
              cpu_time: float = math.nan, worker: str = "", peak_rss: float = math.nan, warnings=(),
              rerun: bool = False, elapsed: float | None = None) -> None:
        """Store one finished task (appending it; a record of ``key`` stored before is superseded).

        ``rerun``: a failure from outside the task (its worker died), which a
        later batch runs again without ``retry_failed``. ``elapsed`` is the
        deprecated name of ``wall_time`` [s].

        Raises
        ------
        OutOfSpaceError
            No disk space for the record: the store is left as before it.
        """
        if elapsed is not None:
            from .._core.deprecation import deprecated_name

            deprecated_name("write(elapsed=...)", "write(wall_time=...)", what="durations are named wall_time")
            wall_time = elapsed
        if status not in _STATUSES:
            raise ValueError(f"status must be one of {_STATUSES}, got {_shown(status)}")
        if not isinstance(key, str) or not key:
            raise ValueError(f"key must be a non-empty string, got {_shown(key)}")
        arrays, meta, timing = split_record(record if record is not None else {})
        header = {"frame": "record", "key": key, "seq": self._next_seq, "kind": kind, "label": label,
                  "params": params, "options": options, "status": status, "error_type": error_type,
                  "error_message": error_message, "traceback": traceback, "warnings": list(warnings), "meta": meta,
                  "timing": timing, "wall_time": float(wall_time), "cpu_time": float(cpu_time), "worker": worker,
                  # the old name too, so that an afm_ehd from before the rename reads this store (same format version)
                  "elapsed": float(wall_time),
                  "peak_rss": float(peak_rss), "stored_at": _time.time(), "rerun": bool(rerun),
                  "previous": [list(p) for p in self._recent]}
        frame = encode_frame(header, {k: _plain_array(a) for k, a in arrays.items()})
        self._copy_frame(frame, None)

    def _restore_replaced(self) -> None:
        """Store again the records that a damaged later frame of their key would shadow for a reader that does not
        check payloads: what a full check found stays found."""
        for d in self.damage:
            f = self._index.get(d.key)
            if f is not None and f.offset < d.offset and not d.torn:
                h = dict(f.header)
                payload = pread(self._fd, f.end - f.start, f.start)
                arrays = decode_arrays(h, payload)
                for k in ("arrays", "payload_sha256", "seq", "previous"):
                    h.pop(k, None)
                self._copy_frame(encode_frame({**h, "seq": self._next_seq, "previous": [list(p) for p in self._recent]},
                                              arrays), None)

    def _copy_frame(self, frame: bytes, header: dict | None) -> None:
        """Append one encoded frame and index it (``header``: its header, if already decoded)."""
        if header is None:
            hlen = LENGTHS.unpack(frame[8:20])[0]
            header = json.loads(frame[PREFIX.size:PREFIX.size + hlen])
        off = self._append(frame)
        hlen = LENGTHS.unpack(frame[8:20])[0]
        key = header["key"]
        self._index.pop(key, None)
        self._index[key] = Frame(off, off + PREFIX.size + hlen, off + len(frame), header)
        if key in self.torn:
            self.torn.remove(key)
        self._next_seq = max(self._next_seq, int(header.get("seq", -1)) + 1)
        self._recent = (self._recent + [(off, key)])[-PREVIOUS:]

    def _append(self, frame: bytes) -> int:
        """Write ``frame`` at the end; its offset. Space is reserved first; a failed write is cut off again."""
        from ..io._files import _allocate
        from ..io.errors import OutOfSpaceError

        if not self._writable:
            raise StoreError(f"batch store {_shown(self.path)} is open for reading; open it with mode='a' to write")
        if self._broken is not None:
            raise StoreError(f"batch store {_shown(self.path)}: an earlier write failed and could not be undone "
                             f"({self._broken}); open the store again")
        off = self._end
        try:
            try:
                _allocate(self._fd, off, len(frame))
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                    raise
            view = memoryview(frame)
            done = 0
            while done < len(frame):
                done += os.pwrite(self._fd, view[done:], off + done)
        except BaseException as exc:
            try:
                os.ftruncate(self._fd, off)   # what a full disk left half-written (or the reserved space)
            except OSError as undo:
                self._broken = undo
            if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise OutOfSpaceError(f"no space left on the device (or quota) for the next record ({len(frame)} "
                                      f"bytes) of batch store {self.path}: the store holds every record written "
                                      "before it; free space and run the batch again to resume", self.path) from None
            raise
        self._end = off + len(frame)
        return off


def _name_damage(frames, damage) -> list:
    """``damage`` with the keys of the damaged record frames that later intact frames name (their ``previous``).

    A damaged stretch can span several frames (their starts damaged too): it is split at every frame start named.
    """
    named = {}
    for f in frames:
        for off, key in f.header.get("previous", ()):
            named[int(off)] = key
    out = []
    for d in damage:
        cuts = sorted(o for o in named if d.offset < o < d.offset + d.length)
        starts = [d.offset] + cuts
        ends = cuts + [d.offset + d.length]
        for a, b in zip(starts, ends):
            key = d.key if a == d.offset and d.key is not None else named.get(a)
            out.append(Damage(a, b - a, key, d.reason, d.torn))
    return out


def _lock(fd, path):
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES):
            raise StoreError(f"batch store {_shown(path)} is being written by another batch (it holds the store's "
                             "lock); wait for it or use another store") from None
        raise


def _plain_array(a):
    a = np.asarray(a)
    return a.astype(a.dtype.newbyteorder("=")) if a.dtype.byteorder not in ("=", "|") else a


def _float(v) -> float:
    return math.nan if v is None else float(v)
