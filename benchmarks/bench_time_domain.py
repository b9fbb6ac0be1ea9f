"""Benchmark of the time-domain solver: one forward evaluation, its set-up and its steps.

Run:  python benchmarks/bench_time_domain.py [--repeat 3] [--quick] [--cases representative,approach]
      python benchmarks/bench_time_domain.py --quick --compare /path/to/older/checkout

Cases:

* ``representative``: the paper's representative oscillatory case (R = 1 mm, D = 50 nm,
  h0 = 45 nm, 1 Hz, L = 5 um, E = 17.5 MPa, nu = 0.45, mu = 1 mPa s,
  A = 1e-20 J, 100 mV, 1 mM), one cycle;
* ``approach``: the same sphere, layer and surface forces approaching from
  95 nm to 5 nm at omega h0 = 0.28 um/s (one approach curve, as a fit runs it);
* ``high-frequency``: R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz, L = 1 um,
  E = 1 MPa, nu = 0.45, mu = 0.1 Pa s, 20 cycles;
* ``cantilever``: a force curve with a cantilever (R = 10 um, k = 0.5 N/m,
  approach 100 -> 20 nm at 10 um/s, dwell, retract, half-space E = 1 MPa,
  double layer);

each at every preset. Prints the CPU time of one ``simulate`` call (time.process_time, best of
``--repeat``; BLAS runs single-threaded inside ``simulate``, so this is the time on one core and
depends little on the machine's load), the part of it spent setting up the grid and operators,
accepted and rejected steps, Newton iterations, Jacobian factorisations, and (without ``--quick``)
the peak Python heap (tracemalloc, in a second run) and the peak-force / peak-deflection error
against an rtol = 1e-7 run on the default grid with the outer radius doubled (docs/convergence.md
has the full convergence study).

``--compare PATH`` runs the same cases in a subprocess on the package found in PATH (e.g. an
export of an older commit: ``git archive OLD afm_ehd | tar -x -C /tmp/old``), alternating with
this checkout, and prints the CPU-time ratio new / old: the honest before/after on a shared,
noisy machine.

Targets (issues): default preset, representative < 2 s, high-frequency < 10 s; one forward
evaluation (issue 12): representative at ``fast`` < 0.2 s, an approach curve at ``default`` < 0.3 s.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import tracemalloc
import warnings

import numpy as np

CASES = ("representative", "approach", "high-frequency", "cantilever")


def make_scene(name):
    import afm_ehd as ae
    from afm_ehd.defaults import high_frequency_scene, representative_scene

    if name == "representative":
        return representative_scene(cycles=1)
    if name == "approach":
        rep = representative_scene(cycles=1)
        return ae.Scene(rep.probe, rep.fluid, rep.wall, ae.Approach(95e-9, 5e-9, 2 * np.pi * 45e-9),
                        rep.surface_forces)
    if name == "high-frequency":
        return high_frequency_scene(cycles=20)
    if name == "cantilever":
        t = np.linspace(0.0, 24e-3, 121)
        z_base = np.interp(t, [0.0, 8e-3, 16e-3, 24e-3], [100e-9, 20e-9, 20e-9, 100e-9])
        return ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(1e6, 0.45),
                        ae.MeasuredMotion(t, z_base), (ae.DoubleLayer(0.05, debye_length=5e-9),),
                        cantilever=ae.Cantilever(0.5))
    raise ValueError(f"unknown case {name!r}; known: {CASES}")


def measure(name, preset, repeat):
    """Best-of-``repeat`` CPU time [s] of one simulate call and of its set-up, and the run's stats."""
    from afm_ehd.solvers._setup import serial_blas
    from afm_ehd.solvers.accuracy import controls
    from afm_ehd.solvers.problem import Problem
    from afm_ehd.solvers.time_domain import simulate

    cfg = controls(preset)
    best, setup = np.inf, np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        simulate(make_scene(name), preset=preset)  # imports and first-call caches out of the timing
        for _ in range(repeat):
            c0 = time.process_time()
            res = simulate(make_scene(name), preset=preset)
            best = min(best, time.process_time() - c0)
            with serial_blas():
                c0 = time.process_time()
                Problem(make_scene(name), cfg.resolution, cfg.domain)
                setup = min(setup, time.process_time() - c0)
    return best, setup, res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case (best is shown)")
    ap.add_argument("--quick", action="store_true", help="skip the reference runs (errors) and the heap")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated subset of " + ", ".join(CASES))
    ap.add_argument("--presets", default="fast,default,accurate")
    ap.add_argument("--compare", metavar="PATH", help="also time the package in PATH, alternating runs")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # subprocess mode for --compare
    args = ap.parse_args()
    cases, presets = args.cases.split(","), args.presets.split(",")
    if args.json:
        out = {}
        for name in cases:
            for preset in presets:
                cpu, setup, res = measure(name, preset, args.repeat)
                out[f"{name}/{preset}"] = [cpu, setup, res.stats.steps, res.stats.jacobian_evaluations]
        print(json.dumps(out))
        return
    import afm_ehd.solvers.time_domain as td

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average {load:.1f}, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    if args.compare:
        here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(td.__file__))))
        best = {}
        for _ in range(2):  # alternate old and new, best of both rounds
            for label, path in (("old", args.compare), ("new", here)):
                env = dict(os.environ, PYTHONPATH=path)
                cmd = [sys.executable, os.path.abspath(__file__), "--json", "--repeat", str(args.repeat),
                       "--cases", args.cases, "--presets", args.presets]
                done = subprocess.run(cmd, env=env, capture_output=True, text=True)
                if done.returncode:
                    raise RuntimeError(f"the {label} run ({path}) failed:\n{done.stderr}")
                got = json.loads(done.stdout.splitlines()[-1])
                for key, row in got.items():
                    prev = best.get((label, key))
                    best[(label, key)] = row if prev is None or row[0] < prev[0] else prev
        print(f"{'case':<16} {'preset':<9} {'old cpu [s]':>11} {'new cpu [s]':>11} {'ratio':>6} "
              f"{'old setup':>9} {'new setup':>9} {'old jac':>7} {'new jac':>7}")
        for name in cases:
            for preset in presets:
                o, n = best[("old", f"{name}/{preset}")], best[("new", f"{name}/{preset}")]
                print(f"{name:<16} {preset:<9} {o[0]:11.3f} {n[0]:11.3f} {n[0] / o[0]:6.2f} "
                      f"{o[1]:9.3f} {n[1]:9.3f} {o[3]:7d} {n[3]:7d}")
        return
    print(f"{'case':<16} {'preset':<9} {'cpu [s]':>8} {'setup':>6} {'steps':>6} {'rej':>4} {'newton':>7} "
          f"{'jac':>5} {'heap [MB]':>9} {'F err':>8} {'w err':>8}")
    for name in cases:
        ref = None
        if not args.quick:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = td.simulate(make_scene(name), rtol=1e-7, resolution="default", domain=2.0)
        for preset in presets:
            cpu, setup, res = measure(name, preset, args.repeat)
            heap = f_err = w_err = float("nan")
            if ref is not None:
                # heap in a second run: tracemalloc slows numpy-heavy code two- to threefold
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    tracemalloc.start()
                    td.simulate(make_scene(name), preset=preset)
                    heap = tracemalloc.get_traced_memory()[1] / 1e6
                    tracemalloc.stop()
                f_err = abs(res.force.max() / ref.force.max() - 1)
                w_err = abs(np.abs(res.deflection).max() / np.abs(ref.deflection).max() - 1)
            s = res.stats
            print(f"{name:<16} {preset:<9} {cpu:8.3f} {setup:6.3f} {s.steps:6d} {s.rejected_steps:4d} "
                  f"{s.newton_iterations:7d} {s.jacobian_evaluations:5d} {heap:9.1f} {f_err:8.1e} {w_err:8.1e}")


if __name__ == "__main__":
    main()
