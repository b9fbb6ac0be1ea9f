"""The figure of docs/poisson_boltzmann.md: the double-layer laws compared (issue 28).

Run:  python benchmarks/pb_figure.py [--out docs]

Two identical surfaces at 60 mV in 1 mM 1:1 salt (Debye length 9.6 nm):
left, the plate pressure of the weak-overlap law, of the exact
Poisson-Boltzmann law at constant potential, regulated (p = 0.3, 0.6) and
constant charge, and the counterion-only small-gap law; right, the
Derjaguin force on a sphere divided by its radius, with the van der Waals
attraction (A = 1e-20 J) non-retarded and retarded (Gregory) added to the
constant-potential and constant-charge laws. Writes poisson_boltzmann.png.
"""
from __future__ import annotations

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import afm_ehd as ae  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "docs"))
    args = ap.parse_args(argv)
    psi, c = 0.06, 1e-3
    lsa = ae.DoubleLayer(psi, concentration=c)
    lam = lsa.debye_length
    laws = [(f"PB, p = {p:g}" + {0.0: " (constant potential)", 1.0: " (constant charge)"}.get(p, ""),
             ae.PoissonBoltzmann(potential=psi, regulation=p, concentration=c)) for p in (0.0, 0.3, 0.6, 1.0)]
    small = ae.DoubleLayerSmallGap(laws[-1][1].surface_charge[0])
    h = lam * np.geomspace(0.02, 8.0, 300)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    scale = laws[0][1].pressure_scale
    a.plot(h / lam, lsa.pressure(h) / scale, "k--", label="weak overlap (LSA)")
    for (name, law), col in zip(laws, ("C0", "C2", "C1", "C3")):
        a.plot(h / lam, law.pressure(h) / scale, color=col, label=name)
    a.plot(h / lam, small.pressure(h) / scale, ":", color="C3", label="counterions only, 2 sigma kT / (e h)")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_ylim(1e-4, 1e3)
    a.set_xlabel("gap h / Debye length")
    a.set_ylabel("pressure / (2 c0 kT)")
    a.set_title("plates, 60 mV, 1 mM 1:1")
    a.legend(fontsize=7)
    vdw, ret = ae.VanDerWaals(1e-20), ae.RetardedVanDerWaals(1e-20)
    b.plot(h / lam, lsa.derjaguin_force(h, 1.0) + vdw.derjaguin_force(h, 1.0), "k--", label="LSA + vdW")
    for (name, law), col in ((laws[0], "C0"), (laws[-1], "C3")):
        short = "CP" if law.regulation[0] == 0 else "CC"
        b.plot(h / lam, law.derjaguin_force(h, 1.0) + vdw.derjaguin_force(h, 1.0), color=col, label=f"PB {short} + vdW")
        b.plot(h / lam, law.derjaguin_force(h, 1.0) + ret.derjaguin_force(h, 1.0), ":", color=col,
               label=f"PB {short} + retarded vdW")
    b.axhline(0.0, color="k", lw=0.5)
    b.set_xscale("log")
    b.set_ylim(-2e-4, 2e-3)
    b.set_xlabel("gap D / Debye length")
    b.set_ylabel("F / R [N/m]")
    b.set_title("sphere-plate force (Derjaguin), A = 1e-20 J")
    b.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(args.out, "poisson_boltzmann.png")
    fig.savefig(path, dpi=100)
    print("wrote", path)


if __name__ == "__main__":
    main()
