"""Benchmark of the run through contact as one DAE (film, wall, surface forces, regularised contact).

Run:  python benchmarks/bench_contact_dae.py [--markdown] [--repeat N]

Each row is one :func:`afm_ehd.solvers.contact_dae.simulate_contact_dae` call
(``simulate_contact(..., formulation="dae")``): a sphere (R = 5 um) on a
cantilever (k = 0.01 N/m) whose base goes from 100 nm above the wall to 200 nm
past it, dwells and retracts to 400 nm above (1.1 s), 200 output samples,
gap floor 1e-10 m; the last rows add van der Waals (A = 1e-21 J) and a double
layer (20 mV, 0.1 M) on a 10 MPa half-space with a 0.5 nm floor and a 0.5 N/m
cantilever. Timed as the
best of ``--repeat`` runs (wall clock and this process's CPU time); "qs cpu"
is the quasi-static ``simulate_contact`` on the same scene (no adhesion law).
The target (issue 25) is the "default" rows: under 2 s.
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
from afm_ehd.solvers.contact_dae import simulate_contact_dae  # noqa: E402

R, E, K = 5e-6, 100e3, 0.01


def cases():
    motion = ae.MeasuredMotion([0, 0.3, 0.4, 1.0, 1.1], [100e-9, -200e-9, -200e-9, 400e-9, 400e-9])
    walls = (("half-space 100 kPa", ae.ElasticHalfSpace(E, 0.5), (), 1e-10, K),
             ("layer 100 kPa, L = 1 um, nu = 0.45", ae.ElasticLayer(E, 0.45, 1e-6), (), 1e-10, K),
             # (on k = 0.01 N/m the double layer holds the sphere off this wall: no contact)
             ("half-space 10 MPa, vdW + double layer, k = 0.5 N/m", ae.ElasticHalfSpace(1e7, 0.5),
              (ae.VanDerWaals(1e-21), ae.DoubleLayer(0.02, concentration=0.1)), 5e-10, 0.5))
    for name, wall, forces, floor, k in walls:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, motion, surface_forces=forces,
                             cantilever=ae.Cantilever(k))
        for preset in ("fast", "default"):
            yield (name, preset, scene, lambda s=scene, p=preset, f=floor: simulate_contact_dae(
                s, preset=p, samples=200, gap_floor=f))


def main():
    args = table_arguments(__doc__.splitlines()[0], repeat=1)
    print(machine_line())
    head = ["case", "preset", "wall [s]", "cpu [s]", "steps", "newton", "nodes", "events", "qs cpu [s]"]
    rows = []
    for label, preset, scene, run in cases():
        best, cpu, res = math.inf, math.inf, None
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = run()
            best = min(best, time.perf_counter() - t0)
            cpu = min(cpu, time.process_time() - c0)
        qs = "-"
        if not scene.surface_forces:
            c0 = time.process_time()
            ae.simulate_contact(scene, preset=preset, samples=200)
            qs = f"{time.process_time() - c0:.3f}"
        st = res.stats
        rows.append([label, preset, f"{best:.3f}", f"{cpu:.3f}", str(st["steps"]), str(st["newton_iterations"]),
                     str(st["grid_nodes"]), " ".join(e.kind for e in res.events) or "-", qs])
    print_table(head, rows, args.markdown)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load at the end: {load:.1f}")


if __name__ == "__main__":
    main()
