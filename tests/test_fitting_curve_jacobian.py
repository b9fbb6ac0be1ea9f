"""The force-curve model's Jacobian (forward sensitivities of the runs) against central differences of
:meth:`ForceCurveModel.residual`, and a fit that uses it.

The model's runs share the cache's grid and operator, so a difference of two residuals differentiates the
same discrete model as the sensitivities; a tight tolerance makes both approach the same derivative.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from afm_ehd.analysis.fitting import CurveData, ForceCurveModel

R, MU = 10e-6, 1e-3
DLVO = ("van_der_waals", "double_layer")
TRUTH = {"viscosity": MU, "E": 1e6, "nu": 0.45, "L": 2e-6, "A": 1e-20, "psi": 0.04, "debye_length": 10e-9,
         "spring_constant": 5.0, "offset": 1e-9}
#: relative steps of the residual differences (offset: of 1 nm); smaller ones drown in the runs' step-sequence noise
STEPS = {"E": 1e-2, "nu": 1e-2, "L": 1e-2, "viscosity": 1e-2, "A": 1e-2, "psi": 1e-2, "debye_length": 1e-2,
         "offset": 1e-2, "spring_constant": 1e-2}


def _data(cantilever, samples=8, top=80e-9, bottom=20e-9, speed=5e-6):
    ta = np.linspace(0.0, (top - bottom) / speed, samples)
    tr = ta[-1] + (ta[1] - ta[0]) * np.arange(1, samples + 1)
    t = np.concatenate([ta, tr])
    z = np.concatenate([top - speed * ta, bottom + speed * (tr - ta[-1])])
    signal = np.zeros_like(t)
    return CurveData(t, z, signal, 1e-11 if cantilever else 1e-10, spring_constant=5.0 if cantilever else None)


def _check(wall, cantilever, names, tolerance=1e-4):
    model = ForceCurveModel(R, wall, DLVO, cantilever=cantilever, tolerance=tolerance)
    data = _data(cantilever)
    v = {k: TRUTH[k] for k in model.parameter_names()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        J = model.jacobian(v, data, names)
        r0 = model.residual(v, data)
        errors = {}
        for j, n in enumerate(names):
            h = STEPS[n] * (1e-9 if n == "offset" else v[n])
            fd = (model.residual({**v, n: v[n] + h}, data) - model.residual({**v, n: v[n] - h}, data)) / (2 * h)
            errors[n] = float(np.abs(J[:, j] - fd).max() / np.abs(fd).max())
    assert J.shape == (r0.size, len(names))
    return errors, model


@pytest.mark.slow
def test_layer_on_a_cantilever_every_parameter():
    errors, _ = _check("layer", True, ("E", "nu", "L", "viscosity", "A", "psi", "debye_length", "offset",
                                       "spring_constant"))
    for n, e in errors.items():  # (L: 1.2e-3 measured, the differences' own error at tolerance 1e-4)
        assert e < 3e-3, (n, errors)


@pytest.mark.slow
def test_half_space_without_cantilever():
    errors, model = _check("half_space", False, ("E", "nu", "A", "psi", "offset"))
    for n, e in errors.items():
        assert e < 1e-3, (n, errors)


def test_prediction_after_the_first_jacobian_carries_the_next_one():
    """After jacobian() the model integrates the sensitivities with each run: the minimiser's Jacobian at
    the point it has just evaluated costs no further run, and the prediction is the plain run's."""
    model = ForceCurveModel(R, "half_space", DLVO, cantilever=False, preset="fast")
    data = _data(False)
    v = {k: TRUTH[k] for k in model.parameter_names()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = model.predict(v, data)
        model.jacobian(v, data, ("E", "offset"))
        w = {**v, "E": 1.1e6}
        y = model.predict(w, data)
        runs = model.evaluations
        J = model.jacobian(w, data, ("E", "offset"))
        assert model.evaluations == runs
        np.testing.assert_array_equal(model.predict(v, data), plain)
        J2 = model.jacobian(w, data, ("E", "offset"))  # (the last run was at v: this one runs again)
    assert model.evaluations == runs + 2
    np.testing.assert_allclose(J2, J, rtol=0, atol=0)
    assert np.all(np.isfinite(y))
