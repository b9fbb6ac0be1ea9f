"""Bonded-layer, half-space and rigid compliance C(k) against 50-digit arithmetic and its limits."""
import warnings

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.physics import elasticity as el

from reference import compliance_mp

E = 2.3e6
NUS = [-0.9, -0.5, 0.0, 0.3, 0.45, 0.49, 0.4999, 0.499999, 0.5]
KL = np.logspace(-8, 4, 241)


@pytest.mark.parametrize("nu", NUS)
def test_layer_compliance_matches_50_digit_reference(nu):
    L = 3.7e-6
    k = KL / L
    got = el.layer_compliance(k, E, nu, L)
    ref = np.array([compliance_mp(kk, E, nu, L) / kk for kk in k])
    rel = np.abs(got / ref - 1.0)
    assert rel.max() < 1e-12, (nu, KL[rel.argmax()], rel.max())


def test_direct_formula_would_fail_where_series_is_needed():
    # Guard that the test above exercises the cancelling regime: the textbook
    # formula in double precision keeps only ~4 of 16 digits at nu = 1/2, kL = 1e-6.
    s, nu = 1e-6, 0.5
    naive = ((3 - 4 * nu) * np.sinh(2 * s) - 2 * s) / ((3 - 4 * nu) * np.cosh(2 * s) + 2 * s**2 + 5 - 12 * nu + 8 * nu**2)
    exact = float(mp.mpf(2) / 3 * mp.mpf(s) ** 3)  # (sinh 2s - 2s) / (cosh 2s + 2s^2 + 1) -> 2 s^3 / 3
    assert abs(naive / exact - 1) > 1e-6
    L = 1.0
    assert el.layer_compliance(s / L, E, nu, L) == pytest.approx(compliance_mp(s, E, nu, L) / s, rel=1e-12)


@pytest.mark.parametrize("nu", NUS)
def test_no_overflow_and_zero_wavenumber(nu):
    L = 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = el.layer_compliance(np.array([0.0, 1e-300, 1e4 / L, 1e8 / L, 1e300]), E, nu, L)
    assert np.all(np.isfinite(c))
    assert c[0] == pytest.approx(el.layer_compliance_at_zero(E, nu, L), rel=1e-14, abs=0)
    assert c[-1] >= 0


@pytest.mark.parametrize("nu", [-0.5, 0.0, 0.3, 0.45])
def test_winkler_limit(nu):
    L = 1e-6
    lam_2g = el.p_wave_modulus(E, nu)
    assert el.layer_compliance(1e-8 / L, E, nu, L) == pytest.approx(L / lam_2g, rel=1e-12)


def test_incompressible_thin_limit():
    L = 1e-6
    G = el.shear_modulus(E, 0.5)
    k = np.array([1e-8, 1e-6, 1e-5]) / L
    assert np.allclose(el.layer_compliance(k, E, 0.5, L) / (k**2 * L**3 / (3 * G)), 1.0, rtol=1e-9, atol=0)


@pytest.mark.parametrize("nu", NUS)
def test_halfspace_limit(nu):
    L = 1e-6
    k = np.array([40.0, 1e3, 1e4]) / L
    assert np.allclose(el.layer_compliance(k, E, nu, L), 2 * (1 - nu**2) / (E * k), rtol=1e-13, atol=0)


def test_wall_objects_expose_compliance():
    k = np.logspace(3, 9, 7)
    hs = ae.ElasticHalfSpace(E, 0.3)
    assert np.allclose(hs.compliance(k), 2 * (1 - 0.09) / (E * k), rtol=1e-15)
    layer = ae.ElasticLayer(E, 0.3, 1e-6)
    assert np.allclose(layer.compliance(k), el.layer_compliance(k, E, 0.3, 1e-6), rtol=0)
    assert np.all(ae.RigidWall().compliance(k) == 0)
    assert layer.winkler_compliance == pytest.approx(1e-6 * 1.3 * 0.4 / (E * 0.7), rel=1e-14)
