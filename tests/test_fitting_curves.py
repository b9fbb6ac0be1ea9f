"""Fitting layer, force curves and static force laws: the "force_curve" model (simulate on the measured
trajectory) and the "force_law" model (Derjaguin forces of the registered laws): agreement with the forward
model, operator reuse, parameter recovery within 2 SE, tolerance shifts below 1 SE, global fits (speeds; a
force law beside a G* table), identifiability of a thin incompressible layer, failures mid-fit and bad input."""
import dataclasses
import math
import warnings
from typing import ClassVar

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import (CurveData, Dataset, FitModelError, ForceCurveModel, ForceLawModel,
                                      GStarModel, IdentifiabilityWarning, ImplausibleResultWarning,
                                      ImplausibleUnitsWarning, SurfaceTerms, UnconstrainedParameterWarning, fit,
                                      guess_parameters, make_parameters)
from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force
from afm_ehd.physics import surface_forces as sf
from afm_ehd.physics.units import UnitWarning

R, MU = 10e-6, 1e-3
DLVO = ("van_der_waals", "double_layer")
TRUTH = {"viscosity": MU, "E": 1e6, "nu": 0.45, "L": 5e-6, "A": 1e-20, "psi": 0.04, "debye_length": 10e-9,
         "offset": 1e-9}


def ramp(top=150e-9, bottom=5e-9, speed=5e-6, samples=40):
    """Approach then retract at constant speed: (time [s], height [m], segment codes)."""
    ta = np.linspace(0.0, (top - bottom) / speed, samples)
    tr = ta[-1] + (ta[1] - ta[0]) * np.arange(1, samples + 1)
    t = np.concatenate([ta, tr])
    z = np.concatenate([top - speed * ta, bottom + speed * (tr - ta[-1])])
    return t, z, np.r_[np.zeros(samples, int), np.full(samples, 2)]


def curve(model, truth, *, noise, seed=None, k=None, **ramp_kw):
    """Synthetic curve: the model at the truth, recorded heights short by the true offset, white noise."""
    t, z, seg = ramp(**ramp_kw)
    height = z - truth["offset"]
    clean = CurveData(t, height, np.zeros_like(t), noise, spring_constant=k, segment=seg)
    y = model.predict(truth, clean)
    if seed is not None:
        y = y + noise * np.random.default_rng(seed).standard_normal(y.size)
    return CurveData(t, height, y, noise, spring_constant=k, segment=seg, name="synthetic")


def within(res, truth, names, n_se=2.0):
    return {n: abs(res.values[n] - truth[n]) <= n_se * res.stderr[n] for n in names}


# -- the force-curve model ------------------------------------------------------------------------------

def test_force_curve_model_is_simulate_on_the_recorded_trajectory():
    model = ForceCurveModel(R, "half_space", DLVO, cantilever=False, preset="fast")
    t, z, seg = ramp(samples=20)
    data = CurveData(t, z, np.zeros_like(t), 1e-11, segment=seg)
    got = model.predict(TRUTH, data)
    scene = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.45), ae.MeasuredMotion(t, z + 1e-9),
                     (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.04, debye_length=10e-9)))
    ref = ae.simulate(scene, preset="fast").force
    # the cached grid resolves at least what the solver's own does: the two agree within the tolerance
    assert np.max(np.abs(got - ref)) < 1e-2 * np.max(np.abs(ref))
    assert got.shape == t.shape and np.all(np.isfinite(got))


def test_modulus_change_reuses_the_operator_and_surface_forces_rebuild_nothing():
    # a stiff layer: one-way coupled (no time integration), but every sample applies the cached operator
    model = ForceCurveModel(R, "layer", DLVO, cantilever=False, preset="fast")
    t, z, seg = ramp(samples=8)
    data = CurveData(t, z, np.zeros_like(t), 1e-11)
    truth = dict(TRUTH, E=1e10)
    model.predict(truth, data)
    s0 = dict(model.cache.stats)
    assert s0["operator_builds"] == 1 and s0["grid_builds"] == 1
    model.predict(dict(truth, E=2e10), data)
    s1 = dict(model.cache.stats)
    assert s1["operator_builds"] == 1 and s1["grid_builds"] == 1 and s1["operator_reuses"] > s0["operator_reuses"]
    model.predict(dict(truth, A=2e-20, psi=0.03, debye_length=12e-9), data)
    s2 = dict(model.cache.stats)
    assert {k: s2[k] for k in ("grid_builds", "operator_builds", "reynolds_builds")} == \
        {k: s1[k] for k in ("grid_builds", "operator_builds", "reynolds_builds")}
    # a new nu builds one operator from the grid's cached pieces, on the same grid
    model.predict(dict(truth, nu=0.3), data)
    assert model.cache.stats["operator_builds"] == 2 and model.cache.stats["grid_builds"] == 1


def test_surface_force_recovery_within_two_standard_errors():
    """Rigid wall, prescribed apex (quasi-static, cheap): A, psi and the offset over 10 seeded curves."""
    model = ForceCurveModel(R, "rigid", DLVO, cantilever=False)
    truth = dict(TRUTH)
    clean = curve(model, truth, noise=0.05e-9 * 1.0, samples=25)  # force noise: 0.05 nm on a 1 N/m cantilever
    hits = {"A": 0, "psi": 0, "offset": 0}
    pulls = []
    for seed in range(10):
        data = dataclasses.replace(clean, signal=clean.signal + 0.05e-9 * np.random.default_rng(seed).standard_normal(
            clean.size))
        params = guess_parameters(data, model=model, vary=("A", "psi", "offset"),
                                  values={"viscosity": MU, "debye_length": 10e-9})
        params["psi"].value = 0.03
        res = fit(data, params, model=model)
        for n, ok in within(res, truth, hits).items():
            hits[n] += ok
        pulls.append((res.values["psi"] - truth["psi"]) / res.stderr["psi"])
    assert min(hits.values()) >= 8, hits
    assert abs(np.mean(pulls)) < 1.0


def test_spring_constant_is_bounded_by_its_calibration():
    model = ForceCurveModel(R, "rigid", DLVO, preset="fast")
    t, z, seg = ramp(samples=10)
    data = CurveData(t, z, np.zeros_like(t), 1e-11, spring_constant=1.05, spring_constant_rel_se=0.05)
    params = guess_parameters(data, model=model, vary=("A", "psi", "offset", "spring_constant"),
                              values={"viscosity": MU, "debye_length": 10e-9})
    k = params["spring_constant"]
    assert k.value == 1.05 and k.vary
    assert k.min == pytest.approx(1.05 * 0.85) and k.max == pytest.approx(1.05 * 1.15)


@pytest.mark.slow
def test_cantilever_fit_keeps_the_spring_constant_within_its_calibration():
    model = ForceCurveModel(R, "rigid", DLVO, preset="fast")
    truth = dict(TRUTH, spring_constant=1.0)
    data = curve(model, truth, noise=0.05e-9, seed=1, k=1.0, samples=25)
    data = dataclasses.replace(data, spring_constant=1.05, spring_constant_rel_se=0.05)
    params = guess_parameters(data, model=model, vary=("A", "psi", "offset", "spring_constant"),
                              values={"viscosity": MU, "debye_length": 10e-9})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        # trial steps towards a large A snap in on the 1 N/m spring: penalised, the minimiser backs away
        res = fit(data, params, model=model, on_model_error="penalise")
    assert 1.05 * 0.85 <= res.values["spring_constant"] <= 1.05 * 1.15
    # one trial (psi and k correlate: the spring was calibrated 5 % high): 3 SE, as for the other single fits
    assert abs(res.values["psi"] - 0.04) < 3 * res.stderr["psi"]


def test_global_fit_over_speeds_shares_surface_forces_with_own_offsets():
    model = ForceCurveModel(R, "rigid", DLVO, cantilever=False)
    slow = curve(model, dict(TRUTH, offset=1e-9), noise=0.05e-9, seed=3, speed=2e-6, samples=20)
    fast = curve(model, dict(TRUTH, offset=-0.5e-9), noise=0.05e-9, seed=4, speed=20e-6, samples=20)
    sets = [Dataset(slow, model, "slow"), Dataset(fast, model, "fast")]
    params = guess_parameters(sets, vary=("A", "psi", "offset"), values={"viscosity": MU, "debye_length": 10e-9})
    assert {"offset_slow", "offset_fast", "A", "psi"} <= set(params)
    res = fit(sets, params)
    assert abs(res.values["offset_slow"] - 1e-9) < 2.5 * res.stderr["offset_slow"]
    assert abs(res.values["offset_fast"] + 0.5e-9) < 2.5 * res.stderr["offset_fast"]
    assert abs(res.values["psi"] - 0.04) < 2.5 * res.stderr["psi"]
    fig = res.plot()
    assert len(fig.axes) == 4


def test_tolerance_shift_is_below_one_standard_error():
    """A curve made at tolerance 1e-5 and fitted at the default 1e-3 and at 1e-2: shifts < 1 SE (rigid wall:
    the tolerance sets the grid and the domain; the soft-wall case, which also integrates in time, is slow)."""
    truth = dict(TRUTH)
    accurate = ForceCurveModel(R, "rigid", DLVO, cantilever=False, tolerance=1e-5)
    data = curve(accurate, truth, noise=0.05e-9, seed=5, samples=25)
    fitted = {}
    for tol in (1e-5, 1e-3, 1e-2):
        model = ForceCurveModel(R, "rigid", DLVO, cantilever=False, tolerance=tol)
        params = guess_parameters(data, model=model, vary=("A", "psi", "offset"),
                                  values={"viscosity": MU, "debye_length": 10e-9})
        fitted[tol] = fit(data, params, model=model, identifiability=False)
    for tol in (1e-3, 1e-2):
        for n in ("A", "psi", "offset"):
            shift = abs(fitted[tol].values[n] - fitted[1e-5].values[n])
            assert shift < 1.0 * fitted[1e-5].stderr[n], (tol, n, shift, fitted[1e-5].stderr[n])


@pytest.mark.slow
def test_soft_layer_modulus_and_surface_forces_recovered_on_a_cantilever():
    """E, A, psi and the offset of a 5 um layer from one approach + retract on a 5 N/m cantilever."""
    model = ForceCurveModel(R, "layer", DLVO, preset="fast")
    truth = dict(TRUTH, spring_constant=5.0)
    data = curve(model, truth, noise=0.05e-9, seed=6, k=5.0, samples=60)
    params = guess_parameters(data, model=model, vary=("E", "A", "psi", "offset"),
                              values={k: truth[k] for k in ("viscosity", "nu", "L", "debye_length")})
    params["E"].value, params["psi"].value = 0.7e6, 0.03
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit(data, params, model=model)
    assert all(within(res, truth, ("E", "psi", "offset")).values()), res.fit_report()
    assert model.cache.stats["operator_builds"] == 1


@pytest.mark.slow
def test_soft_wall_tolerance_shift_below_one_standard_error():
    truth = dict(TRUTH)
    data = curve(ForceCurveModel(R, "half_space", DLVO, cantilever=False, tolerance=1e-5), dict(truth, E=0.3e6),
                 noise=0.05e-9, seed=7, samples=30)
    fitted = {}
    for tol in (1e-5, 1e-3):
        model = ForceCurveModel(R, "half_space", DLVO, cantilever=False, tolerance=tol)
        params = guess_parameters(data, model=model, vary=("E", "psi", "offset"),
                                  values={"viscosity": MU, "debye_length": 10e-9, "nu": 0.45, "A": 1e-20})
        params["E"].value = 0.3e6
        fitted[tol] = fit(data, params, model=model, identifiability=False)
    for n in ("E", "psi", "offset"):
        assert abs(fitted[1e-3].values[n] - fitted[1e-5].values[n]) < fitted[1e-5].stderr[n]


def test_snap_in_mid_fit_is_a_named_error_never_nan():
    """A start whose van der Waals pull beats the spring: FitModelError naming SnapInError, in both modes."""
    model = ForceCurveModel(R, "rigid", DLVO, preset="fast")
    truth = dict(TRUTH, spring_constant=1.0)
    data = curve(model, truth, noise=0.05e-9, seed=8, k=1.0, samples=15)
    params = guess_parameters(data, model=model, vary=("A", "psi"),
                              values={"viscosity": MU, "debye_length": 10e-9, "A": 1e-18, "psi": 0.0})
    for mode in ("raise", "penalise"):
        with pytest.raises(FitModelError, match="SnapInError") as info:
            fit(data, params, model=model, on_model_error=mode)
        assert info.value.values["A"] == 1e-18


def test_offset_closing_the_gap_is_refused_or_penalised():
    model = ForceCurveModel(R, "rigid", DLVO, cantilever=False)
    data = curve(model, TRUTH, noise=0.05e-9, seed=9, samples=20)
    bad = make_parameters(viscosity=dict(value=MU, vary=False), A=1e-20, psi=0.04,
                          debye_length=dict(value=10e-9, vary=False), offset=-1e-8)
    with pytest.raises(FitModelError, match="offset"):
        fit(data, bad, model=model)
    # penalised: steps into a closed gap cost 1e3 SE per point, the fit ends on a finite solution
    params = guess_parameters(data, model=model, vary=("A", "psi", "offset"),
                              values={"viscosity": MU, "debye_length": 10e-9})
    params["offset"].min = -2.0 * float(data.height.min())
    res = fit(data, params, model=model, on_model_error="penalise")
    assert all(math.isfinite(v) for v in res.values.values())


# -- data from measured curves ---------------------------------------------------------------------------

def test_curve_data_from_a_measured_force_curve():
    from afm_ehd.analysis.forcecurves import preprocess
    from afm_ehd.io import read_curves

    raw = read_curves("example_data/synthetic_dlvo_curve.h5")[0]
    with pytest.raises(Exception, match="zero_separation|contact"):
        CurveData.from_force_curve(raw, error=1e-10)
    curve_ = preprocess(raw)
    data = CurveData.from_force_curve(curve_, min_separation=3e-9)
    assert data.has_cantilever and data.spring_constant == raw.metadata.spring_constant
    assert len(data.pieces) == 2  # approach and retract above 3 nm: two runs of the model
    assert np.all(data.height > 0) and data.error[0] > 0
    step = curve_.last_step("subtract_baseline").parameters["noise"]
    every = max(1, round(step["correlation_length"]))
    assert data.size < len(curve_) / every + 3  # thinned to nearly independent samples


def test_bad_curve_data():
    t, z, _ = ramp(samples=10)
    d = np.zeros_like(t)
    with pytest.raises(ValueError, match="signal holds a non-finite"):
        CurveData(t, z, np.where(np.arange(t.size) == 3, np.nan, d), 1e-10)
    with pytest.raises(ValueError, match="time must increase"):
        CurveData(t[::-1], z, d, 1e-10)
    with pytest.raises(ValueError, match="error must be > 0"):
        CurveData(t, z, d, 0.0)
    with pytest.raises(ValueError, match="height must be > 0"):
        CurveData(t, z - 1e-7, d, 1e-10)
    with pytest.raises(ValueError, match="spring_constant"):
        CurveData(t, z, d, 1e-10, spring_constant=-1.0)
    with pytest.raises(ValueError, match="pieces"):
        CurveData(t, z, d, 1e-10, pieces=[(0, 2)])
    with pytest.warns(ImplausibleUnitsWarning, match="nm rather than m"):
        CurveData(t, z * 1e9, d, 1e-10)
    model = ForceCurveModel(R, "rigid", DLVO)  # cantilever expected
    with pytest.raises(ValueError, match="cantilever"):
        fit(CurveData(t, z, d, 1e-10), make_parameters(viscosity=MU, A=1e-20, psi=0.04, debye_length=1e-8,
                                                        spring_constant=1.0, offset=0.0), model=model)
    with pytest.raises(TypeError, match="CurveData"):
        fit(np.zeros(3), make_parameters(viscosity=MU), model=model)
    with pytest.raises(ValueError, match="wall"):
        ForceCurveModel(R, "elastic")
    with pytest.raises(ValueError, match="surface_forces"):
        ForceCurveModel(R, "rigid", ("hamaker",))


# -- the static force-law model --------------------------------------------------------------------------

LAW_TRUTH = {"A": 1e-20, "psi": 0.04, "debye_length": 10e-9, "offset": 1e-9}


def law(truth=LAW_TRUTH, *, seed=0, rel=0.02, floor=2e-12, radius=2.5e-6, points=60, two=None):
    D = np.linspace(2e-9, 60e-9, points)
    F = dlvo_force(D, radius, truth["A"], truth.get("psi_wall", truth.get("psi")), truth["debye_length"],
                   truth["offset"], probe_potential=two)
    se = rel * np.abs(F) + floor
    F = F + se * np.random.default_rng(seed).standard_normal(points)
    return StaticForceLaw(D, F, se, "binned", radius, curve="synthetic law")


def test_force_law_model_is_the_derjaguin_dlvo_force():
    model = ForceLawModel(DLVO)
    data = law()
    got = model.predict(LAW_TRUTH, data)
    ref = dlvo_force(data.separation, data.radius, 1e-20, 0.04, 10e-9, 1e-9)
    np.testing.assert_allclose(got, ref, rtol=1e-13)


def test_force_law_recovery_within_two_standard_errors():
    model = ForceLawModel(DLVO)
    names = ("A", "psi", "debye_length", "offset")
    hits = dict.fromkeys(names, 0)
    for seed in range(20):
        data = law(seed=seed)
        params = guess_parameters(data, model=model, vary=names)
        assert abs(params["debye_length"].value - 10e-9) < 3e-9  # from the slope of log F_s
        with warnings.catch_warnings():
            # a coverage count over seeds: some seeds leave A weakly constrained (SE > A/2), which is what they are
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            warnings.simplefilter("ignore", UnconstrainedParameterWarning)
            res = fit(data, params, model=model)
        for n, ok in within(res, LAW_TRUTH, names).items():
            hits[n] += ok
    assert min(hits.values()) >= 17, hits  # >= 85 % of 20 (the 90 % at 100 trials)


def test_force_law_with_concentration_and_two_potentials():
    lam = 10e-9
    conc = sf.DoubleLayer(0.0, debye_length=lam).concentration
    truth = {"A": 1e-20, "psi_probe": 0.03, "psi_wall": 0.05, "concentration": conc, "offset": 0.0,
             "debye_length": lam}
    data = law(truth, seed=2, two=0.03)
    model = ForceLawModel(DLVO, screening="concentration", two_potentials=True)
    assert set(model.parameter_names()) == {"A", "psi_probe", "psi_wall", "concentration", "offset"}
    params = guess_parameters(data, model=model, vary=("A", "psi_wall", "concentration"),
                              values={"psi_probe": 0.03, "offset": 0.0})
    res = fit(data, params, model=model)
    for n in ("psi_wall", "concentration"):
        assert abs(res.values[n] - truth[n]) < 2.5 * res.stderr[n], (n, res.values[n], res.stderr[n])


def test_generic_registered_law_is_fitted_by_field_names(monkeypatch):
    from afm_ehd.physics.surface_law import SurfaceForceLaw

    @dataclasses.dataclass(frozen=True)
    class Hydration(SurfaceForceLaw):  # a law of one's own answers the solvers' questions through the base
        """Test law: p = amplitude exp(-h / decay)."""
        amplitude: float
        decay: float
        name: ClassVar[str] = "hydration"

        def pressure(self, h):
            return self.amplitude * np.exp(-np.asarray(h) / self.decay)

        def dpressure_dgap(self, h):
            return -self.pressure(h) / self.decay

        def derjaguin_force(self, gap, radius):
            return 2 * math.pi * radius * self.decay * self.pressure(gap)

    monkeypatch.setitem(sf.SURFACE_FORCES, "hydration", Hydration)
    model = ForceLawModel(("van_der_waals", "hydration"))
    assert model.parameter_names() == ("A", "hydration_amplitude", "hydration_decay", "offset")
    D = np.linspace(0.5e-9, 5e-9, 40)
    truth = {"A": 1e-20, "hydration_amplitude": 1e7, "hydration_decay": 0.3e-9, "offset": 0.0}
    F = model.predict(truth, StaticForceLaw(D, D * 0, D * 0 + 1, "binned", 2.5e-6))
    se = 0.01 * np.abs(F) + 1e-12
    data = StaticForceLaw(D, F + se * np.random.default_rng(3).standard_normal(D.size), se, "binned", 2.5e-6)
    params = make_parameters(A=1e-20, hydration_amplitude=dict(value=5e6, min=0.0),
                             hydration_decay=dict(value=0.4e-9, min=0.0), offset=dict(value=0.0, vary=False))
    res = fit(data, params, model=model)
    for n in ("hydration_amplitude", "hydration_decay"):
        assert abs(res.values[n] - truth[n]) < 3 * res.stderr[n]
    with pytest.raises(ValueError, match="law_options"):
        ForceLawModel(("hydration",), law_options={"hydration": {"colour": 1}})


def test_force_law_bad_input():
    with pytest.raises(ValueError, match="no finite Derjaguin"):
        ForceLawModel(("double_layer_small_gap",))
    with pytest.raises(ValueError, match="registered law names"):
        ForceLawModel(("vdw",))
    with pytest.raises(ValueError, match="at least one"):
        ForceLawModel(())
    model = ForceLawModel(DLVO)
    data = law()
    nan = dataclasses.replace(data, force=np.where(np.arange(data.separation.size) == 5, np.nan, data.force))
    with pytest.raises(ValueError, match="force holds a non-finite"):
        fit(nan, make_parameters(A=1e-20, psi=0.04, debye_length=1e-8, offset=0.0), model=model)
    with pytest.warns(UnitWarning, match="implausibly large"):  # the law itself says so when it is made
        in_nm = dataclasses.replace(data, separation=data.separation * 1e9)
    with pytest.warns(ImplausibleUnitsWarning, match="nm rather than m"):
        model.check_data(in_nm)
    # correlated errors are no longer a warning: the model declares them and the fit inflates its errors
    assert model.errors(dataclasses.replace(data, correlation_length=8.0)).correlation_length == 8.0
    with pytest.raises(ValueError, match="no free parameter"):
        fit(data, make_parameters(A=dict(value=1e-20, vary=False), psi=dict(value=0.04, vary=False),
                                  debye_length=dict(value=1e-8, vary=False), offset=dict(value=0.0, vary=False)),
            model=model)
    with pytest.raises(ValueError, match="inverted bounds"):
        make_parameters(debye_length=dict(value=1e-8, min=1e-7, max=1e-9))
    with pytest.raises(TypeError, match="StaticForceLaw"):
        model.check_data(np.zeros(4))


def test_force_law_and_gstar_table_share_surface_forces():
    """A static force law and a G* table of the same sample: A, psi, Debye length shared, E from the table,
    each set with its own offset."""
    from test_fitting import table

    truth = {"A": 1e-20, "psi": 0.04, "debye_length": 10e-9}
    lam = 10e-9
    forces = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.04, debye_length=lam))
    hs = ae.ElasticHalfSpace(1e6, 0.45)
    gs = table(hs, np.geomspace(15e-9, 60e-9, 8), [100.0, 1e3], rel=0.01, seed=11, offset=1e-9, forces=forces)
    fl = law(dict(truth, offset=0.5e-9), seed=12, radius=10e-6)
    sets = [Dataset(gs, GStarModel(10e-6, "half_space", DLVO), "gstar"), Dataset(fl, ForceLawModel(DLVO), "law")]
    params = guess_parameters(sets, vary=("E", "A", "psi", "debye_length", "offset"),
                              values={"nu": 0.45, "viscosity": 0.1})
    assert {"offset_gstar", "offset_law", "E", "A", "psi", "debye_length"} <= set(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit(sets, params)
    # one trial: 3 SE, as test_fitting's global fit (coverage at 2 SE is what the recovery tests count)
    for n, t in (("E", 1e6), ("psi", 0.04), ("debye_length", lam), ("offset_gstar", 1e-9), ("offset_law", 0.5e-9)):
        assert abs(res.values[n] - t) < 3 * res.stderr[n], (n, res.values[n], res.stderr[n])
    # sharing adds information: the shared parameters are no worse determined than from the law alone
    alone = fit(fl, guess_parameters(fl, model=ForceLawModel(DLVO), vary=("A", "psi", "debye_length", "offset")),
                model=ForceLawModel(DLVO))
    for n in ("A", "psi", "debye_length"):
        assert res.stderr[n] <= alone.stderr[n] * (1 + 1e-6)
    assert len(res.plot().axes) == 4


# -- identifiability of a thin incompressible layer -------------------------------------------------------

def test_thin_incompressible_layer_determines_g_and_pins_nu():
    """A 20 nm layer with nu = 0.5 under 2-8 nm gaps: its compliance is k^2 L^3 / (3 G), so what the data
    measure is G = E/3. With E and nu both free the fit pins nu at 0.5 -- any compressibility would add the
    Winkler term L (1 - 2 nu) / (2 G nu), first order in 1 - 2 nu and far larger than k^2 L^3 / 3G on a thin
    layer -- and reports G with the same relative error as E."""
    from test_fitting import R as RG, MU as MUG, table

    lay = ae.ElasticLayer(1e6, 0.5, 20e-9)
    data = table(lay, np.geomspace(2e-9, 8e-9, 6), [1e3, 1e4], rel=0.01, seed=4)
    model = GStarModel(RG, "layer")
    params = guess_parameters(data, model=model, vary=("E", "nu"),
                              values={"nu": 0.499, "L": 20e-9, "viscosity": MUG, "offset": 0})
    with pytest.warns(ImplausibleResultWarning, match="nu: ended on its upper bound 0.5"):  # pinned, as said above
        res = fit(data, params, model=model)
    g, g_se = res.combination("G")
    assert abs(g - 1e6 / 3) < 2 * g_se and g_se < 0.1 * g
    assert res.values["nu"] > 0.4999 and res.identifiability.rank == 2
    # nu fixed: E determined, = 3 G
    fixed = guess_parameters(data, model=model, vary=("E",), values={"nu": 0.5, "L": 20e-9, "viscosity": MUG,
                                                                      "offset": 0})
    res_fixed = fit(data, fixed, model=model)
    assert abs(res_fixed.values["E"] - 1e6) < 2 * res_fixed.stderr["E"]
    assert res_fixed.combination("G")[0] == pytest.approx(res_fixed.values["E"] / 3)


def test_surface_terms_names_and_builds():
    terms = SurfaceTerms(DLVO, two_potentials=True, screening="concentration")
    assert terms.parameter_names() == ("A", "psi_probe", "psi_wall", "concentration")
    built = terms.build({"A": 1e-20, "psi_probe": 0.02, "psi_wall": -0.03, "concentration": 1e-3})
    assert built[1].potential == (0.02, -0.03) and built[1].concentration == 1e-3
    with pytest.raises(ValueError, match="screening"):
        SurfaceTerms(DLVO, screening="ionic")


# seed 0 leaves A weakly constrained (SE > A/2): true of the data, not what this test checks
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.UnconstrainedParameterWarning")
def test_one_potential_is_returned_with_the_sign_of_its_start():
    """One potential for both surfaces is seen only as tanh(e psi / 4 kT)^2: a fit that steps through 0
    (start 20 mV, Debye length started at 5 nm) used to end at -psi with an error bar missing the truth by
    2 |psi|; fit() folds it back to the starting sign with the covariances flipped (the same solution)."""
    edl = sf.DoubleLayer(0.04, debye_length=10e-9)
    np.testing.assert_array_equal(edl.pressure(np.r_[2e-9, 20e-9]),
                                  sf.DoubleLayer(-0.04, debye_length=10e-9).pressure(np.r_[2e-9, 20e-9]))
    model = ForceLawModel(DLVO)
    names = ("A", "psi", "debye_length", "offset")
    for seed in range(3):
        data = law(seed=seed)
        params = guess_parameters(data, model=model, vary=names, values={"psi": 0.02, "debye_length": 5e-9})
        res = fit(data, params, model=model, identifiability=False)
        assert res.values["psi"] > 0 and abs(res.values["psi"] - 0.04) < 2 * res.stderr["psi"], res.fit_report()
        # the same fit started at -20 mV: the mirror image, correlations with psi flipped
        params["psi"].value = -0.02
        neg = fit(data, params, model=model, identifiability=False)
        # (the two minimisations converge to the same point within a thousandth of an SE)
        assert abs(neg.values["psi"] + res.values["psi"]) < 1e-3 * res.stderr["psi"]
        assert neg.stderr["psi"] == pytest.approx(res.stderr["psi"], rel=1e-3)
        corr, ncorr = res.correlations, neg.correlations
        for other in ("A", "debye_length", "offset"):
            assert abs(neg.values[other] - res.values[other]) < 1e-3 * res.stderr[other]
            key = ("psi", other) if ("psi", other) in corr else (other, "psi")
            assert abs(corr[key]) > 0.05 and ncorr[key] == pytest.approx(-corr[key], abs=1e-3)
