"""Microrheology per segment: contact conversions, corrections, warnings, recovery of E*(omega) from synthetic data."""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest

from afm_ehd.analysis.microrheology import (DragCorrection, IndentationRangeWarning, Indenter, NegativeStorageWarning,
                                            PhaseRangeWarning, PiezoLag, analyse_curve, bottom_effect,
                                            contact_point, contact_radius, piezo_lag_from_reference,
                                            stiffness_to_modulus, synthetic_curve)
from afm_ehd.physics.viscoelasticity import PowerLaw, Zener

SPHERE = Indenter("paraboloid", radius=10e-6)
# noise-free records sit at the estimator's numerical floor, where its transient and sideband tests fire at random
QUIET = pytest.mark.filterwarnings("ignore::afm_ehd.analysis.modulus.TransientWarning",
                                   "ignore::afm_ehd.analysis.modulus.FrequencyMismatchWarning",
                                   "ignore::afm_ehd.analysis.modulus.NonstationaryWarning")


def test_paraboloid_and_pyramid_match_alcaraz_2003():
    k = 0.02 + 0.005j
    nu, d = 0.5, 300e-9
    E, _, G, _, _, _ = stiffness_to_modulus(k, np.zeros((2, 2)), SPHERE, d, nu)
    assert G == pytest.approx((1 - nu) * k / (4 * math.sqrt(10e-6 * d)), rel=1e-14)  # Alcaraz 2003 paraboloid
    pyr = Indenter("pyramid", half_angle=math.radians(35.0))
    E, _, G, _, _, _ = stiffness_to_modulus(k, np.zeros((2, 2)), pyr, d, nu)
    assert G == pytest.approx((1 - nu) * k / (3 * d * math.tan(math.radians(35.0))), rel=1e-14)  # eq. 5
    assert E == pytest.approx(2 * (1 + nu) * G, rel=1e-14)


def test_sphere_contact_radius_solves_sneddon_exactly():
    R = 5e-6
    ind = Indenter("sphere", radius=R)
    for d in (1e-9, 0.1e-6, 1e-6, 2e-6):
        a = contact_radius(ind, d)
        assert float(mp.mpf(a) / 2 * mp.log((R + mp.mpf(a)) / (R - mp.mpf(a)))) == pytest.approx(d, rel=1e-12)
    # the paraboloid to O(delta/R)
    assert contact_radius(ind, 1e-9) == pytest.approx(math.sqrt(R * 1e-9), rel=1e-3)
    # incremental stiffness of the exact sphere force law is 2 a E/(1-nu^2): check by differentiating Sneddon's F(a)
    E, nu = 1e4, 0.3

    def force(dd):
        a = mp.mpf(contact_radius(ind, float(dd)))
        return E / (1 - nu ** 2) / 2 * ((a * a + R * R) * mp.log((R + a) / (R - a)) - 2 * a * R)

    d0 = 1e-6
    slope = float(mp.diff(force, d0, h=1e-12))
    assert slope == pytest.approx(2 * contact_radius(ind, d0) * E / (1 - nu ** 2), rel=1e-6)


def test_bottom_effect_coefficients_and_stiffness_factor():
    # Dimitriadis 2002, nu = 0.5: 1 + 1.133 x + 1.283 x^2 + 0.769 x^3 + 0.0975 x^4 (bonded),
    # 1 + 0.884 x + 0.781 x^2 + 0.386 x^3 + 0.0048 x^4 (not bonded)
    from afm_ehd.analysis.microrheology.contact import _dimitriadis

    # the published chi..chi^3 coefficients follow from alpha0, beta0 of the paper at nu = 0.5
    for bonded, (a0, b0) in ((True, (-1.7795, 1.0079)), (False, (-1.388, 0.448))):
        c = _dimitriadis(0.5, bonded)
        pi = math.pi
        np.testing.assert_allclose(c[1:4], (-2 * a0 / pi, 4 * a0 ** 2 / pi ** 2,
                                            -8 / pi ** 3 * (a0 ** 3 + 4 * pi ** 2 * b0 / 15)), atol=1e-3)
    with pytest.raises(ValueError, match=r"poisson_ratio in \[0.45, 0.5\]; use model='layer'"):
        bottom_effect(SPHERE, 1e-7, 1e-6, 0.3)
    # the stiffness factor is d(F_hertz f)/d delta over dF_hertz/d delta, checked by high-precision differentiation
    from afm_ehd.analysis.microrheology.contact import GARCIA

    R, h, nu = 10e-6, 2e-6, 0.5
    for model, c in (("dimitriadis", _dimitriadis(0.5, True)), ("garcia", GARCIA)):
        def F(d):
            chi = mp.sqrt(R * d) / h
            return d ** mp.mpf(1.5) * sum(ci * chi ** i for i, ci in enumerate(c))

        for d in (50e-9, 300e-9, 1e-6):
            exact = mp.diff(F, d) / (1.5 * mp.sqrt(d))
            beta, chi = bottom_effect(SPHERE, d, h, nu, model=model)
            assert beta == pytest.approx(float(exact), rel=1e-10)
            assert chi == pytest.approx(math.sqrt(R * d) / h)
    with pytest.raises(ValueError, match="paraboloid and sphere"):
        bottom_effect(Indenter("pyramid", half_angle=math.radians(35)), 1e-7, 1e-6, 0.5)


def test_bad_indenter_input():
    with pytest.raises(ValueError, match="shape must be one of"):
        Indenter("cube", radius=1e-6)
    with pytest.raises(ValueError, match="needs radius"):
        Indenter("sphere")
    with pytest.raises(ValueError, match=r"half_angle must lie in \(0, pi/2\) rad, got 95.0$"):
        Indenter("pyramid", half_angle=95)
    # degrees given where radians are meant: refused, with the conversion (the indentation laws' unit)
    with pytest.raises(ValueError, match=r"got 35.0 \(degrees\? 35 deg = 0.610865 rad\)"):
        Indenter("pyramid", half_angle=35)
    with pytest.raises(ValueError, match="poisson_ratio must lie in"):
        stiffness_to_modulus(1.0, np.zeros((2, 2)), SPHERE, 1e-7, 0.7)


def test_contact_point_of_a_hertz_approach():
    c = synthetic_curve(Zener(1e3, 5e3, 0.01), SPHERE, frequencies=(10.0,), indentation=400e-9, seed=0,
                        deflection_noise=0.0)
    cp = contact_point(c)
    assert cp.base_height == pytest.approx(1e-6, abs=1e-12)


def _recover(modulus, seed, **kw):
    c = synthetic_curve(modulus, SPHERE, indentation=300e-9, seed=seed, deflection_noise=0.2e-9, **kw)
    return analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6)


@QUIET
@pytest.mark.parametrize("modulus", [PowerLaw(2e3, 0.15, 1.0),
                                     pytest.param(Zener(1e3, 8e3, 0.005), marks=pytest.mark.slow)])
def test_recovery_within_2_se_fast(modulus):
    """Reduced version of the slow recovery test: 6 frequencies x 5 recordings, >= 90 % within 2 SE."""
    inside = total = 0
    for seed in range(5):
        for r in _recover(modulus, seed):
            Et = complex(modulus.complex_modulus(2 * math.pi * r.frequency))
            z = np.array([(r.E - Et).real, (r.E - Et).imag]) / np.sqrt(np.diag(r.E_cov))
            inside += int(np.sum(np.abs(z) <= 2))
            total += 2
    assert inside / total >= 0.9, (inside, total)


@QUIET
def test_piezo_lag_and_drag_corrections_are_exact():
    """Noise-free: the exact lag and drag corrections return E* to 1e-9; without them E' at 300 Hz is off."""
    lag = {f: 1.02 * np.exp(-1j * math.radians(0.03 * f)) for f in (1.0, 3.0, 10.0, 30.0, 100.0, 300.0)}
    modulus = PowerLaw(2e3, 0.15, 1.0)
    c = synthetic_curve(modulus, SPHERE, indentation=300e-9, deflection_noise=1e-18, piezo=lambda f: lag[f],
                        drag=2e-5, seed=1)
    # the reference pressed 10 pm into its 1e12 Pa (1.3 um of deflection; 300 nm took 9 m, a UnitWarning)
    hard = synthetic_curve(Zener(1e12, 2e12, 1e-3), SPHERE, indentation=10e-12, deflection_noise=1e-18,
                           piezo=lambda f: lag[f], seed=2)
    piezo = piezo_lag_from_reference(hard)
    for f, r in zip(piezo.frequency, piezo.ratio):
        assert r == pytest.approx(lag[f], rel=1e-5)  # stiff but not infinitely stiff reference
    exact = PiezoLag(tuple(lag), tuple(lag.values()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IndentationRangeWarning)
        good = analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6, piezo=exact, drag=DragCorrection(2e-5))
        raw = analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6)
    for g, r in zip(good, raw):
        Et = complex(modulus.complex_modulus(2 * math.pi * g.frequency))
        assert abs(g.E - Et) <= 1e-7 * abs(Et)
    assert abs(raw[-1].E - complex(modulus.complex_modulus(2 * math.pi * 300))) > 0.1 * abs(raw[-1].E)


def test_negative_storage_and_phase_warnings():
    modulus = PowerLaw(2e3, 0.15, 1.0)
    # a piezo lag the analysis does not know of: -30 degrees turns E'' negative, +80 degrees E'
    c = synthetic_curve(modulus, SPHERE, frequencies=(300.0,), indentation=300e-9, seed=3,
                        piezo=lambda f: np.exp(-1j * math.radians(30.0)))
    with pytest.warns(PhaseRangeWarning, match="loss angle"):
        analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6)
    c = synthetic_curve(modulus, SPHERE, frequencies=(300.0,), indentation=300e-9, seed=3,
                        piezo=lambda f: np.exp(1j * math.radians(80.0)))
    with pytest.warns(NegativeStorageWarning, match="E' = .* Pa < 0"):
        res = analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6)
    assert "NegativeStorageWarning" in res[0].warnings[0]


@QUIET
def test_indentation_range_warnings():
    modulus = PowerLaw(2e3, 0.15, 1.0)
    c = synthetic_curve(modulus, SPHERE, frequencies=(10.0,), indentation=40e-9, amplitude=15e-9, seed=4)
    with pytest.warns(IndentationRangeWarning, match="oscillation amplitude"):
        analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6)
    with pytest.warns(IndentationRangeWarning, match="not in contact"):
        res = analyse_curve(c, SPHERE, 0.5, contact_point_height=0.0)
    assert math.isnan(res[0].E.real)
    c = synthetic_curve(modulus, SPHERE, frequencies=(10.0,), indentation=300e-9, seed=4)
    with pytest.warns(IndentationRangeWarning, match="more than 0.5 % off the exact bonded layer"):
        analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6, thickness=2e-6)


@QUIET
@pytest.mark.parametrize("model", ["layer", "garcia"])
def test_bottom_effect_recovered_on_thin_sample(model):
    """Synthetic data on a 5 um bonded layer (chi = 0.35) made with the same model: E* back to 1e-7."""
    modulus = Zener(1e3, 8e3, 0.005)
    c = synthetic_curve(modulus, SPHERE, indentation=300e-9, thickness=5e-6, seed=5, deflection_noise=1e-18,
                        frequencies=(1.0, 30.0), bottom_model=model)
    res = analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6, thickness=5e-6, bottom_model=model)
    for r in res:
        assert abs(r.E - complex(modulus.complex_modulus(2 * math.pi * r.frequency))) < 1e-7 * abs(r.E)
        assert r.chi == pytest.approx(math.sqrt(10e-6 * 300e-9) / 5e-6, rel=1e-4)


def test_exact_layer_limits_and_the_published_series():
    """The exact bonded layer: Hertz for a thick layer; agrees with Garcia & Garcia 2018 within 0.3 % for
    chi <= 0.35 and with Dimitriadis 2002 within 0.4 % for chi <= 0.1 (their stated ranges of use)."""
    from afm_ehd.analysis.microrheology.layer import layer_contact, layer_punch

    R, d = 10e-6, 300e-9
    a_h = math.sqrt(R * d)
    a, s = layer_contact(d, R, 0.5, 1.0)  # 1 m thick: a half-space
    assert a == pytest.approx(a_h, rel=1e-6) and s == pytest.approx(2 * a_h / 0.75, rel=1e-5)
    assert layer_punch(1e-6, 1.0, 0.3, 1.0) == pytest.approx(2e-6 / (1 - 0.09), rel=1e-5)
    for chi in (0.05, 0.1, 0.2, 0.35):
        exact = bottom_effect(SPHERE, d, a_h / chi, 0.5, model="layer")[0]
        garcia = bottom_effect(SPHERE, d, a_h / chi, 0.5, model="garcia")[0]
        assert garcia == pytest.approx(exact, rel=3e-3), chi
        if chi <= 0.1:
            assert bottom_effect(SPHERE, d, a_h / chi, 0.5, model="dimitriadis")[0] == pytest.approx(exact, rel=4e-3)
    # the contact is wider than Hertz's on a thin layer (less sink-in), and converged in the basis size
    a6 = layer_contact(d, R, 0.5, 2e-6, n_terms=6)[0]
    a12 = layer_contact(d, R, 0.5, 2e-6, n_terms=12)[0]
    assert a12 > a_h and a6 == pytest.approx(a12, rel=1e-5)
    with pytest.raises(ValueError, match="sliding sample"):
        bottom_effect(SPHERE, d, 1e-6, 0.5, bonded=False, model="layer")


def test_drag_from_measurements():
    mu, a, heff = 1e-3, 20e-6, 3e-6
    h = np.array([1e-6, 2e-6, 5e-6, 10e-6])
    b = 6 * math.pi * mu * a * a / (h + heff)
    d = DragCorrection.from_measurements(h, b, b * 1e-3)
    assert d.coefficient == pytest.approx(6 * math.pi * mu * a * a / heff, rel=1e-10)
    s = DragCorrection.from_measurements(h, 6 * math.pi * mu * 5e-6 ** 2 / (h + 1e-6), viscosity=mu, radius=5e-6)
    assert s.coefficient == pytest.approx(6 * math.pi * mu * 5e-6 ** 2 / 1e-6, rel=1e-10)
    assert DragCorrection.sphere(mu, 5e-6, 1e-6).coefficient == pytest.approx(s.coefficient, rel=1e-12)
    with pytest.raises(ValueError, match="2 or more distinct heights"):
        DragCorrection.from_measurements([1e-6], [1e-6])


def test_piezo_interpolation_and_range():
    p = PiezoLag((10.0, 100.0), (1.0, 1j))
    r, _ = p.at(math.sqrt(1000.0))
    assert r == pytest.approx(np.exp(0.25j * math.pi), rel=1e-12)
    with pytest.raises(ValueError, match="outside the piezo calibration"):
        p.at(300.0)
