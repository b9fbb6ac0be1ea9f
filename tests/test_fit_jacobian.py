"""Exact Jacobians of the G* model, their use in fit(), a G* model smooth in nu, and scaled vs absolute errors."""
import math

import lmfit
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import FitModel, GStarData, GStarModel, fit, make_parameters, Dataset
from afm_ehd.analysis.fitting.jacobian import make_dfun, si_jacobian, tied_derivatives
from afm_ehd.analysis.fitting.scaling import Scaling
from afm_ehd.numerics.deflection import fixed_series_panels
from afm_ehd.numerics.grid import RadialGrid

R, MU = 10e-6, 0.1


def blank(gaps, freqs):
    gap, fr = np.repeat(gaps, len(freqs)), np.tile(freqs, len(gaps))
    one = np.ones(gap.size)
    return GStarData(gap, fr, one, one, one, one)


def synthetic(model, values, gaps, freqs, rel=0.01, seed=None):
    gs, gl = model.predict(values, blank(gaps, freqs))
    err = rel * np.hypot(gs, gl)
    if seed is not None:
        rng = np.random.default_rng(seed)
        gs, gl = gs + err * rng.standard_normal(gs.size), gl + err * rng.standard_normal(gl.size)
    return GStarData(np.repeat(gaps, len(freqs)), np.tile(freqs, len(gaps)), gs, gl, err, err)


GAPS = np.geomspace(5e-9, 40e-9, 6)
FREQS = np.array([300.0, 3000.0])


LAYER = dict(viscosity=MU, E=1e6, nu=0.4, L=100e-9, offset=1e-9)


@pytest.mark.parametrize("wall,values,names,loose", [
    ("layer", LAYER, ("viscosity", "E", "nu", "offset"), {}),
    pytest.param("layer", LAYER, ("L",), {"L": 3e-5}, marks=pytest.mark.slow),
    ("half_space", dict(viscosity=MU, E=1e6, nu=0.45, offset=1e-9), ("viscosity", "E", "nu", "offset"), {}),
])
def test_jacobian_matches_converged_differences(wall, values, names, loose):
    """A step sweep of central differences (h = 1e-2, 1e-3, 1e-4 of the value; of 0.1 for nu) converges
    onto the exact Jacobian: the error falls as h^2 (~1e-5, 1e-7) to a round-off plateau (1e-9..1e-8).

    L's differences also see the grid move with L (its outer radius follows the thickness), which the
    fixed-grid tangent leaves out: a discretisation-sized 6e-6 plateau (the same from h = 1e-3 to 1e-6),
    allowed 3e-5 (one step: each L builds new grids).
    """
    model = GStarModel(R, wall)
    data = synthetic(model, values, GAPS[:4], FREQS[1:])
    names = list(names)
    J = model.jacobian(values, data, names)
    assert J.shape == (2 * data.size, len(names))

    def central(n, h):
        step = h * (0.1 if n == "nu" else abs(values[n]))
        up, down = dict(values), dict(values)
        up[n] += step
        down[n] -= step
        return (model.residual(up, data) - model.residual(down, data)) / (2 * step)

    for j, n in enumerate(names):
        def err(v):
            return np.linalg.norm(v - J[:, j]) / np.linalg.norm(J[:, j])
        if n in loose:
            assert err(central(n, 1e-3)) < loose[n], n
            continue
        errs = [err(central(n, h)) for h in (1e-2, 1e-3, 1e-4)]
        # h^2 convergence over the first decade, then a round-off plateau far below any use
        # (or already at the plateau at the largest step, where the residual is nearly linear in theta)
        assert (errs[0] > 30.0 * errs[1] or errs[0] < 1e-8) and min(errs) < 5e-8, (n, errs)


def test_jacobian_declines_what_it_cannot_differentiate():
    model = GStarModel(R, "half_space", surface_forces=("van_der_waals",))
    values = dict(viscosity=MU, E=1e6, nu=0.45, A=1e-20, offset=0.0)
    assert model.jacobian(values, blank(GAPS[:2], FREQS[:1]), ["E"]) is None


def test_layer_model_is_smooth_in_nu(monkeypatch):
    """One series/Hankel split for every nu: judged per nu, a panel of the 5 nm grid flips at nu = 0.3695
    (100 nm layer) and G* jumps there by ~6e-3 of |G*| (shown by the control with the old per-nu split);
    with the fixed split the third differences over the scan are those of a smooth function (~1e-9)."""
    from afm_ehd.analysis.fitting.cache import OperatorCache

    data = blank(np.geomspace(5e-9, 12e-9, 3), np.array([3000.0]))
    base = dict(viscosity=MU, E=1e6, L=100e-9, offset=0.0)
    nus = np.linspace(0.3685, 0.3705, 5)

    def third(model):
        def g(nu):
            gs, gl = model.predict({**base, "nu": nu}, data)
            return np.concatenate([gs, gl]) / np.concatenate([np.hypot(gs, gl)] * 2)
        return np.abs(np.diff(np.array([g(x) for x in nus]), 3, axis=0)).max()

    assert third(GStarModel(R, "layer")) < 1e-7
    monkeypatch.setattr(OperatorCache, "_series", staticmethod(lambda wall, grid, parts: None))
    assert third(GStarModel(R, "layer")) > 1e-3


def test_fixed_series_panels_do_not_depend_on_nu_and_hold_strictly():
    grid = RadialGrid.stretched(np.sqrt(2 * R * 3.5e-9), 40e-6, kind="lobatto", order=6, core_panel=0.75,
                                growth=2.0)
    mask = fixed_series_panels(grid, 100e-9)
    assert mask.dtype == bool and mask.size == grid.n_panels and 0 < mask.sum() < grid.n_panels
    # where it keeps the series, the series holds to 1e-6 at every nu (the per-nu test allowed 1e-3)
    from afm_ehd.physics.elasticity import layer_compliance, layer_compliance_series
    k = np.pi * (grid.order - 1) / grid.panel_lengths[mask]
    for nu in (0.0, 0.25, 0.37, 0.5):
        c = layer_compliance_series(1e6, nu, 100e-9, 6)
        exact = layer_compliance(k, 1e6, nu, 100e-9)
        assert np.all(np.abs(np.polyval(c[::-1], k * k) - exact) <= 1e-6 * exact)


# -- fit() with model Jacobians ----------------------------------------------------------------

class NoJacobian(GStarModel):
    """The G* model without its hook: today's finite-difference path."""

    jacobian = None


def _hs_params(E=0.7e6):
    return make_parameters(E=dict(value=E), nu=dict(value=0.45, vary=False), viscosity=dict(value=MU, vary=False),
                           offset=dict(value=0.0, min=-4e-9, max=20e-9))


def test_fit_uses_the_model_jacobian_and_agrees_with_differences():
    truth = dict(viscosity=MU, E=1e6, nu=0.45, offset=1e-9)
    data = synthetic(GStarModel(R, "half_space"), truth, GAPS, FREQS, seed=3)
    exact = fit(data, _hs_params(), model=GStarModel(R, "half_space"))
    fd = fit(data, _hs_params(), model=NoJacobian(R, "half_space"))
    assert exact.jacobian == "model" and fd.jacobian == "finite differences"
    for n in ("E", "offset"):
        assert abs(exact.values[n] - fd.values[n]) < 1e-3 * exact.stderr[n]
        # the exact covariance is the one of the converged central differences of the analysis; lmfit's own
        # forward differences (epsfcn 1e-10, taken one iterate before the end) are 0.15 % off here
        assert exact.stderr[n] == pytest.approx(fd.identifiability.stderr[n], rel=1e-5)
        assert exact.identifiability.stderr[n] == pytest.approx(fd.identifiability.stderr[n], rel=1e-5)
        assert exact.stderr[n] == pytest.approx(fd.stderr[n], rel=1e-2)
    assert exact.nfev < fd.nfev
    # lmfit's finite-difference step no longer matters
    other = fit(data, _hs_params(), model=GStarModel(R, "half_space"), epsfcn=1e-4)
    assert other.stderr["E"] == pytest.approx(exact.stderr["E"], rel=1e-8)
    # col_deriv (the transposed layout) is handled
    cd = fit(data, _hs_params(), model=GStarModel(R, "half_space"), col_deriv=True)
    assert cd.values["E"] == pytest.approx(exact.values["E"], rel=1e-10)
    # other methods keep lmfit's own derivatives
    assert fit(data, _hs_params(), model=GStarModel(R, "half_space"), method="least_squares").jacobian == \
        "finite differences"


def test_dfun_chain_rule_through_scaling_and_ties():
    """A global fit with a shared E, one tied offset and a fixed viscosity: the Dfun columns equal central
    differences of the minimiser's own (internal, scaled) residual."""
    m = GStarModel(R, "half_space")
    truth = dict(viscosity=MU, E=1e6, nu=0.45, offset=1e-9)
    sets = [Dataset(synthetic(m, truth, GAPS[:3], FREQS[:1], seed=1), m, "a"),
            Dataset(synthetic(m, truth, GAPS[2:5], FREQS[1:], seed=2), m, "b")]
    params = make_parameters(E=dict(value=0.8e6), nu=dict(value=0.45), viscosity=dict(value=MU, vary=False),
                             offset_a=dict(value=0.5e-9, min=-4e-9, max=20e-9))
    params.add("offset_b", expr="2 * offset_a")
    scaling = Scaling(params)
    sizes = [2 * ds.data.size for ds in sets]
    free = [n for n, p in scaling.internal.items() if p.vary]
    assert free == ["E", "nu", "offset_a"]
    dfun = make_dfun(sets, scaling, free, sizes)

    def internal_residual(u):
        si = scaling.to_si(u)
        return np.concatenate([ds.model.residual({b: si[g] for b, g in ds.mapping().items()}, ds.data)
                               for ds in sets])

    u0 = {n: p.value for n, p in scaling.internal.items()}
    J = dfun(scaling.internal)
    for j, n in enumerate(free):
        h = 1e-5 * max(abs(u0[n]), 1.0)
        up, down = dict(u0), dict(u0)
        up[n] += h
        down[n] -= h
        fd = (internal_residual(up) - internal_residual(down)) / (2 * h)
        assert np.linalg.norm(fd - J[:, j]) <= 1e-6 * np.linalg.norm(J[:, j]), n
    assert tied_derivatives(scaling, u0, free) == {"offset_b": {"offset_a": pytest.approx(2.0, rel=1e-9)}}
    assert np.array_equal(make_dfun(sets, scaling, free, sizes, col_deriv=True)(scaling.internal), J.T)


# -- scaled or absolute errors -------------------------------------------------------------------

class Linear(FitModel):
    """y = A * 1e20 * x + offset * 1e9: linear in its parameters, so the covariance is closed form."""

    nuisance = ("offset",)

    def parameter_names(self):
        return ("A", "offset")

    def residual(self, values, data):
        x, y, e = data
        return (values["A"] * 1e20 * x + values["offset"] * 1e9 - y) / e

    def jacobian(self, values, data, names):
        x, y, e = data
        cols = {"A": 1e20 * x / e, "offset": 1e9 / e}
        return np.column_stack([cols[n] for n in names])


@pytest.mark.parametrize("model", [Linear(), type("LinearFD", (Linear,), {"jacobian": None})()])
def test_scale_covar_scaled_and_absolute_closed_form(model):
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 5.0, 40)
    e = np.full(x.size, 0.3)
    data = (x, 2.0 * x + 0.5 + 2.0 * e * rng.standard_normal(x.size), e)  # errors understated by 2x
    X = np.column_stack([1e20 * x / e, 1e9 / e])
    cov_abs = np.linalg.inv(X.T @ X)  # [A, offset] in SI
    for scale in (True, False):
        params = make_parameters(A=dict(value=1e-20), offset=dict(value=0.0, min=-5e-9, max=5e-9))
        res = fit(data, params, model=model, scale_covar=scale)
        redchi = res.chisqr / (x.size - 2)
        cov = cov_abs * (redchi if scale else 1.0)
        assert res.scale_covar is scale
        assert redchi == pytest.approx(res.redchi) and redchi > 2.0
        for i, n in enumerate(("A", "offset")):
            assert res.stderr[n] == pytest.approx(math.sqrt(cov[i, i]), rel=1e-6)
            assert res.identifiability.stderr[n] == pytest.approx(math.sqrt(cov[i, i]), rel=1e-5)


def test_scale_covar_on_gstar_pulls():
    """G*: absolute errors are the scaled ones over sqrt(redchi), from lmfit and from the analysis."""
    truth = dict(viscosity=MU, E=1e6, nu=0.45, offset=1e-9)
    data = synthetic(GStarModel(R, "half_space"), truth, GAPS, FREQS, seed=5)
    scaled = fit(data, _hs_params(), model=GStarModel(R, "half_space"))
    absolute = fit(data, _hs_params(), model=GStarModel(R, "half_space"), scale_covar=False)
    assert scaled.scale_covar and not absolute.scale_covar
    f = math.sqrt(scaled.redchi)
    for n in ("E", "offset"):
        assert absolute.stderr[n] == pytest.approx(scaled.stderr[n] / f, rel=1e-6)
        assert absolute.identifiability.stderr[n] == pytest.approx(scaled.identifiability.stderr[n] / f, rel=1e-6)


# -- the minimiser's own evaluations reused (issue 29) ------------------------------------------------------

def _counting_law_fit(monkeypatch=None, **kw):
    """A 4-parameter DLVO force-law fit (no model Jacobian) whose model records every point it runs at."""
    import warnings

    from afm_ehd.analysis.fitting import ForceLawModel, guess_parameters
    from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force

    D = np.linspace(2e-9, 60e-9, 60)
    F = dlvo_force(D, 2.5e-6, 1e-20, 0.04, 10e-9, 1e-9)
    se = 0.02 * np.abs(F) + 2e-12
    data = StaticForceLaw(D, F + se * np.random.default_rng(4).standard_normal(D.size), se, "binned", 2.5e-6)
    model = ForceLawModel(("van_der_waals", "double_layer"))
    points = []
    inner = model.residual

    def counted(values, data):
        points.append(tuple(sorted(values.items())))
        return inner(values, data)

    model.residual = counted
    params = guess_parameters(data, model=model, vary=("A", "psi", "debye_length", "offset"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(data, params, model=model, **kw)
    return res, points


def test_no_point_is_run_twice():
    """lmfit re-evaluates its best point and fit() checks it once more: both answered from the log."""
    res, points = _counting_law_fit(identifiability=False)
    assert len(points) == len(set(points)) and res.result.success


def test_identifiability_reuses_the_jacobian_at_the_solution(monkeypatch):
    """least_squares takes its last forward-difference Jacobian at the solution: the identifiability analysis
    and run the model not once more; standard errors and verdicts
    as with the analysis' own central differences, to far within 0.05 SE."""
    import sys

    with_ident, points = _counting_law_fit(method="least_squares")
    without, points0 = _counting_law_fit(method="least_squares", identifiability=False)
    assert len(points) == len(points0)  # the analysis costs no model run
    fitmod = sys.modules["afm_ehd.analysis.fitting.fit"]
    monkeypatch.setattr(fitmod, "_reused_jacobian", lambda *a: None)
    central, points1 = _counting_law_fit(method="least_squares")
    assert len(points1) == len(points) + 2 * 4  # the central differences at the solution
    a, b = with_ident.identifiability, central.identifiability
    assert a.undetermined == b.undetermined and a.rank == b.rank and a.determined == b.determined
    for n in a.names:
        assert with_ident.values[n] == central.values[n]
        assert abs(a.stderr[n] - b.stderr[n]) < 0.05 * b.stderr[n]
        assert abs(with_ident.stderr[n] - central.stderr[n]) < 0.05 * central.stderr[n]


def test_leastsq_jacobian_one_iterate_before_the_end_is_not_reused(monkeypatch):
    """Levenberg-Marquardt's last Jacobian is at the previous iterate (unless its last step was rejected):
    not the solution, so the analysis takes its own differences there."""
    from afm_ehd.analysis.fitting.jacobian import EvaluationLog

    seen = []
    inner = EvaluationLog.forward_jacobian

    def spy(self):
        got = inner(self)
        seen.append(got)
        return got

    monkeypatch.setattr(EvaluationLog, "forward_jacobian", spy)
    res, points = _counting_law_fit()
    point, _ = seen[-1]
    best = res.values
    assert any(point[n] != best[n] for n in res.identifiability.names)  # these data end on an accepted step
    _, points0 = _counting_law_fit(identifiability=False)
    assert len(points) == len(points0) + 2 * 4  # the analysis's central differences


def test_kept_result_holds_no_evaluation_log():
    """The log lives for the fit only: a FitResult (a force map keeps thousands) holds no residuals through
    its minimiser's residual function, which still evaluates (conf_interval, emcee)."""
    from afm_ehd.analysis.fitting.jacobian import EvaluationLog

    res, points = _counting_law_fit()
    cells = [c.cell_contents for c in res.minimizer.userfcn.__closure__ or ()]
    assert not any(isinstance(c, EvaluationLog) for c in cells)
    n = len(points)
    r = res.minimizer.userfcn(res._internal.params)
    assert len(points) == n + 1 and np.all(np.isfinite(r))


def test_jacobian_after_a_prediction_at_the_same_point_reuses_its_factorised_systems(monkeypatch):
    """predict keeps each gap's LU factors; the Jacobian at the same parameter vector and data takes them (no
    factorisation of its own) and agrees with a fresh model's to rounding; a prediction elsewhere is not reused."""
    from afm_ehd.analysis.fitting import gstar

    model = GStarModel(R, "layer")
    data = synthetic(model, LAYER, GAPS[:4], FREQS)
    names = ["viscosity", "E", "nu", "offset"]
    fresh = GStarModel(R, "layer").jacobian(LAYER, data, names)
    passed = []
    inner = gstar.linear_response_tangent_on

    def spy(*args, systems=None, **kws):
        passed.append(systems is not None)
        return inner(*args, systems=systems, **kws)

    monkeypatch.setattr(gstar, "linear_response_tangent_on", spy)
    model.predict(LAYER, data)
    J = model.jacobian(LAYER, data, names)
    assert passed and all(passed)
    np.testing.assert_allclose(J, fresh, rtol=1e-12, atol=0.0)
    passed.clear()
    model.predict({**LAYER, "E": 1.1e6}, data)  # the last prediction is at another point: nothing to reuse
    np.testing.assert_allclose(model.jacobian(LAYER, data, names), fresh, rtol=1e-12, atol=0.0)
    assert passed and not any(passed)


def test_linear_response_on_keep_gives_the_same_stiffness_and_refuses_surface_forces():
    from afm_ehd.analysis.fitting.cache import OperatorCache
    from afm_ehd.solvers.linear_response import linear_response_on

    probe, fluid, wall = ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(1e6, 0.4, 100e-9)
    disc = OperatorCache({"order": 6, "core_panel": 0.75, "growth": 2.0}, 0.5).discretisation(
        R, MU, wall, 5e-9, 60e-9)
    gaps = GAPS[:4]
    plain = linear_response_on(disc, probe, fluid, wall, gaps, FREQS, frame=False)
    kept = []
    with_keep = linear_response_on(disc, probe, fluid, wall, gaps, FREQS, frame=False, keep=kept)
    assert len(kept) == gaps.size and sorted(s.gap for s in kept) == sorted(gaps)
    for a, b in zip(plain, with_keep):
        np.testing.assert_allclose(b, a, rtol=1e-14, atol=0.0)
    with pytest.raises(ValueError, match="keep="):
        linear_response_on(disc, probe, fluid, wall, gaps, FREQS, [ae.VanDerWaals(1e-20)], frame=False, keep=[])
