"""Time-domain elastohydrodynamics: approach, recession, oscillation and measured motions.

Unknowns at each instant are the free nodal hydrodynamic pressures ``p``
(the outer node carries the rigid outer solution ``-3 mu R Z' / h^2``), the
nodal wall deflection ``w`` and, with a cantilever, the apex height ``Z``.
With ``h = Z(t) + r^2 / 2R + w`` they satisfy

    R1 = M (Z' 1 + w') + A(h) p_hd = 0          (Reynolds, Galerkin rows)
    R2 = w - K (p_hd + p_sf(h)) = 0              (wall, exact operator K)
    R3 = k (Z - Z_base - offset) - F = 0         (massless cantilever, if any)

an index-1 differential-algebraic system whose state is stacked from blocks
(:mod:`.state`), integrated by variable-step BDF2 (:mod:`.bdf2`; BDF1 for the
first step) with a full Newton iteration and the analytic Jacobian (checked
against finite differences in the tests). The local error is estimated as
the difference between the corrector and a quadratic predictor, on the
deflection, the force and the apex height, and the step is adapted to keep
it below ``rtol`` per unit time scale (error per unit step), so that the
global error is proportional to ``rtol``.

This module is the run loop: initial state, regimes, events, progress and
the output handed to a sink (:class:`~afm_ehd.results.ResultSink`) as it goes. Only what the scene calls for is computed:

* rigid wall, no cantilever: no deflection; the pressure is quasi-static and
  is computed directly at each output time (no time integration at all);
* one-way coupling (prescribed apex only): while the coupling numbers
  ``max|w| / min h`` and ``max|w'| / |Z'|_max`` (the paper's Gamma and rate
  criteria) stay below the one-way limit (``Controls.one_way_limit``: 0.1 of
  the tolerance, at most ``rtol``) -- one-way coupling drops terms of
  relative size about these numbers -- the pressure is the rigid-gap
  pressure and the deflection follows from it, without time integration;
  the run switches to two-way coupling, from the current (consistent) state,
  as soon as either number exceeds the limit, and back when both stay below
  half of it over a whole window. The run starts one-way if the estimate of
  :meth:`Scene.describe`, evaluated on the run's own grid, is below the limit;
* a cantilever makes the apex an unknown: the run is always integrated
  (two-way on a soft wall, regime ``"rigid"`` on a rigid one);
* no surface forces: none are evaluated.

A run that leaves the model ends with :class:`GapClosedError` (the gap closes)
or :class:`SnapInError` (attraction runs away: the integrator cannot follow
the state even with steps of 1e-10 of the time scale; or, with a cantilever,
the static force gradient exceeds the spring constant), each carrying the
time, the gap and the partial :class:`~afm_ehd.results.Result`.
"""
from __future__ import annotations

import collections
import dataclasses
import math
import time as _time
import warnings

import numpy as np

from ..physics._checks import shown as _shown
from ..results.sink import ResultSink
from ..physics import _checks
from ..scene.scene import ModelValidityWarning, Scene
from ..scene.validity import AccuracyWarning
from ..scene.walls import RigidWall
from ._setup import WallOperatorCache, discretise, reject_unbounded_laws, serial_blas
from .accuracy import PRESETS, controls, limited
from .bdf2 import BDF2
from .errors import ConvergenceError, GapClosedError, SnapInError
from .initial import INITIAL_STATES, initial_state, instability
from .problem import Problem
from .recorder import Recorder
from .state import System
from .static import static_equilibrium, surface_pressure

__all__ = ["simulate", "PRESETS", "INITIAL_STATES"]

#: Deflection over the smaller of thickness and contact radius above which the
#: small-strain assumption is reported as doubtful.
STRAIN_WARNING = 0.1
#: Most output samples one run may store (10 million samples of 5 series: 400 MB).
MAX_SAMPLES = 1e7
#: Output samples per run (per cycle for an oscillation) when ``samples`` is not given.
DEFAULT_SAMPLES = 200


def _output_times(motion, samples):
    t0 = float(motion.start_time)
    if samples is None:
        if motion.default_output_times is not None:
            return np.array(motion.default_output_times, dtype=float)
        samples = DEFAULT_SAMPLES
    n = int(math.ceil(samples * motion.cycle_count))
    if t0 == 0.0:
        return np.linspace(0.0, motion.duration, max(n, 2) + 1)
    return np.linspace(t0, t0 + motion.duration, max(n, 2) + 1)


def simulate(scene: Scene, *, preset: str = "default", tolerance: float | None = None,
             rtol: float | None = None, resolution=None, domain: float | None = None,
             samples: int | None = None, profile_times=(), coupling: str = "auto", initial: str | None = None,
             progress: bool = False, sink=None, max_steps: int = 200_000, operators=None):
    """Solve the scene's motion in time, streaming the output to ``sink`` as it goes.

    The solver behind :func:`afm_ehd.simulate`: the same parameters, results,
    exceptions and warnings (documented there), except that the output is not
    a file name (``output``, ``overwrite``) but a ``sink``. The solvers write
    no files: :func:`afm_ehd.simulate` builds the sink that writes ``output``
    (:class:`afm_ehd.io.hdf5.ResultFile`).

    Parameters
    ----------
    sink : ResultSink, optional
        Where the output goes as the run goes (a chunk every 200 samples, each
        profile when it is taken), so a crash loses at most the last chunk;
        :class:`afm_ehd.results.ResultSink` lists the calls it receives.
        ``sink.reserve()`` is called once the arguments are checked, before
        any work. None (default): the run is only returned.
    operators : WallOperatorCache, optional
        Wall operators kept across runs (:class:`afm_ehd.solvers.WallOperatorCache`): runs on the same
        grid reuse the operator, rescaled for another modulus, instead of building it.
    """
    return _simulate(scene, preset=preset, tolerance=tolerance, rtol=rtol, resolution=resolution, domain=domain,
                     samples=samples, profile_times=profile_times, coupling=coupling, initial=initial,
                     progress=progress, sink=sink, max_steps=max_steps, operators=operators)


def _simulate(scene, *, preset="default", tolerance=None, rtol=None, resolution=None, domain=None, samples=None,
              profile_times=(), coupling="auto", initial=None, progress=False, sink=None, max_steps=200_000,
              tangent=None, operators=None):
    """:func:`simulate`; with ``tangent`` (a callable ``Problem -> Tangent``, see :mod:`.sensitivity`) it also
    integrates the forward sensitivities and returns ``(Result, Sensitivities)``."""
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    if operators is not None and not isinstance(operators, WallOperatorCache):
        raise TypeError(f"operators must be a WallOperatorCache or None, got {type(operators).__name__}")
    if sink is not None and not isinstance(sink, ResultSink):
        raise TypeError(f"sink must be a ResultSink (reserve, open, append, append_profile, close, abandon) or None, "
                        f"got {type(sink).__name__}")
    if coupling not in ("auto", "two-way", "one-way"):
        raise ValueError(f"coupling must be 'auto', 'two-way' or 'one-way', got {_shown(coupling)}")
    if initial is None:
        initial = "rest" if scene.motion.period is not None else "steady"
    if initial not in INITIAL_STATES:
        raise ValueError(f"initial must be one of {list(INITIAL_STATES)} or None, got {_shown(initial)}")
    cfg = controls(preset, tolerance, rtol=rtol, resolution=resolution, domain=domain)
    cfg = limited(cfg, scene.wall, math.sqrt(2.0 * scene.probe.radius * scene.rest_min_gap))
    if scene.wall.is_viscoelastic:
        _check_viscoelastic(scene, coupling)
    if coupling == "one-way" and not isinstance(scene.wall, RigidWall):
        # forced one-way coupling drops terms of the size of the coupling number: no promise
        cfg = dataclasses.replace(cfg, tolerance=math.nan)
    m = scene.motion
    if samples is not None:
        samples = _checks.positive_int("samples", samples)
        if samples < 8:
            raise ValueError(f"samples must be >= 8 per cycle/run, got {_shown(samples)}")
    if samples is None and m.default_output_times is not None:
        total = m.default_output_times.size
    else:
        total = (samples or DEFAULT_SAMPLES) * m.cycle_count
    if total > MAX_SAMPLES:
        raise ValueError(f"samples = {_shown(samples)} gives {total:.3g} output samples, more than {MAX_SAMPLES:g}; "
                         "ask for fewer samples (per cycle) or fewer cycles")
    if not isinstance(progress, (bool, np.bool_)):
        raise TypeError(f"progress must be True or False, got {_shown(progress)}")
    max_steps = _checks.positive_int("max_steps", max_steps)
    reject_unbounded_laws(scene.surface_forces)
    if np.ndim(profile_times) == 0:
        profile_times = [profile_times]
    t_start = float(m.start_time)
    if t_start >= 0:
        ptimes = [_checks.non_negative(f"profile_times[{i}]", t, "s") for i, t in enumerate(profile_times)]
    else:
        ptimes = [_checks.real_number(f"profile_times[{i}]", t) for i, t in enumerate(profile_times)]
    for i, t in enumerate(ptimes):
        if t > t_start + m.duration * (1 + 1e-12) or t < t_start - 1e-12 * m.duration:
            raise ValueError(f"profile_times[{i}] = {_shown(t)} s is outside the motion ({_shown(t_start)} s to "
                             f"{_shown(t_start + m.duration)} s)")
    if sink is not None:
        sink.reserve()  # fail before any work is done
    with serial_blas():
        return _run(scene, cfg, samples, ptimes, coupling, initial, progress, sink, max_steps, tangent, operators)


def _check_viscoelastic(scene, coupling):
    """What simulate cannot do with a viscoelastic wall, said before any work is done."""
    if coupling == "one-way":
        raise ValueError("coupling='one-way' is not available for a viscoelastic wall: its deflection depends on the "
                         "load history, which one-way coupling does not carry; use 'auto' or 'two-way'")
    if scene.surface_forces and not scene.wall.modulus.rubbery_modulus > 0:
        raise ValueError(f"the wall's modulus ({scene.wall.modulus.describe()}) has no relaxed (rubbery) modulus, so "
                         "it creeps without bound under the static surface forces and has no state at rest to start "
                         "from; drop the surface forces or use a modulus with E_inf > 0 (e.g. Zener or Prony)")


def _warn_relaxation_fit(pb, cfg):
    """A fitted Prony form (power law) whose error exceeds the tolerance asked for: say so."""
    rel = pb.relaxation
    if rel is not None and rel.band is not None and not rel.max_relative_error <= cfg.tolerance:
        warnings.warn(f"the wall's power-law modulus is represented in the time domain by a Prony series fitted over "
                      f"{rel.band[0]:.3g} .. {rel.band[1]:.3g} Hz with a largest relative error of E* of "
                      f"{rel.max_relative_error:.3g}, above the tolerance {cfg.tolerance:.3g}", AccuracyWarning,
                      stacklevel=4)


#: A steady start on a viscoelastic wall is doubtful beyond this longest relaxation time over the motion's time scale.
STEADY_MEMORY_LIMIT = 0.1


def _warn_long_memory(pb, initial):
    """The quasi-steady start takes the state's rates as lasting forever; a relaxation time long against
    the motion's time scale remembers a past with other rates (the start is then far from any experiment)."""
    rel = pb.relaxation
    if rel is None or initial != "steady" or not rel.relaxation_times:
        return
    tau = max(rel.relaxation_times)
    if tau > STEADY_MEMORY_LIMIT * pb.motion.time_scale:
        warnings.warn(f"initial='steady' on a viscoelastic wall whose longest relaxation time {tau:.3g} s exceeds "
                      f"{STEADY_MEMORY_LIMIT:g} of the motion's time scale {pb.motion.time_scale:.3g} s: the "
                      "quasi-steady start assumes the present rates have lasted longer than the wall remembers, "
                      "which misstates its relaxation state; pass initial='rest' (wall relaxed, motion starting "
                      "impulsively) or start the motion earlier", AccuracyWarning, stacklevel=4)


def _stats(cls_counts, t0, regime, tolerance, message):
    from ..results import SolverStats

    return SolverStats(steps=cls_counts["steps"], rejected_steps=cls_counts["rejected"],
                       newton_iterations=cls_counts["newton"], jacobian_evaluations=cls_counts["jac"],
                       wall_time=_time.perf_counter() - t0, regime=regime, tolerance=tolerance, message=message)


def _static_precheck(scene, cfg, operators=None):
    """Snap-in at the start, judged before the run's grid is built.

    The run's grid reaches out to where a soft wall's characteristic distance
    ends (up to the sphere's radius for a 1 Pa wall), which can take a minute to
    build; the static stability test at the first apex height needs only the
    motion's own range, where the surface forces act. SnapInError (time = start).
    """
    if isinstance(scene.wall, RigidWall) or not scene.surface_forces or scene.cantilever is not None:
        return
    m = scene.motion
    t_first = float(m.start_time)
    Z0 = float(m.apex_height(t_first))
    # surface-force stiffness times the wall's compliance on the contact scale: snap-in needs it near 1,
    # and below 1e-2 the static state is surely stable (the run's own static test confirms it); this
    # keeps the extra grid away from ordinary scenes, where it would double the set-up cost
    stiffness = sum(abs(float(f.dpressure_dgap(Z0))) for f in scene.surface_forces)
    if stiffness * float(scene.wall.compliance(1.0 / math.sqrt(2.0 * scene.probe.radius * Z0))) < 1e-2:
        return
    disc = discretise(scene.probe, scene.fluid, scene.wall, scene.rest_min_gap, scene.rest_max_gap, cfg.resolution,
                      cfg.domain, surface_forces=scene.surface_forces, operators=operators)
    try:
        static_equilibrium(disc.K, disc.base_gap(float(m.apex_height(t_first))), scene.surface_forces)
    except SnapInError as exc:
        exc.time = t_first
        raise


def _run(scene, cfg, samples, ptimes, coupling, initial, progress, sink, max_steps, tangent=None, operators=None):
    t0 = _time.perf_counter()
    _static_precheck(scene, cfg, operators)
    pb = Problem(scene, cfg.resolution, cfg.domain, operators)
    _warn_relaxation_fit(pb, cfg)
    _warn_long_memory(pb, initial)
    if sink is not None:
        sink.open(scene, pb.names, pb.r if ptimes else None)
    try:
        run = _Run(pb, cfg, samples, ptimes, progress, sink, max_steps, t0)
        if tangent is not None:
            run.tangent = tangent(pb)
        if pb.cantilever is not None:
            res = _integrate_cantilever(run, initial)
        elif pb.rigid:
            res = _quasi_static_rigid(run)
        else:
            res = _integrate_prescribed(run, coupling, initial)
        return res if tangent is None else (res, run.tangent.result(res))
    finally:
        if sink is not None:
            sink.abandon()


class _Run:
    """Book-keeping of one run: output times, recorder, counters, progress bar, partial results."""

    def __init__(self, pb, cfg, samples, ptimes, progress, sink, max_steps, t0):
        self.pb, self.cfg, self.sink, self.max_steps, self.t0 = pb, cfg, sink, max_steps, t0
        self.t_out = _output_times(pb.motion, samples)
        self.prof_idx = {int(np.argmin(np.abs(self.t_out - t))) for t in ptimes}
        self.rec = Recorder(pb, [self.t_out[i] for i in self.prof_idx], sink)
        self.counts = {"steps": 0, "rejected": 0, "newton": 0, "jac": 0}
        self.bar = None
        if progress:
            from ._progress import time_progress_bar

            self.bar = time_progress_bar(pb.motion.duration)
        self.regimes_used = set()
        self.worst_strain = 0.0
        self.tangent = None  # the forward sensitivities (see .sensitivity), when asked for

    def partial_result(self, msg):
        self.rec.flush()
        return self.rec.result(_stats(self.counts, self.t0, _overall(self.regimes_used), self.cfg.tolerance, msg))

    def fail(self, exc, msg=None):
        """Attach the partial result to ``exc`` and close the progress bar (the caller re-raises)."""
        exc.partial = self.partial_result(msg or str(exc))
        if self.bar is not None:
            self.bar.close()
        return exc

    def record(self, i, t, p_hd, w, h, regime, Z=None, zdot=None, forces=None):
        pb = self.pb
        if not (np.all(np.isfinite(p_hd)) and np.all(np.isfinite(w))):
            raise ConvergenceError(f"non-finite pressure or deflection at t = {t:.6g} s: the scene's magnitudes "
                                   "exceed double precision", time=float(t), gap=float(np.nanmin(h)),
                                   partial=self.partial_result("non-finite values"))
        self.regimes_used.add(regime)
        try:
            self.rec.add(t, p_hd, w, h, regime, Z, zdot, forces)
            if i in self.prof_idx:
                self.rec.add_profile(t, p_hd, w, h)
        except OSError as exc:  # the sink's file failed (full disk, taken away): hand back what was computed
            self.rec.sink = None
            exc.partial = self.partial_result(f"output file failed: {exc}")
            raise
        if not pb.rigid:
            self.worst_strain = max(self.worst_strain, _strain(pb, w, h))
        if self.bar is not None:
            self.bar.update(float(t - pb.t_start) - self.bar.n)

    def check_gap(self, h, t):
        _check_gap(h, t, self.partial_result)

    def finish(self, regime=None):
        pb = self.pb
        if self.bar is not None:
            self.bar.close()
        if self.worst_strain > STRAIN_WARNING:
            L = pb.scene.wall.thickness
            what = "the contact radius" if L is None else f"the layer thickness ({L:.3g} m) and the contact radius"
            warnings.warn(f"peak deflection is {self.worst_strain:.3g} of {'the smaller of ' if L else ''}{what}: "
                          "the small-strain assumption is doubtful", ModelValidityWarning, stacklevel=4)
        stats = _stats(self.counts, self.t0, regime or _overall(self.regimes_used), self.cfg.tolerance, "completed")
        if self.sink is not None:
            try:
                self.rec.flush()
                self.sink.close(stats)
            except OSError as exc:  # the run is complete but its file is not: hand the result back
                exc.partial = self.rec.result(stats)
                raise
        return self.rec.result(stats)


def _quasi_static_rigid(run):
    """Rigid wall, prescribed apex: the pressure is quasi-static, no time integration."""
    pb = run.pb
    for i, t in enumerate(run.t_out):
        h = pb.gap(t, np.zeros(pb.N))
        run.check_gap(h, t)
        p = pb.rigid_pressure(t, h)
        run.counts["steps"] += 1
        if run.counts["steps"] > run.max_steps:
            raise ConvergenceError(f"step limit max_steps = {run.max_steps} reached at t = {t:.6g} s", time=float(t),
                                   gap=float(h.min()), partial=run.partial_result("step limit"))
        run.record(i, t, p, np.zeros(pb.N), h, "rigid")
        if run.tangent is not None:
            if run.tangent.system is None:
                run.tangent.system = System(pb)
            run.tangent.one_way(i, t, p, np.zeros(pb.N), h)
    return run.finish("rigid")


def _integrate_prescribed(run, coupling, initial):
    """Soft wall, prescribed apex: one-way / two-way coupling switched by the coupling numbers.

    Kept in one piece (about 85 lines): the run loop switches between the one-way shortcut and the two-way
    integration sample by sample, and the stepper, its history, the regime and the sensitivities' restart
    travel across both branches; split, that state would pass through every call and back.
    """
    pb, cfg, t_out = run.pb, run.cfg, run.t_out
    m = pb.motion
    system = System(pb)
    t_first = float(t_out[0])
    x, xdot = initial_state(system, t_first, initial, cfg)
    tangent = run.tangent
    if tangent is not None:
        tangent.start(system, t_first, x, xdot)
    parts = system.split(x)
    w, p_free = parts["deflection"], parts["pressure"]
    h = pb.gap(t_first, w)
    # one-way coupling neglects terms of relative size ~ the coupling number, so it
    # is used only where that number is below the tolerance asked for
    one_way_limit = cfg.one_way_limit
    regime = "two-way" if coupling == "two-way" else "one-way"
    if pb.relaxation is not None:
        # a viscoelastic wall's deflection depends on its history: always integrated
        coupling = regime = "two-way"
    if coupling == "auto" and pb.coupling_estimate() >= one_way_limit:
        regime = "two-way"
    stepper = BDF2(system, cfg.rtol, run.counts, run.max_steps, tangent=tangent)
    stepper.reset(t_first, x)
    run.record(0, t_first, pb.full_pressure(t_first, p_free, h), w, h, regime)
    if tangent is not None:
        tangent.record(0)
    # coupling numbers over the last window (one period, or a tenth of a ramp): the
    # run returns to one-way coupling only when the whole window was weak, because an
    # oscillation's instantaneous numbers vanish at every turning point
    window = m.period if m.period is not None else 0.1 * m.duration
    recent = collections.deque()
    w_prev, t_prev = w, t_first
    for i in range(1, t_out.size):
        t_target = t_out[i]
        if regime == "one-way":
            h_rigid = pb.gap(t_target, np.zeros(pb.N))
            run.check_gap(h_rigid, t_target)
            p_hd = pb.rigid_pressure(t_target, h_rigid)
            w = pb.K @ (p_hd + (surface_pressure(pb.forces, h_rigid) if pb.forces else 0.0))
            h = h_rigid + w
            run.check_gap(h, t_target)
            run.counts["steps"] += 1
            number = _coupling_numbers(pb, w, h, (w - w_prev) / (t_target - t_prev))
            if number >= one_way_limit and coupling == "auto":
                regime = "two-way"
                recent = collections.deque()
            # (re)start the integrator from the current one-way state (consistent: R2 holds)
            stepper.reset(t_target, system.join(pressure=p_hd[:-1], deflection=w))
            run.record(i, t_target, p_hd, w, h, regime)
            if tangent is not None:  # (restarts its history as the integrator's)
                tangent.one_way(i, t_target, p_hd, w, h)
            w_prev, t_prev = w, t_target
            continue
        try:
            x = stepper.advance_to(t_target)
        except (GapClosedError, SnapInError, ConvergenceError) as exc:
            raise run.fail(exc)
        parts = system.split(x)
        p_free, w = parts["pressure"], parts["deflection"]
        Z, zdot, base = system.motion_at(t_target)  # (the values pb.gap and pb.full_pressure compute)
        ev = stepper.last
        if ev is not None and ev.x is x and ev.t == t_target:
            # the last step's error estimate evaluated this very state: its gap, pressure and force
            h = ev.h
            run.check_gap(h, t_target)
            p_hd, forces = ev.pressure(pb), ev.force(pb)
        else:
            h, forces = base + w, None
            run.check_gap(h, t_target)
            p_hd = pb.full_pressure(t_target, p_free, h, zdot)
        run.record(i, t_target, p_hd, w, h, regime, Z, zdot, forces)
        if tangent is not None:
            tangent.record(i)
        recent.append((t_target, _coupling_numbers(pb, w, h, (w - w_prev) / (t_target - t_prev))))
        while recent[0][0] < t_target - window:  # times increase: drop from the left (a list filter was O(n^2))
            recent.popleft()
        w_prev, t_prev = w, t_target
        if (coupling == "auto" and t_target - t_first >= window
                and recent[0][0] <= t_target - 0.9 * window
                and max(x_ for _, x_ in recent) < 0.5 * one_way_limit):
            regime = "one-way"
    return run.finish()


def _integrate_cantilever(run, initial):
    """Sphere on a cantilever: the apex height is a block of the integrated state."""
    pb, cfg, t_out = run.pb, run.cfg, run.t_out
    system = System(pb)
    regime = "rigid" if pb.rigid else "two-way"
    t_first = float(t_out[0])
    x, xdot = initial_state(system, t_first, initial, cfg)
    tangent = run.tangent
    if tangent is not None:
        tangent.start(system, t_first, x, xdot)

    def check(i, t, x, xdot):
        ev = system.evaluate(t, x, xdot)
        run.check_gap(ev.h, t)
        w = ev.w if ev.w is not None else np.zeros(pb.N)
        run.record(i, t, ev.pressure(pb), w, ev.h, regime, ev.Z, ev.zdot)
        if tangent is not None:
            tangent.record(i)
        event = instability(system, ev)
        if event is not None:
            raise run.fail(event)

    check(0, t_first, x, xdot)

    def on_collapse(t, x_last, hmin):
        event = instability(system, system.evaluate(t, x_last, np.zeros_like(x_last)))
        if event is not None:
            raise event

    def after_step(t, x, xdot):  # the jump is caught at the step where it starts, not samples later
        event = instability(system, system.evaluate(t, x, xdot))
        if event is not None:
            raise event

    stepper = BDF2(system, cfg.rtol, run.counts, run.max_steps, on_collapse=on_collapse, after_step=after_step,
                   tangent=tangent)
    stepper.reset(t_first, x)
    for i in range(1, t_out.size):
        t_target = t_out[i]
        try:
            x = stepper.advance_to(t_target)
        except (GapClosedError, SnapInError, ConvergenceError) as exc:
            raise run.fail(exc)
        check(i, t_target, x, stepper.xdot)
    return run.finish(regime)


def _overall(regimes) -> str:
    """The strongest coupling used anywhere in the run (per-sample detail is in ``Result.regime``)."""
    for name in ("two-way", "one-way", "rigid"):
        if name in regimes:
            return name
    return "rigid"


def _strain(pb, w, h):
    contact = math.sqrt(2.0 * pb.R * max(float(h.min()), 1e-300))
    L = pb.scene.wall.thickness
    scale = contact if L is None else min(L, contact)
    return float(np.abs(w).max()) / scale


def _coupling_numbers(pb, w, h, rate):
    """max(max|w| / min h, max|w'| / V_max): the paper's Gamma and rate criteria."""
    gap_ratio = float(np.abs(w).max()) / float(h.min())
    rate_ratio = float(np.abs(rate).max()) / pb.motion.max_speed
    return max(gap_ratio, rate_ratio)


def _check_gap(h, t, partial_result):
    hmin = float(h.min())
    if not hmin > 0.0:
        raise GapClosedError(f"the gap closed at t = {t:.6g} s (smallest gap {hmin:.3g} m): contact is outside "
                             "the lubrication model (simulate_contact runs through it)", gap=hmin, time=float(t), partial=partial_result("gap closed"))
