"""Results of the static contact solver (:mod:`afm_ehd.solvers.contact`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..physics import _checks

__all__ = ["ContactState", "ContactCurve", "ContactStats", "PullOff", "ContactEvent", "ContactRun"]


# ---------------------------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ContactStats:
    """What the contact solver did.

    Attributes
    ----------
    solves : int
        Linear solves at a trial ``(a, c)``.
    radius_updates : int
        Trial contact radii evaluated while searching the one that matches
        the requested indentation or load (the active-set changes of this
        formulation: the contact set is the disc ``r < a``).
    modes : int
        Largest number of edge-basis functions used.
    residual : float
        Largest |gap| [m] at check points inside the contact, over the
        indentation scale (relative).
    penetration : float
        Largest penetration (negative gap) outside the contact, relative
        to the indentation scale; 0 when none.
    tension_excess : float
        Largest amount by which the contact pressure falls below zero
        (below ``-sigma0`` with a Maugis-Dugdale law) inside the contact,
        relative to the mean contact pressure; 0 when none.
    wall_time : float
        Wall-clock time [s].
    message : str
    modes_error : float
        The basis' error estimate: the largest relative change of force
        (over the curve's largest force) and indentation (over the
        indentation scale) when the widest returned state, and with a
        Maugis-Dugdale law the one with the narrowest zone, is solved again
        with twice the modes (3/4 of them at the cap of 96).
    mode_refinements : int
        How often the curve was solved again with twice the modes because
        ``modes_error`` exceeded ``MODES_RTOL`` (1e-6).
    """

    solves: int
    radius_updates: int
    modes: int
    residual: float
    penetration: float
    tension_excess: float
    wall_time: float
    message: str = "completed"
    modes_error: float = 0.0
    mode_refinements: int = 0


@dataclass(frozen=True, eq=False)
class ContactState:
    """One converged static contact.

    Attributes
    ----------
    indentation : float
        ``delta = -Z`` [m]: how far the apex is below the undeformed wall.
    force : float
        Force on the probe [N], positive = repulsive (pushing it away).
    contact_radius : float
        ``a`` [m], where the gap opens.
    cohesive_radius : float
        ``c`` [m], outer edge of the Maugis-Dugdale tension (``= a`` without it).
    coefficients : ndarray
        Edge-basis coefficients [Pa] of the contact pressure
        (:mod:`afm_ehd.numerics.contact_basis`).
    radii, pressure, deflection, gap : ndarray
        Profiles on the default radii (201 points over twice the larger of
        ``a`` and ``c``), computed on first access: total pressure [Pa]
        (contact plus adhesion), wall deflection [m], gap [m].
        :meth:`profile` gives them at any radii.
    """

    indentation: float
    force: float
    contact_radius: float
    cohesive_radius: float
    coefficients: np.ndarray = field(repr=False)
    _solution: object = field(repr=False, compare=False)
    _problem: object = field(repr=False, compare=False)

    @property
    def apex_height(self) -> float:
        """``Z = -delta`` [m]."""
        return -self.indentation

    def profile(self, radii) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pressure [Pa], deflection [m], gap [m])`` at radii [m] (>= 0, inside the probe's domain)."""
        r = _checks.finite_array("radii", radii)
        if np.any(r < 0) or np.any(r >= self._problem._limit()):
            raise ValueError(f"radii must lie in [0, {self._problem._limit():.6g}) m (the probe's domain), "
                             f"found {float(r[(r < 0) | (r >= self._problem._limit())].ravel()[0])!r}")
        return self._problem.profile(self._solution, r.ravel())

    @cached_property
    def radii(self) -> np.ndarray:
        r_end = min(2.0 * max(self.contact_radius, self.cohesive_radius), 0.999 * self._problem._limit())
        return np.linspace(0.0, r_end, 201)

    @cached_property
    def _profiles(self):
        return self.profile(self.radii)

    @property
    def pressure(self) -> np.ndarray:
        return self._profiles[0]

    @property
    def deflection(self) -> np.ndarray:
        return self._profiles[1]

    @property
    def gap(self) -> np.ndarray:
        return self._profiles[2]


@dataclass(frozen=True)
class PullOff:
    """Where an adhesive contact ends.

    Attributes
    ----------
    force : float
        Force [N] at the end of the branch (negative: tensile).
    indentation : float
        Indentation [m] there.
    contact_radius : float
        Contact radius [m] there.
    control : str
        ``"load"`` (the minimum of F(a): pull-off under force control, as with
        a soft cantilever) or ``"displacement"`` (the minimum of delta(a):
        jump-off under displacement control, an infinitely stiff cantilever).
    """

    force: float
    indentation: float
    contact_radius: float
    control: str


@dataclass(frozen=True, eq=False)
class ContactCurve:
    """A static force-indentation curve.

    Attributes
    ----------
    indentation, force, contact_radius, cohesive_radius : ndarray
        Per point, in the order requested [m, N, m, m].
    states : tuple of ContactState
        The full solution of each point (profiles included).
    pull_off : tuple of PullOff
        The load- and displacement-controlled ends of the branch (empty
        without adhesion).
    stats : ContactStats
    """

    indentation: np.ndarray
    force: np.ndarray
    contact_radius: np.ndarray
    cohesive_radius: np.ndarray
    states: tuple = field(repr=False)
    pull_off: tuple
    stats: ContactStats


@dataclass(frozen=True)
class ContactEvent:
    """A jump of a run through contact (:func:`~afm_ehd.simulate_contact`).

    Attributes
    ----------
    time : float
        [s].
    kind : str
        ``"snap-in"`` (adhesive contact forms: the force jumps to the
        adhesive branch), ``"contact"`` (a non-adhesive contact starts),
        ``"pull-off"`` (an adhesive contact breaks at the end of its stable
        branch) or ``"separation"`` (a non-adhesive contact ends).
    apex_height : float
        ``Z`` [m] at the event.
    static_force : float
        The wall's static force [N] on the contact branch there.
    """

    time: float
    kind: str
    apex_height: float
    static_force: float


@dataclass(frozen=True, eq=False)
class ContactRun:
    """A time-domain run through contact.

    Attributes
    ----------
    time : ndarray
        Output times [s].
    base_height : ndarray or None
        Cantilever base height [m] (None without a cantilever).
    apex_height : ndarray
        ``Z`` [m] (negative: below the undeformed wall).
    force : ndarray
        Force on the sphere [N], positive repulsive (with a cantilever
        ``k d``).
    drag_force : ndarray
        Its film-drag part [N] (the rest is the wall's static force).
    contact_radius : ndarray
        [m], 0 out of contact.
    regime : tuple of str
        ``"hydrodynamic"`` (out of contact), ``"contact"`` or
        ``"adhesive neck"`` (in contact with a tensile static force).
    events : tuple of ContactEvent
    stats : dict
        ``rhs_evaluations``, ``contact_solves``, ``table_radii``,
        ``wall_time`` [s].
    """

    time: np.ndarray
    base_height: np.ndarray | None
    apex_height: np.ndarray
    force: np.ndarray
    drag_force: np.ndarray
    contact_radius: np.ndarray
    regime: tuple
    events: tuple
    stats: dict

    @property
    def indentation(self) -> np.ndarray:
        """``-Z`` [m]."""
        return -self.apex_height

    @property
    def static_force(self) -> np.ndarray:
        """``force - drag_force`` [N]: the wall's static (contact or adhesive) force."""
        return self.force - self.drag_force
