"""Issue 13: G', G'' from real recordings -- honest errors under coloured noise, no silent bias,
defects D1/D2, segmenter, batch table, instrument coordinates, plots."""

from __future__ import annotations

import math
import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from afm_ehd.analysis import (AnalysisWarning, ClippingWarning, DriftWarning, FrequencyMismatchWarning,
                              HarmonicsWarning, TransientWarning, complex_modulus, find_segments,
                              modulus_table, plot_ellipse, plot_modulus, segment_table)
from modulus_noise import coverage, noise, recording


def record(rng, *, cycles=20.0, spc=41.3, f=100.0, snr=100.0, G=2 + 1j):
    n = int(round(cycles * spc))
    t = 0.01 + np.arange(n) / (spc * f)
    e = np.exp(2j * np.pi * f * t)
    hh = 1e-9 * np.exp(0.4j)
    h = 2e-7 + (hh * e).real
    F0 = (-G * hh * e).real
    return t, e, hh, h, F0, abs(G * hh) / snr


def se(r):
    return math.hypot(r.G_storage_se, r.G_loss_se)


def quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fn(*a, **k)


def caught(fn, *a, **k):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = fn(*a, **k)
    return r, [x.category for x in w if issubclass(x.category, AnalysisWarning)]


# --------------------------------------------------------------------------
# Honest errors under coloured noise (seeded; bounds from the binomial law)
# --------------------------------------------------------------------------
def _lowest_coverage_passing(n, p_true, tail=1e-3):
    """Smallest within-2-SE fraction a correct SE (true coverage p_true) reaches with prob 1 - tail."""
    return scipy.stats.binom.ppf(tail, n, p_true) / n


@pytest.mark.parametrize("kind, where", [("white", "force"), ("ar0.9", "force"), ("randomwalk", "force"),
                                         ("ar0.9", "drive")])
def test_coverage_under_coloured_noise(kind, where):
    n = 80
    z, _ = coverage(kind, where, n, seed=1300 + ["white", "ar0.9", "randomwalk"].index(kind))
    within2 = (z <= 2).mean(axis=0)
    # Measured with 300 trials: 88-96 % within 2 SE.  The bound (0.75) is what
    # a true coverage of 0.88 reaches with probability 0.999; the white-noise
    # SE of the old code (34-56 % under AR(1)) passes it with p < 1e-3, and
    # its RMS error / SE of 1.4-4.2 fails the RMS bound.
    bound = _lowest_coverage_passing(n, 0.88)
    assert (within2 >= bound).all(), (kind, where, within2, bound)
    assert scipy.stats.binom.sf(bound * n - 1, n, 0.56) < 1e-3
    rms = np.sqrt((z**2).mean(axis=0))
    assert (rms < 1.35).all(), rms  # measured 0.95-1.2


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["white", "ar0.9", "ar0.99", "1/f", "randomwalk"])
@pytest.mark.parametrize("where", ["force", "drive"])
def test_coverage_under_coloured_noise_300(kind, where):
    n = 300
    z, _ = coverage(kind, where, n, seed=1400)
    within2 = (z <= 2).mean(axis=0)
    assert (within2 >= _lowest_coverage_passing(n, 0.88)).all(), within2


def test_whiteness_test_chooses_white_on_white_and_coloured_on_ar1():
    _, white = coverage("white", "force", 80, seed=1500)
    _, ar = coverage("ar0.9", "force", 80, seed=1501)
    # Level 1 %: expect 0.8 of 80 white trials flagged; ar(0.9): measured 99 % flagged.
    assert sum(m == "white" for m in white) >= 76
    assert sum(m == "local_psd" for m in ar) >= 76


def test_estimated_frequency_uncertainty_is_folded_in():
    rng = np.random.default_rng(5)
    t, h, F, f, G = recording(rng, kind="white", where="force", cycles=10)
    h = h + rng.normal(0, 1e-10, h.size)  # noisy drive: frequency uncertain
    given = quiet(complex_modulus, t, h, F, f)
    est = quiet(complex_modulus, t, h, F)
    assert est.frequency_source == "estimated" and est.frequency_se > 0
    # G* hardly depends on the frequency (both phases rotate together) but
    # the folded variance is never smaller than the conditional one.
    assert est.G_storage_se >= 0.5 * given.G_storage_se


# --------------------------------------------------------------------------
# No silent bias: each case is handled or warned about (fails on the old code)
# --------------------------------------------------------------------------
def test_quadratic_drift_order_chosen_from_data():
    rng = np.random.default_rng(20)
    t, e, hh, h, F0, sig = record(rng, cycles=3.3, snr=300)
    s = (t - t[0]) / (t[-1] - t[0])
    F = F0 + 3.0 * abs(2 * hh) * s**2 + rng.normal(0, sig, t.size)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert r.force_fit.drift_order >= 2 and abs(r.G - (2 + 1j)) < 3 * se(r)
    r1, w1 = caught(complex_modulus, t, h, F, 100.0, drift_order=1)
    assert abs(r1.G - (2 + 1j)) > 20 * abs(r.G - (2 + 1j))  # the old default: 8 % off
    assert DriftWarning in w1


def test_unmodelled_harmonics_chosen_from_data():
    rng = np.random.default_rng(21)
    t, e, hh, h, F0, sig = record(rng, cycles=5.3, snr=1e4)
    Fh = (-(2 + 1j) * hh * e).real
    F = F0 + 0.2 * (Fh * 0 + ((-(2 + 1j) * hh) * e**4).real) + 0.1 * ((-(2 + 1j) * hh) * e**5).real
    F = F + rng.normal(0, sig, t.size)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert r.force_fit.n_harmonics >= 5 and abs(r.G - (2 + 1j)) < 3 * se(r)
    r3, w3 = caught(complex_modulus, t, h, F, 100.0, n_harmonics=3)
    assert HarmonicsWarning in w3


def test_clipped_force_is_excluded_and_warned():
    rng = np.random.default_rng(22)
    t, e, hh, h, F0, sig = record(rng, snr=100)
    F = np.clip(F0 + rng.normal(0, sig, t.size), -0.9 * abs(2.0 * hh) * math.sqrt(5) / 2, 2e-9)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning in w and r.clipped_fraction > 0.05
    assert abs(r.G - (2 + 1j)) < 3 * se(r)
    rk, wk = caught(complex_modulus, t, h, F, 100.0, clipping="keep")
    assert ClippingWarning in wk and abs(rk.G - (2 + 1j)) > 10 * se(rk)


def test_no_clipping_false_alarm_on_quantised_data():
    rng = np.random.default_rng(23)
    t, e, hh, h, F0, sig = record(rng, spc=400, snr=1e3)
    q = abs(2.2e-9) / 2048  # 12-bit ADC: plateaus of several samples at the peaks
    F = np.round((F0 + rng.normal(0, sig, t.size)) / q) * q
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert ClippingWarning not in w and r.clipped_fraction == 0.0


def test_frequency_one_percent_off_is_warned():
    rng = np.random.default_rng(24)
    t, e, hh, h, F0, sig = record(rng, snr=100)
    F = F0 + rng.normal(0, sig, t.size)
    _, w = caught(complex_modulus, t, h, F, 101.0)
    assert FrequencyMismatchWarning in w
    _, w0 = caught(complex_modulus, t, h, F, 100.0)
    assert not w0


def test_modulus_transient_missed_per_cycle_is_caught_by_settling_test():
    rng = np.random.default_rng(25)
    t, e, hh, h, F0, sig = record(rng, snr=10)
    G = 2 + 1j
    F = (-G * (1 + 0.5 * np.exp(-(t - t[0]) * 100.0 / 3)) * hh * e).real + rng.normal(0, sig, t.size)
    r, w = caught(complex_modulus, t, h, F, 100.0)
    assert TransientWarning in w and abs(r.G - G) > 2 * se(r)
    rd, wd = caught(complex_modulus, t, h, F, 100.0, discard_transient=True)
    assert rd.cycles_dropped > 0
    # remaining bias below the final SE: the mean error over 12 records
    errs, ses = [], []
    for _ in range(12):
        F = (-G * (1 + 0.5 * np.exp(-(t - t[0]) * 100.0 / 3)) * hh * e).real + rng.normal(0, sig, t.size)
        rd, _ = caught(complex_modulus, t, h, F, 100.0, discard_transient=True)
        errs.append(rd.G - G)
        ses.append(se(rd))
    assert abs(np.mean(errs)) < np.mean(ses)


def test_decaying_offset_transient_leaves_no_bias():
    rng = np.random.default_rng(26)
    t, e, hh, h, F0, sig = record(rng, snr=100)
    F = F0 + 2 * abs(2 * hh) * np.exp(-(t - t[0]) * 100.0 / 3) + rng.normal(0, sig, t.size)
    r, _ = caught(complex_modulus, t, h, F, 100.0, discard_transient=True)
    assert abs(r.G - (2 + 1j)) < 3 * se(r)


def test_no_warnings_on_clean_white_noise_records():
    rng = np.random.default_rng(27)
    warned = 0
    for _ in range(20):
        t, h, F, f, G = recording(rng, kind="white", where="force")
        _, w = caught(complex_modulus, t, h, F, f)
        warned += bool(w)
    assert warned <= 2  # false-alarm rates: 1 % (settling) + 0.1 % each (others)


# --------------------------------------------------------------------------
# Defects
# --------------------------------------------------------------------------
def test_D1_eight_samples_per_cycle_with_rounding_accepted():
    t = np.arange(80) / 80.0  # 1 s at 80 Hz sampling, f = 10 Hz: 7.9999999999999964 computed
    h = 1e-7 + 1e-9 * np.cos(2 * np.pi * 10 * t)
    F = -3.0 * (h - 1e-7)
    r = complex_modulus(t, h, F, 10.0, n_harmonics=1, drift_order=0)
    assert r.G_storage == pytest.approx(3.0, rel=1e-10)


def test_D2_dropout_does_not_break_the_transient_analysis():
    rng = np.random.default_rng(28)
    t, e, hh, h, F0, sig = record(rng, snr=100)
    cyc = (t - t[0]) * 100.0
    keep = ~((cyc > 5.2) & (cyc < 5.35))
    r = complex_modulus(t[keep], h[keep], (F0 + rng.normal(0, sig, t.size))[keep], 100.0,
                        discard_transient=False)
    assert abs(r.G - (2 + 1j)) < 3 * se(r)


# --------------------------------------------------------------------------
# Segmenter and batch table
# --------------------------------------------------------------------------
def long_recording(rng):
    f, spc = 50.0, 40.0
    parts, t0 = [], 0.0
    gaps = [30e-9, 60e-9, 120e-9]
    for k, D in enumerate(gaps):
        n = int(12 * spc)
        t = t0 + np.arange(n) / (spc * f)
        h = D + 1e-9 * np.cos(2 * np.pi * f * t)
        F = -(1e-9 / D) * 1e-9 * np.cos(2 * np.pi * f * t + 0.6) * 40
        parts.append((t, h, F))
        t0 = t[-1] + 1 / (spc * f)
        if k < 2:  # pause: the drive rests while the gap steps
            n = int(3 * spc)
            tp = t0 + np.arange(n) / (spc * f)
            parts.append((tp, np.full(n, D) + np.linspace(0, gaps[k + 1] - D, n), np.zeros(n)))
            t0 = tp[-1] + 1 / (spc * f)
    t, h, F = (np.concatenate(x) for x in zip(*parts))
    F = F + rng.normal(0, 1e-13, t.size)
    F[700:706] = np.nan  # dropout inside the second segment
    return t, h, F, f, gaps


def test_segmenter_splits_steps_pauses_and_keeps_dropouts():
    rng = np.random.default_rng(29)
    t, h, F, f, gaps = long_recording(rng)
    segs = find_segments(t, h, F, f)
    assert len(segs) == 3
    for s, D in zip(segs, gaps):
        assert s.mean_drive == pytest.approx(D, rel=1e-3)
        assert s.cycles >= 10
    table = quiet(segment_table, t, h, F, f)
    assert list(table["segment"]) == [0, 1, 2]
    assert table["mean_gap"].to_numpy() == pytest.approx(gaps, rel=1e-3)
    assert (table["t_start"] < table["t_stop"]).all()
    G_expected = np.array([40e-9 / D * np.exp(0.6j) for D in gaps])
    assert table["G_storage"].to_numpy() == pytest.approx(G_expected.real, rel=1e-3)
    assert table["G_loss"].to_numpy() == pytest.approx(G_expected.imag, rel=1e-3)


def test_modulus_table_groupby_errors_and_carried_frequency():
    rng = np.random.default_rng(30)
    frames = []
    for run in range(3):
        t, h, F, f, G = recording(rng, kind="white", where="force")
        frames.append(pd.DataFrame({"run": run, "time": t * 0 + np.arange(t.size) / (40 * 137.0),
                                    "apex_height": 2e-7 + 1e-9 * np.cos(2 * np.pi * 137.0 * np.arange(
                                        t.size) / (40 * 137.0)), "force": 0.0}))
        frames[-1]["force"] = -2.0 * (frames[-1]["apex_height"] - 2e-7)
    df = pd.concat(frames, ignore_index=True)
    df.loc[df["run"] == 1, "force"] = np.nan  # one recording fails
    df.attrs["frequency"] = 137.0
    with pytest.raises(ValueError, match="recording 1"):
        modulus_table(df.groupby("run"), key_name="run")
    skipped = modulus_table(df.groupby("run"), key_name="run", errors="skip")
    assert list(skipped["run"]) == [0, 2]
    assert (skipped["frequency_source"] == "metadata").all()
    assert skipped["G_storage"].to_numpy() == pytest.approx(2.0, rel=1e-9)
    recorded = modulus_table(df.groupby("run"), key_name="run", errors="record")
    assert list(recorded["run"]) == [0, 1, 2]
    assert "nan" in recorded.loc[1, "error"].lower() and recorded.loc[0, "error"] == ""
    with pytest.raises(ValueError, match="errors"):
        modulus_table(df.groupby("run"), errors="ignore")


def test_result_like_object_frequency_is_used():
    class Motion:
        frequency = 137.0

    class Scene:
        motion = Motion()

    class Rec:
        scene = Scene()
        time = np.arange(400) / (40 * 137.0)
        apex_height = 2e-7 + 1e-9 * np.cos(2 * np.pi * 137.0 * time)
        force = -2.0 * (apex_height - 2e-7)

    r = complex_modulus(Rec())
    assert r.frequency == 137.0 and r.frequency_source == "metadata" and not r.frequency_estimated


# --------------------------------------------------------------------------
# Instrument coordinates and missing samples
# --------------------------------------------------------------------------
def test_instrument_coordinates_give_the_same_modulus():
    rng = np.random.default_rng(31)
    t, h, F, f, G = recording(rng, kind="white", where="force", snr=1e3)
    ref = quiet(complex_modulus, t, h, F, f, drift_order=1, n_harmonics=1)
    k, invols = 0.5, 80e-9
    volts = F / k / invols
    z = 250e-9 - h  # piezo extension towards the wall
    ext = quiet(complex_modulus, t, z, F, f, drive_coordinate="piezo_extension", gap_offset=250e-9,
                drift_order=1, n_harmonics=1)
    assert ext.G == pytest.approx(ref.G, rel=1e-12) and ext.mean_gap == pytest.approx(ref.mean_gap, rel=1e-12)
    defl = quiet(complex_modulus, t, h, volts, f, spring_constant=k, invols=invols, drift_order=1, n_harmonics=1)
    assert defl.G == pytest.approx(ref.G, rel=1e-12)
    base = h - F / k  # the apex is one deflection above the cantilever base
    bh = quiet(complex_modulus, t, base, volts, f, drive_coordinate="base_height", spring_constant=k,
               invols=invols, drift_order=1, n_harmonics=1)
    assert bh.G == pytest.approx(ref.G, rel=1e-9)
    with pytest.raises(ValueError, match="spring_constant"):
        complex_modulus(t, h, F, f, invols=invols)
    with pytest.raises(ValueError, match="drive_coordinate"):
        complex_modulus(t, h, F, f, drive_coordinate="height")


def test_nan_policy():
    rng = np.random.default_rng(32)
    t, h, F, f, G = recording(rng, kind="white", where="force", snr=100)
    F = F.copy()
    F[[10, 11, 500]] = np.nan
    with pytest.raises(ValueError, match="nan"):
        complex_modulus(t, h, F, f)
    r = quiet(complex_modulus, t, h, F, f, nan_policy="omit")
    assert r.samples_omitted == 3 and abs(r.G - G) < 4 * se(r)
    with pytest.raises(ValueError, match="nan_policy"):
        complex_modulus(t, h, F, f, nan_policy="drop")


# --------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------
def _overlap(labels, renderer):
    boxes = [lab.get_window_extent(renderer) for lab in labels if lab.get_visible() and lab.get_text()]
    return any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:])


@pytest.mark.parametrize("gaps", [np.geomspace(20e-9, 40e-9, 6), np.geomspace(5e-9, 500e-9, 12)])
def test_plot_modulus_nm_frequency_and_tidy_ticks(gaps, tmp_path):
    table = pd.DataFrame({"mean_gap": gaps, "G_storage": 1e-9 / gaps, "G_loss": 3e-9 / gaps,
                          "G_storage_se": 1e-11 / gaps, "G_loss_se": 1e-11 / gaps, "frequency": 137.0})
    fig = plot_modulus(table)
    ax = fig.axes[0]
    assert "[nm]" in ax.get_xlabel() and "137 Hz" in ax.get_title()
    assert ax.get_xlim()[0] > 1 and ax.get_xlim()[1] < 1e4  # nm, not m
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    fig.savefig(tmp_path / "m.png")
    r = canvas.get_renderer()
    for axis in (ax.xaxis, ax.yaxis):
        assert not _overlap(axis.get_ticklabels(which="both"), r)
    two = pd.concat([table, table.assign(frequency=1e3, G_loss=table["G_loss"] * 3)], ignore_index=True)
    labels = plot_modulus(two).axes[0].get_legend_handles_labels()[1]
    assert any("1000 Hz" in lab for lab in labels) and any("137 Hz" in lab for lab in labels)


def test_plot_ellipse_draws_discarded_cycles_apart(tmp_path):
    rng = np.random.default_rng(33)
    t, e, hh, h, F0, sig = record(rng, snr=10)
    F = (-(2 + 1j) * (1 + 0.5 * np.exp(-(t - t[0]) * 100.0 / 3)) * hh * e).real + rng.normal(0, sig, t.size)
    fig = quiet(plot_ellipse, t, h, F, frequency=100.0, discard_transient=True)
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert any("discarded" in lab for lab in labels) and len(ax.lines) == 3
    assert "100 Hz" in ax.get_title() and "[nm]" in ax.get_xlabel()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    fig.savefig(tmp_path / "e.png")
    for axis in (ax.xaxis, ax.yaxis):
        assert not _overlap(axis.get_ticklabels(), canvas.get_renderer())
