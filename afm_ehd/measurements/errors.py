"""Errors for measured force curves: every one names the curve and the field.

The classes subclass the built-in exception a user would expect
(``ValueError`` for bad data, ``ImportError`` for a missing optional
package), so ``except ValueError`` keeps working. The catalogue is in
``docs/errors.md``, section "Force curves".
"""
from __future__ import annotations

from .._core.errors import AfmEhdError

__all__ = ["CurveDataError", "UnknownFormatError", "OptionalDependencyError"]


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

    Attributes
    ----------
    curve, field : str
        As given.
    """

    def __init__(self, curve: str, field: str, message: str):
        super().__init__(f"curve {curve}: {field}: {message}")
        self.curve = curve
        self.field = field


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
