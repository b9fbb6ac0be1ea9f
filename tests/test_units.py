"""Unit slips warn (issue 17, item 6): a value far outside what experiments use in SI units names
itself, the plausible range and its SI value in the likely intended unit. Before issue 17 a double-layer
potential of 100 (mV typed as V) and E = 17.5 (MPa typed as Pa) ran without a word."""
import warnings

import pytest

import afm_ehd as ae
import numpy as np

from afm_ehd.measurements import CurveMetadata, ForceCurve, StaticForceLaw
from afm_ehd.physics.units import PLAUSIBLE, UnitWarning

DL = dict(concentration=1e-3)

# parameter -> (build with a value, slipped value, fragment of the hint, a plausible value)
CASES = {
    "radius": (lambda v: ae.Sphere(v), 5.0, "5 um = 5e-06 m", 5e-6),
    "viscosity": (lambda v: ae.Fluid(v), 1e5, "100000 mPa s (cP) = 100 Pa s", 1e-3),
    "density": (lambda v: ae.Fluid(1e-3, density=v), 1.0, "1 g/cm^3 = 1000 kg/m^3", 1000.0),
    "youngs_modulus": (lambda v: ae.ElasticHalfSpace(v, 0.3), 17.5, "17.5 MPa = 1.75e+07 Pa", 17.5e6),
    "thickness": (lambda v: ae.ElasticLayer(1e6, 0.3, v), 350.0, "350 nm = 3.5e-07 m", 350e-9),
    "gap": (lambda v: ae.Oscillation(v, 1e-9, 1.0), 50.0, "50 nm = 5e-08 m", 50e-9),
    "amplitude": (lambda v: ae.Oscillation(max(1e-3, 2 * v), v, 1.0), 10.0, "10 nm = 1e-08 m", 10e-9),
    "frequency": (lambda v: ae.Oscillation(50e-9, 1e-9, v), 1e12, "", 1e3),
    "speed": (lambda v: ae.Approach(100e-9, 10e-9, v), 5.0, "5 um/s = 5e-06 m/s", 5e-6),
    "hamaker": (lambda v: ae.VanDerWaals(v), 10.0, "10 zJ = 1e-20 J", 1e-20),
    "potential": (lambda v: ae.DoubleLayer(v, **DL), 100.0, "100 mV = 0.1 V", 0.1),
    "concentration": (lambda v: ae.DoubleLayer(0.05, concentration=v), 150.0, "150 mmol/L = 0.15 mol/L", 0.15),
    "debye_length": (lambda v: ae.DoubleLayer(0.05, debye_length=v), 10.0, "10 nm = 1e-08 m", 10e-9),
    "temperature": (lambda v: ae.DoubleLayer(0.05, temperature=v, **DL), 25.0, "25 degrees Celsius = 298.1 K", 298.15),
    "surface_charge": (lambda v: ae.DoubleLayerSmallGap(v), 5.0, "5 uC/cm^2 = 0.05 C/m^2", 0.05),
    "slip_length": (lambda v: ae.Slip(wall=v), 20.0, "20 nm = 2e-08 m", 20e-9),
    # the force-curve path: calibration of a curve (CurveMetadata) and afm-ehd forcelaw's options
    "spring_constant": (lambda v: CurveMetadata(spring_constant=v), 5e6, "5e+06 mN/m = 5000 N/m", 0.1),
    "sensitivity": (lambda v: CurveMetadata(sensitivity=v), 50.0, "50 nm/V = 5e-08 m/V", 50e-9),
    # measured data (issue 30, item 10): a force law's forces typed in nN, a curve's time stamps in ms
    "force": (lambda v: _law(force=v), 5.0, "5 nN = 5e-09 N", 5e-9),
    "time_step": (lambda v: _curve(time_step=v), 2.0, "2 ms = 0.002 s", 2e-3),
}


def _law(force):
    D = np.linspace(1e-9, 100e-9, 20)
    return StaticForceLaw(D, force * np.exp(-(D - D[0]) / 10e-9), np.full(20, 1e-12), "approach", 2.5e-6)


def _curve(time_step, n=50):
    z = np.concatenate([np.linspace(2e-6, 1e-6, n), np.linspace(1e-6, 2e-6, n)])
    return ForceCurve({"segment": np.repeat([0, 2], n), "base_height": z, "deflection": np.zeros(2 * n),
                       "time": np.arange(2 * n) * time_step})


def test_every_range_has_a_test():
    assert set(CASES) == set(PLAUSIBLE)


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_slipped_unit_warns_with_figure_range_and_likely_unit(name):
    build, slipped, hint, good = CASES[name]
    with pytest.warns(UnitWarning) as record:
        build(slipped)
    lo, hi, unit, _ = PLAUSIBLE[name]
    (w,) = [w for w in record if f"= {slipped:g} {unit} is" in str(w.message)]  # (an amplitude's gap warns too)
    msg = str(w.message)
    assert f"{hi:g} {unit}" in msg and "SI" in msg, msg
    assert hint in msg, msg
    assert w.filename == __file__  # points at the caller's line, not at afm_ehd
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitWarning)
        build(good)


def test_issue_examples_and_the_papers_values():
    with pytest.warns(UnitWarning, match="potential = 100 V.*100 mV = 0.1 V"):
        ae.DoubleLayer(100, concentration=1e-3)
    with pytest.warns(UnitWarning, match="youngs_modulus = 17.5 Pa.*17.5 MPa = 1.75e\\+07 Pa"):
        ae.ElasticLayer(17.5, 0.5, 350e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitWarning)
        for psi in (0.025, 0.1, 2.5, -2.5):  # the paper's 25, 100, 2500 mV
            ae.DoubleLayer(psi, concentration=1e-3)
        ae.DoubleLayer((0.05, -0.02), concentration=1e-3)
        ae.VanDerWaals(0.0)  # zero means "absent", never a slip
        from afm_ehd.defaults import high_frequency_scene, representative_scene
        representative_scene(), high_frequency_scene()


def test_reading_a_scene_back_does_not_warn_again(tmp_path):
    with pytest.warns(UnitWarning):
        sc = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(17.5, 0.3),
                      ae.Oscillation(50e-9, 1e-9, 1.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitWarning)
        assert ae.Scene.from_dict(sc.to_dict()) == sc


def test_hamaker_hint_reads_as_a_multiple_of_1e_20_joule():
    # the hint said "meant as 1 1e-20 J = 1e-20 J"
    import afm_ehd as ae
    from afm_ehd.physics.units import UnitWarning

    with pytest.warns(UnitWarning, match=r"meant as 1 zJ = 1e-21 J or 1 x 1e-20 J = 1e-20 J"):
        ae.VanDerWaals(1.0)
