"""Errors for measured force curves: every one names the curve and the field.

The classes subclass the built-in exception a user would expect
(``ValueError`` for bad data, ``ImportError`` for a missing optional
package), so ``except ValueError`` keeps working. The catalogue is in
``docs/errors.md``, section "Force curves".
"""
from __future__ import annotations

from .._core.errors import AfmEhdError

__all__ = ["CurveDataError", "UnsupportedSegmentError", "UnknownFormatError", "OptionalDependencyError"]


class CurveDataError(AfmEhdError, ValueError):
    """A force curve lacks a field or holds values the analysis cannot use.

    Raised for a missing spring constant, a deflection in volts without a
    deflection sensitivity, a NaN or infinity in a column, a piezo segment
    that is not monotonic, segments out of order, columns of unequal length.

    Parameters
    ----------
    curve : str
        Name of the curve (source file and index, see ``ForceCurve.name``).
    field : str
        The metadata entry or column at fault (``"spring_constant"``,
        ``"base_height"``, ...).
    message : str
        What is wrong and what to do.

    path : str, optional
        The file the curve comes from (readers set it).
    segment : str, optional
        The segment at fault (``"approach"``, ``"retract"``, or the file's
        own name or number for a segment this package does not know).

    Attributes
    ----------
    curve, field : str
        As given.
    path, segment : str or None
        As given.
    """

    def __init__(self, curve: str, field: str, message: str, *, path=None, segment=None):
        where = f"curve {curve}: " + (f"segment {segment}: " if segment is not None else "")
        super().__init__(f"{where}{message}" if segment is not None and field == "segment"
                         else f"{where}{field}: {message}")
        self.curve = curve
        self.field = field
        self.path = None if path is None else str(path)
        self.segment = None if segment is None else str(segment)


class UnsupportedSegmentError(CurveDataError):
    """A curve holds a segment this package cannot analyse.

    Raised by the readers for a segment that is neither an approach, a dwell
    (pause) nor a retract -- a modulation (oscillation) segment, a pause of a
    kind the file's modality does not define, more segments than the
    modality has -- and for a segment with too few samples to be analysed.
    ``field`` is ``"segment"``.

    Parameters
    ----------
    curve : str
        Name of the curve (``file[index]``, ``file[*]`` for the whole file).
    segment : str
        The segment as the file names or numbers it.
    message : str
        What is wrong and what to do.
    path : str, optional
        The file.
    """

    def __init__(self, curve: str, segment, message: str, *, path=None):
        super().__init__(curve, "segment", message, path=path, segment=segment)


class UnknownFormatError(AfmEhdError, ValueError):
    """A file's type is not one the force-curve readers know.

    Attributes
    ----------
    path : str
        The file.
    known : tuple of str
        The registered format names.
    """

    def __init__(self, path, message: str, known=()):
        super().__init__(message)
        self.path = str(path)
        self.known = tuple(known)


class OptionalDependencyError(AfmEhdError, ImportError):
    """An optional package (an extra of ``afm_ehd``) is needed and not installed.

    Attributes
    ----------
    package : str
        The missing package.
    extra : str
        The ``afm_ehd`` extra that installs it: ``pip install "afm_ehd[extra]"``.
    """

    def __init__(self, package: str, extra: str, what: str):
        super().__init__(f"{what} needs the optional package {package!r}, which is not installed; "
                         f"install it with: pip install \"afm_ehd[{extra}]\"", name=package)
        self.package = package
        self.extra = extra
