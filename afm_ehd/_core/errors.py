"""The roots of the package's exceptions and warnings.

Every exception afm_ehd raises on purpose derives from :class:`AfmEhdError`
(and from the built-in class that says what kind of failure it is:
``ValueError`` for bad input, ``RuntimeError`` for a case outside the model,
``OSError`` for files), every warning from :class:`AfmEhdWarning`, so one
``except AfmEhdError`` or one ``warnings.simplefilter("error",
AfmEhdWarning)`` covers the package. The full tree is in
``afm_ehd.errors`` and docs/errors.md.
"""
from __future__ import annotations

__all__ = ["AfmEhdError", "AfmEhdWarning"]


class AfmEhdError(Exception):
    """Root of every exception the package raises on purpose."""


class AfmEhdWarning(UserWarning):
    """Root of every warning the package issues."""
