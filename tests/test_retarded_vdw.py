"""Retarded van der Waals (Gregory 1981) and the Lifshitz (Tabor-Winterton) Hamaker constant (issue 28)."""
import math

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.physics.constants import BOLTZMANN
from afm_ehd.physics.surface_forces import SURFACE_FORCES, surface_force_from_dict
from afm_ehd.physics.van_der_waals import GREGORY_B, GREGORY_WAVELENGTH, lifshitz_hamaker


def test_reduces_to_the_non_retarded_law_at_small_gaps():
    ret, plain = ae.RetardedVanDerWaals(2e-20), ae.VanDerWaals(2e-20)
    ell = GREGORY_WAVELENGTH / GREGORY_B
    for h in (1e-12, 1e-11):
        # first-order correction of p: (2 + 3x)/(2 (1+x)^2) = 1 - x/2 + O(x^2)
        assert float(ret.pressure(h)) / float(plain.pressure(h)) == pytest.approx(1 - 0.5 * h / ell, rel=1e-6)
        assert float(ret.derjaguin_force(h, 1e-6)) / float(plain.derjaguin_force(h, 1e-6)) == pytest.approx(
            1 / (1 + h / ell), rel=1e-14)


def test_pressure_derivative_and_force_are_consistent():
    law = ae.RetardedVanDerWaals(3e-20, wavelength=80e-9)
    mp.mp.dps = 30
    A, ell = mp.mpf(3e-20), mp.mpf(80e-9) / mp.mpf(GREGORY_B)

    def W(h):
        return -A / (12 * mp.pi * h * h * (1 + h / ell))
    for h in (1e-9, 2e-8, 3e-7):
        hm = mp.mpf(h)
        assert float(law.energy_per_area(h)) == pytest.approx(float(W(hm)), rel=1e-13)
        assert float(law.pressure(h)) == pytest.approx(float(-mp.diff(W, hm)), rel=1e-12)
        assert float(law.dpressure_dgap(h)) == pytest.approx(float(-mp.diff(W, hm, 2)), rel=1e-12)
        assert float(law.derjaguin_force(h, 4e-6)) == pytest.approx(2 * math.pi * 4e-6 * float(W(hm)), rel=1e-13)
        # Gregory's sphere-plate energy is the integral of this force
        E = -A * 4e-6 / (6 * hm) * (1 - (GREGORY_B * hm / mp.mpf(80e-9)) * mp.log(1 + mp.mpf(80e-9) / (GREGORY_B * hm)))
        integral = mp.quad(lambda x: 2 * mp.pi * 4e-6 * W(x), [hm, mp.inf])
        assert float(integral) == pytest.approx(float(E), rel=1e-12)


def test_lifshitz_hamaker_constant_of_water_across_vacuum():
    """Israelachvili (Intermolecular and Surface Forces, 3rd ed., table 13.2): water/vacuum/water 3.7e-20 J
    from eq. 13.16 with eps = 80, n = 1.333, nu_e = 3.0e15 Hz."""
    A = lifshitz_hamaker(80.0, 1.333, 80.0, 1.333, 1.0, 1.0, temperature=293.15)
    assert A == pytest.approx(3.7e-20, rel=0.02)
    # the zero-frequency part alone is bounded by 3/4 kT and vanishes for identical media
    assert lifshitz_hamaker(80.0, 1.0, 80.0, 1.0, 1.0, 1.0) < 0.75 * BOLTZMANN * 298.15
    assert lifshitz_hamaker(2.0, 1.4, 2.0, 1.4, 2.0, 1.4) == 0.0
    # symmetric in 1 <-> 2; negative (repulsive) when n3 lies between n1 and n2
    a = lifshitz_hamaker(3.8, 1.448, 80.0, 1.333, 2.2, 1.40)
    assert a == pytest.approx(lifshitz_hamaker(80.0, 1.333, 3.8, 1.448, 2.2, 1.40), rel=1e-14)
    assert lifshitz_hamaker(1.0, 1.0, 3.8, 1.448, 2.0, 1.40) < 0
    law = ae.RetardedVanDerWaals.from_lifshitz(80.0, 1.333, 80.0, 1.333, 1.0, 1.0, wavelength=90e-9)
    assert law.hamaker == lifshitz_hamaker(80.0, 1.333, 80.0, 1.333, 1.0, 1.0) and law.wavelength == 90e-9


def test_registered_and_round_trips():
    law = ae.RetardedVanDerWaals(1e-20, wavelength=120e-9, b=5.0)
    assert SURFACE_FORCES["retarded_van_der_waals"] is ae.RetardedVanDerWaals
    assert surface_force_from_dict(law.to_dict()) == law


@pytest.mark.parametrize("call, match", [
    (lambda: ae.RetardedVanDerWaals(float("nan")), "hamaker must be finite"),
    (lambda: ae.RetardedVanDerWaals(1e-20, wavelength=0.0), "wavelength must be > 0"),
    (lambda: ae.RetardedVanDerWaals(1e-20, b=-1.0), "b must be > 0"),
    (lambda: lifshitz_hamaker(80, 0.5, 80, 1.33, 1, 1), "n1 must be a refractive index between 1 and 5"),
    (lambda: lifshitz_hamaker(80, 1.33, -2, 1.33, 1, 1), "eps2 must be > 0"),
    (lambda: lifshitz_hamaker(80, 1.33, 80, 1.33, 1, 1, absorption_frequency=0), "absorption_frequency must be > 0"),
    (lambda: ae.RetardedVanDerWaals(1e-20).pressure(np.array([1e-9, 0.0])), "gap h must be finite and > 0"),
])
def test_bad_input(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()
