"""The forward model's drag on a soft wall along a measured trajectory, and its error budget.

:func:`soft_drag` runs :func:`afm_ehd.simulate` (no surface forces; two-way
coupled where the wall is soft enough) on each segment's smoothed trajectory
and returns the drag at every sample together with a per-sample bound of
what its short cuts cost. The data trajectory is what the rigid removal
uses: the Savitzky-Golay smoothed separation ``D_j`` and its smoothed
derivative ``V_j``. The drag is

    F_j = -c V_j / D_j + rest(t_j),     c = 6 pi mu R^2,

the data's own rigid closed form plus what the wall changes, ``rest`` =
(model force - the rigid closed form of the model's trajectory), computed at
the model's output times and interpolated (PCHIP) to every sample. Three
approximations are made; each is bounded per sample and added to the
solver's own ``tolerance * max |F|`` in ``remove_drag``'s ``model_se``
column (the lubrication model's systematic column):

1. **The trajectory model** (:func:`trajectory_model`, :func:`model_subset`).
   The model does not run on an interpolant of all samples: PCHIP's
   acceleration jumps at every sample, and a C2 spline through them passes
   the samples' residual noise into the acceleration; the integrator
   resolves either with short steps (step counts: docs/force_laws.md). It
   runs on a least-squares cubic spline of ``D_j`` with
   few knots, refined where its first-order drag error against the data,
   ``c (|dV| / D + |V| |dD| / D^2)``, exceeds :data:`MOTION_SHARE` of the
   tolerance times the largest rigid drag (or :data:`NOISE_FLOOR` times that
   error's noise, judged as an RMS over a few filter windows: the fit must
   not chase noise), resampled at the output times and passed to the solver
   as ``MeasuredMotion(..., interpolation="spline")``. Since the trajectory
   enters only through ``rest``, its error is that first-order error times
   ``min(2, SENSITIVITY |rest| / |F_rigid|)`` (:data:`SENSITIVITY`): the
   wall's relative change of the drag varies as a power of V and D in the
   weakly soft regime, and a soft wall's drag responds to the trajectory
   less than the rigid one, so ``rest`` less than twice. It is largest at
   the ends of a segment (the last samples before contact, the first after
   a pull-off), where the smoothed D and V disagree with any smooth
   trajectory by several per cent of the drag; on noisy data it is about
   the velocity noise, partly counted a second time (conservative).
   Near the ends of a piece (the first :data:`START_SAMPLES` samples and the
   last filter window) the whole ``|rest|`` is added (twice over the first
   samples), and the deviation is
   also taken against the interpolant's derivative of the smoothed samples:
   the filter's end fit leaves a kink in them half a window from each end,
   so the data fix the trajectory there only up to what two derivative
   estimates disagree by, and the model's response to that only up to the
   wall's whole change of the drag; the run also starts from the
   quasi-steady state of poorly determined end derivatives, and after a
   pull-off the wall's real state is not known at all.
2. **Interpolating back** (:func:`interpolation_error`). The output times
   keep a sample wherever D has changed by sqrt(tol) / 2 of itself (every
   sample near contact). The interpolation error of ``rest`` is bounded a
   posteriori from the output points left out at twice the spacing; the
   segment's largest bound is reported for every sample between output
   times (0 at the output times). Where a local bound exceeds
   :data:`INTERPOLATION_SHARE` of the tolerance times max |F|, those
   intervals get their middle samples and the model runs again
   (``model_runs``).
3. **The solver** spends 0.85 of the tolerance on its own controls
   (:mod:`afm_ehd.solvers.accuracy`): ``tolerance * max |F|``.

Tested against the same model run at tolerance 1e-4 to 1e-5 on a dense
least-squares spline of the smoothed samples (a knot every 4 samples),
output at every sample (``tests/test_soft_drag.py``).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.signal import savgol_filter

from ...physics import slip as slip_law

__all__ = ["soft_drag", "trajectory_model", "model_subset", "interpolation_error", "MOTION_SHARE", "INTERPOLATION_SHARE",
           "NOISE_FLOOR", "MIN_MODEL_SAMPLES"]

#: Share of the tolerance (times the largest rigid drag) the trajectory model may cost per sample before the
#: subset is refined there.
MOTION_SHARE = 0.1
#: Share of the tolerance (times max |F|) the interpolation back to the samples may cost before the model is
#: run again on a denser subset (what it costs is reported either way).
INTERPOLATION_SHARE = 1.0
#: Sensitivity of the wall's relative change of the drag, 1 - F / F_rigid, to the trajectory, relative to the
#: rigid drag's: d ln(1 - g) / d ln V and -d ln(1 - g) / d ln D of the power laws of the weakly soft regime
#: (1 for the speed, 5/2 for D on a half-space, up to 3 on a thin layer) plus the rigid drag's own 1.
SENSITIVITY = 4.0
#: Where the noise of the smoothed trajectory (first-order drag error of its D and dD/dt noise) times this
#: is above the motion share, the subset is refined only down to it: below, the deviation is noise.
NOISE_FLOOR = 3.0
#: Knots of the trajectory model: where D has changed by this fraction of itself, at most KNOT_SPACING and at
#: least KNOT_SAMPLES samples apart.
KNOT_CHANGE = 1.0
KNOT_SPACING = 400
KNOT_SAMPLES = 4
#: Fewest model samples per run (the subset keeps every n // MIN_MODEL_SAMPLES-th sample).
MIN_MODEL_SAMPLES = 64
#: Samples at the start of each segment that are all output times, and over which the model's start is
#: counted as uncertain (two smoothing windows).
START_SAMPLES = 32
#: Odd points on each side of an interval whose left-out error bounds the interval's.
NEIGHBOURS = 4
#: Most model runs per segment (each denser than the last) before the interpolation error is left as reported.
MAX_RUNS = 4


def rigid_closed(D, V, radius, viscosity, slip=None):
    """Rigid lubrication drag ``-6 pi mu R^2 V / D`` [N] (times the slip factor)."""
    F = -6.0 * math.pi * viscosity * radius ** 2 * V / D
    return F * slip_law.drag_factor(D, *slip.lengths) if slip is not None and slip.active else F


def _drag_error(Zp, Vp, Z, V):
    """First-order rigid-drag error over c of a path (Zp, Vp) against the data (Z, V): ``|dV| / D + |V| |dD| / D^2`` [1/s]."""
    return np.abs(Vp - V) / Z + np.abs(V) * np.abs(Zp - Z) / Z ** 2


def _deviation(spline, t, Z, V):
    """:func:`_drag_error` of a scipy spline at the sample times ``t``."""
    return _drag_error(spline(t), spline.derivative()(t), Z, V)


def _bisect(edges, t, bad, min_samples):
    """Edges with the middle sample of every interval holding a bad sample (or next to one) added, where the
    interval holds at least 2 * min_samples samples."""
    i = np.unique(np.clip(np.searchsorted(edges, t[bad], side="right") - 1, 0, edges.size - 2))
    i = np.unique(np.clip(np.concatenate([i - 1, i, i + 1]), 0, edges.size - 2))
    a, b = np.searchsorted(t, edges[i]), np.searchsorted(t, edges[i + 1])
    ok = b - a >= 2 * min_samples
    return np.union1d(edges, t[(a[ok] + b[ok]) // 2]), bool(ok.any())


def trajectory_model(t, D, V, tol, floor=None, window=15):
    """Least-squares cubic spline of the smoothed gap: the smooth trajectory the forward model runs on.

    Knots start where D has changed by :data:`KNOT_CHANGE` of itself (at most :data:`KNOT_SPACING` samples
    apart) and are added (interval halved) where the spline's first-order drag error against the data
    (``D`` and its smoothed derivative ``V``) is above :data:`MOTION_SHARE` of the tolerance times the
    largest rigid drag, or ``NOISE_FLOOR * floor`` where that is larger (both judged on the RMS over
    ``2 window + 1`` samples, ``window`` being the smoothing filter's), down to :data:`KNOT_SAMPLES`
    samples per interval (it must average, not follow, the samples).

    Returns
    -------
    BSpline
    """
    from scipy.interpolate import make_lsq_spline

    n = t.size
    kept = [0]
    last = D[0]
    for j in range(1, n - 1):
        if j - kept[-1] >= KNOT_SAMPLES and (abs(D[j] - last) > KNOT_CHANGE * min(D[j], last)
                                              or j - kept[-1] >= KNOT_SPACING):
            kept.append(j)
            last = D[j]
    edges = t[kept + [n - 1]] if n - 1 - kept[-1] >= KNOT_SAMPLES else t[kept[:-1] + [n - 1]] if len(kept) > 1 \
        else t[[0, n - 1]]
    budget = MOTION_SHARE * tol * float(np.max(np.abs(V) / D))
    if floor is not None:
        budget = np.maximum(budget, NOISE_FLOOR * np.asarray(floor, dtype=float))
    # judged as an RMS over a few windows: a bias of the fit persists over many samples, noise does not
    width = 2 * window + 1
    kernel = np.ones(width) / width
    while True:
        spline = make_lsq_spline(t, D, np.r_[[t[0]] * 4, edges[1:-1], [t[-1]] * 4], k=3)
        rms = np.sqrt(np.convolve(_deviation(spline, t, D, V) ** 2, kernel, mode="same"))
        bad = rms > budget
        if not bad.any():
            return spline
        edges, added = _bisect(edges, t, bad, KNOT_SAMPLES)
        if not added:
            return spline


def model_subset(t, smooth, tol, scale):
    """Indices of the samples the forward model's motion (a C2 spline through ``smooth`` there) runs on.

    The starting set keeps a sample where D has changed by sqrt(tol) / 2 of itself since the last one
    kept (the model force varies on the scale of D and is interpolated back between them; every sample
    where D changes by half of that from one to the next), every
    ``n // MIN_MODEL_SAMPLES``-th, the first :data:`START_SAMPLES` and the last; intervals are halved until the spline through the kept
    samples reproduces ``smooth`` (the trajectory model) to a quarter of :data:`MOTION_SHARE` of the
    tolerance at every sample, in units of ``scale`` (the largest |dD/dt| / D).
    """
    n = t.size
    keep = np.zeros(n, dtype=bool)
    keep[[0, -1]] = True
    keep[::max(1, n // MIN_MODEL_SAMPLES)] = True
    # the run's first samples: the model starts from a quasi-steady state, and its drag changes fastest
    # while the wall's deflection settles (after a pull-off)
    keep[:START_SAMPLES] = True
    D, V = smooth(t), smooth.derivative()(t)
    rel = 0.5 * math.sqrt(tol)
    last = D[0]
    for j in range(1, n):
        # (where D changes by half of that per sample, as near contact, every sample)
        if abs(D[j] - last) > rel * min(D[j], last) or abs(D[j] - D[j - 1]) > 0.5 * rel * D[j]:
            keep[j] = True
            last = D[j]
    # gaps in time (left-out samples) keep their neighbours, so the bridge is the same
    gaps = np.flatnonzero(np.diff(t) > 1.5 * np.median(np.diff(t)))
    keep[gaps] = keep[gaps + 1] = True
    while True:
        bad = _deviation(CubicSpline(t[keep], D[keep]), t, D, V) > 0.25 * MOTION_SHARE * tol * scale
        if not bad.any():
            return np.flatnonzero(keep)
        edges, added = _bisect(t[keep], t, bad, 1)
        if not added:
            return np.flatnonzero(keep)
        keep[np.searchsorted(t, edges)] = True


def interpolation_error(ts, r):
    """A posteriori bound per interval on the error of interpolating ``r`` (PCHIP) between the points ``ts``.

    The odd points are left out and interpolated from the even ones at twice the spacing. PCHIP is
    at least second-order accurate (third-order on smooth monotone data), so that errs by 2^2 to 2^3 times
    what the full set errs; its error at the odd points near an interval, taken whole, bounds the full
    set's error there.

    Returns
    -------
    (m - 1,) array
        Bound on each interval ``(ts[i], ts[i + 1])`` (inf when there are fewer than 8 points).
    """
    m = ts.size
    if m < 8:
        return np.full(max(m - 1, 0), np.inf)
    even = np.arange(0, m, 2)
    if even[-1] != m - 1:
        even = np.append(even, m - 1)
    odd = np.setdiff1d(np.arange(m), even)
    e = np.zeros(m)
    e[odd] = np.abs(PchipInterpolator(ts[even], r[even])(ts[odd]) - r[odd])
    # interval i lies next to point i or i + 1, one of them odd (or it is the last): the largest error of the
    # odd points within NEIGHBOURS points of it, since a single one can be small by chance (a sign change)
    pad = np.concatenate([np.zeros(NEIGHBOURS), e, np.zeros(NEIGHBOURS)])
    return np.max([pad[j:j + m - 1] for j in range(2 * NEIGHBOURS + 2)], axis=0)


def soft_drag(curve, model, radius, valid, noise_se=(0.0, 0.0)):
    """Forward-model drag per sample, its error bound beyond the solver's, and run counts.

    Parameters
    ----------
    curve : ForceCurve
        With ``time`` and ``separation``.
    model : DragModel
        Liquid, wall, tolerance, window, gap offset, slip.
    radius : float
        Probe radius [m].
    valid : (n,) bool array
        Samples that get a drag.
    noise_se : (float, float)
        Standard errors of the smoothed separation [m] and of its derivative [m/s] from the deflection
        noise (0, 0: noise-free).

    Returns
    -------
    F : (n,) array
        Drag [N] (0 where not valid).
    extra_se : (n,) array
        Trajectory-model plus interpolation error bound [N] (see the module docstring).
    stats : dict
        ``model_samples``, ``model_runs``, ``model_steps``, ``model_rejected_steps``,
        ``trajectory_error`` and ``interpolation_error`` (largest, [N]), ``short_pieces`` (runs of
        samples between gaps too short to smooth: rigid closed form, error all of it).

    Notes
    -----
    Samples left out inside a segment (a jump) split it into pieces, each smoothed and run on its own.
    """
    t, D = curve["time"], curve["separation"] + model.gap_offset
    n = len(curve)
    F, extra = np.zeros(n), np.zeros(n)
    stats = {"model_samples": 0, "model_runs": 0, "model_steps": 0, "model_rejected_steps": 0,
             "trajectory_error": 0.0, "interpolation_error": 0.0, "short_pieces": 0}
    for seg, sl in curve.segment_slices().items():
        seg_idx = np.arange(sl.start, sl.stop)[valid[sl]]
        if seg_idx.size == 0:
            continue
        # samples left out inside a segment (a jump) split it: the smoothing must not run across the gap, and
        # the model starts afresh after it, as after a pull-off
        cut = np.flatnonzero(np.diff(t[seg_idx]) > 1.5 * float(np.median(np.diff(t[sl]))))
        for idx in np.split(seg_idx, cut + 1):
            if idx.size < max(2 * model.window + 1, 8):
                # too short to smooth and run: the rigid closed form, with the wall's possible change of
                # it (all of it) as its error
                V = np.gradient(D[idx], t[idx]) if idx.size > 1 else np.zeros(1)
                F[idx] = rigid_closed(D[idx], V, radius, model.viscosity, model.slip)
                extra[idx] = np.abs(F[idx])
                stats["short_pieces"] += 1
                continue
            F[idx], extra[idx] = _piece(t[idx], D[idx], model, radius, noise_se, stats)
    return F, extra, stats


def _piece(ts, Dr, model, radius, noise_se, stats):
    """Drag and error bound on one contiguous run of samples (``Dr``: raw gap)."""
    from ...scene import Fluid, MeasuredMotion, Scene, Sphere
    from ...solvers.time_domain import simulate

    c = 6.0 * math.pi * model.viscosity * radius ** 2
    w = min(model.window, ts.size - (1 - ts.size % 2))
    # the smoothed trajectory: the model differentiates it, noise would act as a drive; with the smoothed
    # derivative it is the data trajectory, as the rigid removal has it
    Ds = savgol_filter(Dr, w, 2, mode="interp")
    V = savgol_filter(Dr, w, 2, deriv=1, delta=float(np.mean(np.diff(ts))), mode="interp")
    floor = noise_se[1] / Ds + np.abs(V) * noise_se[0] / Ds ** 2
    smooth = trajectory_model(ts, Ds, V, model.tolerance, floor, model.window)
    # the data trajectory's own closed form: the model adds what the wall changes
    closed_all = rigid_closed(Ds, V, radius, model.viscosity, model.slip)
    if not np.ptp(smooth(ts)) > 0:  # no motion (a dwell): no drag beyond the closed form's
        return closed_all, np.zeros(ts.size)
    sub = model_subset(ts, smooth, model.tolerance, float(np.max(np.abs(V) / Ds)))
    for run in range(MAX_RUNS):
        heights = smooth(ts[sub])
        motion = MeasuredMotion(ts[sub], heights, interpolation="spline")
        scene = Scene(Sphere(radius), Fluid(model.viscosity), model.wall, motion=motion, surface_forces=(),
                      slip=model.slip)
        res = simulate(scene, tolerance=model.tolerance)
        stats["model_runs"] += 1
        stats["model_steps"] += res.stats.steps
        stats["model_rejected_steps"] += res.stats.rejected_steps
        Fm = np.asarray(res.force)
        # the wall's change of the drag: the model force minus the closed form of the very motion it ran on
        rest = Fm - rigid_closed(heights, motion.apex_velocity(ts[sub]), radius, model.viscosity, model.slip)
        per_interval = interpolation_error(ts[sub], rest)
        # the local bounds decide where to refine; the piece's largest is reported for every sample between
        # output times (a local one can miss by a fraction of the largest, measured on test functions), 0 at
        # the output times themselves
        interp = np.where(np.isin(np.arange(ts.size), sub), 0.0, float(per_interval.max()))
        over = (per_interval > INTERPOLATION_SHARE * model.tolerance * np.max(np.abs(Fm))) & (np.diff(sub) > 1)
        if not over.any() or run == MAX_RUNS - 1:
            break
        # too coarse for the model force there: the middle samples of those intervals, and run again
        sub = np.union1d(sub, (sub[:-1] + sub[1:])[over] // 2)
    rest_all = PchipInterpolator(ts[sub], rest)(ts)
    # the trajectory enters only through the wall's change of the drag (see the module docstring)
    Zm, Vm = motion.apex_height(ts), motion.apex_velocity(ts)
    closed_motion = np.abs(rigid_closed(Zm, Vm, radius, model.viscosity, model.slip))
    with np.errstate(divide="ignore", invalid="ignore"):
        soft = np.where(closed_motion > 0, np.abs(rest_all) / closed_motion, np.inf)
    dev = _drag_error(Zm, Vm, Ds, V)
    # within a window of either end of the piece the smoothing filter's end fit leaves a kink in the
    # smoothed samples: their trajectory is known only up to what two derivative estimates of them (the
    # filter's and the interpolant's) disagree by, and the model's response to it only up to the wall's
    # whole change of the drag; at the start, besides, the run starts from the quasi-steady state of poorly
    # determined end derivatives, and after a pull-off the wall's real state is unknown
    ends = np.zeros(ts.size, dtype=bool)
    ends[:max(START_SAMPLES, w)] = ends[-w:] = True
    dev[ends] += _deviation(CubicSpline(ts, Ds), ts[ends], Ds[ends], V[ends])
    trajectory = np.minimum(SENSITIVITY * soft, 2.0) * c * dev
    trajectory[ends] += np.abs(rest_all[ends])
    # (at the start twice: against a run started from slightly different end derivatives the error after
    # a pull-off reached 1.03 times the change plus the other terms)
    trajectory[:START_SAMPLES] += np.abs(rest_all[:START_SAMPLES])
    stats["model_samples"] += int(sub.size)
    stats["trajectory_error"] = max(stats["trajectory_error"], float(trajectory.max()))
    stats["interpolation_error"] = max(stats["interpolation_error"], float(interp.max()))
    return closed_all + rest_all, trajectory + interp
