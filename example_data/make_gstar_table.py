"""Regenerate example_data/gstar_table.csv (run from the project root).

A simulated dynamic-SFA G* table: sphere R = 10 um in a liquid of viscosity
0.1 Pa s near a 2 um coating (E = 0.5 MPa, nu = 0.4) bonded to a rigid base,
12 gaps 5..60 nm at 100 Hz and 2 kHz, with Gaussian errors of 2 % of |G*|
on G' and G'' (seed 12) and the gaps recorded 1.5 nm short of the truth.
"""
import numpy as np

import afm_ehd as ae

gaps = np.geomspace(5e-9, 60e-9, 12)
df = ae.linear_response(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(0.5e6, 0.4, 2e-6), gaps, [100.0, 2e3],
                        preset="accurate")
err = 0.02 * np.hypot(df.G_storage, df.G_loss)
rng = np.random.default_rng(12)
out = df[["gap", "frequency"]].copy()
out["gap"] -= 1.5e-9
out["G_storage"] = df.G_storage + err * rng.standard_normal(len(df))
out["G_loss"] = df.G_loss + err * rng.standard_normal(len(df))
out["G_storage_se"] = err
out["G_loss_se"] = err
out.to_csv("example_data/gstar_table.csv", index=False, float_format="%.10g")
print(len(out))
