"""Through contact as one DAE: the film, the wall, the surface forces and a regularised contact.

:func:`simulate_contact_dae` runs the elastohydrodynamic time-domain system
of :func:`~afm_ehd.simulate` (:mod:`.state`, :mod:`.bdf2`) through contact.
On one radial grid the unknowns are the nodal film pressure ``p`` (Reynolds'
equation), the wall deflection ``w`` and, with a cantilever, the apex height
``Z``; the gap is ``h = Z + r^2 / 2R + w`` and the wall carries the total
pressure

    w = K (p + p_sf(h) + p_c(h)),

film, surface forces (van der Waals, double layer, ...) and contact in the
same rows. The contact conditions ``h >= 0, p_c >= 0, h p_c = 0`` are
regularised by a stiff repulsive wall law at a gap floor ``h_c`` much
smaller than every other length of the run,

    p_c(h) = P (h_c / h)^9,   P = E* + max(0, -p_sf(h_c)),

(``E*`` the wall's plane-strain modulus; the attractive surface pressure at
the floor is added so that the floor holds against van der Waals), whose
pressure is ``P`` at the floor, ``P / 512`` at twice it and negligible
beyond: where the surfaces touch the gap sits at ``h_c (P / p_c)^(1/9)``,
between ``h_c`` and a few ``h_c``, and the complementarity conditions hold to
``O(h_c)`` in the gap. The gap never closes, so Reynolds' equation holds
everywhere: inside the contact the film is ``~h_c`` thick and drains at its
own (slow, ``h^3``) rate, the trapped film of a soft contact. The results
converge to the unregularised contact as ``h_c -> 0`` (first order in
``h_c``: ``tests/test_contact_dae.py``).

Why a regularisation and not a semi-smooth (Fischer-Burmeister) complementarity
row: the contact pressure becomes one more surface-force law of the existing
DAE, with its exact Jacobian, so the Newton iteration, the error control and
the cantilever's balance are those of :func:`~afm_ehd.simulate` unchanged;
a complementarity row would need its own pressure unknowns and a semi-smooth
Newton inside BDF2, and with ``h = 0`` inside the contact Reynolds' mobility
``h^3`` vanishes there, which makes the film rows singular.

The grid has a uniform core covering 1.3 times the largest contact radius
the run can reach (from the static contact solver at the deepest apex or
rest height), so the contact edge is resolved by panels of the same width
wherever it moves; beyond the core the panels grow geometrically as in
:func:`~afm_ehd.simulate`. The step's error estimate covers the force, the
deflection, the apex height and the contact radius (the contact edge).

Per sample the result carries the regime: ``"hydrodynamic"`` (no node has a
gap below the contact level, ``2 h_c`` or the laws' rest spacing ``z0`` where
that is larger: :func:`contact_level`), ``"contact"`` (some have, static force
compressive) or ``"adhesive neck"`` (in contact and the net static force, film
excluded, tensile: the contact is held by tension). Contact events
(``"contact"`` / ``"snap-in"``, ``"separation"`` / ``"pull-off"``: the second where
the surface forces' net pressure attracts at the contact's edge) are found at
the integrator's steps; ``stats["largest_tension"]`` is the most tensile force
at any accepted step in contact (a cantilever's pull-off force), with its film
part. :func:`~.contact_dae_adhesion.law_adhesion` gives the law pair's work of adhesion and
Tabor parameter; :func:`~.contact_dae_adhesion.static_force_curve` the static
force-distance curve of the same laws on the same grid (whose stiffness against ``k`` locates a
cantilever's jump).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._core.errors import AfmEhdError
from ..numerics.grid import RadialGrid, stretched_edges
from ..numerics.reynolds import ReynoldsDiscretisation
from ..physics import _checks
from ..physics.surface_law import SurfaceForceLaw
from ..scene.walls import grid_options
from ._setup import Discretisation, check_domain, reject_unbounded_laws, serial_blas
from .accuracy import controls
from .bdf2 import BDF2, LOCAL_ERROR_FRACTION, NEWTON_FLOOR
from .contact_results import ContactEvent, ContactRun
from .errors import ConvergenceError, GapClosedError, SnapInError
from .initial import initial_state
from .problem import Problem
from .state import ERROR_ATOL, System

__all__ = ["simulate_contact_dae", "RegularisedContact", "REGIMES", "DEFAULT_GAP_FLOOR", "contact_law", "contact_level"]

#: Regime names per sample.
REGIMES = ("hydrodynamic", "contact", "adhesive neck")
#: Default gap floor h_c [m]: about a molecular thickness (converged to ~1e-3 of Hertz at 100 nm indentation).
DEFAULT_GAP_FLOOR = 1e-10
#: Exponent of the repulsive wall law.
REPULSION_EXPONENT = 9
#: A node is in contact where its gap is below this multiple of the floor (the wall law's pressure there is
#: 2^-9 of its reference: the edge of the regularised contact).
CONTACT_GAP_FACTOR = 2.0
#: ... or below the laws' rest spacing z0 where that is larger and within this many floors (contact_level).
ADHESIVE_MINIMUM_FLOORS = 8.0
#: ... and the contact ends where every gap exceeds this multiple of the floor (hysteresis).
LEAVE_GAP_FACTOR = 3.0
#: Newton's gap scale follows the smallest gap up to this multiple of the floor.
GAP_SCALE_CAP = 100.0
#: Panels across the grid's uniform core, per preset.
CORE_PANELS = {"fast": 8, "default": 12, "accurate": 20}
#: The core covers this multiple of the largest contact radius the run can reach.
CORE_COVER = 1.3
DEFAULT_SAMPLES = 200
#: The force error's floor over the Newton gap tolerance times the laws' stiffness: the quadratic predictor
#: carries the Newton noise of three states with Lagrange weights up to 7, and the iteration stops on an
#: estimate of its remaining error, not a bound.
NOISE_FACTOR = 100.0


@dataclass(frozen=True)
class RegularisedContact(SurfaceForceLaw):
    """Repulsive wall law ``p_c(h) = P (h_c / h)^m`` [Pa] standing for the contact constraint.

    Parameters
    ----------
    floor : float
        Gap floor ``h_c`` [m] (> 0).
    reference : float
        ``P`` [Pa] (> 0): the law's pressure at the floor.
    exponent : int
        ``m`` (>= 3).
    """

    floor: float
    reference: float
    exponent: int = REPULSION_EXPONENT
    name: ClassVar[str] = "contact"
    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap", "derjaguin_force"})

    def __post_init__(self):
        _checks.positive("floor", self.floor, "m")
        _checks.positive("reference", self.reference, "Pa")
        if int(self.exponent) != self.exponent or self.exponent < 3:
            raise ValueError(f"exponent must be an integer >= 3, got {_checks.shown(self.exponent)}")

    def pressure(self, h):
        """Pressure [Pa] at gaps ``h`` [m] (> 0)."""
        return self.pressure_unchecked(_checks.gap(h))

    def dpressure_dgap(self, h):
        """Its gap derivative [Pa/m]."""
        return self.dpressure_dgap_unchecked(_checks.gap(h))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` at apex gap ``gap``."""
        return self.derjaguin_force_unchecked(_checks.gap(gap), float(radius))

    def pressure_unchecked(self, h):
        return self.reference * self._power(self.floor / h)

    def dpressure_dgap_unchecked(self, h):
        return -self.exponent * self.reference * self._power(self.floor / h) / h

    def _power(self, x):
        """``x**m`` by squaring (numpy's ``**`` with an integer exponent goes through ``pow``: 3x slower)."""
        m, out, sq = int(self.exponent), None, x
        while m:
            if m & 1:
                out = sq if out is None else out * sq
            m >>= 1
            if m:
                sq = sq * sq
        return out

    def derjaguin_force_unchecked(self, gap, radius):
        m = self.exponent
        return 2.0 * math.pi * radius * self.reference * self.floor / (m - 1) * (self.floor / gap) ** (m - 1)


def contact_law(scene, gap_floor: float = DEFAULT_GAP_FLOOR) -> RegularisedContact:
    """The regularised contact law the DAE adds to ``scene``'s surface forces at floor ``gap_floor`` [m]."""
    hc = _checks.positive("gap_floor", gap_floor, "m")
    attraction = sum(max(0.0, -float(np.asarray(f.pressure(np.array([hc])))[0])) for f in scene.surface_forces)
    return RegularisedContact(hc, _modulus(scene.wall) + attraction)


class ContactProblem(Problem):
    """:class:`Problem` with the regularised contact among the laws and a grid whose core covers the contact."""

    def __init__(self, scene, resolution, domain, law: RegularisedContact, core_radius: float, core_panels: int):
        self._core = (core_radius, core_panels)
        super().__init__(scene, resolution, domain)
        self.contact = law
        self.forces = self.forces + (law,)
        self.names = self.names + [law.name]
        self._fast_pressures = self._fast_pressures + (law.pressure_unchecked,)
        self._fast_derjaguin = self._fast_derjaguin + (law.derjaguin_force_unchecked,)
        # Newton and the error norm measure gaps against the smallest gap the run has: the floor
        self.h_min_scale = min(self.h_min_scale, law.floor)
        self._apex_cache = (math.nan, math.nan)

    def apex(self, t) -> float:
        """The prescribed height at ``t`` [m], kept for the last ``t``: the cantilever's row asks for it at every
        Newton iteration of a step at the same time, and a measured motion's spline costs ~70 us a call (9% of a
        run)."""
        t_c, z_c = self._apex_cache
        if t == t_c:
            return z_c
        z = float(self.motion.apex_height(t))
        self._apex_cache = (t, z)
        return z

    def _discretisation(self, scene, max_gap, resolution, domain, resolve):
        probe, wall = scene.probe, scene.wall
        options = grid_options(resolution)
        r_core, panels = self._core
        r_max = max(wall.default_r_max(probe.lubrication_radius(max_gap)) * check_domain(domain), 4.0 * r_core)
        width = r_core / panels
        edges = stretched_edges(width, r_max, core=float(panels), core_panel=1.0, growth=options["growth"])
        grid = RadialGrid(edges, order=options["order"], kind="lobatto", length_scale=width)
        return Discretisation(grid, ReynoldsDiscretisation(grid, scene.fluid.viscosity), wall.deflection_operator(grid),
                              grid.area_weights(), probe.radius, probe, grid.nodes**2 / (2.0 * probe.radius), None)


def contact_level(scene, floor: float) -> float:
    """The gap [m] below which a node is in contact: ``CONTACT_GAP_FACTOR`` floors, or the laws' rest spacing ``z0``
    (:func:`~.contact_dae_adhesion.law_adhesion`) where that is larger and within ``ADHESIVE_MINIMUM_FLOORS`` floors (a stiff wall under
    van der Waals: ``z0 = h_c (1 + E* / |p_sf(h_c)|)^(1/6)``, 2.6 h_c at 100 MPa, where the neck never reaches
    ``2 h_c``); a root of the net pressure further out is a secondary minimum (a double layer's), not contact."""
    level = CONTACT_GAP_FACTOR * floor
    if any(float(np.asarray(f.pressure(np.array([floor])))[0]) < 0.0 for f in scene.surface_forces):
        from .contact_dae_adhesion import law_adhesion

        z0 = law_adhesion(scene, floor).equilibrium_gap
        if z0 < ADHESIVE_MINIMUM_FLOORS * floor:
            level = max(level, z0)
    return level


def contact_radius(r, h, level) -> float:
    """Outermost radius [m] where the gap crosses ``level`` [m] (0 if nowhere below it)."""
    below = np.nonzero(h < level)[0]
    if not below.size:
        return 0.0
    i = int(below[-1])
    if i == h.size - 1:
        return float(r[-1])
    # linear in the gap between the two nodes that bracket the level
    return float(r[i] + (r[i + 1] - r[i]) * (level - h[i]) / (h[i + 1] - h[i]))


class ContactSystem(System):
    """The DAE's blocks; the step's error also measures the contact radius (the contact edge's position)."""

    def __init__(self, pb: ContactProblem, edge_scale: float):
        super().__init__(pb)
        self.edge_scale = edge_scale
        self.level = CONTACT_GAP_FACTOR * pb.contact.floor  # the contact level (the run sets contact_level's)
        self.edge_seen = 0.0
        self.rtol = None  # set by the run (the Newton tolerance below follows BDF2's)
        mask = np.zeros(self.scale.size, dtype=bool)
        # (the deflection only: the apex row is the cantilever's force balance, which the results hold to 1e-6)
        if self._w_slice is not None:
            mask[self._w_slice] = True
        self._gap_mask = mask if mask.any() else None
        for b in self.blocks:
            if b.name == "apex":
                b.error = _apex_error.__get__(b)
            if b.name == "pressure":
                b.error = _force_error.__get__(b)
                b.system = self
            if b.name == "deflection" and not pb.scene.wall.is_viscoelastic:
                b.error = _deflection_error.__get__(b)

    def evaluate(self, t, x, xdot):
        ev = super().evaluate(t, x, xdot)
        self._gap_now = ev.hmin
        return ev

    def increment(self, dx) -> float:
        """Newton's increment with the deflection measured against the larger of the floor
        and the present smallest gap (of the iteration's last evaluation): against the floor alone a film 50 nm
        thick was converged to 1e-18 m, 500 times tighter than in contact."""
        gap = getattr(self, "_gap_now", 0.0)
        if not gap > self.pb.h_min_scale or self._gap_mask is None:
            return super().increment(dx)
        scale = np.where(self._gap_mask, min(gap, GAP_SCALE_CAP * self.pb.h_min_scale), self.scale)
        return float((np.abs(dx) / scale).max())

    def error(self, ev_new, ev_pred, tol) -> float:
        err = super().error(ev_new, ev_pred, tol)
        pb = self.pb
        if not ev_pred.hmin > 0.0:
            return err
        a_new = contact_radius(pb.r, ev_new.h, self.level)
        a_pred = contact_radius(pb.r, ev_pred.h, self.level)
        self.edge_seen = max(self.edge_seen, a_new)
        if a_new == 0.0 or a_pred == 0.0:
            # the contact opens or closes within the step: where a trapped film lies flat at the contact level
            # its crossing radius jumps between 0 and the film's width, which no step size makes smooth
            return err
        budget = max(tol * max(self.edge_seen, 0.1 * self.edge_scale), ERROR_ATOL * self.edge_scale)
        return max(err, abs(a_new - a_pred) / budget)


class ContactBDF2(BDF2):
    """BDF2 whose predictor never closes the gap: where the quadratic extrapolation would take a gap below half
    its last value (a fast approach onto the floor, a snap-in) it is pulled back along the line to the last
    state, so that Newton starts from an evaluable state (the corrector is unchanged)."""

    @staticmethod
    def budget_step_floor(rtol) -> float:
        """1e-3, as :func:`_force_error`'s Newton noise floor assumes (the scaled floor is not measured here)."""
        return 1e-3

    def _predict(self, t_new):
        x = super()._predict(t_new)
        if len(self.hist) == 1:
            return x
        x_last = self.hist[-1][1]
        h_last, h = self._gap(self.hist[-1][0], x_last), self._gap(t_new, x)
        drop = h_last - h
        worst = float(np.max(np.where(drop > 0.0, drop / (0.5 * h_last), 0.0)))
        if worst <= 1.0:
            return x
        return x_last + (x - x_last) / worst

    def _gap(self, t, x):
        """``h = Z + r^2 / 2R + w`` of state ``x`` at ``t`` (as :class:`~.state.Evaluation` forms it)."""
        sysm = self.system
        w = x[sysm._w_slice] if sysm._w_slice is not None else 0.0
        if sysm._apex_slice is not None:
            return sysm.pb.gap_at(float(x[sysm._apex_slice][0]), w)
        return sysm.motion_at(t)[2] + w


def _force_error(block, ev_new, ev_pred, tol):
    """The force's error as :class:`~.state.PressureBlock` measures it, with a floor at what the Newton iteration
    resolves: where van der Waals and the contact law both reach ~1e8 Pa at the floor and cancel to the net
    contact pressure, the gap's Newton tolerance times their stiffness is a force far above the net force's
    budget at small steps (the step then shrank without end, 1e-13 s, at a snap-in)."""
    pb = block.pb
    F_new, _ = ev_new.force(pb)
    F_pred = ev_pred.force(pb)[0] if ev_pred.hmin > 0 else F_new
    block.seen = max(block.seen, abs(F_new))
    sysm = block.system
    newton_gap = pb.h_min_scale * max(0.05 * sysm.rtol * LOCAL_ERROR_FRACTION * 1e-3
                                      * min(1.0, max(1e-3, sysm.deflection_seen / pb.h_min_scale)), NEWTON_FLOOR)
    noise = NOISE_FACTOR * newton_gap * float(pb.W @ np.abs(ev_new.surface_stiffness(pb)))
    budget = max(tol * max(1e-3 * pb.f_scale, block.seen), ERROR_ATOL * pb.f_scale, noise)
    return abs(F_new - F_pred) / budget


def _deflection_error(block, ev_new, ev_pred, tol):
    """The deflection's error relative to the larger of the largest deflection met and the present smallest gap
    (as the apex height's): the film's force depends on the gap relative to itself, so before contact a
    deflection error small against the gap is small in the force; against the deflection alone (growing from
    nothing on approach, floored at 1e-3 of the gap floor) the approach's first 0.1 s took 820 of 3200 steps."""
    w_sc = block.pb.h_min_scale
    block.seen = max(block.seen, float(np.abs(ev_new.w).max()))
    ref = max(1e-3 * w_sc, block.seen, ev_new.hmin)
    return float(np.abs(ev_new.w - ev_pred.w).max()) / max(tol * ref, ERROR_ATOL * w_sc)


def _apex_error(block, ev_new, ev_pred, tol):
    """The apex height's error relative to the larger of the present smallest gap and the apex height itself
    (floored at the Newton scale): in free flight the film's force depends on the gap relative to itself; in
    contact on the indentation, and the force block measures what an apex error does to the force. (Against the floor alone, as the film runs of :func:`simulate` measure
    it, a free flight at 1 um/s took 16 steps per output sample.)"""
    h = max(ev_new.hmin, abs(ev_new.Z), block.pb.h_min_scale)
    return abs(ev_new.Z - ev_pred.Z) / max(tol * h, ERROR_ATOL * h)


def _check(scene, preset, samples, on_snap_in, gap_floor, max_steps):
    from ..scene.bodies import Sphere
    from ..scene.scene import Scene

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    if not isinstance(scene.probe, Sphere):
        raise TypeError(f"the contact DAE needs a Sphere probe (its grid and far field are the paraboloid's), got "
                        f"{type(scene.probe).__name__}")
    if scene.wall.is_rigid:
        raise TypeError("the contact DAE needs a deformable wall (an elastic or viscoelastic half-space, layer or "
                        f"bilayer): a rigid wall cannot be indented, got {type(scene.wall).__name__}")
    if scene.slip is not None:
        raise ValueError("the contact DAE does not take slip yet; pass a scene with slip=None")
    if preset not in CORE_PANELS:
        raise ValueError(f"preset must be one of {sorted(CORE_PANELS)}, got {_checks.shown(preset)}")
    if on_snap_in not in ("jump", "stop"):
        raise ValueError(f"on_snap_in must be 'jump' (go through contact) or 'stop' (end the run there with "
                         f"SnapInError), got {_checks.shown(on_snap_in)}")
    hc = _checks.positive("gap_floor", gap_floor, "m")
    if not hc < 1e-2 * scene.rest_max_gap:
        raise ValueError(f"gap_floor = {_checks.shown(hc)} m must be much smaller than the run's gaps (< 1e-2 of the "
                         f"largest rest gap {scene.rest_max_gap:.3g} m)")
    if samples is not None:
        samples = _checks.positive_int("samples", samples)
        if samples < 8:
            raise ValueError(f"samples must be >= 8, got {_checks.shown(samples)}")
    reject_unbounded_laws(scene.surface_forces)
    return hc, samples, _checks.positive_int("max_steps", max_steps)


def _modulus(wall) -> float:
    """Plane-strain modulus E* [Pa] of the wall's top material (the instantaneous one of a viscoelastic wall)."""
    if wall.is_viscoelastic:
        wall = wall.at_modulus(wall.youngs_modulus)
    return float(wall.response.plane_strain_modulus)


def _core_radius(scene, hc, rest_heights) -> float:
    """Largest contact radius [m] the run can reach (static, no adhesion, at the deepest apex or rest height),
    times CORE_COVER; at least a film's length scale at 10 gap floors."""
    from .contact import contact_curve

    wall = scene.wall.at_modulus(scene.wall.youngs_modulus) if scene.wall.is_viscoelastic else scene.wall
    depth = max(-float(np.min(rest_heights)), 0.0)
    R = scene.probe.radius
    a = 0.0
    if depth > 0.0:  # (contact_curve refuses a depth through a layer, naming it)
        a = float(contact_curve(scene.probe, wall, [depth]).contact_radius[0])
    if any(float(np.asarray(f.pressure(np.array([hc])))[0]) < 0.0 for f in scene.surface_forces):
        # an adhesive neck is wider than the contact at the same depth: JKR's radius at zero load for the work of
        # adhesion the attractive laws give between the floor and 1 um (Derjaguin)
        work = 0.0
        for f in scene.surface_forces:
            try:
                work += max(0.0, -float(f.derjaguin_force(hc, R)) / (2.0 * math.pi * R))
            except ValueError:
                pass
        estar = _modulus(scene.wall)
        a = max(a, (6.0 * math.pi * work * R * R / (4.0 * estar / 3.0)) ** (1.0 / 3.0))
    return max(CORE_COVER * a, 4.0 * math.sqrt(2.0 * R * 10.0 * hc))


def simulate_contact_dae(scene, *, preset: str = "default", gap_floor: float = DEFAULT_GAP_FLOOR,
                         samples: int | None = None, on_snap_in: str = "jump", initial: str | None = None,
                         max_steps: int = 200_000) -> ContactRun:
    """Run the scene's motion through contact with film, wall, surface forces and contact in one DAE.

    Parameters
    ----------
    scene : Scene
        A sphere over a deformable wall (elastic or viscoelastic half-space,
        layer, bilayer), with or without a cantilever (the motion then
        drives its base, which may pass the wall), with or without surface
        forces (van der Waals, double layer, short-range laws). Adhesion
        comes from the attractive surface forces (a van der Waals law gives
        a work of adhesion ``~A / (12 pi h_c^2)``), not from an adhesion law.
    preset : {"fast", "default", "accurate"}
        Tolerance of the time stepping (1e-2, 1e-3, 1e-5, as :func:`simulate`)
        and panels across the contact (8, 12, 20).
    gap_floor : float
        ``h_c`` [m] of the regularised contact (module docstring), > 0 and
        below 1e-2 of the largest rest gap; default 1e-10 m. The contact
        force converges to the unregularised one linearly as ``h_c -> 0``;
        with van der Waals it is also the law's cutoff (the work of adhesion
        depends on it).
    samples : int, optional
        Output samples (>= 8); default 200, or a MeasuredMotion's own times.
    on_snap_in : {"jump", "stop"}
        ``"stop"`` ends the run at the first contact with :class:`SnapInError`
        (``partial`` = the run up to there).
    initial : {"steady", "rest"}, optional
        The first state, as in :func:`simulate`.
    max_steps : int
        Step limit (:class:`ConvergenceError` beyond it).

    Returns
    -------
    ContactRun
        Per sample: time, base and apex height, force (total) and its film
        (drag) part, contact radius (where the gap crosses the contact level) and
        regime; the events; ``stats`` with ``formulation="dae"``, the gap
        floor, the step counts, ``grid_nodes``, ``min_gap`` and
        ``force_components`` (per sample, by law) and ``cpu_time`` [s].

    Raises
    ------
    SnapInError
        ``on_snap_in="stop"`` at the first contact; or the step size
        collapses under attractive surface forces (``partial`` attached).
    ConvergenceError, GapClosedError
        ``max_steps`` reached, or the step size collapsed (``partial`` attached).
    """
    hc, samples, max_steps = _check(scene, preset, samples, on_snap_in, gap_floor, max_steps)
    if initial is None:
        initial = "rest" if scene.motion.period is not None else "steady"
    if initial not in ("steady", "rest"):
        raise ValueError(f"initial must be 'steady', 'rest' or None, got {_checks.shown(initial)}")
    with serial_blas():
        return _run(scene, preset, hc, samples, on_snap_in, initial, max_steps)


def dae_from_simulate_contact(scene, adhesion, preset, samples, on_snap_in, gap_floor):
    """``simulate_contact(..., formulation="dae")``: the DAE, refusing what it does not take."""
    if adhesion is not None:
        raise ValueError(f"adhesion={_checks.shown(adhesion)} is a law of the quasi-static contact; the DAE takes "
                         "adhesion from the scene's attractive surface forces (e.g. VanDerWaals, cut off at the gap "
                         "floor); pass adhesion=None with formulation='dae'")
    return simulate_contact_dae(scene, preset=preset, samples=samples, on_snap_in=on_snap_in,
                                gap_floor=DEFAULT_GAP_FLOOR if gap_floor is None else gap_floor)


def _output_times(m, samples):
    ts = float(m.start_time)
    if samples is None and m.default_output_times is not None:
        return np.array(m.default_output_times, dtype=float)
    return np.linspace(ts, ts + m.duration, (samples or DEFAULT_SAMPLES) + 1)


def _run(scene, preset, hc, samples, on_snap_in, initial, max_steps):
    """Set the DAE up, step it to every output time with the contact watcher, and return the run.

    Kept in one piece (about 100 lines): the stepping loop's state -- the stepper, the contact flag with its
    hysteresis, the events found between steps, the output cursor and the rows -- changes at every step;
    split into functions, all of it would travel through every call and back (as in :func:`simulate`'s loop).
    """
    t0, c0 = _time.perf_counter(), _time.process_time()
    m, cant = scene.motion, scene.cantilever
    cfg = controls(preset)
    t_out = _output_times(m, samples)
    offset = cant.offset if cant is not None else 0.0
    rest = np.asarray(m.apex_height(t_out), dtype=float) + offset
    law = contact_law(scene, hc)
    level = contact_level(scene, hc)
    r_core = _core_radius(scene, hc, rest)
    pb = ContactProblem(scene, cfg.resolution, cfg.domain, law, r_core, CORE_PANELS[preset])
    system = ContactSystem(pb, r_core)
    system.level = level
    system.rtol = cfg.rtol
    counts = {"steps": 0, "rejected": 0, "newton": 0, "jac": 0}
    rows, events = [], []
    # the events are named snap-in / pull-off where the laws' net pressure attracts at twice the floor (the
    # contact's edge) or the contact level is the laws' rest spacing, contact / separation otherwise (a double
    # layer outweighing van der Waals there)
    adhesive = level > CONTACT_GAP_FACTOR * hc or bool(scene.surface_forces) and float(
        sum(np.asarray(f.pressure(np.array([2.0 * hc])), dtype=float)[0] for f in scene.surface_forces)) < 0.0
    state = {"contact": False, "tension": (math.nan, 0.0, 0.0, math.nan)}

    def stats(message):
        return {"formulation": "dae", "gap_floor": hc, "contact_reference_pressure": law.reference,
                "steps": counts["steps"], "rejected_steps": counts["rejected"], "newton_iterations": counts["newton"],
                "jacobian_evaluations": counts["jac"], "grid_nodes": pb.N, "core_radius": r_core,
                "min_gap": np.array([row[7] for row in rows]),
                "force_components": {name: np.array([row[8][name] for row in rows]) for name in pb.names},
                "largest_tension": dict(zip(("time", "force", "drag_force", "apex_height"), state["tension"])),
                "wall_time": _time.perf_counter() - t0, "cpu_time": _time.process_time() - c0, "message": message}

    def result(message):
        base = None if cant is None else np.array([row[1] for row in rows])
        cols = [np.array([row[j] for row in rows]) for j in (0, 2, 3, 4, 5)]
        return ContactRun(cols[0], base, cols[1], cols[2], cols[3], cols[4], tuple(row[6] for row in rows),
                          tuple(events), stats(message))

    def read(t, x, xdot):
        last = state["stepper"].last if "stepper" in state else None
        # the step's accepted evaluation (its force already formed by the error estimate) when it is this state's
        ev = last if last is not None and last.t == t and last.x is x else system.evaluate(t, x, xdot)
        F, comps = ev.force(pb)
        drag = comps["hydrodynamic"]
        a = contact_radius(pb.r, ev.h, level)
        return ev, F, drag, a

    def watch(t, x, xdot):  # after every accepted step: contact events at the step where they happen
        ev, F, drag, a = read(t, x, xdot)
        # hysteresis: in at a gap below CONTACT_GAP_FACTOR floors, out only beyond LEAVE_GAP_FACTOR floors (a
        # trapped film lying flat at the contact level would otherwise flicker in and out)
        touching = a > 0.0 if not state["contact"] else ev.hmin <= LEAVE_GAP_FACTOR / CONTACT_GAP_FACTOR * level
        if state["contact"] and F < state["tension"][1]:
            # the pull-off force a cantilever records (its most tensile deflection), at the step it happens
            state["tension"] = (float(t), float(F), float(drag), float(ev.Z))
        if touching == state["contact"]:
            return
        state["contact"] = touching
        static = F - drag
        if touching:
            kind = "snap-in" if adhesive else "contact"
        else:
            kind = "pull-off" if adhesive else "separation"
        events.append(ContactEvent(float(t), kind, float(ev.Z), float(static)))
        if touching and on_snap_in == "stop":
            raise _Stop(float(t))

    def record(t, x, xdot):
        ev, F, drag, a = read(t, x, xdot)
        if not (np.all(np.isfinite(ev.h)) and math.isfinite(F)):
            raise ConvergenceError(f"non-finite state at t = {t:.6g} s", time=float(t), gap=float("nan"),
                                   partial=result("non-finite values"))
        regime = "hydrodynamic" if not state["contact"] else ("adhesive neck" if F - drag < 0.0 else "contact")
        base = float(m.apex_height(t)) if cant is not None else None
        _, comps = ev.force(pb)
        rows.append((float(t), base, float(ev.Z), float(F), float(drag), a, regime, ev.hmin, dict(comps)))

    t_first = float(t_out[0])
    x, xdot = initial_state(system, t_first, initial, cfg)
    state["contact"] = contact_radius(pb.r, system.evaluate(t_first, x, xdot).h, level) > 0.0
    if state["contact"]:
        raise ValueError(f"the run starts in contact (t = {t_first:.6g} s); start the motion with the sphere off "
                         "the wall")
    record(t_first, x, xdot)
    stepper = ContactBDF2(system, cfg.rtol, counts, max_steps, after_step=watch)
    state["stepper"] = stepper
    stepper.reset(t_first, x)
    for t in t_out[1:]:
        try:
            x = stepper.advance_to(float(t))
        except _Stop as stop:
            exc = SnapInError(f"{events[-1].kind} at t = {stop.t:.6g} s (apex height {events[-1].apex_height:.4g} m):"
                              " the run stops there (on_snap_in='stop'; pass 'jump' to go through contact)",
                              gap=hc, time=stop.t)
            exc.partial = result("stopped at contact")
            raise exc from None
        except (GapClosedError, SnapInError, ConvergenceError) as exc:
            exc.partial = result(str(exc))
            raise
        record(float(t), x, stepper.xdot)
    return result("completed")


class _Stop(AfmEhdError):
    """Internal signal: the run reached the contact it stops at (caught here, never raised to users)."""

    def __init__(self, t):
        self.t = t
