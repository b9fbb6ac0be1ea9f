"""Approach, contact, dwell and retract in time: quasi-static contact coupled to the film's drag.

This is the time-domain run *through* contact (:func:`simulate_contact`).
Its formulation (documented in ``docs/contact.md``, "In time") is a
quasi-static contact coupling:

* The wall is elastic, so its state is the static one at the current apex
  height: in contact, the exact contact solution of
  :mod:`afm_ehd.solvers.contact` (wall operator, adhesion law) at contact
  radius ``a``; out of contact, the undeformed wall (with a Maugis-Dugdale
  law, its tension ``-sigma0`` acts where the rigid gap is below ``h0``).
* The liquid acts through the Reynolds squeeze drag of the film on that
  static gap, ``F_drag = -C Z'``, ``C = 6 pi mu int_a^inf 2 r Q / h_f^3 dr``
  with ``h_f = max(h, film_cutoff)`` and the flux ``Q = int_a^r (dh/dZ) s ds``
  of the film thinning at the rate the static branch gives (the wall follows
  the probe near the contact edge, moves rigidly far out; 0 inside the
  contact). Without the cutoff the drag diverges at the contact edge (the
  gap opens like ``(r - a)^(3/2)``); the cutoff is the molecular thickness
  below which the film is no longer a continuum. Out of contact this is
  ``C = 6 pi mu R^2 / max(Z, h_c)``, the rigid-wall drag: the wall's elastic
  flattening of the film (the elastohydrodynamics of :func:`simulate`) is
  not part of this run.
* The scene's surface forces act out of contact on the wall deformed by them
  at rest (:mod:`afm_ehd.solvers.contact_outside`); contact starts where
  that static branch ends (the wall's snap-in) or at the undeformed wall.
* With a cantilever the apex height follows from the massless spring
  balance ``k (Z - Z_rest) = F_static + F_drag``, an ODE in ``Z`` integrated
  under error control (scipy's LSODA); snap-in (the force jumping to the
  adhesive branch at touch) and pull-off (the contact radius reaching the
  end of its stable branch, where the contact breaks) are events the run
  goes through. Without a cantilever the apex follows the motion and the
  force is evaluated at every sample.

The contact branch is tabulated once per run (one :func:`contact_curve` call
on a geometric set of contact radii, cubic splines in ``a``).
"""
from __future__ import annotations

import bisect
import math
import time as _time

import numpy as np
from scipy import integrate, interpolate, optimize

from .._core.errors import AfmEhdError
from ..physics import _checks
from ..physics.adhesion import JKRAdhesion, MaugisDugdale
from .contact import _Branch, _Contact, _mode_error, _pull_offs, contact_curve
from ._setup import serial_blas
from .contact_results import ContactEvent, ContactRun
from .errors import SnapInError

__all__ = ["simulate_contact", "ContactRun", "ContactEvent", "REGIMES"]

#: Regime names per sample.
REGIMES = ("hydrodynamic", "contact", "adhesive neck")
#: ODE tolerance and table size per preset.
PRESETS = {"fast": (1e-4, 33), "default": (1e-6, 49), "accurate": (1e-8, 97)}
DEFAULT_SAMPLES = 200
#: Drag-table nodes: Gauss points per panel and panels from the edge outwards.
_DRAG_ORDER, _DRAG_PANELS = 6, 14


def _drag_outside(mu, R, Z, hc):
    return 6.0 * math.pi * mu * R * R / max(Z, hc)


#: Relative step in the contact radius for the gap's rate along the branch.
_RATE_STEP = 1e-6


def _drag_in_contact(mu, R, state, nearby, hc) -> float:
    """The film's drag coefficient [N s/m] at a contact ``state`` (``F_drag = -C Z'``).

    ``C = 6 pi mu int_a^inf 2 r Q(r) / max(h, hc)^3 dr`` with the flux
    ``Q(r) = int_a^r g(s) s ds`` of the film's thinning rate per unit apex
    speed ``g = dh/dZ`` along the branch (from ``nearby``, the state at a
    contact radius ``_RATE_STEP`` larger): near the edge the wall follows the
    probe and ``g -> 0``; far out ``g -> 1`` (rigid). Beyond ``r_max`` the gap
    is ``h(r_max) + (r^2 - r_max^2) / 2R`` and ``g = 1`` (closed-form tail).
    Out of contact the same formula gives ``6 pi mu R^2 / Z``.
    """
    a = state.contact_radius
    r_max = min(6.0 * max(a, state.cohesive_radius), 0.999 * state._problem._limit())
    x, w = np.polynomial.legendre.leggauss(_DRAG_ORDER)
    edges = a + (r_max - a) * np.concatenate([[0.0], np.geomspace(1e-5, 1.0, _DRAG_PANELS)])
    lo, hi = edges[:-1], edges[1:]
    r = (0.5 * (hi - lo)[:, None] * (x[None, :] + 1.0) + lo[:, None]).ravel()
    wt = (0.5 * (hi - lo)[:, None] * w[None, :]).ravel()
    radii = np.concatenate([r, [r_max]])
    h = state.profile(radii)[2]
    g = (nearby.profile(radii)[2] - h) / (nearby.apex_height - state.apex_height)
    # flux by the trapezoidal rule on the (increasing) nodes, from the edge where Q = 0
    gr = g * radii
    Q = np.concatenate([[0.5 * gr[0] * (radii[0] - a)], 0.5 * (gr[1:] + gr[:-1]) * np.diff(radii)]).cumsum()
    hf = np.maximum(h[:-1], hc)
    body = float(np.sum(wt * 2.0 * r * Q[:-1] / hf**3))
    hm, qm = max(float(h[-1]), hc), float(Q[-1])
    tail = R * qm / (hm * hm) + R * R / hm
    return 6.0 * math.pi * mu * (body + tail)


class _Table:
    """The contact branch ``delta(a), F(a), C(a)`` on ``[a_end, a_hi]`` (stable under displacement control)."""

    def __init__(self, probe, wall, adhesion, depth, mu, hc, n, modes):
        R = probe.radius
        estar = wall.response.plane_strain_modulus
        # a contact wide enough for the deepest indentation the run can reach (and the adhesive branch's ends)
        probe_cap = 0.5 * probe.domain_radius
        a_hi, factor = 0.0, 1
        if depth > 0:
            L = wall.total_thickness
            target = 1.1 * depth if L is None else min(1.1 * depth, 0.95 * L)
            deepest = contact_curve(probe, wall, [target], adhesion=adhesion, modes=modes)
            a_hi = float(deepest.contact_radius[0])
            # the basis that passed contact_curve's error control at the deepest state serves the whole table
            factor = 2 ** deepest.stats.mode_refinements
        a_hi = max(a_hi, math.sqrt(R * 1e-9) if adhesion is None else 0.0)
        if adhesion is not None:  # twice JKR's radius at zero load
            a_hi = max(a_hi, 2.0 * (6.0 * math.pi * adhesion.work * R * R / (4.0 * estar / 3.0)) ** (1.0 / 3.0))
        a_hi = min(a_hi, probe_cap)
        problem = _Contact(probe, wall, adhesion, modes, mode_factor=factor)
        branch = _Branch(problem)
        a_end, self.load_end = 0.0, None
        if adhesion is not None:
            ends = {p.control: p for p in _pull_offs(branch, a_hi)}
            self.load_end = ends["load"]
            a_end = ends["displacement"].contact_radius
            # denser towards the branch's end, where delta'(a) -> 0 (u^1.5 spacing: force and indentation
            # interpolated to ~1e-6 with 49 radii on a layer, against 5e-4 on a geometric set)
            a = a_end + (a_hi - a_end) * np.linspace(0.0, 1.0, n) ** 1.5
        else:
            a = a_hi * np.geomspace(1e-3, 1.0, n)
        sols = [branch.at(float(x)) for x in a]
        d = np.array([x.indentation for x in sols])
        F = np.array([x.force for x in sols])
        # the basis' error estimate at the table's widest state (N against 2N modes), reported in the run's stats
        self.modes_error = _mode_error(problem, probe, wall, adhesion, (), sols)
        self.solves = problem.solves
        # the drag varies slowly along the branch: every third state (and the last) carries it
        pick = sorted(set(range(1 if a_end > 0 else 0, a.size, 3)) | {a.size - 1})
        C = np.array([_drag_in_contact(mu, R, problem.state(sols[j])[0],
                                       problem.state(branch.at(float(a[j]) * (1.0 + _RATE_STEP)))[0], hc)
                      for j in pick])
        self.log_drag = _Cubic(np.log(a[pick]), np.log(C))
        self.a_end, self.a_hi = float(a[0]), float(a[-1])
        if adhesion is None:  # delta ~ a^2, F ~ a^3: nearly straight in logarithms
            self.delta = _Cubic(a, d, logs=True)
            self.force = _Cubic(a, F, logs=True)
        else:
            self.delta = _Cubic(a, d)
            self.force = _Cubic(a, F)
        # the inverse a(delta) by a dense table and Newton steps on the spline
        self._a_dense = np.geomspace(a[0], a[-1], 4000)
        self._d_dense = self.delta.spline(self._a_dense)
        self.radii = a
        self.z_max = -float(d[0])  # the highest apex height in contact: the end of the branch
        self.z_min = -float(d[-1])
        self.adhesive = adhesion is not None

    def radius(self, Z: float) -> float:
        """Contact radius on the branch where ``delta(a) = -Z``."""
        target = -Z
        if target <= self.delta(self.a_end):
            return self.a_end
        if target >= self.delta(self.a_hi):
            raise _Deeper(Z)
        a = float(np.interp(target, self._d_dense, self._a_dense))
        for _ in range(8):
            value, slope = self.delta.value_slope(a)
            if not slope > 0:
                break
            step = (value - target) / slope
            a_new = min(max(a - step, self.a_end), self.a_hi)
            if abs(a_new - a) <= 1e-13 * a:
                return a_new
            a = a_new
        return optimize.brentq(lambda x: self.delta(x) - target, self.a_end, self.a_hi, xtol=1e-14 * self.a_hi,
                               rtol=1e-13)

    def at(self, Z: float):
        a = self.radius(Z)
        return a, self.force(a), math.exp(self.log_drag(math.log(a)))


class _Cubic:
    """A cubic spline with a fast scalar evaluation (Horner on its pieces; the run calls it ~1e4 times)."""

    def __init__(self, x, y, logs=False):
        self.logs = logs
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        sp = interpolate.CubicSpline(np.log(x), np.log(y)) if logs else interpolate.CubicSpline(x, y)
        self._sp = sp
        self.x = [float(v) for v in sp.x]
        self.c = sp.c.T.tolist()

    def spline(self, x):
        x = np.asarray(x, dtype=float)
        return np.exp(self._sp(np.log(x))) if self.logs else self._sp(x)

    def _piece(self, x):
        i = min(max(bisect.bisect_right(self.x, x) - 1, 0), len(self.c) - 1)
        return x - self.x[i], self.c[i]

    def __call__(self, x: float) -> float:
        if self.logs:
            t, (c3, c2, c1, c0) = self._piece(math.log(x))
            return math.exp(((c3 * t + c2) * t + c1) * t + c0)
        t, (c3, c2, c1, c0) = self._piece(x)
        return ((c3 * t + c2) * t + c1) * t + c0

    def value_slope(self, x: float):
        if self.logs:
            t, (c3, c2, c1, c0) = self._piece(math.log(x))
            v = math.exp(((c3 * t + c2) * t + c1) * t + c0)
            return v, v / x * ((3.0 * c3 * t + 2.0 * c2) * t + c1)
        t, (c3, c2, c1, c0) = self._piece(x)
        return ((c3 * t + c2) * t + c1) * t + c0, (3.0 * c3 * t + 2.0 * c2) * t + c1


class _Deeper(AfmEhdError):
    """Internal signal: the run went deeper than the tabulated contact branch (caught here, never raised to users)."""

    def __init__(self, Z):
        self.Z = Z


def _outside_force(adhesion, R, Z) -> float:
    """Static force out of contact: a Maugis-Dugdale tension over the rigid gap below h0 (Derjaguin), else 0."""
    if isinstance(adhesion, MaugisDugdale) and Z < adhesion.range:
        return -adhesion.tension * 2.0 * math.pi * R * (adhesion.range - max(Z, 0.0))
    return 0.0


def _check(scene, adhesion, preset, samples, on_snap_in, film_cutoff):
    from ..scene.bodies import Sphere
    from ..scene.scene import Scene

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    if not isinstance(scene.probe, Sphere):
        raise TypeError(f"simulate_contact needs a Sphere probe (its film drag out of contact is the sphere's), got "
                        f"{type(scene.probe).__name__}")
    wall = scene.wall
    if wall.is_viscoelastic:
        if adhesion is not None:
            raise ValueError(f"adhesion on a viscoelastic wall ({type(wall).__name__}) is not modelled by "
                             "simulate_contact (its crack edge has its own rate dependence); pass adhesion=None "
                             "for the creeping contact, or wall.at_modulus(E) for an elastic wall")
        wall = wall.at_modulus(wall.youngs_modulus)
    if wall.is_rigid:
        raise TypeError(f"simulate_contact needs an elastic wall (ElasticHalfSpace, ElasticLayer, ElasticBilayer), "
                        f"got {type(wall).__name__}")
    if scene.surface_forces and scene.wall.is_viscoelastic:
        raise ValueError(f"simulate_contact takes surface forces ({', '.join(f.name for f in scene.surface_forces)})"
                         f" on elastic walls only, got {type(scene.wall).__name__}; pass wall.at_modulus(E) for an "
                         "elastic wall, or a scene without surface forces for the creeping contact")
    if scene.slip is not None:
        raise ValueError("simulate_contact does not take slip yet; pass a scene with slip=None")
    if adhesion is not None and not isinstance(adhesion, (MaugisDugdale, JKRAdhesion)):
        raise TypeError(f"adhesion must be None, MaugisDugdale or JKRAdhesion, got {type(adhesion).__name__} "
                        f"{_checks.shown(adhesion)}")
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {_checks.shown(preset)}")
    if on_snap_in not in ("jump", "stop"):
        raise ValueError(f"on_snap_in must be 'jump' (go through contact) or 'stop' (end the run there with "
                         f"SnapInError), got {_checks.shown(on_snap_in)}")
    hc = _checks.positive("film_cutoff", film_cutoff, "m")
    if samples is not None:
        samples = _checks.positive_int("samples", samples)
        if samples < 8:
            raise ValueError(f"samples must be >= 8, got {_checks.shown(samples)}")
    return hc, samples


def simulate_contact(scene, *, adhesion=None, preset: str = "default", samples: int | None = None,
                     on_snap_in: str = "jump", film_cutoff: float = 1e-9, modes: int | None = None,
                     formulation: str = "quasi-static", gap_floor: float | None = None) -> ContactRun:
    """Run the scene's motion through contact: approach, contact, dwell, retract and pull-off.

    Parameters
    ----------
    scene : Scene
        A sphere over an elastic wall (half-space, layer, bilayer), with or
        without a cantilever (the motion then drives its base, which may pass
        the wall). Its surface forces act out of contact, on the wall
        deformed by them at rest (elastic walls only); no slip (yet).
    adhesion : MaugisDugdale or JKRAdhesion, optional
        Adhesion law of the contact; None for a non-adhesive contact.
    preset : {"fast", "default", "accurate"}
        ODE tolerance (relative 1e-4, 1e-6, 1e-8) and contact-table size
        (33, 49, 97 contact radii).
    samples : int, optional
        Output samples (>= 8); default 200, or a MeasuredMotion's own times.
    on_snap_in : {"jump", "stop"}
        ``"jump"``: the run goes through the first contact (snap-in);
        ``"stop"``: it ends there with :class:`SnapInError` (``partial`` = the
        run up to the sample before).
    film_cutoff : float
        Smallest film thickness [m] of the drag (> 0; default 1 nm).
    modes : int, optional
        Edge-basis size of the contact solves (see :func:`contact_curve`).
    formulation : {"quasi-static", "dae"}
        ``"dae"``: film, wall, surface forces and a regularised contact in
        one DAE (:func:`afm_ehd.solvers.contact_dae.simulate_contact_dae`;
        adhesion from the scene's surface forces, not ``adhesion``;
        ``film_cutoff`` and ``modes`` do not apply).
    gap_floor : float, optional
        The DAE's gap floor [m] (default 1e-10 m); only with ``formulation="dae"``.

    Returns
    -------
    ContactRun
        Per sample: time, base and apex height, indentation, force (total and
        drag), contact radius and regime (``"hydrodynamic"`` out of contact,
        ``"contact"``, ``"adhesive neck"`` in contact under tension); the
        events (snap-in, pull-off) and statistics.
    """
    if formulation == "dae":
        from .contact_dae import dae_from_simulate_contact

        return dae_from_simulate_contact(scene, adhesion, preset, samples, on_snap_in, gap_floor)
    if formulation != "quasi-static" or gap_floor is not None:
        raise ValueError(f"formulation must be 'quasi-static' or 'dae' (gap_floor only with 'dae'), got "
                         f"{_checks.shown(formulation)} with gap_floor = {_checks.shown(gap_floor)}")
    hc, samples = _check(scene, adhesion, preset, samples, on_snap_in, film_cutoff)
    t0 = _time.perf_counter()
    with serial_blas():  # small dense solves (contact table, static states): BLAS threads only contend
        return _simulate_contact(scene, adhesion, preset, samples, on_snap_in, hc, modes, t0)


def _simulate_contact(scene, adhesion, preset, samples, on_snap_in, hc, modes, t0):
    rtol, n_table = PRESETS[preset]
    m, probe, R, mu = scene.motion, scene.probe, scene.probe.radius, scene.fluid.viscosity
    cant = scene.cantilever
    ts = float(m.start_time)
    if samples is None and m.default_output_times is not None:
        t_out = np.array(m.default_output_times, dtype=float)
    else:
        t_out = np.linspace(ts, ts + m.duration, (samples or DEFAULT_SAMPLES) + 1)
    offset = cant.offset if cant is not None else 0.0
    z_rest = np.asarray(m.apex_height(t_out), dtype=float) + offset
    depth = max(-float(z_rest.min()), 0.0)
    if scene.wall.is_viscoelastic:
        from .contact_creep import CreepRunner, relaxation_of

        rel = relaxation_of(scene.wall, m)
        e_table = rel.instantaneous_modulus if rel.instantaneous_modulus > 0 else scene.wall.youngs_modulus
        table = _Table(probe, scene.wall.at_modulus(e_table), None, depth, mu, hc, n_table, modes)
        run = CreepRunner(table, e_table, rel, R, mu, hc, m, cant, offset, rtol,
                          rtol * 1e-2 * max(float(m.max_gap - m.min_gap), 1e-12),
                          half_space=scene.wall.thickness is None)
    else:
        table = _Table(probe, scene.wall, adhesion, depth, mu, hc, n_table, modes)
        outside = None
        if scene.surface_forces:
            from .contact_outside import OutsideForces

            # the apex rises above its rest height only by what a repulsion lifts it: twice the rest height covers it
            outside = OutsideForces(probe, scene.fluid, scene.wall, scene.surface_forces, 2.0 * float(z_rest.max()))
        run = _Runner(table, adhesion, R, mu, hc, m, cant, offset, rtol, outside)
    try:
        out = run.go(t_out, on_snap_in)
    except _Deeper as exc:
        L = scene.wall.total_thickness
        why = (f" (the table stops at 0.95 of the layer thickness {L:.6g} m: linear elasticity needs "
               "indentations small against it)") if L is not None else ""
        raise ValueError(f"the apex reached {exc.Z:.6g} m, deeper than the contact table ({-table.z_min:.6g} m "
                         f"indentation){why}; drive the base less deep") from None
    except _Stop as stop:
        raise SnapInError(f"{run.events[-1].kind} at t = {stop.t:.6g} s (apex height {stop.Z:.4g} m): the run stops "
                          "there (on_snap_in='stop'; pass 'jump' to go through contact)", gap=0.0, time=float(stop.t),
                          partial=_result(run, stop.rows, t0, table)) from None
    return _result(run, out, t0, table)


def _result(run, rows, t0, table) -> ContactRun:
    """The run's rows, events and statistics (``run``: a :class:`_Runner` or a ``CreepRunner``)."""
    cols = list(zip(*rows))
    base = None if run.cant is None else np.array(cols[1], dtype=float)
    stats = {"rhs_evaluations": run.rhs_calls, "contact_solves": table.solves,
             "table_radii": int(table.radii.size), "modes_error": table.modes_error,
             "wall_time": _time.perf_counter() - t0}
    stats.update(run.extra_stats())
    return ContactRun(np.array(cols[0]), base, np.array(cols[2]), np.array(cols[3]), np.array(cols[4]),
                      np.array(cols[5]), tuple(cols[6]), tuple(run.events), stats)


class _Runner:
    def __init__(self, table, adhesion, R, mu, hc, motion, cant, offset, rtol, outside=None):
        self.tb, self.adh, self.R, self.mu, self.hc = table, adhesion, R, mu, hc
        self.outside = outside
        self.m, self.cant, self.offset, self.rtol = motion, cant, offset, rtol
        self.events = []
        span = float(motion.max_gap - motion.min_gap)
        self.atol = rtol * 1e-2 * max(span, 1e-12)
        self.rhs_calls = 0
        self.steps = 0
        # out of contact the wall is undeformed: contact starts where the apex reaches it (or, without adhesion,
        # the table's first indentation, ~1e-6 of the deepest); it ends at the top of the branch, z_max
        self.z_touch = min(0.0, table.z_max)
        if outside is not None:
            # with surface forces the static branch out of contact ends where the wall snaps onto the probe (its
            # fold), or at the undeformed wall
            self.z_touch = max(self.z_touch, outside.touch)

    # -- the static force and drag of a state --------------------------------------------------------------------
    def state(self, Z, contact):
        """(contact radius, static force, drag coefficient)."""
        if contact:
            return self.tb.at(Z)
        F = _outside_force(self.adh, self.R, Z)
        if self.outside is not None:
            F += self.outside.force(Z)
        return 0.0, F, _drag_outside(self.mu, self.R, Z, self.hc)

    def z_rest(self, t):
        return float(self.m.apex_height(t)) + self.offset

    def rate(self, t, Z, contact):
        self.rhs_calls += 1
        _, F, C = self.state(Z, contact)
        return (F - self.cant.spring_constant * (Z - self.z_rest(t))) / C

    # -- the run -----------------------------------------------------------------------------------------------------
    def go(self, t_out, on_snap_in):
        rows = []
        if self.cant is None:
            return self._prescribed(t_out, on_snap_in, rows)
        return self._spring(t_out, on_snap_in, rows)

    def _row(self, t, Z, contact, zdot=None):
        a, F, C = self.state(Z, contact)
        if self.cant is not None:
            zr = self.z_rest(t)
            total = self.cant.spring_constant * (Z - zr)
            drag = total - F
            base = zr - self.offset
        else:
            zdot = float(self.m.apex_velocity(t)) if zdot is None else zdot
            drag = -C * zdot
            total = F + drag
            base = None
        regime = "hydrodynamic" if not contact else ("adhesive neck" if F < 0 else "contact")
        return (t, base, Z, total, drag, a, regime)

    def _prescribed(self, t_out, on_snap_in, rows):
        contact = False
        for t in t_out:
            Z = float(self.m.apex_height(t))
            zdot = float(self.m.apex_velocity(t))
            if not contact and Z <= self.z_touch:
                contact = True
                self._event(t, "snap-in" if self.tb.adhesive else "contact", Z, on_snap_in, rows)
            elif contact and Z > self.tb.z_max:
                contact = False
                self.events.append(ContactEvent(float(t), "pull-off" if self.tb.adhesive else "separation", Z,
                                                self.tb.force(self.tb.a_end)))
            rows.append(self._row(t, Z, contact, zdot))
        return rows

    def _event(self, t, kind, Z, on_snap_in, rows):
        _, F, _ = self.state(Z, True)
        self.events.append(ContactEvent(float(t), kind, float(Z), F))
        if on_snap_in == "stop":
            raise _Stop(t, Z, rows)

    def _spring(self, t_out, on_snap_in, rows):
        t, Z, contact = float(t_out[0]), self.z_rest(float(t_out[0])), False
        if Z <= self.z_touch:
            raise ValueError(f"the cantilever starts with the sphere on the wall (rest height {Z:.6g} m); start the "
                             "motion with the sphere off the wall")
        rows.append(self._row(t, Z, contact))
        i = 1
        t_end = float(t_out[-1])
        while t < t_end:
            if contact:
                ev = lambda t_, y, c=True: y[0] - self.tb.z_max * (1.0 - 1e-12 * np.sign(self.tb.z_max))  # noqa: E731
                ev.direction = 1.0
            else:
                ev = lambda t_, y, c=False: y[0] - self.z_touch  # noqa: E731
                ev.direction = -1.0
            ev.terminal = True
            t_eval = t_out[i:]
            sol = integrate.solve_ivp(lambda t_, y, c=contact: [self.rate(t_, y[0], c)], (t, t_end), [Z],
                                      method="LSODA", t_eval=t_eval, events=ev, rtol=self.rtol,
                                      atol=self.atol)
            sol.t = np.atleast_1d(np.asarray(sol.t, dtype=float))
            if sol.t.size == 0:
                sol.y = np.zeros((1, 0))
            self.steps += int(sol.t.size)
            for tk, zk in zip(sol.t, sol.y[0]):
                rows.append(self._row(float(tk), float(zk), contact))
                i += 1
            if sol.status == 1 and sol.t_events[0].size:
                t = float(sol.t_events[0][0])
                Z = float(sol.y_events[0][0][0])
                if contact:
                    self.events.append(ContactEvent(t, "pull-off" if self.tb.adhesive else "separation", Z,
                                                    self.tb.force(self.tb.a_end)))
                    contact = False
                    Z = max(Z, self.z_touch * (1.0 + 1e-9) + 1e-15)
                else:
                    contact = True
                    Z = min(Z, self.tb.z_max)
                    self._event(t, "snap-in" if self.tb.adhesive else "contact", Z, on_snap_in, rows)
                continue
            if sol.status != 0:
                from .errors import ConvergenceError

                raise ConvergenceError(f"the contact run's integrator failed at t = {sol.t[-1] if sol.t.size else t:.6g}"
                                       f" s: {sol.message}")
            break
        return rows

    def extra_stats(self) -> dict:
        if self.outside is None:
            return {}
        return {"outside_solves": self.outside.solves, "outside_fold": self.outside.fold}


class _Stop(AfmEhdError):
    """Internal signal: the run reached an event it stops at (caught here, never raised to users)."""

    def __init__(self, t, Z, rows):
        self.t, self.Z, self.rows = t, Z, rows
