"""Issue 30 (items 1 and 10): clipping diagnostics at any clipped fraction; sign, channel-swap and time-unit
slips in complex_modulus. Every detection test here fails on the release before (e034d32); the false-alarm tests
(no_..._false_alarm) hold the other side."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
import scipy.stats

from afm_ehd.analysis import AnalysisWarning, ClippingWarning, PassivityWarning, complex_modulus
from modulus_noise import recording

G_TRUE = 2 + 1j


def record(rng, *, cycles=20.0, spc=41.3, f=100.0, snr=100.0, G=G_TRUE):
    n = int(round(cycles * spc))
    t = 0.01 + np.arange(n) / (spc * f)
    e = np.exp(2j * np.pi * f * t)
    hh = 1e-9 * np.exp(0.4j)
    h = 2e-7 + (hh * e).real
    F0 = (-G * hh * e).real
    return t, h, F0, abs(G * hh) / snr


def chi2(r, G=G_TRUE):
    """Squared Mahalanobis distance of G* from the truth (chi^2 with 2 degrees of freedom if the SE is right)."""
    d = np.array([(r.G - G).real, (r.G - G).imag])
    return float(d @ np.linalg.solve(r.covariance, d))


def caught(fn, *a, **k):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = fn(*a, **k)
    return r, [x for x in w if issubclass(x.category, AnalysisWarning)]


def categories(w):
    return [x.category for x in w]


# --------------------------------------------------------------------------
# Clipping (item 1): on e034d32 the warning vanished from 50 % clipped on, and
# clipping within the noise of the peak was never seen.
# --------------------------------------------------------------------------
@pytest.mark.parametrize("level", [1.0, 0.98, 0.9, 0.7, 0.5, 0.35])
def test_clipping_is_warned_and_excluded_at_any_fraction(level):
    # level = clip level over the force amplitude: 3.7, 12, 29, 51, 67, 77 % of the samples clipped
    rng = np.random.default_rng(3000 + int(100 * level))
    t, h, F0, sig = record(rng)
    A = np.abs(F0).max()
    F = np.clip(F0 + rng.normal(0, sig, t.size), -level * A, level * A)
    at_clip = float(np.mean(np.abs(F) == level * A))
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning in categories(w), (level, at_clip)
    assert r.clipped_fraction >= at_clip and r.samples_omitted >= at_clip * t.size
    # e034d32: G* 1.4-62 % low (chi^2 15 to 3e6) and no warning from 51 % on; bound: p = 1e-3 of chi^2_2
    assert chi2(r) < 13.8, (level, r.G, chi2(r))
    rk, wk = caught(complex_modulus, t, h, F, 100.0, clipping="keep")
    assert ClippingWarning in categories(wk) and "biased" in str(wk[0].message)
    assert rk.clipped_fraction == pytest.approx(at_clip)


def test_issue_example_clipped_at_half_the_amplitude():
    # the issue: clipping at half the amplitude gave G' = 1.243 +- 0.0005 for a true 2, without a word
    rng = np.random.default_rng(3100)
    t, h, F0, sig = record(rng)
    A = np.abs(F0).max()
    F = np.clip(F0 + rng.normal(0, sig, t.size), -0.5 * A, 0.5 * A)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning in categories(w)
    assert abs(r.G_storage - 2.0) < 4 * r.G_storage_se and r.G_storage_se < 0.01


def test_heavily_clipped_errors_are_honest():
    # 67 % clipped (both extremes), 40 seeded records: the error falls within the 95 % ellipse as often as
    # for an unclipped record (measured 94 % of 150). Bound: what a true 95 % reaches with probability 0.999.
    within = []
    for seed in range(40):
        rng = np.random.default_rng(3200 + seed)
        t, h, F0, sig = record(rng, spc=30.0)
        A = np.abs(F0).max()
        F = np.clip(F0 + rng.normal(0, sig, t.size), -0.5 * A, 0.5 * A)
        with warnings.catch_warnings():
            # ClippingWarning each time; over 150 such records also 1.3 % NonstationaryWarning, 1 % TransientWarning
            warnings.simplefilter("ignore", AnalysisWarning)
            r = complex_modulus(t, h, F, 100.0)
        within.append(chi2(r) < 5.99)
    assert np.mean(within) >= scipy.stats.binom.ppf(1e-3, 40, 0.95) / 40, np.mean(within)


def test_clipped_drive_is_excluded_and_warned():
    rng = np.random.default_rng(3300)
    t, h, F0, sig = record(rng)
    F = F0 + rng.normal(0, sig, t.size)
    hn = h + rng.normal(0, 1e-11, t.size)
    hn = 2e-7 + np.clip(hn - 2e-7, -0.6e-9, 0.6e-9)  # 59 % of the drive samples clipped
    r, w = caught(complex_modulus, t, hn, F, 100.0)
    assert ClippingWarning in categories(w) and "drive is flat" in str(w[0].message)
    assert chi2(r) < 13.8, r.G


def test_record_clipped_beyond_measurement_is_refused():
    # 94 % clipped: 2.6 samples per cycle are left; e034d32 returned G* 87 % low without a word
    rng = np.random.default_rng(3400)
    t, h, F0, sig = record(rng)
    A = np.abs(F0).max()
    F = np.clip(F0 + rng.normal(0, sig, t.size), -0.1 * A, 0.1 * A)
    with pytest.raises(ValueError, match=r"force is flat at .* on 93\.\d % of the samples .* cannot be measured"):
        complex_modulus(t, h, F, 100.0)
    r, w = caught(complex_modulus, t, h, F, 100.0, clipping="keep")
    assert ClippingWarning in categories(w) and "biased" in str(w[0].message)
    assert r.clipped_fraction > 0.9


@pytest.mark.parametrize("snr", [100.0, 10.0])
def test_clipped_quantised_record_is_warned(snr):
    # a 12-bit ADC saturating at 0.8 of the amplitude; at snr 10 the clip is 2 noise SD below the peak and the
    # fit of the samples left hardly passes it (e034d32: no warning, chi^2 ~ 1000 over 60 seeds)
    rng = np.random.default_rng(3450)
    t, h, F0, sig = record(rng, snr=snr)
    A = np.abs(F0).max()
    q = 2.2 * A / 2**12
    F = np.round(np.clip(F0 + rng.normal(0, sig, t.size), -0.8 * A, 0.8 * A) / q) * q
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning in categories(w) and chi2(r) < 13.8, chi2(r)


def test_no_clipping_false_alarm_on_values_rounded_to_significant_digits():
    # text files: 3 significant digits, so the step near the peak (1e-11 N) is 10x the smallest one
    rng = np.random.default_rng(3460)
    t, h, F0, sig = record(rng, snr=1e3)
    F = np.array([float(f"{x:.3g}") for x in F0 + rng.normal(0, sig, t.size)])
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning not in categories(w) and r.clipped_fraction == 0.0


@pytest.mark.parametrize("digits", [2, 4])
def test_no_clipping_false_alarm_on_significant_digits_coarser_than_the_noise(digits):
    # the step at the peak (1e-10 N for 2 digits, 1e-12 N for 4) exceeds the noise (2.2e-13 N): the peak value
    # repeats. Measured with the step of all values, 2 digits gave 10 false alarms in 10 records, 4 digits 1 (seed
    # 9005: its values have no common step and passed for continuous-valued, whose plateaus are clipping)
    for seed in range(9000, 9010):
        rng = np.random.default_rng(seed)
        t, h, F0, sig = record(rng, snr=1e4, spc=rng.uniform(20, 200))
        F = np.array([float(f"{x:.{digits}g}") for x in F0 + rng.normal(0, sig, t.size)])
        r, w = caught(complex_modulus, t, h, F, 100.0)
        assert ClippingWarning not in categories(w) and r.clipped_fraction == 0.0, seed


@pytest.mark.parametrize("bits", [6, 8, 12])
@pytest.mark.parametrize("snr", [math.inf, 1e3, 30.0])
def test_no_clipping_false_alarm_on_quantised_records(bits, snr):
    # measured: 0 alarms in 960 unclipped records (6-16 bits or continuous, noise free to snr 10,
    # 8-400 samples per cycle, white or AR(1) noise, in the force or the drive)
    rng = np.random.default_rng(3500 + bits)
    t, h, F0, sig = record(rng, spc=100.0, snr=snr)
    q = 2.2 * np.abs(F0).max() / 2**bits
    F = np.round((F0 + (rng.normal(0, sig, t.size) if snr < math.inf else 0.0)) / q) * q
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning not in categories(w) and r.clipped_fraction == 0.0


def test_no_clipping_false_alarm_on_noise_free_samples_symmetric_about_the_peak():
    # 40 samples per cycle with the peak half-way between two samples: pairs of equal extreme samples
    f, spc = 100.0, 40
    t = (np.arange(20 * spc) + 0.5) / (spc * f)
    h = 2e-7 + 1e-9 * np.cos(2 * np.pi * f * t)
    F = -2e-9 * np.cos(2 * np.pi * f * t)
    r, w = caught(complex_modulus, t, h, F, f)
    assert not w and r.clipped_fraction == 0.0 and abs(r.G - 2) < 1e-9


# --------------------------------------------------------------------------
# Sign and channel slips (item 10): on e034d32 a flipped force gave G'' = -1 and swapped channels
# G' = 0.4, G'' = -0.2 without a word.
# --------------------------------------------------------------------------
def corrections(message):
    """The two G* the PassivityWarning offers: sign flipped (or piezo extension), channels swapped."""
    found = re.findall(r"G\* = (\S+) ([+-]) (\S+)i N/m", message)
    return [complex(float(a), float(c) * (1 if s == "+" else -1)) for a, s, c in found]


def clean(seed=3600, snr=100.0, G=G_TRUE):
    rng = np.random.default_rng(seed)
    t, h, F0, sig = record(rng, snr=snr, G=G)
    return t, h, F0 + rng.normal(0, sig, t.size)


@pytest.mark.parametrize("method", ["least_squares", "lockin"])
def test_flipped_force_sign_is_warned(method):
    t, h, F = clean()
    r, w = caught(complex_modulus, t, h, -F, 100.0, method=method)
    assert r.G_loss < 0 and PassivityWarning in categories(w)
    msg = str(w[-1].message)
    assert "sign is flipped" in msg
    assert abs(corrections(msg)[0] - G_TRUE) < 0.01  # the correction offered first: -G*


def test_swapped_drive_and_force_are_warned():
    t, h, F = clean()
    r, w = caught(complex_modulus, t, F, h, 100.0)
    assert abs(r.G - 1 / G_TRUE) < 0.01  # 0.4 - 0.2i, as in the issue
    assert PassivityWarning in categories(w)
    msg = str(w[-1].message)
    assert "swapped" in msg and abs(corrections(msg)[1] - G_TRUE) < 0.01  # the correction offered second: 1/G*


def test_piezo_extension_passed_as_apex_height_is_warned():
    t, h, F = clean()
    z = 3e-7 - h  # extension towards the wall
    _, w = caught(complex_modulus, t, z, F, 100.0)
    assert PassivityWarning in categories(w) and "piezo_extension" in str(w[-1].message)
    r, w = caught(complex_modulus, t, z, F, 100.0, drive_coordinate="piezo_extension", gap_offset=3e-7)
    assert not w and chi2(r) < 13.8


def test_noise_free_flipped_sign_is_warned():
    t, h, F = clean(snr=math.inf)
    _, w = caught(complex_modulus, t, h, -F, 100.0)
    assert PassivityWarning in categories(w) and "noise-free" in str(w[-1].message)
    assert corrections(str(w[-1].message))[0] == pytest.approx(G_TRUE, abs=1e-9)


def test_no_passivity_false_alarm_for_elastic_and_random_passive_contacts():
    # G'' = 0 exactly (elastic) with noise: the one-sided 3-SE test alarms in 0.13 % of records;
    # 3 or more alarms in 40 has probability 1e-5
    alarms = 0
    for seed in range(40):
        t, h, F = clean(seed=3700 + seed, snr=30.0, G=2.0 + 0j)
        _, w = caught(complex_modulus, t, h, F, 100.0)
        alarms += PassivityWarning in categories(w)
    assert alarms <= 2
    # noise free and elastic: G'' = 0 to rounding
    t, h, F = clean(snr=math.inf, G=-3.0 + 0j)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert not w and abs(r.G_loss) < 1e-9
    # random passive G* (G' of either sign, G'' > 0) under coloured noise: no alarm
    rng = np.random.default_rng(3800)
    for _ in range(10):
        t, h, F, f, G = recording(rng, kind="ar0.9", where="force", snr=10.0)
        _, w = caught(complex_modulus, t, h, F, f)
        assert PassivityWarning not in categories(w), G


def test_passive_false_skips_the_passivity_test_only():
    t, h, F = clean()
    r0, w0 = caught(complex_modulus, t, h, -F, 100.0)
    r1, w1 = caught(complex_modulus, t, h, -F, 100.0, passive=False)
    assert PassivityWarning in categories(w0) and PassivityWarning not in categories(w1)
    assert r1.G == r0.G and np.array_equal(r1.covariance, r0.covariance)
    with pytest.raises(TypeError, match="passive must be a bool; got 'yes'"):
        complex_modulus(t, h, F, 100.0, passive="yes")


# --------------------------------------------------------------------------
# Time stamps in ms where s are expected (item 10)
# --------------------------------------------------------------------------
def test_time_in_milliseconds_is_named_in_the_sampling_error():
    t, h, F = clean()
    with pytest.raises(ValueError, match=r"0\.0413 samples per cycle.*milliseconds.*41\.3 samples per cycle"):
        complex_modulus(1e3 * t, h, F, 100.0)

