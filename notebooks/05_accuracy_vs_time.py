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
# # 5. Accuracy against time, on a small case
#
# Every solver takes a `tolerance`: the relative error promised on the force and the axis deflection (and on
# G', G''). This notebook checks the promise live on a small two-way coupled case: it runs a ladder of
# tolerances, measures the error of each run against an over-resolved reference, and plots error against
# tolerance and against wall time. The full study over eight scenes is `benchmarks/convergence.py`
# (`docs/convergence.md`). Wall times depend on the machine and its load.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import afm_ehd as ae

probe, fluid, wall = ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticHalfSpace(1e6, 0.45)
scene = ae.Scene(probe, fluid, wall, ae.Oscillation(mean_gap=20e-9, amplitude=10e-9, frequency=100.0))
print(scene.describe())

# %% [markdown]
# ## Time domain
# The reference runs at the `accurate` preset (1e-5), a hundred times tighter than the tightest run of the
# ladder. Error = largest deviation of the force (and of
# the axis deflection) over the run, divided by its largest value: the measure the tolerance promises.

# %%
def timed(**kw):
    t0 = time.perf_counter()
    r = ae.simulate(scene, **kw)
    return r, time.perf_counter() - t0


reference, _ = timed(preset="accurate")
rows = []
for tol in [1e-1, 3e-2, 1e-2, 1e-3]:
    r, wall_time = timed(tolerance=tol)
    rows.append({"tolerance": tol,
                 "force error": np.max(np.abs(r.force - reference.force)) / np.max(np.abs(reference.force)),
                 "deflection error": np.max(np.abs(r.deflection - reference.deflection))
                 / np.max(np.abs(reference.deflection)),
                 "steps": r.stats.steps, "wall time [s]": wall_time})
ladder = pd.DataFrame(rows)
ladder

# %%
assert (ladder["force error"] <= ladder.tolerance).all() and (ladder["deflection error"] <= ladder.tolerance).all()

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
a.loglog(ladder.tolerance, ladder["force error"], "o-", label="force")
a.loglog(ladder.tolerance, ladder["deflection error"], "s-", label="axis deflection")
a.loglog(ladder.tolerance, ladder.tolerance, "k--", lw=0.8, label="error = tolerance")
a.set(xlabel="tolerance [-]", ylabel="relative error [-]", title="simulate: error against tolerance")
a.legend()
b.loglog(ladder["wall time [s]"], ladder["force error"], "o-")
for row in ladder.itertuples():
    b.annotate(f"{row.tolerance:g}", (row[5], row[2]), textcoords="offset points", xytext=(4, 4), fontsize="small")
b.set(xlabel="wall time [s]", ylabel="relative force error [-]", title="simulate: error against cost")

# %% [markdown]
# ## Frequency domain
# The same check for `linear_response` over a table of gaps and frequencies, with the error on G', G''
# measured over |G*| as promised.

# %%
gaps, freqs = np.geomspace(5e-9, 100e-9, 10), [10.0, 1e3, 1e5]
ref = ae.linear_response(probe, fluid, wall, gaps, freqs, tolerance=1e-6)
rows = []
for preset in ["fast", "default", "accurate"]:
    t0 = time.perf_counter()
    tab = ae.linear_response(probe, fluid, wall, gaps, freqs, preset=preset)
    elapsed = time.perf_counter() - t0
    mag = np.hypot(ref.G_storage, ref.G_loss)
    err = np.max(np.hypot(tab.G_storage - ref.G_storage, tab.G_loss - ref.G_loss) / mag)
    rows.append({"preset": preset, "tolerance": ae.solvers.accuracy.PRESETS[preset], "G* error": err,
                 "wall time [s]": elapsed})
pd.DataFrame(rows)
