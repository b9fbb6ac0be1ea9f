"""Fits with the Poisson-Boltzmann law of an asymmetric electrolyte (issue 28): its parameters in the fit
vocabulary (``psi``/``sigma``, ``regulation``, ``debye_length``), recovery of a synthetic 2:1 law with noise,
the measured sign of ``psi``, and the fit layer's reuse of solved laws."""
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import DLVOModel, ForceLawModel, fit, fit_name, make_parameters
from afm_ehd.analysis.fitting.laws import SurfaceTerms
from afm_ehd.measurements import StaticForceLaw

R = 5e-6
IONS = ((2, 1e-3), (-1, 2e-3))            # 1 mM CaCl2
PBE = "poisson_boltzmann_electrolyte"


def truth_law(psi=-0.06, p=0.4):
    return ae.PoissonBoltzmannElectrolyte(ions=IONS, potential=psi, regulation=p)


def synthetic(laws, lam, lo=0.2, hi=6.0, points=300, rel=0.01, seed=0):
    D = np.linspace(lo * lam, hi * lam, points)
    F = sum(f.derjaguin_force(D, R) for f in laws)
    se = rel * np.abs(F) + 1e-12
    F = F + se * np.random.default_rng(seed).standard_normal(points)
    return StaticForceLaw(D, F, se, "binned", R, curve="synthetic 2:1 law")


def quiet_fit(data, params, model):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(data, params, model=model)
    return res, [str(w.message) for w in caught]


def within_2se(res, truth):
    for name, value in truth.items():
        assert abs(res.values[name] - value) < 2.0 * res.stderr[name], (name, res.values[name], value,
                                                                        res.stderr[name])


def test_force_law_fit_recovers_a_2_1_law_potential_regulation_and_debye_length():
    truth = truth_law()
    lam = truth.debye_length
    data = synthetic([ae.VanDerWaals(1e-20), truth], lam)
    model = ForceLawModel(("van_der_waals", PBE), law_options={PBE: {"ions": IONS}})
    assert model.parameter_names() == ("A", "psi", "regulation", "debye_length", "offset")
    params = make_parameters(A=1e-20, psi=-0.04, regulation=0.5, debye_length=1.1 * lam,
                             offset=dict(value=0.0, vary=False))
    res, _ = quiet_fit(data, params, model)
    within_2se(res, {"A": 1e-20, "psi": -0.06, "regulation": 0.4, "debye_length": lam})
    assert res.stderr["regulation"] < 0.15 and res.redchi < 1.5
    # the fitted laws are those of the ions scaled together: the fitted Debye length is the law's
    law = model.terms.build(res.values)[1]
    assert isinstance(law, ae.PoissonBoltzmannElectrolyte)
    assert law.debye_length == pytest.approx(res.values["debye_length"], rel=1e-12)
    assert law.ions[1][1] / law.ions[0][1] == pytest.approx(2.0, rel=1e-14)


def test_dlvo_fit_of_a_2_1_law_and_a_negative_potential_is_not_folded():
    # the 2:1 law is not even in psi (divalent cations screen a negative surface): the fit keeps the measured
    # sign (fit.fold_sign_symmetric is told to leave psi alone: the model declares nothing even)
    truth = truth_law(-0.06, 0.4)
    lam = truth.debye_length
    data = synthetic([ae.VanDerWaals(1e-20), truth], lam, seed=1)
    model = DLVOModel(double_layer=PBE, ions=IONS)
    assert model.sign_symmetric == () and ForceLawModel().sign_symmetric == ("psi", "sigma")
    params = make_parameters(A=dict(value=1e-20, vary=False), psi=-0.03, regulation=0.5,
                             debye_length=dict(value=lam, vary=False), offset=dict(value=0.0, vary=False))
    res, caught = quiet_fit(data, params, model)
    within_2se(res, {"psi": -0.06, "regulation": 0.4})
    # the stated salt is the ions': the true Debye length raises no salt warning; the mirrored law (1:2 salt
    # at +60 mV) gives the same forces, the 2:1 law at +60 mV other ones
    assert model.salt_debye_length() == pytest.approx(lam, rel=1e-14)
    assert not any("contradicts the stated salt" in m for m in caught)
    plus = ae.PoissonBoltzmannElectrolyte(ions=IONS, potential=0.06, regulation=0.4)
    g = np.array([0.3 * lam])
    assert abs(plus.derjaguin_force(g, R)[0] / truth.derjaguin_force(g, R)[0] - 1) > 0.02


def test_fit_by_charge_density_at_constant_charge():
    truth = ae.PoissonBoltzmannElectrolyte(ions=IONS, surface_charge=-0.01, regulation=1.0)
    lam = truth.debye_length
    data = synthetic([truth], lam, lo=0.3, points=200, seed=2)
    model = DLVOModel(double_layer=PBE, ions=IONS, charge="charge")
    params = make_parameters(A=dict(value=0.0, vary=False), sigma=-0.005, regulation=dict(value=1.0, vary=False),
                             debye_length=dict(value=lam, vary=False), offset=dict(value=0.0, vary=False))
    res, _ = quiet_fit(data, params, model)
    within_2se(res, {"sigma": -0.01})


def test_recent_laws_share_the_solve_when_only_A_or_the_debye_length_changes():
    terms = SurfaceTerms(("van_der_waals", PBE), law_options={PBE: {"ions": IONS}})
    lam = terms.electrolyte_debye_length
    base = dict(A=1e-20, psi=-0.05, regulation=0.3, debye_length=lam)
    first = terms.build(base)[1]
    h = np.linspace(0.2, 5.0, 50) * lam
    f0 = first.derjaguin_force(h, R)
    again = terms.build({**base, "A": 2e-20})[1]
    assert again is not first and again._table is first._table and again._solver is first._solver
    other_lam = terms.build({**base, "debye_length": 1.3 * lam})[1]
    assert other_lam._table is first._table                 # the same reduced problem, another scale
    alone = ae.PoissonBoltzmannElectrolyte(ions=tuple((z, c / 1.3 ** 2) for z, c in IONS), potential=-0.05,
                                           regulation=0.3)
    np.testing.assert_allclose(other_lam.derjaguin_force(1.3 * h, R), alone.derjaguin_force(1.3 * h, R),
                               rtol=1e-9)
    moved = terms.build({**base, "psi": -0.051})[1]
    assert moved._table is not first._table
    np.testing.assert_allclose(first.derjaguin_force(h, R), f0, rtol=0)
    with pytest.raises(TypeError, match="PoissonBoltzmannElectrolyte"):
        first.reusing(ae.PoissonBoltzmann(potential=0.05, debye_length=lam))


def test_names_and_bad_options():
    assert fit_name("poisson_boltzmann_electrolyte.potential") == "psi"
    assert fit_name("poisson_boltzmann_electrolyte.regulation") == "regulation"
    assert fit_name("poisson_boltzmann_electrolyte.surface_charge") == "sigma"
    assert fit_name("poisson_boltzmann_electrolyte.debye_length") == "debye_length"
    two = ForceLawModel((PBE,), law_options={PBE: {"ions": IONS}}, two_potentials=True, two_regulations=True)
    assert two.parameter_names() == ("psi_probe", "psi_wall", "regulation_probe", "regulation_wall",
                                     "debye_length", "offset")
    import pickle
    copy = pickle.loads(pickle.dumps(two))        # batch workers get the model pickled
    assert copy.terms.electrolyte_debye_length == two.terms.electrolyte_debye_length and len(copy.terms._recent) == 0
    with pytest.raises(ValueError, match="must hold 'ions'"):
        ForceLawModel((PBE,))
    with pytest.raises(ValueError, match="screened by 'debye_length'"):
        ForceLawModel((PBE,), law_options={PBE: {"ions": IONS}}, screening="concentration")
    with pytest.raises(ValueError, match="read the same parameters"):
        ForceLawModel(("poisson_boltzmann", PBE), law_options={PBE: {"ions": IONS}})
    with pytest.raises(ValueError, match="needs ions="):
        DLVOModel(double_layer=PBE)
    with pytest.raises(ValueError, match="ions apply to"):
        DLVOModel(double_layer="poisson_boltzmann", ions=IONS)
    with pytest.raises(ValueError, match="not electroneutral"):
        ForceLawModel((PBE,), law_options={PBE: {"ions": ((2, 1e-3), (-1, 1e-3))}})


def test_regulation_near_constant_charge_gives_finite_ordered_forces():
    # a fit step to p = 0.99991 (its uncharged state ~1e4 kT/e out, eta underflowing to 0 on most of the
    # state grid) returned NaN at every gap: the grid's -inf samples were taken as +inf
    laws = [ae.PoissonBoltzmannElectrolyte(ions=IONS, potential=-0.0601, regulation=p) for p in (0.99, 0.9999132, 1.0)]
    h = np.linspace(0.2, 6.0, 60) * laws[0].debye_length
    F = [law.derjaguin_force(h, R) for law in laws]
    assert all(np.all(np.isfinite(f)) for f in F)
    assert np.all(F[0] <= F[1] * (1 + 1e-9)) and np.all(F[1] <= F[2] * (1 + 1e-9))   # CR between, toward CC


def test_force_curve_model_declares_the_asymmetric_law_not_even():
    from afm_ehd.analysis.fitting import ForceCurveModel
    with_law = ForceCurveModel(R, surface_forces=(PBE,), law_options={PBE: {"ions": IONS}})
    assert with_law.sign_symmetric == () and "regulation" in with_law.parameter_names()
    assert ForceCurveModel(R, surface_forces=("double_layer",)).sign_symmetric == ("psi", "sigma")


@pytest.mark.parametrize("psi", [0.0325, -0.06])
def test_regulation_next_to_constant_charge_tends_to_it_linearly(psi):
    # a regulated surface differs from constant charge by ~ (1 - p): p = 1 - 1e-13 ran every root of its
    # table to the iteration limit (0.4 s) and came out 0.5 % off constant charge (its states' grid missed
    # the large gaps); 1 - 1e-8 checks the linear approach
    cc = ae.PoissonBoltzmannElectrolyte(ions=IONS, potential=psi, regulation=1.0)
    h = np.linspace(0.2, 6.0, 60) * cc.debye_length
    F_cc = cc.derjaguin_force(h, R)
    dev = {}
    for q in (1e-8, 1e-13):
        law = ae.PoissonBoltzmannElectrolyte(ions=IONS, potential=psi, regulation=1.0 - q)
        dev[q] = np.max(np.abs(law.derjaguin_force(h, R) / F_cc - 1))
    assert dev[1e-13] < 1e-11
    assert 1e-10 < dev[1e-8] < 1e-6          # ~1e-8 times the CR-CC difference at p = 0 (order 1)
