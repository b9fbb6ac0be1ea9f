"""``wall.deflection(p, r)`` without ``breakpoints`` (issue 17, item 7): before, a uniform disc was 2.3 %
and a Hertz pressure 1.4 % off the Boussinesq closed forms, without a word. Jumps, kinks and support
edges of the callable are now found and made panel edges."""
import math

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.numerics.breakpoints import find_breakpoints
from afm_ehd.physics.elasticity import plane_strain_modulus

E = 2e6


@pytest.mark.parametrize("resolution", ["fast", "default"])
@pytest.mark.parametrize("a", [1e-6, 2.7e-6], ids=["a=1um", "a=2.7um"])
@pytest.mark.parametrize("nu", [0.3, 0.5])
def test_uniform_disc_without_breakpoints(a, nu, resolution):
    p0 = 3e3
    es = plane_strain_modulus(E, nu)
    for inside in (lambda r: r < a, lambda r: r <= a):
        w = ae.ElasticHalfSpace(E, nu).deflection(lambda r: np.where(inside(r), p0, 0.0), [0.0, a],
                                                  resolution=resolution)
        assert w[0] == pytest.approx(2 * p0 * a / es, rel=1e-8)
        assert w[1] == pytest.approx(4 * p0 * a / (math.pi * es), rel=1e-8)


@pytest.mark.parametrize("resolution", ["fast", "default"])
@pytest.mark.parametrize("a", [1.5e-6, 0.37e-6])
def test_hertz_pressure_without_breakpoints(a, resolution):
    p0, nu = 2e4, 0.45
    r = np.linspace(0, a, 7)
    w = ae.ElasticHalfSpace(E, nu).deflection(lambda s: p0 * np.sqrt(np.clip(1 - (s / a) ** 2, 0, None)), r,
                                              resolution=resolution)
    exact = math.pi * p0 * (2 * a * a - r**2) / (4 * a * plane_strain_modulus(E, nu))
    assert np.allclose(w, exact, rtol=1e-6, atol=0)  # the documented default is 1e-4


def test_found_breakpoints():
    def near(found, expected):
        return len(found) == len(expected) and np.allclose(found, expected, rtol=1e-9)

    assert near(find_breakpoints(lambda r: np.where(r < 1e-6, 2.0, np.where(r < 3e-6, 1.0, 0.0)), 1e-10, 1e-4),
                [1e-6, 3e-6])  # two jumps, the second one also the support's edge
    assert near(find_breakpoints(lambda r: np.maximum(1 - r / 1e-6, 0.2), 1e-10, 1e-4), [0.8e-6])  # a kink
    assert near(find_breakpoints(lambda r: np.abs(r - 1.234e-6) + 1e-6, 1e-10, 1e-4), [1.234e-6])
    hertz = find_breakpoints(lambda r: np.sqrt(np.clip(1 - (r / 2e-6) ** 2, 0, None)), 1e-10, 1e-4)
    assert near(hertz, [2e-6])
    # smooth pressures have none (a tail underflowing to zero is not an edge)
    ell = math.sqrt(2 * 1e-5 * 1e-8)
    assert find_breakpoints(lambda r: 1 / (1 + r**2 / ell**2) ** 2, 1e-4 * ell, 100 * ell) == ()
    assert find_breakpoints(lambda r: np.exp(-(r / 1e-6) ** 2), 1e-10, 1e-4) == ()
    assert find_breakpoints(lambda r: np.cos(r / 1e-6) ** 2 / (1 + r**2 / 1e-12), 1e-10, 1e-4) == ()
    assert find_breakpoints(lambda r: 0.0 * r, 1e-10, 1e-4) == ()
