"""Poisson-Boltzmann double layer in asymmetric electrolytes (issue 28): closed forms, limits, the z:z law, and
independent 40-digit mpmath solutions of the boundary-value problem."""
import math

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.physics import _pb_asymmetric as pba
from afm_ehd.physics.constants import AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY
from afm_ehd.physics.surface_forces import SURFACE_FORCES, surface_force_from_dict

KT_E = BOLTZMANN * 298.15 / ELEMENTARY_CHARGE  # 25.7 mV
EPS = 78.5 * VACUUM_PERMITTIVITY
KT = BOLTZMANN * 298.15
C = 1e-3  # mol/L of the salt


def salt(z, psi, p=0.0, **kw):
    return ae.PoissonBoltzmannElectrolyte.salt(z, C, potential=psi, regulation=p, **kw)


# -- closed forms of the isolated surface -------------------------------------------------------------------

def grahame_2_1(y, c):
    """2:1 salt (M2+ at c, X- at 2c): sigma^2 = 2 eps kT c (e^-2y + 2 e^y - 3) = 2 eps kT c (1 - e^-y)^2 (2 e^y + 1)."""
    n = 1000 * AVOGADRO * c
    return math.sqrt(2 * EPS * KT * n) * (1 - math.exp(-y)) * math.sqrt(2 * math.exp(y) + 1)


@pytest.mark.parametrize("psi", [-0.12, 0.004, 0.15])
def test_grahame_charge_potential_relation_2_1_and_1_2(psi):
    y = psi / KT_E
    law = salt((2, 1), psi)
    assert law.surface_charge[0] == pytest.approx(grahame_2_1(y, C), rel=1e-13)
    # 1:2 (M+ at 2c, X2- at c) is the mirror image: sigma(psi) = -sigma_2:1(-psi)
    assert salt((1, 2), psi).surface_charge[0] == pytest.approx(-grahame_2_1(-y, C), rel=1e-13)
    # and back: the potential of the charge
    back = ae.PoissonBoltzmannElectrolyte.salt((2, 1), C, surface_charge=law.surface_charge[0])
    assert back.potential[0] == pytest.approx(psi, rel=1e-12)


@pytest.mark.parametrize("y", [-8.0, -0.3, 2.0, 12.0])
def test_effective_potential_closed_forms(y):
    # 2:1: int dy / sqrt(2G) = ln|(v - sqrt3)/(v + sqrt3)| with v = sqrt(2 e^y + 1), so Y_eff = 6 (v - sqrt3)/(v + sqrt3)
    v = math.sqrt(2 * math.exp(y) + 1)
    law = salt((2, 1), y * KT_E)
    assert law.effective_potentials[0] / KT_E == pytest.approx(6 * (v - math.sqrt(3)) / (v + math.sqrt(3)), rel=1e-13)
    w = math.sqrt(2 * math.exp(-y) + 1)
    assert salt((1, 2), y * KT_E).effective_potentials[0] / KT_E == pytest.approx(
        -6 * (w - math.sqrt(3)) / (w + math.sqrt(3)), rel=1e-13)
    for z in (1, 3):  # z:z: (4/z) tanh(z y / 4)
        zz = ae.PoissonBoltzmannElectrolyte(ions=((z, C), (-z, C)), potential=y / z * KT_E)
        assert zz.effective_potentials[0] / KT_E == pytest.approx(4 / z * math.tanh(y / 4), rel=1e-13)


def test_debye_length_is_the_ionic_strengths():
    law = ae.PoissonBoltzmannElectrolyte(ions=((2, 1e-3), (1, 3e-3), (-1, 5e-3)), potential=0.02)
    I = 0.5 * (4 * 1e-3 + 3e-3 + 5e-3)
    assert law.ionic_strength == pytest.approx(I, rel=1e-15)
    lam = math.sqrt(EPS * KT / (2 * ELEMENTARY_CHARGE ** 2 * 1000 * AVOGADRO * I))
    assert law.debye_length == pytest.approx(lam, rel=1e-14)
    assert law.debye_length == pytest.approx(ae.debye_length(I), rel=1e-12)


# -- limits ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("z", [(2, 1), (1, 2), (3, 1)])
def test_debye_hueckel_limit(z):
    psi = 1e-8  # 4e-7 kT/e: the nonlinear corrections are ~ z y_m <~ 1e-5 relative (CC at d = 0.1: y_m ~ 20 y0)
    d = np.array([0.1, 0.5, 1.0, 2.0, 4.0])
    y0 = psi / KT_E
    cp = salt(z, psi, 0.0)
    cc = salt(z, psi, 1.0)
    h = d * cp.debye_length
    # DH, identical plates: CP y = y0 cosh(x - d/2) / cosh(d/2); CC y = s0 cosh(x - d/2) / sinh(d/2); P = y_m^2 / 2
    np.testing.assert_allclose(cp.pressure(h) / cp.pressure_scale, y0 ** 2 / (2 * np.cosh(d / 2) ** 2), rtol=1e-4)
    np.testing.assert_allclose(cc.pressure(h) / cc.pressure_scale, y0 ** 2 / (2 * np.sinh(d / 2) ** 2), rtol=1e-4)


@pytest.mark.parametrize("kw", [dict(potential=0.08), dict(potential=-0.08, regulation=1.0),
                                dict(potential=(0.06, 0.02)), dict(potential=(0.05, -0.03))])
def test_weak_overlap_limit_with_effective_potentials(kw):
    law = ae.PoissonBoltzmannElectrolyte.salt((2, 1), C, **kw)
    d = np.array([6.0, 9.0, 12.0, 15.0])
    rel = law.reduced_pressure(d) / (2 * law._Y[0] * law._Y[1] * np.exp(-d)) - 1
    # the next far-field terms are ~ d e^-2d (an asymmetric salt's quadratic term, driven by y1 y2 ~ e^-d, is
    # resonant): the relative difference falls like d e^-d
    assert np.all(np.abs(rel) < 10 * (1 + d) * np.exp(-d))
    assert law.contact_pressure == pytest.approx(law.pressure_scale * 2 * law._Y[0] * law._Y[1], rel=1e-15)


@pytest.mark.parametrize("z, psi", [((2, 1), 0.06), ((1, 2), 0.06),
                                    pytest.param((2, 1), -0.06, marks=pytest.mark.slow),
                                    pytest.param((1, 2), -0.06, marks=pytest.mark.slow)])
def test_constant_charge_above_regulated_above_constant_potential(z, psi):
    h = np.geomspace(0.02, 5.0, 40) * salt(z, psi).debye_length
    P = [salt(z, psi, p).pressure(h) for p in (0.0, 0.3, 0.7, 1.0)]
    for lo, hi in zip(P[:-1], P[1:]):
        assert np.all(hi >= lo) and np.all(hi > lo * (1 + 1e-6))


# -- the z:z law -------------------------------------------------------------------------------------------

_ZZ_KW = [dict(potential=0.06), dict(potential=0.06, regulation=1.0), dict(potential=-0.05, regulation=0.35),
          dict(surface_charge=0.01, regulation=0.6), dict(potential=(0.06, -0.02), regulation=(0.0, 0.3))]


@pytest.mark.parametrize("z, kw", [(z, kw) if (z + i) % 3 == 0 else pytest.param(z, kw, marks=pytest.mark.slow)
                                   for z in (1, 2, 3) for i, kw in enumerate(_ZZ_KW)])
def test_reduces_to_the_zz_law(z, kw):
    zz = ae.PoissonBoltzmann(**kw, concentration=C, valence=z)
    law = ae.PoissonBoltzmannElectrolyte(ions=((z, C), (-z, C)), **kw)
    assert law.debye_length == pytest.approx(zz.debye_length, rel=1e-15)
    assert law.potential == pytest.approx(zz.potential, rel=1e-14)
    assert law.surface_charge == pytest.approx(zz.surface_charge, rel=1e-14)
    h = np.geomspace(5e-5, 30.0, 60) * law.debye_length
    # tabulated: two tables of tolerance 1e-10 built from node values that agree to ~1e-13
    np.testing.assert_allclose(law.pressure(h), zz.pressure(h), rtol=1e-11, atol=0)
    # the direct solves themselves, in the two laws' units
    d = np.array([1e-6, 1e-3, 0.3, 2.0, 9.0])
    np.testing.assert_allclose(law._solve(d)[0] * z * z, zz._solve(d)[0], rtol=1e-12, atol=0)
    # the energy is integrated over each table's panels (each to 1e-10: a split may differ)
    np.testing.assert_allclose(law.energy_per_area(h), zz.energy_per_area(h), rtol=1e-9, atol=0)
    np.testing.assert_allclose(law.derjaguin_force(h, 5e-6), zz.derjaguin_force(h, 5e-6), rtol=1e-9, atol=0)
    # the derivatives: of two tables of the same tolerance (below 1e-4 lambda both difference direct solves, where
    # the pressure is nearly flat), as h dp/dh against the pressure's size
    t = h >= 1e-4 * law.debye_length
    scale = np.max(np.abs(zz.pressure(h)))
    np.testing.assert_allclose(h[t] * law.dpressure_dgap(h[t]), h[t] * zz.dpressure_dgap(h[t]), rtol=0,
                               atol=1e-9 * scale)
    np.testing.assert_allclose(h * law.dpressure_dgap(h), h * zz.dpressure_dgap(h), rtol=0, atol=1e-6 * scale)


def test_general_collocation_against_the_zz_first_integral():
    """The collocation that solves different surfaces in an asymmetric salt, on a z:z salt, against the z:z
    law's closed-form first integral (an independent solver)."""
    from afm_ehd.physics import _pb_numerics as pbn
    d = np.array([0.05, 0.3, 1.0, 3.0, 8.0])
    e = pba.Electrolyte([2, -2], [1.0, 1.0])
    for s1, s2 in [((1.5, 0.0), (-0.5, 0.3)), ((1.0, 1.0), (0.4, 0.0)), ((2.0, 0.4), (-1.0, 0.4))]:
        P = pba.collocation_pressure(e, d, s1, s2)[0]
        ref = pbn.DifferentSurfaces((2 * s1[0], s1[1]), (2 * s2[0], s2[1]))(d)[0] / 4
        np.testing.assert_allclose(P, ref, rtol=1e-8, atol=1e-14)


# -- independent references: mpmath, 40 digits ------------------------------------------------------------------

def _mpG(ions):
    zs = [mp.mpf(z) for z, _ in ions]
    n = [mp.mpf(c) for _, c in ions]
    norm = sum(z * z * c for z, c in zip(zs, n))
    w = [c / norm for c in n]

    def G(y):
        return sum(wi * (mp.exp(-zi * y) - 1) for wi, zi in zip(w, zs))

    def dG(y):
        return -sum(wi * zi * mp.exp(-zi * y) for wi, zi in zip(w, zs))

    def inc(y, D):  # G(y + D) - G(y), without the cancellation of the difference near the turning point
        return sum(wi * mp.exp(-zi * y) * mp.expm1(-zi * D) for wi, zi in zip(w, zs))
    G.inc = inc
    return G, dG


def _mp_flight(G, P, a, b, turn=None):
    """int_a^b dy / sqrt(2 (G(y) - P)); ``turn``: a is the turning point (G(a) = P), removed by y = a + t^2."""
    if turn:
        s = mp.sign(b - a)  # G(a) = P to the root's digits: the level taken as exactly the turning point's
        return mp.quad(lambda t: 2 * t / mp.sqrt(2 * G.inc(a, s * t * t)) if t != 0 else
                       2 / mp.sqrt(2 * abs(mp.diff(G, a))), [0, mp.sqrt(abs(b - a))])
    return mp.quad(lambda y: 1 / mp.sqrt(2 * (G(y) - P)), [a, b])


def _mp_root(f, a, b):
    """The root of ``f`` bracketed by ``a`` and ``b`` (a sign change): bisection to 35 digits of the bracket."""
    a, b = mp.mpf(a), mp.mpf(b)
    fa = f(a)
    for _ in range(400):
        m = (a + b) / 2
        fm = f(m)
        if fm == 0 or abs(b - a) < mp.mpf(10) ** -35 * (1 + abs(m)):
            return m
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
    return (a + b) / 2


def _mp_identical(ions, yinf, p, P):
    """Gap of identical plates at midplane level P (parametric: the gap from P, no root in the gap)."""
    G0, dG0 = _mpG(ions)
    sgn = 1 if yinf > 0 else -1
    def G(a):  # in |y|: the surface positive
        return G0(sgn * a)
    G.inc = lambda a, D: G0.inc(sgn * a, sgn * D)
    Y = mp.mpf(abs(yinf))
    top = mp.mpf(60)
    am = _mp_root(lambda a: G(a) - P, 0, top)
    S = mp.sqrt(2 * G(Y))
    if p == 0:
        ys = Y
    elif p == 1:
        ys = _mp_root(lambda a: G(a) - P - S ** 2 / 2, am, top)
    else:
        c = sgn * dG0(sgn * Y) / S * (1 - p) / p
        ys = _mp_root(lambda a: mp.sqrt(max(0, 2 * (G(a) - P))) - (S - c * (a - Y)), max(am, Y), Y + S / c)
    return 2 * _mp_flight(G, P, am, ys, turn=True)


def _mp_contact_level(ions, yinf, p):
    """Largest P of identical plates: G(yinf) (CP); G at the regulated surface's zero-charge state (CR)."""
    G0, dG0 = _mpG(ions)
    sgn = 1 if yinf > 0 else -1
    Y = mp.mpf(abs(yinf))
    G = lambda a: G0(sgn * a)          # noqa: E731
    if p == 0:
        return G(Y)
    if p == 1:
        return 4 * G(Y)
    S = mp.sqrt(2 * G(Y))
    c = sgn * dG0(sgn * Y) / S * (1 - p) / p
    return G(Y + S / c)


MIX = ((2, 1e-3), (1, 3e-3), (-1, 5e-3))   # a 2:1 + 1:1 mixture
CASES_IDENTICAL = [(((2, 1), (-1, 2)), 2.5, 0.0), (((2, 1), (-1, 2)), -2.5, 1.0), (((1, 2), (-2, 1)), 3.0, 0.4),
                   (MIX, -1.5, 0.7)]


@pytest.mark.parametrize("ions, yinf, p", CASES_IDENTICAL[:2] + [pytest.param(*c, marks=pytest.mark.slow)
                                                                  for c in CASES_IDENTICAL[2:]])
def test_identical_plates_against_mpmath(ions, yinf, p):
    mp.mp.dps = 40
    law = ae.PoissonBoltzmannElectrolyte(ions=ions, potential=yinf * KT_E, regulation=p)
    top = _mp_contact_level(ions, yinf, p)
    for frac in ("1e-7", "1e-3", "0.05", "0.4", "0.9"):
        P = mp.mpf(frac) * top
        d = _mp_identical(ions, yinf, p, P)
        got = law.reduced_pressure(np.array([float(d)]))[0]
        assert got == pytest.approx(float(P), rel=1e-8), (frac, float(d))


@pytest.mark.slow
def test_different_plates_against_mpmath():
    """Different surfaces in a 2:1 salt (collocation) against the first integral solved in mpmath: for a level P
    the gap is the time of flight between the two boundary states (with the turning point where there is one)."""
    mp.mp.dps = 40
    ions = ((2, 1e-3), (-1, 2e-3))
    G, dG = _mpG(ions)
    # CP 3 / CP 1 kT/e: at large gaps the profile turns (at G(y_t) = P < G(1)); below the gap where the turning
    # point reaches surface 2 it is monotone, and P falls from its maximum G(1) to -inf as the gap closes
    law = ae.PoissonBoltzmannElectrolyte(ions=ions, potential=(3 * KT_E, 1 * KT_E))
    y1, y2 = mp.mpf(3), mp.mpf(1)
    for frac in ("0.02", "0.5", "0.95"):
        P = mp.mpf(frac) * G(y2)
        yt = _mp_root(lambda y: G(y) - P, 0, y2)
        d = _mp_flight(G, P, yt, y1, turn=True) + _mp_flight(G, P, yt, y2, turn=True)
        assert law.reduced_pressure(np.array([float(d)]))[0] == pytest.approx(float(P), rel=1e-8), frac
    for frac in ("0.9", "0", "-3"):
        P = mp.mpf(frac) * G(y2)
        d = _mp_flight(G, P, y2, y1)
        assert law.reduced_pressure(np.array([float(d)]))[0] == pytest.approx(float(P), rel=1e-8, abs=1e-8 * float(G(y2))), frac
    # CP 2 / CR -1 (p = 0.5): the profile crosses zero, P < 0; surface 2's state on its line at the level P
    law = ae.PoissonBoltzmannElectrolyte(ions=ions, potential=(2 * KT_E, -1 * KT_E), regulation=(0.0, 0.5))
    Y2 = mp.mpf(-1)
    S2 = -mp.sqrt(2 * G(Y2))
    c2 = dG(Y2) / S2
    for P in ("-0.01", "-0.2", "-1.0"):
        P = mp.mpf(P)
        # attraction: the field at surface 2 exceeds its isolated one, so its charge has grown: y_B > Y2
        yB = _mp_root(lambda y: -mp.sqrt(2 * (G(y) - P)) - (S2 - c2 * (y - Y2)), Y2, 0)
        d = _mp_flight(G, P, yB, mp.mpf(2))
        assert law.reduced_pressure(np.array([float(d)]))[0] == pytest.approx(float(P), rel=1e-8), float(P)


def test_derjaguin_force_against_the_integrated_pressure():
    law = salt((2, 1), 0.05, 0.4)
    lam = law.debye_length
    D = np.array([0.1, 0.5, 2.0]) * lam
    x, w = np.polynomial.legendre.leggauss(80)
    for Di in D:  # W(D) = int_D^inf P: in u = ln h from D to 40 lambda (the rest is ~e^-40)
        a, b = math.log(Di), math.log(40 * lam)
        u = 0.5 * (a + b) + 0.5 * (b - a) * x
        W = 0.5 * (b - a) * np.sum(w * law.pressure(np.exp(u)) * np.exp(u))
        assert law.derjaguin_force(Di, 5e-6) == pytest.approx(2 * math.pi * 5e-6 * W, rel=1e-9)


# -- the law's protocol -----------------------------------------------------------------------------------------

def test_registered_round_trip_and_salt():
    assert SURFACE_FORCES["poisson_boltzmann_electrolyte"] is ae.PoissonBoltzmannElectrolyte
    law = ae.PoissonBoltzmannElectrolyte.salt((2, 1), 2e-3, surface_charge=(-0.01, 0.004), regulation=(1.0, 0.3))
    assert law.ions == ((2, 2e-3), (-1, 4e-3))
    assert ae.PoissonBoltzmannElectrolyte.salt((3, 2), 1e-3, potential=0.01).ions == ((3, 2e-3), (-2, 3e-3))
    assert surface_force_from_dict(law.to_dict()) == law
    mix = ae.PoissonBoltzmannElectrolyte(ions=MIX, potential=0.03)
    assert surface_force_from_dict(mix.to_dict()) == mix


@pytest.mark.parametrize("kw, match", [
    (dict(ions=((2, 1e-3), (-1, 1e-3)), potential=0.02), "electroneutral"),
    (dict(ions=((1, 1e-3),), potential=0.02), "cation and one anion"),
    (dict(ions=((0, 1e-3), (-1, 1e-3)), potential=0.02), "valence"),
    (dict(ions=((5, 1e-3), (-5, 1e-3)), potential=0.02), "valence"),
    (dict(ions=((1, -1e-3), (-1, 1e-3)), potential=0.02), "concentration"),
    (dict(ions=((1, 1e-3), (-1, 1e-3))), "exactly one of potential"),
    (dict(ions=((2, 1e-3), (-1, 2e-3)), potential=0.6), "beyond 40"),
    (dict(ions=((2, 1e-3), (-1, 2e-3)), potential=0.02, regulation=1.5), r"\[0, 1\]"),
    (dict(potential=0.02), "needs ions"),
])
def test_bad_input_names_the_parameter(kw, match):
    with pytest.raises(ValueError, match=match):
        ae.PoissonBoltzmannElectrolyte(**kw)


# -- surface sites: the linearisation gives the regulation parameter ------------------------------------------

def _mp_site_charge(kind, pK, pH, y):
    """The site model's charge / (e Gamma) in mpmath, from the mass-action laws written out directly."""
    h = mp.mpf(10) ** (-mp.mpf(pH)) * mp.exp(-y)          # the surface's proton activity (Boltzmann)
    if kind == "acid":                                     # [A-]/[AH] = K/h
        K = mp.mpf(10) ** (-mp.mpf(pK))
        return -(K / h) / (1 + K / h)
    if kind == "base":                                     # [BH+]/[B] = h/K
        K = mp.mpf(10) ** (-mp.mpf(pK))
        return (h / K) / (1 + h / K)
    K1, K2 = (mp.mpf(10) ** (-mp.mpf(v)) for v in pK)       # [AH2+]/[AH] = h/K1, [A-]/[AH] = K2/h
    return (h / K1 - K2 / h) / (1 + h / K1 + K2 / h)


@pytest.mark.parametrize("kind, pK, pH, ions", [
    ("acid", 7.5, 6.0, ((1, 1e-3), (-1, 1e-3))),           # silica-like, 1:1
    ("acid", 4.9, 5.5, ((2, 1e-3), (-1, 2e-3))),           # carboxyl latex in CaCl2
    ("base", 9.0, 7.0, ((1, 2e-3), (-2, 1e-3))),           # amidine in Na2SO4
    ("amphoteric", (4.0, 10.0), 5.5, ((2, 1e-3), (1, 3e-3), (-1, 5e-3))),
])
def test_site_model_linearisation_gives_the_regulation_parameter(kind, pK, pH, ions):
    """Trefalt-Behrens-Borkovec: p = C_dl / (C_dl + C_in), with the isolated state and both capacitances from an
    independent mpmath solution (mass action + Grahame, numerical derivatives at 40 digits)."""
    mp.mp.dps = 40
    Gamma = 2e17
    sites = ae.SurfaceSites(Gamma, pK, pH, kind=kind)
    law = ae.PoissonBoltzmannElectrolyte.from_sites(sites, ions)
    G, _ = _mpG(ions)
    n = [1000 * AVOGADRO * c for _, c in ions]
    strength = sum(z * z * ni for (z, _), ni in zip(ions, n))
    e = mp.mpf(ELEMENTARY_CHARGE)
    # reduced charge unit: sigma = eps kT kappa / e * s, with s = sign(y) sqrt(2 G(y))
    unit = mp.sqrt(mp.mpf(EPS) * mp.mpf(KT) * mp.mpf(strength))  # eps kT kappa / e = sqrt(eps kT sum z^2 n)

    def diffuse(y):
        return mp.sign(y) * unit * mp.sqrt(2 * G(y))

    def site(y):
        return e * Gamma * _mp_site_charge(kind, pK, pH, y)
    y0 = _mp_root(lambda y: site(y) - diffuse(y), -20, 20)
    assert law.potential[0] / KT_E == pytest.approx(float(y0), rel=1e-11, abs=1e-13)
    assert law.surface_charge[0] == pytest.approx(float(site(y0)), rel=1e-10, abs=1e-16)
    c_dl = mp.diff(diffuse, y0)
    c_in = -mp.diff(site, y0)
    p = c_dl / (c_dl + c_in)
    assert law.regulation[0] == pytest.approx(float(p), rel=1e-10)
    assert 0.0 < law.regulation[0] < 1.0
    # the law's regulation, C_in = C_dl (1 - p) / p, reproduces the site charge to first order about the isolated
    # state (reduced potential step 1e-4: second-order remainder ~1e-8 of the charge)
    p_law = law.regulation[0]
    lin = law.surface_charge[0] - float(c_dl) * (1 - p_law) / p_law * 1e-4
    assert lin == pytest.approx(float(site(y0 + mp.mpf("1e-4"))), rel=1e-6)


def test_site_model_points_of_zero_charge_and_bad_input():
    amph = ae.SurfaceSites(1e18, (4.0, 10.0), 7.0, kind="amphoteric")   # pH = (pK1 + pK2)/2: uncharged
    assert abs(amph.charge(0.0)) < 1e-12 * ELEMENTARY_CHARGE * 1e18
    acid = ae.SurfaceSites(1e18, 5.0, 5.0, kind="acid")                  # pH = pK: half the sites dissociated
    assert acid.charge(0.0) == pytest.approx(-0.5 * ELEMENTARY_CHARGE * 1e18, rel=1e-15)
    assert acid.inner_capacitance(0.0) == pytest.approx(0.25 * ELEMENTARY_CHARGE ** 2 * 1e18 / KT, rel=1e-14)
    with pytest.raises(ValueError, match="kind"):
        ae.SurfaceSites(1e18, 5.0, 5.0, kind="zwitterion")
    with pytest.raises(ValueError, match="pK1 < pK2"):
        ae.SurfaceSites(1e18, (8.0, 4.0), 5.0, kind="amphoteric")
    with pytest.raises(ValueError, match="density"):
        ae.SurfaceSites(-1.0, 5.0, 5.0)
    with pytest.raises(ValueError, match=r"pH must lie in \[-2, 16\].*20"):
        ae.SurfaceSites(1e18, 5.0, 20.0)
