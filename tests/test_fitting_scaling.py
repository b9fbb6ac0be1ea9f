"""Fitting layer, scaled parameters: a fit leaves the user's Parameters as they were (the evaluations write
into a copy), the result does not follow later changes to them, the scaled result kept for emcee and
conf_interval stays in scaled units, and the arithmetic SI conversion used when nothing is tied gives the
same floats as lmfit's Parameters."""
import copy
import warnings

import numpy as np
import pytest

from afm_ehd.analysis.fitting import (ForceLawModel, IdentifiabilityWarning, UnconstrainedParameterWarning, fit,
                                      guess_parameters)
from afm_ehd.analysis.fitting.scaling import Scaling
from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force

DLVO = ("van_der_waals", "double_layer")
FREE = ("A", "psi", "debye_length", "offset")


def law(seed=0, two=None):
    D = np.linspace(2e-9, 60e-9, 60)
    F = dlvo_force(D, 2.5e-6, 1e-20, 0.04 if two is None else 0.05, 10e-9, 1e-9, probe_potential=two)
    se = 0.02 * np.abs(F) + 2e-12
    return StaticForceLaw(D, F + se * np.random.default_rng(seed).standard_normal(D.size), se, "binned", 2.5e-6)


def state(params):
    """Everything a fit could change in a Parameters object."""
    return {n: (p.value, p.init_value, p.min, p.max, p.vary, p.expr, p.stderr, p.correl, p.brute_step)
            for n, p in params.items()}


def _fit(data, params, model):
    with warnings.catch_warnings():
        # these tests check what a fit does to Parameters; that A is weakly constrained on some seeds is not theirs
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        warnings.simplefilter("ignore", UnconstrainedParameterWarning)
        return fit(data, params, model=model)


def test_fit_leaves_the_users_parameters_as_they_were():
    model = ForceLawModel(DLVO)
    data = law()
    params = guess_parameters(data, model=model, vary=FREE)
    before = state(params)
    res = _fit(data, params, model)
    assert state(params) == before
    assert res.params is not params and all(res.params[n] is not params[n] for n in params)
    assert res.values["A"] != params["A"].value  # the fit moved, the user's copy did not
    # changing the user's Parameters afterwards reaches neither the result nor a later conversion
    kept = state(res.params)
    params["A"].set(value=7e-20, min=1e-21, max=1e-19)
    params["psi"].vary = False
    assert state(res.params) == kept
    again = res._scaling.si_result(copy.copy(res._internal))
    assert state(again.params) == kept


def test_tied_parameters_are_evaluated_without_touching_the_users_copy():
    model = ForceLawModel(DLVO, two_potentials=True)
    data = law(seed=2, two=0.03)
    params = guess_parameters(data, model=model, vary=("A", "psi_wall", "debye_length", "offset"))
    params["psi_probe"].expr = "0.6 * psi_wall"
    before = state(params)
    res = _fit(data, params, model)
    assert state(params) == before
    assert res.values["psi_probe"] == 0.6 * res.values["psi_wall"]
    assert abs(res.values["psi_wall"] - 0.05) < 3 * res.stderr["psi_wall"]


def test_scaled_result_stays_in_scaled_units():
    model = ForceLawModel(DLVO)
    res = _fit(law(seed=1), guess_parameters(law(seed=1), model=model, vary=FREE), model)
    internal, s = res._internal, res._scaling
    for n in FREE:
        assert internal.params[n].value * s.scale_of(n) == pytest.approx(res.values[n], rel=1e-15)
        assert abs(internal.params[n].value) < 10.0  # order one, not SI
    sv = np.array([s.scale_of(n) for n in internal.var_names])
    np.testing.assert_array_equal(internal.covar * np.outer(sv, sv), res.result.covar)


@pytest.mark.parametrize("seed", range(3))
def test_arithmetic_conversion_is_lmfits_to_the_last_bit(seed):
    """Without tied parameters to_si skips the Parameters objects; the values, clipped to the SI bounds
    where a step or its rounding leaves them, must be lmfit's own floats."""
    model = ForceLawModel(DLVO)
    params = guess_parameters(law(seed), model=model, vary=FREE)
    fast, slow = Scaling(params), Scaling(params)
    slow._tied = True  # lmfit's path: set each value on a Parameter, read valuesdict()
    rng = np.random.default_rng(seed)
    names = list(fast.scales)
    for _ in range(200):
        internal = {n: float(fast.internal[n].value * np.exp(rng.normal(0.0, 1.5)) * rng.choice([-1, 1]))
                    for n in names}
        for n in names:  # values just at and beyond the bounds, as rounding of v * s produces
            if rng.random() < 0.2 and np.isfinite(fast.internal[n].max):
                internal[n] = fast.internal[n].max * (1 + rng.choice([0.0, 1e-16, 1e-3]))
        a, b = fast.to_si(internal), slow.to_si(internal)
        assert list(a) == list(b) and all(type(a[n]) is float and a[n] == b[n] for n in a)
