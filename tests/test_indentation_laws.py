"""Closed-form indentation laws (afm_ehd.physics.indentation) against closed forms and independent computations."""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest

from afm_ehd.physics import indentation as ind
from afm_ehd.physics.units import UnitWarning

R, E = 5e-6, 20e3


def sneddon_by_quadrature(a, radius, Es):
    """Sneddon (1965) for an axisymmetric punch of profile f(r), by mpmath quadrature (independent of the closed form):

    delta = int_0^1 f'(x) / sqrt(1 - x^2) dx,  F = 2 E* a int_0^1 x^2 f'(x) / sqrt(1 - x^2) dx,
    x = r / a, f' = df/dx. For the sphere f(r) = R - sqrt(R^2 - r^2), df/dx = a^2 x / sqrt(R^2 - a^2 x^2).
    """
    mp.mp.dps = 17
    a, radius = mp.mpf(a), mp.mpf(radius)
    fp = lambda x: a * a * x / mp.sqrt(radius ** 2 - a * a * x * x)
    delta = mp.quad(lambda x: fp(x) / mp.sqrt(1 - x * x), [0, 1])
    F = 2 * Es * a * mp.quad(lambda x: x * x * fp(x) / mp.sqrt(1 - x * x), [0, 1])
    return float(delta), float(F)


@pytest.mark.parametrize("ratio", [0.01, 0.2, 0.6, 0.83])
def test_sneddon_sphere_against_quadrature(ratio):
    law = ind.SneddonSphere(R, E, 0.3)
    delta, F = sneddon_by_quadrature(ratio * R, R, law.reduced_modulus)
    assert law.contact_radius(delta) == pytest.approx(ratio * R, rel=1e-12)
    assert law.force(delta) == pytest.approx(F, rel=1e-12)


def test_hertz_is_the_small_indentation_limit_of_the_sphere_and_matches_sneddon_paraboloid():
    hertz, sphere = ind.HertzParaboloid(R, E), ind.SneddonSphere(R, E)
    for t in (1e-6, 1e-3, 0.1):
        d = t * R
        # F_sphere / F_hertz = 1 - delta / (10 R) + O(delta^2)
        assert sphere.force(d) / hertz.force(d) == pytest.approx(1.0 - t / 10.0, abs=2 * t * t + 1e-13)
    # Hertz from the same quadrature with f(r) = r^2 / 2R: delta = a^2 / R, F = 4 E* a^3 / 3R
    a = 0.3 * R
    assert hertz.force(a * a / R) == pytest.approx(4 * hertz.reduced_modulus * a ** 3 / (3 * R), rel=1e-14)
    assert hertz.contact_radius(a * a / R) == pytest.approx(a, rel=1e-14)


def test_cone_and_pyramid_closed_forms():
    alpha = math.radians(35.0)
    cone, pyr = ind.Cone(alpha, E, 0.4), ind.Pyramid(alpha, E, 0.4)
    Es = E / (1 - 0.16)
    d = np.array([0.0, 1e-7, 1e-6])
    np.testing.assert_allclose(cone.force(d), 2 / math.pi * Es * math.tan(alpha) * d ** 2, rtol=1e-14)
    np.testing.assert_allclose(pyr.force(d), 0.7453 * Es * math.tan(alpha) * d ** 2, rtol=1e-14)
    # Sneddon's cone from the general punch integrals, f(r) = r cot(alpha): delta = pi a cot / 2
    a = 1e-6
    assert cone.contact_radius(math.pi * a / (2 * math.tan(alpha))) == pytest.approx(a, rel=1e-14)
    with pytest.raises(ValueError, match="no contact radius"):
        pyr.contact_radius(1e-7)


def test_axisymmetric_laws_obey_dF_ddelta_equals_2_Estar_a():
    # a general result for frictionless axisymmetric punches: stiffness = 2 E* a
    d = np.linspace(1e-8, 2e-6, 7)
    for law in (ind.HertzParaboloid(R, E, 0.2), ind.SneddonSphere(R, E, 0.2), ind.Cone(0.6, E, 0.2)):
        np.testing.assert_allclose(law.dforce_dindentation(d), 2 * law.reduced_modulus * law.contact_radius(d),
                                   rtol=1e-12)


def _fd(f, x, rel=1e-5):
    """Richardson-extrapolated central difference (error O(h^4)); x > 0."""
    h = rel * abs(x)
    d1 = (f(x + h) - f(x - h)) / (2 * h)
    d2 = (f(x + h / 2) - f(x - h / 2)) / h
    return (4 * d2 - d1) / 3


LAWS = [
    ("hertz", lambda E_, W: ind.HertzParaboloid(R, E_, 0.3)),
    ("sneddon_sphere", lambda E_, W: ind.SneddonSphere(R, E_, 0.3)),
    ("cone", lambda E_, W: ind.Cone(0.5, E_, 0.3)),
    ("pyramid", lambda E_, W: ind.Pyramid(0.5, E_, 0.3)),
    ("jkr", lambda E_, W: ind.JKR(R, E_, W, 0.3)),
    ("dmt", lambda E_, W: ind.DMT(R, E_, W, 0.3)),
    ("dimitriadis_bonded", lambda E_, W: ind.Dimitriadis(R, E_, 2e-6, 0.3, True)),
    ("dimitriadis_free", lambda E_, W: ind.Dimitriadis(R, E_, 2e-6, 0.3, False)),
]


@pytest.mark.parametrize("name,make", LAWS, ids=[n for n, _ in LAWS])
def test_derivatives_against_converged_finite_differences(name, make):
    W = 2e-4
    law = make(E, W)
    for d in (3e-8, 4e-7, 1.5e-6):
        assert law.dforce_dindentation(d) == pytest.approx(_fd(lambda x: make(E, W).force(x), d), rel=1e-7)
        assert law.dforce_dmodulus(d) == pytest.approx(_fd(lambda e: make(e, W).force(d), E), rel=1e-7)
        if hasattr(law, "dforce_dwork"):
            assert law.dforce_dwork(d) == pytest.approx(_fd(lambda w: make(E, w).force(d), W), rel=1e-7)


def test_jkr_parametric_relations():
    W = 5e-4
    law = ind.JKR(R, E, W, 0.5)
    Es = law.reduced_modulus
    # zero load: a0^3 = 9 pi W R^2 / (2 E*); the law's delta there from the parametric form
    a0 = (9 * math.pi * W * R * R / (2 * Es)) ** (1 / 3)
    d0 = a0 * a0 / R - math.sqrt(2 * math.pi * W * a0 / Es)
    assert law.force(d0) == pytest.approx(0.0, abs=1e-12 * math.pi * W * R)
    assert law.contact_radius(d0) == pytest.approx(a0, rel=1e-12)
    # displacement-controlled pull-off at delta_min: F = -5/6 pi W R, and the force minimum -3/2 pi W R
    dmin = law.min_indentation()
    assert dmin < 0
    assert law.force(dmin) == pytest.approx(-5 / 6 * math.pi * W * R, rel=1e-9)
    from scipy.optimize import minimize_scalar

    m = minimize_scalar(lambda x: float(law.force(x)), bounds=(dmin, 2 * abs(dmin)), method="bounded",
                        options={"xatol": 1e-6 * abs(dmin)})
    assert m.fun == pytest.approx(-1.5 * math.pi * W * R, rel=1e-9)
    assert law.pull_off_force("load") == pytest.approx(-1.5 * math.pi * W * R)
    # the classic closed form a^3 = R/K (F + 3 pi W R + sqrt(6 pi W R F + (3 pi W R)^2)), K = 4 E*/3
    K = 4 * Es / 3
    for dd in (0.0, 1e-7, 1e-6):
        F = float(law.force(dd))
        a3 = R / K * (F + 3 * math.pi * W * R + math.sqrt(6 * math.pi * W * R * F + (3 * math.pi * W * R) ** 2))
        assert float(law.contact_radius(dd)) ** 3 == pytest.approx(a3, rel=1e-10)
    with pytest.raises(ValueError, match="pull-off"):
        law.force(1.01 * dmin)


def test_jkr_and_dmt_without_adhesion_are_hertz():
    d = np.array([0.0, 1e-8, 1e-6])
    h = ind.HertzParaboloid(R, E).force(d)
    np.testing.assert_allclose(ind.JKR(R, E, 0.0).force(d), h, rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(ind.DMT(R, E, 0.0).force(d), h, rtol=1e-14)
    assert ind.DMT(R, E, 1e-3).pull_off_force() == pytest.approx(-2 * math.pi * 1e-3 * R)


def test_dimitriadis_coefficients_are_the_published_ones():
    # Dimitriadis et al., Biophys. J. 82 (2002) 2798, eqs. 12 and 13 (nu = 0.5); see the note on the bonded c4
    np.testing.assert_allclose(ind.dimitriadis_coefficients(0.5, False), (0.884, 0.781, 0.386, 0.0048), atol=6e-4)
    np.testing.assert_allclose(ind.dimitriadis_coefficients(0.5, True), (1.133, 1.283, 0.769, -0.0975), atol=6e-4)


def test_dimitriadis_reduces_to_hertz_for_thick_layers_and_stiffens_thin_ones():
    d = np.array([1e-8, 1e-7, 1e-6])
    hertz = ind.HertzParaboloid(R, E, 0.45).force(d)
    for bonded in (True, False):
        thick = ind.Dimitriadis(R, E, 1.0e-2, 0.45, bonded).force(d)
        np.testing.assert_allclose(thick, hertz, rtol=3e-3)  # chi <= 2.2e-4: first-order term 1.1 chi
        # first-order behaviour: (F / F_H - 1) / chi -> c1
        law = ind.Dimitriadis(R, E, 1e-3, 0.45, bonded)
        chi = np.sqrt(R * d) / 1e-3
        np.testing.assert_allclose((law.force(d) / hertz - 1) / chi, law._coef[0], rtol=3e-3)
    d, hertz = d[:2], hertz[:2]  # chi = sqrt(R delta) / h up to 0.7, inside the series' range
    bonded = ind.Dimitriadis(R, E, 1e-6, 0.45, True).force(d)
    free = ind.Dimitriadis(R, E, 1e-6, 0.45, False).force(d)
    assert np.all(bonded > free) and np.all(free > hertz)


def test_to_dict_round_trip_and_registry():
    for law in (ind.HertzParaboloid(R, E), ind.JKR(R, E, 1e-3, 0.4), ind.Dimitriadis(R, E, 1e-6, bonded=False),
                ind.Cone(0.3, E)):
        assert ind.indentation_law(law.to_dict()) == law
    # exact_layer is registered by afm_ehd.solvers (it needs the contact solver, which physics may not import)
    assert set(ind.INDENTATION_LAWS) == {"hertz", "sneddon_sphere", "cone", "pyramid", "jkr", "dmt", "dimitriadis",
                                         "power_law_rheology", "exact_layer"}
    from afm_ehd.solvers import ExactLayerIndentation

    layer = ExactLayerIndentation(R, E, 1e-6, 0.45)
    assert ind.indentation_law(layer.to_dict()) == layer
    with pytest.raises(ValueError, match="unknown indentation law 'bogus'"):
        ind.indentation_law({"law": "bogus"})


def test_bad_input_names_value_and_range():
    with pytest.raises(ValueError, match=r"poisson_ratio must lie in \(-1, 0.5\].*0.6"):
        ind.HertzParaboloid(R, E, 0.6)
    with pytest.raises(ValueError, match=r"radius must be > 0 m, got -5e-06"):
        ind.HertzParaboloid(-R, E)
    with pytest.raises(ValueError, match=r"youngs_modulus must be > 0 Pa, got 0.0"):
        ind.Cone(0.3, 0.0)
    with pytest.raises(ValueError, match=r"half_angle must lie in \(0, pi/2\) rad, got 35.*degrees"):
        ind.Pyramid(35, E)
    with pytest.raises(ValueError, match=r"indentation must be finite and >= 0 m, got -1e-09"):
        ind.HertzParaboloid(R, E).force([1e-9, -1e-9])
    with pytest.raises(ValueError, match=r"indentation must be < radius = 5e-06 m.*got 6e-06"):
        ind.SneddonSphere(R, E).force(6e-6)
    with pytest.raises(TypeError, match="indentation must be a real number"):
        ind.HertzParaboloid(R, E).force("1e-9")
    with pytest.raises(ValueError, match=r"work_of_adhesion must be >= 0 J/m\^2, got -0.001"):
        ind.JKR(R, E, -1e-3)
    with pytest.raises(ValueError, match="work_of_adhesion = 50.0 J/m\\^2"):
        ind.DMT(R, E, 50.0)
    with pytest.raises(TypeError, match="bonded must be True or False"):
        ind.Dimitriadis(R, E, 1e-6, 0.5, "yes")


def test_radius_given_in_micrometres_warns_with_the_si_value():
    with pytest.warns(UnitWarning, match=r"HertzParaboloid: radius = 2.5 m is implausibly large.*2.5 um = 2.5e-06 m"):
        ind.HertzParaboloid(2.5, E)
    with pytest.warns(UnitWarning, match="youngs_modulus = 20 Pa is implausibly small.*20 kPa = 2e\\+04 Pa"):
        ind.HertzParaboloid(R, 20.0)  # 20 kPa typed as 20
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ind.HertzParaboloid(R, E)
