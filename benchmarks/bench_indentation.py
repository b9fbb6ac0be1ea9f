"""Benchmark of the closed-form indentation fits (issue 26).

Run:  python benchmarks/bench_indentation.py [--repeat N] [--map N] [--no-identifiability]

Curve: a Hertz paraboloid (R = 5 um, E = 5 kPa, nu = 0.5) on a k = 0.05 N/m
cantilever, 2500 samples of baseline and 2500 of contact (1.5 um deep),
white force noise 20 pN, baseline offset 0.3 nN: 5000 approach samples.
Timed: ``fit_indentation`` from the ForceCurve to the FitResult (tip
position, noise estimate, piecewise contact-point estimate, guess, lmfit,
identifiability analysis), and its parts. Map: N x N such curves with
different noise (default 64 x 64), each with its retract and grid cell, through
``fit_indentation_map`` (Hertz fit of the approach, adhesion of the retract) on one core.

Exact layer: the same probe on a 1 um layer bonded to glass (``exact_layer``, the contact solver's exact
operator), 0.4 um deep (contact radius up to 1.9 thicknesses); timed from a fresh process state (the
correction table of its nu computed inside the timing) and again with the table cached.

Targets (issue 26, one core): one 5000-sample fit under 20 ms; a 64 x 64 map under 60 s; a fit of E and
the contact point with the exact layer model under 10 s.
The machine may be shared: the load average is printed; times are the best of --repeat as CPU time
of the process (BLAS single-threaded, so that is the time on one core).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from threadpoolctl import threadpool_limits  # noqa: E402

from afm_ehd.analysis.indentation import estimate_contact_point, fit_indentation, indentation_data  # noqa: E402
from afm_ehd.measurements import ForceCurve  # noqa: E402
from afm_ehd.physics.indentation import HertzParaboloid  # noqa: E402

K, R, E, ZC = 0.05, 5e-6, 5e3, 4e-6


def curve(seed=0, n=2500, law=None, depth=1.5e-6, grid_index=None, retract=False):
    delta = np.linspace(0.0, depth, n + 1)[1:]
    F = (law or HertzParaboloid(R, E)).force(delta)
    z = np.concatenate([np.linspace(10e-6, ZC + 1e-9, n), ZC - delta - F / K])
    f = np.concatenate([np.zeros(n), F])
    seg = np.zeros(2 * n, dtype=np.int8)
    if retract:  # the approach retraced (elastic, no adhesion): what a force map records
        z, f, seg = np.concatenate([z, z[::-1]]), np.concatenate([f, f[::-1]]), np.concatenate([seg, seg + 1])
    f = f + 3e-10 + 2e-11 * np.random.default_rng(seed).standard_normal(f.size)
    meta = {"spring_constant": K, "source_file": f"bench{seed}"}
    if grid_index is not None:
        meta["grid_index"] = grid_index
    return ForceCurve({"base_height": z, "force": f, "segment": seg}, meta)


def cpu(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--map", type=int, default=64, help="map side N (N x N curves); 0 skips the map")
    ap.add_argument("--no-identifiability", action="store_true", help="time the fits without the Jacobian analysis")
    args = ap.parse_args()
    ident = not args.no_identifiability
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}; python {platform.python_version()}")
    warnings.simplefilter("ignore")
    with threadpool_limits(1):
        c = curve()
        fit_indentation(c, radius=R)  # imports, caches
        t_fit, res = cpu(lambda: fit_indentation(c, radius=R, identifiability=ident), args.repeat)
        data = indentation_data(c)
        t_data, _ = cpu(lambda: indentation_data(c), args.repeat)
        t_cp, _ = cpu(lambda: estimate_contact_point(data, "piecewise"), args.repeat)
        t_dev, _ = cpu(lambda: estimate_contact_point(data, "deviation"), args.repeat)
        print(f"one 5000-sample Hertz fit: {t_fit * 1e3:.1f} ms CPU (target < 20 ms), nfev {res.nfev}, "
              f"E = {res.values['E']:.5g} +/- {res.stderr['E']:.2g} Pa (truth {E:g}), "
              f"identifiability {'on' if ident else 'off'}")
        print(f"  of which: tip position and noise {t_data * 1e3:.2f} ms, piecewise contact estimate "
              f"{t_cp * 1e3:.2f} ms (deviation {t_dev * 1e3:.2f} ms)")
        from afm_ehd.solvers import layer_indentation

        layer_indentation._tables.clear()
        cl = curve(law=layer_indentation.ExactLayerIndentation(R, E, 1e-6, 0.45), depth=0.4e-6)
        layer_indentation._tables.clear()
        t_first, res = cpu(lambda: fit_indentation(cl, "exact_layer", radius=R, thickness=1e-6, nu=0.45,
                                                   identifiability=ident), 1)
        t_cached, _ = cpu(lambda: fit_indentation(cl, "exact_layer", radius=R, thickness=1e-6, nu=0.45,
                                                  identifiability=ident), args.repeat)
        print(f"exact-layer fit of E and the contact point (5000 samples): {t_first:.3f} s CPU with the table "
              f"(target < 10 s), {t_cached * 1e3:.1f} ms with it cached; nfev {res.nfev}, "
              f"E = {res.values['E']:.5g} +/- {res.stderr['E']:.2g} Pa (truth {E:g})")
        if args.map:
            # fit_indentation_map, as a user runs it: every curve of the map with its grid cell, approach and
            # retract (5000 samples each), the Hertz fit of the approach and the adhesion of the retract
            from afm_ehd.analysis.indentation import fit_indentation_map

            n = args.map
            curves = [curve(seed=i + 1, grid_index=(i % n, i // n), retract=True) for i in range(n * n)]
            t = time.process_time()
            w = time.perf_counter()
            fmap = fit_indentation_map(curves, "hertz", radius=R, identifiability=ident)
            t_map, w_map = time.process_time() - t, time.perf_counter() - w
            E_fit = fmap.grid("E")
            print(f"{n} x {n} map (fit_indentation_map, {fmap.fitted} of {n * n} fitted): {t_map:.1f} s CPU, "
                  f"{w_map:.1f} s wall (target < 60 s for 64 x 64); "
                  f"E = {E_fit.mean():.5g} +/- {E_fit.std():.2g} Pa over the map")


if __name__ == "__main__":
    main()
