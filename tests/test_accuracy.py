"""The tolerance contract: controls from a tolerance, what is promised, and when it is not."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.solvers.accuracy import MIN_TOLERANCE, PRESETS, controls


def test_controls_tighten_with_the_tolerance():
    loose, tight = controls(tolerance=1e-2), controls(tolerance=1e-5)
    assert tight.rtol < loose.rtol and tight.domain > loose.domain
    assert loose.tolerance == 1e-2 and tight.tolerance == 1e-5
    assert controls("accurate").tolerance == PRESETS["accurate"]


@pytest.mark.parametrize("kw, exc, fragment", [
    (dict(tolerance=MIN_TOLERANCE / 2), ValueError, "tolerance must be in [1e-06, 0.1]"),
    (dict(tolerance=0.5), ValueError, "tolerance must be in"),
    (dict(preset="bogus", tolerance=1e-3), ValueError, "preset must be one of"),
    (dict(rtol=1.0), ValueError, "rtol must be < 1"),
])
def test_controls_reject_bad_requests(kw, exc, fragment):
    with pytest.raises(exc, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        controls(**kw)


def test_overrides_promise_nothing():
    assert math.isnan(controls(tolerance=1e-3, domain=2.0).tolerance)
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticHalfSpace(1e9, 0.45), ae.Oscillation(10e-9, 5e-9, 10.0))
    res = ae.simulate(scene, coupling="one-way", samples=16)
    assert math.isnan(res.stats.tolerance)
    assert ae.simulate(scene, samples=16).stats.tolerance == 1e-3


def test_thin_incompressible_layer_warns_and_promises_what_it_can():
    R, D = 1e-3, 50e-9
    wall = ae.ElasticLayer(1e6, 0.5, 0.01 * math.sqrt(R * D))
    with pytest.warns(ae.AccuracyWarning, match="cannot be met"):
        df = ae.linear_response(ae.Sphere(R), ae.Fluid(1e-3), wall, [D], [10.0], tolerance=1e-5)
    assert df.attrs["tolerance"] == 2e-4
    with warnings.catch_warnings():
        warnings.simplefilter("error", ae.AccuracyWarning)
        df = ae.linear_response(ae.Sphere(R), ae.Fluid(1e-3), wall, [D], [10.0], tolerance=1e-3)
    assert df.attrs["tolerance"] == 1e-3 and np.isfinite(df.G_storage.iloc[0])


@pytest.mark.parametrize("kw, exc, fragment", [
    (dict(resolution="finest"), ValueError, "resolution must be one of"),
    (dict(resolution=12), TypeError, "resolution must be a preset name or a mapping"),
    (dict(resolution={"order": 10, "growth": 1.5}), ValueError, "needs exactly the keys"),
    (dict(resolution={"order": 1, "core_panel": 0.5, "growth": 1.5}), ValueError, r"resolution\['order'\] must be in \[2, 40\]"),
    (dict(resolution={"order": 10, "core_panel": 0.5, "growth": 1.0}), ValueError, r"resolution\['growth'\] must be in \(1, 4\]"),
    (dict(domain=0.01), ValueError, r"domain must be in \[0.1, 100\]"),
    (dict(domain=float("nan")), ValueError, "domain"),
])
def test_expert_overrides_are_checked(kw, exc, fragment):
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.RigidWall(), ae.Oscillation(10e-9, 5e-9, 10.0))
    with pytest.raises(exc, match=fragment):
        ae.simulate(scene, samples=16, **kw)
    with pytest.raises(exc, match=fragment):
        ae.linear_response(scene.probe, scene.fluid, ae.ElasticHalfSpace(1e6, 0.45), [1e-8], [10.0], **kw)
