"""Power-law-rheology indentation (Ting, constant rate): closed form against mpmath quadrature of Ting's hereditary
integral, the elastic limit, the rate scaling, derivatives; the fit recovers E0 and the fluidity."""
import warnings

import mpmath as mp
import numpy as np
import pytest

from afm_ehd.analysis.indentation import fit_indentation
from afm_ehd.physics import indentation as laws
from afm_ehd.physics.indentation import PowerLawRheology

from test_indentation_analysis import R, ZC, synthetic

E0, BETA, V = 2e3, 0.2, 5e-6


def ting(delta, beta, speed, nu=0.5, t0=1.0):
    """4 sqrt(R) / (3 (1 - nu^2)) int_0^t E0 ((t - s)/t0)^-beta d(delta(s)^(3/2))/ds ds, delta(s) = v s, by mpmath."""
    mp.mp.dps = 30
    t = mp.mpf(delta) / speed
    rate = lambda s: mp.mpf(1.5) * speed ** 1.5 * mp.sqrt(s)  # d (v s)^(3/2) / ds
    integral = mp.quad(lambda s: E0 * ((t - s) / t0) ** (-beta) * rate(s), [0, t / 2, t])
    return float(4 * mp.sqrt(R) / (3 * (1 - nu ** 2)) * integral)


@pytest.mark.parametrize("beta", [0.05, 0.2, 0.6])
def test_closed_form_is_tings_integral(beta):
    law = PowerLawRheology(R, E0, beta, V)
    for d in (1e-8, 3e-7, 2e-6):
        assert float(law.force(d)) == pytest.approx(ting(d, beta, V), rel=1e-12)


def test_elastic_limit_rate_scaling_and_derivatives():
    d = np.array([1e-8, 2e-7, 1.5e-6])
    np.testing.assert_allclose(PowerLawRheology(R, E0, 0.0, V).force(d), laws.HertzParaboloid(R, E0).force(d),
                               rtol=1e-14)
    slow, fast = PowerLawRheology(R, E0, BETA, V), PowerLawRheology(R, E0, BETA, 10 * V)
    np.testing.assert_allclose(fast.force(d) / slow.force(d), 10 ** BETA, rtol=1e-13)
    h = 1e-5 * d
    np.testing.assert_allclose(slow.dforce_dindentation(d), (slow.force(d + h) - slow.force(d - h)) / (2 * h),
                               rtol=1e-8)
    db = 1e-6
    up, dn = PowerLawRheology(R, E0, BETA + db, V), PowerLawRheology(R, E0, BETA - db, V)
    np.testing.assert_allclose(slow.dforce_dfluidity(d), (up.force(d) - dn.force(d)) / (2 * db), rtol=1e-7)
    hertz_per_pa = laws.HertzParaboloid(R, E0).force(d) / E0
    np.testing.assert_allclose(slow.apparent_modulus(d), slow.force(d) / hertz_per_pa, rtol=1e-12)
    assert laws.INDENTATION_LAWS["power_law_rheology"] is PowerLawRheology
    with pytest.raises(ValueError, match=r"fluidity \(power-law exponent beta\) must lie in \[0, 1\)"):
        PowerLawRheology(R, E0, 1.0, V)
    with pytest.raises(ValueError, match="speed must be > 0 m/s"):
        PowerLawRheology(R, E0, BETA, -V)


def test_fit_recovers_E0_and_the_fluidity():
    curve = synthetic(PowerLawRheology(R, E0, BETA, V), noise=1e-12, baseline=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = fit_indentation(curve, "power_law_rheology", radius=R, speed=V)
    assert res.values["E"] == pytest.approx(E0, rel=1e-4)
    assert res.values["fluidity"] == pytest.approx(BETA, abs=1e-4)
    assert res.values["contact_point"] == pytest.approx(ZC, abs=1e-10)
    with pytest.raises(ValueError, match="needs speed= \\[m/s\\]"):
        fit_indentation(curve, "power_law_rheology", radius=R)  # no speed in the metadata, no time column
    with pytest.raises(ValueError, match="the power_law_rheology law is the loading"):
        fit_indentation(curve, "plr", radius=R, speed=V, segment="retract")


def test_global_fit_over_two_speeds_shares_E0_and_the_fluidity():
    # the same sample indented at 5 and 50 um/s: one E0 and beta, each curve its own contact point and baseline;
    # the rate dependence (F ~ v^beta) pins beta as well as the shape of each curve does
    from afm_ehd.analysis.fitting import Dataset, IndentationModel, fit, guess_parameters
    from afm_ehd.analysis.indentation import indentation_data

    sets = []
    for name, v, seed in (("slow", V, 1), ("fast", 10 * V, 2)):
        c = synthetic(PowerLawRheology(R, E0, BETA, v), noise=1e-11, seed=seed, n_far=400, n_contact=400)
        sets.append(Dataset(indentation_data(c), IndentationModel("power_law_rheology", radius=R, speed=v), name))
    params = guess_parameters(sets, vary=("E", "fluidity", "contact_point", "baseline"))
    assert {"contact_point_slow", "contact_point_fast", "baseline_slow", "baseline_fast"} <= set(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(sets, params)
    assert abs(res.values["E"] - E0) < 3 * res.stderr["E"] and abs(res.values["fluidity"] - BETA) < 3 * res.stderr[
        "fluidity"]
    assert res.stderr["fluidity"] < 0.01
