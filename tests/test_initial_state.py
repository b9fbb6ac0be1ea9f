"""Issue 17 item 5: the state at the first sample is explicit and meets the tolerance."""
import numpy as np
import pytest

import afm_ehd as ae

R, MU, V = 10e-6, 1e-3, 1e-5
WALL = ae.ElasticHalfSpace(3e6, 0.45)


def test_steady_start_is_the_state_of_a_motion_that_has_been_going_on_for_long():
    # a run from 200 nm has long forgotten its start when it passes 100 nm: a run starting there with
    # initial="steady" must begin in that state (the old one-way start was 2.4e-4 / 3.6e-4 off at tolerance 1e-4)
    long = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), WALL, ae.Approach(200e-9, 50e-9, V)), tolerance=1e-4,
                       samples=150)
    i = 100
    assert long.apex_height[i] == pytest.approx(100e-9, rel=1e-12)
    short = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), WALL, ae.Approach(100e-9, 50e-9, V)), tolerance=1e-4,
                        samples=50)  # default for a ramp: initial="steady"
    assert abs(short.force[0] / long.force[i] - 1) < 5e-5
    assert abs(short.deflection[0] / long.deflection[i] - 1) < 5e-5
    assert short.regime[0] == "two-way"


def test_rest_start_is_an_impulsive_start_from_the_static_state():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), WALL, ae.Approach(100e-9, 50e-9, V), (ae.VanDerWaals(1e-20),))
    rest = ae.simulate(s, tolerance=1e-3, samples=20, initial="rest")
    steady = ae.simulate(s, tolerance=1e-3, samples=20)
    # no lubrication pressure at the first sample (only the far field beyond the grid moves with the sphere),
    # the wall deformed by the attraction alone (towards the sphere: w < 0)
    assert 0 < rest.force_components["hydrodynamic"][0] < 1e-2 * steady.force_components["hydrodynamic"][0]
    assert rest.deflection[0] < 0
    # the impulsive start's transient decays: both agree at the end
    assert abs(rest.force[-1] / steady.force[-1] - 1) < 1e-3


def test_oscillation_starts_at_rest_by_default_and_initial_is_checked():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), WALL, ae.Oscillation(20e-9, 10e-9, 100.0))
    a = ae.simulate(s, preset="fast", samples=16)
    b = ae.simulate(s, preset="fast", samples=16, initial="rest")
    np.testing.assert_array_equal(a.force, b.force)
    with pytest.raises(ValueError, match="initial must be one of"):
        ae.simulate(s, initial="moving")
