"""Soft-wall drag removal: the trajectory model, the model's output subset, the interpolation bound, and the
returned drag against the same model run densely at a tighter tolerance (within the reported model error)."""
import functools
import warnings

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.signal import savgol_filter

import afm_ehd
from afm_ehd.analysis.forcecurves import DragModel, preprocess, remove_drag
from afm_ehd.analysis.forcecurves import soft_drag as sd
from afm_ehd.scene import Fluid, Scene, Sphere
from reference_curves import Truth, noisy_curve

TRUTH = Truth()


def approach_segment(truth=TRUTH, **noise):
    """(t, D_smoothed, V_smoothed, D_raw) of the approach above 3 nm, as the drag removal smooths them."""
    c, _ = noisy_curve(truth, 0, **noise)
    p = preprocess(c)
    sl = p.segment_slices()["approach"]
    t, D = p["time"][sl], p["separation"][sl] + truth.core
    ok = D > 3e-9
    t, D = t[ok], D[ok]
    Ds = savgol_filter(D, 15, 2, mode="interp")
    V = savgol_filter(D, 15, 2, deriv=1, delta=float(np.mean(np.diff(t))), mode="interp")
    return t, Ds, V, D


def test_trajectory_model_follows_clean_data_and_averages_noise():
    tol = 1e-3
    t, Ds, V, _ = approach_segment(white=1e-13, coloured=0.0)
    smooth = sd.trajectory_model(t, Ds, V, tol)
    dev = sd._deviation(smooth, t, Ds, V)
    scale = np.max(np.abs(V) / Ds)
    # within the motion share away from the last few samples (where the smoothed D and V disagree with any
    # smooth trajectory); few knots, so the model's steps are not set by the sampling
    assert np.quantile(dev, 0.98) <= sd.MOTION_SHARE * tol * scale
    assert smooth.t.size - 8 < 0.02 * t.size
    # noisy data (0.07 nm deflection noise): as few knots, and the deviation is the noise, not a bias:
    # its mean over the segment is near zero
    tn, Dn, Vn, _ = approach_segment()
    noisy = sd.trajectory_model(tn, Dn, Vn, tol, floor=np.full(tn.size, 2e-7) / Dn)
    assert noisy.t.size - 8 < 0.02 * tn.size
    resid = noisy.derivative()(tn) - Vn
    assert abs(resid.mean()) < 0.1 * resid.std()


def test_model_subset_reproduces_the_trajectory_model():
    tol = 1e-3
    t, Ds, V, _ = approach_segment(white=1e-13, coloured=0.0)
    smooth = sd.trajectory_model(t, Ds, V, tol)
    scale = float(np.max(np.abs(V) / Ds))
    sub = sd.model_subset(t, smooth, tol, scale)
    assert sub[0] == 0 and sub[-1] == t.size - 1 and sub.size < 0.15 * t.size
    dev = sd._deviation(CubicSpline(t[sub], smooth(t[sub])), t, smooth(t), smooth.derivative()(t))
    assert dev.max() <= 0.25 * sd.MOTION_SHARE * tol * scale
    # near contact, where the drag changes fastest, D changes by ~1.5 % per sample: at least every other
    # sample is an output time (sqrt(tol) / 2 = 1.6 % of D between them)
    near = sub[Ds[sub] < 5e-9]
    assert near.size > 10 and np.diff(near).max() <= 2


@pytest.mark.parametrize("f", [lambda t: 1.0 / (1.02 - t) ** 2, lambda t: np.exp(5 * t), lambda t: -np.log(1.01 - t)],
                         ids=["drag-like", "exp", "log"])
def test_interpolation_error_bound(f):
    """The largest a posteriori bound is at least the true largest error, and falls as the points get denser."""
    t_all = np.linspace(0.0, 1.0, 20001)
    bounds = []
    for n in (41, 161, 641):
        ts = np.linspace(0.0, 1.0, n)
        bound = sd.interpolation_error(ts, f(ts))
        true = np.max(np.abs(PchipInterpolator(ts, f(ts))(t_all) - f(t_all)))
        assert bound.max() >= true
        bounds.append(bound.max())
    assert bounds[0] > 8 * bounds[2]
    assert np.all(np.isinf(sd.interpolation_error(np.linspace(0, 1, 7), np.ones(7))))


@functools.lru_cache(maxsize=None)
def soft_drag_of(truth, wall, noise: tuple):
    """(preprocessed curve, valid samples, model, drag, its extra error, stats) of seed 0's curve on ``wall``,
    computed once: the reference check and the split-segment test share the short curve's (read only)."""
    c, _ = noisy_curve(truth, 0, **dict(noise))
    p = preprocess(c)
    common = {"gap_offset": truth.core, "min_separation": 2e-9}
    valid = remove_drag(p, DragModel(truth.viscosity, **common))["drag_valid"] > 0.5
    model = DragModel(truth.viscosity, wall=wall, **common)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", afm_ehd.ModelValidityWarning)
        F, extra, stats = sd.soft_drag(p, model, truth.radius, valid)
    return p, valid, model, F, extra, stats


def _reference_check(truth, wall, ref_tol, noise):
    """Largest |returned - reference| / (model_se + ref_tol max |F|) per segment.

    The reference runs the same model at ``ref_tol`` on a dense trajectory of the smoothed samples, a
    least-squares cubic spline with a knot every 4 samples, output at every sample (a C2 spline through
    all smoothed samples is no reference: it turns the kink the smoothing filter's end fit leaves half a
    window from each end into a velocity wiggle, which the soft wall answers). The two take the rigid
    closed form from different derivative estimates of the same samples (the data's own ambiguity, the
    same as for a rigid wall), so what is compared is the model's change over that closed form."""
    from scipy.interpolate import make_lsq_spline

    p, valid, model, F, extra, stats = soft_drag_of(truth, wall, tuple(sorted(noise.items())))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", afm_ehd.ModelValidityWarning)
        M = np.abs(F).max()
        model_se = model.tolerance * M + extra
        t, D = p["time"], p["separation"] + truth.core
        worst = {}
        for seg, sl in p.segment_slices().items():
            idx = np.arange(sl.start, sl.stop)[valid[sl]]
            ts, Ds = t[idx], savgol_filter(D[idx], 15, 2, mode="interp")
            V = savgol_filter(D[idx], 15, 2, deriv=1, delta=float(np.mean(np.diff(ts))), mode="interp")
            h = make_lsq_spline(ts, Ds, np.r_[[ts[0]] * 4, ts[4:-4:4], [ts[-1]] * 4], k=3)(ts)
            ref = afm_ehd.simulate(Scene(Sphere(truth.radius), Fluid(truth.viscosity), wall,
                                         motion=afm_ehd.MeasuredMotion(ts, h, interpolation="spline"),
                                         surface_forces=()), tolerance=ref_tol)
            closed_ref = sd.rigid_closed(h, CubicSpline(ts, h).derivative()(ts), truth.radius, truth.viscosity)
            rest_ref = ref.force - closed_ref
            rest = F[idx] - sd.rigid_closed(Ds, V, truth.radius, truth.viscosity)
            worst[seg] = float(np.max(np.abs(rest - rest_ref) / (model_se[idx] + ref_tol * M)))
            # the wall matters here: the reference's drag is >10 % below the rigid one near contact (0.86 on the
            # 1 MPa layer, 0.55 on the 100 kPa half-space)
            if seg == "approach":
                assert np.min(ref.force / closed_ref) < 0.9
    return worst, stats


def test_soft_drag_agrees_with_a_dense_reference_within_its_model_error():
    """A short curve (100 nm of approach at 25 kHz) on a 100 kPa half-space, reference at tolerance 1e-4."""
    worst, stats = _reference_check(Truth(far=100e-9, rate=25e3), afm_ehd.ElasticHalfSpace(1e5, 0.5), 1e-4,
                                    {"white": 1e-13, "coloured": 0.0})
    assert max(worst.values()) <= 1.0, worst
    assert stats["model_runs"] <= 4


@pytest.mark.slow  # about 80 s of CPU per wall (the references at 1e-5 take ~30 000 steps)
@pytest.mark.parametrize("wall", [afm_ehd.ElasticHalfSpace(1e5, 0.5), afm_ehd.ElasticLayer(1e6, 0.5, 5e-6)],
                         ids=["half-space-100kPa", "layer-5um-1MPa"])
def test_soft_drag_of_the_benchmark_curve_agrees_with_the_reference(wall):
    worst, _ = _reference_check(TRUTH, wall, 1e-5, {"white": 1e-13, "coloured": 0.0})
    assert max(worst.values()) <= 1.0, worst


def test_samples_left_out_inside_a_segment_split_it():
    """A gap inside a segment (a jump left out) splits it: each piece is smoothed and run on its own, a piece
    too short to smooth gets the rigid closed form with all of it as its error; nothing runs across the gap."""
    tr = Truth(far=100e-9, rate=25e3)
    p, valid, model, F0, extra0, stats0 = soft_drag_of(tr, afm_ehd.ElasticHalfSpace(1e5, 0.5),
                                                       (("coloured", 0.0), ("white", 1e-13)))
    sl = p.segment_slices()["approach"]
    gap = np.zeros(len(p), dtype=bool)
    gap[sl.start + 200:sl.start + 220] = True  # 20 samples out, then 10 valid ones, then 20 out again
    gap[sl.start + 230:sl.start + 250] = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", afm_ehd.ModelValidityWarning)
        F, extra, stats = sd.soft_drag(p, model, tr.radius, valid & ~gap)
    assert stats["short_pieces"] == 1 and stats["model_runs"] == stats0["model_runs"] + 1
    short = np.arange(sl.start + 220, sl.start + 230)
    assert np.all(extra[short] == np.abs(F[short])) and np.all(F[gap] == 0.0)
    # away from the gap's new piece starts, the drag is the uncut one's within the reported errors
    M = np.abs(F0).max()
    far = valid & ~gap
    far[sl.start + 180:sl.start + 250 + sd.START_SAMPLES] = False
    assert np.all(np.abs(F - F0)[far] <= (2 * model.tolerance * M + extra + extra0)[far])
