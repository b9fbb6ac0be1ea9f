"""No elastic combination is named for a fit of E and nu that ends on a bound of nu.

The layer recovery study (docs/fitting_recovery_layers.md) had 8 of 100 fits of a 68 nm incompressible layer
(L / D_c = 1, nu = 0.5) slide from nu = 0.45 to the lower bound nu = 0 (E = 30 MPa, reduced chi-square 25),
and the IdentifiabilityWarning named M = 3.03e7 +/- 1.9e6 Pa as determined: the truth is infinite (0 %
coverage). At a bound the minimiser stopped on the bound, not at a minimum, so a combination's linearised error
describes a point the data push beyond it. The identifiability analysis now names none there and reports the
other parameters with the bounded one held at its bound (``Identifiability.on_bound``, ``.held``).

Closed forms on residuals built by hand (milliseconds); the G* reproduction is one fit of the study (~3 s).
"""
import importlib.util
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from afm_ehd.analysis.fitting import IdentifiabilityWarning, fit, guess_parameters
from afm_ehd.analysis.fitting.identifiability import analyse
from afm_ehd.analysis.fitting.parameters import COMBINATIONS

M0, REL, BOUNDS = 2e6, 0.01, {"E": (10.0, 1e12), "nu": (0.0, 0.5)}


def residual_of(combo, value, nu_pull, weight=2.0):
    """The data measure one combination to REL and pull nu weakly (SE 1 / weight = 0.5) towards ``nu_pull``."""
    fn = COMBINATIONS[combo][0]

    def residual(v):
        return np.array([(fn(v["E"], v["nu"]) / value - 1.0) / REL, weight * (v["nu"] - nu_pull)])
    return residual


def test_interior_fit_names_the_measured_combination():
    """The control: nu = 0.3 inside its bounds, undetermined (SE 0.5); M measured to 1 % is named."""
    E = M0 * (1.3 * 0.4) / 0.7  # M(E, 0.3) = M0
    ident = analyse(residual_of("M", M0, 0.3), {"E": E, "nu": 0.3}, ("E", "nu"), 1.0, bounds=BOUNDS)
    assert "nu" in ident.undetermined and ident.on_bound == {} and ident.held == {}
    assert ident.determined == "M"
    assert ident.combinations["M"][1] == pytest.approx(REL * M0, rel=1e-3)


def test_fit_on_the_lower_bound_of_nu_names_no_combination():
    """nu pulled to -0.2, held at its bound 0 (E = M0 there). Before: 'M determined' (1 % relative error)."""
    ident = analyse(residual_of("M", M0, -0.2), {"E": M0, "nu": 0.0}, ("E", "nu"), 1.0, bounds=BOUNDS)
    assert "nu" in ident.undetermined
    assert ident.determined is None
    assert ident.on_bound == {"nu": ("lower", 0.0)}
    E, se = ident.held["E"]  # with nu held at 0 the data measure M = E to 1 %
    assert E == M0 and se == pytest.approx(REL * M0, rel=1e-3)
    assert "nu ends on its lower bound 0" in ident.report()


def test_fit_on_the_upper_bound_of_nu_names_no_combination():
    """nu pulled to 0.7, held at 0.5 where M is infinite and G = E / 3; G measured to 1 %. Before: 'G determined'."""
    G0 = 4e5
    ident = analyse(residual_of("G", G0, 0.7), {"E": 3.0 * G0, "nu": 0.5}, ("E", "nu"), 1.0, bounds=BOUNDS)
    assert ident.determined is None and "M" not in ident.combinations
    assert ident.on_bound == {"nu": ("upper", 0.5)}
    E, se = ident.held["E"]
    assert E == 3.0 * G0 and se == pytest.approx(REL * 3.0 * G0, rel=1e-3)


def test_within_a_difference_step_counts_as_on_the_bound_and_a_step_off_does_not():
    res = residual_of("M", M0, -0.2)
    on = analyse(res, {"E": M0, "nu": 5e-5}, ("E", "nu"), 1.0, bounds=BOUNDS)  # lmfit's transform stops short
    off = analyse(res, {"E": M0, "nu": 2e-3}, ("E", "nu"), 1.0, bounds=BOUNDS)
    assert on.on_bound == {"nu": ("lower", 0.0)} and on.determined is None
    assert off.on_bound == {} and off.determined == "M"


def _study():
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("fitting_recovery_layers",
                                                  root / "benchmarks" / "fitting_recovery_layers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_gstar_fit_of_an_incompressible_layer_that_slides_to_nu_0_names_no_m():
    """The study's L / D_c = 1, nu = 0.5, seed 59 (67.5 nm, E = 1 MPa): from nu = 0.45 the fit slides to nu = 0
    (E = 3.03e7 Pa, reduced chi-square 24). The warning used to name M = 3.03e7 +/- 1.9e6 Pa, infinite in truth;
    now it names none, says nu sits on its bound 0, gives E with nu held there and quotes the reduced chi-square."""
    study = _study()
    L, data = study.noisy(1.0, 0.5, 59)
    model = study.model_for(1.0, 0.5, data)
    params = guess_parameters(data, model=model, vary=("E", "nu"),
                              values={"viscosity": study.MU, "L": L, "offset": 0.0, "E": 0.7 * study.E0})
    params["nu"].value = 0.45
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(data, params, model=model)
    ident = res.identifiability
    assert res.values["nu"] < 1e-6 and res.redchi > 10  # the failure the check is for
    assert ident.on_bound == {"nu": ("lower", 0.0)} and ident.determined is None
    msgs = [str(w.message) for w in caught if issubclass(w.category, IdentifiabilityWarning)]
    assert msgs and all("M =" not in m and "result.combination" not in m for m in msgs), msgs
    assert any("ends on its lower bound 0" in m and "reduced chi-square is 2" in m for m in msgs), msgs
    E, se = ident.held["E"]
    assert math.isfinite(se) and E == res.values["E"]
    saved = res.to_dict()["identifiability"]  # what a saved fit says about it
    assert saved["on_bound"] == {"nu": ["lower", 0.0]} and saved["held"] == {"E": [E, se]}
    assert saved["determined"] is None


def test_at_a_bound_an_adequate_fit_names_its_combination_and_a_poor_one_none():
    """A half-space that slid to nu = 0.5 still measures E* = E / (1 - nu^2): where the fit describes the data
    (reduced chi-square <= 2 from the residual at the solution) E* is named; the same point with a residual of
    reduced chi-square 24 (the layer fits that slid to the wrong bound) names none."""
    E_star = 8e5
    E = E_star * 0.75  # E*(E, 0.5) = E_star
    res = residual_of("E*", E_star, 0.7)
    point = {"E": E, "nu": 0.5}
    n = 40  # degrees of freedom for the reduced chi-square: the two residuals plus 38 of the given size
    for size, named in ((1.0, "E*"), (np.sqrt(24.0), None)):
        r0 = np.r_[res(point), np.full(n - 2, size)]
        ident = analyse(res, point, ("E", "nu"), 1.0, bounds=BOUNDS, residual0=r0)
        assert ident.on_bound == {"nu": ("upper", 0.5)}
        assert ident.determined == named, (size, ident.determined)
    assert ident.combinations["E*"][0] == pytest.approx(E_star, rel=1e-9)
