"""Regenerate the paper-figure gallery (docs/gallery/*.png and the numbers in docs/gallery/README.md).

Run from the project root: ``python docs/gallery/make_gallery.py`` (a few
minutes). Each ``check_*`` function returns the numbers the gallery page
compares with the paper's statements; ``tests/test_gallery.py`` calls the
same functions (at the ``fast`` preset where a run is needed) and asserts
each statement.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

import afm_ehd as ae

HERE = Path(__file__).resolve().parent
TWO_PI = 2.0 * math.pi
SCENES = HERE.parent.parent / "example_data" / "scenes"


def _paper_scene(wall, forces, omega=TWO_PI):
    return ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), wall, ae.Oscillation.from_paper(50e-9, 45e-9, omega), forces)


def check_one_way_limits(run: bool = False, preset: str = "fast") -> dict:
    """Figure 'limit': axis deflection of thin (50 nm) and semi-infinite (0.5 mm) layers, nu = 0, 0.45, 0.5.

    E = 17.5 GPa keeps the coupling one-way. With ``run`` the peak deflection
    of a one-cycle simulation is used, else the one-way estimate at closest
    approach (``Scene.one_way_axis_deflection``); both give the same ratios.
    """
    strong = (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3))
    out = {}
    for label, L in (("thin", 50e-9), ("semi-infinite", 0.5e-3)):
        for nu in (0.0, 0.45, 0.5):
            scene = _paper_scene(ae.ElasticLayer(17.5e9, nu, L), strong)
            if run:
                out[label, nu] = float(np.max(np.abs(ae.simulate(scene, preset=preset, samples=100).deflection)))
            else:
                out[label, nu] = abs(sum(scene.one_way_axis_deflection().values()))
    return {
        "thin: compressible / normal": out["thin", 0.0] / out["thin", 0.45],
        "thin: incompressible / normal": out["thin", 0.5] / out["thin", 0.45],
        "semi-infinite: compressible : normal : incompressible (incompressible = 1.5)":
            tuple(1.5 * out["semi-infinite", nu] / out["semi-infinite", 0.5] for nu in (0.0, 0.45, 0.5)),
        "_values": out,
    }


def check_representative(preset: str = "fast") -> dict:
    """Figure 'osc': peak axis deflection and when it occurs, with and without DLVO (the amplification)."""
    layer = ae.ElasticLayer(17.5e6, 0.45, 5e-6)
    dlvo = ae.simulate(_paper_scene(layer, (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.1, concentration=1e-3))),
                       preset=preset)
    bare = ae.simulate(_paper_scene(layer, ()), preset=preset)
    k = int(np.argmax(np.abs(dlvo.deflection)))
    return {"peak deflection with DLVO [m]": float(abs(dlvo.deflection[k])),
            "time of peak / period": float(dlvo.time[k] / 1.0),
            "force amplification by DLVO": float(np.max(np.abs(dlvo.force)) / np.max(np.abs(bare.force))),
            "deflection amplification by DLVO": float(np.max(np.abs(dlvo.deflection))
                                                      / np.max(np.abs(bare.deflection))),
            "_results": (dlvo, bare)}


def check_high_frequency(preset: str = "fast") -> dict:
    """Figure 'hf': the start-up transient settles into a steady oscillation within the 20 cycles."""
    from afm_ehd.analysis import complex_modulus
    from afm_ehd.io.scene_toml import read_scene

    scene = read_scene(SCENES / "high_frequency.toml")
    result = ae.simulate(scene, preset=preset, samples=64)
    fit = complex_modulus(result, discard_transient=True)
    lin = ae.linear_response(scene.probe, scene.fluid, scene.wall, [scene.motion.mean_gap],
                             [scene.motion.frequency]).iloc[0]
    return {"first settled cycle": fit.first_settled_cycle,
            "G* (time domain, settled) / G* (linear response) - 1":
                abs(fit.G - complex(lin.G_storage, lin.G_loss)) / abs(complex(lin.G_storage, lin.G_loss)),
            "_results": (result, fit)}


def _figures():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    limits = check_one_way_limits(run=True, preset="default")
    fig = Figure(figsize=(6.4, 4), layout="constrained")
    ax = fig.subplots()
    v = limits["_values"]
    labels = [f"{k[0]}, nu = {k[1]:g}" for k in v]
    ax.bar(labels, [x * 1e9 for x in v.values()])
    ax.set(yscale="log", ylabel="peak axis deflection $w(0)$ [nm]", title="one-way limits (paper's figure 'limit')")
    ax.tick_params(axis="x", rotation=30)
    fig.savefig(HERE / "one_way_limits.png")

    rep = check_representative(preset="default")
    rep["_results"][0].plot(HERE / "representative.png")
    hf = check_high_frequency(preset="default")
    hf["_results"][0].plot(HERE / "high_frequency.png")
    for name, d in (("one-way limits", limits), ("representative", rep), ("high frequency", hf)):
        print(f"== {name}")
        for k, x in d.items():
            if not k.startswith("_"):
                print(f"  {k}: {x}")


if __name__ == "__main__":
    _figures()
    sys.exit(0)
