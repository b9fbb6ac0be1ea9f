"""Tests for afm_ehd.analysis.modulus (complex stiffness from drive/force records)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from afm_ehd.analysis import modulus as M
from afm_ehd.analysis.modulus import (
    ComplexModulus,
    HarmonicFit,
    complex_modulus,
    demodulate,
    detect_transient,
    estimate_frequency,
    fit_harmonics,
    modulus_table,
    plot_ellipse,
    plot_modulus,
)


# --------------------------------------------------------------------------
# Synthetic signal generator
# --------------------------------------------------------------------------
def synth(rng, *, G, cycles=10.7, spc=47.3, f=137.0, h_amp=1e-9, h_mean=2e-7,
          snr=np.inf, drive_snr=np.inf, drift=0, harmonics=(), t0=0.0123):
    """Drive h and force F with F^ = -G h^ (plus optional drift/harmonics/noise).

    ``harmonics`` is a sequence of complex amplitudes of force harmonics
    2, 3, ... relative to the force fundamental.  ``drift`` is the drift
    polynomial degree (random coefficients, a few percent of the amplitude).
    """
    n = int(round(cycles * spc))
    t = t0 + np.arange(n) / (spc * f)
    h_hat = h_amp * np.exp(1j * rng.uniform(0, 2 * np.pi))
    F_hat = -G * h_hat
    e = np.exp(2j * np.pi * f * t)
    h = h_mean + (h_hat * e).real
    F = 1e-10 + (F_hat * e).real
    for k, rel in enumerate(harmonics, start=2):
        F = F + (rel * F_hat * e**k).real
    if drift:
        s = (t - t[0]) / (t[-1] - t[0])
        for p in range(1, drift + 1):
            F = F + 0.05 * abs(F_hat) * rng.normal() * s**p
            h = h + 0.05 * h_amp * rng.normal() * s**p
    if np.isfinite(snr):
        F = F + rng.normal(0, abs(F_hat) / snr, n)
    if np.isfinite(drive_snr):
        h = h + rng.normal(0, h_amp / drive_snr, n)
    return t, h, F


def random_G(rng):
    # G' of either sign, G'' > 0 (dissipative), a few N/m ... magnitude varies.
    scale = 10 ** rng.uniform(-3, 1)
    return scale * complex(rng.uniform(-1, 1), rng.uniform(0.05, 1))


# --------------------------------------------------------------------------
# Uncertainty honesty
# --------------------------------------------------------------------------
COVERAGE_SETTINGS = {
    # name: (synth kwargs, complex_modulus kwargs)
    "snr1e3_10.7cyc": (dict(snr=1e3, cycles=10.7), dict(drift_order=0)),
    "snr30_5.3cyc_lindrift": (dict(snr=30, cycles=5.3, drift=1), dict(drift_order=1)),
    "snr3_10.7cyc_quaddrift": (dict(snr=3, cycles=10.7, drift=2), dict(drift_order=2)),
    "snr10_5.3cyc_harmonics": (dict(snr=10, cycles=5.3, harmonics=(0.2j, -0.08)),
                               dict(n_harmonics=3)),
    "snr3_5.3cyc_all": (dict(snr=3, cycles=5.3, drift=2, harmonics=(0.15, 0.05j),
                             drive_snr=300), dict(drift_order=2, n_harmonics=3)),
    "snr10_10.7cyc_freq_estimated": (dict(snr=10, cycles=10.7, drift=1, drive_snr=100),
                                     dict(drift_order=1, estimate=True)),
    # drive as noisy as the force: the drive covariance matters in the delta method
    "snr20_drive_snr20_7.5cyc": (dict(snr=20, drive_snr=20, cycles=7.5, drift=1),
                                 dict(drift_order=1)),
}
N_TRIALS = 200


def coverage(setting, seed):
    synth_kw, fit_kw = COVERAGE_SETTINGS[setting]
    fit_kw = dict(fit_kw)
    estimate = fit_kw.pop("estimate", False)
    rng = np.random.default_rng(seed)
    z = []
    for _ in range(N_TRIALS):
        G = random_G(rng)
        spc = rng.uniform(20, 60)
        f = rng.uniform(10, 1000)
        t, h, F = synth(rng, G=G, spc=spc, f=f, **synth_kw)
        res = complex_modulus(t, h, F, None if estimate else f, **fit_kw)
        z.append(((res.G_storage - G.real) / res.G_storage_se,
                  (res.G_loss - G.imag) / res.G_loss_se))
    return np.abs(np.array(z))


# 200 noisy trials: the record diagnostics (false-alarm rates 0.1-1 % per record: settling, sidebands, ...) fire on
# a few; the coverage is what is checked
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.AnalysisWarning")
@pytest.mark.parametrize("setting", list(COVERAGE_SETTINGS))
def test_uncertainties_are_honest(setting):
    seed = list(COVERAGE_SETTINGS).index(setting) + 1000
    z = coverage(setting, seed)  # shape (N_TRIALS, 2): |error| / reported SE
    within2 = (z <= 2).mean(axis=0)
    within1 = (z <= 1).mean(axis=0)
    # Not too small: >= 90 % within 2 SE, >= 50 % within 1 SE (Gaussian: 95 %, 68 %).
    assert (within2 >= 0.90).all(), (setting, within2)
    assert (within1 >= 0.50).all(), (setting, within1)
    # Not inflated: <= 85 % within 1 SE, and the RMS of the normalised error is ~1
    # (200 trials: its sampling spread is ~5 %).
    assert (within1 <= 0.85).all(), (setting, within1)
    rms = np.sqrt((z**2).mean(axis=0))
    assert ((rms > 0.8) & (rms < 1.25)).all(), (setting, rms)


# --------------------------------------------------------------------------
# Exact recovery, convention, THD
# --------------------------------------------------------------------------
@pytest.mark.parametrize("cycles", [1.0, 5.3, 10.7, 20.0])
@pytest.mark.parametrize("method", ["least_squares", "lockin"])
def test_noise_free_exact_recovery(cycles, method):
    rng = np.random.default_rng(7)
    for G in (2.5 + 0.7j, -1.3 + 4.0j, 1e-3 + 2e-2j):  # G'' > 0: passive contacts
        t, h, F = synth(rng, G=G, cycles=cycles, spc=41.7 if method == "least_squares" else 40,
                        drift=1 if method == "least_squares" else 0)
        res = complex_modulus(t, h, F, 137.0, method=method)
        assert abs(res.G - G) <= 1e-10 * abs(G)
        assert res.mean_gap == pytest.approx(2e-7, rel=1e-3 if method == "least_squares" else 1e-12)
        assert res.G_storage_se < 1e-10 * abs(G) and res.G_loss_se < 1e-10 * abs(G)


def test_noise_free_recovery_with_harmonics_and_quadratic_drift():
    rng = np.random.default_rng(8)
    G = -0.4 + 0.9j
    t, h, F = synth(rng, G=G, cycles=5.3, drift=2, harmonics=(0.3, 0.1j, -0.05))
    res = complex_modulus(t, h, F, 137.0, n_harmonics=4, drift_order=2)
    assert abs(res.G - G) <= 1e-10 * abs(G)
    # Without fitting the harmonics the estimate is measurably biased.
    with pytest.warns(M.HarmonicsWarning, match="n_harmonics = 1 leaves harmonics 2..4 out"):
        res1 = complex_modulus(t, h, F, 137.0, n_harmonics=1, drift_order=2)
    assert abs(res1.G - G) > 1e-6 * abs(G)


def test_rigid_wall_viscous_sign_convention():
    mu, R, D, f = 1e-3, 10e-6, 50e-9, 200.0
    t = np.arange(4000) / (40 * f)
    w = 2 * np.pi * f
    h = D + 1e-9 * np.sin(w * t)
    hdot = 1e-9 * w * np.cos(w * t)
    F = -6 * np.pi * mu * R**2 / D * hdot  # Reynolds: repulsive while approaching
    res = complex_modulus(t, h, F, f)
    expected = 6 * np.pi * mu * R**2 * w / D
    assert res.G_loss > 0
    assert res.G_loss == pytest.approx(expected, rel=1e-10)
    assert abs(res.G_storage) < 1e-10 * expected
    # elastic repulsion: F = -k (h - D) -> G' = k > 0
    res_el = complex_modulus(t, h, -3.0 * (h - D), f)
    assert res_el.G_storage == pytest.approx(3.0, rel=1e-10)
    assert abs(res_el.G_loss) < 1e-10


def test_thd_known_harmonic_content():
    f, spc = 80.0, 64.3
    t = np.arange(int(7.4 * spc)) / (spc * f)
    w = 2 * np.pi * f
    y = 2.0 * np.cos(w * t + 0.3) + 0.3 * np.cos(2 * w * t - 1.0) + 0.4 * np.sin(4 * w * t)
    expected = math.hypot(0.3, 0.4) / 2.0  # 0.25
    fit = fit_harmonics(t, y, f, n_harmonics=5)
    assert fit.thd == pytest.approx(expected, rel=1e-10)
    assert np.abs(fit.harmonics) == pytest.approx([2.0, 0.3, 0.0, 0.4, 0.0], abs=1e-10)
    assert fit.phase == pytest.approx(0.3, abs=1e-12)
    # THD is computed from harmonics up to thd_harmonics even with n_harmonics=1
    fit1 = fit_harmonics(t, y, f, n_harmonics=1, thd_harmonics=5)
    assert fit1.n_harmonics == 1 and fit1.thd_harmonics == 5
    assert fit1.thd == pytest.approx(expected, rel=1e-10)
    # ... and only up to thd_harmonics
    assert fit_harmonics(t, y, f, n_harmonics=5, thd_harmonics=3).thd == pytest.approx(
        0.15, rel=1e-10)
    # lock-in: exact for an integer number of samples per cycle ...
    t64 = np.arange(7 * 64) / (64 * f)
    y64 = (2.0 * np.cos(w * t64 + 0.3) + 0.3 * np.cos(2 * w * t64 - 1.0)
           + 0.4 * np.sin(4 * w * t64))
    assert demodulate(t64, y64, f, n_harmonics=5).thd == pytest.approx(expected, rel=1e-10)
    # ... and within its O(1/N) boxcar leakage otherwise
    assert demodulate(t, y, f, n_harmonics=5).thd == pytest.approx(expected, rel=2e-3)
    # pure sine
    assert fit_harmonics(t, np.cos(w * t), f).thd < 1e-12


def test_force_thd_reported_in_modulus():
    rng = np.random.default_rng(3)
    t, h, F = synth(rng, G=1 + 1j, harmonics=(0.1, 0.2j))
    res = complex_modulus(t, h, F, 137.0)
    assert res.thd == pytest.approx(math.hypot(0.1, 0.2), rel=1e-10)
    assert res.drive_thd < 1e-12


def test_amplitude_phase_errors_match_scatter():
    rng = np.random.default_rng(11)
    f, spc, n = 50.0, 32.0, 640
    t = np.arange(n) / (spc * f)
    amps, phases, a_se, p_se = [], [], [], []
    for _ in range(300):
        y = 1.5 * np.cos(2 * np.pi * f * t - 0.8) + rng.normal(0, 0.3, n)
        fit = fit_harmonics(t, y, f, n_harmonics=1)
        amps.append(fit.amplitude)
        phases.append(fit.phase)
        a_se.append(fit.amplitude_se)
        p_se.append(fit.phase_se)
    # theory: sd(amplitude) = sigma sqrt(2/N), sd(phase) = that / A
    assert np.std(amps) == pytest.approx(0.3 * math.sqrt(2 / n), rel=0.15)
    assert np.mean(a_se) == pytest.approx(0.3 * math.sqrt(2 / n), rel=0.05)
    assert np.mean(p_se) == pytest.approx(0.3 * math.sqrt(2 / n) / 1.5, rel=0.05)
    assert np.std(phases) == pytest.approx(np.mean(p_se), rel=0.15)
    assert np.mean(amps) == pytest.approx(1.5, abs=3 * 0.3 * math.sqrt(2 / n) / math.sqrt(300) + 1e-3)


def test_fit_evaluate_reconstructs_signal():
    rng = np.random.default_rng(5)
    t, h, F = synth(rng, G=2 - 1j, drift=2, harmonics=(0.1,))
    fit = fit_harmonics(t, F, 137.0, n_harmonics=2, drift_order=2)
    assert np.allclose(fit.evaluate(t), F, rtol=0, atol=1e-12 * np.ptp(F))
    assert fit.residual_rms < 1e-12 * np.ptp(F)


# --------------------------------------------------------------------------
# Frequency estimation
# --------------------------------------------------------------------------
def test_frequency_estimation_clean_record():
    f = 123.4567891
    t = 0.5 + np.arange(int(20 * 37.3)) / (37.3 * f)
    y = 3e-9 * np.cos(2 * np.pi * f * t + 1.1) + 1e-7 + 1e-11 * t
    est = estimate_frequency(t, y)
    assert abs(est.frequency - f) < 1e-6 * f
    assert abs(est.frequency - f) < 1e-10 * f  # in fact exact to rounding
    assert abs(est.coarse_frequency - f) < 0.05 * f / 20  # FFT stage within a fraction of a bin


def test_frequency_estimation_noisy_matches_cramer_rao():
    rng = np.random.default_rng(21)
    f, spc, cyc, snr = 31.41, 25.0, 12.0, 5.0
    n = int(spc * cyc)
    t = np.arange(n) / (spc * f)
    T = n / (spc * f)
    crb = math.sqrt(6) / (math.pi * snr * math.sqrt(n) * T)
    errs, reported = [], []
    for _ in range(100):
        y = np.cos(2 * np.pi * f * t + rng.uniform(0, 6)) + rng.normal(0, 1 / snr, n)
        est = estimate_frequency(t, y, drift_order=0)
        errs.append(est.frequency - f)
        reported.append(est.frequency_se)
    assert np.std(errs) == pytest.approx(crb, rel=0.25)
    assert np.mean(reported) == pytest.approx(crb, rel=0.1)


def test_modulus_with_estimated_frequency():
    rng = np.random.default_rng(4)
    G = 0.7 + 0.2j
    t, h, F = synth(rng, G=G, cycles=20, f=333.3)
    res = complex_modulus(t, h, F)
    assert res.frequency_estimated
    assert res.frequency == pytest.approx(333.3, rel=1e-10)
    assert abs(res.G - G) < 1e-9 * abs(G)
    assert not complex_modulus(t, h, F, 333.3).frequency_estimated


# --------------------------------------------------------------------------
# Transient
# --------------------------------------------------------------------------
def transient_record(noise=0.0, seed=0):
    """F^(t) = -G (1 + eps exp(-t/tau)) h^, tau = one period.

    The per-cycle deviation is ~ |eps| (1 - 1/e) e^{-k} = 0.316 e^{-k}:
    cycle 3 -> 1.6e-2 (> 1e-2), cycle 4 -> 5.8e-3 (< 1e-2), so the record
    settles at cycle 4 for rtol = 1e-2.
    """
    rng = np.random.default_rng(seed)
    f, spc, K = 50.0, 200, 20
    G = 3.0 + 1.5j
    h_hat = 2e-9 * np.exp(0.5j)
    eps = 0.5 * np.exp(0.7j)
    t = np.arange(K * spc) / (spc * f)
    e = np.exp(2j * np.pi * f * t)
    h = 5e-8 + (h_hat * e).real
    F = (-G * (1 + eps * np.exp(-t * f)) * h_hat * e).real
    F = F + rng.normal(0, noise * abs(G * h_hat), t.size)
    return t, h, F, f, G


def test_transient_detection_settling_cycle():
    t, h, F, f, G = transient_record()
    tr = detect_transient(t, h, F, f)
    assert tr.n_cycles == 20
    assert tr.first_settled_cycle == 4
    assert detect_transient(t, h, F, f, noise_sigmas=0).first_settled_cycle == 4
    # looser / tighter tolerance moves the settling cycle as expected
    assert detect_transient(t, h, F, f, rtol=3e-2).first_settled_cycle == 3
    assert detect_transient(t, h, F, f, rtol=1e-3).first_settled_cycle == 6
    dev = np.abs(tr.moduli / G - 1)
    assert dev[3] > 1e-2 > dev[4]
    assert np.all(np.diff(dev) < 0)


def test_transient_detection_with_noise_and_discard():
    t, h, F, f, G = transient_record(noise=0.003, seed=2)
    t0, h0, F0 = t.copy(), h.copy(), F.copy()
    for arr in (t, h, F):
        arr.setflags(write=False)  # any in-place modification would raise
    with pytest.warns(M.TransientWarning, match="chi\\^2"):
        res_all = complex_modulus(t, h, F, f)
    res = complex_modulus(t, h, F, f, discard_transient=True)
    # the per-cycle test settles at cycle 4; the settling test on the final
    # estimate may drop a little more (issue 13: remaining bias below the SE)
    assert res.first_settled_cycle == 4 and 4 <= res.cycles_dropped <= 10
    assert res.cycles_used == pytest.approx(20.0 - res.cycles_dropped)
    assert res_all.cycles_dropped == 0 and res_all.cycles_used == pytest.approx(20.0)
    # discarding the transient removes the bias
    assert abs(res.G - G) < 3 * math.hypot(res.G_storage_se, res.G_loss_se) + 2e-3 * abs(G)
    # Without discarding, the transient's residual also inflates the local-PSD
    # error bars (issue 13), but the bias still exceeds them, and a
    # TransientWarning says so.
    assert abs(res_all.G - G) > math.hypot(res_all.G_storage_se, res_all.G_loss_se)
    assert abs(res_all.G - G) > 5 * abs(res.G - G)
    assert np.array_equal(t, t0) and np.array_equal(h, h0) and np.array_equal(F, F0)


def test_steady_noisy_signal_settles_immediately():
    rng = np.random.default_rng(9)
    t, h, F = synth(rng, G=1 + 2j, snr=20, cycles=15)
    res = complex_modulus(t, h, F, 137.0, discard_transient=True)
    assert res.first_settled_cycle == 0 and res.cycles_dropped == 0


def test_inputs_not_modified_in_place():
    rng = np.random.default_rng(10)
    t, h, F = synth(rng, G=1 + 1j, snr=10, drift=1, cycles=12)
    copies = [a.copy() for a in (t, h, F)]
    df = pd.DataFrame({"time": t, "apex_height": h, "force": F})
    df_copy = df.copy()
    for method in ("least_squares", "lockin"):
        complex_modulus(t, h, F, method=method, discard_transient=True)
        complex_modulus(df, method=method, discard_transient=True)
    for a, c in zip((t, h, F), copies):
        assert np.array_equal(a, c)
    pd.testing.assert_frame_equal(df, df_copy)


# --------------------------------------------------------------------------
# Lock-in vs least squares
# --------------------------------------------------------------------------
def test_lockin_agrees_with_least_squares_long_noisy_record():
    rng = np.random.default_rng(12)
    G = -0.8 + 1.7j
    t, h, F = synth(rng, G=G, cycles=200, spc=33.3, snr=5, drive_snr=200, drift=1,
                    harmonics=(0.1,))
    ls = complex_modulus(t, h, F, 137.0)
    li = complex_modulus(t, h, F, 137.0, method="lockin")
    assert li.method == "lockin" and isinstance(li, ComplexModulus)
    assert li.cycles_used == 200.0
    for r in (ls, li):
        assert abs(r.G_storage - G.real) < 3 * r.G_storage_se
        assert abs(r.G_loss - G.imag) < 3 * r.G_loss_se
    # the two estimates use (almost) the same data: they differ far less than their SE
    assert abs(ls.G_storage - li.G_storage) < 0.5 * ls.G_storage_se
    assert abs(ls.G_loss - li.G_loss) < 0.5 * ls.G_loss_se
    assert li.G_storage_se == pytest.approx(ls.G_storage_se, rel=0.05)
    assert li.G_loss_se == pytest.approx(ls.G_loss_se, rel=0.05)
    assert li.thd == pytest.approx(ls.thd, abs=0.01)


# 100 noisy trials: the record diagnostics (false-alarm rates 0.1-1 % per record) fire on some; the coverage is
# what is checked
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.AnalysisWarning")
def test_lockin_coverage():
    rng = np.random.default_rng(13)
    z = []
    for _ in range(100):
        G = random_G(rng)
        t, h, F = synth(rng, G=G, cycles=8.6, spc=rng.uniform(20, 60), snr=5, drift=1)
        r = complex_modulus(t, h, F, 137.0, method="lockin")
        z.append([(r.G_storage - G.real) / r.G_storage_se, (r.G_loss - G.imag) / r.G_loss_se])
    z = np.abs(np.array(z))
    assert ((z <= 2).mean(axis=0) >= 0.88).all()
    assert (((z <= 1).mean(axis=0) >= 0.5) & ((z <= 1).mean(axis=0) <= 0.85)).all()


# --------------------------------------------------------------------------
# Input types and batch table
# --------------------------------------------------------------------------
class FakeResult:
    """Stand-in for the simulation Result (attributes time, apex_height, force)."""

    def __init__(self, time, apex_height, force):
        self.time, self.apex_height, self.force = time, apex_height, force


def test_dataframe_object_and_arrays_agree():
    rng = np.random.default_rng(14)
    t, h, F = synth(rng, G=1.2 + 0.3j, snr=30, drift=1, cycles=9.2)
    a = complex_modulus(t, h, F, 137.0)
    b = complex_modulus(pd.DataFrame({"time": t, "apex_height": h, "force": F}), frequency=137.0)
    c = complex_modulus(FakeResult(t, h, F), frequency=137.0)
    d = complex_modulus(pd.DataFrame({"t_s": t, "z": h, "f": F}), frequency=137.0,
                        columns={"time": "t_s", "apex_height": "z", "force": "f"})
    e = complex_modulus(list(t), list(h), list(F), 137.0)
    g = complex_modulus((t, h, F), frequency=137.0)
    for r in (b, c, d, e, g):
        assert r.to_dict() == a.to_dict()


def test_modulus_table_mapping_and_iterable():
    rng = np.random.default_rng(15)
    recs = {}
    gaps = [20e-9, 50e-9, 100e-9, 200e-9]
    for D in gaps:
        t, h, F = synth(rng, G=(1e-9 / D) * (0.5 + 1j), h_mean=D, snr=50, cycles=12.5)
        recs[f"D={D:g}"] = FakeResult(t, h, F)
    table = modulus_table(recs, frequency=137.0)
    assert isinstance(table, pd.DataFrame) and len(table) == 4
    required = ["label", "mean_gap", "frequency", "G_storage", "G_loss", "G_storage_se",
                "G_loss_se", "thd", "cycles_used", "first_settled_cycle"]
    assert all(c in table.columns for c in required)
    assert list(table["label"]) == list(recs)
    assert table["mean_gap"].to_numpy() == pytest.approx(gaps, rel=1e-3)
    single = complex_modulus(recs["D=5e-08"], frequency=137.0)
    row = table.set_index("label").loc["D=5e-08"]
    assert row["G_storage"] == single.G_storage and row["G_loss_se"] == single.G_loss_se
    assert str(table["first_settled_cycle"].dtype) == "Int64"

    listed = modulus_table(list(recs.values()), key_name="run", frequency=137.0)
    assert list(listed["run"]) == [0, 1, 2, 3] and len(listed) == 4
    frames = modulus_table({k: pd.DataFrame({"time": r.time, "apex_height": r.apex_height,
                                             "force": r.force}) for k, r in recs.items()},
                           frequency=137.0)
    assert np.array_equal(frames["G_loss"].to_numpy(), table["G_loss"].to_numpy())
    with pytest.raises(ValueError, match="recording 'bad'"):
        modulus_table({"bad": FakeResult(t, h, F * np.nan)}, frequency=137.0)


def test_to_dict_and_result_fields():
    rng = np.random.default_rng(16)
    t, h, F = synth(rng, G=1 + 1j, snr=100)
    r = complex_modulus(t, h, F, 137.0)
    d = r.to_dict()
    assert d["G_storage"] == r.G_storage and d["cycles_total"] == pytest.approx(10.7, rel=1e-3)
    assert isinstance(r.force_fit, HarmonicFit) and r.force_fit.dof > 0
    with pytest.raises(AttributeError):
        r.G = 0  # frozen
    assert r.loss_tangent == pytest.approx(r.G_loss / r.G_storage)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------
def good():
    rng = np.random.default_rng(17)
    return synth(rng, G=1 + 1j, snr=100, cycles=6)


@pytest.mark.parametrize(
    "mutate, exc, words",
    [
        (lambda t, h, F: (t, h[:-1], F), ValueError, ["drive", "length"]),
        (lambda t, h, F: (t, h, F[:-3]), ValueError, ["force", "length"]),
        (lambda t, h, F: (t[::-1], h, F), ValueError, ["time", "increasing"]),
        (lambda t, h, F: (np.where(np.arange(t.size) == 5, t[4], t), h, F), ValueError,
         ["time", "increasing"]),
        (lambda t, h, F: (np.where(np.arange(t.size) == 5, np.inf, t), h, F), ValueError,
         ["time", "finite", "inf"]),
        (lambda t, h, F: (t, np.where(np.arange(t.size) == 7, np.nan, h), F), ValueError,
         ["drive", "nan"]),
        (lambda t, h, F: (t, h, np.where(np.arange(t.size) == 9, np.nan, F)), ValueError,
         ["force", "nan"]),
        (lambda t, h, F: (t, np.full_like(h, 1e-7), F), ValueError, ["drive", "zero amplitude"]),
        (lambda t, h, F: (t, h, F.astype(complex)), TypeError, ["force", "complex"]),
        (lambda t, h, F: (t, "abc", F), TypeError, ["drive"]),
        (lambda t, h, F: (np.stack([t, t]), h, F), ValueError, ["time", "one-dimensional"]),
    ],
)
def test_bad_arrays_raise(mutate, exc, words):
    t, h, F = mutate(*good())
    with pytest.raises(exc) as info:
        complex_modulus(t, h, F, 137.0)
    msg = str(info.value).lower()
    for w in words:
        assert w.lower() in msg, msg


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        (dict(frequency=0.0), ValueError, ["frequency", "0.0", "> 0"]),
        (dict(frequency=-5.0), ValueError, ["frequency", "-5.0"]),
        (dict(frequency=math.nan), ValueError, ["frequency", "nan"]),
        (dict(frequency="137"), TypeError, ["frequency", "'137'"]),
        (dict(frequency=137.0 * 47.3 / 7.5), ValueError, ["frequency", "samples per cycle", "8"]),
        (dict(frequency=137.0 / 7), ValueError, ["cycle", "at least one full cycle"]),
        (dict(frequency=137.0, n_harmonics=0), ValueError, ["n_harmonics", "0"]),
        (dict(frequency=137.0, n_harmonics=40), ValueError, ["n_harmonics", "40", "nyquist"]),
        (dict(frequency=137.0, n_harmonics=2.5), TypeError, ["n_harmonics", "2.5"]),
        (dict(frequency=137.0, drift_order=-1), ValueError, ["drift_order", "-1"]),
        (dict(frequency=137.0, method="fft"), ValueError, ["method", "'fft'", "lockin"]),
        (dict(frequency=137.0, rtol=-1.0), ValueError, ["rtol", "-1.0"]),
        (dict(frequency=137.0, discard_transient="yes"), TypeError, ["discard_transient"]),
    ],
)
def test_bad_parameters_raise(kwargs, exc, words):
    t, h, F = good()
    with pytest.raises(exc) as info:
        complex_modulus(t, h, F, **kwargs)
    msg = str(info.value).lower()
    for w in words:
        assert w.lower() in msg, msg


def test_bad_recordings_raise():
    t, h, F = good()
    with pytest.raises(ValueError, match="apex_height"):
        complex_modulus(pd.DataFrame({"time": t, "gap": h, "force": F}), frequency=137.0)
    with pytest.raises(TypeError, match="recording"):
        complex_modulus(object(), frequency=137.0)
    with pytest.raises(TypeError, match="force"):
        complex_modulus(t, h, frequency=137.0)
    with pytest.raises(ValueError, match="columns"):
        complex_modulus(FakeResult(t, h, F), columns={"height": "x"})
    with pytest.raises(TypeError, match="recordings"):
        modulus_table(pd.DataFrame({"time": t}))
    with pytest.raises(ValueError, match="signal"):
        fit_harmonics(t, h[:10], 137.0)
    with pytest.raises(ValueError, match="frequency"):
        fit_harmonics(t, h, -1.0)
    with pytest.raises(ValueError, match="zero amplitude"):
        estimate_frequency(t, np.ones_like(t))
    with pytest.raises(ValueError, match="zero amplitude"):
        complex_modulus(t, np.ones_like(t) * 1e-7, F)  # frequency estimation path


# --------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------
def test_plots_return_figures(tmp_path):
    rng = np.random.default_rng(18)
    recs = []
    for D, Gs in ((20e-9, -0.5), (50e-9, 0.2), (100e-9, 0.05)):
        t, h, F = synth(rng, G=complex(Gs, 1e-9 / D), h_mean=D, snr=30)
        recs.append(FakeResult(t, h, F))
    table = modulus_table(recs, frequency=137.0)
    fig = plot_modulus(table)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    labels = ax.get_legend_handles_labels()[1]
    assert any("|G'|" in lab for lab in labels) and "G''" in labels
    fig.savefig(tmp_path / "modulus.png")

    fig2 = plot_ellipse(recs[0].time, recs[0].apex_height, recs[0].force, frequency=137.0)
    assert isinstance(fig2, Figure)
    assert len(fig2.axes[0].lines) == 2
    fig2.savefig(tmp_path / "ellipse.png")
    fig3 = plot_ellipse(recs[1], show_fit=False)
    assert isinstance(fig3, Figure) and len(fig3.axes[0].lines) == 1
    with pytest.raises(ValueError, match="G_loss"):
        plot_modulus(table.drop(columns=["G_loss"]))


def test_module_exports():
    import afm_ehd.analysis as A

    for name in M.__all__:
        assert hasattr(A, name), name


def test_cycle_moduli_match_individual_cycle_fits():
    t, h, F, f, G = transient_record(noise=0.01, seed=5)
    tr = detect_transient(t, h, F, f)
    spc = 200
    for k in (0, 3, 19):
        s = slice(k * spc, (k + 1) * spc)
        fh = fit_harmonics(t[s], h[s], f, n_harmonics=1, drift_order=1)
        fF = fit_harmonics(t[s], F[s], f, n_harmonics=1, drift_order=1)
        gk = -fF.fundamental / fh.fundamental
        assert tr.moduli[k] == pytest.approx(gk, rel=1e-10)
        jf = abs(1 / fh.fundamental) ** 2 * np.trace(fF.fundamental_covariance)
        jh = abs(gk / fh.fundamental) ** 2 * np.trace(fh.fundamental_covariance)
        assert tr.moduli_se[k] == pytest.approx(math.sqrt(jf + jh), rel=1e-8)
    assert tr.cycle_start_times == pytest.approx(np.arange(20) / f)


def test_err_names_are_deprecated_aliases_of_the_se_names():
    # standard errors end in _se (docs/design.md "Names"); the old names still answer, with a DeprecationWarning
    t, h, F, f, _ = transient_record(noise=0.01, seed=5)
    tr = detect_transient(t, h, F, f)
    fit = fit_harmonics(t, h, f, n_harmonics=1)
    for obj, old, new in ((tr, "moduli_err", "moduli_se"), (fit, "amplitude_err", "amplitude_se"),
                          (fit, "phase_err", "phase_se")):
        with pytest.warns(DeprecationWarning, match=f"{old} is deprecated.*use {new}"):
            value = getattr(obj, old)
        np.testing.assert_array_equal(value, getattr(obj, new))


def test_the_g_star_chain_err_names_are_deprecated_aliases_of_the_se_names():
    # ComplexModulus and FrequencyEstimate were the last _err holders (issue 32): the old names answer the new
    # values, with a DeprecationWarning pointing at the reading line
    t, h, F = synth(np.random.default_rng(41), G=1.3 + 0.4j, snr=50, drive_snr=200)
    res = complex_modulus(t, h, F)  # the frequency estimated, so frequency_se is finite
    est = estimate_frequency(t, h)
    assert res.frequency_source == "estimated" and 0 < res.frequency_se < 1e-2 * res.frequency
    assert 0 < est.frequency_se < 1e-2 * est.frequency and res.G_storage_se > 0 and res.G_loss_se > 0
    for obj, cls in ((res, "ComplexModulus"), (est, "FrequencyEstimate")):
        names = ("frequency", "G_storage", "G_loss") if obj is res else ("frequency",)
        for q in names:
            with pytest.warns(DeprecationWarning, match=f"{cls}.{q}_err is deprecated.*use {q}_se") as rec:
                value = getattr(obj, f"{q}_err")
            assert value == getattr(obj, f"{q}_se")
            assert rec[0].filename == __file__  # the line that read the old name
    # the table and the repr use the new names only
    row = res.to_dict()
    assert {"frequency_se", "G_storage_se", "G_loss_se"} <= set(row) and not any(k.endswith("_err") for k in row)
    assert row["G_loss_se"] == res.G_loss_se and row["frequency_se"] == res.frequency_se
    table = modulus_table([(t, h, F)])
    assert not any(c.endswith("_err") for c in table.columns)
    assert table["G_storage_se"].iloc[0] == res.G_storage_se


def test_plot_modulus_reads_a_table_with_the_old_err_columns(recwarn):
    rng = np.random.default_rng(18)
    recs = [FakeResult(*synth(rng, G=complex(0.2, 1e-9 / D), h_mean=D, snr=30)) for D in (20e-9, 50e-9)]
    table = modulus_table(recs, frequency=137.0)
    old = table.rename(columns={"G_storage_se": "G_storage_err", "G_loss_se": "G_loss_err",
                                "frequency_se": "frequency_err"})
    new_bars = [np.concatenate(c.get_segments()) for c in plot_modulus(table).axes[0].collections]
    assert not [w for w in recwarn if issubclass(w.category, DeprecationWarning)]
    with pytest.warns(DeprecationWarning, match=r"G_storage_err \(now G_storage_se\), G_loss_err \(now G_loss_se\)"):
        fig = plot_modulus(old)
    old_bars = [np.concatenate(c.get_segments()) for c in fig.axes[0].collections]
    assert len(old_bars) == len(new_bars) >= 2
    for a, b in zip(old_bars, new_bars):
        np.testing.assert_array_equal(a, b)  # the same error bars
    assert "G_storage_err" in old.columns  # the caller's table is not modified


@pytest.mark.parametrize("drift", [0, 1, 2])
def test_lockin_noise_free_with_drift(drift):
    rng = np.random.default_rng(30 + drift)
    G = 1.3 + 0.4j
    for spc, tol in ((40, 1e-10), (41.7, 1e-6)):
        t, h, F = synth(rng, G=G, cycles=9.6, spc=spc, drift=drift)
        r = complex_modulus(t, h, F, 137.0, method="lockin", drift_order=max(drift, 1))
        assert abs(r.G - G) <= tol * abs(G)
        assert r.cycles_used == 9.0
