"""Indentation analysis (afm_ehd.analysis.indentation) on synthetic curves with known E, contact point, W."""
import math
import warnings

import numpy as np
import pytest

from afm_ehd.analysis.fitting import MODELS, PARAMETERS, FitResult
from afm_ehd.analysis.indentation import (NoContactError, adhesion, estimate_contact_point, fit_indentation,
                                          fit_indentation_table, force_indentation, indentation_data)
from afm_ehd.measurements import ForceCurve
from afm_ehd.physics import indentation as laws

K, R, E, ZC = 0.05, 5e-6, 5e3, 4e-6


def synthetic(law=None, *, noise=2e-11, n_far=1500, n_contact=1500, depth=1.5e-6, zmax=10e-6, seed=0, dip=None,
              baseline=3e-10):
    """An approach (and mirrored retract) of a rigid-base cantilever on ``law``: exact in the parametrisation by delta.

    The contact point (tip position at contact) is ZC; the force carries a constant ``baseline`` offset [N].
    ``dip = (depth [N], width [m])`` adds a rectangular adhesive dip to the retract just outside contact.
    """
    law = law or laws.HertzParaboloid(R, E, 0.5)
    delta = np.linspace(0.0, depth, n_contact + 1)[1:]
    F = law.force(delta)
    z_contact = ZC - delta - F / K
    z_snap = ZC - F[0] / K if F[0] < 0 else ZC  # an adhesive law jumps into contact there
    z_far = np.linspace(zmax, z_snap + 1e-9, n_far)
    z = np.concatenate([z_far, z_contact])
    f = np.concatenate([np.zeros(n_far), F])
    rng = np.random.default_rng(seed)
    fa = f + baseline + noise * rng.standard_normal(z.size)
    zr, fr = z[::-1].copy(), f[::-1].copy()
    if dip is not None:
        A, w = dip
        m = (zr > ZC) & (zr < ZC + w)
        fr[m] -= A
    fr = fr + baseline + noise * rng.standard_normal(z.size)
    cols = {"base_height": np.concatenate([z, zr]), "force": np.concatenate([fa, fr]),
            "segment": ["approach"] * z.size + ["retract"] * z.size}
    return ForceCurve(cols, {"spring_constant": K, "source_file": "synthetic"})


def test_hertz_fit_recovers_E_contact_point_and_baseline_within_their_errors():
    res = fit_indentation(synthetic(), "hertz", radius=R, nu=0.5)
    assert isinstance(res, FitResult)
    v, s = res.values, res.stderr
    assert set(s) == {"E", "contact_point", "baseline"}  # nu fixed by default
    assert v["nu"] == 0.5
    # the tip position x = Z + F / k carries the force offset: the contact point, a tip position, is shifted by it
    for name, truth in (("E", E), ("contact_point", ZC + 3e-10 / K), ("baseline", 3e-10)):
        assert abs(v[name] - truth) < 4 * s[name], (name, v[name], truth, s[name])
    assert s["E"] / E < 0.01 and s["contact_point"] < 5e-9
    # force_se is the baseline's noise; in contact the same noise also moves the tip position x = Z + F / k, so
    # the residual there is -n (1 + F'(delta) / k): (1 + F'/k)^2 averages 1.55 over these samples
    stiff = laws.HertzParaboloid(R, E).dforce_dindentation(np.linspace(0, 1.5e-6, 1501)[1:])
    expected = (1500 + np.sum((1 + stiff / K) ** 2)) / 3000
    assert res.redchi == pytest.approx(expected, rel=0.08)


def test_noise_free_fit_is_exact():
    res = fit_indentation(synthetic(noise=1e-16, baseline=0.0), "hertz", radius=R, identifiability=False)
    assert res.values["E"] == pytest.approx(E, rel=1e-6)
    assert res.values["contact_point"] == pytest.approx(ZC, abs=1e-12)


@pytest.mark.parametrize("make,model,kw", [
    (lambda: laws.Cone(math.radians(30), E, 0.5), "cone", {"half_angle": math.radians(30)}),
    (lambda: laws.Pyramid(math.radians(35), E, 0.5), "pyramid", {"half_angle": math.radians(35)}),
    (lambda: laws.Dimitriadis(R, E, 2e-6, 0.5, True), "dimitriadis", {"radius": R, "thickness": 2e-6}),
    (lambda: laws.SneddonSphere(R, E, 0.5), "sneddon_sphere", {"radius": R}),
])
def test_other_laws_recover_E(make, model, kw):
    res = fit_indentation(synthetic(make(), noise=1e-16, baseline=0.0), model, identifiability=False, **kw)
    assert res.values["E"] == pytest.approx(E, rel=1e-5)
    assert res.values["contact_point"] == pytest.approx(ZC, abs=1e-11)


def test_dmt_fit_recovers_work_of_adhesion():
    W = 2e-4  # 2 pi W R = 6.3 nN... scaled to this soft sample: pull-off 6.3e-9 N
    curve = synthetic(laws.DMT(R, E, W, 0.5), noise=1e-12, depth=2.5e-6, baseline=0.0)
    res = fit_indentation(curve, "dmt", radius=R, values={"W": 1e-4})
    assert res.values["W"] == pytest.approx(W, rel=1e-3)
    assert res.values["E"] == pytest.approx(E, rel=1e-3)


def test_jkr_fit_on_the_approach_recovers_E_and_W():
    W = 1e-4  # the contact forms at delta = 0 with F = -8/9 of the pull-off force 3/2 pi W R (Maugis)
    law = laws.JKR(R, E, W, 0.5)
    assert float(law.force(0.0)) == pytest.approx(-8 / 9 * 1.5 * math.pi * W * R, rel=1e-9)
    curve = synthetic(law, noise=1e-12, depth=2.5e-6, baseline=0.0)
    res = fit_indentation(curve, "jkr", radius=R, values={"W": 2e-4})
    assert res.values["W"] == pytest.approx(W, rel=1e-3)
    assert res.values["E"] == pytest.approx(E, rel=1e-3)
    assert "W" in res.stderr


@pytest.mark.parametrize("method", ["piecewise", "deviation", "gradient"])
def test_contact_point_estimators_land_near_the_truth(method):
    est = estimate_contact_point(indentation_data(synthetic(baseline=0.0)), method)
    # the estimators find where the force leaves the noise: a Hertz force reaches 5 sigma (1e-10 N) 45 nm past ZC
    tol = {"piecewise": 10e-9, "deviation": 100e-9, "gradient": 300e-9}[method]
    assert abs(est.contact_point - ZC) < tol, est
    assert est.noise == pytest.approx(2e-11, rel=0.15)


def test_fit_range_windows_the_data_and_checks_its_sign():
    curve = synthetic()
    res = fit_indentation(curve, radius=R, fit_range=(-2e-6, 0.5e-6))
    assert res.result.ndata < 2000
    assert abs(res.values["E"] - E) < 4 * res.stderr["E"]
    # a window inside the contact (no baseline in it) starts from the whole segment's estimate
    inner = fit_indentation(curve, radius=R, fit_range=(0.2e-6, 1.2e-6))
    assert abs(inner.values["E"] - E) < 4 * inner.stderr["E"]
    assert abs(inner.values["contact_point"] - (ZC + 3e-10 / K)) < 4 * inner.stderr["contact_point"]
    with pytest.raises(ValueError, match=r"fit_range = \(-2e-06, -1e-07\) m holds no indentation.*must be > 0"):
        fit_indentation(curve, radius=R, fit_range=(-2e-6, -1e-7))
    with pytest.raises(ValueError, match="min < max"):
        fit_indentation(curve, radius=R, fit_range=(1e-6, 0.0))


def test_a_curve_that_never_reaches_contact_is_refused():
    z = np.linspace(10e-6, 0.0, 1000)
    f = 1e-11 * np.random.default_rng(1).standard_normal(z.size)
    flat = ForceCurve({"base_height": z, "force": f, "segment": ["approach"] * z.size},
                      {"spring_constant": K, "source_file": "flat.csv"})
    with pytest.raises(NoContactError, match=r"curve flat.csv\[0\]: contact_point: the segment never reaches contact: "
                                             r"its end lies .* N above the baseline, less than 5 x its noise"):
        fit_indentation(flat, radius=R)
    for method in ("deviation", "gradient", "piecewise"):
        with pytest.raises(NoContactError):
            estimate_contact_point(indentation_data(flat), method)


def test_radius_in_micrometres_is_refused_with_the_si_value():
    with pytest.raises(ValueError, match=r"radius = 2.5 m is outside the plausible 1e-08 to 0.1 m.*2.5 um, pass 2.5e-06"):
        fit_indentation(synthetic(), radius=2.5)
    with pytest.raises(ValueError, match=r"needs radius="):
        fit_indentation(synthetic(), "hertz")
    with pytest.raises(ValueError, match="poisson_ratio must lie in"):
        fit_indentation(synthetic(), radius=R, nu=0.7)


def test_adhesion_from_the_retract():
    A, w = 2e-9, 0.3e-6
    curve = synthetic(dip=(A, w), noise=1e-12)
    ad = adhesion(curve)
    assert ad.pull_off_force == pytest.approx(A, rel=0.01)
    assert ad.significant
    dz = 6e-6 / 1500  # one base-height sample: the dip's edges
    assert ad.work == pytest.approx(A * w, abs=2 * A * dz)
    assert ad.work_of_adhesion(R, "jkr") == pytest.approx(A / (1.5 * math.pi * R), rel=0.01)
    assert ad.work_of_adhesion(R, "dmt") == pytest.approx(A / (2 * math.pi * R), rel=0.01)
    assert not adhesion(synthetic(noise=1e-11)).significant


def test_force_indentation_signs():
    curve = synthetic(noise=1e-16, baseline=0.0)
    delta, F = force_indentation(curve, ZC)
    inside = delta > 1e-8
    np.testing.assert_allclose(F[inside], laws.HertzParaboloid(R, E).force(delta[inside]), rtol=1e-6, atol=1e-15)
    assert np.all(np.abs(F[delta < -1e-8]) < 1e-15)


def test_table_records_errors_per_curve_and_model_is_registered():
    flat = ForceCurve({"base_height": np.linspace(1e-5, 0, 200), "force": np.zeros(200) + 1e-12 *
                       np.random.default_rng(2).standard_normal(200), "segment": ["approach"] * 200},
                      {"spring_constant": K, "source_file": "flat"})
    table = fit_indentation_table([synthetic(), flat], radius=R)
    assert table["error"].iloc[0] == "" and table["E"].iloc[0] == pytest.approx(E, rel=0.02)
    assert table["error"].iloc[1].startswith("NoContactError: curve flat[0]")
    assert "indentation" in MODELS
    for name in ("contact_point", "baseline", "W"):
        assert name in PARAMETERS


def test_no_warnings_on_good_input():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit_indentation(synthetic(), radius=R)


def test_retract_segment_and_missing_calibration():
    res = fit_indentation(synthetic(noise=1e-16, baseline=0.0), radius=R, segment="retract", identifiability=False)
    assert res.values["E"] == pytest.approx(E, rel=1e-6)
    z = np.linspace(1e-5, 0, 100)
    no_k = ForceCurve({"base_height": z, "deflection": np.maximum(0, 4e-6 - z), "segment": ["approach"] * 100},
                      {"source_file": "nok"})
    from afm_ehd.measurements import CurveDataError

    with pytest.raises(CurveDataError, match=r"curve nok\[0\]: spring_constant: unknown, needed to turn the "
                                             r"deflection into a force"):
        fit_indentation(no_k, radius=R)
    with pytest.raises(ValueError, match="segment must be 'approach' or 'retract', got 'dwell'"):
        fit_indentation(synthetic(), radius=R, segment="dwell")


def test_bad_input_on_a_real_curve_names_the_value():
    # issue 26's bad input on the real spot3 curve (tests/data): an approach stopped before contact, a window
    # deeper than the curve, a window with no indentation, radii in micrometres and nanometres
    import os

    from afm_ehd.io import read_curves

    c = read_curves(os.path.join(os.path.dirname(__file__), "data", "fmt-jpk-fd_spot3-0192.jpk-force"))[0]
    sl = c.segment_slices()["approach"]
    m = sl.start + int(0.8 * (sl.stop - sl.start))  # the first 80 % of the approach: all baseline
    cut = ForceCurve({k: np.asarray(c[k])[sl.start:m] for k in c.columns}, c.metadata)
    with pytest.raises(NoContactError, match=r"spot3-0192.jpk-force\[0\]: contact_point: the segment never reaches "
                                             r"contact: its end lies -?[0-9.e-]+ N above the baseline, less than 5 x "
                                             r"its noise \(1.[0-9]+e-11 N\)") as err:
        fit_indentation(cut, radius=10e-6)
    assert abs(err.value.rise) < 5 * err.value.noise
    with pytest.raises(ValueError, match=r"only 0 samples within fit_range = \(2e-06, 3e-06\) m of indentation about "
                                         r"the estimated contact point 1.8028\de-05 m \(the approach reaches "
                                         r"1.3\de-07 m of indentation\); need >= 8"):
        fit_indentation(c, radius=10e-6, fit_range=(2e-6, 3e-6))
    with pytest.raises(ValueError, match=r"fit_range = \(-1e-06, -5e-08\) m holds no indentation"):
        fit_indentation(c, radius=10e-6, fit_range=(-1e-6, -5e-8))
    with pytest.raises(ValueError, match=r"radius = 10 m is outside the plausible 1e-08 to 0.1 m.*meant as 10 um, "
                                         r"pass 1e-05"):
        fit_indentation(c, radius=10)
    # 10000 reads as 10 um in nanometres (and as 1 cm in micrometres): both readings are named
    with pytest.raises(ValueError, match=r"radius = 10000 m .*meant as 10000 um, pass 0.01; as 10000 nm, pass 1e-05"):
        fit_indentation(c, radius=10000)


def test_free_nu_on_a_half_space_is_flagged_and_e_star_reported():
    # "nu free where identifiable": a half-space law reads only E* = E / (1 - nu^2); freeing nu there must say so
    # and give E* (its truth 5000 / 0.75 Pa), not a modulus with a meaningless standard error
    from afm_ehd.analysis.fitting import IdentifiabilityWarning, ImplausibleResultWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit_indentation(synthetic(), radius=R, vary_nu=True)
    said = {(type(w.message), str(w.message).split(":")[0].split(" (")[0]) for w in caught}
    assert said == {(IdentifiabilityWarning, "free parameter 'E' is not determined by these data"),
                    (IdentifiabilityWarning, "free parameter 'nu' is not determined by these data"),
                    (ImplausibleResultWarning, "nu")}, said  # nu wanders to its bound 0.5: said too
    assert all("E* = " in str(w.message) for w in caught if w.category is IdentifiabilityWarning)
    assert res.identifiability.determined == "E*"
    value, se = res.combination()
    assert abs(value - E / 0.75) < 3 * se and se < 1e-3 * value
