"""Viscoelastic coatings (issue 16): moduli, walls, linear_response with E*(omega), simulate with Prony variables.

Checks against closed forms and against the elastic solvers:

* the moduli's complex moduli and their Prony forms agree (exactly for
  Kelvin-Voigt, Zener, Prony); the power law's fitted series meets its
  stated error at frequencies the fit never saw;
* ``linear_response``: omega tau >> 1 and << 1 give the elastic results at
  the glassy and rubbery moduli; a Kelvin-Voigt half-space approaches the
  first-order (weak-coupling) asymptote with complex E* as (D_c / D)^1.5;
* ``simulate``: glassy and rubbery limits equal the elastic runs; a small
  oscillation near omega tau = 1 gives the G', G'' of ``linear_response``
  within 1 % (Zener layer and half-space, Kelvin-Voigt layer; power law slow);
* scenes and results with viscoelastic walls describe themselves and
  round-trip through TOML and HDF5; bad input names the parameter.
"""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.io.scene_toml import scene_from_toml, scene_to_toml
from afm_ehd.physics.viscoelasticity import MODULI, Relaxation, modulus_from_dict
from afm_ehd.solvers.linear_response import weak_coupling_distance, weak_coupling_stiffness
from jacobian_check import jacobian_error

PROBE, FLUID = ae.Sphere(10e-6), ae.Fluid(0.1)
F0 = 1e3  # Hz
TAU0 = 1.0 / (2.0 * math.pi * F0)
ZENER = ae.Zener(3e5, 3e6, TAU0)
COARSE = dict(order=6, core_panel=1.0, growth=2.0)  # a small grid: the structure checks need no accuracy


def _zener(tau):
    return ae.Zener(3e5, 3e6, tau)


# -- moduli ---------------------------------------------------------------------------------------------
def test_zener_complex_modulus_closed_form_and_limits():
    w = np.array([1e-6, 1.0 / TAU0, 1e9])
    E = ZENER.complex_modulus(w)
    wt = w * TAU0
    expect = 3e5 + 2.7e6 * (wt**2 + 1j * wt) / (1.0 + wt**2)
    assert np.allclose(E, expect, rtol=1e-14)
    assert abs(E[0] - 3e5) < 1e-3 and abs(E[2] - 3e6) / 3e6 < 1e-5
    # E'' peaks at omega tau = 1, the loss tangent at omega tau = sqrt(E_r / E_g)
    ws = np.geomspace(0.01, 100, 4001) / TAU0
    assert ws[np.argmax(ZENER.complex_modulus(ws).imag)] * TAU0 == pytest.approx(1.0, rel=5e-3)
    assert ws[np.argmax(ZENER.loss_tangent(ws))] * TAU0 == pytest.approx(math.sqrt(0.1), rel=5e-3)


def test_prony_forms_reproduce_complex_moduli():
    w = np.geomspace(1e-3, 1e7, 57)
    kv = ae.KelvinVoigt.from_retardation_time(1e6, 1e-3)
    assert kv.viscosity == pytest.approx(1e3) and kv.retardation_time == pytest.approx(1e-3)
    assert np.allclose(kv.complex_modulus(w), 1e6 + 1j * w * 1e3, rtol=1e-14)
    prony = ae.Prony(1e4, [1e5, 2e5], [1e-3, 1e-1])
    one_arm = ae.Prony(3e5, [2.7e6], [TAU0])
    for m in (kv, ZENER, prony):
        rel = m.relaxation()
        assert isinstance(rel, Relaxation) and rel.max_relative_error == 0.0 and rel.band is None
        assert np.allclose(rel.complex_modulus(w), m.complex_modulus(w), rtol=1e-13)
    assert np.allclose(one_arm.complex_modulus(w), ZENER.complex_modulus(w), rtol=1e-13)
    assert prony.glassy_modulus == pytest.approx(3.1e5) and prony.rubbery_modulus == 1e4
    assert kv.relaxation().viscosity == 1e3 and kv.relaxation().moduli == ()


def test_power_law_closed_form_and_fitted_prony_error_as_stated():
    p = ae.PowerLaw(1e3, 0.2, 1.0)
    w = np.geomspace(1e-2, 1e6, 9)
    E = p.complex_modulus(w)
    assert np.allclose(np.abs(E), 1e3 * w**0.2, rtol=1e-13)
    assert np.allclose(E.imag / E.real, math.tan(0.1 * math.pi), rtol=1e-12)
    for alpha in (0.1, 0.3, 0.5):
        pl = ae.PowerLaw(1e3, alpha, 1e-3)
        rel = pl.relaxation((10.0, 1e5))
        assert rel.band == (10.0, 1e5) and 0 < rel.max_relative_error <= 1e-2
        # at frequencies the fit never saw, the error stays within what it states
        f = np.random.default_rng(1).uniform(math.log(10.0), math.log(1e5), 3000)
        om = 2.0 * math.pi * np.exp(f)
        err = np.abs(rel.complex_modulus(om) - pl.complex_modulus(om)) / np.abs(pl.complex_modulus(om))
        assert err.max() <= 1.02 * rel.max_relative_error
        assert err.max() > 0.3 * rel.max_relative_error  # the stated error is not a loose bound
        # the fitted relaxation modulus follows E0 (t/tau0)^-alpha / Gamma(1 - alpha) inside the band
        t = np.geomspace(1.0 / (2 * math.pi * 1e4), 1.0 / (2 * math.pi * 100.0), 7)
        E_t = rel.equilibrium_modulus + sum(Ei * np.exp(-t / ti) for Ei, ti in zip(rel.moduli, rel.relaxation_times))
        exact = 1e3 * (t / 1e-3) ** -alpha / math.gamma(1.0 - alpha)
        assert np.allclose(E_t, exact, rtol=3e-2)
    # an exponent the default density cannot fit is stated, not hidden
    hard = ae.PowerLaw(1e3, 0.95, 1.0).relaxation((1.0, 1e3))
    assert hard.max_relative_error > 1e-2


@pytest.mark.parametrize("make, match", [
    (lambda: ae.Zener(1e6, 1e5, 1e-3), "glassy_modulus must be > rubbery_modulus"),
    (lambda: ae.Zener(-1.0, 1e5, 1e-3), "rubbery_modulus must be > 0 Pa"),
    (lambda: ae.Zener(1e5, 1e6, 0.0), "relaxation_time must be > 0 s"),
    (lambda: ae.KelvinVoigt(1e6, -1.0), "viscosity must be > 0 Pa s"),
    (lambda: ae.KelvinVoigt.from_retardation_time(1e6, math.nan), "retardation_time must be finite"),
    (lambda: ae.Prony(1e4, [1e5, 2e5], [1e-3]), "same length"),
    (lambda: ae.Prony(1e4, [1e5, 2e5], [1e-3, 1e-3]), "distinct"),
    (lambda: ae.Prony(-1.0, [1e5], [1e-3]), "equilibrium_modulus must be >= 0 Pa"),
    (lambda: ae.Prony(1e4, [], []), "at least one term"),
    (lambda: ae.Prony(1e4, 1e5, 1e-3), "moduli must be a sequence"),
    (lambda: ae.PowerLaw(1e3, 1.0), r"exponent must lie in \(0, 1\)"),
    (lambda: ae.PowerLaw(1e3, 0.2).relaxation(), "no exact Prony form: pass band"),
    (lambda: ae.PowerLaw(1e3, 0.2).relaxation((1e3, 1.0)), "band must be increasing"),
    (lambda: ae.ViscoelasticHalfSpace(1e6, 0.5), "modulus must be one of KelvinVoigt, Zener, Prony, PowerLaw"),
    (lambda: ae.ViscoelasticHalfSpace(ZENER, 0.7), r"poisson_ratio must lie in \(-1, 0.5\]"),
    (lambda: ae.ViscoelasticLayer(ZENER, 0.5, 0.0), "thickness must be > 0 m"),
    (lambda: ae.ViscoelasticLayer({"model": "zener", "rubbery_modulus": 1.0}, 0.5, 1e-6), "modulus .'zener'.: "),
    (lambda: ae.ViscoelasticLayer({"model": "maxwellish"}, 0.5, 1e-6), "unknown viscoelastic modulus model"),
])
def test_bad_input_names_the_parameter(make, match):
    with pytest.raises((TypeError, ValueError), match=match):
        make()


def test_modulus_registry_round_trips():
    for m in (ae.KelvinVoigt(1e6, 3.0), ZENER, ae.Prony(0.0, [1e5, 2e5], [1e-3, 1e-1]), ae.PowerLaw(1e3, 0.2, 1e-3)):
        d = m.to_dict()
        assert d["model"] in MODULI and modulus_from_dict(d) == m


# -- walls, scenes, files -----------------------------------------------------------------------------
def test_wall_reuses_the_elastic_operator_at_its_reference_modulus():
    wall = ae.ViscoelasticLayer(ZENER, 0.45, 1e-6)
    k = np.geomspace(1e3, 1e9, 7)
    assert np.array_equal(wall.compliance(k), ae.ElasticLayer(3e6, 0.45, 1e-6).compliance(k))
    Cw = wall.complex_compliance(k, F0)
    assert np.allclose(Cw, ae.ElasticLayer(3e6, 0.45, 1e-6).compliance(k) * 3e6 / ZENER.complex_modulus(2 * math.pi * F0))
    assert wall.at_frequency(F0) == ae.ElasticLayer(abs(complex(ZENER.complex_modulus(2 * math.pi * F0))), 0.45, 1e-6)


def test_describe_and_scene_toml_round_trip():
    for wall in (ae.ViscoelasticHalfSpace(ae.KelvinVoigt(1e6, 100.0), 0.5),
                 ae.ViscoelasticLayer(ae.Prony(1e4, [1e5, 2e5], [1e-3, 1e-2]), 0.45, 1e-6),
                 ae.ViscoelasticLayer(ae.PowerLaw(1e3, 0.2, 1e-3), 0.5, 5e-6)):
        scene = ae.Scene(PROBE, FLUID, wall, ae.Oscillation(20e-9, 2e-9, F0))
        text = str(scene.describe())
        assert "viscoelastic" in text and "|E*(omega)|" in text and "tan delta" in text
        assert scene.describe().coupling == "two-way"
        toml = scene_to_toml(scene)
        assert "modulus" in toml and scene_from_toml(toml) == scene
        assert ae.Scene.from_dict(scene.to_dict()) == scene


def test_scene_file_error_points_at_the_wall():
    toml = scene_to_toml(ae.Scene(PROBE, FLUID, ae.ViscoelasticHalfSpace(ZENER, 0.5), ae.Oscillation(20e-9, 2e-9, F0)))
    bad = toml.replace("glassy_modulus = 3000000.0", "glassy_modulus = 1.0")
    with pytest.raises(ValueError, match=r"wall.modulus: .*glassy_modulus must be > rubbery_modulus"):
        scene_from_toml(bad)


# -- linear_response ------------------------------------------------------------------------------------
def _lr(wall, gaps, freqs, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.linear_response(PROBE, FLUID, wall, gaps, freqs, **kw)


@pytest.mark.parametrize("half_space", [True, False])
def test_linear_response_glassy_and_rubbery_limits(half_space):
    gaps, f = [20e-9, 60e-9], 100.0
    mk = (lambda m: ae.ViscoelasticHalfSpace(m, 0.5)) if half_space else (lambda m: ae.ViscoelasticLayer(m, 0.45, 1e-6))
    omega = 2 * math.pi * f
    for tau, E in ((1e5 / omega, 3e6), (1e-5 / omega, 3e5)):
        wall = mk(_zener(tau))
        ve, el = _lr(wall, gaps, [f]), _lr(wall.at_modulus(E), gaps, [f])
        g_ve = ve.G_storage.to_numpy() + 1j * ve.G_loss.to_numpy()
        g_el = el.G_storage.to_numpy() + 1j * el.G_loss.to_numpy()
        assert np.all(np.abs(g_ve - g_el) < 1e-3 * np.abs(g_el))
        # and the storage part alone (it carries the wall's whole effect) to its own 1e-2
        assert np.allclose(ve.G_storage, el.G_storage, rtol=1e-2)


def test_linear_response_static_state_is_relaxed_under_surface_forces():
    vdw = (ae.VanDerWaals(1e-20),)
    wall = ae.ViscoelasticLayer(_zener(1e-3), 0.45, 1e-6)
    ve = _lr(wall, [20e-9], [1e-4], surface_forces=vdw)  # omega tau ~ 6e-7: rubbery
    el = _lr(wall.at_modulus(3e5), [20e-9], [1e-4], surface_forces=vdw)
    assert ve.static_deflection.iloc[0] == pytest.approx(el.static_deflection.iloc[0], rel=1e-6)
    assert ve.G_storage.iloc[0] == pytest.approx(el.G_storage.iloc[0], rel=1e-3)
    with pytest.raises(ValueError, match="no relaxed"):
        _lr(ae.ViscoelasticHalfSpace(ae.PowerLaw(1e3, 0.2), 0.5), [20e-9], [1.0], surface_forces=vdw)


def test_kelvin_voigt_half_space_approaches_first_order_asymptote_with_complex_modulus():
    """G* - i G''_rigid -> G'_1(E) E / (E + i omega eta), relative error ~ (D_c / D)^1.5."""
    E = 3e7
    wall = ae.ViscoelasticHalfSpace(ae.KelvinVoigt.from_retardation_time(E, TAU0), 0.5)  # omega eta = E
    d_c = weak_coupling_distance(PROBE, FLUID, wall, F0)
    gaps = np.array([3e-7, 1e-6])
    assert np.all(gaps / d_c > 20)
    df = _lr(wall, gaps, [F0], preset="accurate")
    first = weak_coupling_stiffness(PROBE, FLUID, wall, gaps, F0)
    # the asymptote's loss part is negative and as large as its storage part (omega eta = E)
    assert np.all(first.imag < 0) and np.allclose(-first.imag, first.real, rtol=1e-12)
    got = df.G_storage.to_numpy() + 1j * (df.G_loss - df.G_loss_rigid).to_numpy()
    err = np.abs(got / first - 1.0)
    assert err[0] < 1.5e-2 and err[1] < 3e-3
    # the error is the second order: it falls like D^-1.5
    assert err[0] / err[1] == pytest.approx((gaps[1] / gaps[0]) ** 1.5, rel=0.2)


# -- simulate -----------------------------------------------------------------------------------------
def _sim(wall, motion, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.simulate(ae.Scene(PROBE, FLUID, wall, motion), **kw)


@pytest.mark.parametrize("limit", ["glassy", "rubbery"])
def test_simulate_glassy_and_rubbery_limits_equal_elastic_runs(limit):
    motion = ae.Oscillation(20e-9, 4e-9, F0, cycles=1)
    omega = 2 * math.pi * F0
    tau, E = (1e5 / omega, 3e6) if limit == "glassy" else (1e-5 / omega, 3e5)
    wall = ae.ViscoelasticLayer(_zener(tau), 0.45, 1e-6)
    ve = _sim(wall, motion, samples=16)
    el = _sim(wall.at_modulus(E), motion, samples=16, coupling="two-way")
    assert ve.stats.regime == "two-way"
    assert np.abs(ve.force - el.force).max() < 1e-3 * np.abs(el.force).max()
    assert np.abs(ve.deflection - el.deflection).max() < 2e-3 * np.abs(el.deflection).max()


@pytest.mark.parametrize("wall", [ae.ViscoelasticLayer(ZENER, 0.45, 1e-6), ae.ViscoelasticHalfSpace(ZENER, 0.5)],
                         ids=["zener-layer", "zener-half-space"])
def test_small_oscillation_matches_linear_response(wall, tmp_path):
    gap = 20e-9
    res = _sim(wall, ae.Oscillation(gap, 0.01 * gap, F0, cycles=4), samples=32)
    _check_against_linear_response(res, wall, gap)
    if isinstance(wall, ae.ViscoelasticLayer):  # a result file keeps the viscoelastic scene
        ae.write_result(res, tmp_path / "ve.h5")
        back = ae.read_result(tmp_path / "ve.h5")
        assert back.scene == res.scene and np.array_equal(back.force, res.force)


def _check_against_linear_response(res, wall, gap, f=F0, tol=1e-2):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TransientWarning: the fit resolves the last 1e-5 of the transient
        fit = complex_modulus(res, frequency=f, discard_transient=True)
    lin = _lr(wall, [gap], [f]).iloc[0]
    mag = abs(complex(lin.G_storage, lin.G_loss))
    # the wall matters: G' is a sizeable fraction of G'' and G'' is well below the rigid value
    assert lin.G_storage > 0.1 * lin.G_loss and lin.G_loss < 0.8 * lin.G_loss_rigid
    assert abs(fit.G_storage - lin.G_storage) < tol * mag
    assert abs(fit.G_loss - lin.G_loss) < tol * mag


def test_simulate_rejects_what_it_cannot_do():
    wall = ae.ViscoelasticHalfSpace(ZENER, 0.5)
    with pytest.raises(ValueError, match="coupling='one-way' is not available for a viscoelastic wall"):
        _sim(wall, ae.Oscillation(20e-9, 2e-9, F0), coupling="one-way")
    scene = ae.Scene(PROBE, FLUID, ae.ViscoelasticHalfSpace(ae.PowerLaw(1e5, 0.2), 0.5),
                     ae.Oscillation(20e-9, 2e-9, F0), (ae.VanDerWaals(1e-20),))
    with pytest.raises(ValueError, match="no relaxed"):
        ae.simulate(scene)


def test_kelvin_voigt_small_oscillation_matches_linear_response():
    """The dashpot as a viscous term of the wall rows (no internal variables)."""
    wall = ae.ViscoelasticLayer(ae.KelvinVoigt.from_retardation_time(3e5, TAU0), 0.45, 1e-6)
    res = _sim(wall, ae.Oscillation(20e-9, 0.2e-9, F0, cycles=4), samples=32)
    _check_against_linear_response(res, wall, 20e-9)


@pytest.mark.slow
def test_power_law_small_oscillation_matches_linear_response():
    """The fitted Prony series (error <= 1e-2 of E* over 1e-2..1e2 f) against the exact E*(omega)."""
    wall = ae.ViscoelasticLayer(ae.PowerLaw(1e6, 0.2, TAU0), 0.45, 1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.AccuracyWarning)
        res = _sim(wall, ae.Oscillation(20e-9, 0.2e-9, F0, cycles=4), samples=32)
    _check_against_linear_response(res, wall, 20e-9)


@pytest.mark.parametrize("modulus, cantilever", [
    (ae.Prony(1e5, [1e6, 5e5], [1e-4, 1e-2]), None),
    (ae.Prony(1e5, [1e6, 5e5], [1e-4, 1e-2]), ae.Cantilever(0.3, 2e-9)),
    (ae.KelvinVoigt(1e6, 300.0), None),
], ids=["prony", "prony-cantilever", "kelvin-voigt"])
def test_viscoelastic_jacobian_matches_finite_differences(modulus, cantilever):
    from afm_ehd.solvers.problem import Problem
    from afm_ehd.solvers.state import System

    s = ae.Scene(PROBE, FLUID, ae.ViscoelasticLayer(modulus, 0.45, 0.5e-6), ae.Oscillation(20e-9, 10e-9, 100.0),
                 (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9)), cantilever=cantilever)
    pb = Problem(s, COARSE)
    system = System(pb)
    assert ("relaxation" in system.slices) == isinstance(modulus, ae.Prony)
    rng = np.random.default_rng(4)
    parts = dict(pressure=pb.p_scale * 0.1 * rng.standard_normal(pb.N - 1), deflection=1e-9 * rng.standard_normal(pb.N))
    if cantilever is not None:
        parts["apex"] = 18e-9
    if "relaxation" in system.slices:
        parts["relaxation"] = 1e-9 * rng.standard_normal(system.slices["relaxation"].stop
                                                         - system.slices["relaxation"].start)
    x = system.join(**parts)
    t, a0, xdot0 = 0.3 / s.motion.frequency, 1e4, 1e-6 * rng.standard_normal(x.size)
    assert jacobian_error(system, t, x, a0, xdot0) < 1e-6


def test_elastic_scene_state_is_unchanged():
    """An elastic wall gets exactly the blocks it had: no relaxation unknowns, no viscous term."""
    from afm_ehd.solvers.problem import Problem
    from afm_ehd.solvers.state import DeflectionBlock, System

    pb = Problem(ae.Scene(PROBE, FLUID, ae.ElasticLayer(1e6, 0.45, 1e-6), ae.Oscillation(20e-9, 2e-9, F0)), COARSE)
    system = System(pb)
    assert pb.relaxation is None and list(system.slices) == ["pressure", "deflection"]
    assert type(system.blocks[1]) is DeflectionBlock and system.size == 2 * pb.N - 1


def test_approach_from_rest_in_the_glassy_limit_and_the_long_memory_warning():
    """An approach on a wall that relaxes 1000x slower than the ramp: glassy from rest; a steady start warns."""
    motion = ae.Approach(100e-9, 20e-9, 1e-5)
    wall = ae.ViscoelasticHalfSpace(_zener(1e3 * motion.duration), 0.45)
    ve = _sim(wall, motion, samples=16, initial="rest", preset="fast")
    el = _sim(wall.at_modulus(3e6), motion, samples=16, initial="rest", coupling="two-way", preset="fast")
    assert np.abs(ve.force - el.force).max() < 1e-3 * np.abs(el.force).max()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _sim(wall, motion, samples=16, preset="fast")
    assert any(issubclass(w.category, ae.AccuracyWarning) and "longest relaxation time" in str(w.message)
               for w in caught)


def test_elastic_only_closed_forms_refuse_viscoelastic_walls():
    from afm_ehd.solvers.asymptotes import approach_force_first_order

    with pytest.raises(ValueError, match="needs an elastic wall"):
        approach_force_first_order(PROBE, FLUID, ae.ViscoelasticHalfSpace(ZENER, 0.5), 50e-9, 1e-6)


def test_linear_response_with_slip_takes_the_slip_into_the_viscoelastic_solve():
    # glassy limit with slip: the viscoelastic solve must carry the slip's outer pressure, far drag and G_loss_rigid
    # exactly as the elastic one does at the glassy modulus
    gaps, f = [20e-9, 60e-9], 100.0
    wall = ae.ViscoelasticLayer(_zener(1e5 / (2 * math.pi * f)), 0.45, 1e-6)
    slip = ae.Slip(probe=20e-9, wall=5e-9)
    ve = _lr(wall, gaps, [f], slip=slip)
    el = _lr(wall.at_modulus(3e6), gaps, [f], slip=slip)
    no_slip = _lr(wall, gaps, [f])
    g_ve = ve.G_storage.to_numpy() + 1j * ve.G_loss.to_numpy()
    g_el = el.G_storage.to_numpy() + 1j * el.G_loss.to_numpy()
    assert np.all(np.abs(g_ve - g_el) < 1e-3 * np.abs(g_el))
    np.testing.assert_allclose(ve.G_loss_rigid, el.G_loss_rigid, rtol=1e-14)
    assert np.all(ve.G_loss.to_numpy() < 0.9 * no_slip.G_loss.to_numpy())   # slip lowers the dissipation


def test_linear_response_viscoelastic_follows_a_non_parabolic_probe():
    # the viscoelastic solve takes the same far field as the elastic one: for an exact sphere the profile's
    # quadrature, not the paraboloid's closed forms (glassy limit: equal to the elastic wall at E_g)
    gaps, f = [20e-9, 60e-9], 100.0
    probe = ae.Sphere(PROBE.radius, "exact")
    wall = ae.ViscoelasticHalfSpace(_zener(1e5 / (2 * math.pi * f)), 0.45)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        ve = ae.linear_response(probe, FLUID, wall, gaps, [f])
        el = ae.linear_response(probe, FLUID, wall.at_modulus(3e6), gaps, [f])
    g_ve = ve.G_storage.to_numpy() + 1j * ve.G_loss.to_numpy()
    g_el = el.G_storage.to_numpy() + 1j * el.G_loss.to_numpy()
    assert np.all(np.abs(g_ve - g_el) < 1e-3 * np.abs(g_el))
