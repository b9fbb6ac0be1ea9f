"""The chi-square profile of nu that checks the standard errors of E and nu beyond the linearisation.

Closed forms on residuals built by hand (no physics): a model linear in nu rises exactly t^2 = 4 at
2 SE; one whose nu residual is ``exp(k (nu - nu0)) - 1`` rises ``(e^-2 - 1)^2`` on its flat side
(ratio 0.187, flagged) and ``(e^2 - 1)^2`` on its steep side, whatever E is coupled to nu, because the
profile minimises E out exactly. The G* reproduction (a 7.7 nm layer fitted 126 SE from the truth without
a warning) and the coverage are in the slow tests of tests/test_recovery_layers.py.
"""
import math

import numpy as np
import pytest

from afm_ehd.analysis.fitting.identifiability import analyse
from afm_ehd.analysis.fitting.profile_check import PROFILE_MIN_RATIO, profile_nu

E0, NU0, SIG_E, K = 1e6, 0.4, 1e4, 50.0  # nu's SE from the linearisation: 1 / K = 0.02
BOUNDS = {"E": (0.0, math.inf), "nu": (0.0, 0.5)}


def make_residual(kind, coupling):
    """r = [(E - E0 - coupling (nu - nu0)) / SIG_E, nu term]: E and nu correlated through ``coupling`` [Pa]."""
    def residual(v):
        d = v["nu"] - NU0
        term = K * d if kind == "linear" else math.expm1(K * d)
        return np.array([(v["E"] - E0 - coupling * d) / SIG_E, term])
    return residual


@pytest.mark.parametrize("coupling", [0.0, 3e6])
def test_linear_model_rises_exactly_t_squared(coupling):
    ident = analyse(make_residual("linear", coupling), {"E": E0, "nu": NU0}, ("E", "nu"), 1.0, bounds=BOUNDS,
                    profile=True)
    assert ident.profile is not None and ident.profile["reliable"] and ident.unreliable == ()
    assert ident.undetermined == ()
    for nu, t, rise in ident.profile["sides"]:
        assert t == pytest.approx(2.0, rel=1e-6) and rise == pytest.approx(4.0, rel=1e-6), (nu, t, rise)
    assert sorted(nu for nu, _, _ in ident.profile["sides"]) == pytest.approx([NU0 - 2 / K, NU0 + 2 / K], rel=1e-6)


@pytest.mark.parametrize("coupling", [0.0, 3e6])
def test_flat_side_of_a_curved_valley_flags_e_and_nu(coupling):
    residual = make_residual("exp", coupling)
    ident = analyse(residual, {"E": E0, "nu": NU0}, ("E", "nu"), 1.0, bounds=BOUNDS, profile=True)
    rises = {round(t * math.copysign(1, nu - NU0)): (nu, rise) for nu, t, rise in ident.profile["sides"]}
    # the sides sit at nu0 -+ 2 SE of the (central-difference) linearisation, 2 / K to ~1e-5, and rise by the
    # closed form there exactly (E minimised out): about (e^-2 - 1)^2 = 0.748 and (e^2 - 1)^2 = 40.8, not 4
    for side in (-2, 2):
        nu, rise = rises[side]
        assert nu == pytest.approx(NU0 + side / K, rel=1e-5)
        assert rise == pytest.approx(math.expm1(K * (nu - NU0)) ** 2, rel=1e-9)
    assert rises[-2][1] == pytest.approx(0.748, abs=1e-3) and rises[2][1] == pytest.approx(40.8, abs=0.1)
    assert ident.profile["ratio"] == pytest.approx(math.expm1(-2.0) ** 2 / 4, rel=1e-4)
    assert ident.profile["ratio"] < PROFILE_MIN_RATIO
    assert ident.unreliable == ("E", "nu") and set(ident.undetermined) == {"E", "nu"}
    assert ident.determined is not None  # the warning then names the combination the data determine
    assert "UNRELIABLE" in ident.report()
    # only on request (fit asks; other callers may analyse points that are no minimum)
    plain = analyse(residual, {"E": E0, "nu": NU0}, ("E", "nu"), 1.0, bounds=BOUNDS)
    assert plain.profile is None and plain.unreliable == () and plain.undetermined == ()


def test_scaled_covariance_profiles_in_units_of_the_reduced_chi_square():
    """With the covariance scaled by redchi = 9, nu's SE is 3x larger and the rise is counted in units of 9:
    a linear model still rises exactly 4 at 2 SE."""
    residual = make_residual("linear", 0.0)
    cov = np.diag([SIG_E ** 2, (1 / K) ** 2]) * 9.0
    out = profile_nu(residual, {"E": E0, "nu": NU0}, ["E", "nu"], cov, 9.0, [0.5 * E0, 0.1])
    assert [nu for nu, _, _ in out["sides"]] == pytest.approx([NU0 + 6 / K, NU0 - 6 / K], rel=1e-6)
    assert all(rise == pytest.approx(4.0, rel=1e-6) for _, _, rise in out["sides"])


def test_bound_cuts_a_side_and_a_failing_side_is_skipped():
    """At nu = 0.49 with SE 0.02 the upper side is cut to t = 0.5 < 1: only the lower side is profiled; a
    model failing on that side leaves no figure (None) rather than a made-up one."""
    def residual(v):
        return np.array([(v["E"] - E0) / SIG_E, K * (v["nu"] - 0.49)])

    cov = np.diag([SIG_E ** 2, (1 / K) ** 2])
    out = profile_nu(residual, {"E": E0, "nu": 0.49}, ["E", "nu"], cov, 1.0, [0.5 * E0, 0.1], BOUNDS)
    assert len(out["sides"]) == 1 and out["sides"][0][0] == pytest.approx(0.45)

    def failing(v):
        if v["nu"] < 0.49:
            raise ValueError("outside the model")
        return residual(v)

    assert profile_nu(failing, {"E": E0, "nu": 0.49}, ["E", "nu"], cov, 1.0, [0.5 * E0, 0.1], BOUNDS) is None


def test_fixed_jacobian_steps_reach_the_profile_of_a_model_nonlinear_in_e():
    """E enters as log(E / E0) and moves along the valley as E0 exp(5 d) (2 % from the linear start at
    2 SE, 18 residual units): with the Jacobian at the fit held fixed, the minimisation over E converges onto
    the closed-form profile (rise = expm1(K d)^2) within CHORD_TOL, in at most CHORD_STEPS + 1 evaluations a
    side, and agrees with the least-squares path (no Jacobian). Without the steps the rise is off by ~300."""
    from afm_ehd.analysis.fitting import profile_check

    s_log = 1e-3

    def residual(v):
        d = v["nu"] - NU0
        return np.array([(math.log(v["E"] / E0) - 5.0 * d) / s_log, math.expm1(K * d)])

    J = np.array([[1 / (E0 * s_log), -5.0 / s_log], [0.0, K]])  # d r / d (E, nu) at the fit
    cov = np.linalg.inv(J.T @ J)
    calls = []

    def counted(v):
        calls.append(v["nu"])
        return residual(v)

    fixed = profile_nu(counted, {"E": E0, "nu": NU0}, ["E", "nu"], cov, 1.0, [0.5 * E0, 0.1], BOUNDS,
                       jacobian=J)
    lsq = profile_nu(residual, {"E": E0, "nu": NU0}, ["E", "nu"], cov, 1.0, [0.5 * E0, 0.1], BOUNDS)
    assert len(fixed["sides"]) == 2 and len(calls) <= 1 + 2 * (profile_check.CHORD_STEPS + 1)
    for (nu, t, rise), (nu2, _, rise2) in zip(fixed["sides"], lsq["sides"]):
        assert nu == nu2 and t == pytest.approx(2.0, rel=1e-9)
        assert rise == pytest.approx(math.expm1(K * (nu - NU0)) ** 2, abs=profile_check.CHORD_TOL)
        assert rise == pytest.approx(rise2, abs=profile_check.CHORD_TOL)
    assert fixed["ratio"] == pytest.approx(math.expm1(-2.0) ** 2 / 4, abs=profile_check.CHORD_TOL)
