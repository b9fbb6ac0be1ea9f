"""Time-domain elastohydrodynamics: approach, recession and oscillation of the sphere.

Unknowns at each instant are the free nodal hydrodynamic pressures ``p``
(the outer node carries the rigid outer solution ``-3 mu R Z' / h^2``) and the
nodal wall deflection ``w``. With ``h = Z(t) + r^2 / 2R + w`` they satisfy

    R1 = M (Z' 1 + w') + A(h) p_hd = 0          (Reynolds, Galerkin rows)
    R2 = w - K (p_hd + p_sf(h)) = 0              (wall, exact operator K)

an index-1 differential-algebraic system, integrated by variable-step BDF2
(BDF1 for the first step) with a full Newton iteration on ``(p, w)`` and the
analytic Jacobian (checked against finite differences in the tests). The
local error is estimated as the difference between the corrector and a
quadratic predictor, on the deflection and on the force, and the step is
adapted to keep it below ``rtol`` per unit time scale (error per unit step),
so that the global error is proportional to ``rtol``.

Only what the scene calls for is computed:

* rigid wall: no deflection; the pressure is quasi-static and is computed
  directly at each output time (no time integration at all);
* one-way coupling: while the coupling numbers ``max|w| / min h`` and
  ``max|w'| / |Z'|_max`` (the paper's Gamma and rate criteria) stay below the
  one-way limit (``Controls.one_way_limit``: 0.1 of the tolerance, at most
  ``rtol``) -- one-way coupling drops terms of relative size about these
  numbers -- the pressure is the rigid-gap pressure and the deflection
  follows from it, without time integration; the run switches to two-way
  coupling, from the current (consistent) state, as soon as either number
  exceeds the limit, and back when both stay below half of it over a whole
  window. The run starts one-way if the estimate of :meth:`Scene.describe`,
  evaluated on the run's own grid, is below the limit;
* no surface forces: none are evaluated.

A run that leaves the model ends with :class:`GapClosedError` (the gap closes)
or :class:`SnapInError` (attraction runs away: the integrator cannot follow
the state even with steps of 1e-10 of the time scale), each carrying the
time, the gap and the partial :class:`~afm_ehd.results.Result`.
"""
from __future__ import annotations

import dataclasses
import math
import time as _time
import warnings

import numpy as np
from scipy import linalg

from ..physics import _checks
from ..scene.scene import ModelValidityWarning, Scene
from ..scene.walls import RigidWall
from ._setup import discretise, reject_unbounded_laws, serial_blas
from .accuracy import PRESETS, controls, limited
from .linear_response import weak_coupling_distance
from .errors import ConvergenceError, GapClosedError, SnapInError
from .static import static_equilibrium, surface_pressure, surface_pressure_derivative

__all__ = ["simulate", "PRESETS"]

#: Deflection over the smaller of thickness and contact radius above which the
#: small-strain assumption is reported as doubtful.
STRAIN_WARNING = 0.1
_MAX_NEWTON = 8
#: Most output samples one run may store (10 million samples of 5 series: 400 MB).
MAX_SAMPLES = 1e7
#: Local error budget (per unit time scale) as a fraction of rtol.
LOCAL_ERROR_FRACTION = 0.5
_MIN_STEP_FRACTION = 1e-10
#: Step (over the time scale) below which the error budget stops shrinking with the step.
_MIN_BUDGET_STEP = 1e-3
#: Smallest Newton stopping increment (relative to the pressure and gap scales).
NEWTON_FLOOR = 1e-10


class _Problem:
    """Discretised scene: everything that does not change during the run."""

    def __init__(self, scene: Scene, resolution, domain: float = 1.0):
        m = scene.motion
        self.scene = scene
        self.motion = m
        self.R = scene.probe.radius
        self.mu = scene.fluid.viscosity
        self.forces = tuple(scene.surface_forces)
        self.rigid = isinstance(scene.wall, RigidWall)
        # a soft wall spreads the pressure out to where the local gap reaches the
        # characteristic distance D_c of the motion's frequency (capped at the
        # radius, where lubrication has long ended): the grid must reach that far
        # (a cap at 0.1 R left a 1 kPa wall 2x outside its tolerance)
        freq = m.frequency if m.name == "oscillation" else 1.0 / (2.0 * math.pi * m.time_scale)
        d_c = min(weak_coupling_distance(scene.probe, scene.fluid, scene.wall, freq), self.R)
        self.disc = discretise(scene.probe, scene.fluid, scene.wall, m.min_gap, max(m.max_gap, d_c), resolution,
                               domain)
        g = self.disc.grid
        self.N = g.size
        self.r = g.nodes
        self.K = self.disc.K
        self.M = self.disc.reynolds.mass
        self.W = self.disc.area_weights
        self.m1 = self.M @ np.ones(self.N)
        self.h_min_scale = m.min_gap
        self.p_scale = scene.viscous_pressure_scale() + sum(abs(float(f.pressure(m.min_gap))) for f in self.forces)
        self.f_scale = 6.0 * math.pi * self.mu * self.R**2 * m.max_speed / m.min_gap + sum(
            abs(_derjaguin(f, m.min_gap, self.R)) for f in self.forces)
        self.names = ["hydrodynamic"] + [f.name for f in self.forces]

    # -- pieces of the residual ------------------------------------------------
    def gap(self, t, w):
        return self.motion.apex_height(t) + self.r**2 / (2.0 * self.R) + w

    def outer_pressure(self, zdot, h_b):
        return -3.0 * self.mu * self.R * zdot / h_b**2

    def full_pressure(self, t, p_free, h):
        zdot = float(self.motion.apex_velocity(t))
        return np.append(p_free, self.outer_pressure(zdot, h[-1]))

    def forces_at(self, t, p_hd, h):
        """Total force and components [N] (grid part plus closed-form far field)."""
        zdot = float(self.motion.apex_velocity(t))
        comps = {"hydrodynamic": float(self.W @ p_hd) - 6.0 * math.pi * self.mu * self.R**2 * zdot / h[-1]}
        for f in self.forces:
            comps[f.name] = float(self.W @ f.pressure(h)) + _derjaguin(f, h[-1], self.R)
        return sum(comps.values()), comps

    def axis_pressures(self, p_hd, h):
        out = {"hydrodynamic": float(p_hd[0])}
        for f in self.forces:
            out[f.name] = float(f.pressure(h[:1])[0])
        return out

    # -- quasi-static solves (rigid and one-way) --------------------------------------
    def rigid_pressure(self, t, h):
        """Reynolds pressure for a gap that moves only with Z (dw/dt = 0)."""
        return self.quasi_static_pressure(float(self.motion.apex_velocity(t)), h)

    def coupling_estimate(self) -> float:
        """The coupling numbers of :meth:`Scene.describe`, on this problem's own grid and operator.

        One-way axis deflection under the rigid pressures at the minimum gap and
        peak speed (each component separately), over the minimum gap and over h0.
        """
        m = self.motion
        h = m.min_gap + self.r**2 / (2.0 * self.R)
        w = [abs(float((self.K @ self.quasi_static_pressure(-m.max_speed, h))[0]))]
        w += [abs(float((self.K @ f.pressure(h))[0])) for f in self.forces]
        return max(w) / min(m.min_gap, m.half_range)

    def quasi_static_pressure(self, zdot, h):
        """Reynolds pressure [Pa] for apex velocity ``zdot`` [m/s] and a wall at rest."""
        A = self.disc.reynolds.stiffness(h)
        p_b = self.outer_pressure(zdot, h[-1])
        rhs = -zdot * self.m1[:-1] - A[:-1, -1] * p_b
        p = np.empty(self.N)
        p[:-1] = _solve_scaled(A[:-1, :-1], rhs)
        p[-1] = p_b
        return p


def _derjaguin(force, gap, radius):
    try:
        return float(force.derjaguin_force(gap, radius))
    except ValueError:
        return 0.0


def _solve_scaled(mat, rhs):
    d = 1.0 / np.sqrt(np.abs(np.diag(mat)))
    return d * linalg.solve(mat * d[:, None] * d[None, :], rhs * d, check_finite=False)


class _Recorder:
    def __init__(self, problem: _Problem, profile_times, writer=None, chunk: int = 200):
        self.pb = problem
        self.rows = []
        self.profile_times = sorted(profile_times)
        self.profiles = {"time": [], "pressure": [], "deflection": [], "gap": []}
        self.writer = writer
        self.chunk = chunk
        self._flushed = 0

    def add(self, t, p_hd, w, h, regime):
        F, comps = self.pb.forces_at(t, p_hd, h)
        axis = self.pb.axis_pressures(p_hd, h)
        self.rows.append((t, float(self.pb.motion.apex_height(t)), float(h[0]), float(w[0]), F, comps, axis, regime))
        if self.writer is not None and len(self.rows) - self._flushed >= self.chunk:
            self.flush()

    def add_profile(self, t, p_hd, w, h):
        p_tot = p_hd + (surface_pressure(self.pb.forces, h) if self.pb.forces else 0.0)
        self.profiles["time"].append(t)
        self.profiles["pressure"].append(p_tot.copy())
        self.profiles["deflection"].append(w.copy())
        self.profiles["gap"].append(h.copy())
        if self.writer is not None:
            self.writer.append_profile(np.array([t]), p_tot[None, :], w[None, :], h[None, :])

    def flush(self):
        if self.writer is None or self._flushed == len(self.rows):
            return
        new = self.rows[self._flushed:]
        arrays = self._arrays(new)
        self.writer.append(arrays["time"], arrays["apex_height"], arrays["gap"], arrays["deflection"],
                           arrays["force"], arrays["force_components"], arrays["pressure_components"],
                           arrays["regime"])
        self._flushed = len(self.rows)

    def _arrays(self, rows):
        names = self.pb.names
        return {
            "time": np.array([r[0] for r in rows], dtype=float),
            "apex_height": np.array([r[1] for r in rows], dtype=float),
            "gap": np.array([r[2] for r in rows], dtype=float),
            "deflection": np.array([r[3] for r in rows], dtype=float),
            "force": np.array([r[4] for r in rows], dtype=float),
            "force_components": {n: np.array([r[5][n] for r in rows], dtype=float) for n in names},
            "pressure_components": {n: np.array([r[6][n] for r in rows], dtype=float) for n in names},
            "regime": np.array([r[7] for r in rows], dtype=object).astype(str),
        }

    def result(self, stats):
        from ..results import Result

        a = self._arrays(self.rows)
        profiles = None
        if self.profiles["time"]:
            profiles = {"time": np.array(self.profiles["time"]), "r": self.pb.r.copy(),
                        "pressure": np.array(self.profiles["pressure"]),
                        "deflection": np.array(self.profiles["deflection"]), "gap": np.array(self.profiles["gap"])}
        return Result(scene=self.pb.scene, time=a["time"], apex_height=a["apex_height"], gap=a["gap"],
                      deflection=a["deflection"], force=a["force"], force_components=a["force_components"],
                      pressure_components=a["pressure_components"], regime=a["regime"], profiles=profiles,
                      stats=stats)


def _output_times(motion, samples):
    n = int(math.ceil(samples * (motion.cycles if motion.name == "oscillation" else 1.0)))
    return np.linspace(0.0, motion.duration, max(n, 2) + 1)


def simulate(scene: Scene, *, preset: str = "default", tolerance: float | None = None,
             rtol: float | None = None, resolution=None, domain: float | None = None,
             samples: int = 200, profile_times=(), coupling: str = "auto", progress: bool = False,
             output=None, overwrite: bool = False, max_steps: int = 200_000):
    """Solve the scene's motion in time.

    Parameters
    ----------
    scene : Scene
        What to simulate.
    preset : {"fast", "default", "accurate"}
        Named tolerance: 1e-2, 1e-3, 1e-5.
    tolerance : float, optional
        Relative error asked for on force and axis deflection (largest error
        over the run, over the largest value), in [1e-6, 0.1]; overrides
        ``preset``. The time step, grid and domain are chosen from it (see
        :func:`afm_ehd.solvers.accuracy.controls`); the measured errors and
        costs are in docs/convergence.md.
    rtol : float, optional
        Expert override: time-step tolerance (local error per unit time
        scale, relative to the largest force and deflection so far).
    resolution : str or mapping, optional
        Expert override: radial grid preset (``"fast"``, ``"default"``,
        ``"accurate"``, ``"reference"``) or grid options.
    domain : float, optional
        Expert override: outer grid radius as a multiple of the default.
    samples : int
        Output samples per cycle (oscillation) or per run (approach,
        recession); the integrator lands on every output time.
    profile_times : sequence of float
        Times [s] at which radial profiles of pressure, deflection and gap
        are stored (snapped to the nearest output time).
    coupling : {"auto", "two-way", "one-way"}
        ``"auto"`` switches between one-way and two-way coupling by the
        coupling numbers (see module docstring); the others force a regime
        (a rigid wall is always "rigid").
    progress : bool
        Show a progress bar (tqdm) over simulated time.
    output : str or path, optional
        HDF5 file written as the run goes (every 200 samples), so a crash
        loses at most the last chunk; read it with :func:`afm_ehd.read_result`.
    overwrite : bool
        Allow replacing an existing ``output`` file.
    max_steps : int
        Step limit; reaching it raises :class:`ConvergenceError`.

    Returns
    -------
    Result
        Time series on the axis, forces by component, profiles and solver
        statistics (steps, rejected steps, Newton iterations, Jacobians,
        wall time, regime).

    Raises
    ------
    GapClosedError
        The gap closes (contact): outside lubrication theory.
    SnapInError
        Attractive surface forces run away (no equilibrium can be followed).
    ConvergenceError
        ``max_steps`` reached.

    Warns
    -----
    ModelValidityWarning
        Deflection large against the layer thickness or contact radius
        (small strain doubtful), with the offending figure.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    if coupling not in ("auto", "two-way", "one-way"):
        raise ValueError(f"coupling must be 'auto', 'two-way' or 'one-way', got {coupling!r}")
    cfg = controls(preset, tolerance, rtol=rtol, resolution=resolution, domain=domain)
    cfg = limited(cfg, scene.wall, math.sqrt(2.0 * scene.probe.radius * scene.motion.min_gap))
    if coupling == "one-way" and not isinstance(scene.wall, RigidWall):
        # forced one-way coupling drops terms of the size of the coupling number: no promise
        cfg = dataclasses.replace(cfg, tolerance=math.nan)
    samples = _checks.positive_int("samples", samples)
    if samples < 8:
        raise ValueError(f"samples must be >= 8 per cycle/run, got {samples!r}")
    total = samples * (scene.motion.cycles if scene.motion.name == "oscillation" else 1.0)
    if total > MAX_SAMPLES:
        raise ValueError(f"samples = {samples!r} gives {total:.3g} output samples, more than {MAX_SAMPLES:g}; "
                         "ask for fewer samples (per cycle) or fewer cycles")
    for name, flag in (("progress", progress), ("overwrite", overwrite)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {flag!r}")
    max_steps = _checks.positive_int("max_steps", max_steps)
    reject_unbounded_laws(scene.surface_forces)
    if np.ndim(profile_times) == 0:
        profile_times = [profile_times]
    ptimes = [_checks.non_negative(f"profile_times[{i}]", t, "s") for i, t in enumerate(profile_times)]
    for i, t in enumerate(ptimes):
        if t > scene.motion.duration * (1 + 1e-12):
            raise ValueError(f"profile_times[{i}] = {t!r} s is after the end of the motion ({scene.motion.duration!r} s)")
    if output is not None:
        from ..io.hdf5 import _check_new_path

        _check_new_path(output, overwrite)  # fail before any work is done
    with serial_blas():
        return _run(scene, cfg, samples, ptimes, coupling, progress, (output, overwrite), max_steps)


def _stats(cls_counts, t0, regime, tolerance, message):
    from ..results import SolverStats

    return SolverStats(steps=cls_counts["steps"], rejected_steps=cls_counts["rejected"],
                       newton_iterations=cls_counts["newton"], jacobian_evaluations=cls_counts["jac"],
                       wall_time=_time.perf_counter() - t0, regime=regime, tolerance=tolerance, message=message)


def _run(scene, cfg, samples, ptimes, coupling, progress, output, max_steps):
    t0 = _time.perf_counter()
    pb = _Problem(scene, cfg.resolution, cfg.domain)
    writer = None
    if output[0] is not None:
        from ..io.hdf5 import ResultWriter

        writer = ResultWriter(output[0], scene, pb.names, overwrite=output[1],
                              profile_radii=pb.r if ptimes else None)
    try:
        return _integrate(pb, scene, cfg, samples, ptimes, coupling, progress, writer, max_steps, t0)
    finally:
        if writer is not None and not writer.closed:
            writer.abandon()


def _integrate(pb, scene, cfg, samples, ptimes, coupling, progress, writer, max_steps, t0):
    rtol = cfg.rtol
    m = scene.motion
    t_out = _output_times(m, samples)
    prof_idx = {int(np.argmin(np.abs(t_out - t))) for t in ptimes}
    rec = _Recorder(pb, [t_out[i] for i in prof_idx], writer)
    counts = {"steps": 0, "rejected": 0, "newton": 0, "jac": 0}
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=float(m.duration), unit="s", desc="simulate", leave=False)
    regimes_used = set()
    worst_strain = 0.0

    def partial_result(msg):
        rec.flush()
        return rec.result(_stats(counts, t0, _overall(regimes_used), cfg.tolerance, msg))

    def record(i, t, p_hd, w, h, regime):
        nonlocal worst_strain
        if not (np.all(np.isfinite(p_hd)) and np.all(np.isfinite(w))):
            raise ConvergenceError(f"non-finite pressure or deflection at t = {t:.6g} s: the scene's magnitudes "
                                   "exceed double precision", time=float(t), gap=float(np.nanmin(h)),
                                   partial=partial_result("non-finite values"))
        regimes_used.add(regime)
        try:
            rec.add(t, p_hd, w, h, regime)
            if i in prof_idx:
                rec.add_profile(t, p_hd, w, h)
        except OSError as exc:  # the output file failed (full disk, taken away): hand back what was computed
            rec.writer = None
            exc.partial = partial_result(f"output file failed: {exc}")
            raise
        if not pb.rigid:
            worst_strain = max(worst_strain, _strain(pb, w, h))
        if bar is not None:
            bar.update(float(t) - bar.n)

    # initial state: sphere at rest, wall deformed by the surface forces alone
    base0 = pb.gap(0.0, np.zeros(pb.N))
    try:
        eq = static_equilibrium(pb.K, base0, pb.forces)
    except SnapInError as exc:
        exc.time = 0.0
        raise
    w = eq.deflection
    h = eq.gap
    p_free = np.zeros(pb.N - 1)
    if m.name != "oscillation" and not pb.rigid:
        # a ramp starts at full speed: begin from the quasi-steady one-way state rather than
        # from rest, whose impulsive start would put an elastic boundary layer of width
        # ~ (deflection / speed) at t = 0 that no experiment has
        # (only where that state is weakly coupled; a soft wall starts from rest, whose
        # boundary layer is then wide enough to resolve)
        p_hd = pb.rigid_pressure(0.0, h)
        w_qs = pb.K @ (p_hd + (surface_pressure(pb.forces, h) if pb.forces else 0.0))
        h_qs = pb.gap(0.0, w_qs)
        if float(h_qs.min()) > 0 and float(np.abs(w_qs - w).max()) < 0.1 * float(h_qs.min()):
            w, h, p_free = w_qs, h_qs, p_hd[:-1]
    if pb.rigid:
        for i, t in enumerate(t_out):
            h = pb.gap(t, np.zeros(pb.N))
            _check_gap(h, t, partial_result)
            p = pb.rigid_pressure(t, h)
            counts["steps"] += 1
            if counts["steps"] > max_steps:
                raise ConvergenceError(f"step limit max_steps = {max_steps} reached at t = {t:.6g} s", time=float(t),
                                       gap=float(h.min()), partial=partial_result("step limit"))
            record(i, t, p, np.zeros(pb.N), h, "rigid")
        return _finish(rec, counts, t0, "rigid", cfg.tolerance, bar, writer, worst_strain, pb)

    # one-way coupling neglects terms of relative size ~ the coupling number, so it
    # is used only where that number is below the tolerance asked for
    one_way_limit = cfg.one_way_limit
    regime = "two-way" if coupling == "two-way" else "one-way"
    if coupling == "auto" and pb.coupling_estimate() >= one_way_limit:
        regime = "two-way"
    stepper = _BDF2(pb, rtol, counts, max_steps)
    stepper.reset(0.0, p_free, w)
    record(0, 0.0, pb.full_pressure(0.0, p_free, h), w, h, regime)
    # coupling numbers over the last window (one period, or a tenth of a ramp): the
    # run returns to one-way coupling only when the whole window was weak, because an
    # oscillation's instantaneous numbers vanish at every turning point
    window = (1.0 / m.frequency) if m.name == "oscillation" else 0.1 * m.duration
    recent = []
    w_prev, t_prev = w, 0.0
    for i in range(1, t_out.size):
        t_target = t_out[i]
        if regime == "one-way":
            h_rigid = pb.gap(t_target, np.zeros(pb.N))
            _check_gap(h_rigid, t_target, partial_result)
            p_hd = pb.rigid_pressure(t_target, h_rigid)
            w = pb.K @ (p_hd + (surface_pressure(pb.forces, h_rigid) if pb.forces else 0.0))
            h = h_rigid + w
            _check_gap(h, t_target, partial_result)
            counts["steps"] += 1
            number = _coupling_numbers(pb, w, h, (w - w_prev) / (t_target - t_prev))
            if number >= one_way_limit and coupling == "auto":
                regime = "two-way"
                recent = []
            # (re)start the integrator from the current one-way state (consistent: R2 holds)
            stepper.reset(t_target, p_hd[:-1], w)
            record(i, t_target, p_hd, w, h, regime)
            w_prev, t_prev = w, t_target
            continue
        try:
            p_free, w = stepper.advance_to(t_target)
        except (GapClosedError, SnapInError, ConvergenceError) as exc:
            exc.partial = partial_result(str(exc))
            if bar is not None:
                bar.close()
            raise
        h = pb.gap(t_target, w)
        _check_gap(h, t_target, partial_result)
        p_hd = pb.full_pressure(t_target, p_free, h)
        record(i, t_target, p_hd, w, h, regime)
        recent.append((t_target, _coupling_numbers(pb, w, h, (w - w_prev) / (t_target - t_prev))))
        recent = [(t, x) for t, x in recent if t >= t_target - window]
        w_prev, t_prev = w, t_target
        if (coupling == "auto" and t_target >= window
                and recent[0][0] <= t_target - 0.9 * window
                and max(x for _, x in recent) < 0.5 * one_way_limit):
            regime = "one-way"
    return _finish(rec, counts, t0, _overall(regimes_used), cfg.tolerance, bar, writer, worst_strain, pb)


def _overall(regimes) -> str:
    """The strongest coupling used anywhere in the run (per-sample detail is in ``Result.regime``)."""
    for name in ("two-way", "one-way", "rigid"):
        if name in regimes:
            return name
    return "rigid"


def _finish(rec, counts, t0, regime, tolerance, bar, writer, worst_strain, pb):
    if bar is not None:
        bar.close()
    if worst_strain > STRAIN_WARNING:
        L = getattr(pb.scene.wall, "thickness", None)
        what = "the contact radius" if L is None else f"the layer thickness ({L:.3g} m) and the contact radius"
        warnings.warn(f"peak deflection is {worst_strain:.3g} of {'the smaller of ' if L else ''}{what}: "
                      "the small-strain assumption is doubtful", ModelValidityWarning, stacklevel=3)
    stats = _stats(counts, t0, regime, tolerance, "completed")
    if writer is not None:
        try:
            rec.flush()
            writer.close(stats)
        except OSError as exc:  # the run is complete but its file is not: hand the result back
            exc.partial = rec.result(stats)
            raise
    return rec.result(stats)


def _strain(pb, w, h):
    contact = math.sqrt(2.0 * pb.R * max(float(h.min()), 1e-300))
    L = getattr(pb.scene.wall, "thickness", None)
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
                             "the lubrication model", gap=hmin, time=float(t), partial=partial_result("gap closed"))


class _BDF2:
    """Variable-step BDF2 on the (p_free, w) DAE with Newton and error control."""

    def __init__(self, pb: _Problem, rtol: float, counts: dict, max_steps: int):
        self.pb = pb
        self.rtol = rtol
        self.counts = counts
        self.max_steps = max_steps
        self.dt = None
        self._lu = None  # (lu factors, scale, a0) kept across steps while Newton converges fast
        self.w_seen = 0.0
        self.f_seen = 0.0

    def reset(self, t, p_free, w):
        self.hist = [(float(t), p_free.copy(), w.copy())]
        self._first = True

    # residual and Jacobian --------------------------------------------------------
    def residual(self, t, p_free, w, wdot):
        pb = self.pb
        h = pb.gap(t, w)
        p_hd = pb.full_pressure(t, p_free, h)
        zdot = float(pb.motion.apex_velocity(t))
        A = pb.disc.reynolds.stiffness(h)
        r1 = (pb.M @ (zdot + wdot))[:-1] + (A @ p_hd)[:-1]
        p_tot = p_hd + (surface_pressure(pb.forces, h) if pb.forces else 0.0)
        r2 = w - pb.K @ p_tot
        return np.concatenate([r1, r2]), A, h, p_hd

    def jacobian(self, t, w_coef, A, h, p_hd):
        pb = self.pb
        N = pb.N
        zdot = float(pb.motion.apex_velocity(t))
        dpb_dwb = 6.0 * pb.mu * pb.R * zdot / h[-1] ** 3
        JA = pb.disc.reynolds.stiffness_gap_derivative(h, p_hd)
        J = np.empty((2 * N - 1, 2 * N - 1))
        J[:N - 1, :N - 1] = A[:-1, :-1]
        J11w = w_coef * pb.M[:-1, :] + JA[:-1, :]
        J11w[:, -1] += A[:-1, -1] * dpb_dwb
        J[:N - 1, N - 1:] = J11w
        J[N - 1:, :N - 1] = -pb.K[:, :-1]
        S = surface_pressure_derivative(pb.forces, h) if pb.forces else np.zeros(N)
        J22 = np.eye(N) - pb.K * S[None, :]
        J22[:, -1] -= pb.K[:, -1] * dpb_dwb
        J[N - 1:, N - 1:] = J22
        self.counts["jac"] += 1
        return J

    # one step ------------------------------------------------------------------------
    def _coefficients(self, dt):
        if len(self.hist) < 2:
            return 1.0 / dt, [-1.0 / dt], 1  # BDF1
        dt_prev = self.hist[-1][0] - self.hist[-2][0]
        om = dt / dt_prev
        a0 = (1.0 + 2.0 * om) / ((1.0 + om) * dt)
        a1 = -(1.0 + om) / dt
        a2 = om * om / ((1.0 + om) * dt)
        return a0, [a1, a2], 2

    def _predict(self, t_new):
        hist = self.hist
        if len(hist) == 1:
            return hist[-1][1].copy(), hist[-1][2].copy()
        pts = hist[-3:]
        ts = np.array([p[0] for p in pts])
        out = []
        for k in (1, 2):
            vals = [p[k] for p in pts]
            acc = np.zeros_like(vals[0])
            for j, tj in enumerate(ts):  # Lagrange extrapolation through the last (up to) 3 points
                lj = 1.0
                for m_, tm in enumerate(ts):
                    if m_ != j:
                        lj *= (t_new - tm) / (tj - tm)
                acc = acc + lj * vals[j]
            out.append(acc)
        return out[0], out[1]

    def step(self, dt):
        """Try one step of size dt; returns (accepted, error_norm, p, w)."""
        pb = self.pb
        # error per unit step (per time scale): local errors add up over the steps
        # within the system's memory, so a per-step bound would let the global
        # error grow with the number of steps (measured 4-50 x rtol); floored, since
        # the start's tiny steps carry little error
        tol = self.rtol * LOCAL_ERROR_FRACTION * min(1.0, max(dt / pb.motion.time_scale, _MIN_BUDGET_STEP))
        # Newton stops well below the smallest step's error budget (in units of the
        # pressure and gap scales): a state converged only to a large step's budget
        # would show its Newton error in the next, smaller step's estimate, which then
        # cannot fall with the step; but not below what round-off in an
        # ill-conditioned (thin-layer) system lets it reach
        newton_tol = max(0.05 * self.rtol * LOCAL_ERROR_FRACTION * _MIN_BUDGET_STEP
                         * min(1.0, max(1e-3, self.w_seen / pb.h_min_scale)), NEWTON_FLOOR)
        t_old, p_old, w_old = self.hist[-1]
        t_new = t_old + dt
        a0, a_rest, order = self._coefficients(dt)
        p_pred, w_pred = self._predict(t_new)
        past_w = [self.hist[-1][2]] + ([self.hist[-2][2]] if order == 2 else [])
        wdot_const = sum(a * wp for a, wp in zip(a_rest, past_w))
        N = pb.N
        p_sc = pb.p_scale
        w_sc = pb.h_min_scale
        scale = np.concatenate([np.full(N - 1, p_sc), np.full(N, w_sc)])
        # modified Newton: reuse the last factorisation while the BDF coefficient is
        # within 20 % of the one it was built with; refresh it once if that fails
        attempts = [False, True] if self._lu is not None and abs(self._lu[1] / a0 - 1.0) < 0.2 else [True]
        converged = False
        for fresh in attempts:
            p, w = p_pred.copy(), w_pred.copy()
            lu = None if fresh else self._lu[0]
            inc_prev = np.inf
            for it in range(_MAX_NEWTON):
                h = pb.gap(t_new, w)
                if not float(h.min()) > 0.0:
                    break
                res, A, h, p_hd = self.residual(t_new, p, w, a0 * w + wdot_const)
                if lu is None:
                    J = self.jacobian(t_new, a0, A, h, p_hd) * scale[None, :]
                    # row equilibration: Reynolds rows and wall rows differ by many decades
                    rows = 1.0 / np.abs(J).max(axis=1)
                    lu = (linalg.lu_factor(J * rows[:, None], check_finite=False), rows)
                    self._lu = (lu, a0)
                dx = -linalg.lu_solve(lu[0], res * lu[1], check_finite=False) * scale
                p = p + dx[:N - 1]
                w = w + dx[N - 1:]
                self.counts["newton"] += 1
                inc = max(float(np.abs(dx[:N - 1]).max()) / p_sc, float(np.abs(dx[N - 1:]).max()) / w_sc)
                if not np.isfinite(inc):
                    break
                # the remaining error of a linearly converging (modified) Newton iteration is
                # about rate / (1 - rate) times the last increment, not the increment itself
                # (the first increment alone says nothing about the rate: it mostly undoes
                # the predictor's error, so at least two iterations are taken unless it is tiny)
                if it == 0:
                    inc_prev = inc
                    if inc < 0.5 * newton_tol:
                        converged = True
                        break
                    continue
                rate = inc / inc_prev
                inc_prev = inc
                if rate >= 0.9:
                    break
                if inc * rate / (1.0 - rate) < newton_tol:
                    converged = True
                    break
            if converged:
                break
        if not converged:
            self._lu = None
            return False, np.inf, None, None
        h = pb.gap(t_new, w)
        if len(self.hist) == 1:
            # first step after a (re)start: no history for an error estimate; it is
            # taken tiny (see advance_to) and accepted once Newton has converged
            return True, 0.5, p, w
        # Milne factor 2/11 holds for constant steps only; steps cut to land on output
        # times vary strongly, so the full predictor-corrector difference is used
        coef = 1.0
        err_w = coef * np.abs(w - w_pred)
        F_new, _ = pb.forces_at(t_new, pb.full_pressure(t_new, p, h), h)
        h_pred = pb.gap(t_new, w_pred)
        F_pred, _ = (pb.forces_at(t_new, pb.full_pressure(t_new, p_pred, h_pred), h_pred)
                     if float(h_pred.min()) > 0 else (F_new, None))
        err_F = coef * abs(F_new - F_pred)
        # error relative to the largest deflection and force met so far (floors: 1e-3 of the
        # gap and of the rigid viscous force): the rigid force scale overestimates a soft
        # wall's force several-fold and would loosen the control by as much
        self.w_seen = max(self.w_seen, float(np.abs(w).max()))
        self.f_seen = max(self.f_seen, abs(F_new))
        # absolute floors 10x the Newton floor: a budget below what Newton resolves
        # would reject every step (seen at the start of runs with rtol <= 1e-7)
        atol = 10.0 * NEWTON_FLOOR
        err = max(float(err_w.max()) / max(tol * max(1e-3 * w_sc, self.w_seen), atol * w_sc),
                  err_F / max(tol * max(1e-3 * pb.f_scale, self.f_seen), atol * pb.f_scale))
        return err <= 1.0, err, p, w

    def advance_to(self, t_target):
        pb = self.pb
        t_scale = pb.motion.time_scale
        while self.hist[-1][0] < t_target * (1.0 - 1e-14):
            t_now = self.hist[-1][0]
            if self._first:  # (re)start with a tiny step: its error is not estimated
                # (error per unit step makes steps scale like sqrt(rtol))
                self.dt = min(self.dt or math.inf, 1e-3 * math.sqrt(self.rtol) * t_scale)
                self._first = False
            dt = min(self.dt, t_target - t_now)
            land = dt >= t_target - t_now
            ok, err, p, w = self.step(dt)
            if ok:
                self.hist.append((t_now + dt, p, w))
                self.hist = self.hist[-3:]
                self.counts["steps"] += 1
                if self.counts["steps"] > self.max_steps:
                    raise ConvergenceError(f"step limit max_steps = {self.max_steps} reached at t = {t_now + dt:.6g} s",
                                           time=t_now + dt, gap=float(pb.gap(t_now + dt, w).min()))
                factor = 2.0 if err == 0 else min(2.0, max(0.3, 0.9 * err ** (-0.5)))
                if not land or factor < 1.0:
                    self.dt = dt * factor
            else:
                self.counts["rejected"] += 1
                factor = 0.25 if not np.isfinite(err) else max(0.1, 0.9 * err ** (-0.5))
                self.dt = dt * factor
                if self.dt < _MIN_STEP_FRACTION * t_scale:
                    w_last = self.hist[-1][2]
                    hmin = float(pb.gap(t_now, w_last).min())
                    if pb.forces and any(_attractive(f, hmin) for f in pb.forces):
                        raise SnapInError(
                            f"attractive surface forces run away at t = {t_now:.6g} s, smallest gap {hmin:.3g} m: "
                            f"the time step fell below {_MIN_STEP_FRACTION:g} of the time scale (snap-in)",
                            time=t_now, gap=hmin)
                    if hmin < 1e-3 * pb.h_min_scale:
                        raise GapClosedError(f"the gap is closing at t = {t_now:.6g} s (smallest gap {hmin:.3g} m)",
                                             time=t_now, gap=hmin)
                    raise ConvergenceError(f"time step fell below {_MIN_STEP_FRACTION:g} of the time scale at "
                                           f"t = {t_now:.6g} s (smallest gap {hmin:.3g} m)", time=t_now, gap=hmin)
        return self.hist[-1][1], self.hist[-1][2]


def _attractive(force, h):
    return float(force.pressure(np.array([h]))[0]) < 0.0
