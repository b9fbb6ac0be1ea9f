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
# # 9. Microrheology of a real JPK map: G'(f), G''(f) in pascals
#
# A JPK microrheology force map of a soft sample
# (`tests/data/pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map`, from PyFMReader's test files,
# licence in `tests/data/LICENSE-pyfmreader`): 4 x 4 curves, each an approach to a force setpoint, a 0.5 s
# pause, six sinusoidal base modulations of 15 nm at 300, 3, 100, 30, 1 and 10 Hz, and a retract. The probe
# is a four-sided pyramid (half-angle 35 degrees, as in PyFMRheo's example for this map). We read the map,
# look at one curve's modulations, turn every segment into G* in Pa, build the master curve, fit a power law,
# map the working indentation, and compare the contact stiffness with PyFMRheo's on the same file. Method
# and the comparison in full: `docs/microrheology.md`.

# %%
import json
import math
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from afm_ehd.analysis.microrheology import (Indenter, NegativeStorageWarning, analyse_map, fit_spectrum,
                                            master_curve, plot_master, spectrum)
from afm_ehd.io import read_curves
from afm_ehd.io.jpk_modulation import modulation_segments

DATA = Path("..") / "tests" / "data"
fmap = read_curves(DATA / "pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map")
curve = fmap[0]
print(fmap)
print(f"spring constant {curve.metadata.spring_constant:.4g} N/m, sensitivity {curve.metadata.sensitivity:.4g} m/V")
for m in modulation_segments(curve):
    print(f"segment {m.segment}: {m.frequency:g} Hz, amplitude {m.amplitude * 1e9:.1f} nm, "
          f"{m.duration:.3g} s, {m.samples.stop - m.samples.start} samples")

# %% [markdown]
# ## One curve
#
# Base height and deflection over the whole curve, and two of the modulations. During the pause the base
# moves on into the sample at constant force (creep); the modulations ride on that working point.

# %%
frame = curve.to_dataframe()
fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
axes[0].plot(frame["time"], frame["base_height"] * 1e6, lw=0.6)
axes[0].set(xlabel="time [s]", ylabel="base height [um]", title="whole curve")
ax2 = axes[0].twinx()
ax2.plot(frame["time"], frame["deflection"] * 1e9, lw=0.4, color="C1")
ax2.set_ylabel("deflection [nm]", color="C1")
for ax, m in zip(axes[1:], [modulation_segments(curve)[i] for i in (4, 0)]):
    seg = frame.iloc[m.samples]
    t = seg["time"] - seg["time"].iloc[0]
    ax.plot(t, (seg["base_height"] - seg["base_height"].mean()) * 1e9, lw=0.7, label="base height")
    ax.plot(t, (seg["deflection"] - seg["deflection"].mean()) * 1e9, lw=0.7, label="deflection")
    ax.set(xlabel="time in segment [s]", ylabel="[nm] about the mean", title=f"{m.frequency:g} Hz")
    ax.legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## Every segment to G*
#
# `analyse_map` runs the package's estimator on each segment (complex contact stiffness k* = F*/delta* with
# its covariance), takes the working indentation from the approach's contact point and the modulations' base
# height, and converts k* to E* and G* for the pyramid (Alcaraz et al. 2003). No hard reference was recorded
# with this map, so the piezo lag stays uncorrected: at 300 Hz G' comes out below zero, and the package says
# so (`NegativeStorageWarning`, also kept in the table's `warnings` column).

# %%
probe = Indenter("pyramid", half_angle=math.radians(35.0))
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    table = analyse_map(fmap, probe, poisson_ratio=0.5)
negative = [w for w in caught if issubclass(w.category, NegativeStorageWarning)]
print(f"{len(table.frame)} segments; {len(negative)} NegativeStorageWarnings, e.g.\n  {negative[0].message}")
table.frame[["curve", "frequency", "G_storage", "G_storage_se", "G_loss", "G_loss_se", "indentation"]].head(6)

# %% [markdown]
# ## Master curve and a power-law fit
#
# The curves' moduli averaged per frequency, with the larger of the spread's and the measurement's standard
# error (`spectrum(..., "max")`). The power law (structural damping) is fitted below 300 Hz, where the lag
# is small.

# %%
master = master_curve(table, "G")
below = master[master["frequency"] < 300.0]
fit = fit_spectrum(spectrum(below, "G", "max"), "power_law")
print(f"power law below 300 Hz: E0 = {fit.values['E0']:.3g} +- {fit.stderr['E0']:.2g} Pa, "
      f"alpha = {fit.values['alpha']:.3g} +- {fit.stderr['alpha']:.2g}, reduced chi-square {fit.redchi:.3g}")
ax = plot_master(master, "G", fits=[fit])
ax.set_title("master curve of 16 curves (300 Hz: uncorrected piezo lag)")

# %% [markdown]
# A reduced chi-square of ~16 says one power law does not describe this spectrum: G' is nearly flat while G''
# grows faster than G' above 10 Hz, as a cell's does where a viscous (Newtonian) term adds to the structural
# damping; neither the power law nor the Zener law registered in `analysis.fitting` has that term, so read E0
# and alpha as a summary, not a material law.
#
# ## Working indentation on the map
#
# For a pyramid G* scales as 1/delta_0, so the working indentation matters as much as the stiffness. Most
# curves of this map rise slowly over 1-1.5 um before the steep part; the contact point at the start of that
# rise gives the deeper indentations here.

# %%
per_curve = table.frame.drop_duplicates("curve")
grid = fmap.grid(per_curve["indentation"].to_numpy() * 1e6)
fig, ax = plt.subplots(figsize=(4.2, 3.6))
im = ax.imshow(grid, origin="lower", cmap="viridis")
fig.colorbar(im, ax=ax, label="working indentation [um]")
ax.set(xlabel="x index", ylabel="y index", title="delta_0 per curve")

# %% [markdown]
# ## Against PyFMRheo on the same file
#
# PyFMRheo 0.1.3 (its transfer function: FFT of force and indentation at the drive frequency, after a
# rolling-average detrend) was run on this map by `benchmarks/against_pyfmrheo.py --peer`; its numbers ship in
# `tests/data`. The differences of the contact stiffness, in this package's standard errors:

# %%
peer = json.loads((DATA / "pyfmrheo-0.1.3_map-data-2021.11.05-17.37.44.432.json").read_text())
z_real, z_imag, freq = [], [], []
index = table.frame["curve"].str.extract(r"\[(\d+)\]$", expand=False).astype(int)
for c in peer["curves"]:
    mine = table.frame[index == c["curve"]]
    for r in c["stiffness"]:
        o = mine[mine["frequency"] == r["frequency"]].iloc[0]
        z_real.append((r["stiffness_real"] - o["k_storage"]) / o["k_storage_se"])
        z_imag.append((r["stiffness_imag"] - o["k_loss"]) / o["k_loss_se"])
        freq.append(r["frequency"])
fig, ax = plt.subplots(figsize=(6, 3.6))
ax.semilogx(freq, z_real, "o", ms=4, label="k'")
ax.semilogx(np.array(freq) * 1.08, z_imag, "s", ms=4, label="k''")
ax.axhspan(-2, 2, color="0.9")
ax.set(xlabel="frequency [Hz]", ylabel="(PyFMRheo - afm_ehd) / SE", title="contact stiffness, 96 segments")
ax.legend()
print(f"largest |z| {max(np.abs(z_real).max(), np.abs(z_imag).max()):.2f}; "
      f"median |z| {np.median(np.abs(np.r_[z_real, z_imag])):.2f}")
