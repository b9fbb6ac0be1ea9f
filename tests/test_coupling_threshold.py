"""One coupling threshold (issue 32): Scene.describe and simulate call the same scenes one-way.

describe used 1e-2 while simulate (default preset) switches at 1e-4, so a scene with a coupling number
between the two was described one-way and integrated two-way (the shipped one_way_limit scene, 6.6e-3)."""
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.scene.scene import ONE_WAY_THRESHOLD
from afm_ehd.solvers.accuracy import ONE_WAY_FRACTION, PRESETS, controls


def _scene(E):
    # paper scene without surface forces; w/D_min = 7.9e-4 at E = 17.5 GPa, 7.9e-5 at 175 GPa (w ~ 1/E)
    return ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.ElasticLayer(E, 0.45, 5e-6),
                    ae.Oscillation(50e-9, 45e-9, 1.0, cycles=0.1))


def test_one_constant():
    assert ONE_WAY_THRESHOLD == 1e-4
    assert controls("default").one_way_limit == ONE_WAY_THRESHOLD
    assert ONE_WAY_FRACTION == 0.1  # exactly, so the other presets' limits are bit for bit those of 0.1 * tol
    assert [controls(p).one_way_limit for p in ("fast", "accurate")] == [0.1 * PRESETS["fast"],
                                                                          0.1 * PRESETS["accurate"]]


@pytest.mark.parametrize("E, expected, number", [(17.5e9, "two-way", 7.9e-4), (17.5e10, "one-way", 7.9e-5)])
def test_describe_and_simulate_agree(E, expected, number):
    scene = _scene(E)
    d = scene.describe()
    assert d.groups["w/D_min"][0] == pytest.approx(number, rel=0.01)  # between describe's former 1e-2 and 1e-4, or below 1e-4
    assert d.coupling == expected
    regimes = set(np.atleast_1d(ae.simulate(scene, samples=8).regime))
    assert regimes == {expected}
