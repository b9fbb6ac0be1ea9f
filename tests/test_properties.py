"""Property-based checks (hypothesis) over the physically legal parameter box.

Kept small (a few dozen examples) so the default run stays fast; each
property must hold for every drawn scene.
"""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import afm_ehd as ae

log_uniform = lambda lo, hi: st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0**x)  # noqa: E731

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def walls(draw, c):
    kind = draw(st.sampled_from(["half-space", "thin", "thick"]))
    E = draw(log_uniform(1e3, 1e10))
    nu = draw(st.sampled_from([-0.5, 0.0, 0.3, 0.45, 0.5]))
    if kind == "half-space":
        return ae.ElasticHalfSpace(E, nu)
    ratio = 1e-3 if kind == "thin" else draw(st.sampled_from([5.0, 100.0]))
    return ae.ElasticLayer(E, nu, ratio * c)


@pytest.mark.slow  # about 9 s; passivity of the rigid and layer cases stays checked in test_linear_response
@SETTINGS
@given(R=log_uniform(1e-6, 1e-3), D=log_uniform(3e-9, 3e-7), f=log_uniform(1e-2, 1e4), data=st.data())
def test_linear_response_is_finite_and_passive(R, D, f, data):
    wall = data.draw(walls(math.sqrt(2 * R * D)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        df = ae.linear_response(ae.Sphere(R), ae.Fluid(1e-3), wall, [D], [f], resolution="fast")
    row = df.iloc[0]
    assert np.isfinite(row.G_storage) and np.isfinite(row.G_loss)
    # a passive elastic wall stores energy and the liquid dissipates it
    assert row.G_loss > 0
    assert row.G_storage >= -1e-9 * row.G_loss


@SETTINGS
@given(R=log_uniform(1e-6, 1e-3), D=log_uniform(3e-9, 3e-7), f=log_uniform(1e-2, 1e4), nu=st.sampled_from([0.0, 0.45, 0.5]))
def test_rigid_limit_is_recovered_as_the_wall_stiffens(R, D, f, nu):
    probe, fluid = ae.Sphere(R), ae.Fluid(1e-3)
    ratios = []
    for E in (1e9, 1e11):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ae.ModelValidityWarning)
            row = ae.linear_response(probe, fluid, ae.ElasticHalfSpace(E, nu), [D], [f], resolution="fast").iloc[0]
        ratios.append(abs(row.G_loss / row.G_loss_rigid - 1) + abs(row.G_storage) / row.G_loss)
    assert ratios[1] <= ratios[0] + 1e-9
    assert ratios[1] < 1e-2 or ratios[1] < 0.2 * ratios[0]


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(E=log_uniform(1e5, 1e10), nu=st.sampled_from([0.0, 0.45, 0.5]), speed=log_uniform(1e-8, 1e-5))
def test_hydrodynamic_approach_is_repulsive_and_finite(E, nu, speed):
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(E, nu), ae.Approach(60e-9, 10e-9, speed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        res = ae.simulate(scene, preset="fast", samples=16)
    for a in (res.force, res.gap, res.deflection):
        assert np.all(np.isfinite(a))
    assert np.all(res.force[1:] > 0)
    assert np.all(res.deflection[1:] > 0)  # pushed away from the sphere


@pytest.mark.slow  # about 10 s; linearity in amplitude is also checked by the cross-validation tests
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(E=log_uniform(1e5, 1e9), nu=st.sampled_from([0.0, 0.45, 0.5]), f=log_uniform(10.0, 1e4),
       kind=st.sampled_from(["half-space", "layer"]))
def test_small_oscillation_response_is_linear_in_amplitude(E, nu, f, kind):
    """Doubling a small amplitude doubles the force oscillation (to O(h0/D) = 2e-3)."""
    R, D = 10e-6, 10e-9
    wall = ae.ElasticHalfSpace(E, nu) if kind == "half-space" else ae.ElasticLayer(E, nu, 1e-6)
    swings = []
    for a in (1e-3 * D, 2e-3 * D):
        scene = ae.Scene(ae.Sphere(R), ae.Fluid(0.1), wall, ae.Oscillation(D, a, f, cycles=1))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ae.ModelValidityWarning)
            res = ae.simulate(scene, tolerance=1e-3, samples=32)
        swings.append(res.force - res.force[0])
    assert np.all(np.isfinite(swings[1]))
    assert np.abs(swings[1] - 2.0 * swings[0]).max() < 2e-2 * np.abs(swings[1]).max()
