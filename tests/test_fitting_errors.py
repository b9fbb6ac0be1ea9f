"""The fitting layer's error model (correlated and systematic errors), scaled against absolute errors, and the
checks of a converged result (bounds, the sign of A, the Debye length against the stated salt)."""
import dataclasses
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import (DLVOModel, ForceLawModel, ImplausibleResultWarning, UnconstrainedParameterWarning,
                                      fit, fit_name, guess_parameters, make_parameters)
from afm_ehd.analysis.fitting.error_model import CorrelatedErrors, sandwich_covariance
from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force, fit_dlvo, force_law_force

R = 2.5e-6


def dlvo_law(seed=0, n=60, correlation_length=1.0, systematic=None, noise=None):
    D = np.linspace(2e-9, 60e-9, n)
    F = dlvo_force(D, R, 1e-20, 0.04, 10e-9, 1e-9)
    se = 0.02 * np.abs(F) + 2e-12
    e = se * np.random.default_rng(seed).standard_normal(n) if noise is None else noise
    return StaticForceLaw(D, F + e, se, "binned", R, correlation_length, systematic=systematic)


def test_declared_correlation_length_multiplies_the_covariance():
    """With one correlation length for all points, the sandwich is lmfit's covariance times that length."""
    law = dlvo_law(seed=3)
    model = ForceLawModel(("van_der_waals", "double_layer"))
    params = guess_parameters(law, model=model, vary=("A", "psi", "debye_length", "offset"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = fit(law, params, model=model, errors="independent")
        tau = 6.0
        inflated = fit(dataclasses.replace(law, correlation_length=tau), params, model=model)
    assert plain.error_model["errors"] == "independent" and inflated.error_model["errors"] == "model"
    assert inflated.error_model["correlation_length"][""] == tau   # the white residual's own length is smaller
    assert inflated.values == plain.values                        # the same minimum, only the errors change
    for n in ("A", "psi", "debye_length", "offset"):
        assert inflated.stderr[n] == pytest.approx(math.sqrt(tau) * plain.stderr[n], rel=2e-3), n
    for k, c in plain.correlations.items():
        assert inflated.correlations[k] == pytest.approx(c, abs=2e-3)


def test_systematic_columns_propagate_as_a_linear_model_says():
    """A straight line y = a + b x with a shared offset error g on every point: var(a) gains g^2 exactly."""
    D = np.linspace(2e-9, 60e-9, 40)
    se = np.full(D.size, 1e-11)
    g = 3e-11
    # a van der Waals force is linear in A; with the offset fixed, A's variance from a shared shift of all points
    # is (J^+ g)^2 with J the column F/A: a closed form
    law = StaticForceLaw(D, force_law_force([ae.VanDerWaals(1e-20)], D, R), se, "binned", R,
                         systematic=np.full((D.size, 1), g))
    model = ForceLawModel(("van_der_waals",))
    params = make_parameters(A=1e-20, offset=dict(value=0.0, vary=False))
    res = fit(law, params, model=model, scale_covar=False, identifiability=False)
    j = force_law_force([ae.VanDerWaals(1e-20)], D, R) / 1e-20 / se  # the column F/A (F is linear in A)
    var_random = 1.0 / float(j @ j)
    var_sys = (float(j @ (g / se)) * var_random) ** 2
    assert res.error_model["systematic_sources"] == 1
    assert res.stderr["A"] == pytest.approx(math.sqrt(var_random + var_sys), rel=1e-6)
    alone = fit(dataclasses.replace(law, systematic=None), params, model=model, scale_covar=False,
                identifiability=False)
    assert alone.stderr["A"] == pytest.approx(math.sqrt(var_random), rel=1e-6)


def test_scaled_and_absolute_errors():
    """scale_covar=True scales the covariance by the reduced chi-square; False takes the data's errors as they are."""
    D = np.linspace(2e-9, 60e-9, 50)
    se = np.full(D.size, 1e-11)
    rng = np.random.default_rng(5)
    F = force_law_force([ae.VanDerWaals(1e-20)], D, R) + 3.0 * se * rng.standard_normal(D.size)  # errors 3x stated
    law = StaticForceLaw(D, F, se, "binned", R)
    model = ForceLawModel(("van_der_waals",))
    params = make_parameters(A=1e-20, offset=dict(value=0.0, vary=False))
    absolute = fit(law, params, model=model, scale_covar=False, identifiability=False)
    scaled = fit(law, params, model=model, identifiability=False)
    j = force_law_force([ae.VanDerWaals(1e-20)], D, R) / 1e-20 / se  # the column F/A (F is linear in A)
    assert absolute.stderr["A"] == pytest.approx(1.0 / math.sqrt(float(j @ j)), rel=1e-6)
    assert scaled.stderr["A"] == pytest.approx(absolute.stderr["A"] * math.sqrt(scaled.redchi), rel=1e-6)
    assert 5.0 < scaled.redchi < 15.0
    assert scaled.error_model["scale_covar"] is True and absolute.error_model["scale_covar"] is False


def test_coloured_noise_coverage_needs_the_error_model():
    """AR(1) noise correlated over ~9 samples: pulls within 2 SE about 95 % with the error model, far fewer without."""
    n, rho = 200, 0.8
    tau = (1 + rho) / (1 - rho)
    inside = {"model": 0, "independent": 0}
    trials = 30
    for seed in range(trials):
        rng = np.random.default_rng(100 + seed)
        w = rng.standard_normal(n)
        e = np.empty(n)
        e[0] = w[0]
        for i in range(1, n):
            e[i] = rho * e[i - 1] + math.sqrt(1 - rho * rho) * w[i]
        D = np.linspace(2e-9, 60e-9, n)
        F0 = dlvo_force(D, R, 1e-20, 0.04, 10e-9, 1e-9)
        se = np.full(n, 5e-12)
        law = StaticForceLaw(D, F0 + se * e, se, "approach", R, tau)
        for how in inside:
            r = fit_dlvo(law, hamaker=1e-20, potential=0.04, debye_length=10e-9, offset=1e-9, fix=("offset",),
                         errors=how, warn=False)
            inside[how] += abs(r.values["debye_length"] - 10e-9) < 2 * r.stderr["debye_length"]
    assert inside["model"] / trials >= 0.85
    assert inside["independent"] / trials <= 0.75


def test_sandwich_reduces_to_the_inverse_normal_matrix():
    J = np.random.default_rng(0).standard_normal((30, 3))
    np.testing.assert_allclose(sandwich_covariance(J, np.ones(30), None, 1.0), np.linalg.inv(J.T @ J), rtol=1e-12)
    assert sandwich_covariance(np.ones((5, 2)), np.ones(5), None, 1.0) is None   # singular
    with pytest.raises(ValueError, match="correlation_length must be"):
        CorrelatedErrors(0.5)
    with pytest.raises(ValueError, match="errors must be one of"):
        fit(dlvo_law(), make_parameters(A=1e-20, offset=0.0), model=ForceLawModel(("van_der_waals",)), errors="x")


def test_negative_hamaker_from_a_missed_short_range_repulsion_is_flagged():
    """A hydration repulsion the DLVO law lacks turns into A < 0 with a small error: the fit says so."""
    D = np.linspace(0.5e-9, 40e-9, 150)
    laws = [ae.VanDerWaals(1e-20), ae.DoubleLayer(0.03, debye_length=10e-9), ae.Hydration(3e6, 1e-9)]
    F = force_law_force(laws, D, R)
    se = 0.01 * np.abs(F) + 1e-12
    law = StaticForceLaw(D, F + se * np.random.default_rng(2).standard_normal(D.size), se, "binned", R)
    with pytest.warns(ImplausibleResultWarning, match="A = .* < 0, but like surfaces") as rec:
        res = fit_dlvo(law, potential=0.03)
    assert res.values["A"] < -2 * res.stderr["A"]
    assert any(w.startswith("A: A = ") for w in res.warnings)
    assert [w.message.parameter for w in rec if issubclass(w.category, ImplausibleResultWarning)] == ["A"]
    # the same law without the repulsion gives a positive A and no such warning
    clean = StaticForceLaw(D, force_law_force(laws[:2], D, R) + se * np.random.default_rng(2).standard_normal(D.size),
                           se, "binned", R)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImplausibleResultWarning)
        ok = fit_dlvo(clean, potential=0.03)
    assert abs(ok.values["A"] - 1e-20) < 3 * ok.stderr["A"]


def test_debye_length_against_the_stated_salt():
    law = dlvo_law(seed=1)             # Debye length 10 nm: 0.93 mM of 1:1 salt
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImplausibleResultWarning)
        fit_dlvo(law, salt=0.9e-3, warn=True)          # consistent: no warning
    with pytest.warns(ImplausibleResultWarning, match="contradicts the stated salt 0.01 mol/L"):
        res = fit_dlvo(law, salt=1e-2)
    assert any("debye_length" in w for w in res.warnings)
    with pytest.raises(ValueError, match="salt must be a concentration > 0 mol/L, got -1"):
        DLVOModel(salt=-1.0)


# the Debye length held at 6 nm also leaves A unconstrained; only the bound's warning is checked here
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.UnconstrainedParameterWarning")
def test_parameter_on_its_bound_is_flagged():
    law = dlvo_law(seed=4)
    model = ForceLawModel(("van_der_waals", "double_layer"))
    params = guess_parameters(law, model=model, vary=("A", "psi", "debye_length", "offset"))
    params["debye_length"].set(max=6e-9, value=5e-9)       # the truth, 10 nm, is outside
    with pytest.warns(ImplausibleResultWarning, match="debye_length: ended on its upper bound 6e-09"):
        res = fit(law, params, model=model, identifiability=False)
    assert res.values["debye_length"] == pytest.approx(6e-9, rel=1e-6)
    assert any(w.startswith("debye_length: ended on its upper bound") for w in res.warnings)


def test_unconstrained_warnings_name_the_fit_parameter():
    law = dlvo_law(seed=0)
    with pytest.warns(UnconstrainedParameterWarning, match="^A: standard error") as rec:
        res = fit_dlvo(law, separation_range=(25e-9, 60e-9), fix=("offset",), offset=1e-9)
    assert "A" in {w.message.parameter for w in rec if issubclass(w.category, UnconstrainedParameterWarning)}
    assert res.to_dict()["warnings"] == list(res.warnings)


def test_one_vocabulary():
    assert fit_name("hamaker") == "A" and fit_name("A") == "A"
    assert fit_name("potential") == "psi" and fit_name("youngs_modulus") == "E"
    assert fit_name("hydration.decay_length") == "hydration_decay_length"
    with pytest.raises(ValueError, match="unknown parameter 'radius'"):
        fit_name("radius")


def test_no_degrees_of_freedom_is_refused():
    """Two points, two free parameters: the model passes through both, so errors scaled by chi2/0 mean nothing."""
    from afm_ehd.analysis.fitting import DragData
    from afm_ehd.analysis.forcecurves import slip_drag

    D, v = np.array([20e-9, 60e-9]), np.array([-5e-6, -5e-6])
    F = slip_drag(D, v, 1e-3, R, 5e-9)
    data = DragData(D, v, F, 0.01 * np.abs(F), R)
    params = make_parameters(viscosity=1.2e-3, slip_length=dict(value=2e-9, min=0.0), offset=dict(value=0.0,
                                                                                                  vary=False))
    with pytest.raises(ValueError, match=r"2 data point\(s\) for 2 free parameter\(s\) \(viscosity, slip_length\): "
                                         "no degrees of freedom left to estimate the errors; need at least 3 points, "
                                         "fewer free parameters, or scale_covar=False"):
        fit(data, params, model="slip")
    # with absolute errors, as many points as parameters is an exact solve with meaningful errors
    exact = fit(data, params, model="slip", scale_covar=False, identifiability=False)
    assert exact.values["slip_length"] == pytest.approx(5e-9, rel=1e-4) and exact.stderr["slip_length"] > 0
    one = DragData(D[:1], v[:1], F[:1], 0.01 * np.abs(F[:1]), R)
    with pytest.raises(ValueError, match=r"1 data point\(s\) for 2 free"):
        fit(one, params, model="slip", scale_covar=False)
