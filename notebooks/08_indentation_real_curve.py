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
# # 8. Indentation of a real soft sample: E, contact point and adhesion
#
# A JPK force curve on a soft sample (`tests/data/fmt-jpk-fd_spot3-0192.jpk-force`, from afmformats' test data,
# licence in `tests/data/LICENSE-afmformats`): 2000 approach and 2000 retract samples, no hard contact. We turn
# it into force against tip position, estimate the contact point three ways, fit Hertz (paraboloid, R = 10 um,
# nu = 0.5) with the contact point free, compare a few indentation windows and laws, read the adhesion off the
# retract, and do the same from the command line, `afm-ehd indent`. Sign conventions and the comparison with
# nanite: `docs/indentation.md`.

# %%
import subprocess
import sys
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from afm_ehd.analysis.indentation import (adhesion, estimate_contact_point, fit_indentation, force_indentation,
                                          indentation_data)
from afm_ehd.io import read_curves

PATH = Path("..") / "tests" / "data" / "fmt-jpk-fd_spot3-0192.jpk-force"
curve = read_curves(PATH)[0]
print(curve)
print("spring constant", curve.metadata.spring_constant, "N/m")

# %% [markdown]
# ## Force against tip position, and where contact begins
#
# The tip sits at x = Z + d (base height plus deflection); the estimators look for where the force leaves its
# baseline. `piecewise` fits a straight baseline plus (x_c - x)^(3/2) over the whole approach.

# %%
data = indentation_data(curve)
est = {m: estimate_contact_point(data, m) for m in ("piecewise", "deviation", "gradient")}
for m, e in est.items():
    print(f"{m:10s} contact point {e.contact_point:.6e} m, baseline noise {e.noise:.3g} N")

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(data.tip_position * 1e6, data.force * 1e9, ".", ms=1.5, color="0.5", label="approach")
for (m, e), c in zip(est.items(), ("C3", "C0", "C2")):
    ax.axvline(e.contact_point * 1e6, color=c, lw=1, label=m)
ax.set_xlabel("tip position x [um]")
ax.set_ylabel("force [nN]")
ax.set_xlim(17.5, 18.5)
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# ## Hertz fit with the contact point free
#
# `fit_indentation` goes through `afm_ehd.analysis.fitting.fit` (lmfit) and returns its `FitResult`: E and the
# contact point come with standard errors. nanite 4.2.3's `hertz_para` on the same curve, radius, nu and range
# gives E = 14739 +/- 67 Pa and a contact point of 1.802932e-05 m (`tests/test_indentation_real.py`).

# %%
res = fit_indentation(curve, "hertz", radius=10e-6, nu=0.5)
print(res.fit_report(show_correl=False))
res.plot();

# %% [markdown]
# ## Windows and laws
#
# Hertz is the small-indentation law; fitting shallower windows (in indentation about the estimated contact
# point) shows whether E depends on depth. The exact sphere and a 10 um bonded layer (Dimitriadis) for comparison.

# %%
rows = []
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for hi in (0.1e-6, 0.2e-6, 0.4e-6, None):
        r = fit_indentation(curve, radius=10e-6, fit_range=None if hi is None else (-3e-6, hi))
        rows.append(("hertz", "whole" if hi is None else f"< {hi * 1e6:.1f} um", r))
    rows.append(("sneddon_sphere", "whole", fit_indentation(curve, "sneddon_sphere", radius=10e-6)))
    rows.append(("dimitriadis 10 um", "whole", fit_indentation(curve, "dimitriadis", radius=10e-6,
                                                              thickness=10e-6)))
for law, window, r in rows:
    print(f"{law:18s} {window:10s} E = {r.values['E']:8.1f} +/- {r.stderr['E']:5.1f} Pa, "
          f"contact point {r.values['contact_point']:.6e} m, reduced chi-square {r.redchi:.2f}")

delta, F = force_indentation(curve, res.values["contact_point"], baseline=res.values["baseline"])
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(delta * 1e6, F * 1e9, ".", ms=1.5, color="0.5", label="data")
d = np.linspace(0, delta.max(), 200)
from afm_ehd.physics.indentation import HertzParaboloid  # noqa: E402

ax.plot(d * 1e6, HertzParaboloid(10e-6, res.values["E"]).force(d) * 1e9, "C3", label="Hertz fit")
ax.set_xlim(-0.5, None)
ax.set_xlabel("indentation [um]")
ax.set_ylabel("force - baseline [nN]")
ax.legend()
plt.show()

# %% [markdown]
# ## Adhesion on the retract

# %%
ad = adhesion(curve)
print(f"pull-off force {ad.pull_off_force:.3g} N (noise {ad.noise:.2g} N, significant: {ad.significant}), "
      f"work of separation {ad.work:.3g} J, W(JKR) {ad.work_of_adhesion(10e-6):.3g} J/m^2")

# %% [markdown]
# ## From the command line
#
# One CSV row per curve; a file or curve that fails is a row with its error.

# %%
out = subprocess.run([sys.executable, "-m", "afm_ehd", "indent", str(PATH), "--radius", "10e-6"],
                     capture_output=True, text=True)
print(out.stdout, out.stderr)

# %% [markdown]
# ## Is Hertz adequate here?
#
# `indentation_checks` fits the retract like the approach, and the approach's shallow half with its own contact
# point, and compares: an elastic, rate-independent sample under the assumed tip shape gives one E. This curve's
# retract reads about 1.3 x the approach's E (hysteresis) and its shallow half about 0.73 x (depth-dependent):
# report the window with any E.

# %%
from afm_ehd.analysis.indentation import fit_indentation_map, indentation_checks  # noqa: E402

chk = indentation_checks(curve, "hertz", radius=10e-6)
print(f"E retract / approach {chk.retract_ratio:.3f} (z = {chk.retract_z:.1f}), E shallow / whole "
      f"{chk.depth_ratio:.3f} (z = {chk.depth_z:.1f}, contact point {chk.contact_shift * 1e9:.1f} nm farther out), "
      f"drag {chk.drag_ratio:.3f} of the largest force; flags: {', '.join(chk.flags) or 'none'}")

# %% [markdown]
# ## A thin layer: Dimitriadis' series against the exact bonded layer
#
# If the sample were a 1 um film bonded to glass, the exact layer law (`exact_layer`, from the static contact
# solver) and Dimitriadis' series would give different moduli where the contact radius reaches the thickness.

# %%
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for law in ("hertz", "dimitriadis", "exact_layer"):
        r = fit_indentation(curve, law, radius=10e-6, thickness=None if law == "hertz" else 1e-6)
        print(f"{law:12s} E = {r.values['E']:8.1f} +/- {r.stderr['E']:5.1f} Pa, reduced chi-square {r.redchi:.2f}")

# %% [markdown]
# ## A force map
#
# The QI file beside it holds four curves of a 128 x 128 map (x = 0..3, y = 0); `fit_indentation_map` fits each
# and puts E, the height (contact point) and the pull-off force on the grid.

# %%
qi = read_curves(Path("..") / "tests" / "data" / "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data")
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    fmap = fit_indentation_map(list(qi), "hertz", radius=10e-6)
print(fmap.table[["ix", "iy", "E", "E_se", "contact_point", "pull_off_force", "error"]])
fmap.plot(title="QI curves: Hertz, R = 10 um, nu = 0.5");

# %% [markdown]
# ## E from the drag and from the indentation of one curve
#
# Before contact, the approach's lubrication drag already depends on a soft sample's modulus (its elastic part,
# even in the velocity); the contact part depends on it through the indentation law. `one_curve_cross_check`
# fits the Hertz law to the mean of approach and retract (the drag cancels), cuts a non-contact window of both
# segments above the contact point, and fits E from the drag there (`simulate` on the measured trajectory) and
# from the indentation, alone and jointly. The curve above has no resolvable drag (and no time column); this
# one is simulated with the forward model (`tests/forward_curves.py`: 0.3 MPa half-space, 10 um sphere,
# 5 um/s in water, 10 pN noise, 300 nm deep). `drag_resolution` is the relative error the drag was expected
# to give (docs/indentation.md, "One recorded curve").

# %%
sys.path.insert(0, str(Path("..") / "tests"))
from forward_curves import MU, R, whole_curve  # noqa: E402

from afm_ehd.analysis.fitting import ForceCurveModel  # noqa: E402
from afm_ehd.analysis.indentation import one_curve_cross_check  # noqa: E402

one = whole_curve(0.3e6, 0.3e6)
cc = one_curve_cross_check(one, ForceCurveModel(R, "half_space", (), cantilever=False, preset="fast"),
                           values={"viscosity": MU, "nu": 0.45})
print(cc.summary())

