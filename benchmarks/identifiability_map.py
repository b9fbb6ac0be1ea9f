"""Where in (L / sqrt(2 R D), frequency) space E and nu are separately measurable from G* tables.

Run:  python benchmarks/identifiability_map.py [--nu 0.45] [--out docs]

For a sphere R = 10 um in a liquid of mu = 0.1 Pa s above a coating of
E = 1 MPa and Poisson ratio ``--nu`` bonded to a rigid base, a G* table of
10 gaps 5..50 nm at one frequency is "measured" with G' and G'' errors of
1 % of |G*|. The Fisher information of the weighted residuals in (ln E, nu)
-- Jacobian by central differences of the fit model (GStarModel's fit grid)
-- gives the standard errors a fit would report: SE(nu), SE(E)/E, and
SE(c)/c for the combinations E* = E/(1-nu^2), M = E(1-nu)/((1+nu)(1-2nu)),
G = E/(2(1+nu)). The map is drawn over L / sqrt(2 R D_g) (D_g = 15.8 nm,
the table's geometric-mean gap) and frequency.

Writes docs/identifiability.png and docs/identifiability.json.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from afm_ehd.analysis.fitting import GStarData, GStarModel, combination_value  # noqa: E402

R, MU, E0, NOISE = 10e-6, 0.1, 1e6, 0.01
GAPS = np.geomspace(5e-9, 50e-9, 10)
D_G = float(np.exp(np.mean(np.log(GAPS))))
C_G = math.sqrt(2 * R * D_G)
FREQS = np.geomspace(1.0, 1e5, 13)
RATIOS = np.geomspace(0.01, 100.0, 15)
NU_MEASURABLE = 0.05  # SE(nu) below this: nu is measured


def fisher(nu, ratio):
    L = ratio * C_G
    gap = np.repeat(GAPS, FREQS.size)
    freq = np.tile(FREQS, GAPS.size)
    ones = np.ones(gap.size)
    data = GStarData(gap, freq, ones, ones, ones, ones)
    model = GStarModel(R, "layer")
    v = {"E": E0, "nu": nu, "L": L, "viscosity": MU, "offset": 0.0}
    gs, gl = model.predict(v, data)
    err = NOISE * np.hypot(gs, gl)
    cols = []
    for name, h, kind in (("E", 1e-3, "log"), ("nu", 2e-3, "lin")):
        up, dn = dict(v), dict(v)
        if kind == "log":
            up[name] *= math.exp(h)
            dn[name] *= math.exp(-h)
        else:
            up[name] = min(nu + h, 0.5)
            dn[name] = nu - h
        su, lu = model.predict(up, data)
        sd, ld = model.predict(dn, data)
        step = 2 * h if kind == "log" else up[name] - dn[name]
        cols.append(np.concatenate([(su - sd) / step / err, (lu - ld) / step / err]))
    J = np.column_stack(cols)  # rows: G' then G'' of every (gap, freq)
    out = []
    for f in FREQS:
        m = np.concatenate([freq == f, freq == f])
        Jf = J[m]
        F = Jf.T @ Jf
        cov = np.linalg.pinv(F)
        res = {"frequency": float(f), "se_nu": float(math.sqrt(max(cov[1, 1], 0))),
               "se_lnE": float(math.sqrt(max(cov[0, 0], 0))),
               "condition": float(np.linalg.cond(Jf / np.linalg.norm(Jf, axis=0)))}
        for c in ("E*", "M", "G"):
            if c == "M" and nu >= 0.5:
                continue
            h = 1e-6
            g = np.array([1.0, (math.log(combination_value(c, E0, min(nu + h, 0.5)))
                                - math.log(combination_value(c, E0, nu - h))) / (min(nu + h, 0.5) - nu + h)])
            res["se_" + c] = float(math.sqrt(max(g @ cov @ g, 0)))
        out.append(res)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nu", type=float, default=0.45)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs"))
    ap.add_argument("--plot-only", action="store_true", help="redraw from the JSON file")
    args = ap.parse_args()
    if args.plot_only:
        with open(os.path.join(args.out, "identifiability.json")) as fh:
            saved = json.load(fh)
        args.nu = saved["nu"]
        plot(saved["rows"], args)
        return
    t0 = time.perf_counter()
    rows = []
    for ratio in RATIOS:
        for r in fisher(args.nu, ratio):
            rows.append({"L_over_c": float(ratio), **r})
        print(f"L / sqrt(2 R D_g) = {ratio:.3g}: done ({time.perf_counter() - t0:.0f} s)", flush=True)
    with open(os.path.join(args.out, "identifiability.json"), "w") as fh:
        json.dump({"nu": args.nu, "E": E0, "radius": R, "viscosity": MU, "gaps": list(GAPS), "noise": NOISE,
                   "rows": rows}, fh, indent=1)
    plot(rows, args)


def plot(rows, args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    nx, ny = RATIOS.size, FREQS.size
    se_nu = np.array([r["se_nu"] for r in rows]).reshape(nx, ny).T
    names = ["E and nu", "E*", "M", "G"]
    best = np.zeros((ny, nx))
    for k, r in enumerate(rows):
        i, j = k // ny, k % ny
        if r["se_nu"] < NU_MEASURABLE:
            best[j, i] = 0
        else:
            cands = [c for c in ("E*", "M", "G") if "se_" + c in r]
            best[j, i] = names.index(min(cands, key=lambda c: r["se_" + c]))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    X, Y = np.meshgrid(RATIOS, FREQS)
    pc = a1.pcolormesh(X, Y, np.log10(se_nu), shading="nearest", cmap="viridis")
    levels, colours = [0.01, NU_MEASURABLE, 0.2], ["w", "r", "k"]
    a1.contour(X, Y, se_nu, levels=levels, colors=colours, linewidths=1.5)
    for lev, col in zip(levels, colours):
        a1.plot([], [], color=col, lw=1.5, label=f"SE(nu) = {lev:g}")
    a1.legend(fontsize=8, loc="lower right", facecolor="0.6")
    fig.colorbar(pc, ax=a1, label="log10 SE(nu) with E free")
    cmap = ListedColormap(["tab:green", "tab:blue", "tab:orange", "tab:purple"])
    a2.pcolormesh(X, Y, best, shading="nearest", cmap=cmap, vmin=-0.5, vmax=3.5)
    for k, n in enumerate(names):
        a2.plot([], [], "s", color=cmap(k), label=("E and nu separately" if k == 0 else f"only {n} determined"))
    a2.legend(fontsize=8, loc="lower left")
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("L / sqrt(2 R D)   (D = 15.8 nm, geometric mean of the 5-50 nm table)")
        a.set_ylabel("frequency [Hz]")
    a1.set_title(f"How well nu is measured (E = 1 MPa, nu = {args.nu:g}, R = 10 um, mu = 0.1 Pa s, 1 % noise)",
                 fontsize=8)
    a2.set_title(f"What the table determines (SE(nu) < {NU_MEASURABLE:g}: both; else the best combination)",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "identifiability.png"), dpi=110)


if __name__ == "__main__":
    main()
