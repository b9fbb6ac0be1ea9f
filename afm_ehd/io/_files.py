"""The file under a result writer: names, locks, disk space, atomic replacement.

Guarantees, and how they are kept:

- *Another run's file is never truncated.* A writer holds an exclusive
  ``flock`` on the file it writes for as long as it is open; before a file is
  replaced, :func:`held_by_writer` takes a shared lock on it without blocking
  and refuses (:class:`FileInUseError`) if that fails. HDF5's own lock is a
  ``flock`` too, so writers of other HDF5 programs are seen as well.
- *An existing file survives until its replacement is complete.* With
  ``overwrite=True`` the new file is written beside it under a temporary name
  and moved over it with ``os.replace`` only when complete.
- *A full disk loses nothing already flushed.* Room for every append is
  reserved with ``posix_fallocate`` before HDF5 writes any of it, so HDF5
  never meets ``ENOSPC`` half-way through updating its metadata (which leaves
  an unreadable file); the reservation failing raises :class:`OutOfSpaceError`
  with the file as after the last append.
- *A writer notices when its file is taken away*: before every append it
  checks that the name still leads to the inode it holds open.
"""
from __future__ import annotations

import errno
import os
import tempfile

import numpy as np

from .errors import FileInUseError, OutOfSpaceError, OutputLostError

try:  # POSIX; elsewhere HDF5's own file locking is all there is
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["fspath", "check_new_path", "held_by_writer", "OutputFile"]


def fspath(path, name: str = "path") -> str:
    try:
        path = os.fspath(path)
    except TypeError:
        raise TypeError(f"{name} must be a str or path-like file name, got {type(path).__name__} {path!r}") from None
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not path:
        raise ValueError(f"{name} must be a non-empty file name")
    return path


def held_by_writer(path: str) -> bool:
    """True if some process (this one included) holds ``path`` open for writing with a lock."""
    if fcntl is None:  # pragma: no cover
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError as exc:
        return exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES)
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def _in_use(path: str, extra: str = "") -> FileInUseError:
    return FileInUseError(f"{path} is being written by another run (it holds the file's lock); it was left "
                          f"untouched{extra}. Wait for that run to finish or choose another file name", path)


def check_new_path(path, overwrite: bool) -> str:
    """Validate a file to be created, before any work: the errors a writer would meet later, now."""
    path = fspath(path)
    if not isinstance(overwrite, (bool, np.bool_)):
        raise TypeError(f"overwrite must be True or False, got {type(overwrite).__name__} {overwrite!r}")
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a directory")
    if os.path.exists(path):
        if not overwrite:
            raise FileExistsError(f"{path} already exists; pass overwrite=True to replace it")
        if held_by_writer(path):
            raise _in_use(path)
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise FileNotFoundError(f"cannot create {path}: the directory {parent} does not exist")
    return path


def _allocate(fd: int, offset: int, length: int) -> None:
    """Make ``[offset, offset + length)`` of the file take disk space now (OSError ENOSPC if there is none)."""
    if hasattr(os, "posix_fallocate"):
        os.posix_fallocate(fd, offset, length)
        return
    st = os.fstatvfs(fd)  # pragma: no cover - no fallocate: at least check the free space
    if st.f_bavail * st.f_frsize < length:  # pragma: no cover
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


class OutputFile:
    """Where a writer's HDF5 file lives: ``work`` (written now) and ``path`` (where it ends up).

    ``work`` is ``path`` itself for a new file (so a crash leaves the
    incremental file readable under its own name), or a temporary
    ``<name>.<random>.partial`` beside it when ``path`` exists (``overwrite``)
    or when ``atomic`` (a whole result written at once, which should appear
    complete or not at all).
    """

    def __init__(self, path, overwrite: bool, atomic: bool = False):
        self.path = check_new_path(path, overwrite)
        self.overwrite = bool(overwrite)
        self.atomic = atomic
        self.work = None
        self.temporary = False
        self._fd = None
        self._ident = None

    # -- opening --------------------------------------------------------------------------------------------
    def _temporary_name(self) -> str:
        head, tail = os.path.split(os.path.abspath(self.path))
        fd, tmp = tempfile.mkstemp(prefix=f"{tail}.", suffix=".partial", dir=head)
        os.close(fd)
        return tmp

    def open(self, opener):
        """Create the file with ``opener(name, mode)`` (an h5py.File factory), lock it and return it."""
        self.temporary = self.atomic or os.path.exists(self.path)
        if not self.temporary:
            try:
                handle = opener(self.path, "x")
                self.work = self.path
            except FileExistsError:  # created meanwhile by someone else
                if not self.overwrite:
                    raise FileExistsError(f"{self.path} already exists; pass overwrite=True to replace it") from None
                if held_by_writer(self.path):
                    raise _in_use(self.path) from None
                self.temporary = True
        if self.temporary:
            self.work = self._temporary_name()
            try:
                handle = opener(self.work, "w")
            except BaseException:
                os.remove(self.work)
                raise
        try:
            self._lock()
        except BaseException:
            handle.close()
            self.discard()
            raise
        return handle

    def _lock(self) -> None:
        self._fd = os.open(self.work, os.O_RDWR)
        st = os.fstat(self._fd)
        self._ident = (st.st_dev, st.st_ino)
        if fcntl is not None:
            try:
                fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES):
                    raise _in_use(self.work) from None
                raise

    # -- while writing ------------------------------------------------------------------------------------------
    def check_identity(self) -> None:
        """OutputLostError unless ``work`` still names the file this writer holds."""
        try:
            st = os.stat(self.work)
        except FileNotFoundError:
            st = None
        if st is None or (st.st_dev, st.st_ino) != self._ident:
            what = "deleted" if st is None else "replaced by another file"
            shown = self.path if self.work == self.path else f"{self.work} (temporary file for {self.path})"
            raise OutputLostError(f"{shown} was {what} while this run was writing it: what it wrote since is "
                                  "lost from the file (a run's own `partial` result still holds it)", self.path)

    def reserve(self, offset: int, length: int) -> None:
        """Take disk space for the next ``length`` bytes past ``offset`` (OutOfSpaceError if there is none)."""
        try:
            _allocate(self._fd, int(offset), int(length))
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise OutOfSpaceError(f"no space left on the device (or quota) for the next {length} bytes of "
                                      f"{self.work}: the file holds everything written before this append", self.path
                                      ) from None
            if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):  # no fallocate here: go on
                raise

    # -- finishing ------------------------------------------------------------------------------------------------
    def trim(self, size: int) -> None:
        """Give back reserved space past ``size`` (the end of the HDF5 file)."""
        if size and os.fstat(self._fd).st_size > size:
            os.ftruncate(self._fd, size)

    def commit(self) -> None:
        """Move a temporary file into place (refusing to replace a file another writer holds)."""
        self.check_identity()
        os.fsync(self._fd)
        if not self.temporary:
            return
        if os.path.exists(self.path):
            if not self.overwrite:
                raise FileExistsError(f"{self.path} was created by someone else while this result was being "
                                      f"written; the finished result is in {self.work}")
            if held_by_writer(self.path):
                raise _in_use(self.path, f"; the finished result is in {self.work}")
            os.replace(self.work, self.path)
        else:
            try:  # link + unlink: never clobbers a file that appears meanwhile
                os.link(self.work, self.path)
            except FileExistsError:
                if not self.overwrite:
                    raise FileExistsError(f"{self.path} was created by someone else while this result was being "
                                          f"written; the finished result is in {self.work}") from None
                os.replace(self.work, self.path)
            except OSError:  # no hard links on this file system
                os.replace(self.work, self.path)
            else:
                os.remove(self.work)
        self.work = self.path

    def release(self) -> None:
        """Drop the lock (closing the descriptor)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def discard(self) -> None:
        """Remove a temporary file (never ``path`` itself)."""
        self.release()
        if self.temporary and self.work is not None and self.work != self.path:
            try:
                os.remove(self.work)
            except FileNotFoundError:
                pass
