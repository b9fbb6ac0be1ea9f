"""Errors of the result files: the output file could not be written as promised.

Every one is an :class:`OSError`, so ``except OSError`` catches a failed
output the way it catches any other failed file operation. Each carries
``path`` (the file concerned) and ``partial``: when raised out of
:func:`~afm_ehd.simulate`, the :class:`~afm_ehd.results.Result` computed so
far (every sample, including those not yet flushed to the file); None when
raised before any work or by :class:`~afm_ehd.io.ResultWriter` itself.
A file that fails its checks when *read* is reported as damaged with
``ValueError`` (see :func:`~afm_ehd.io.read_result`), not with these.
"""
from __future__ import annotations

import errno

from .._core.errors import AfmEhdError

__all__ = ["OutputFileError", "FileInUseError", "OutputLostError", "OutOfSpaceError"]


class OutputFileError(AfmEhdError, OSError):
    """Base class: a result file could not be written as promised.

    Parameters
    ----------
    code : int
        The ``errno`` value (``ENOSPC``, ``EBUSY``, ...).
    message : str
        What happened, naming the file.
    path : str
        The file concerned.

    Attributes
    ----------
    path : str
        The file concerned (``filename`` of :class:`OSError` as well).
    partial : Result or None
        What :func:`~afm_ehd.simulate` had computed when the file failed
        (None outside ``simulate``, or when nothing was computed).
    """

    def __init__(self, code: int, message: str, path: str):
        super().__init__(code, message, path)
        self.path = path
        self.partial = None


class FileInUseError(OutputFileError):
    """The file is being written by another run (it holds the file's lock).

    Raised instead of replacing it when ``overwrite=True`` meets a file that
    another writer holds: before any work, and again just before the finished
    file would be moved into place. The other run's file is left untouched.
    """

    def __init__(self, message: str, path: str):
        super().__init__(errno.EBUSY, message, path)


class OutputLostError(OutputFileError):
    """The file being written was deleted or replaced by someone else mid-run.

    The writer checks before every append and before it marks the file
    complete that the name still leads to the file it is writing; what it
    wrote since is not reachable under that name any more.
    """

    def __init__(self, message: str, path: str):
        super().__init__(errno.ESTALE, message, path)


class OutOfSpaceError(OutputFileError):
    """No room on the disk (or quota) for the next chunk of the file.

    Disk space for every append is reserved before HDF5 writes any of it, so
    the file is left exactly as after the last complete append: readable with
    ``read_result(path, allow_incomplete=True)``. Temporary files are removed.
    """

    def __init__(self, message: str, path: str):
        super().__init__(errno.ENOSPC, message, path)
