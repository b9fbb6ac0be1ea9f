"""DLVO laws: values, derivatives, Derjaguin forces, Debye length and input checks."""
import math

import numpy as np
import pytest
from scipy import integrate

import afm_ehd as ae
from afm_ehd.physics.surface_forces import surface_force_from_dict

H = np.logspace(-9.5, -7, 40)


def laws():
    return [ae.VanDerWaals(1e-20), ae.VanDerWaals(-3e-21),
            ae.DoubleLayer(0.1, concentration=1e-3), ae.DoubleLayer((0.05, -0.08), debye_length=5e-9),
            ae.DoubleLayer(2.5, concentration=1e-3, temperature=310.0, relative_permittivity=80.0),
            ae.DoubleLayerSmallGap(0.01)]


def test_van_der_waals_value():
    assert ae.VanDerWaals(1e-20).pressure(1e-8) == pytest.approx(-1e-20 / (6 * math.pi * 1e-24), rel=1e-15)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f.name)
def test_derivative_matches_finite_differences(law):
    step = 1e-6 * H
    fd = (law.pressure(H + step) - law.pressure(H - step)) / (2 * step)
    assert np.allclose(law.dpressure_dgap(H), fd, rtol=1e-8, atol=0)


@pytest.mark.parametrize("law", laws()[:5], ids=lambda f: f.name)
def test_derjaguin_force_is_the_paraboloid_integral(law):
    R, D = 5e-6, 3e-9
    num, _ = integrate.quad(lambda r: 2 * math.pi * r * law.pressure(D + r * r / (2 * R)), 0, 50 * math.sqrt(2 * R * D),
                            epsabs=0, epsrel=1e-12, limit=400)
    tail, _ = integrate.quad(lambda r: 2 * math.pi * r * law.pressure(D + r * r / (2 * R)), 50 * math.sqrt(2 * R * D),
                             np.inf, epsabs=1e-13 * abs(num), epsrel=1e-10)
    assert law.derjaguin_force(D, R) == pytest.approx(num + tail, rel=1e-9)


def test_debye_length_one_millimolar():
    # textbook value for water at 25 C: 0.304 nm / sqrt(I [mol/L])
    assert ae.debye_length(1e-3) == pytest.approx(0.304e-9 / math.sqrt(1e-3), rel=3e-3)
    assert ae.DoubleLayer(0.1, concentration=1e-3).debye_length == pytest.approx(ae.debye_length(1e-3), rel=1e-15)


def test_concentration_and_debye_length_are_interchangeable():
    a = ae.DoubleLayer(0.07, concentration=2e-3)
    b = ae.DoubleLayer(0.07, debye_length=a.debye_length)
    assert b.concentration == pytest.approx(2e-3, rel=1e-13)
    assert b.pressure(4e-9) == pytest.approx(a.pressure(4e-9), rel=1e-12)


def test_double_layer_signs_and_saturation():
    assert ae.DoubleLayer(0.1, concentration=1e-3).pressure(5e-9) > 0
    assert ae.DoubleLayer((0.1, -0.1), concentration=1e-3).pressure(5e-9) < 0
    sat = ae.DoubleLayer(2.5, concentration=1e-3)
    kT = 1.380649e-23 * 298.15
    assert sat.contact_pressure == pytest.approx(64 * sat.number_density * kT, rel=1e-12)
    # saturated: raising the potential (to the largest plausible, 3 V) changes nothing
    assert ae.DoubleLayer(3.0, concentration=1e-3).contact_pressure == pytest.approx(sat.contact_pressure, rel=1e-12)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f.name)
def test_round_trip_through_dict(law):
    again = surface_force_from_dict(law.to_dict())
    assert again.pressure(3e-9) == pytest.approx(law.pressure(3e-9), rel=1e-14)


@pytest.mark.parametrize("h", [0.0, -1e-9, np.nan])
def test_gap_must_be_positive(h):
    with pytest.raises(ValueError, match="gap"):
        ae.VanDerWaals(1e-20).pressure(np.array([1e-9, h]))


@pytest.mark.parametrize("kwargs, word", [
    (dict(potential=0.1), "exactly one"),
    (dict(potential=0.1, concentration=1e-3, debye_length=1e-8), "exactly one"),
    (dict(potential=0.1, concentration=-1e-3), "concentration"),
    (dict(potential=0.1, concentration=0.0), "concentration"),
    (dict(potential=0.1, debye_length=np.inf), "debye_length"),
    (dict(potential=np.nan, concentration=1e-3), "potential"),
    (dict(potential=(0.1, 0.2, 0.3), concentration=1e-3), "potential"),
    (dict(potential=0.1, concentration=1e-3, temperature=0), "temperature"),
    (dict(potential=0.1, concentration=1e-3, relative_permittivity=-1), "relative_permittivity"),
])
def test_double_layer_rejects_bad_input(kwargs, word):
    with pytest.raises(ValueError, match=word):
        ae.DoubleLayer(**kwargs)


@pytest.mark.parametrize("value, exc", [("1e-20", TypeError), (None, TypeError), (True, TypeError),
                                        (np.nan, ValueError), (np.inf, ValueError)])
def test_van_der_waals_rejects_bad_input(value, exc):
    with pytest.raises(exc, match="hamaker"):
        ae.VanDerWaals(value)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f.name)
def test_unchecked_fast_paths_give_the_checked_values_bitwise(law):
    # the solvers call the unchecked paths in their inner loops; the public methods check and
    # then call them, so both must agree to the last bit
    from afm_ehd.physics.surface_forces import unchecked
    h = np.geomspace(1e-10, 1e-6, 37)
    assert np.array_equal(unchecked(law, "pressure")(h), law.pressure(h))
    assert np.array_equal(unchecked(law, "dpressure_dgap")(h), law.dpressure_dgap(h))
    if hasattr(law, "derjaguin_force_unchecked"):
        assert law.derjaguin_force_unchecked(np.float64(3e-9), 2e-6) == law.derjaguin_force(3e-9, 2e-6)
    with pytest.raises(ValueError, match="gap h"):  # the public path still checks
        law.pressure(np.array([1e-9, 0.0]))


def test_solver_sums_of_laws_keep_the_gap_check():
    from afm_ehd.solvers.static import surface_pressure, surface_pressure_derivative
    laws = [ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9)]
    h = np.geomspace(1e-9, 1e-7, 11)
    assert np.array_equal(surface_pressure(laws, h), laws[0].pressure(h) + laws[1].pressure(h))
    assert np.array_equal(surface_pressure_derivative(laws, h), laws[0].dpressure_dgap(h) + laws[1].dpressure_dgap(h))
    for bad in (np.array([1e-9, -1e-9]), np.array([1e-9, np.nan])):
        with pytest.raises(ValueError, match="gap h"):
            surface_pressure(laws, bad)
