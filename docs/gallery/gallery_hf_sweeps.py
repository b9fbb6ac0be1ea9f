"""The paper's parametric high-frequency figures ('D', 'F_alpha_highamp', 'omga_DLVO') and its complex-plane
drawing 'G_zplane', run with afm_ehd; conventions and the ``check_*`` contract as in ``gallery_cases.py``.

Viscosity: the captions of 'D', 'F_alpha_highamp' and 'omga_DLVO' say
mu = 1 mPa s, the low-frequency captions' value; every other high-frequency
caption says 100 mPa s. We take 100 mPa s: the omga_DLVO caption is a copy
(it says "omega-hat = 1e3 Hz" for a sweep over omega-hat), its adhesion
remark is the one of 'F_vs_t' (100 mPa s), and the text reads figure 'D'
through the gap-insensitivity of G', G'' found at 100 mPa s (figure 'G').
:func:`check_gap_frequency_linear` shows what the caption's 1 mPa s gives.

Extremes are over the whole run from rest (the paper's "initial
quasi-transience and the latter quasi steady state"), as
:func:`gallery_cases.extremes`; the number of cycles is ours (the paper does
not give it).
"""
from __future__ import annotations

import functools
import math

import numpy as np

import afm_ehd as ae
from gallery_cases import DLVO, TWO_PI, _quiet_simulate, extremes
from gallery_hf import HF_FLUID, HF_PROBE, HF_WALL, _last_cycle_fit

HF_FREQS = (1.0, 10.0, 1e2, 1e3, 1e4, 1e5)                   # the paper's omega-hat [Hz]
HF_GAPS = (5e-9, 10e-9, 20e-9, 40e-9, 80e-9, 120e-9)         # D [m]: figure 'G''s range, which 'D' does not state
HF_AMPLITUDES = (1e-9, 2e-9, 5e-9, 10e-9, 20e-9, 35e-9)      # h0 [m], 1 ... 35 nm as in 'F_alpha_highamp'
CAPTION_FLUID = ae.Fluid(1e-3)                                # the 1 mPa s the three captions print


@functools.lru_cache(maxsize=None)
def _hf_run(gap, amplitude, frequency, forces_label, preset, cycles):
    """One oscillation from rest over the high-frequency layer; a run that leaves the model gives the
    exception's name (the paper: "adhesion-like behaviour")."""
    scene = ae.Scene(HF_PROBE, HF_FLUID, HF_WALL, ae.Oscillation(gap, amplitude, frequency, cycles=cycles),
                     DLVO[forces_label])
    try:
        return _quiet_simulate(scene, preset, samples=64)
    except ae.OutsideModelError as exc:
        return type(exc).__name__


def _completed(run, what):
    """A run that must complete (no DLVO, where the paper has results): its Result, or a clear error."""
    if isinstance(run, str):
        raise RuntimeError(f"{what} left the model ({run}); the paper has a result there")
    return run


def _peak(e):
    return max(e["F_rep"], e["F_att"])


def _spread(values):
    values = np.asarray(values, dtype=float)
    return float(values.max() / values.min())


# -- figure 'D': force and deflection against D / R, 1 Hz ... 100 kHz -------------------------------------------------
def _gap_frequency_numbers(peak, freqs, gaps):
    """The statements of figure 'D' on ``peak[f, D]`` (largest |F| [N]), shared by the time domain and
    the linear response."""
    out = {}
    lo, hi = min(f for f in freqs if f >= 10.0), max(freqs)
    growth = [peak[hi, d] / peak[lo, d] for d in gaps]
    out[f"growth of the force from {lo:g} Hz to {hi:g} Hz over the gaps (smallest, largest factor)"] = (
        float(min(growth)), float(max(growth)))
    if 1.0 in freqs and 10.0 in freqs:
        out["force at 10 Hz / at 1 Hz (smallest over the gaps)"] = float(min(peak[10.0, d] / peak[1.0, d]
                                                                                for d in gaps))
    spreads = {f: _spread([peak[f, d] for d in gaps]) for f in freqs}
    for f in freqs:
        out[f"{f:g} Hz: force max/min over the gaps"] = spreads[f]
    out["rigid wall: force max/min over the gaps"] = max(gaps) / min(gaps)
    hz = [f for f in freqs if f >= 10.0]
    out["the force flattens with frequency from 10 Hz up"] = all(spreads[a] > spreads[b] for a, b in zip(hz, hz[1:]))
    if 1e4 in freqs:
        out["10 kHz: force max/min over D <= 25 nm"] = _spread([peak[1e4, d] for d in gaps if d <= 25e-9])
    return out


def check_gap_frequency_linear(freqs=HF_FREQS, gaps=HF_GAPS, fluid=HF_FLUID, amplitude=1e-9) -> dict:
    """Figure 'D' in the small-amplitude limit: the force amplitude ``|G*| h0`` from ``linear_response``.

    With h0 = 1 nm the time domain's largest force is this amplitude to a few
    per cent (the settled cycle; start-up aside), so the frequency and gap
    trends of the figure can be checked without simulating. ``fluid``:
    ``HF_FLUID`` (100 mPa s, the gallery's reading) or ``CAPTION_FLUID``.
    """
    df = ae.linear_response(HF_PROBE, fluid, HF_WALL, list(gaps), list(freqs))
    peak = {(float(r.frequency), float(r.gap)): amplitude * math.hypot(r.G_storage, r.G_loss)
            for r in df.itertuples()}
    out = _gap_frequency_numbers(peak, freqs, gaps)
    out["_peak"] = peak
    return out


def check_gap_frequency_sweep(freqs=HF_FREQS, gaps=HF_GAPS, preset: str = "fast", cycles: float = 4) -> dict:
    """Figure 'D': largest repulsive and attractive force and axis deflection against D / R, 1 Hz - 100 kHz.

    R = 10 um, h0 = 1 nm, 1 um layer, E = 1 MPa, nu = 0.45, mu = 0.1 Pa s
    (see the module docstring), no DLVO, ``cycles`` cycles from rest. The
    paper: the force grows by two to three orders of magnitude from 10 Hz to
    100 kHz and is much smaller at 1 Hz; its repulsive and attractive extremes
    are close, closer at lower frequency, equal at 1 Hz; the curves flatten
    with frequency, nearly level at 100 kHz and below 25 nm at 10 kHz.
    """
    table = {(f, d): extremes(_completed(_hf_run(d, 1e-9, f, "no DLVO", preset, cycles), f"{f:g} Hz, D = {d:g} m"))
             for f in freqs for d in gaps}
    out = _gap_frequency_numbers({k: _peak(e) for k, e in table.items()}, freqs, gaps)
    asym = {f: max(abs(table[f, d]["F_rep"] / table[f, d]["F_att"] - 1.0) for d in gaps) for f in freqs}
    for f in freqs:
        out[f"{f:g} Hz: largest |max repulsive / max attractive F - 1| over the gaps"] = float(asym[f])
    out["repulsive and attractive extremes part with frequency"] = all(
        asym[a] < asym[b] for a, b in zip(freqs, freqs[1:]))
    out["_table"], out["_freqs"], out["_gaps"] = table, freqs, gaps
    return out


# -- figure 'F_alpha_highamp': against h0 / D at 1 kHz ---------------------------------------------------------------
def _settled_modulus(result, amplitude, frequency):
    """G* [N/m] of the last cycle: ``F = -(G' + i G'') h0 e^{i omega t}`` fitted by one harmonic."""
    phi, amp, _ = _last_cycle_fit(result.time, result.force, frequency)
    return -amp * complex(math.cos(phi), math.sin(phi)) / amplitude


def check_amplitude_sweep(amplitudes=HF_AMPLITUDES, preset: str = "fast", cycles: float = 8) -> dict:
    """Figure 'F_alpha_highamp': extremes against alpha = h0 / D (R = 10 um, D = 50 nm, 1 kHz, no DLVO).

    The paper: the largest repulsive and attractive forces stay close and
    grow with alpha; so do the deflection's, which however differ much from
    each other. Also the settled G* of each amplitude (figure 'G_zplane''s
    star).
    """
    runs = {h0: _completed(_hf_run(50e-9, h0, 1e3, "no DLVO", preset, cycles), f"1 kHz, h0 = {h0:g} m")
            for h0 in amplitudes}
    table = {h0: extremes(r) for h0, r in runs.items()}
    a = sorted(amplitudes)
    out = {
        "max repulsive and max attractive F grow with h0": all(
            table[x][k] < table[y][k] for k in ("F_rep", "F_att") for x, y in zip(a, a[1:])),
        "max repulsive / max attractive F over h0 (smallest, largest)": (
            min(table[x]["F_rep"] / table[x]["F_att"] for x in a), max(table[x]["F_rep"] / table[x]["F_att"]
                                                                          for x in a)),
        "max repulsive and max attractive w grow with h0": all(
            table[x][k] < table[y][k] for k in ("w_rep", "w_att") for x, y in zip(a, a[1:])),
        "max repulsive / max attractive w over h0 (smallest, largest)": (
            min(table[x]["w_rep"] / table[x]["w_att"] for x in a), max(table[x]["w_rep"] / table[x]["w_att"]
                                                                          for x in a)),
    }
    out["_table"], out["_amplitudes"] = table, tuple(a)
    out["_moduli"] = {h0: _settled_modulus(runs[h0], h0, 1e3) for h0 in a}
    return out


# -- figure 'omga_DLVO': against the frequency, with and without DLVO ----------------------------------------------
def check_frequency_dlvo_sweep(freqs=HF_FREQS, preset: str = "fast", cycles: float = 4) -> dict:
    """Figure 'omga_DLVO': extremes against omega-hat (R = 10 um, D = 50 nm, h0 = 35 nm), 0 / moderate / strong DLVO.

    The paper: the three force curves are close and merge as the frequency
    grows (DLVO small at 1 kHz, negligible at 10 and 100 kHz); the largest
    repulsive and attractive forces are close and about ten times the mean
    one; the deflection with strong and moderate DLVO are close and join the
    one without as the frequency grows; with frequency the mean and largest
    repulsive deflection grow, the largest attractive one falls sharply; no
    run without DLVO below 1 kHz ("adhesion-like behaviour").
    """
    runs = {(dl, f): _hf_run(50e-9, 35e-9, f, dl, preset, cycles) for dl in DLVO for f in freqs}
    failed = {k: r for k, r in runs.items() if isinstance(r, str)}
    table = {k: extremes(r) for k, r in runs.items() if not isinstance(r, str)}
    out = {"runs outside the model": sorted(f"{dl}, {f:g} Hz: {r}" for (dl, f), r in failed.items()) or "none"}
    bare = [f for f in freqs if ("no DLVO", f) in table]

    def change(dl, f, keys):  # DLVO's largest change of the extremes, over the largest of those without
        e, e0 = table[dl, f], table["no DLVO", f]
        ref = max(abs(e0[k]) for k in keys)
        return max(abs(e[k] - e0[k]) for k in keys) / ref

    for f in bare:
        out[f"{f:g} Hz: DLVO changes the force extremes by (largest, relative)"] = max(
            change(dl, f, ("F_rep", "F_att", "F_mean")) for dl in ("moderate DLVO", "strong DLVO")
            if (dl, f) in table)
        out[f"{f:g} Hz: DLVO changes the deflection extremes by (largest, relative)"] = max(
            change(dl, f, ("w_rep", "w_att", "w_mean")) for dl in ("moderate DLVO", "strong DLVO")
            if (dl, f) in table)
    fc = [out[f"{f:g} Hz: DLVO changes the force extremes by (largest, relative)"] for f in bare]
    out["DLVO's change of the force falls with frequency"] = all(a > b for a, b in zip(fc, fc[1:]))
    out["strong vs moderate DLVO: largest relative difference of the force extremes"] = max(
        max(abs(table["strong DLVO", f][k] - table["moderate DLVO", f][k]) for k in ("F_rep", "F_att"))
        / _peak(table["moderate DLVO", f]) for f in freqs if ("strong DLVO", f) in table and ("moderate DLVO", f) in table)
    out["strong vs moderate DLVO: largest relative difference of the deflection extremes"] = max(
        max(abs(table["strong DLVO", f][k] - table["moderate DLVO", f][k]) for k in ("w_rep", "w_att"))
        / max(table["moderate DLVO", f]["w_rep"], table["moderate DLVO", f]["w_att"])
        for f in freqs if ("strong DLVO", f) in table and ("moderate DLVO", f) in table)
    out["max repulsive / max attractive F (smallest, largest over all runs)"] = (
        min(e["F_rep"] / e["F_att"] for e in table.values()), max(e["F_rep"] / e["F_att"] for e in table.values()))
    out["|mean F| / max |F| (smallest, largest over all runs)"] = (
        min(abs(e["F_mean"]) / _peak(e) for e in table.values()),
        max(abs(e["F_mean"]) / _peak(e) for e in table.values()))
    high = [e for (dl, f), e in table.items() if f >= 1e3]  # where the paper has all three cases
    out["from 1 kHz up: max repulsive / max attractive F (smallest, largest)"] = (
        min(e["F_rep"] / e["F_att"] for e in high), max(e["F_rep"] / e["F_att"] for e in high))
    out["from 1 kHz up: |mean F| / max |F| (smallest, largest)"] = (
        min(abs(e["F_mean"]) / _peak(e) for e in high), max(abs(e["F_mean"]) / _peak(e) for e in high))
    grow, fall = True, []
    for dl in DLVO:
        have = [f for f in freqs if (dl, f) in table]
        for key in ("w_mean", "w_rep"):
            v = [table[dl, f][key] for f in have]
            grow = grow and all(a < b for a, b in zip(v, v[1:]))
        top = [f for f in have if f >= 1e3]
        fall.append(table[dl, top[0]]["w_att"] / table[dl, top[-1]]["w_att"])
        out[f"{dl}: max attractive w at {top[0]:g} Hz and {top[-1]:g} Hz [m]"] = (
            table[dl, top[0]]["w_att"], table[dl, top[-1]]["w_att"])
    out["mean and max repulsive w grow with frequency (every case)"] = grow
    out["max attractive w falls from 1 kHz to the top frequency by (smallest factor)"] = float(min(fall))
    out["_table"], out["_freqs"], out["_failed"] = table, freqs, failed
    return out


# -- figure 'G_zplane': G* in the complex plane ------------------------------------------------------------------
def check_complex_plane(freqs=HF_FREQS, gaps=None, amplitudes=HF_AMPLITUDES, preset: str = "fast") -> dict:
    """Figure 'G_zplane': G* = G' + i G'' over D = 5-120 nm for 1 Hz - 100 kHz, and the 1 kHz star.

    Linear response (R = 10 um, 1 um layer, E = 1 MPa, mu = 0.1 Pa s). The
    paper: 1 Hz on the imaginary axis (G' = 0); 10 Hz on it above ~30 nm;
    10 kHz stays put below ~25 nm; 100 kHz a single point; at 1 kHz, D = 50 nm,
    h0 = 1 ... 35 nm moves G* little against the curve's own extent.
    ``amplitudes`` (time-domain runs of :func:`check_amplitude_sweep`), or
    ``()`` for the linear response only.
    """
    gaps = np.geomspace(5e-9, 120e-9, 13) if gaps is None else np.asarray(gaps, dtype=float)
    df = ae.linear_response(HF_PROBE, HF_FLUID, HF_WALL, gaps, list(freqs))
    curves = {float(f): g.sort_values("gap") for f, g in df.groupby("frequency")}
    out = {}
    if 1.0 in curves:
        g = curves[1.0]
        ratio = (g.G_storage / g.G_loss).to_numpy()
        out["1 Hz: largest G' / G''"] = float(ratio.max())
        small = g.gap.to_numpy()[ratio < 0.01]
        out["1 Hz: G' / G'' < 0.01 from D [m]"] = float(small.min()) if small.size else math.inf
    if 10.0 in curves:
        g = curves[10.0]
        out["10 Hz: largest G' / G'' at D > 30 nm"] = float((g.G_storage / g.G_loss)[g.gap > 30e-9].max())
        out["10 Hz: largest G' / G'' at D < 10 nm"] = float((g.G_storage / g.G_loss)[g.gap < 10e-9].max())

    def travel(g):  # how far G* moves over the gaps, over its largest modulus
        z = g.G_storage.to_numpy() + 1j * g.G_loss.to_numpy()
        return float(np.max(np.abs(z[:, None] - z[None, :])) / np.max(np.abs(z)))

    for f, g in curves.items():
        out[f"{f:g} Hz: G* travel over all gaps / max |G*|"] = travel(g)
    if 1e4 in curves:
        out["10 kHz: G* travel over D <= 25 nm / max |G*|"] = travel(curves[1e4][curves[1e4].gap <= 25e-9])
    out["_curves"] = curves
    if amplitudes and 1e3 in curves:
        moduli = check_amplitude_sweep(amplitudes, preset)["_moduli"]
        lin = ae.linear_response(HF_PROBE, HF_FLUID, HF_WALL, [50e-9], [1e3]).iloc[0]
        g_lin = complex(lin.G_storage, lin.G_loss)
        z = curves[1e3].G_storage.to_numpy() + 1j * curves[1e3].G_loss.to_numpy()
        extent = float(np.max(np.abs(z[:, None] - z[None, :])))
        out["1 kHz, D = 50 nm: largest |G*(h0) - G*(linear)| over h0 = 1-35 nm / the 1 kHz curve's extent"] = float(
            max(abs(m - g_lin) for m in moduli.values()) / extent)
        out["1 kHz, D = 50 nm: largest |G*(h0) / G*(linear) - 1|"] = float(
            max(abs(m / g_lin - 1.0) for m in moduli.values()))
        out["_star"], out["_star_linear"] = moduli, g_lin
    return out
