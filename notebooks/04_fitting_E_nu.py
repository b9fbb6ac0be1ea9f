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
# # 4. Fitting E and nu to a G* table, and when the table can tell them apart
#
# `example_data/gstar_table.csv` is a G*(D, f) table as a dynamic-SFA measurement gives it: a sphere R = 10 um
# in a liquid of 0.1 Pa s above a 2 um coating bonded to a rigid base, 12 gaps at 100 Hz and 2 kHz, G' and G''
# with errors of 2 % of |G*|, the gaps recorded 1.5 nm short (truth: E = 0.5 MPa, nu = 0.4;
# `example_data/make_gstar_table.py`). We fit E, nu and the gap offset with lmfit
# (`afm_ehd.analysis.fitting`), read the identifiability analysis every fit carries, and see on the map of
# `docs/identifiability.md` and on three synthetic coatings why a thick or a thin coating gives only one
# combination of E and nu.

# %%
import json
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import afm_ehd as ae
from afm_ehd.analysis.fitting import GStarData, GStarModel, IdentifiabilityWarning, fit, guess_parameters
from afm_ehd.io.parameter_toml import read_parameters

ROOT = Path("..")
table = pd.read_csv(ROOT / "example_data" / "gstar_table.csv")
data = GStarData.from_frame(table)
fig, ax = plt.subplots(figsize=(6.4, 4), layout="constrained")
for i, (f, rows) in enumerate(table.groupby("frequency")):
    ax.errorbar(rows.gap * 1e9, rows.G_storage, rows.G_storage_se, fmt="o", ms=3, color=f"C{i}",
                label=f"G' at {f:g} Hz")
    ax.errorbar(rows.gap * 1e9, rows.G_loss, rows.G_loss_se, fmt="s", ms=3, mfc="none", color=f"C{i}",
                label=f"G'' at {f:g} Hz")
ax.set(xscale="log", yscale="log", xlabel="recorded gap $D$ [nm]", ylabel="$G'$, $G''$ [N/m]",
       title="the G* table to fit (bars: 1 SE)")
ax.legend(fontsize="small");

# %% [markdown]
# ## The fit
# The starting values, bounds and what is free come from the parameter file the command line uses,
# `example_data/gstar_params.toml` (thickness and viscosity known and fixed; E, nu, offset free).

# %%
file_params = read_parameters(ROOT / "example_data" / "gstar_params.toml")
for p in file_params.values():
    print(p)
model = GStarModel(radius=10e-6, wall="layer")
specs = {n: {"value": p.value, "vary": p.vary, **({"min": p.min} if np.isfinite(p.min) else {}),
             **({"max": p.max} if np.isfinite(p.max) else {})} for n, p in file_params.items()}
params = guess_parameters(data, model=model, vary=[n for n, p in file_params.items() if p.vary], values=specs)
result = fit(data, params, model=model)
print(result.fit_report(show_correl=True))

# %%
fig = result.plot(figsize=(10, 5.5))

# %%
truth = {"E": 0.5e6, "nu": 0.4, "offset": 1.5e-9}
for name, t in truth.items():
    v, s = result.values[name], result.stderr[name]
    print(f"{name:7s} fit {v:.4g} +- {s:.2g}   truth {t:.4g}   (fit - truth) / SE = {(v - t) / s:+.2f}")
print("correlation of E and nu:", round(result.correlations[("E", "nu")], 3))

# %% [markdown]
# E and nu are both determined here (statistical rank 3), though strongly anticorrelated: the report's
# `[[Identifiability]]` block shows that the best-determined combination is E* = E / (1 - nu^2), to 1.8 %.
# Why both? The coating, L = 2 um, is a few times the width of the pressure distribution `sqrt(2 R D)`
# (0.3-1.1 um over these gaps), where the bonded layer's compliance depends on E and nu separately.

# %% [markdown]
# ## Where the table sits on the identifiability map
# `benchmarks/identifiability_map.py` computed, for a similar setup (R = 10 um, 0.1 Pa s, E = 1 MPa,
# nu = 0.45, 10 gaps 5-50 nm at one frequency, 1 % errors), the standard error of nu a fit with E free would
# have, over the thickness `L / sqrt(2 R D)` and the frequency (`docs/identifiability.json`). The white
# markers place the shipped table (D = its geometric-mean gap).

# %%
saved = json.loads((ROOT / "docs" / "identifiability.json").read_text())
rows = pd.DataFrame(saved["rows"])
ratios, freqs = np.sort(rows.L_over_c.unique()), np.sort(rows.frequency.unique())
se_nu = rows.pivot(index="frequency", columns="L_over_c", values="se_nu").loc[freqs, ratios].to_numpy()
D_g = float(np.exp(np.mean(np.log(table.gap + 1.5e-9))))
here = 2e-6 / np.sqrt(2 * 10e-6 * D_g)
fig, ax = plt.subplots(figsize=(6.8, 4.6), layout="constrained")
X, Y = np.meshgrid(ratios, freqs)
pc = ax.pcolormesh(X, Y, np.log10(se_nu), shading="nearest", cmap="viridis")
cs = ax.contour(X, Y, se_nu, levels=[0.05], colors="r", linewidths=1.5)
ax.plot([], [], "r-", label="SE(nu) = 0.05: inside, E and nu separately")
ax.plot([here, here], [100, 2e3], "wo", ms=8, mec="k", label=f"this table: L / sqrt(2 R D) = {here:.2g}")
fig.colorbar(pc, ax=ax, label="log$_{10}$ SE($\\nu$) with E free")
ax.set(xscale="log", yscale="log", xlabel="coating thickness $L / \\sqrt{2 R D}$",
       ylabel="frequency $f$ [Hz]", title="how well a table of one frequency measures nu (map of docs/)")
ax.legend(fontsize="small", loc="lower left");

# %% [markdown]
# ## Three coatings, live
# The same gaps and frequencies above coatings 10 nm, 2 um and 50 um thick (E = 0.5 MPa, nu = 0.4, 2 % noise,
# no offset), each fitted with E and nu free. The thick coating behaves as a half-space and determines only
# E*; the thin one only the p-wave modulus M = E (1 - nu) / ((1 + nu)(1 - 2 nu)); the fit warns and names the
# combination (`result.combination()`), whose value matches the truth.

# %%
from afm_ehd.analysis.fitting import combination_value

gaps, fs = np.sort(table.gap.unique()) + 1.5e-9, [100.0, 2e3]
summary = []
for L in (10e-9, 2e-6, 50e-6):
    df = ae.linear_response(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(0.5e6, 0.4, L), gaps, fs)
    err = 0.02 * np.hypot(df.G_storage, df.G_loss)
    rng = np.random.default_rng(4)
    d = GStarData(df.gap, df.frequency, df.G_storage + err * rng.standard_normal(len(df)),
                  df.G_loss + err * rng.standard_normal(len(df)), err, err)
    p = guess_parameters(d, model=model, vary=("E", "nu"), values={"L": L, "viscosity": 0.1, "offset": 0.0,
                                                                   "nu": 0.3})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IdentifiabilityWarning)
        r = fit(d, p, model=model)
    name = r.identifiability.determined  # None: E and nu both determined, nothing to fall back on
    value, se = r.combination(name) if name else (r.values["E"], r.stderr["E"])
    summary.append({"L [um]": L * 1e6, "rank": r.identifiability.rank, "SE(nu)": r.stderr["nu"],
                    "determined": name or "E and nu", "value [Pa]": value, "SE [Pa]": se,
                    "truth [Pa]": combination_value(name or "E", 0.5e6, 0.4), "warnings": len(caught)})
summary = pd.DataFrame(summary)
summary

# %%
fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
ax.bar(range(3), summary["SE(nu)"].clip(upper=10), color=["tab:orange", "tab:green", "tab:blue"])
ax.axhline(0.05, color="r", lw=1, label="SE(nu) = 0.05")
ax.set(xticks=range(3), xticklabels=[f"L = {v:g} um\n{n} determined" for v, n in
                                     zip(summary["L [um]"], summary["determined"])],
       yscale="log", ylabel="standard error of $\\nu$ (E free)", title="thin, matched, thick coating")
ax.legend();

# %% [markdown]
# ## The same from the command line
# `afm-ehd fit` reads the table and the parameter file and writes the report (`-o report.txt`), the result
# (`-o fit.json`, for `load_fit`) and the figure (`--plot`). In a shell:
# `afm-ehd fit example_data/gstar_table.csv --params example_data/gstar_params.toml --radius 10e-6 --wall layer`.

# %%
import tempfile

from afm_ehd.analysis.fitting import load_fit
from afm_ehd.cli.main import main

with tempfile.TemporaryDirectory() as tmp:
    status = main(["fit", str(ROOT / "example_data" / "gstar_table.csv"), "--params",
                   str(ROOT / "example_data" / "gstar_params.toml"), "--radius", "10e-6", "--wall", "layer",
                   "-o", f"{tmp}/fit.json", "-q"])
    saved_fit = load_fit(f"{tmp}/fit.json")
print("exit status", status, "| E from the command line:", f"{saved_fit['params']['E'].value:.6g} Pa",
      "| in this notebook:", f"{result.values['E']:.6g} Pa")
