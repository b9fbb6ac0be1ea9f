"""Fitting short-range law parameters from a static force law (generic fit_force_law)."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.forcecurves import (StaticForceLaw, UnconstrainedParameterWarning, fit_force_law, fitted_laws,
                                          force_law_force)

R = 5e-6


def synthetic(laws, D, noise, seed, offset=0.0):
    rng = np.random.default_rng(seed)
    F = force_law_force(laws, D, R, offset) + noise * rng.standard_normal(D.size)
    return StaticForceLaw(D, F, np.full(D.size, noise), "approach", R, curve=f"synthetic-{seed}")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_hydration_parameters_recovered_from_noisy_law(seed):
    true = ae.Hydration(2e7, 0.3e-9)
    D = np.linspace(0.3e-9, 3e-9, 200)
    noise = 50e-12  # 50 pN on a force of up to ~70 nN
    law = synthetic([true], D, noise, seed)
    fit = fit_force_law(ae.Hydration(5e6, 0.6e-9), law, vary=("contact_pressure", "decay_length"))
    for name, value in (("hydration_contact_pressure", 2e7), ("hydration_decay_length", 0.3e-9)):
        se = fit.stderr[name]
        assert se is not None and 0 < se < 0.05 * value
        assert abs(fit.values[name] - value) < 4 * se, (name, fit.values[name], se)
    (hydration,) = fitted_laws(fit)
    assert hydration.decay_length == fit.values["hydration_decay_length"]
    assert 0.7 < fit.redchi < 1.4
    np.testing.assert_allclose(fit.predict(D), force_law_force([hydration], D, R), rtol=1e-14)


def test_standard_errors_match_the_scatter_over_noise_draws():
    """The reported SE is the spread of fitted values over independent noise draws (within sampling error)."""
    true = ae.Hydration(2e7, 0.3e-9)
    D = np.linspace(0.3e-9, 2e-9, 60)
    fits = [fit_force_law(true, synthetic([true], D, 200e-12, s), vary="decay_length") for s in range(40)]
    lam = np.array([f.values["hydration_decay_length"] for f in fits])
    se = np.median([f.stderr["hydration_decay_length"] for f in fits])
    assert abs(lam.mean() - 0.3e-9) < 4 * se / math.sqrt(lam.size)
    assert 0.7 < lam.std(ddof=1) / se < 1.3


def test_combined_laws_and_offset():
    """Solvation amplitude and decay on top of a known van der Waals law, with a shifted zero."""
    vdw = ae.VanDerWaals(1e-20)
    true = ae.Solvation(3e7, 0.45e-9, 0.5e-9)
    D = np.linspace(0.4e-9, 3e-9, 300)
    law = synthetic([vdw, true], D, 20e-12, 7, offset=0.1e-9)
    fit = fit_force_law((vdw, ae.Solvation(1e7, 0.45e-9, 0.7e-9)), law,
                        vary=("solvation.contact_pressure", "solvation.decay_length", "offset"), offset=0.05e-9)
    for name, value in (("solvation_contact_pressure", 3e7), ("solvation_decay_length", 0.5e-9), ("offset", 0.1e-9)):
        assert abs(fit.values[name] - value) < 4 * fit.stderr[name], name
    fitted_vdw, solvation = fitted_laws(fit)
    assert fitted_vdw == vdw and "A" not in fit.stderr  # held fixed
    assert solvation.molecular_diameter == 0.45e-9


def test_brush_thickness_and_spacing():
    true = ae.PolymerBrush(3e-9, 8e-9)
    D = np.linspace(2e-9, 20e-9, 200)
    law = synthetic([true], D, 30e-12, 11)
    fit = fit_force_law(ae.PolymerBrush(4e-9, 6e-9), law, vary=("grafting_spacing", "thickness"))
    for name, value in (("polymer_brush_grafting_spacing", 3e-9), ("polymer_brush_thickness", 8e-9)):
        assert abs(fit.values[name] - value) < 4 * fit.stderr[name], name


def test_unconstrained_parameter_warns():
    true = ae.Hydration(2e7, 0.3e-9)
    D = np.linspace(5e-9, 8e-9, 50)  # 17+ decay lengths out: nothing to see
    law = synthetic([true], D, 50e-12, 1)
    with pytest.warns(UnconstrainedParameterWarning, match=r"hydration_(contact_pressure|decay_length)"):
        fit_force_law(true, law, vary=("contact_pressure", "decay_length"))


@pytest.mark.parametrize("kw, err, says", [
    (dict(vary=("potential_energy",)), ValueError, "allowed: \\['contact_pressure', 'decay_length', "
                                                   "'hydration.contact_pressure'"),
    (dict(vary=()), ValueError, "vary is empty"),
    (dict(vary="decay_length", offset=-1e-9), ValueError, "D \\+ offset <= 0"),
    (dict(vary="decay_length", separation_range=(1e-9, 1.01e-9)), ValueError, "need >= 3"),
])
def test_bad_input(kw, err, says):
    D = np.linspace(0.3e-9, 3e-9, 50)
    law = synthetic([ae.Hydration(2e7, 0.3e-9)], D, 50e-12, 1)
    with pytest.raises(err, match=says):
        fit_force_law(ae.Hydration(2e7, 0.3e-9), law, **kw)
    with pytest.raises(TypeError, match="StaticForceLaw"):
        fit_force_law(ae.Hydration(2e7, 0.3e-9), D, vary="decay_length")
    with pytest.raises(TypeError, match="template"):
        fit_force_law("hydration", law, vary="decay_length")
