"""Benchmark of the time-domain run through contact: approach, contact, dwell, retract and pull-off.

Run:  python benchmarks/bench_contact_run.py [--markdown] [--repeat N]

Each row is one :func:`afm_ehd.simulate_contact` call at a preset: a sphere
(R = 5 um) on a cantilever (k = 0.01 N/m) whose base goes from 100 nm above
the wall to 200 nm past it, dwells and retracts to 400 nm above, through
snap-in and pull-off, 400 output samples; timed as the best of ``--repeat``
runs (wall clock and this process's CPU time). "pull-off" is the most
tensile force over JKR's -1.5 pi R W (half-space rows; on the layer the
finite thickness raises it). The target (issue 25) is the "default" rows:
under 2 s.
"""
from __future__ import annotations

import math
import os
import sys
import time
import warnings


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import machine_line, print_table, table_arguments  # noqa: E402

import afm_ehd as ae  # noqa: E402

R, E, W, K = 5e-6, 100e3, 1e-4, 0.01


def cases():
    motion = ae.MeasuredMotion([0, 0.3, 0.4, 1.0, 1.1], [100e-9, -200e-9, -200e-9, 400e-9, 400e-9])
    for wall_name, wall in (("half-space", ae.ElasticHalfSpace(E, 0.5)),
                            ("layer L = 1 um, nu = 0.45", ae.ElasticLayer(E, 0.45, 1e-6))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, motion, cantilever=ae.Cantilever(K))
        for adh_name, adh in (("JKR", ae.JKRAdhesion(W)), ("none", None)):
            for preset in ("fast", "default"):
                yield (f"{wall_name}, adhesion {adh_name}", preset,
                       lambda s=scene, a=adh, p=preset: ae.simulate_contact(s, adhesion=a, preset=p, samples=400))


def main():
    args = table_arguments(__doc__.splitlines()[0], repeat=3)
    print(machine_line())
    head = ["case", "preset", "wall [s]", "cpu [s]", "rhs", "contact solves", "events", "pull-off / 1.5 pi R W"]
    rows = []
    for label, preset, run in cases():
        best, cpu, res = math.inf, math.inf, None
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = run()
            best = min(best, time.perf_counter() - t0)
            cpu = min(cpu, time.process_time() - c0)
        pull = -float(res.force.min()) / (1.5 * math.pi * R * W)
        rows.append([label, preset, f"{best:.3f}", f"{cpu:.3f}", str(res.stats["rhs_evaluations"]),
                     str(res.stats["contact_solves"]), " ".join(e.kind for e in res.events),
                     f"{pull:.4f}" if "JKR" in label else "-"])
    print_table(head, rows, args.markdown)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load at the end: {load:.1f}")


if __name__ == "__main__":
    main()
