"""Documented ways a computation ends outside the model.

Every solver ends either with a finite, converged result or with one of these
exceptions; each carries the figures that triggered it and, where a solver
had computed part of the answer, that part (``partial``).
"""
from __future__ import annotations

__all__ = ["OutsideModelError", "SnapInError", "GapClosedError", "ConvergenceError"]


class OutsideModelError(RuntimeError):
    """Base class: the requested case leaves the model's range.

    Attributes
    ----------
    gap : float or None
        Apex gap [m] (or mean gap) at which the model failed.
    time : float or None
        Simulation time [s], for time-domain runs.
    partial : object or None
        Whatever was computed before the failure (a DataFrame or Result).
    """

    def __init__(self, message: str, *, gap=None, time=None, partial=None):
        super().__init__(message)
        self.gap = gap
        self.time = time
        self.partial = partial


class SnapInError(OutsideModelError):
    """Attractive surface forces cannot be balanced by the wall's elasticity.

    Raised when no stable static equilibrium exists at a gap (the wall jumps
    into contact with the sphere), or when attraction runs away in time.
    """


class GapClosedError(OutsideModelError):
    """The local gap fell to zero or below: contact, outside lubrication theory."""


class ConvergenceError(OutsideModelError):
    """An iteration or step limit was reached before the requested tolerance."""
