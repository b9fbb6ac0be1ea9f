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
# # 6. The paper's figures
#
# The results figures of the seed paper (Karan, Chakraborty & Chakraborty, *Elastohydrodynamics of a soft
# coating under fluid-mediated loading by a spherical probe*), recomputed with afm_ehd. The cases, the numbers
# the gallery page compares with the paper, and the figures all come from `docs/gallery/` -- the same
# functions `make_gallery.py` uses to write `docs/gallery/*.png` and `tests/test_gallery.py` asserts. Here
# they run at the `fast` preset (relative error 1e-2) and on smaller sweeps than the gallery, so the notebook
# stays under a minute; [the gallery page](../docs/gallery/README.md) lists, figure by figure, what the paper
# states, what the package gives and why they differ where they do.
#
# Conventions: SI units; force positive when repulsive; the wall's deflection positive when it is pushed away
# from the sphere; "maximum attractive" is the magnitude of the most negative value over the run.

# %%
import io
import sys
import time
from pathlib import Path

from IPython.display import Image, display

sys.path.insert(0, str(Path("..", "docs", "gallery").resolve()))
import gallery_figures as figures  # noqa: E402
import make_gallery as gallery  # noqa: E402

PRESET = "fast"
start = time.perf_counter()


def show(numbers):
    """Print a check's numbers (its keys without a leading underscore)."""
    for k, v in numbers.items():
        if isinstance(k, str) and not k.startswith("_"):
            print(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}")


def draw(fig):
    """Show a matplotlib Figure (the gallery's figures are not pyplot-managed) as the PNG the gallery writes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=figures.DPI)
    display(Image(buf.getvalue()))


# %% [markdown]
# ## One-way limits (paper's figure `limit`)
# A stiff wall (E = 17.5 GPa) keeps the coupling one-way, so the axis deflection of thin and semi-infinite
# layers of three Poisson ratios can be compared with the closed-form limits: 3.79 for thin compressible over
# normal, 2 : 1.6 : 1.5 for the semi-infinite ones. The one-way estimate needs no time-domain run.

# %%
limits = gallery.check_one_way_limits()
show(limits)
draw(figures.one_way_limits(limits))

# %% [markdown]
# ## The representative oscillation and the DLVO amplification (figure `osc`, abstract)
# R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz, 5 um layer of E = 17.5 MPa. The paper: the peak deflection is a little
# below 5 nm (= D - h0), at mid-oscillation; DLVO forces raise the force by up to two orders of magnitude and
# the deflection by up to one.

# %%
rep = gallery.check_representative(preset=PRESET)
show(rep)
draw(rep["_results"][0].plot())

# %%
amp = gallery.check_dlvo_amplification(potentials=(0.1, 2.5), preset=PRESET)
show(amp)
draw(figures.dlvo_amplification(amp))

# %% [markdown]
# ## Approach and recession with strong coupling (figures `app`, `rec`)
# At 2.8 nm/s from 95 nm to 5 nm with the moderate DLVO forces, the deflection nears D - h0 at the closest
# approach: the end of the approach, the start of the recession.

# %%
ar = gallery.check_approach_recession(preset=PRESET)
show(ar)
draw(figures.approach_recession(ar))

# %% [markdown]
# ## Approach and recession speeds (figures `V_apprec_hd`, `V_apprec_dlvo`)
# Without DLVO the force follows Reynolds' `6 pi mu R^2 V / H_O` (H_O the sphere height Z) at slow speeds and
# falls below it as the speed grows: within 0.2 % at 1e-3 Hz, down to 0.87 of it at 0.1 Hz (H_O = 5 nm, the
# gallery's semi-infinite layer), where the soft wall gives way under the film pressure. With DLVO it barely depends
# on the speed or the direction, except at large gaps. Here only the 5 um layer and two speeds (the gallery
# runs three thicknesses and four speeds).

# %%
speeds = gallery.check_ramp_speeds(freqs=(1e-3, 1e-1), thicknesses=("thick",), preset=PRESET)
show(speeds)
draw(figures.ramp_speeds(speeds))

# %% [markdown]
# ## The start-up transient (figure `1e3Hz_D_10nm_h0_1nm`)
# R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz: started from rest, the force settles within a few cycles, the axis
# pressure and deflection only after about fifteen.

# %%
hf = gallery.check_high_frequency(preset=PRESET)
show(hf)
draw(figures.startup_transient(hf))

# %% [markdown]
# ## G', G'' against the gap, and Leroy & Charlaix (figure `G`)
# The paper compares its G', G'' at 1 kHz with Leroy & Charlaix. Their weak-coupling theory (the first-order
# storage term `G'_1`, derived in `gallery_cases.first_order_storage` by the reciprocal theorem for this very
# layer) and the rigid damping `6 pi mu R^2 omega / D` are the dotted lines: the full linear response joins
# them where the coupling is weak (large gaps, low frequency) and leaves them where it is strong.

# %%
mc = gallery.check_master_curves()
show(mc)
draw(figures.master_curves(mc))

# %% [markdown]
# ## Parameter sweeps (figures `F_L`, `F_nu`, `F_Asfw`, `F_zeta`)
# Maximum repulsive, maximum attractive and mean force and axis deflection over one 1 Hz cycle, against the
# thickness (`script-L = L / sqrt(R D)`) and the Poisson ratio, without DLVO and with the strong DLVO forces.
# The runs are shared between the sweeps (the paper's three thicknesses are `script-L` = 0.07, 0.7 and 70).
# The gallery's sweeps are finer and add the moderate DLVO case and the Hamaker-constant and potential sweeps.

# %%
scaled = tuple(L / gallery.LENGTH_SCALE for L in reversed(gallery.THICKNESS.values()))
ts = gallery.check_thickness_sweep(scaled=scaled, nus=(0.0, 0.45, 0.5), preset=PRESET,
                                   dlvo_cases=("no DLVO", "strong DLVO"))
show(ts)
draw(figures.thickness_sweep(ts))

# %%
ps = gallery.check_poisson_sweep(nus=(0.0, 0.45, 0.5), preset=PRESET, dlvo_cases=("no DLVO", "strong DLVO"))
show(ps)
draw(figures.poisson_sweep(ps))

# %% [markdown]
# ## G* in the complex plane, and the force against the gap and the frequency (figures `G_zplane`, `D`)
# The same layer at 1 Hz - 100 kHz: G* runs up the imaginary axis at low frequency (G' nearly 0) and shrinks to a
# point at 100 kHz, where the soft wall takes up the motion. The force amplitude `|G*| h0` for h0 = 1 nm
# grows with the frequency and flattens against the gap. The gallery adds the time-domain runs (the start-up
# included), the star of large amplitudes at 1 kHz, and the amplitude and DLVO sweeps.

# %%
cp = gallery.check_complex_plane(amplitudes=())
show(cp)
draw(figures.complex_plane(cp))

# %%
show(gallery.check_gap_frequency_linear())

# %%
print(f"notebook run time: {time.perf_counter() - start:.0f} s")
