"""Fitting layer: the G* model against linear_response, operator reuse, recovery with honest
error bars, identifiability of E and nu, global fits and bad input."""
import functools
import math
import sys
import warnings

import lmfit
import numpy as np
import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import (Dataset, FitModel, FitModelError, GStarData, GStarModel,
                                      IdentifiabilityWarning, ImplausibleUnitsWarning, MODELS, fit,
                                      guess_parameters, load_fit, make_parameters, register_model,
                                      sizing_distance)
from afm_ehd.solvers._setup import discretise
from afm_ehd.solvers.linear_response import linear_response_on, weak_coupling_distance

R, MU = 10e-6, 0.1


@functools.lru_cache(maxsize=None)
def _truth(wall, gaps: tuple, freqs: tuple, forces: tuple):
    """The noise-free linear_response table, computed once per case (the coverage trials and most tests share
    the half-space one: 30 identical runs before)."""
    return ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, np.array(gaps), list(freqs), forces)


def table(wall, gaps, freqs, *, rel=0.01, seed=None, offset=0.0, forces=()):
    """Synthetic G* table of ``wall`` at true gaps ``gaps``, recorded as ``gaps - offset``, with noise."""
    df = _truth(wall, tuple(np.asarray(gaps, dtype=float).tolist()), tuple(float(f) for f in freqs), tuple(forces))
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    err = rel * mag
    gs, gl = df.G_storage.to_numpy().copy(), df.G_loss.to_numpy().copy()
    if seed is not None:
        rng = np.random.default_rng(seed)
        gs += err * rng.standard_normal(mag.size)
        gl += err * rng.standard_normal(mag.size)
    return GStarData(df.gap.to_numpy() - offset, df.frequency.to_numpy().copy(), gs, gl, err, err)


HS = ae.ElasticHalfSpace(1e6, 0.45)
GAPS = np.geomspace(5e-9, 50e-9, 10)
FREQS = [100.0, 3e3]


# -- the hook and the model ----------------------------------------------------------------

def test_linear_response_on_reproduces_linear_response():
    lay = HS
    probe, fluid = ae.Sphere(R), ae.Fluid(MU)
    gaps = np.geomspace(5e-9, 15e-9, 6)
    ref = ae.linear_response(probe, fluid, lay, gaps, FREQS)
    d_c = weak_coupling_distance(probe, fluid, lay, max(FREQS))
    disc = discretise(probe, fluid, lay, gaps.min(), max(gaps.max(), d_c), "fast", 0.5)
    out = linear_response_on(disc, probe, fluid, lay, gaps, FREQS)
    for c in ("G_storage", "G_loss"):
        np.testing.assert_allclose(out[c], ref[c], rtol=1e-12)
    with pytest.raises(ValueError, match="viscosity"):
        linear_response_on(disc, probe, ae.Fluid(2 * MU), lay, gaps, FREQS)


@pytest.mark.parametrize("kind,wall", [("half_space", HS), ("layer", ae.ElasticLayer(1e6, 0.3, 50e-9))])
def test_model_matches_linear_response(kind, wall):
    data = table(wall, GAPS, FREQS)
    ref = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS)  # error ~2e-5
    m = GStarModel(R, kind)
    gs, gl = m.predict({"E": wall.youngs_modulus, "nu": wall.poisson_ratio, "L": getattr(wall, "thickness", 0),
                        "viscosity": MU, "offset": 0.0}, data)
    mag = np.hypot(ref.G_storage, ref.G_loss)
    # the fit grid's documented error bound
    assert np.max(np.abs(gs - ref.G_storage) / mag) < 1.3e-4
    assert np.max(np.abs(gl - ref.G_loss) / mag) < 1.3e-4


def test_modulus_change_rescales_operator_exactly_and_forces_rebuild_nothing():
    data = table(HS, GAPS, FREQS)
    vals = {"E": 1e6, "nu": 0.45, "viscosity": MU, "offset": 0.0}
    m = GStarModel(R, "layer")
    vals["L"] = 2e-6
    m.predict(vals, data)
    builds = m.cache.stats["operator_builds"]
    m.predict({**vals, "E": 3e6}, data)
    assert m.cache.stats["operator_builds"] == builds  # rescaled, not rebuilt
    stiff = ae.ElasticLayer(3e6, 0.45, 2e-6)
    _, slot, dmin, dreach, *_ = m.cache._grids[0]
    disc = m.cache.discretisation(R, MU, stiff, dmin, dreach, slot=slot)
    assert m.cache.stats["operator_builds"] == builds
    fresh = stiff.deflection_operator(disc.grid).matrix
    np.testing.assert_allclose(disc.K, fresh, rtol=1e-12, atol=1e-13 * np.abs(fresh).max())
    mf = GStarModel(R, "layer", surface_forces=("van_der_waals",))
    mf.predict({**vals, "A": 1e-21}, data)
    stats = dict(mf.cache.stats)
    mf.predict({**vals, "A": 3e-21}, data)
    assert mf.cache.stats["grid_builds"] == stats["grid_builds"]
    assert mf.cache.stats["operator_builds"] == stats["operator_builds"]
    assert mf.cache.stats["reynolds_builds"] == stats["reynolds_builds"]


@pytest.mark.parametrize("wall", [HS, ae.ElasticLayer(1e6, 0.45, 1e-6), ae.ElasticLayer(1e6, 0.5, 30e-9)])
def test_sizing_distance_matches_adaptive_quadrature(wall):
    exact = weak_coupling_distance(ae.Sphere(R), ae.Fluid(MU), wall, 1e3)
    assert sizing_distance(R, MU, wall, 1e3) == pytest.approx(exact, rel=0.03)


# -- fits -----------------------------------------------------------------------------------

def _hs_fit(data, guess=False):
    model = GStarModel(R, "half_space")
    if guess:
        params = guess_parameters(data, model=model, vary=("E", "offset"), values={"nu": 0.45, "viscosity": MU})
    else:
        params = make_parameters(E=6e5, nu=dict(value=0.45, vary=False), viscosity=dict(value=MU, vary=False),
                                 offset=dict(value=0.0, min=-4e-9, max=50e-9))
    return fit(data, params, model=model)


def test_starting_values_from_the_data():
    gaps = np.geomspace(5e-9, 500e-9, 12)
    data = table(HS, gaps, [100.0], rel=0.01, seed=11)
    model = GStarModel(R, "half_space")
    params = guess_parameters(data, model=model, vary=("E", "offset"), values={"nu": 0.45})
    # viscosity from the rigid limit at the weakly coupled large gaps, E from the D_c crossover
    assert params["viscosity"].value == pytest.approx(MU, rel=0.1) and not params["viscosity"].vary
    assert params["E"].value == pytest.approx(1e6, rel=0.1) and params["E"].vary
    assert params["offset"].min == pytest.approx(-0.9 * gaps[0])
    with pytest.raises(ValueError, match="viscosity cannot be guessed"):
        guess_parameters(table(HS, GAPS[:3], [3e3]), model=model, values={"nu": 0.45})


def test_trial_values_are_not_unit_checked():
    """The minimiser's and the guess's trial values raise no UnitWarning (the user's own values still do)."""
    data = table(HS, GAPS[:4], [100.0])
    model = GStarModel(R, "half_space")
    trial = {"viscosity": MU, "E": 50.0, "nu": 0.45, "offset": 0.0}  # below the plausible 100 Pa
    with warnings.catch_warnings():
        warnings.simplefilter("error", ae.UnitWarning)
        gs, gl = model.predict(trial, data)
        assert model.jacobian(trial, data, ("E",)).shape == (2 * data.size, 1)
    assert np.all(gs > 0) and np.all(gl > 0)
    with pytest.warns(ae.UnitWarning, match="youngs_modulus = 50 Pa"):
        model.scene(trial)


def test_noise_free_fit_recovers_truth():
    data = table(HS, GAPS, FREQS, offset=1e-9)
    res = _hs_fit(data, guess=True)
    assert res.values["E"] == pytest.approx(1e6, rel=2e-4)
    assert res.values["offset"] == pytest.approx(1e-9, rel=2e-3)
    assert res.result.success and res.identifiability.rank == 2 and not res.identifiability.undetermined


def test_recovery_coverage_half_space():
    """24 seeded trials: truth within 2 reported SE for E and the offset in >= 20 (binomial(24, 0.95)
    falls below 20 with probability 0.6 %); bias below 1 SE."""
    inside = {"E": 0, "offset": 0}
    pulls = []
    for seed in range(24):
        data = table(HS, GAPS, FREQS, rel=0.02, seed=seed, offset=1e-9)
        res = _hs_fit(data)
        for n, truth in (("E", 1e6), ("offset", 1e-9)):
            inside[n] += abs(res.values[n] - truth) <= 2 * res.stderr[n]
        pulls.append((res.values["E"] - 1e6) / res.stderr["E"])
    assert inside["E"] >= 20 and inside["offset"] >= 20, inside
    assert abs(np.mean(pulls)) < 1.0


def test_half_space_sees_only_estar():
    data = table(HS, GAPS, FREQS, rel=0.01, seed=3)
    model = GStarModel(R, "half_space")
    params = guess_parameters(data, model=model, vary=("E", "nu"), values={"nu": 0.3, "viscosity": MU, "offset": 0})
    with pytest.warns(IdentifiabilityWarning, match="E\\*"):
        res = fit(data, params, model=model)
    ident = res.identifiability
    assert ident.determined == "E*" and ident.rank == 1
    v, se = res.combination()
    assert abs(v - HS.plane_strain_modulus) < 3 * se and se < 0.01 * v
    assert "Identifiability" in res.fit_report()


def test_thin_compressible_layer_sees_p_wave_modulus():
    lay = ae.ElasticLayer(1e6, 0.3, 20e-9)
    gaps = np.geomspace(2e-9, 8e-9, 6)
    data = table(lay, gaps, [1e3, 1e4], rel=0.01, seed=4)
    model = GStarModel(R, "layer")
    params = guess_parameters(data, model=model, vary=("E", "nu"),
                              values={"nu": 0.35, "L": 20e-9, "viscosity": MU, "offset": 0})
    with pytest.warns(IdentifiabilityWarning):
        res = fit(data, params, model=model)
    assert res.identifiability.determined == "M"
    v, se = res.combination("M")
    truth = lay.youngs_modulus * 0.7 / (1.3 * 0.4)
    assert abs(v - truth) < 3 * se


def test_global_fit_shares_modulus_with_own_offsets():
    a = table(HS, GAPS, [100.0], rel=0.01, seed=5, offset=1e-9)
    b = table(HS, GAPS * 1.5, [2e3], rel=0.01, seed=6, offset=-0.5e-9)
    model = GStarModel(R, "half_space")
    sets = [Dataset(a, model, "a"), Dataset(b, model, "b")]
    params = guess_parameters(sets, vary=("E", "offset"), values={"nu": 0.45, "viscosity": MU})
    assert {"offset_a", "offset_b", "E"} <= set(params)
    res = fit(sets, params)
    assert abs(res.values["E"] - 1e6) < 3 * res.stderr["E"]
    assert abs(res.values["offset_a"] - 1e-9) < 3 * res.stderr["offset_a"]
    assert abs(res.values["offset_b"] + 0.5e-9) < 3 * res.stderr["offset_b"]
    assert set(res.residuals_by_set()) == {"a", "b"}


def test_result_plot_report_and_file_round_trip(tmp_path):
    res = _hs_fit(table(HS, GAPS[:5], FREQS[:1], rel=0.01, seed=7))
    fig = res.plot(tmp_path / "fit.png")
    assert len(fig.axes) == 2 and (tmp_path / "fit.png").stat().st_size > 1000
    res.save(tmp_path / "fit.json")
    back = load_fit(tmp_path / "fit.json")
    assert back["params"]["E"].value == res.values["E"] and back["params"]["E"].stderr == res.stderr["E"]
    assert back["identifiability"]["rank"] == 2
    ci = res.conf_interval(p_names=["E"], sigmas=[1])
    lo, hi = ci["E"][0][1], ci["E"][2][1]
    assert lo < res.values["E"] < hi and (hi - lo) / 2 == pytest.approx(res.stderr["E"], rel=0.2)


def test_posterior_sampling_or_clear_error(monkeypatch):
    res = _hs_fit(table(HS, GAPS[:5], FREQS[:1], rel=0.01, seed=8))
    pytest.importorskip("emcee")
    post = res.sample(steps=30, burn=10, nwalkers=6, seed=1)
    assert post.flatchain.shape == (20 * 6, 2)
    assert abs(post.flatchain["E"].median() - res.values["E"]) < 3 * res.stderr["E"]
    monkeypatch.setitem(sys.modules, "emcee", None)
    with pytest.raises(ImportError, match=r"afm_ehd\[mcmc\]"):
        res.sample(steps=10, burn=0)


@pytest.mark.filterwarnings("ignore::afm_ehd.analysis.fitting.IdentifiabilityWarning")  # exact data: zero residual
def test_registered_models_are_pluggable():
    """A model registered by name (a static force law, say) fits like the built-in one."""

    @register_model("test_line_law")
    class Line(FitModel):
        nuisance = ("offset",)

        def parameter_names(self):
            return ("A", "offset")

        def residual(self, values, data):
            x, y, e = data
            return (values["A"] * 1e20 * (x + values["offset"] * 1e9) - y) / e

    x = np.linspace(1, 10, 20)
    data = (x, 2.0 * (x + 0.5), np.full(20, 0.01))
    params = make_parameters(A=dict(value=1e-20), offset=dict(value=0.0, min=-1e-9, max=1e-9))
    res = fit(data, params, model="test_line_law")
    assert res.values["A"] == pytest.approx(2e-20, rel=1e-6) and res.values["offset"] == pytest.approx(0.5e-9)
    MODELS.pop("test_line_law")


# -- bad input ------------------------------------------------------------------------------

def test_bad_parameters():
    data = table(HS, GAPS[:4], FREQS[:1])
    model = GStarModel(R, "half_space")
    params = make_parameters(E=dict(value=1e6, vary=False), nu=dict(value=0.45, vary=False),
                             viscosity=dict(value=MU, vary=False), offset=dict(value=0.0, vary=False))
    with pytest.raises(ValueError, match="no free parameter"):
        fit(data, params, model=model)
    with pytest.raises(ValueError, match="inverted bounds"):
        make_parameters(E=dict(value=1e6, min=1e7, max=1e5))
    with pytest.raises(ValueError, match="outside its bounds"):
        make_parameters(nu=0.7)
    with pytest.raises(ValueError, match="unknown fit parameter"):
        make_parameters(youngs=1e6)
    with pytest.raises(ValueError, match="less than 1e-13 apart"):
        make_parameters(A=dict(value=1e-20, min=0.0, max=1e-17))
    del params["viscosity"]
    params["E"].vary = True
    with pytest.raises(ValueError, match="lacks \\['viscosity'\\]"):
        fit(data, params, model=model)
    with pytest.raises(ValueError, match="unknown fit model"):
        fit(data, params, model="nope")


def test_bad_data():
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), HS, GAPS[:4], FREQS[:1])
    bad = df.copy()
    bad.loc[2, "G_loss"] = np.nan
    with pytest.raises(ValueError, match="G_loss holds a non-finite value .* row 2"):
        GStarData.from_frame(bad, relative_error=0.01)
    with pytest.raises(ValueError, match="G_storage_se"):
        GStarData.from_frame(df)
    nm = df.copy()
    nm["gap"] *= 1e9
    with pytest.warns(ImplausibleUnitsWarning, match="nm rather than m"):
        GStarData.from_frame(nm, relative_error=0.01)


def test_g_star_data_reads_the_old_err_names_with_a_deprecation_warning():
    # tables of earlier versions call the standard errors G_storage_err, G_loss_err (issue 32: now _se)
    data = table(HS, GAPS[:4], FREQS[:1], rel=0.01, seed=3)
    new = data.to_frame()
    assert list(new.columns[-2:]) == ["G_storage_se", "G_loss_se"]
    old = new.rename(columns={"G_storage_se": "G_storage_err", "G_loss_se": "G_loss_err"})
    with pytest.warns(DeprecationWarning, match=r"columns \['gap', 'frequency', 'G_storage', 'G_loss', "
                      r"'G_storage_err', 'G_loss_err'\] use the deprecated names G_storage_err \(now "
                      r"G_storage_se\), G_loss_err \(now G_loss_se\)") as rec:
        back = GStarData.from_frame(old)
    assert len(rec) == 1 and rec[0].filename == __file__
    assert list(old.columns[-2:]) == ["G_storage_err", "G_loss_err"]  # the caller's frame is not renamed
    for name in new.columns:
        np.testing.assert_array_equal(getattr(back, name), new[name].to_numpy())
    # a table with both names is read by the new ones, silently
    both = new.assign(G_storage_err=1.0, G_loss_err=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(GStarData.from_frame(both).G_loss_se, data.G_loss_se)
    # the attributes: the old names answer the new values
    for q in ("G_storage", "G_loss"):
        with pytest.warns(DeprecationWarning, match=f"GStarData.{q}_err is deprecated.*use {q}_se") as rec:
            value = getattr(data, f"{q}_err")
        assert rec[0].filename == __file__
        assert value is getattr(data, f"{q}_se")


@pytest.mark.filterwarnings("ignore::afm_ehd.analysis.fitting.IdentifiabilityWarning")  # exact toy data
def test_model_failing_mid_fit_is_an_error_or_a_documented_penalty():
    data = table(HS, GAPS, FREQS, rel=0.01, seed=9)
    model = GStarModel(R, "half_space", surface_forces=("van_der_waals",))
    params = make_parameters(E=dict(value=1e6, min=1e3, max=1e9), nu=dict(value=0.45, vary=False),
                             viscosity=dict(value=MU, vary=False), A=1e-17, offset=dict(value=0.0, vary=False))
    # a Hamaker constant this strong snaps the soft wall in at the smallest gaps
    with pytest.raises(FitModelError, match="SnapInError") as info:
        fit(data, params, model=model)
    assert info.value.values["A"] == 1e-17
    bad = make_parameters(E=1e6, nu=dict(value=0.45, vary=False), viscosity=dict(value=MU, vary=False),
                          A=dict(value=0.0, vary=False), offset=dict(value=-5.5e-9, min=-20e-9, max=1e-9))
    with pytest.raises(FitModelError, match="GapClosedError"):
        fit(data, bad, model=model)

    @register_model("test_snapping_curve")
    class Snapping(FitModel):
        """exp(a x) that 'snaps in' (fails) for a > 3; from a = 1 Levenberg-Marquardt tries up to a = 3.8."""
        nuisance = ()

        def parameter_names(self):
            return ("nu",)

        def residual(self, values, data):
            if values["nu"] > 3.0:
                raise ae.SnapInError("toy snap-in", gap=1e-9)
            x, y = data
            return (np.exp(values["nu"] * x) - y) / 0.01

    x = np.linspace(0, 2, 20)
    start = lmfit.Parameters()
    start.add("nu", value=1.0)  # make_parameters would bound nu to [0, 0.5]
    with pytest.raises(FitModelError, match="SnapInError"):
        fit((x, np.exp(2 * x)), start, model="test_snapping_curve")
    res = fit((x, np.exp(2 * x)), start, model="test_snapping_curve", on_model_error="penalise")
    assert res.values["nu"] == pytest.approx(2.0, rel=1e-8) and np.all(np.isfinite(res.residual))
    MODELS.pop("test_snapping_curve")


@pytest.mark.parametrize("nu,L", [(0.45, 1e-6), (0.3, 50e-9), (0.5, 20e-9)])
def test_operator_parts_cache_gives_the_same_matrix(nu, L):
    from afm_ehd.numerics.deflection import build_deflection_operator
    from afm_ehd.numerics.grid import RadialGrid

    g = RadialGrid.stretched(3e-7, 3e-5, order=6, core_panel=0.75, growth=2.0)
    parts = {}
    build_deflection_operator(g, ae.ElasticLayer(2e6, 0.4, L).response, parts=parts)  # fills the parts
    wall = ae.ElasticLayer(1e6, nu, L)
    np.testing.assert_array_equal(build_deflection_operator(g, wall.response, parts=parts).matrix,
                                  build_deflection_operator(g, wall.response).matrix)


@pytest.mark.slow
@pytest.mark.parametrize("kind,wall,free,trials", [
    ("half_space", HS, ("E", "offset"), 100),
    ("layer", ae.ElasticLayer(1e6, 0.45, 1e-6), ("E", "nu", "offset"), 40),
])
def test_recovery_coverage_full(kind, wall, free, trials):
    """Fuller recovery: truth within 2 SE in >= 90 % of the trials for every free parameter."""
    truth = {"E": 1e6, "nu": 0.45, "offset": 1e-9}
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS)
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    inside = {n: 0 for n in free}
    for seed in range(trials):
        rng = np.random.default_rng(1000 + seed)
        err = 0.02 * mag
        data = GStarData(df.gap.to_numpy() - 1e-9, df.frequency.to_numpy(),
                         df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                         df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)
        model = GStarModel(R, kind)
        params = make_parameters(E=6e5, nu=dict(value=0.4 if "nu" in free else 0.45, vary="nu" in free),
                                 viscosity=dict(value=MU, vary=False), offset=dict(value=0.0, min=-4e-9, max=50e-9),
                                 **({"L": dict(value=1e-6, vary=False)} if kind == "layer" else {}))
        res = fit(data, params, model=model, identifiability=False)
        for n in free:
            inside[n] += abs(res.values[n] - truth[n]) <= 2 * res.stderr[n]
    assert all(v >= 0.9 * trials for v in inside.values()), inside


def test_jacobian_steps_stay_inside_bounds():
    """nu = 0.5 is legal, 0.5001 is not: the identifiability steps are one-sided at a bound."""
    from afm_ehd.analysis.fitting.identifiability import analyse

    x = np.linspace(0, 1, 10)

    def residual(v):
        if v["nu"] > 0.5:
            raise AssertionError("stepped past the bound")
        return (v["E"] * 1e-6 * (1 + x) + v["nu"] * x**2 - 1.0) / 0.01

    ident = analyse(residual, {"E": 1e6, "nu": 0.5}, ["E", "nu"], 1.0, bounds={"nu": (0.0, 0.5)})
    assert ident.rank == 2 and not ident.undetermined
