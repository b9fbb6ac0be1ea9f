"""Benchmark of the time-domain solver on the issue's two reference cases.

Run:  python benchmarks/bench_time_domain.py

* the paper's representative oscillatory case (R = 1 mm, D = 50 nm,
  h0 = 45 nm, 1 Hz, L = 5 um, E = 17.5 MPa, nu = 0.45, mu = 1 mPa s,
  A = 1e-20 J, 100 mV, 1 mM), one cycle;
* the high-frequency case (R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz, L = 1 um,
  E = 1 MPa, nu = 0.45, mu = 0.1 Pa s), 20 cycles;

each at every preset; and a force curve with a cantilever (R = 10 um, k = 0.5 N/m,
approach 100 -> 20 nm at 10 um/s, dwell, retract, half-space E = 1 MPa, double layer),
at every preset. Prints wall time (including set-up), accepted and
rejected steps, Newton iterations, peak Python heap (tracemalloc, in a second run) and the
peak-force / peak-deflection error against an rtol = 1e-7 run on the default grid with
the outer radius doubled (docs/convergence.md has the full convergence study).
Targets (issue): default preset, representative < 2 s, high-frequency < 10 s.
"""
from __future__ import annotations

import os
import platform
import time
import tracemalloc

import numpy as np

import afm_ehd as ae
from afm_ehd.defaults import high_frequency_scene, representative_scene
from afm_ehd.solvers.accuracy import PRESETS
from afm_ehd.solvers.time_domain import simulate


def main():
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"numpy {np.__version__}")
    head = f"{'case':<16} {'preset':<9} {'wall [s]':>9} {'steps':>6} {'rej':>4} {'newton':>7} " \
           f"{'heap [MB]':>9} {'F err':>8} {'w err':>8}"
    print(head)
    for name, make in (("representative", lambda: representative_scene(cycles=1)),
                       ("high-frequency", lambda: high_frequency_scene(cycles=20)),
                       ("cantilever", cantilever_scene)):
        ref = simulate(make(), rtol=1e-7, resolution="default", domain=2.0)
        for preset in PRESETS:
            t0 = time.perf_counter()
            res = simulate(make(), preset=preset)
            wall = time.perf_counter() - t0
            # heap in a second run: tracemalloc slows numpy-heavy code two- to threefold
            tracemalloc.start()
            simulate(make(), preset=preset)
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            f_err = abs(res.force.max() / ref.force.max() - 1)
            w_err = abs(np.abs(res.deflection).max() / np.abs(ref.deflection).max() - 1)
            s = res.stats
            print(f"{name:<16} {preset:<9} {wall:9.2f} {s.steps:6d} {s.rejected_steps:4d} {s.newton_iterations:7d} "
                  f"{peak / 1e6:9.1f} {f_err:8.1e} {w_err:8.1e}")


def cantilever_scene():
    t = np.linspace(0.0, 24e-3, 121)
    z_base = np.interp(t, [0.0, 8e-3, 16e-3, 24e-3], [100e-9, 20e-9, 20e-9, 100e-9])
    return ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(1e6, 0.45), ae.MeasuredMotion(t, z_base),
                    (ae.DoubleLayer(0.05, debye_length=5e-9),), cantilever=ae.Cantilever(0.5))


if __name__ == "__main__":
    main()
