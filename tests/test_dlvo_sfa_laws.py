"""SFA-like force laws between mica surfaces in 0.1 and 1 mM of a 1:1 salt, fitted with the weak-overlap DLVO model.

Issue 24: published SFA laws (mica in 0.1 and 1 mM KNO3) fitted with ``fit_dlvo`` gave Hamaker constants of
-1.2e-19 and -1.0e-19 J with small errors and no warning, while the Debye lengths were right. The published
tables were not at hand, so the laws are generated with the package's exact Poisson-Boltzmann law: mica-like
surfaces (isolated-surface potential -100 mV, constant charge: the double layers' overlap near contact adds a
repulsion the weak-overlap law lacks), A = 2.2e-20 J, crossed cylinders of R = 1 cm, 80 separations 1-100 nm,
errors of 3 % of F, 10 nN and 0.1 nm in separation (SFA-like), Debye lengths 30.4 and 9.6 nm. Each fit must
either flag the negative A it returns or say why it is negative; the stated salt stays unflagged, as the
Debye lengths come out within 20 % of the salt's (the issue's "right" Debye lengths).
"""
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import ImplausibleResultWarning, UnconstrainedParameterWarning
from afm_ehd.analysis.forcecurves import StaticForceLaw, fit_dlvo

R, A_TRUE = 1e-2, 2.2e-20


def sfa_law(concentration, potential=-0.1, regulation=1.0, seed=0, n=80, rel=0.03, floor=10e-9, gap_se=0.1e-9):
    """A binned SFA-like law: exact Poisson-Boltzmann double layer plus van der Waals, with force and gap noise."""
    pb = ae.PoissonBoltzmann(potential=potential, regulation=regulation, concentration=concentration)
    D = np.geomspace(1e-9, 100e-9, n)
    F = ae.VanDerWaals(A_TRUE).derjaguin_force(D, R) + pb.derjaguin_force(D, R)
    dF = np.gradient(F, D)
    rng = np.random.default_rng(seed)
    se = np.sqrt((rel * F) ** 2 + floor**2 + (dF * gap_se) ** 2)
    noisy = F + rel * np.abs(F) * rng.standard_normal(n) + floor * rng.standard_normal(n) \
        + dF * gap_se * rng.standard_normal(n)
    return pb, StaticForceLaw(D, noisy, se, "binned", R)


def fitted(law, salt, **kws):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit_dlvo(law, potential=-0.05, debye_length=20e-9, salt=salt, **kws)
    return res, [w.message for w in caught]


@pytest.mark.parametrize("salt", [1e-4, 1e-3])
def test_negative_hamaker_of_overlapping_double_layers_is_flagged(salt):
    """Zero of separation free: A = -3.6e-18 +/- 1.2e-18 J (0.1 mM) and -8.3e-20 +/- 3.4e-20 J (1 mM), both below
    zero by more than 2 SE: ImplausibleResultWarning on A; the Debye length within 20 % of the salt's, unflagged."""
    pb, law = sfa_law(salt)
    res, msgs = fitted(law, salt)
    A, se = res.values["A"], res.stderr["A"]
    assert A + 2 * se < 0 < A_TRUE
    sign = [m for m in msgs if isinstance(m, ImplausibleResultWarning) and m.parameter == "A"]
    assert len(sign) == 1 and "like surfaces across one liquid attract" in str(sign[0])
    assert "poisson_boltzmann" in str(sign[0])  # the way out: the exact law
    lam = res.values["debye_length"]
    assert abs(lam - pb.debye_length) < 0.2 * pb.debye_length
    assert not [m for m in msgs if getattr(m, "parameter", None) == "debye_length"]


def test_negative_hamaker_within_two_standard_errors_says_it_is_negative():
    """0.1 mM, the zero of separation fixed (an SFA measures D absolutely): A = -8.3e-21 +/- 5.2e-21 J, within
    2 SE of 0, reduced chi-square 16. Before, only 'standard error exceeds half its value: van der Waals is below
    the noise' -- silent on the sign; now the warning says A came out negative and what absorbs it."""
    pb, law = sfa_law(1e-4)
    res, msgs = fitted(law, 1e-4, fix=("offset",))
    A, se = res.values["A"], res.stderr["A"]
    assert A < 0 and A + 2 * se > 0 and res.redchi > 5
    about_A = [m for m in msgs if getattr(m, "parameter", None) == "A"]
    assert len(about_A) == 1 and isinstance(about_A[0], UnconstrainedParameterWarning)
    assert "came out negative" in str(about_A[0]) and "short-range repulsion" in str(about_A[0])


def test_constant_potential_surfaces_give_the_true_hamaker_without_a_warning():
    """The control: at constant potential (-80 mV) and 0.1 mM the weak-overlap law holds down to 1 nm well enough:
    A within 3 SE of 2.2e-20 J, no warning about A."""
    pb, law = sfa_law(1e-4, potential=-0.08, regulation=0.0)
    res, msgs = fitted(law, 1e-4)
    assert abs(res.values["A"] - A_TRUE) < 3 * res.stderr["A"]
    assert not [m for m in msgs if getattr(m, "parameter", None) == "A"]
