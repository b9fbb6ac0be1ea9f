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
# # 1. A tour of the forward model
#
# A rigid sphere moves through a liquid near a soft coating. `afm_ehd` computes the lubrication pressure in
# the gap, the van der Waals and double-layer pressures, and the coating's elastic deflection, coupled both
# ways. This notebook builds scenes, reads what the package will compute for them, simulates two of them in
# time and computes a complex stiffness in the frequency domain. SI units throughout; the model is described
# in `docs/model.md`.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import afm_ehd as ae
from afm_ehd.io.scene_toml import read_scene

SCENES = Path("..") / "example_data" / "scenes"

# %% [markdown]
# ## A scene and its description
# A scene is a probe, a liquid, a wall, a motion and (optionally) surface forces. `describe()` reports the
# dimensionless groups, an estimate of the elastic coupling, and what will be computed.

# %%
scene = ae.Scene(
    probe=ae.Sphere(radius=1e-3),                                   # m
    fluid=ae.Fluid(viscosity=1e-3),                                 # Pa s
    wall=ae.ElasticLayer(youngs_modulus=17.5e6, poisson_ratio=0.45, thickness=5e-6),
    motion=ae.Oscillation(mean_gap=50e-9, amplitude=45e-9, frequency=1.0),
    surface_forces=(ae.VanDerWaals(hamaker=1e-20), ae.DoubleLayer(potential=0.1, concentration=1e-3)),
)
print(scene.describe())

# %% [markdown]
# ## The paper's scenes, side by side
# `example_data/scenes/` holds the paper's parameter sets as TOML files. The coupling estimate says which of
# them need the two-way coupled solution and which are one-way (the deflection does not change the pressure).

# %%
rows = []
for path in sorted(SCENES.glob("*.toml")):
    d = read_scene(path).describe()
    rows.append({"scene": path.stem, "motion": read_scene(path).motion.name, "coupling": d.coupling,
                 "w/D_min": d.groups.get("w/D_min", (np.nan,))[0],
                 "script-L": d.groups.get("script-L = L/sqrt(RD)", (np.nan,))[0]})
pd.DataFrame(rows).set_index("scene")

# %% [markdown]
# ## Simulating in time
# The representative oscillation, at the `fast` preset (relative error 1e-2 on force and deflection). The
# panels show the pressure components and the deflection on the axis, and the force against gap with the
# approach and retract branches marked.

# %%
result = ae.simulate(scene, preset="fast")
print(result)
result.plot()

# %% [markdown]
# ## What the soft wall changes
# The same motion near a rigid wall. On the soft coating the repulsive double-layer pressure pushes the
# wall away, the gap stays wider, and the peak force falls.

# %%
rigid = ae.simulate(ae.Scene(scene.probe, scene.fluid, ae.RigidWall(), scene.motion, scene.surface_forces),
                    preset="fast")
fig, ax = plt.subplots(figsize=(6.4, 4))
ax.plot(rigid.time, rigid.force * 1e6, label="rigid wall")
ax.plot(result.time, result.force * 1e6, label="5 um layer, E = 17.5 MPa")
ax.set(xlabel="time $t$ [s]", ylabel=r"force $F$ [$\mu$N]", title="force on the sphere, one cycle")
ax.legend()
print(f"peak force: rigid {rigid.force.max():.3g} N, soft {result.force.max():.3g} N")

# %% [markdown]
# ## Small oscillations: the complex stiffness
# For an amplitude much smaller than the gap, `linear_response` solves the linearised problem in the
# frequency domain: `F = -(G' + i G'') h0 e^{i omega t}`. Near a rigid wall `G'' = 6 pi mu R^2 omega / D`
# and `G' = 0`; the soft wall moves stiffness from `G''` to `G'` as the gap closes.

# %%
hf = read_scene(SCENES / "high_frequency.toml")
gaps = np.geomspace(3e-9, 300e-9, 30)
table = ae.linear_response(hf.probe, hf.fluid, hf.wall, gaps, [1e3])
fig, ax = plt.subplots(figsize=(6.4, 4))
ax.loglog(table.gap * 1e9, table.G_storage, "o-", ms=3, label="$G'$")
ax.loglog(table.gap * 1e9, table.G_loss, "s-", ms=3, label="$G''$")
ax.loglog(table.gap * 1e9, table.G_loss_rigid, "k--", label="$G''$ rigid wall")
ax.set(xlabel="gap $D$ [nm]", ylabel="stiffness [N/m]", title="1 um layer, E = 1 MPa, 1 kHz")
ax.legend()
