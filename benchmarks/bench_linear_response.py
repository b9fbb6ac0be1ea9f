"""Benchmark of the frequency-domain solver: cost and accuracy of a G*(D, f) table per preset.

Run:  python benchmarks/bench_linear_response.py [--markdown] [--repeat N] [--rmax-factor X]

Scenes: the paper's high-frequency scene (R = 10 um, mu = 0.1 Pa s, E = 1 MPa,
nu = 0.45) on an L = 1 um layer and on a half-space. Table: 50 gaps
(D = 5..50 nm, geometric) x 5 frequencies (10 Hz..10 kHz), no surface forces.

Columns: total wall time of one linear_response call including set-up (best
of --repeat runs), the set-up part (grid + deflection operator, from
df.attrs["setup_seconds"]), time per (gap, frequency) point after set-up, and
the max relative error of G' and G'' against an over-resolved reference
(grid preset "reference", with the outer radius r_max
scaled by --rmax-factor, default 3: the truncated far field dominates the
presets' error, and only a wider reference sees it).
G' is measured against max(|G'|, 1e-3 |G*|): where G' is a tiny in-phase part
of a response dominated by G'' its own relative error says nothing about the
force (and below G'/G'' ~ 1e-9 it only measures round-off).

Targets (from the issue): at 1e-4 accuracy, < 5 ms per point once set up and
the 50 x 5 table < 2 s including set-up. The machine may be shared: the load
average is printed, and the timings are the best of --repeat runs.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402
import scipy

import afm_ehd as ae
from afm_ehd.solvers import linear_response

R, MU, E, NU, L = 10e-6, 0.1, 1e6, 0.45, 1e-6
GAPS = np.geomspace(5e-9, 50e-9, 50)
FREQS = np.geomspace(10.0, 1e4, 5)
PRESETS = ("fast", "default", "accurate")
TARGET_ERR, TARGET_POINT, TARGET_TOTAL = 1e-4, 5e-3, 2.0


def scenes():
    yield "layer L=1um", ae.ElasticLayer(E, NU, L)
    yield "half-space", ae.ElasticHalfSpace(E, NU)


def errors(df, ref):
    assert np.array_equal(df.gap.to_numpy(), ref.gap.to_numpy())
    assert np.array_equal(df.frequency.to_numpy(), ref.frequency.to_numpy())
    gs, gl = ref.G_storage.to_numpy(), ref.G_loss.to_numpy()
    scale = np.maximum(np.abs(gs), 1e-3 * np.hypot(gs, gl))
    e_s = np.abs(df.G_storage.to_numpy() - gs) / scale
    e_l = np.abs(df.G_loss.to_numpy() - gl) / gl
    return float(e_s.max()), float(e_l.max())


def reference(probe, fluid, wall, rmax_factor):
    t0 = time.perf_counter()
    ref = linear_response(probe, fluid, wall, GAPS, FREQS, resolution="reference", domain=rmax_factor)
    return ref, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per preset (best is reported)")
    ap.add_argument("--rmax-factor", type=float, default=3.0,
                    help="outer-radius factor of the reference (default 3, so the error includes the "
                         "truncation of the far field at the presets' r_max; 1 measures only the "
                         "panel/order error, which is ~1e-12 for default)")
    args = ap.parse_args()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; python {platform.python_version()}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"table: {GAPS.size} gaps {GAPS[0] * 1e9:g}..{GAPS[-1] * 1e9:g} nm x {FREQS.size} frequencies "
          f"{FREQS[0]:g}..{FREQS[-1]:g} Hz = {GAPS.size * FREQS.size} points; R = {R * 1e6:g} um, "
          f"mu = {MU:g} Pa s, E = {E:g} Pa, nu = {NU:g}")
    probe, fluid = ae.Sphere(R), ae.Fluid(MU)
    head = ["wall", "preset", "method", "nodes/group", "groups", "total [s]", "set-up [s]", "per point [ms]",
            "err G'", "err G''", "targets met"]
    rows, verdicts = [], []
    linear_response(probe, fluid, ae.RigidWall(), GAPS[:2], FREQS[:1])  # warm-up (imports, BLAS)
    for label, wall in scenes():
        ref, t_ref = reference(probe, fluid, wall, args.rmax_factor)
        print(f"reference for {label}: {t_ref:.1f} s, nodes per group {ref.attrs['grid_nodes']}, "
              f"G'/G'' from {float((ref.G_storage / ref.G_loss).min()):.2e} to "
              f"{float((ref.G_storage / ref.G_loss).max()):.2e}")
        for preset in PRESETS:
            best = None
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                df = linear_response(probe, fluid, wall, GAPS, FREQS, preset=preset)
                total = time.perf_counter() - t0
                if best is None or total < best[0]:
                    best = (total, df)
            total, df = best
            setup = df.attrs["setup_seconds"]
            per_point = (total - setup) / len(df)
            e_s, e_l = errors(df, ref)
            ok_err = max(e_s, e_l) <= TARGET_ERR
            ok_pt, ok_tot = per_point <= TARGET_POINT, total <= TARGET_TOTAL
            met = ("yes" if ok_err and ok_pt and ok_tot else
                   "no (" + ", ".join(n for n, ok in (("error", ok_err), ("per point", ok_pt), ("total", ok_tot))
                                       if not ok) + ")")
            verdicts.append((label, preset, ok_err, ok_pt and ok_tot))
            nodes = sorted(set(df.attrs["grid_nodes"]))
            rows.append([label, preset, "/".join(sorted(set(df.attrs["deflection_method"]))),
                         f"{nodes[0]}-{nodes[-1]}" if len(nodes) > 1 else str(nodes[0]),
                         str(len(df.attrs["grid_nodes"])), f"{total:.3f}", f"{setup:.3f}",
                         f"{per_point * 1e3:.2f}", f"{e_s:.1e}", f"{e_l:.1e}", met])
    print_table(head, rows, args.markdown)
    print(f"targets: max error <= {TARGET_ERR:g}, <= {TARGET_POINT * 1e3:g} ms per point after set-up, "
          f"<= {TARGET_TOTAL:g} s per table including set-up")
    for label, _ in scenes():
        accurate_enough = [p for (lab, p, ok_e, _) in verdicts if lab == label and ok_e]
        if not accurate_enough:
            print(f"  {label}: no preset reaches {TARGET_ERR:g}")
            continue
        p = accurate_enough[0]
        fast_enough = next(ok_t for (lab, q, _, ok_t) in verdicts if lab == label and q == p)
        print(f"  {label}: cheapest preset at {TARGET_ERR:g} is '{p}'; timing targets "
              f"{'met' if fast_enough else 'NOT met'}")


if __name__ == "__main__":
    main()
