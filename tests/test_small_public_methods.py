"""Small public methods no other test reached (issue 32), each against an independent computation:
GStarData.to_frame, Hysteresis.max_difference, NoiseEstimate.se_of_mean."""
import math

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from afm_ehd.analysis.fitting import GStarData
from afm_ehd.analysis.forcecurves.laws import Hysteresis, compare_segments
from afm_ehd.measurements import StaticForceLaw
from afm_ehd.measurements.noise import estimate_noise


def test_gstar_to_frame_holds_the_table_and_round_trips():
    gap = np.array([20e-9, 40e-9, 80e-9, 20e-9])
    freq = np.array([10.0, 10.0, 10.0, 100.0])
    gs, gl = np.array([1.5, 0.7, 0.3, 2.5]), np.array([3.0, 1.4, 0.6, 9.0])
    gs_se, gl_se = 0.01 * gs, 0.02 * gl
    data = GStarData(gap, freq, gs, gl, gs_se, gl_se)
    df = data.to_frame()
    expected = pd.DataFrame({"gap": gap, "frequency": freq, "G_storage": gs, "G_loss": gl,
                             "G_storage_se": gs_se, "G_loss_se": gl_se})
    pd.testing.assert_frame_equal(df, expected, check_exact=True)
    back = GStarData.from_frame(df)
    for name in expected.columns:
        np.testing.assert_array_equal(getattr(back, name), expected[name].to_numpy())


def test_hysteresis_max_difference_is_the_largest_binned_gap_between_the_branches():
    # the retract branch is the approach branch plus +50 pN below 10 nm and -80 pN between 20 and 25 nm:
    # every 1 nm bin inside [20, 25] nm differs by exactly -80 pN, none by more
    D = np.linspace(1e-9, 40e-9, 3901)
    f = 2e-9 * np.exp(-D / 5e-9)
    step = np.where(D < 10e-9, 50e-12, 0.0) + np.where((D > 20e-9) & (D < 25e-9), -80e-12, 0.0)
    se = np.full(D.size, 1e-12)
    app = StaticForceLaw(D, f + step, se, "approach", 5e-6)
    ret = StaticForceLaw(D, f, se, "retract", 5e-6)
    h = compare_segments(app, ret, 1e-9, warn=False)
    assert h.max_difference == pytest.approx(80e-12, rel=1e-9)
    inside = (h.separation > 20.5e-9) & (h.separation < 24.5e-9)
    assert inside.sum() >= 3 and np.allclose(h.difference[inside], -80e-12, rtol=1e-9, atol=0)
    assert Hysteresis(np.zeros(0), np.zeros(0), np.zeros(0), 0.0, 0, False).max_difference == 0.0


def _ar1_mean_se(sigma, phi, n):
    """Exact standard error of the mean of n consecutive samples of a stationary AR(1) series."""
    k = np.arange(1, n)
    return sigma * math.sqrt((1.0 + 2.0 * float(np.sum((1.0 - k / n) * phi**k))) / n)


def test_se_of_mean_matches_the_exact_ar1_figure():
    # AR(1) with phi = 0.6: stationary sigma = 1 / sqrt(1 - phi^2), integrated correlation time (1 + phi)/(1 - phi) = 4
    phi, N = 0.6, 1 << 18
    x = lfilter([1.0], [1.0, -phi], np.random.default_rng(7).normal(size=N + 1000))[1000:]
    est = estimate_noise(x)
    sigma = 1.0 / math.sqrt(1.0 - phi**2)
    # the estimates from 2.6e5 samples scatter by ~1 % (tau, Sokal window) and ~0.3 % (sigma): 4 % is 4 SE
    for n in (400, 4000):
        assert float(est.se_of_mean(n)) == pytest.approx(_ar1_mean_se(sigma, phi, n), rel=0.04), n
    # vectorised over n; below one correlation length a mean is as uncertain as one sample
    se = est.se_of_mean(np.array([0.5, 1, 2, 400]))
    assert se.shape == (4,) and se[0] == se[1] == se[2] == est.sigma
