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
# # 7. A folder of force curves to a map of DLVO parameters, on dask
#
# A force map is a folder (or a file) of many approach/retract curves, one per grid cell. Here we make an
# 8 x 8 map with the independent synthetic model of the test suite (`tests/reference_curves.py`: R = 2.5 um,
# k = 0.1 N/m, 5 um/s in 1 mM salt, white plus coloured noise, a new noise seed per curve), with the surface
# potential 30 mV inside a disk and 40 mV outside, and one cell at 60 mV where the double layer holds the
# probe off the hard wall, so that curve cannot be zeroed. Each curve is one file, as an instrument's export
# would be. `force_map_tasks` makes one task per curve (preprocess, drag removal, static force law, DLVO
# fit), `run_batch` runs them on a dask LocalCluster (serially without dask), storing each result as it
# finishes, and the store gives a table and maps.

# %%
import sys
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, str(Path("..") / "tests"))
from reference_curves import Truth, noisy_curve  # the independent synthetic model

from afm_ehd.batch import BatchStore, force_map_tasks, map_grid, plot_map, run_batch
from afm_ehd.io import write_curves

N = 8
FAILING = (6, 1)                    # the cell at 60 mV


def true_potential(ix, iy):
    if (ix, iy) == FAILING:
        return 0.06
    c = (N - 1) / 2
    return 0.03 if (ix - c) ** 2 + (iy - c) ** 2 <= (N / 4) ** 2 else 0.04


work = Path(tempfile.mkdtemp(prefix="afm_ehd_map_"))
folder = work / "curves"
folder.mkdir()
for i in range(N * N):
    ix, iy = i % N, i // N
    curve, _ = noisy_curve(Truth(potential=true_potential(ix, iy)), seed=i)
    write_curves([curve.with_metadata(grid_index=(ix, iy), position=(ix * 1e-6, iy * 1e-6), index=i)],
                 folder / f"cell_{iy:02d}_{ix:02d}.h5")
print(len(list(folder.iterdir())), "curve files in", folder.name, "- one of them:", sorted(folder.iterdir())[0].name)

# %% [markdown]
# ## One task per curve, run on a LocalCluster
# The options are those of the analysis functions: the drag model (water, 1 nm slip-free gap offset of the
# hard wall), the fitted range. Without a `client`, `run_batch` starts a LocalCluster with one single-threaded
# worker per core if dask.distributed is installed (`pip install "afm_ehd[parallel]"`), prints its dashboard
# link, and shuts it down at the end; the workers read the files themselves.

# %%
tasks = force_map_tasks(folder, "dlvo_fit", drag={"viscosity": 1e-3, "gap_offset": 1e-9},
                        fit={"separation_range": (2e-9, 200e-9)})
store = work / "map_fit.h5"
t0 = time.perf_counter()
summary = run_batch(tasks, store, n_workers=2, progress=False)
print(summary)
print(f"{time.perf_counter() - t0:.1f} s including the cluster's start")

# %% [markdown]
# The failed curve is stored with its error; the batch went on. Run the same call again and nothing is
# recomputed: a batch killed half way (Ctrl-C, a lost node, the end of a job's time) resumes the same way.

# %%
again = run_batch(tasks, store, parallel=False, progress=False)
print(again)
assert (again.skipped, again.ok, again.failed) == (len(tasks), 0, 0)

# %% [markdown]
# ## The table
# One row per curve: its file and grid cell, the fitted parameters under their fit names (`psi` the potential,
# `A` the Hamaker constant) with their standard errors (SI units),
# the fit's warnings, the contact point and the noise found in preprocessing, and how long the task took.

# %%
with BatchStore.open(store) as st:
    table = st.table()
cols = ["grid_x", "grid_y", "status", "psi", "psi_se", "A", "debye_length", "redchi", "fit_warnings"]
print(table[cols].sort_values(["grid_y", "grid_x"]).head(10).to_string(index=False))
table.drop(columns=["key"]).to_csv(work / "map_fit.csv", index=False)
for _, row in table[table.status == "failed"].iterrows():
    print(f"failed: {row['name']}: {row.error_type}: {row.error_message[:110]}...")

# %% [markdown]
# `fit_warnings` counts the warnings of each fit; `store.load(key)` gives a task's full result, here the static
# force law and the DLVO fit's summary (a `FitSummary`: values, standard errors, correlations), with the
# warnings' text.

# %%
with BatchStore.open(store) as st:
    law, fit = st.load(tasks[1].key)
print(f"{tasks[1].label}: {law.separation.size} points of the static law; potential "
      f"{fit.values['psi'] * 1e3:.1f} +- {fit.stderr['psi'] * 1e3:.1f} mV")
for w in fit.warnings:
    print("  warning:", w[:150])

# %% [markdown]
# ## The maps
# `map_grid` puts a column on the grid (failed cells masked) and `plot_map` draws it, failed cells grey and
# crossed. The disk of lower potential stands out of the single-curve noise; the standard errors say how
# far each cell can be trusted.

# %%
fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 3.8), layout="constrained")
plot_map(table, "psi", scale=1e-3, unit="mV", ax=a1)
a1.set_title("fitted surface potential")
plot_map(table, "psi_se", scale=1e-3, unit="mV", ax=a2, cmap="magma")
a2.set_title("its standard error")
plot_map(table, "debye_length", scale=1e-9, unit="nm", ax=a3, cmap="cividis")
a3.set_title("fitted Debye length (true 10 nm)");

# %% [markdown]
# ## Against the truth
# The pulls (fit - truth) / SE of the potential should scatter like a standard normal if the error bars are
# honest: about 95 % within 2.

# %%
psi, se = map_grid(table, "psi"), map_grid(table, "psi_se")
truth = np.array([[true_potential(ix, iy) for ix in range(N)] for iy in range(N)])
pull = ((psi - truth) / se).compressed()
print(f"{pull.size} fitted cells: |pull| < 2 in {np.mean(np.abs(pull) < 2):.0%}, "
      f"mean {pull.mean():+.2f}, SD {pull.std(ddof=1):.2f}")
fig, ax = plt.subplots(figsize=(5, 3.2), layout="constrained")
ax.hist(pull, bins=np.linspace(-4, 4, 17), color="tab:blue", alpha=0.7, label="cells")
x = np.linspace(-4, 4, 200)
ax.plot(x, pull.size * 0.5 * np.exp(-x ** 2 / 2) / np.sqrt(2 * np.pi), "k", label="standard normal")
ax.set(xlabel="(fitted - true potential) / SE", ylabel="cells")
ax.legend();
assert np.mean(np.abs(pull) < 2) > 0.8

# %% [markdown]
# On a real cluster pass its client: `run_batch(tasks, "/shared/map_fit.h5", client=Client("tcp://..."))`
# (the curve files and the store on a file system the workers see); see the README's "Batches on many cores"
# for the settings and the expected scaling.
