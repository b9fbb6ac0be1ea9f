"""Documented ways a computation ends outside the model.

Every solver ends either with a finite, converged result or with one of these
exceptions; each carries the figures that triggered it and, where a solver
had computed part of the answer, that part (``partial``). The full catalogue
-- which function raises what, why, and what to do -- is in ``docs/errors.md``.

Bad *input* is not reported with these classes: invalid parameters raise
``TypeError`` or ``ValueError`` naming the parameter, the value and what is
allowed, before any work is done (``docs/errors.md``, "Bad input").
"""
from __future__ import annotations

from .._core.errors import AfmEhdError

__all__ = ["OutsideModelError", "SnapInError", "SnapOffError", "GapClosedError", "ConvergenceError"]


class OutsideModelError(AfmEhdError, RuntimeError):
    """Base class: the requested case leaves the model's range.

    Catch this class to handle every documented way a valid computation can
    end without an answer; the subclasses say why. See ``docs/errors.md``.

    Parameters
    ----------
    message : str
        What happened, with the figures that triggered it.
    gap : float, optional
        See the attribute.
    time : float, optional
        See the attribute.
    partial : object, optional
        See the attribute.

    Attributes
    ----------
    gap : float or None
        Gap [m] at which the model failed: the smallest local gap of the
        deformed wall for a time-domain run, the (undeformed) apex gap for a
        static or linear-response solve. None if not known.
    time : float or None
        Simulation time [s] of the failure, for time-domain runs (0.0 when
        the initial static state already fails); None otherwise.
    partial : object or None
        What was computed before the failure: a
        :class:`~afm_ehd.results.Result` holding every completed output
        sample for :func:`~afm_ehd.simulate` (also left readable in its
        ``output`` file, ``read_result(path, allow_incomplete=True)``), a
        :class:`pandas.DataFrame` of the rows already solved for
        :func:`~afm_ehd.linear_response`; None when nothing was computed.
    """

    def __init__(self, message: str, *, gap=None, time=None, partial=None):
        super().__init__(message)
        self.gap = gap
        self.time = time
        self.partial = partial


class SnapInError(OutsideModelError):
    """Attractive surface forces cannot be balanced by the wall's elasticity.

    Raised when no stable static equilibrium exists at a gap (the Newton
    iteration for the wall deformed by the surface forces at rest diverges,
    closes the gap, or converges to an unstable state: the attraction's
    stiffness exceeds the wall's), or when attraction runs away in time (the
    time step falls below 1e-10 of the time scale while a surface force is
    attractive at the smallest gap). Physically: the wall jumps into contact
    with the sphere, which lubrication theory cannot follow.

    Raised by :func:`~afm_ehd.simulate` (``time`` 0.0 if the initial state
    already snaps in), :func:`~afm_ehd.linear_response` (unless
    ``on_snap_in="drop"``) and :func:`~afm_ehd.characteristic_distance`.

    With a cantilever (``Scene(..., cantilever=...)``) :func:`~afm_ehd.simulate`
    also raises it at the first output sample where the static force
    gradient exceeds the spring constant, ``dF/dZ > k`` (mechanical
    instability), while the base moves towards the wall: the sphere jumps to
    contact. An oscillatory solvation law has such a fold at every attractive
    layer the spring cannot hold: the run follows its branch through the
    layers it can hold and raises this at the first it cannot (``gap`` says
    where). Attributes as in :class:`OutsideModelError`; see ``docs/errors.md``.
    """


class SnapOffError(SnapInError):
    """A sphere on a cantilever jumps away from the wall (snap-off).

    Raised by :func:`~afm_ehd.simulate` at the first output sample where the
    static force gradient exceeds the spring constant, ``dF/dZ > k``, while
    the base moves away from the wall. A subclass of :class:`SnapInError`, so
    one ``except SnapInError`` catches every mechanical jump. ``time`` [s],
    ``gap`` [m] (smallest local gap) and ``partial`` (the Result up to then)
    as in :class:`OutsideModelError`; see ``docs/errors.md``.
    """


class GapClosedError(OutsideModelError):
    """The local gap fell to zero or below: contact, outside lubrication theory.

    Raised by :func:`~afm_ehd.simulate` when the deformed gap ``h = Z + r^2 /
    2R + w`` reaches zero anywhere on the grid at an output time, or when the
    step size collapses while the smallest gap is below 1e-3 of the scene's
    minimum gap. ``gap`` [m] is the smallest gap reached (<= 0 for a closed
    gap), ``time`` [s] when, ``partial`` the :class:`~afm_ehd.results.Result`
    up to then. Attributes as in :class:`OutsideModelError`; see
    ``docs/errors.md``.
    """


class ConvergenceError(OutsideModelError):
    """An iteration or step limit was reached before the requested tolerance.

    Raised by :func:`~afm_ehd.simulate` when ``max_steps`` time steps are
    used up, when the step size falls below 1e-10 of the time scale for no
    physical reason the solver can name (no attraction, gap still open), or
    when a pressure or deflection becomes non-finite. ``time`` [s] and
    ``gap`` [m] (smallest local gap) locate the failure; ``partial`` holds
    the :class:`~afm_ehd.results.Result` up to the last completed output
    sample where one exists. Attributes as in :class:`OutsideModelError`;
    see ``docs/errors.md``.
    """
