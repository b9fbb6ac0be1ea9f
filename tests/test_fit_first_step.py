"""Levenberg-Marquardt's first step with model Jacobians: ``fit(..., first_step=...)``
(afm_ehd.analysis.fitting.jacobian.first_step_factor).

The hard case of issue 24 (a 100 nm layer, E = 1 MPa, nu = 0.4, 25 gaps x 3 frequencies, 1 % noise, fitted
from E = 0.7 MPa, nu = 0.35): the Gauss-Newton step from the start runs along the E-nu valley out of the
bounds (E -175 %, nu +0.57); with MINPACK's default step bound lmfit's transforms folded it to a trial at
E = 11 kPa, nu = 0.31, which makes the fit build a second set of grids (40 % of its time).
"""
import math
import warnings

import lmfit
import numpy as np
import pytest

from afm_ehd.analysis.fitting import GStarData, GStarModel, fit, guess_parameters, make_parameters
from afm_ehd.analysis.fitting.jacobian import FIRST_STEP, first_step_factor
from afm_ehd.analysis.fitting.scaling import Scaling

R, MU, L = 10e-6, 0.1, 100e-9
TRUTH = dict(viscosity=MU, E=1e6, nu=0.4, L=L, offset=0.0)


def thin_layer_table(seed=0):
    gaps, freqs = np.geomspace(5e-9, 50e-9, 25), np.array([30.0, 300.0, 3000.0])
    gap, fr = np.repeat(gaps, freqs.size), np.tile(freqs, gaps.size)
    one = np.ones(gap.size)
    gs, gl = GStarModel(R, "layer").predict(TRUTH, GStarData(gap, fr, one, one, one, one))
    err = 0.01 * np.hypot(gs, gl)
    rng = np.random.default_rng(seed)
    return GStarData(gap, fr, gs + err * rng.standard_normal(gs.size), gl + err * rng.standard_normal(gl.size),
                     err, err)


def start(data, model):
    params = guess_parameters(data, model=model, vary=("E", "nu", "offset"), values={"L": L, "viscosity": MU,
                                                                                    "E": 0.7e6})
    params["nu"].value = 0.35
    return params


def test_thin_layer_fit_keeps_its_first_trial_in_range_and_builds_no_second_grid():
    data = thin_layer_table()
    model = GStarModel(R, "layer")
    trials = []
    inner = model.predict

    def predict(values, d):
        trials.append(dict(values))
        return inner(values, d)

    model.predict = predict
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(data, start(data, model), model=model, first_step=FIRST_STEP)
    groups = len(model._plan(data)[1])
    # one grid per gap group, built at the start (with MINPACK's default bound: 2 more, for the far trial)
    assert model.cache.stats["grid_builds"] == groups
    assert min(t["E"] for t in trials) > 0.5e6  # was 10.9 kPa
    assert res.jacobian == "model" and res.result.success
    # the minimum the fit finds is the data's (the fit's SE: E 5.9e4 Pa, nu 0.0078)
    assert abs(res.values["E"] - TRUTH["E"]) < 3 * res.stderr["E"]
    assert abs(res.values["nu"] - TRUTH["nu"]) < 3 * res.stderr["nu"]


def test_first_step_factor_sets_minpacks_first_radius_and_only_where_the_step_leaves_a_bound():
    # a linear model r = J u - b in scaled units, exact Gauss-Newton step u* = J^+ b
    J = np.array([[1.0, 0.5], [0.2, 2.0], [0.3, 0.1]])
    b = np.array([0.4, 1.0, 0.2])
    step = np.linalg.lstsq(J, b, rcond=None)[0]  # from u = (1, 1)
    inside = make_parameters(E=dict(value=1e6, min=10.0, max=1e12), psi=dict(value=0.05, min=-5.0, max=5.0))
    r0 = J @ np.ones(2) - (J @ (np.ones(2) + step))  # so that the Gauss-Newton step from the start is `step`
    sc = Scaling(inside)
    JSI = J / np.array([sc.scale_of("E"), sc.scale_of("psi")])[None, :]
    assert first_step_factor(sc, JSI, r0) is None  # the step stays inside: MINPACK's default
    # psi's upper bound halfway to where the step ends: the bound applies
    tight = make_parameters(E=dict(value=1e6, min=10.0, max=1e12), psi=dict(value=0.05, min=-5.0,
                                                                           max=(1.0 + 0.5 * step[1]) * 0.05))
    assert step[1] > 0
    sc = Scaling(tight)
    factor = first_step_factor(sc, JSI, r0)
    # MINPACK's first radius factor * ||D x0||, D the column norms in lmfit's internal variables
    x0, grad = [], []
    for n in ("E", "psi"):
        p = sc.internal[n]
        q = lmfit.Parameter(n, value=p.value, min=p.min, max=p.max)
        t = q.setup_bounds()
        x0.append(t)
        grad.append(q.scale_gradient(t) * sc.scale_of(n))
    d = np.linalg.norm(JSI * np.array(grad)[None, :], axis=0)
    assert factor * np.linalg.norm(d * np.array(x0)) == pytest.approx(FIRST_STEP * np.linalg.norm(r0), rel=1e-12)
    assert first_step_factor(sc, JSI, np.zeros(3)) is None  # no residual: nothing to bound by


@pytest.mark.slow
def test_without_first_step_or_with_a_factor_the_far_trial_comes_back():
    """The default (MINPACK's bound) and a factor passed with first_step (it wins): the far trial and its grids,
    the failure first_step is for."""
    data = thin_layer_table()
    for kws in ({}, {"first_step": FIRST_STEP, "factor": 100.0}):
        model = GStarModel(R, "layer")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = fit(data, start(data, model), model=model, **kws)
        assert res.result.call_kws["factor"] == 100.0
        assert model.cache.stats["grid_builds"] > len(model._plan(data)[1])
        assert math.isfinite(res.values["E"])


@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan, "0.5", True])
def test_first_step_must_be_a_positive_number(bad):
    data = GStarData(np.array([5e-9, 1e-8, 2e-8]), np.full(3, 300.0), np.ones(3), np.ones(3), np.ones(3),
                     np.ones(3))
    model = GStarModel(R, "half_space")
    params = make_parameters(E=dict(value=1e6), nu=dict(value=0.45, vary=False), viscosity=dict(value=MU, vary=False),
                             offset=dict(value=0.0, vary=False))
    with pytest.raises(ValueError, match="first_step must be a finite number > 0"):
        fit(data, params, model=model, first_step=bad)
