# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 3. Force curves to force laws and DLVO parameters
#
# `example_data/force_curves/` holds three approach/retract curves of a colloidal probe (R = 2.5 um,
# k = 0.1 N/m) in 1 mM salt, recorded at piezo speeds of 2, 5 and 20 um/s, with baseline tilt, offsets and
# coloured noise; `truth.json` records how they were made. We turn each into a static force law F_s(D) with
# standard errors (baseline, zero of separation, model drag removed), check the laws against the truth and
# against each other, fit the DLVO model, and measure the drag itself from the speed series. The last cell
# does the same from the command line, `afm-ehd forcelaw`.

# %%
import json
import sys
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from afm_ehd.analysis.forcecurves import (DragModel, UnconstrainedParameterWarning, compare_segments, fit_dlvo,
                                          plot_force_separation, preprocess, remove_drag, static_law,
                                          velocity_series)
from afm_ehd.io import read_curves

FOLDER = Path("..") / "example_data" / "force_curves"
truth = json.loads((FOLDER / "truth.json").read_text())
files = sorted(p for p in FOLDER.iterdir() if p.suffix in (".h5", ".csv"))
curves = {c["file"]: read_curves(FOLDER / c["file"])[0] for c in truth["curves"]}
t = truth["curves"][0]["truth"]
print({k: t[k] for k in ("radius", "spring_constant", "viscosity", "hamaker", "potential", "debye_length", "core")})
print("noise:", truth["noise"], "seeds:", [c["seed"] for c in truth["curves"]])

# %% [markdown]
# ## Raw signal
# The instrument records the deflection in volts against the piezo (base) height. The approach (blue) and
# retract (red) differ far from the wall by the cantilever-body drag and sit on a tilted baseline.

# %%
fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
c = curves["curve_20um_per_s.csv"]
for seg, colour in (("approach", "tab:blue"), ("retract", "tab:red")):
    s = c.segment(seg)
    ax.plot(s["base_height"] * 1e6, s["deflection_voltage"], ".", ms=1, color=colour, label=seg)
ax.set(xlabel="base height $Z$ [um]", ylabel="deflection signal [V]", title="raw curve, 20 um/s")
ax.legend();

# %% [markdown]
# ## Preprocessing and drag removal
# `preprocess` converts volts to metres, fits the far-field baseline (degree 1, slope common to approach and
# retract, its own offset each) and finds the zero of separation from the constant-compliance region.
# `remove_drag` subtracts the lubrication drag of the measured trajectory, `-6 pi mu R^2 (dD/dt) / D`, with the
# no-slip planes 1 nm below the zero (the hard core of this sample): `gap_offset=1e-9`.

# %%
model = DragModel(viscosity=1e-3, gap_offset=1e-9)
processed = {name: remove_drag(preprocess(c), model) for name, c in curves.items()}
p = processed["curve_20um_per_s.csv"]
for step in p.history:
    print(step.name, {k: v for k, v in step.parameters.items() if isinstance(v, (int, float, str))})
fig, ax = plt.subplots(figsize=(6.4, 4), layout="constrained")
plot_force_separation(p, ax=ax)
ax.set(xlim=(-2, 80), ylim=(-1.5, 3), title="20 um/s: measured force (dots) and drag removed (lines)");

# %% [markdown]
# ## Static laws against the truth
# The drag grows with speed, so the measured forces at three speeds differ; after drag removal they should
# all lie on the one static law. The black line is the true DLVO force at the true gap (separation + 1 nm).

# %%
sys.path.insert(0, str(Path("..") / "tests"))
from reference_curves import Truth  # noqa: E402  (the independent model the data were made with)

true_law = Truth().static_force
laws = {name: static_law(p, "approach") for name, p in processed.items()}
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained", sharey=True)
for i, (name, p) in enumerate(processed.items()):
    a = p.segment("approach")
    ax1.plot(a["separation"] * 1e9, a["force_corrected"] * 1e9, "-", lw=0.8, color=f"C{i}", label=name)
    law = laws[name]
    ax2.fill_between(law.separation * 1e9, (law.force - 2 * law.force_se) * 1e9,
                     (law.force + 2 * law.force_se) * 1e9, color=f"C{i}", alpha=0.25, lw=0)
    ax2.plot(law.separation * 1e9, law.force * 1e9, "-", lw=0.6, color=f"C{i}", label=name)
D = np.linspace(1e-9, 80e-9, 300)
for ax in (ax1, ax2):
    ax.plot(D * 1e9, true_law(D + 1e-9) * 1e9, "k-", lw=1.2, label="truth")
    ax.set(xlim=(0, 80), ylim=(-0.5, 2.5), xlabel="separation $D$ [nm]")
    ax.legend(fontsize="small")
ax1.set(ylabel="force [nN] (repulsive > 0)", title="approach, baseline removed (drag included)")
ax2.set(title="static law $F_s(D)$, drag removed (bands: 2 SE)");

# %%
for name, law in laws.items():
    m = (law.separation > 3e-9) & (law.separation < 100e-9)
    z = (law.force[m] - true_law(law.separation[m] + 1e-9)) / law.force_se[m]
    print(f"{name}: truth within 2 SE at {np.mean(np.abs(z) < 2):.0%} of {m.sum()} separations (3-100 nm)")

# %% [markdown]
# ## Approach against retract
# After drag removal any difference between approach and retract is not hydrodynamic (adhesion, coating
# relaxation, a wrong drag model). These curves have none: the chi-square over 5 nm bins stays below the number
# of bins (the bin errors keep the shared, systematic part in full, so they are if anything generous).

# %%
p = processed["curve_5um_per_s.h5"]
h = compare_segments(static_law(p, "approach"), static_law(p, "retract"), width=5e-9)
print(f"chi2 = {h.chi2:.1f} over {h.dof} bins; significant: {h.significant}; largest |difference| "
      f"{h.max_difference * 1e12:.1f} pN")
fig, ax = plt.subplots(figsize=(6.4, 3.4), layout="constrained")
ax.errorbar(h.separation * 1e9, h.difference * 1e12, 2 * h.difference_se * 1e12, fmt=".", ms=3)
ax.axhline(0, color="k", lw=0.5)
ax.set(xlabel="separation $D$ [nm]", ylabel="$F_{approach} - F_{retract}$ [pN]",
       title="hysteresis after drag removal, 5 um/s (bars: 2 SE)");

# %% [markdown]
# ## DLVO fit
# `fit_dlvo` fits the Hamaker constant `A`, the surface potential `psi`, the Debye length and a separation offset
# (the zero relative to the planes of the DLVO law, truth 1 nm) over D = 2-200 nm, with errors inflated for
# the coloured noise and the errors shared by all samples. A parameter the data cannot pin gets an
# `UnconstrainedParameterWarning`; the potential and the offset trade off strongly. Like every fit of the
# package it returns a `FitResult` (`values`, `stderr`, `table()`, `fit_report()`, `warnings`).

# %%
rows = []
fits = {}
for name, law in laws.items():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnconstrainedParameterWarning)
        fit = fits[name] = fit_dlvo(law, separation_range=(2e-9, 200e-9))
    v, s = fit.values, fit.stderr
    rows.append((name, v["A"], s["A"], v["psi"], s["psi"], v["debye_length"],
                 s["debye_length"], v["offset"], s["offset"], len(caught)))
true_values = {"A": t["hamaker"], "psi": t["potential"], "debye_length": t["debye_length"],
               "offset": t["core"]}
print(f"{'curve':<24s} {'A [1e-21 J]':>16s} {'psi [mV]':>14s} {'lambda [nm]':>16s} {'offset [nm]':>14s} warnings")
for r in rows:
    print(f"{r[0]:<24s} {r[1] / 1e-21:7.2f} +- {r[2] / 1e-21:5.2f} {r[3] * 1e3:6.2f} +- {r[4] * 1e3:4.2f} "
          f"{r[5] * 1e9:7.3f} +- {r[6] * 1e9:5.3f} {r[7] * 1e9:5.2f} +- {r[8] * 1e9:4.2f} {r[9]}")
print(f"{'truth':<24s} {t['hamaker'] / 1e-21:7.2f} {'':8s} {t['potential'] * 1e3:6.2f} {'':7s} "
      f"{t['debye_length'] * 1e9:7.3f} {'':8s} {t['core'] * 1e9:5.2f}")
for k, truth_value in true_values.items():
    zs = [(f.values[k] - truth_value) / f.stderr[k] for f in fits.values()]
    print(f"{k}: (fit - truth) / SE = {', '.join(f'{z:+.1f}' for z in zs)}")

# %%
fig, ax = plt.subplots(figsize=(6.4, 4), layout="constrained")
for i, (name, law) in enumerate(laws.items()):
    ok = law.force > 0
    ax.semilogy(law.separation[ok] * 1e9, law.force[ok] * 1e9, ".", ms=1.5, color=f"C{i}", alpha=0.5, label=name)
    Dfit = D[D >= 2e-9]  # over the fitted range only: below it a fitted offset can put the gap below zero
    ax.semilogy(Dfit * 1e9, np.clip(fits[name].predict(Dfit), 1e-15, None) * 1e9, "-", color=f"C{i}", lw=1)
ax.semilogy(D * 1e9, np.clip(true_law(D + 1e-9), 1e-15, None) * 1e9, "k--", lw=1, label="truth")
ax.set(xlim=(0, 80), ylim=(1e-3, 5), xlabel="separation $D$ [nm]", ylabel="static force $F_s$ [nN]",
       title="double-layer repulsion: data (dots), DLVO fits (lines)")
ax.legend(fontsize="small");

# %% [markdown]
# ## The drag, measured: a velocity series
# With curves at three speeds the static force needs no drag model: at each separation the force is regressed
# on the tip velocity dD/dt. The intercept is F_s(D); the slope gives the effective viscosity and a slip
# length b (an effective-gap shift of 2 b; the 1 nm offset of these planes would read as b = 0.5 nm). Three
# speeds pin the viscosity to about 10 %; the slip length's standard error of a few nm says it is not resolved.
# The measured slopes sit a little below the lubrication line at large D: the baseline fit has removed the
# far-field drag (proportional to the speed) from each curve, which lowers every slope by about the same
# amount; the viscosity fit subtracts that part too.

# %%
series = velocity_series([preprocess(c) for c in curves.values()], width=2e-9, separation_range=(4e-9, 100e-9))
print(f"speeds {np.round(series.speeds * 1e6, 2)} um/s; viscosity {series.viscosity * 1e3:.3f} +- "
      f"{series.viscosity_se * 1e3:.3f} mPa s (truth {t['viscosity'] * 1e3:g}); slip length "
      f"{series.slip_length * 1e9:.2f} +- {series.slip_length_se * 1e9:.2f} nm")
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8), layout="constrained")
st = series.static
ax1.errorbar(st.separation * 1e9, st.force * 1e9, 2 * st.force_se * 1e9, fmt=".", ms=3, label="intercept $F_s$")
ax1.plot(D * 1e9, true_law(D + 1e-9) * 1e9, "k-", lw=1, label="truth")
ax1.set(xlim=(0, 80), ylim=(-0.3, 1.5), xlabel="separation $D$ [nm]", ylabel="static force $F_s$ [nN]",
        title="static law without a drag model (bars: 2 SE)")
ax1.legend()
ax2.errorbar(st.separation * 1e9, -series.slope, series.slope_se, fmt=".", ms=3, label="measured (bars: 1 SE)")
R = t["radius"]
ax2.plot(D * 1e9, 6 * np.pi * t["viscosity"] * R ** 2 / (D + 1e-9), "k-", lw=1,
         label="$6\\pi\\mu R^2 / (D + 1\\,\\mathrm{nm})$")
ax2.set(xscale="log", yscale="log", ylim=(1e-7, 1e-4), xlabel="separation $D$ [nm]", ylabel="drag coefficient $-dF/d\\dot D$ [N s/m]",
        title="drag coefficient from the speed series")
ax2.legend();

# %% [markdown]
# ## The same from the command line
# `afm-ehd forcelaw` runs the preprocessing and drag removal on every curve of a folder and writes the laws to
# HDF5; `afm_ehd.io.read_force_laws` reads them back exactly, so the fit of a law read from the file is the
# fit above. (In a shell: `afm-ehd forcelaw example_data/force_curves -o laws.h5 --gap-offset 1e-9 --plot`.)

# %%
import tempfile

from afm_ehd.cli.main import main
from afm_ehd.io import read_force_laws

with tempfile.TemporaryDirectory() as tmp:
    status = main(["forcelaw", str(FOLDER), "-o", f"{tmp}/laws.h5", "--gap-offset", "1e-9", "--segment",
                   "approach", "-q"])
    from_file = read_force_laws(f"{tmp}/laws.h5")
print("exit status", status, "-", len(from_file), "laws")
for law in from_file:
    name = law.curve.split("[")[0]
    again = fit_dlvo(law, separation_range=(2e-9, 200e-9), warn=False)
    print(name, "same force as above:", np.array_equal(law.force, laws[name].force),
          "| same Debye length:", again.values["debye_length"] == fits[name].values["debye_length"])
