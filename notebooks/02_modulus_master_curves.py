# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 2. G', G'' from recordings to master curves
#
# `example_data/recordings/` holds 18 oscillation recordings (drive `apex_height` [m] and `force` [N]
# against `time` [s]) at six gaps and three frequencies, near an elastic half-space, with drift, harmonics
# and coloured noise; `truth.json` records how they were made. Here we fit G' and G'' to each, compare them
# with the truth, and collapse them onto the master curves of Leroy & Charlaix: `G'/G''_rigid` and
# `G''/G''_rigid` against `D/D_c`, where `D_c` is the gap at which `G' = G''`.

# %%
import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import afm_ehd as ae
from afm_ehd.analysis import modulus_table

FOLDER = Path("..") / "example_data" / "recordings"
truth = json.loads((FOLDER / "truth.json").read_text())
model = truth["model"]
print(truth["description"])
print("noise model:", truth["noise"], "seed:", truth["seed"])

# %% [markdown]
# ## One row per recording
# `modulus_table` fits every recording (harmonic least squares with drift and harmonics; the frequency is
# estimated from the drive).

# %%
recordings = {f["file"]: pd.read_csv(FOLDER / f["file"], comment="#") for f in truth["files"]}
table = modulus_table(recordings, key_name="file")
true = pd.DataFrame(truth["files"])
table = table.merge(true[["file", "G_storage", "G_loss"]], on="file", suffixes=("", "_true"))
table["error"] = np.hypot(table.G_storage - table.G_storage_true, table.G_loss - table.G_loss_true) / np.hypot(
    table.G_storage_true, table.G_loss_true)
table[["file", "mean_gap", "frequency", "G_storage", "G_storage_se", "G_loss", "G_loss_se", "error"]]

# %% [markdown]
# The fits are within 1 % of the truth. The noise is coloured (AR(1), coefficient 0.8), so the scatter is
# about three times the reported standard errors, which assume white noise.

# %%
fig, ax = plt.subplots(figsize=(6.4, 4))
table["f_nominal"] = true.frequency.values  # the estimated frequency differs from the nominal one in the 5th digit
for i, (f, rows) in enumerate(table.groupby("f_nominal")):
    ax.errorbar(rows.mean_gap * 1e9, rows.G_storage, rows.G_storage_se, fmt="o", color=f"C{i}",
                label=f"$G'$, {f:g} Hz")
    ax.errorbar(rows.mean_gap * 1e9, rows.G_loss, rows.G_loss_se, fmt="s", mfc="none", color=f"C{i}",
                label=f"$G''$, {f:g} Hz")
    ax.plot(rows.mean_gap * 1e9, rows.G_storage_true, "-", color=f"C{i}", lw=0.8)
    ax.plot(rows.mean_gap * 1e9, rows.G_loss_true, "--", color=f"C{i}", lw=0.8)
ax.set(xscale="log", yscale="log", xlabel="mean gap $D$ [nm]", ylabel="stiffness [N/m]",
       title="fitted (markers) and true (lines) $G'$, $G''$")
ax.legend(fontsize="small", ncols=3)

# %% [markdown]
# ## Master curves
# `D_c` follows from the model for the same wall at each frequency. Dividing by the rigid-wall damping
# `G''_rigid = 6 pi mu R^2 omega / D` and the gap by `D_c` puts every frequency on one pair of curves.

# %%
probe, fluid = ae.Sphere(model["radius_m"]), ae.Fluid(model["viscosity_Pa_s"])
wall = ae.ElasticHalfSpace(model["youngs_modulus_Pa"], model["poisson_ratio"])
d_c = {f: ae.characteristic_distance(probe, fluid, wall, f, bracket=(1e-9, 1e-6)) for f in sorted(set(true.frequency))}
print({f"{f:g} Hz": f"{d * 1e9:.1f} nm" for f, d in d_c.items()})

measured = pd.DataFrame({"gap": table.mean_gap, "frequency": table.f_nominal, "G_storage": table.G_storage,
                         "G_loss": table.G_loss})
measured["G_loss_rigid"] = 6 * np.pi * fluid.viscosity * probe.radius**2 * 2 * np.pi * measured.frequency / measured.gap
curves = pd.concat([ae.master_curves(rows, d_c[f]) for f, rows in measured.groupby("frequency")])

theory = ae.master_curves(ae.linear_response(probe, fluid, wall, np.geomspace(0.03, 5, 50) * d_c[1e3], [1e3]),
                          d_c[1e3])
fig, ax = plt.subplots(figsize=(6.4, 4))
ax.loglog(theory.gap_over_Dc, theory.storage_ratio, "k-", lw=1, label="model $G'/G''_{rigid}$")
ax.loglog(theory.gap_over_Dc, theory.loss_ratio, "k--", lw=1, label="model $G''/G''_{rigid}$")
for i, (f, rows) in enumerate(curves.groupby("frequency")):
    ax.loglog(rows.gap_over_Dc, rows.storage_ratio, "o", color=f"C{i}", label=f"$G'$ fitted, {f:g} Hz")
    ax.loglog(rows.gap_over_Dc, rows.loss_ratio, "s", mfc="none", color=f"C{i}", label=f"$G''$ fitted, {f:g} Hz")
ax.set(xlabel="$D / D_c$ [-]", ylabel=r"$G / G''_{rigid}$ [-]", title="master curves, elastic half-space")
ax.legend(fontsize="small", ncols=2)
