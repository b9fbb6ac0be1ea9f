"""DLVO fits with the exact Poisson-Boltzmann double layer and charge regulation (issue 28, item 5)."""
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import (DLVOModel, ForceLawModel, UnconstrainedParameterWarning, fit, fit_name,
                                      guess_parameters, make_parameters)
from afm_ehd.measurements import StaticForceLaw

R, LAM = 5e-6, 5e-9


def synthetic(laws, lo=0.2, hi=6.0, points=300, rel=0.01, floor=1e-12, seed=0):
    D = np.linspace(lo * LAM, hi * LAM, points)
    F = sum(f.derjaguin_force(D, R) for f in laws)
    se = rel * np.abs(F) + floor
    F = F + se * np.random.default_rng(seed).standard_normal(points)
    return StaticForceLaw(D, F, se, "binned", R, curve="synthetic PB law")


def quiet_fit(data, params, model):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(data, params, model=model)
    return res, [w.message for w in caught]


def test_regulation_and_potential_are_recovered_with_honest_errors():
    truth = {"A": 1e-20, "psi": 0.05, "regulation": 0.4, "debye_length": LAM}
    data = synthetic([ae.VanDerWaals(truth["A"]),
                      ae.PoissonBoltzmann(potential=0.05, regulation=0.4, debye_length=LAM)])
    model = DLVOModel(double_layer="poisson_boltzmann")
    assert model.parameter_names() == ("A", "psi", "regulation", "debye_length", "offset")
    params = guess_parameters(data, model=model, vary=("A", "psi", "regulation", "debye_length"),
                              values={"offset": 0.0})
    assert params["debye_length"].value == pytest.approx(LAM, rel=0.3)  # from the far-field slope
    res, caught = quiet_fit(data, params, model)
    for n, v in truth.items():
        assert abs(res.values[n] - v) < 3 * res.stderr[n], (n, res.values[n], res.stderr[n])
    assert res.stderr["regulation"] < 0.1
    assert not [w for w in caught if isinstance(w, UnconstrainedParameterWarning)]


def test_fit_by_charge_density_and_constant_charge():
    pb = ae.PoissonBoltzmann(surface_charge=0.004, regulation=1.0, debye_length=LAM)
    data = synthetic([ae.VanDerWaals(1e-20), pb], lo=0.1)
    model = DLVOModel(double_layer="poisson_boltzmann", charge="charge")
    assert "sigma" in model.parameter_names() and "psi" not in model.parameter_names()
    params = guess_parameters(data, model=model, vary=("A", "sigma"),
                              values={"regulation": 1.0, "debye_length": LAM, "offset": 0.0})
    res, _ = quiet_fit(data, params, model)
    assert abs(res.values["sigma"] - 0.004) < 3 * res.stderr["sigma"]
    assert abs(res.values["A"] - 1e-20) < 3 * res.stderr["A"]


def test_regulation_unseen_far_from_contact_is_flagged():
    data = synthetic([ae.VanDerWaals(1e-20), ae.PoissonBoltzmann(potential=0.05, regulation=0.4, debye_length=LAM)],
                     lo=3.0, hi=8.0)
    model = DLVOModel(double_layer="poisson_boltzmann")
    params = make_parameters(A=dict(value=1e-20, vary=False), psi=0.05, regulation=0.5,
                             debye_length=dict(value=LAM, vary=False), offset=dict(value=0.0, vary=False))
    res, caught = quiet_fit(data, params, model)
    flagged = [w for w in caught if isinstance(w, UnconstrainedParameterWarning) and "regulation" in str(w)]
    assert flagged and "2 Debye lengths" in str(flagged[0])
    assert any("regulation" in m for m in res.warnings)


def test_weak_overlap_fit_of_overlapping_double_layers_absorbs_them_into_A():
    """The issue's motivation: constant-charge data fitted with the weak-overlap law down to 0.1 Debye length
    return A biased low by many standard errors (here to a third; the issue reports A < 0 on SFA laws);
    the exact law with the right boundary condition returns the true A."""
    truth = ae.PoissonBoltzmann(potential=0.06, regulation=1.0, debye_length=LAM)
    data = synthetic([ae.VanDerWaals(1e-20), truth], lo=0.1, hi=6.0, rel=0.002)
    start = dict(A=1e-20, psi=0.06, debye_length=dict(value=LAM, vary=False), offset=dict(value=0.0, vary=False))
    lsa, _ = quiet_fit(data, make_parameters(**start), DLVOModel())
    exact, _ = quiet_fit(data, make_parameters(**start, regulation=dict(value=1.0, vary=False)),
                         DLVOModel(double_layer="poisson_boltzmann"))
    assert lsa.values["A"] < 0.5e-20 and lsa.values["A"] + 5 * lsa.stderr["A"] < 1e-20 and lsa.redchi > 100
    assert abs(exact.values["A"] - 1e-20) < 3 * exact.stderr["A"]
    assert exact.redchi < 0.2 * lsa.redchi


def test_force_law_model_with_retarded_vdw_and_two_regulations():
    laws = [ae.RetardedVanDerWaals(1e-20),
            ae.PoissonBoltzmann(potential=(0.05, 0.03), regulation=(0.2, 0.9), debye_length=LAM, valence=2)]
    model = ForceLawModel(("retarded_van_der_waals", "poisson_boltzmann"), two_potentials=True,
                          two_regulations=True, valence=2)
    values = {"A": 1e-20, "psi_probe": 0.05, "psi_wall": 0.03, "regulation_probe": 0.2, "regulation_wall": 0.9,
              "debye_length": LAM, "offset": 0.0}
    data = synthetic(laws)
    got = model.predict(values, data)
    np.testing.assert_allclose(got, sum(f.derjaguin_force(data.separation, R) for f in laws), rtol=1e-14)
    assert DLVOModel(van_der_waals="retarded").surface_forces == ("retarded_van_der_waals", "double_layer")


def test_names_and_bad_options():
    assert fit_name("poisson_boltzmann.regulation") == "regulation"
    assert fit_name("surface_charge") == "sigma"
    assert fit_name("retarded_van_der_waals.hamaker") == "A"
    with pytest.raises(ValueError, match="double_layer must be one of"):
        DLVOModel(double_layer="exact")
    with pytest.raises(ValueError, match="apply to double_layer='poisson_boltzmann' only"):
        DLVOModel(charge="charge")
    with pytest.raises(ValueError, match="read the same parameters"):
        ForceLawModel(("van_der_waals", "retarded_van_der_waals"))
    with pytest.raises(ValueError, match="read the same parameters"):
        ForceLawModel(("double_layer", "poisson_boltzmann"))
    with pytest.raises(ValueError, match="valence must be an integer 1 to 4"):
        DLVOModel(double_layer="poisson_boltzmann", valence=5)
    with pytest.raises(ValueError, match="outside its bounds"):
        make_parameters(regulation=1.2)
