"""Two bonded layers on a rigid base: the compliance against the one-layer and half-space closed forms,
its Winkler limit (two springs in series), the wall in the solvers, files and bad input."""
import math

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.io.scene_toml import scene_from_toml, scene_to_toml
from afm_ehd.physics import elasticity as el
from afm_ehd.solvers.linear_response import weak_coupling_storage

L = 1e-6
K = np.concatenate([[0.0], np.geomspace(1e-6, 1e4, 400) / L])


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45, 0.5])
@pytest.mark.parametrize("split", [0.1, 0.5, 0.9])
def test_equal_layers_are_one_layer(nu, split):
    two = el.bilayer_compliance(K, 2e6, nu, split * L, 2e6, nu, (1 - split) * L)
    one = el.layer_compliance(K, 2e6, nu, L)
    # everywhere to 1e-9 of the largest value (C -> 0 like k^2 at nu = 1/2, and near k = 0 the
    # bilayer is interpolated in k^2), and to 1e-9 relative once k L >= 0.03
    assert np.abs(two - one).max() < 1e-9 * np.abs(one).max()
    big = K * L >= 0.03
    assert np.abs(two[big] / one[big] - 1).max() < 1e-9


def test_thick_top_layer_is_its_half_space():
    k = np.geomspace(5.0, 1e4, 50) / L  # k L1 from 5: the base's trace is ~ (kL)^2 exp(-2 k L) below 1e-2 ... 0
    two = el.bilayer_compliance(k, 1e6, 0.3, L, 1e4, 0.5, 10 * L)
    hs = el.halfspace_compliance(k, 1e6, 0.3)
    rel = np.abs(two / hs - 1)
    assert rel[k * L > 20].max() < 1e-14
    assert rel[0] > 1e-6  # at k L = 5 the soft base still shows: the check can see it


@pytest.mark.parametrize("nu1, nu2", [(0.3, 0.45), (0.0, 0.25), (0.45, 0.1)])
def test_winkler_limit_is_two_springs_in_series(nu1, nu2):
    # k -> 0: uniaxial strain in both layers, w = p (L1 / M1 + L2 / M2), M = lambda + 2 G
    L1, L2, E1, E2 = 0.3 * L, 2 * L, 5e6, 2e5
    series = el.layer_compliance_at_zero(E1, nu1, L1) + el.layer_compliance_at_zero(E2, nu2, L2)
    assert float(el.bilayer_compliance(0.0, E1, nu1, L1, E2, nu2, L2)) == pytest.approx(series, rel=1e-10)


def test_vanishing_top_layer_leaves_the_base_layer():
    k = np.geomspace(1e-2, 30, 40) / L
    two = el.bilayer_compliance(k, 1e6, 0.3, 1e-6 * L, 1e5, 0.45, L)
    one = el.layer_compliance(k, 1e5, 0.45, L)
    assert np.abs(two / one - 1).max() < 1e-4


def test_bilayer_wall_in_linear_response_matches_the_layer():
    probe, fluid = ae.Sphere(10e-6), ae.Fluid(1e-3)
    gaps, freqs = [5e-9, 2e-8], [10.0, 1e3]
    one = ae.linear_response(probe, fluid, ae.ElasticLayer(1e6, 0.45, 2e-6), gaps, freqs)
    two = ae.linear_response(probe, fluid, ae.ElasticBilayer(1e6, 0.45, 0.5e-6, 1e6, 0.45, 1.5e-6), gaps, freqs)
    for col in ("G_storage", "G_loss"):
        assert np.allclose(two[col], one[col], rtol=1e-5, atol=0)
    # weakly coupled (10 Hz): G' is first order in the compliance, so a soft underlayer raises it, and
    # both agree with the reciprocal-theorem integral over C(k) (an independent Hankel quadrature)
    soft_wall = ae.ElasticBilayer(1e6, 0.45, 0.5e-6, 1e4, 0.45, 1.5e-6)
    soft = ae.linear_response(probe, fluid, soft_wall, gaps, [10.0])
    stiff = one[one.frequency == 10.0]
    assert np.all(soft.G_storage.values > 5 * stiff.G_storage.values)
    first_order = weak_coupling_storage(probe, fluid, soft_wall, np.array(gaps), 10.0)
    coupling = soft.G_storage.values / soft.G_loss.values  # the neglected terms are second order in it
    assert np.all(np.abs(soft.G_storage.values / first_order - 1) < 2 * coupling**2)


def test_bilayer_round_trips_and_describes():
    wall = ae.ElasticBilayer(1e6, 0.45, 5e-6, 1e4, 0.5, 5e-6)
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), wall, ae.Oscillation(20e-9, 1e-9, 100.0))
    assert scene_from_toml(scene_to_toml(scene)) == scene
    assert ae.Scene.from_dict(scene.to_dict()) == scene
    assert "bilayer" in str(scene.describe())


@pytest.mark.parametrize("kwargs, word", [
    (dict(base_poisson_ratio=0.6), "base_poisson_ratio"),
    (dict(base_thickness=-1.0), "base_thickness must be > 0"),
    (dict(base_youngs_modulus=0.0), "base_youngs_modulus must be > 0"),
    (dict(thickness=math.nan), "thickness must be finite"),
])
def test_bad_bilayer_input_names_the_parameter(kwargs, word):
    args = dict(youngs_modulus=1e6, poisson_ratio=0.45, thickness=1e-6, base_youngs_modulus=1e5,
                base_poisson_ratio=0.45, base_thickness=1e-6)
    args.update(kwargs)
    with pytest.raises(ValueError, match=word):
        ae.ElasticBilayer(**args)
    with pytest.raises(ValueError, match=word):
        el.bilayer_compliance(1.0 / L, **args)
