"""Variable-step BDF2 with Newton and error control, on a block state (:mod:`.state`).

BDF1 takes the first step after every (re)start. Each step solves the
implicit system by (modified) Newton with the analytic Jacobian, scaled by
the blocks' scales and row-equilibrated; the local error is the difference
between the corrector and a quadratic predictor, measured by every block's
error share, and the step adapts to keep it below the budget
``rtol * LOCAL_ERROR_FRACTION`` per unit time scale (error per unit step), so
that the global error is proportional to ``rtol``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from .errors import ConvergenceError, GapClosedError, SnapInError
from .state import System

__all__ = ["BDF2", "LOCAL_ERROR_FRACTION", "NEWTON_FLOOR", "MIN_STEP_FRACTION"]

_getrs = linalg.get_lapack_funcs("getrs", dtype=np.float64)
_MAX_NEWTON = 8
#: A factorised iteration matrix is reused while the BDF coefficient a0 is within
#: REUSE_A0_CHANGE of the one it was built with, and within SLOW_REUSE_A0_CHANGE after a
#: step whose Newton iteration contracted slower than SLOW_RATE (a stale a0 slows the
#: rows its a0 terms dominate, e.g. a soft cantilever's viscous damping). Measured over six
#: scenes (presets fast and default): 0.5 / 0.1 / 0.2 take 35 % of the factorisations of a
#: fixed 0.2 window for 2 % more Newton iterations; results change by < 1e-6 of the force. With the scaled
#: error floor (below) the steps vary more between factorisations: 0.7 instead of 0.5 takes 64 instead of 96
#: factorisations of the representative cycle at default for 2 % more Newton iterations, every error of
#: the convergence study's scenes the same to two digits (1.0 took 56; not run through the tests).
REUSE_A0_CHANGE = 0.7
SLOW_REUSE_A0_CHANGE = 0.1
SLOW_RATE = 0.2
#: Local error budget (per unit time scale) as a fraction of rtol.
LOCAL_ERROR_FRACTION = 0.5
MIN_STEP_FRACTION = 1e-10
#: Step (over the time scale) below which the error budget stops shrinking with the step:
#: BUDGET_STEP_FACTOR * sqrt(rtol), within [_MIN_BUDGET_STEP, _MAX_BUDGET_STEP]. Error per unit step makes the
#: steps scale like sqrt(rtol), so the floor sits at a fixed fraction of the typical step; the steps below it
#: (the start, the turning points) carry little of the global error. Measured (docs/benchmarks.md): 1e-2 at
#: the fast preset (rtol 1.7e-2), 4.1e-3 at default, 1.3e-3 at tolerance 1e-4, 1e-3 (as before) from 1e-5 on
#: take 3-20 % fewer steps for unchanged errors. Not more: a fixed 1e-2 broke tolerance 1e-5 (large
#: amplitude, error 1.04e-5, every step below it), and 0.25 sqrt(rtol) (7.9e-3 at rtol 1e-3) made whole runs
#: rougher in their parameters (tests/test_sensitivity.py's finite difference of runs: 1.6e-4 off the
#: tangent, against 2.4e-6), which a fit differencing runs would see.
BUDGET_STEP_FACTOR = 0.1
_MIN_BUDGET_STEP = 1e-3
_MAX_BUDGET_STEP = 1e-2
#: Step-size controller: safety factor on the asymptotic step err**-0.5 and the largest growth per step.
_SAFETY = 0.9
_MAX_GROWTH = 2.0
#: Smallest Newton stopping increment (relative to the pressure and gap scales).
NEWTON_FLOOR = 1e-10


class BDF2:
    """Variable-step BDF2 on the blocks' DAE with Newton and error control.

    ``after_step(t, x, xdot)`` (optional) is called after every accepted step,
    so a block can stop the run at an event (it raises). ``on_collapse(t, x, hmin)``
    (optional) is called when the step size collapses,
    before the generic classification, so a block can name a physical event
    (e.g. a cantilever's mechanical instability) by raising it. ``tangent`` (optional,
    a :class:`~.sensitivity.Tangent`) is told every accepted step with its BDF
    coefficients, so the forward sensitivities follow the state on its own steps.
    """

    def __init__(self, system: System, rtol: float, counts: dict, max_steps: int, on_collapse=None,
                 after_step=None, tangent=None):
        self.system = system
        self.pb = system.pb
        self.rtol = rtol
        self.counts = counts
        self.max_steps = max_steps
        self.on_collapse = on_collapse
        self.after_step = after_step
        self.tangent = tangent
        self.dt = None
        self._lu = None  # (lu factors, scale, a0) kept across steps while Newton converges fast
        self._rate_ok = True
        self._t_scale = system.pb.motion.time_scale
        self._budget_floor = self.budget_step_floor(rtol)
        # the base increment (each block over its scale) is |getrs' solution| (dx = -sol * scale): read off it,
        # one op instead of three per iteration; a system with its own increment (ContactSystem) is asked
        self._plain_increment = type(system).increment is System.increment

    @staticmethod
    def budget_step_floor(rtol) -> float:
        """Step over the time scale below which the local error budget stops shrinking (see BUDGET_STEP_FACTOR)."""
        return min(_MAX_BUDGET_STEP, max(_MIN_BUDGET_STEP, BUDGET_STEP_FACTOR * math.sqrt(rtol)))

    def reset(self, t, x):
        self.hist = [(float(t), np.array(x, dtype=float))]
        self.xdot = None
        self._first = True
        self.last = None  # the newest accepted state's Evaluation, when its step estimated an error

    @property
    def state(self):
        return self.hist[-1]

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
            return hist[-1][1].copy()
        pts = hist[-3:]
        ts = [p[0] for p in pts]
        acc = None
        for j, tj in enumerate(ts):  # Lagrange extrapolation through the last (up to) 3 points
            lj = 1.0
            for m_, tm in enumerate(ts):
                if m_ != j:
                    lj *= (t_new - tm) / (tj - tm)
            if acc is None:
                acc = lj * pts[j][1]
            else:  # (in place: the same sums as acc + lj * x_j, one array fewer)
                acc += lj * pts[j][1]
        return acc

    def step(self, dt):
        """Try one step of size dt; returns (accepted, error_norm, x).

        Kept in one piece (about 95 lines): the predictor, the Newton iteration with its Jacobian reuse and
        refactorisation, the local error estimate and the forward-sensitivity hook share the step's arrays and
        counters, and this is the innermost loop of every run (about 1.5 ms of Python per step): split into
        functions, the per-step call overhead and the state passed back and forth would grow with it.
        """
        pb, sysm = self.pb, self.system
        self._ev_try = None
        # error per unit step (per time scale): local errors add up over the steps
        # within the system's memory, so a per-step bound would let the global
        # error grow with the number of steps (measured 4-50 x rtol); floored, since
        # the start's tiny steps carry little error
        floor = self._budget_floor
        tol = self.rtol * LOCAL_ERROR_FRACTION * min(1.0, max(dt / self._t_scale, floor))
        # Newton stops well below the smallest step's error budget (in units of the
        # pressure and gap scales): a state converged only to a large step's budget
        # would show its Newton error in the next, smaller step's estimate, which then
        # cannot fall with the step; but not below what round-off in an
        # ill-conditioned (thin-layer) system lets it reach
        newton_tol = max(0.05 * self.rtol * LOCAL_ERROR_FRACTION * floor
                         * min(1.0, max(1e-3, sysm.deflection_seen / pb.h_min_scale)), NEWTON_FLOOR)
        t_old = self.hist[-1][0]
        t_new = t_old + dt
        a0, a_rest, order = self._coefficients(dt)
        self._coef_try = (a0, a_rest, order)
        x_pred = self._predict(t_new)
        # sum of a_i x_i over the past states ((0 + a) is a: the sum as sum() formed it)
        xdot_const = a_rest[0] * self.hist[-1][1]
        if order == 2:
            xdot_const += a_rest[1] * self.hist[-2][1]
        scale = sysm.scale
        plain_inc = self._plain_increment
        neg_scale = sysm.neg_scale  # (-sol) * scale is sol * (-scale) exactly
        # modified Newton: reuse the last factorisation while the BDF coefficient is
        # close to the one it was built with (REUSE_A0_CHANGE); refresh it once if that fails
        window = REUSE_A0_CHANGE if self._rate_ok else SLOW_REUSE_A0_CHANGE
        attempts = [False, True] if self._lu is not None and abs(self._lu[1] / a0 - 1.0) < window else [True]
        converged = False
        for fresh in attempts:
            x = x_pred.copy()
            lu = None if fresh else self._lu[0]
            inc_prev = np.inf
            worst_rate = 0.0
            ev_pred = None
            for it in range(_MAX_NEWTON):
                xdot = a0 * x
                xdot += xdot_const
                ev = sysm.evaluate(t_new, x, xdot)
                if it == 0:
                    ev_pred = ev  # the predictor's state: the error estimate below compares with it
                if not ev.hmin > 0.0:
                    break
                res = sysm.residual(ev)
                if lu is None:
                    J = sysm.jacobian(ev, a0)
                    J *= scale  # (in place: a fresh matrix, the same products; scale broadcasts along rows)
                    self.counts["jac"] += 1
                    # row equilibration: Reynolds rows and wall rows differ by many decades
                    # (max |J| as max(max J, -min J): the same value without an |J| copy of the matrix)
                    rows = 1.0 / np.maximum(J.max(axis=1), -J.min(axis=1))
                    J *= rows[:, None]
                    lu = (linalg.lu_factor(J, overwrite_a=True, check_finite=False), rows)
                    self._lu = (lu, a0)
                # LAPACK's getrs directly: what lu_solve calls, without its per-call checks
                res *= lu[1]  # (the residual is a fresh vector)
                sol, info = _getrs(lu[0][0], lu[0][1], res, overwrite_b=True)
                if info:  # pragma: no cover - only for malformed arguments
                    raise ValueError(f"LAPACK getrs: illegal argument {-info}")
                dx = sol * neg_scale
                x = x + dx  # (a new vector: the predictor's Evaluation keeps viewing the old one)
                self.counts["newton"] += 1
                inc = float(np.abs(sol).max()) if plain_inc else sysm.increment(dx)
                if not math.isfinite(inc):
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
                worst_rate = max(worst_rate, rate)
                if rate >= 0.9:
                    break
                if inc * rate / (1.0 - rate) < newton_tol:
                    converged = True
                    break
            if converged:
                self._rate_ok = worst_rate < SLOW_RATE
                break
        if not converged:
            self._lu = None
            return False, np.inf, None
        self._xdot_try = xdot = a0 * x
        xdot += xdot_const
        if len(self.hist) == 1:
            # first step after a (re)start: no history for an error estimate; it is
            # taken tiny (see advance_to) and accepted once Newton has converged
            return True, 0.5, x
        # Milne factor 2/11 holds for constant steps only; steps cut to land on output
        # times vary strongly, so the full predictor-corrector difference is used
        self._ev_try = ev_new = sysm.evaluate(t_new, x, self._xdot_try)
        err = sysm.error(ev_new, ev_pred, tol)
        return err <= 1.0, err, x

    def advance_to(self, t_target):
        pb = self.pb
        t_scale = pb.motion.time_scale
        while self.hist[-1][0] < (t_target * (1.0 - 1e-14) if t_target > 0 else t_target - 1e-14 * abs(t_target)):
            t_now = self.hist[-1][0]
            if self._first:  # (re)start with a tiny step: its error is not estimated
                # (error per unit step makes steps scale like sqrt(rtol))
                self.dt = min(self.dt or math.inf, 1e-3 * math.sqrt(self.rtol) * t_scale)
                self._first = False
            rem = t_target - t_now
            dt = min(self.dt, rem)
            land = dt >= rem
            if not land and rem < 2.0 * self.dt:
                # two equal steps to the output time instead of a full step and a sliver: a
                # sliver's BDF coefficient is several times the others', which forced a new
                # factorisation for it and for the step after it (half of all factorisations)
                dt = 0.5 * rem
            ok, err, x = self.step(dt)
            if ok:
                self.xdot = self._xdot_try
                self.last = self._ev_try
                self.hist.append((t_now + dt, x))
                self.hist = self.hist[-3:]
                self.counts["steps"] += 1
                if self.tangent is not None:
                    self.tangent.accepted(t_now + dt, x, self.xdot, self._coef_try, self._ev_try,
                                          None if self._lu is None else self._lu[0])
                if self.counts["steps"] > self.max_steps:
                    raise ConvergenceError(f"step limit max_steps = {self.max_steps} reached at t = {t_now + dt:.6g} s",
                                           time=t_now + dt, gap=self.min_gap(t_now + dt, x))
                if self.after_step is not None:
                    self.after_step(t_now + dt, x, self.xdot)
                factor = _MAX_GROWTH if err == 0 else min(_MAX_GROWTH, max(0.3, _SAFETY * err ** (-0.5)))
                if not land or factor < 1.0:
                    self.dt = dt * factor
            else:
                self.counts["rejected"] += 1
                factor = 0.25 if not np.isfinite(err) else max(0.1, _SAFETY * err ** (-0.5))
                self.dt = dt * factor
                if self.dt < MIN_STEP_FRACTION * t_scale:
                    self._collapse(t_now, self.hist[-1][1])
        return self.hist[-1][1]

    def min_gap(self, t, x) -> float:
        return float(self.system.evaluate(t, x, np.zeros_like(x)).h.min())

    def _collapse(self, t_now, x_last):
        pb = self.pb
        hmin = self.min_gap(t_now, x_last)
        if self.on_collapse is not None:
            self.on_collapse(t_now, x_last, hmin)
        if pb.forces and any(_attractive(f, hmin) for f in pb.forces):
            raise SnapInError(
                f"attractive surface forces run away at t = {t_now:.6g} s, smallest gap {hmin:.3g} m: "
                f"the time step fell below {MIN_STEP_FRACTION:g} of the time scale (snap-in)",
                time=t_now, gap=hmin)
        if hmin < 1e-3 * pb.h_min_scale:
            raise GapClosedError(f"the gap is closing at t = {t_now:.6g} s (smallest gap {hmin:.3g} m): contact is "
                                 "outside the lubrication model (simulate_contact runs through it)",
                                 time=t_now, gap=hmin)
        raise ConvergenceError(f"time step fell below {MIN_STEP_FRACTION:g} of the time scale at "
                               f"t = {t_now:.6g} s (smallest gap {hmin:.3g} m)", time=t_now, gap=hmin)


def _attractive(force, h):
    return float(force.pressure(np.array([h]))[0]) < 0.0
