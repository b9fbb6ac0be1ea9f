"""Forward sensitivities of time-domain runs (afm_ehd.solvers.sensitivity) against central differences of
whole runs, and their pieces against the assembled Jacobian.

The runs share one grid and wall operator through the fit cache's discretisation memo (as the force-curve
fit does), so a difference of two runs differentiates the same spatial discretisation; the time step is
tight (rtol 1e-4), so both approach the semi-discrete derivative. Errors are the largest over the output
samples relative to the largest derivative.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting.cache import OperatorCache
from afm_ehd.analysis.fitting.forcecurve import _CacheMemo
from afm_ehd.solvers._setup import reuse_discretisations
from afm_ehd.solvers.sensitivity import LawParameter, Tangent, simulate_sensitivities

R = 10e-6
BASE = dict(E=1e6, nu=0.45, mu=1e-3, offset=1e-9, A=1e-20, psi=0.03, k=5.0, L=None)
OPTS = dict(rtol=1e-4, resolution="fast", samples=12)
#: relative step of each whole-run difference (offset: of 1 nm): 1e-4 drowned the weakly felt parameters (E, A
#: at gaps >= 20 nm) in the runs' step-sequence noise
STEPS = {"E": 1e-2, "nu": 1e-2, "mu": 1e-2, "offset": 1e-2, "A": 1e-2, "psi": 1e-2, "k": 1e-2}
#: What the whole-run differences resolve at this rtol and step (truncation ~1e-4, step-sequence noise of the runs
#: up to ~7e-4 measured for E and nu on a cantilever); dropping a term of the tangent (the rate terms: 0.4) is far
#: above it. At tolerance 1e-5 on a 150 -> 5 nm ramp the agreement is 2e-6..5e-5 (too slow for the suite).
REFERENCE_ERROR = 2e-3
NAMES = {"E": "E", "nu": "nu", "mu": "viscosity", "offset": "offset", "A": "A", "psi": "psi", "k": "spring_constant"}


def _laws(v):
    laws = [ae.VanDerWaals(v["A"])]
    if v.get("dl"):
        laws.append(ae.DoubleLayer(v["psi"], debye_length=10e-9))
    return laws


def _scene(v, cantilever=True, top=60e-9, bottom=20e-9, speed=5e-6):
    # at rest for the first samples: the steady start is then the static state, whose derivative is exact
    t = np.linspace(0.0, (top - bottom) / speed, 13)
    z = np.minimum(top, top - speed * (t - t[2]))
    wall = ae.ElasticHalfSpace(v["E"], v["nu"]) if v["L"] is None else ae.ElasticLayer(v["E"], v["nu"], v["L"])
    if v.get("rigid"):
        wall = ae.RigidWall()
    if cantilever:
        return ae.Scene(ae.Sphere(R), ae.Fluid(v["mu"]), wall, ae.MeasuredMotion(t, z), _laws(v),
                        cantilever=ae.Cantilever(v["k"], v["offset"]))
    return ae.Scene(ae.Sphere(R), ae.Fluid(v["mu"]), wall, ae.MeasuredMotion(t, z + v["offset"]), _laws(v))


def _spec(key, v):
    if key in ("A", "psi"):
        h = STEPS[key] * v[key]
        return LawParameter(_laws({**v, key: v[key] + h}), _laws({**v, key: v[key] - h}), h)
    return None


def _output(res, cantilever):
    return res.cantilever_deflection if cantilever else res.force


def _compare(keys, cantilever=True, opts=None, top=60e-9, **changes):
    """Largest relative error of each parameter's sensitivity against a central difference of whole runs."""
    v = {**BASE, **changes}
    opts = {**OPTS, **(opts or {})}
    memo = _CacheMemo(OperatorCache("fast", 1.0), "fast", 1.0)
    errors = {}
    with warnings.catch_warnings(), reuse_discretisations(memo):
        warnings.simplefilter("ignore")
        params = {NAMES[k]: _spec(k, v) for k in keys}
        res, sens = simulate_sensitivities(_scene(v, cantilever, top), params, **opts)
        base = _output(res, cantilever)
        for k in keys:
            h = STEPS[k] * (1e-9 if k == "offset" else v[k])
            up = _output(ae.simulate(_scene({**v, k: v[k] + h}, cantilever, top), **opts), cantilever)
            down = _output(ae.simulate(_scene({**v, k: v[k] - h}, cantilever, top), **opts), cantilever)
            fd = (up - down) / (2.0 * h)
            got = (sens.cantilever_deflection if cantilever else sens.force)[NAMES[k]]
            errors[k] = float(np.abs(got - fd).max() / np.abs(fd).max())
    return errors, res, sens, base


@pytest.mark.slow
@pytest.mark.parametrize("cantilever", [True, False])
def test_half_space_against_whole_runs(cantilever):
    keys = ("E", "nu", "mu", "offset", "A") + (("k",) if cantilever else ())
    errors, res, _, _ = _compare(keys, cantilever)
    assert set(res.regime) == {"two-way"}
    for k, e in errors.items():
        assert e < REFERENCE_ERROR, (k, errors)


@pytest.mark.slow
def test_bonded_layer_with_double_layer_against_whole_runs():
    errors, _, _, _ = _compare(("E", "mu", "offset", "A", "psi"), True, L=1e-6, dl=True)
    for k, e in errors.items():
        assert e < REFERENCE_ERROR, (k, errors)


@pytest.mark.slow
def test_one_way_regime_against_whole_runs():
    """A stiff wall without cantilever runs one-way coupled: the quasi-static formulas differentiated."""
    errors, res, _, _ = _compare(("E", "mu", "offset", "A"), False, E=1e9)
    assert set(res.regime) == {"one-way"}
    for k, e in errors.items():
        assert e < 1e-4, (k, errors)


@pytest.mark.slow
def test_rigid_wall_without_cantilever():
    errors, res, _, _ = _compare(("mu", "offset", "A"), False, rigid=True)
    assert set(res.regime) == {"rigid"}
    for k, e in errors.items():
        assert e < 1e-4, (k, errors)


@pytest.mark.slow
def test_results_unchanged_and_modes_agree():
    """The run with sensitivities is the run without (same floats); the iterated tangent (default) is the
    refactorised one to its tolerance."""
    v = dict(BASE)
    memo = _CacheMemo(OperatorCache("fast", 1.0), "fast", 1.0)
    with warnings.catch_warnings(), reuse_discretisations(memo):
        warnings.simplefilter("ignore")
        plain = ae.simulate(_scene(v), **OPTS)
        res, fast = simulate_sensitivities(_scene(v), ("E", "viscosity", "offset"), **OPTS)
        _, exact = simulate_sensitivities(_scene(v), ("E", "viscosity", "offset"), exact=True, **OPTS)
    np.testing.assert_array_equal(res.force, plain.force)
    np.testing.assert_array_equal(res.cantilever_deflection, plain.cantilever_deflection)
    assert fast.counts["iterations"] > 0 and exact.counts["factorisations"] >= res.stats.steps
    for n in ("E", "viscosity", "offset"):
        scale = np.abs(exact.force[n]).max()
        assert np.abs(fast.force[n] - exact.force[n]).max() < 1e-5 * scale
    # the offset moves the rest height one for one: the deflection's derivative starts at -1 + dZ/doffset
    np.testing.assert_allclose(fast.cantilever_deflection["offset"], fast.apex_height["offset"] - 1.0)


def test_quick_whole_run_check_without_cantilever():
    """The default run's check (the slow tests above are tighter): a coarse step, two parameters whose
    derivatives use every piece of the tangent (the gap shift of the offset, the mu scalings)."""
    errors, _, _, _ = _compare(("mu", "offset"), False, opts={"rtol": 1e-3}, top=100e-9)
    for k, e in errors.items():
        assert e < 1e-4, (k, errors)


def _state(cantilever):
    """A state with open gaps and random pressures, deflections and rates (the Jacobian identities hold at
    any state), and its problem's tangent."""
    from afm_ehd.solvers.problem import Problem
    from afm_ehd.solvers.state import System

    sc = _scene({**BASE, "dl": True}, cantilever)
    pb = Problem(sc, "fast")
    system = System(pb)
    rng = np.random.default_rng(1)
    parts = {"pressure": rng.standard_normal(pb.N - 1) * pb.p_scale,
             "deflection": 0.1 * rng.standard_normal(pb.N) * pb.h_min_scale}
    if cantilever:
        parts["apex"] = 3.0 * pb.h_min_scale
    x = system.join(**parts)
    xdot = rng.standard_normal(system.size) * system.scale / sc.motion.time_scale
    tan = Tangent(pb, {"E": None, "viscosity": None, "offset": None})
    tan.system = system
    t = sc.motion.start_time + 0.5 * sc.motion.duration
    return system, tan, system.evaluate(t, x, xdot), rng


@pytest.mark.parametrize("cantilever", [True, False])
def test_jacobian_products_match_the_assembled_jacobian(cantilever):
    system, tan, ev, rng = _state(cantilever)
    V = rng.standard_normal((system.size, 3)) * system.scale[:, None]
    a0 = 3.7e4
    J = system.jacobian(ev, a0)
    got = tan.jacobian_times(ev, a0, V)
    want = J @ V
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-11 * np.abs(want).max())
    # the rate part is the a0-linear part of the Jacobian
    rate = (system.jacobian(ev, 2.0 * a0) - J) / a0 @ V
    np.testing.assert_allclose(tan.rate_times(ev, V), rate, rtol=1e-7, atol=1e-9 * np.abs(rate).max())


def test_unsupported_parameters_are_refused():
    sc = _scene(dict(BASE), cantilever=False)
    with pytest.raises(ValueError, match="no cantilever"):
        simulate_sensitivities(sc, ["spring_constant"], **OPTS)
    with pytest.raises(ValueError, match="unknown parameter"):
        simulate_sensitivities(sc, ["A"], **OPTS)
    with pytest.raises(ValueError, match="LawParameter step"):
        LawParameter((), (), 0.0)


def _moving_scene(v, cantilever, top=30e-9, bottom=15e-9, speed=50e-6):
    """Moving from the first sample on (no rest): the quasi-steady start has a rate that depends on the
    parameters; a soft wall close in and fast, so that rate matters (coupling number ~0.3 at the start)."""
    t = np.linspace(0.0, (top - bottom) / speed, 9)
    z = top - speed * t
    wall = ae.ElasticHalfSpace(v["E"], v["nu"])
    if cantilever:
        return ae.Scene(ae.Sphere(R), ae.Fluid(v["mu"]), wall, ae.MeasuredMotion(t, z), _laws(v),
                        cantilever=ae.Cantilever(v["k"], v["offset"]))
    return ae.Scene(ae.Sphere(R), ae.Fluid(v["mu"]), wall, ae.MeasuredMotion(t, z + v["offset"]), _laws(v))


def _compare_moving(keys, cantilever):
    v = {**BASE, "E": 1e5}
    opts = dict(rtol=1e-4, resolution="fast", samples=8)
    memo = _CacheMemo(OperatorCache("fast", 1.0), "fast", 1.0)
    errors = {}
    with warnings.catch_warnings(), reuse_discretisations(memo):
        warnings.simplefilter("ignore")
        res, sens = simulate_sensitivities(_moving_scene(v, cantilever), {NAMES[k]: _spec(k, v) for k in keys},
                                           **opts)
        for k in keys:
            h = STEPS[k] * (1e-9 if k == "offset" else v[k])
            up = _output(ae.simulate(_moving_scene({**v, k: v[k] + h}, cantilever), **opts), cantilever)
            down = _output(ae.simulate(_moving_scene({**v, k: v[k] - h}, cantilever), **opts), cantilever)
            fd = (up - down) / (2.0 * h)
            got = (sens.cantilever_deflection if cantilever else sens.force)[NAMES[k]]
            errors[k] = float(np.abs(got - fd).max() / np.abs(fd).max())
    return errors, res


def test_steady_start_against_whole_runs():
    """The quasi-steady start differentiated with its rate (the steady-state solve's own dependence on the
    parameters): 3.3e-5 (E) and 3.5e-6 (offset) of the largest derivative against whole-run differences;
    with the start's rate held fixed (the previous tangent) 0.21 and 0.19, 0.56 of the first sample's."""
    errors, res = _compare_moving(("E", "offset"), False)
    assert set(res.regime) == {"two-way"}
    for k, e in errors.items():
        assert e < 1e-3, (k, errors)


@pytest.mark.slow
def test_steady_start_on_a_cantilever_against_whole_runs():
    """As above on a cantilever, every built-in kind of parameter (measured 4e-5 at most; the rate held
    fixed: 0.08-0.21)."""
    errors, _ = _compare_moving(("E", "mu", "offset", "A", "k"), True)
    for k, e in errors.items():
        assert e < 1e-3, (k, errors)
