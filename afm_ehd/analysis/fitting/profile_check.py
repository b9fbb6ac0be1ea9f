"""Whether the standard error of nu holds beyond the linearisation: the chi-square profile at 2 SE.

The identifiability analysis (:mod:`~afm_ehd.analysis.fitting.identifiability`)
is local: it reads the Jacobian at the solution. Where E and nu are both
free on a thin or intermediate layer, the chi-square has a curved valley
along the combination the data measure (M for a thin compressible layer),
and the Jacobian at the fitted point can see a narrow dip or the valley's
steep end: the local standard error of nu is then far smaller than the
distance over which the fit is really undetermined. Seen on a 7.7 nm layer
(L / D_c = 0.1, nu = 0.3, 1 % noise on a 75-row table): a fit at
nu = 0.4962 +/- 0.0016, E = 31 +/- 12 kPa, 126 SE from the truth, no
warning; along constant M the chi-square rose by less than 16 from that
dip to nu = 0.1.

The check profiles nu: at nu +/- 2 SE (inside the bounds) it minimises
the chi-square over the other free parameters with nu fixed (Gauss-Newton
steps with the Jacobian at the fit held fixed when the caller has it -- one
evaluation a step, 6 to 12 for both sides of a G* fit, ratios within 1e-3
of converged least squares on the side that decides; otherwise a few
least-squares iterations with difference Jacobians; for the G* model those
evaluations reuse one operator, rescaled for E) and compares the rise with the
quadratic ``t^2`` it should be (``t`` = the step in SE, 2 unless a bound
cut it; in units of the reduced chi-square when the covariance is scaled
by it). A rise below :data:`PROFILE_MIN_RATIO` of ``t^2`` on either side
says the standard error understates the uncertainty: the data do not
determine E and nu separately to the accuracy their standard errors claim.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["profile_nu", "PROFILE_MIN_RATIO", "PROFILE_BELOW", "PROFILE_STEP"]

#: A profile rise below this fraction of the quadratic one (t^2) flags the standard errors as unreliable:
#: the 2-SE interval of nu is then at least sqrt(2) too narrow on that side.
PROFILE_MIN_RATIO = 0.5
#: The check runs only when the weakest scaled singular value is below this: above it, a 2-SE step along the
#: least-determined direction is under 2 / PROFILE_BELOW = 10 % of its resolution scale, where the model is
#: linear to the accuracy that matters (thick layers: profile rise within 12 % of t^2 at s = 16).
PROFILE_BELOW = 20.0
#: The profile is taken at this many standard errors of nu on each side.
PROFILE_STEP = 2.0
#: Least-squares evaluations allowed for each side's minimisation over the other parameters.
MAX_NFEV = 30
#: Gauss-Newton steps with the Jacobian at the fit held fixed (when the caller has it), each one evaluation; they
#: stop when the chi-square falls by less than CHORD_TOL, or when the decrease the next step predicts (the
#: linear model's, ``|P r|^2`` with ``P`` the projector onto the Jacobian's columns) is below
#: CHORD_PREDICTED x the reduced chi-square: the side's minimum is then taken as the chi-square less that
#: prediction instead of being evaluated (on the 75-row G* fit of bench_fitting --hard: 4 evaluations for
#: both sides instead of 8, rises within 4e-4 of converged least squares).
CHORD_STEPS = 6
CHORD_TOL = 1e-2
CHORD_PREDICTED = 0.1
#: Its tolerance on the relative change of the chi-square and of the parameters: the rise is wanted to a few
#: per cent of t^2 = 4, i.e. ~0.1 in a chi-square of ~n_residuals.
TOLERANCE = 1e-4


def profile_nu(residual, values: dict, names, cov: np.ndarray, redchi: float, scales, bounds=None,
               residual0=None, jacobian=None) -> dict | None:
    """The chi-square profile of nu at ``PROFILE_STEP`` standard errors on each side.

    Parameters
    ----------
    residual : callable
        ``values dict -> weighted residual array`` (SI values).
    values : dict
        Best-fit values of every parameter [SI].
    names : sequence of str
        The free parameters (``"nu"`` among them).
    cov : numpy.ndarray
        Their covariance [SI], as the standard errors use it.
    redchi : float
        The factor the covariance carries (the reduced chi-square, or 1 for absolute errors).
    scales : sequence of float
        Resolution scale of each free parameter [its unit] (step sizes of the minimisation).
    bounds : dict, optional
        ``name -> (min, max)``.
    residual0 : numpy.ndarray, optional
        The residual at ``values`` (evaluated if not given).
    jacobian : numpy.ndarray, optional
        ``d r / d theta`` [SI] at ``values`` (columns as ``names``): the
        minimisation over the other parameters then takes Gauss-Newton steps
        with it held fixed (one evaluation a step, :data:`CHORD_STEPS` at most)
        instead of least squares with difference Jacobians.

    Returns
    -------
    dict or None
        ``sides``: list of ``(nu, t, rise)`` -- the nu profiled, its distance
        in standard errors, the chi-square rise in units of ``redchi``;
        ``ratio``: the smallest ``rise / t^2``; ``reliable``:
        ``ratio >= PROFILE_MIN_RATIO``. None when nu has no finite standard
        error or no side could be evaluated.
    """
    from scipy.optimize import least_squares

    names = list(names)
    bounds = dict(bounds or {})
    i = names.index("nu")
    se = math.sqrt(cov[i, i]) if cov[i, i] > 0 else math.nan
    if not math.isfinite(se) or se == 0.0:
        return None
    r0 = np.asarray(residual(values) if residual0 is None else residual0, dtype=float)
    chi0 = float(r0 @ r0)
    others = [j for j in range(len(names)) if j != i]
    lo, hi = bounds.get("nu", (-math.inf, math.inf))
    sides = []
    for sign in (1.0, -1.0):
        nu = min(max(values["nu"] + sign * PROFILE_STEP * se, lo), hi)
        t = abs(nu - values["nu"]) / se
        if t < 0.5 * PROFILE_STEP:
            continue  # a bound leaves too little room on this side to say anything
        # start from the linear prediction of the others along the valley: d theta_j = cov_ji / cov_ii d nu
        start = {n: values[n] for n in values}
        start["nu"] = nu
        x0, sc, lb, ub = [], [], [], []
        for j in others:
            n = names[j]
            b_lo, b_hi = bounds.get(n, (-math.inf, math.inf))
            v = values[n] + cov[j, i] / cov[i, i] * (nu - values["nu"])
            v = min(max(v, b_lo), b_hi)
            x0.append(v / scales[j])
            sc.append(scales[j])
            lb.append(b_lo / scales[j])
            ub.append(b_hi / scales[j])

        def res(x, start=start):
            trial = dict(start)
            for k, j in enumerate(others):
                trial[names[j]] = x[k] * sc[k]
            return residual(trial)

        try:
            if others and jacobian is not None:
                chi = _chord(res, np.array(x0), np.asarray(jacobian, float)[:, others] * np.array(sc)[None, :],
                             np.array(lb), np.array(ub), CHORD_PREDICTED * redchi)
                if math.isfinite(chi):
                    sides.append((float(nu), float(t), float((chi - chi0) / redchi)))
                continue
            elif others:
                x0 = np.clip(np.array(x0), np.nextafter(np.array(lb), np.inf), np.nextafter(np.array(ub), -np.inf))
                sol = least_squares(res, x0, bounds=(lb, ub), method="trf", max_nfev=MAX_NFEV,
                                    diff_step=1e-6, x_scale=1.0, ftol=TOLERANCE, xtol=TOLERANCE, gtol=TOLERANCE)
                r = sol.fun
            else:
                r = res(np.zeros(0))
        except (ValueError, ArithmeticError, RuntimeError):  # RuntimeError: FitModelError, OutsideModelError
            continue  # the model fails there (the other parameters leave their domain): no figure
        r = np.asarray(r, dtype=float)
        if not np.all(np.isfinite(r)):
            continue
        sides.append((float(nu), float(t), float((r @ r - chi0) / redchi)))
    if not sides:
        return None
    ratio = min(rise / (t * t) for _, t, rise in sides)
    return {"sides": sides, "ratio": float(ratio), "reliable": bool(ratio >= PROFILE_MIN_RATIO)}


def _chord(res, x, J, lb, ub, predicted_tol=0.0):
    """Minimise |res(x)|^2 by Gauss-Newton steps with the fixed Jacobian ``J`` (d res / d x): the minimum found.

    Before each step the decrease the linear model predicts, ``|J dx|^2`` for the step ``dx = pinv(J) r``,
    is compared with ``predicted_tol``: below it (and the step inside the bounds) the chi-square less that
    prediction is returned without evaluating the step -- the linear model's minimum from there. inf when
    ``res`` gives non-finite values at the first point.
    """
    r = np.asarray(res(x), dtype=float)
    if not np.all(np.isfinite(r)):
        return math.inf
    chi = float(r @ r)
    pinv = np.linalg.pinv(J)
    for _ in range(CHORD_STEPS):
        dx = pinv @ r
        xn = np.clip(x - dx, lb, ub)
        inside = bool(np.all(xn == x - dx))
        if inside:
            pred = float(np.sum((J @ dx) ** 2))
            if pred < predicted_tol:
                return chi - pred
        rn = np.asarray(res(xn), dtype=float)
        c = float(rn @ rn) if np.all(np.isfinite(rn)) else math.inf
        if not c < chi:
            break
        done = chi - c < CHORD_TOL
        x, r, chi = xn, rn, c
        if done:
            break
    return chi
