"""Issue 17 item 8: every tolerance in the documented range works over the parameter box."""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import afm_ehd as ae
from afm_ehd.solvers.accuracy import MIN_TOLERANCE


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0**x)


def _scene(R, D, E, nu, ratio, kind, speed, forces):
    wall = ae.ElasticHalfSpace(E, nu) if ratio is None else ae.ElasticLayer(E, nu, ratio * math.sqrt(R * D))
    motion = {"approach": ae.Approach(3 * D, D, speed), "recession": ae.Recession(D, 3 * D, speed),
              "oscillation": ae.Oscillation(2 * D, D, speed / (2 * math.pi * D))}[kind]
    laws = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=10e-9)) if forces else ()
    with warnings.catch_warnings():
        # the box's corner (R = 1 um, gaps to 3 D = 300 nm) is outside lubrication: this checks that runs end well
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, motion, laws)


def _check(scene, tolerance):
    """Completes, or ends in a physical event (snap-in, gap closed) with its partial result; never a
    ConvergenceError inside the documented tolerance range."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = ae.simulate(scene, tolerance=tolerance, samples=8)
        except (ae.SnapInError, ae.GapClosedError) as exc:
            assert exc.time is not None and np.isfinite(exc.gap)
            return
    assert res.stats.message == "completed"
    assert np.all(np.isfinite(res.force)) and np.all(np.isfinite(res.deflection))


BOX = dict(R=log_uniform(1e-6, 1e-4), D=log_uniform(5e-9, 1e-7), E=log_uniform(1e5, 1e9),
           nu=st.sampled_from([0.3, 0.45, 0.5]), ratio=st.sampled_from([None, 0.3, 3.0]),
           kind=st.sampled_from(["approach", "recession", "oscillation"]), speed=log_uniform(1e-8, 1e-5),
           forces=st.booleans(), tolerance=log_uniform(MIN_TOLERANCE, 0.1))


@settings(max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(**BOX)
def test_random_scenes_and_tolerances_in_the_documented_range(R, D, E, nu, ratio, kind, speed, forces, tolerance):
    # fast variant: the tolerance is capped at 1e-4 from below in the default run (cost grows like tol^-1/2)
    _check(_scene(R, D, E, nu, ratio, kind, speed, forces), max(tolerance, 1e-4))


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**BOX)
def test_random_scenes_and_tolerances_over_the_full_range(R, D, E, nu, ratio, kind, speed, forces, tolerance):
    _check(_scene(R, D, E, nu, ratio, kind, speed, forces), tolerance)


@pytest.mark.slow
@pytest.mark.parametrize("kwargs", [{"tolerance": 1e-6}, {"tolerance": 1e-5, "resolution": "reference"}],
                         ids=["1e-6", "reference-grid"])
def test_issue_scene_works_at_the_tightest_tolerance(kwargs):
    # raised ConvergenceError at t = 3.7e-10 s (1e-6) / at the start (reference grid) with the old one-way start
    sc = ae.Scene(ae.Sphere(12e-6), ae.Fluid(0.018), ae.ElasticLayer(7.3e5, 0.5, 350e-9), ae.Approach(8.4e-9, 2.7e-9, 1e-5))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.AccuracyWarning)
        res = ae.simulate(sc, **kwargs)
    assert res.stats.message == "completed" and np.all(np.isfinite(res.force))
