"""Exact Poisson-Boltzmann double layer (issue 28): closed forms, limits and independent high-precision solutions."""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.physics import _pb_first_integral as pbf
from afm_ehd.physics import _pb_numerics as pbn
from afm_ehd.physics.constants import BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY
from afm_ehd.physics.poisson_boltzmann import PoissonBoltzmann
from afm_ehd.physics.surface_forces import SURFACE_FORCES, surface_force_from_dict

KT_E = BOLTZMANN * 298.15 / ELEMENTARY_CHARGE  # 25.7 mV


def law(psi, p=0.0, **kw):
    kw.setdefault("debye_length", 10e-9)
    return PoissonBoltzmann(potential=psi, regulation=p, **kw)


# -- an independent reference: mpmath quadrature of the first integral, identical plates --------------------

def _mp_half_gap(ym, ys):
    """int_ym^ys dy / sqrt(2 (cosh y - cosh ym)), with y = ym + t^2 removing the end singularity."""
    def f(t):
        if t == 0:
            return 2 / mp.sqrt(2 * mp.sinh(ym))
        return 2 * t / mp.sqrt(4 * mp.sinh(ym + t * t / 2) * mp.sinh(t * t / 2))
    return mp.quad(f, [0, mp.sqrt(ys - ym)])


def _mp_surface(ym, yinf, p):
    """Surface potential of identical regulated plates for midplane potential ym (mpmath root of the BC)."""
    yinf = mp.mpf(yinf)
    sinf, g = 2 * mp.sinh(yinf / 2), mp.cosh(yinf / 2)
    if p == 0:
        return yinf
    if p == 1:
        return mp.acosh(mp.cosh(ym) + sinf**2 / 2)

    def bc(ys):
        return p * (mp.sqrt(2 * (mp.cosh(ys) - mp.cosh(ym))) - sinf) + (1 - p) * g * (ys - yinf)
    hi = yinf + sinf / (g * (1 - p) / p)
    return mp.findroot(bc, (max(ym, yinf), hi), solver="bisect", tol=mp.mpf("1e-45"), maxsteps=500)


def mp_state(ym, yinf, p):
    """(reduced gap, reduced pressure cosh(ym) - 1) of identical plates with midplane potential ``ym``, ~25 digits.

    Parametric: one quadrature per point, no root in the gap.
    """
    mp.mp.dps = 25
    ym = mp.mpf(ym)
    ys = _mp_surface(ym, yinf, p)
    return 2 * _mp_half_gap(ym, ys), 2 * mp.sinh(ym / 2) ** 2


@pytest.mark.parametrize("p, midplane", [(0.0, ("0.02", "0.8", "2.999")), (1.0, ("0.02", "0.8", "6")),
                                         (0.35, ("0.02", "0.8", "3.97"))])
def test_identical_plates_match_mpmath_quadrature(p, midplane):
    yinf = 3.0  # 77 mV
    pb = law(yinf * KT_E, p)
    gaps, refs = [], []
    for ym in midplane:   # gaps from below 0.1 to beyond 5 Debye lengths
        d, P = mp_state(mp.mpf(ym), yinf, p)
        gaps.append(float(d))
        refs.append(float(P))
    mine = pb.reduced_pressure(np.array(gaps))
    assert min(gaps) < 0.1 and max(gaps) > 5
    for di, mi, ref in zip(gaps, mine, refs):
        assert abs(mi - ref) <= 1e-8 * abs(ref), (p, di, mi, ref)
    # the same through the physical interface: Pi = 2 c0 kT P at h = d lambda
    d = np.array(gaps)
    assert np.allclose(pb.pressure(d * pb.debye_length), pb.pressure_scale * mine, rtol=1e-14, atol=0)


def test_half_gap_elliptic_form_against_mpmath():
    mp.mp.dps = 30
    for ym, eta in [(1e-4, 3.0), (0.7, 2.3), (4.0, 1e-6), (2.0, 10.0)]:
        ref = float(_mp_half_gap(mp.mpf(ym), mp.mpf(ym) + mp.mpf(eta)))
        assert abs(float(pbn.half_gap(ym, eta)) - ref) <= 1e-12 * ref


def test_weak_overlap_limit():
    """Far apart, the exact law tends to 64 c0 kT tanh tanh exp(-h/lambda) with a relative error ~ exp(-d)."""
    psi = (0.08, 0.03)
    for bc in [(0.0, 0.0), (1.0, 1.0), (0.3, 0.8)]:
        pb = PoissonBoltzmann(potential=psi, regulation=bc, concentration=1e-3)
        lsa = ae.DoubleLayer(psi, concentration=1e-3)
        assert pb.debye_length == pytest.approx(lsa.debye_length, rel=1e-14)
        errs = []
        for d in (8.0, 12.0):
            h = d * pb.debye_length
            errs.append(abs(float(pb.pressure(h)) / float(lsa.pressure(h)) - 1.0))
        assert errs[0] < 30 * math.exp(-8.0) and errs[1] < 30 * math.exp(-12.0), (bc, errs)
        assert errs[1] < errs[0] * math.exp(-2.0)  # the difference decays like exp(-d), not slower
        assert abs(float(pb.pressure(40 * pb.debye_length)) / float(lsa.pressure(40 * pb.debye_length)) - 1) < 1e-12


def _dh(d, y1, p1, y2, p2):
    """Debye-Hueckel (linearised) pressure for linear regulation: y = A cosh x + B sinh x."""
    ch, sh = math.cosh(d), math.sinh(d)
    # surface 1: p1 (-B - y1) + (1 - p1) (A - y1) = 0; surface 2: p2 (A sh + B ch - y2) + (1 - p2) (A ch + B sh - y2) = 0
    M = np.array([[1 - p1, -p1], [p2 * sh + (1 - p2) * ch, p2 * ch + (1 - p2) * sh]])
    A, B = np.linalg.solve(M, [y1, y2])
    return 0.5 * (A * A - B * B)


@pytest.mark.parametrize("bc", [(0.0, 0.0), (1.0, 1.0), (0.5, 0.5), (0.0, 1.0), (0.2, 0.9)])
def test_debye_hueckel_limit(bc):
    y = (2e-4, -0.7e-4)  # 5 and -2 uV: linear to ~y^2 (CC at 0.05 lambda: potentials ~3e-3)
    pb = PoissonBoltzmann(potential=tuple(v * KT_E for v in y), regulation=bc, debye_length=5e-9)
    for d in (0.05, 0.3, 1.0, 4.0):
        ref = _dh(d, y[0], bc[0], y[1], bc[1])
        assert abs(float(pb.reduced_pressure(np.array([d]))[0]) - ref) <= 1e-5 * abs(ref), (bc, d)
    # identical surfaces, closed forms: CP y0^2 / (2 cosh^2(d/2)), CC s^2 / (2 sinh^2(d/2))
    y0 = 1e-4
    for p, f in [(0.0, lambda d: y0**2 / (2 * math.cosh(d / 2) ** 2)), (1.0, lambda d: y0**2 / (2 * math.sinh(d / 2) ** 2))]:
        pb = law(y0 * KT_E, p)
        for d in (0.1, 2.0):
            assert float(pb.reduced_pressure(np.array([d]))[0]) == pytest.approx(f(d), rel=2e-6)


def test_constant_charge_above_regulated_above_constant_potential():
    gaps = np.array([0.01, 0.1, 0.5, 1.0, 2.0, 4.0])
    for yinf in (1.0, 4.0):
        P = [law(yinf * KT_E, p).reduced_pressure(gaps) for p in (0.0, 0.25, 0.5, 0.75, 1.0)]
        for lower, upper in zip(P[:-1], P[1:]):
            assert np.all(upper > lower)
        assert np.all(P[0] > 0)


def test_small_gap_limits():
    """CC: the counterion-only pressure 2 sigma kT / (e h) of DoubleLayerSmallGap; CP: cosh(y_s) - 1."""
    sigma = 0.01
    pb = PoissonBoltzmann(surface_charge=sigma, regulation=1.0, debye_length=10e-9)
    small = ae.DoubleLayerSmallGap(sigma)
    for h in (1e-13, 1e-12):  # below the table: the direct solve
        assert float(pb.pressure(h)) == pytest.approx(float(small.pressure(h)), rel=3 * h / 10e-9 + 1e-12)
    y = 2.0
    cp = law(y * KT_E, 0.0)
    assert float(cp.reduced_pressure(np.array([1e-6]))[0]) == pytest.approx(math.cosh(y) - 1, rel=1e-9)


def test_surface_charge_and_potential_follow_grahame():
    pb = PoissonBoltzmann(surface_charge=(0.02, -0.005), concentration=0.01, valence=2)
    c0 = 1000 * 6.02214076e23 * 0.01
    eps = 78.5 * VACUUM_PERMITTIVITY
    kT = BOLTZMANN * 298.15
    for sig, psi in zip(pb.surface_charge, pb.potential):
        assert sig == pytest.approx(math.sqrt(8 * c0 * eps * kT) * math.sinh(2 * ELEMENTARY_CHARGE * psi / (2 * kT)),
                                    rel=1e-12)
    # z:z screening: lambda = lambda_1:1 / z at the same salt concentration
    assert pb.debye_length == pytest.approx(ae.debye_length(0.01) / 2, rel=1e-12)
    back = PoissonBoltzmann(potential=pb.potential, concentration=0.01, valence=2)
    assert back.surface_charge == pytest.approx(pb.surface_charge, rel=1e-12)


def _mp_monotone_gap(C, ylo, yhi):
    """int_ylo^yhi dy / sqrt(2 (cosh y - C)) for a monotone profile (cosh y > C on the interval)."""
    return mp.quad(lambda y: 1 / mp.sqrt(2 * (mp.cosh(y) - C)), [ylo, yhi])


def _mp_regulated_potential(C, yinf, p):
    """Potential of a surface whose inward field makes the profile fall away from it: s = +sqrt(2 (cosh y - C))."""
    yinf = mp.mpf(yinf)
    sinf, g = 2 * mp.sinh(yinf / 2), mp.cosh(yinf / 2)
    return mp.findroot(lambda y: p * (mp.sqrt(2 * (mp.cosh(y) - C)) - sinf) + (1 - p) * g * (y - yinf),
                       (mp.acosh(max(C, 1)) + mp.mpf("1e-30"), yinf + sinf / (g * (1 - p) / p)), solver="bisect",
                       tol=mp.mpf("1e-45"), maxsteps=500)


def mp_asymmetric_states():
    """(surfaces, [(reduced gap, reduced pressure)]): mpmath quadrature of the first integral, parametric in C."""
    mp.mp.dps = 25
    out = []
    # constant potentials 3 and 1: profiles with a minimum ym (C = cosh ym) at large gaps, monotone at small ones
    pts = []
    for ym in ("0.05", "0.6"):
        ym = mp.mpf(ym)
        pts.append((_mp_half_gap(ym, mp.mpf(3)) + _mp_half_gap(ym, mp.mpf(1)), mp.cosh(ym) - 1))
    for C in ("1.3", "-4", "-200"):
        C = mp.mpf(C)
        pts.append((_mp_monotone_gap(C, mp.mpf(1), mp.mpf(3)), C - 1))
    out.append((((3.0, 0.0), (1.0, 0.0)), pts))
    # a regulating surface (3, p = 0.3) against a constant-charge one of opposite sign (-2): monotone, C < 1
    pts = []
    s2 = 2 * mp.sinh(mp.mpf(-1))
    for C in ("0.9", "-1", "-1.75"):
        C = mp.mpf(C)
        y1 = _mp_regulated_potential(C, 3.0, mp.mpf("0.3"))
        y2 = -mp.acosh(C + s2 * s2 / 2)
        pts.append((_mp_monotone_gap(C, y2, y1), C - 1))
    out.append((((3.0, 0.3), (-2.0, 1.0)), pts))
    # constant charge (4) against an uncharged conductor at zero potential: image attraction, C < 1
    pts = []
    s1 = 2 * mp.sinh(mp.mpf(2))
    for C in ("0.999", "0.5", "-20"):
        C = mp.mpf(C)
        pts.append((_mp_monotone_gap(C, mp.mpf(0), mp.acosh(C + s1 * s1 / 2)), C - 1))
    out.append((((4.0, 1.0), (0.0, 0.0)), pts))
    return out


def test_asymmetric_surfaces_match_mpmath_quadrature():
    gaps = []
    for (s1, s2), pts in mp_asymmetric_states():
        pb = PoissonBoltzmann(potential=(s1[0] * KT_E, s2[0] * KT_E), regulation=(s1[1], s2[1]), debye_length=3e-9)
        d = np.array([float(g) for g, _ in pts])
        ref = np.array([float(P) for _, P in pts])
        mine = pb.reduced_pressure(d)
        gaps += list(d)
        assert np.all(np.abs(mine - ref) <= 1e-8 * np.abs(ref)), ((s1, s2), d, mine, ref)
    assert min(gaps) < 0.1 and max(gaps) > 4


def test_high_opposite_charges_near_the_attraction_minimum_match_mpmath():
    """Constant charges 8 and -6 (205 and -154 mV): at 0.05-0.1 Debye lengths the weaker surface's potential has
    changed sign and Newton from the superposition of the isolated profiles drove |tanh(y/4)| to 1 (NaN); the
    continuation in the potentials solves it. mpmath: monotone profile, both surface potentials positive, C from
    the attraction minimum (C = 1 - s2^2/2 = -199) past P = 0 to repulsion."""
    mp.mp.dps = 25
    y1, y2 = 8.0, -6.0
    s1, s2 = 2 * mp.sinh(mp.mpf(y1) / 2), 2 * mp.sinh(mp.mpf(y2) / 2)
    gaps, refs = [], []
    for C in ("-150", "-50", "-1", "5", "100"):
        C = mp.mpf(C)
        top, bottom = mp.acosh(C + s1**2 / 2), mp.acosh(C + s2**2 / 2)
        gaps.append(float(_mp_monotone_gap(C, bottom, top)))
        refs.append(float(C - 1))
    d, ref = np.array(gaps), np.array(refs)
    assert 0.05 < d.min() and d.max() < 0.12
    P, err = pbn.collocation_pressure(d, (y1, 1.0), (y2, 1.0))
    assert np.all(np.abs(P - ref) <= 1e-8 * np.abs(ref)), (d, P, ref)
    pb = PoissonBoltzmann(potential=(y1 * KT_E, y2 * KT_E), regulation=1.0, debye_length=3e-9)
    assert np.all(np.abs(pb.reduced_pressure(d) - ref) <= 1e-8 * np.abs(ref))


def test_first_integral_matches_mpmath_for_two_regulating_surfaces():
    """The fit's case (two potentials, one regulation parameter): both surfaces regulate. mpmath, parametric in C:
    opposite signs (monotone profile, C < 1) and the same sign (a minimum ym = acosh C between the plates)."""
    mp.mp.dps = 25
    p = mp.mpf("0.4")
    cases = []
    y1, y2 = 2.0, -1.5
    for C in ("0.9", "0", "-1.5"):
        C = mp.mpf(C)
        top, bottom = _mp_regulated_potential(C, y1, p), -_mp_regulated_potential(C, -y2, p)
        cases.append(((y1, y2), _mp_monotone_gap(C, bottom, top), C - 1))
    y1, y2 = 3.0, 1.0
    for ym in ("0.05", "0.4"):
        ym = mp.mpf(ym)
        C = mp.cosh(ym)
        g = _mp_half_gap(ym, _mp_regulated_potential(C, y1, p)) + _mp_half_gap(ym, _mp_regulated_potential(C, y2, p))
        cases.append(((y1, y2), g, C - 1))
    for (a, b), gap, P in cases:
        mine, res, solved = pbf.first_integral_pressure(np.array([float(gap)]), (a, 0.4), (b, 0.4))
        assert solved[0] and abs(mine[0] - float(P)) <= 1e-12 * abs(float(P)), (a, b, float(gap), mine, float(P))
        law = PoissonBoltzmann(potential=(a * KT_E, b * KT_E), regulation=0.4, debye_length=3e-9)
        assert float(law.reduced_pressure(np.array([float(gap)]))[0]) == pytest.approx(float(P), rel=1e-10)
    assert {float(g) < 0.5 for _, g, _ in cases} | {float(g) > 4 for _, g, _ in cases} == {True, False}


def test_uncharged_regulating_surface_against_a_charged_one_matches_mpmath():
    """An uncharged surface that regulates (p = 0.5: s = -y) against a charged one: at large gaps its potential
    y1 is small and P ~ y1^4 / 24, the difference of two nearly equal terms (written plainly, the first integral
    lost ~1/y1^2 of its digits: 1.4e-10 at 6.7 Debye lengths). mpmath, parametric in y1: a monotone profile."""
    mp.mp.dps = 30
    for y1 in ("0.3", "0.01", "0.003"):
        y1 = mp.mpf(y1)
        C = mp.cosh(y1) - y1 ** 2 / 2
        gap = _mp_monotone_gap(C, y1, _mp_regulated_potential(C, 3.0, mp.mpf("0.2")))
        P, err, solved = pbf.first_integral_pressure(np.array([float(gap)]), (0.0, 0.5), (3.0, 0.2))
        assert solved[0] and abs(P[0] - float(C - 1)) <= 1e-12 * float(C - 1), (float(gap), P, float(C - 1))


@pytest.mark.parametrize("s1, s2", [((2.3, 0.0), (-0.8, 0.3)), ((3.0, 0.4), (1.0, 0.4)), ((4.0, 1.0), (0.5, 0.0)),
                                    ((-1.0, 1.0), (2.5, 0.7)), ((5.0, 0.6), (5.1, 0.6)), ((6.0, 0.0), (-6.0, 0.9))])
def test_first_integral_agrees_with_collocation(s1, s2):
    """Two independent solvers of the same boundary-value problem, from 2e-5 (below the table) to 30 Debye
    lengths; the first integral solves every gap itself (no collocation fallback on these)."""
    d = np.geomspace(2e-5, 30.0, 40)
    P, res, solved = pbf.first_integral_pressure(d, s1, s2)
    assert np.all(solved)
    ref, err = pbn.collocation_pressure(d, s1, s2)
    assert np.all(np.abs(P - ref) <= 1e-8 * np.abs(ref) + 1e-16), (d[np.argmax(np.abs(P / ref - 1))], P, ref)
    # the same plates the other way round (the other surface's line as the parameter): within the stated errors
    mirrored, err2, solved2 = pbf.first_integral_pressure(d, s2, s1)
    assert np.all(solved2) and np.all(np.abs(mirrored - P) <= res + err2 + 1e-13 * np.abs(P))
    assert np.all(res <= 1e-10 * np.abs(P))


def test_different_surface_laws_are_built_without_collocation(monkeypatch):
    """The speed of a new law for different surfaces rests on the first integral solving every table node: with
    the collocation made to fail, the benchmark's laws still build (and fit evaluations stay fast)."""
    def refuse(*args, **kwargs):
        raise AssertionError("collocation used")
    monkeypatch.setattr(pbn, "collocation_pressure", refuse)
    for kw in (dict(potential=(0.06, -0.02), regulation=(0.0, 0.3)), dict(potential=(0.05, -0.02), regulation=0.4),
               dict(potential=(0.06, 0.02), regulation=(1.0, 0.0)), dict(potential=(0.2, -0.15), regulation=1.0)):
        law = PoissonBoltzmann(**kw, debye_length=5e-9)
        assert law.accuracy < 1e-9
        assert np.all(np.isfinite(law.derjaguin_force(np.geomspace(1e-12, 1e-7, 50), 5e-6)))


def test_image_attraction_table_states_an_honest_accuracy():
    """A charged surface against an uncharged conductor: the weak-overlap amplitude is 0, the pressure (an image
    attraction ~ exp(-2d)) falls below any that matters far out; the table's estimate has an absolute floor there
    (it had none: 150 panels and a stated accuracy of 1e-3)."""
    pb = PoissonBoltzmann(potential=(4 * KT_E, 0.0), regulation=(1.0, 0.0), debye_length=1e-8)
    assert pb.contact_pressure == 0.0
    assert pb.accuracy < 1e-8
    d = np.geomspace(1e-3, 20.0, 60)
    direct = pb._solve(d)[0]
    assert np.all(direct < 0)
    assert np.all(np.abs(pb.reduced_pressure(d) - direct) <= 1e-8 * np.abs(direct) + 1e-17)


def test_uncharged_surfaces_have_no_double_layer():
    pb = PoissonBoltzmann(potential=0.0, regulation=(0.0, 1.0), debye_length=1e-8)
    h = np.geomspace(1e-12, 1e-6, 50)
    assert np.all(pb.pressure(h) == 0.0) and np.all(pb.energy_per_area(h) == 0.0)


def test_collocation_that_cannot_converge_is_refused_not_nan():
    """Constant charges of 16 kT (410 mV) and opposite sign: outside what the collocation resolves at gaps of
    ~1e-4 Debye lengths (it gave NaN); the law refuses with a ValueError naming the potentials (a fit penalises
    such a region)."""
    d = np.array([1.3728e-4, 2.008e-4])
    with pytest.raises(ArithmeticError, match="did not converge"):
        pbn.collocation_pressure(d, (16.0, 1.0), (-16.0, 1.0))
    pb = PoissonBoltzmann(potential=(16 * KT_E, -16 * KT_E), regulation=1.0, debye_length=1e-8)
    with pytest.raises(ValueError, match=r"potential = .* could not be solved"):
        pb._solve(d)  # the direct solve (a table build would take seconds before failing)


def test_collocation_reproduces_the_elliptic_solution():
    d = np.array([1e-3, 0.1, 1.0, 6.0, 15.0])
    for p in (0.0, 0.6, 1.0):
        ref = pbn.symmetric_pressure(d, 5.0, p)[0]
        P, err = pbn.collocation_pressure(d, (5.0, p), (5.0, p))
        assert np.all(np.abs(P - ref) <= 1e-8 * np.abs(ref))


def test_table_matches_direct_solves_and_states_its_accuracy():
    rng = np.random.default_rng(3)
    d = np.exp(rng.uniform(math.log(1e-4), math.log(40.0), 300))
    for pb in (law(0.1, 0.4), PoissonBoltzmann(potential=(0.1, -0.04), regulation=(1.0, 0.2), debye_length=1e-8)):
        direct = pb._solve(d)[0]
        tab = pb.reduced_pressure(d)
        assert np.all(np.abs(tab - direct) <= 1e-8 * np.abs(direct) + 1e-13 * np.max(np.abs(direct)))
        assert pb.accuracy < 1e-9


def test_table_built_down_to_the_gaps_asked_for_extends_consistently():
    """A new law solves only the panels down to the smallest gap asked for; a smaller gap later solves the rest.
    Force, pressure and energy are those of a law whose table was built whole, before and after the extension."""
    kw = dict(potential=(0.06, -0.02), regulation=(0.0, 0.3), debye_length=5e-9)
    whole = PoissonBoltzmann(**kw)
    whole.accuracy
    lazy = PoissonBoltzmann(**kw)
    far = np.geomspace(0.2, 8.0, 30) * 5e-9
    near = np.geomspace(2e-4, 0.1, 30) * 5e-9
    first = lazy.derjaguin_force(far, 5e-6)
    assert lazy._table.edges[0] > math.log(0.01) and lazy._table._pending   # the small-gap panels wait
    assert np.allclose(first, whole.derjaguin_force(far, 5e-6), rtol=1e-13, atol=0)
    assert np.allclose(lazy.pressure(near), whole.pressure(near), rtol=1e-13, atol=0)   # extends
    assert not lazy._table._pending and lazy._table.edges[0] == whole._table.edges[0]
    for h in (far, near):
        assert np.allclose(lazy.energy_per_area(h), whole.energy_per_area(h), rtol=1e-13, atol=0)
        assert np.allclose(lazy.dpressure_dgap(h), whole.dpressure_dgap(h), rtol=1e-13, atol=0)


def test_derjaguin_force_from_the_plate_energy():
    for pb in (law(0.06, 0.5), PoissonBoltzmann(potential=(0.1, -0.03), regulation=(0.0, 1.0), debye_length=1e-8)):
        lam = pb.debye_length
        for h in (0.05 * lam, 1.0 * lam, 3.0 * lam):
            # independent: 200-point Gauss-Legendre in ln h over direct solves (not the table), to 60 lambda
            x, wts = np.polynomial.legendre.leggauss(200)
            a, b = math.log(h / lam), math.log(60.0)
            u = 0.5 * (a + b) + 0.5 * (b - a) * x
            ref = pb.pressure_scale * lam * 0.5 * (b - a) * np.sum(wts * pb._solve(np.exp(u))[0] * np.exp(u))
            assert float(pb.energy_per_area(h)) == pytest.approx(ref, rel=1e-8)
            assert float(pb.derjaguin_force(h, 5e-6)) == pytest.approx(2 * math.pi * 5e-6 * ref, rel=1e-8)
            # and the derivative against a central difference of direct solves
            dd = 1e-4 * h
            fd = pb.pressure_scale * (pb._solve(np.array([(h + dd) / lam]))[0][0]
                                      - pb._solve(np.array([(h - dd) / lam]))[0][0]) / (2 * dd)
            assert float(pb.dpressure_dgap(h)) == pytest.approx(fd, rel=1e-6)


def test_registered_round_trip_and_scene_use():
    assert SURFACE_FORCES["poisson_boltzmann"] is PoissonBoltzmann
    for pb in (law(0.05, 0.3), PoissonBoltzmann(surface_charge=(0.01, 0.002), regulation=(1, 0.5), concentration=1e-3,
                                               valence=2)):
        back = surface_force_from_dict(pb.to_dict())
        assert back == pb
        assert np.array_equal(back.pressure([1e-9, 1e-8]), pb.pressure([1e-9, 1e-8]))
    scene = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Approach(20e-9, 10e-9, 1e-6),
                     surface_forces=[law(0.05, 0.5)])
    assert scene.surface_forces[0].name == "poisson_boltzmann"


def test_scene_file_round_trip(tmp_path):
    from afm_ehd.io.scene_toml import read_scene, write_scene
    forces = [PoissonBoltzmann(potential=(0.05, 0.02), regulation=(0.5, 1.0), concentration=1e-3),
              ae.RetardedVanDerWaals(1e-20, wavelength=90e-9)]
    scene = ae.Scene(ae.Sphere(5e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Approach(60e-9, 10e-9, 1e-6),
                     surface_forces=forces)
    write_scene(scene, tmp_path / "pb.toml")
    assert read_scene(tmp_path / "pb.toml").surface_forces == tuple(forces)


@pytest.mark.parametrize("kwargs, match", [
    (dict(potential=0.05, regulation=1.5, debye_length=1e-8), "regulation must lie in"),
    (dict(potential=0.05, regulation=(0.1, -0.2), debye_length=1e-8), r"regulation\[1\] \(wall\)"),
    (dict(potential=0.05, surface_charge=0.01, debye_length=1e-8), "exactly one of potential"),
    (dict(debye_length=1e-8), "exactly one of potential"),
    (dict(potential=0.05), "exactly one of concentration"),
    (dict(potential=0.05, debye_length=-1e-9), "debye_length must be > 0"),
    (dict(potential=0.05, debye_length=1e-8, valence=0), "valence must be an integer 1 to 4"),
    (dict(potential=0.05, debye_length=1e-8, valence=1.5), "valence must be an integer 1 to 4"),
    (dict(potential=2.0, debye_length=1e-8), "beyond 40"),
    (dict(potential=(0.05, 0.01, 0.0), debye_length=1e-8), "one value or a"),
    (dict(potential=float("nan"), debye_length=1e-8), "potential must be finite"),
])
def test_bad_input_is_refused_naming_the_parameter(kwargs, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises((ValueError, TypeError), match=match):
            PoissonBoltzmann(**kwargs)


def test_bad_gaps_are_refused():
    pb = law(0.05)
    for h in (0.0, -1e-9, float("inf")):
        with pytest.raises(ValueError, match="gap h must be finite and > 0"):
            pb.pressure(h)
    with pytest.raises(ValueError, match="radius must be > 0"):
        pb.derjaguin_force(1e-9, 0.0)
