"""Force-curve benchmarks: map I/O + preprocessing speed, drag-removal speed, DLVO-fit coverage over seeded trials.

Run: ``PYTHONPATH=.:tests python benchmarks/bench_force_curves.py [--trials 100] [--map 64]``
(one core: set OMP_NUM_THREADS=1). Prints Markdown tables for the README.
``--soft [words]`` times only the soft-wall drag removal (stiff half-space, 5 um layer, 100 kPa half-space;
best of 3 in CPU time).
"""
import argparse
import os
import sys
import tempfile
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from afm_ehd.analysis.forcecurves import (DragModel, UnconstrainedParameterWarning, fit_dlvo, preprocess,  # noqa
                                          remove_drag, static_law)
from afm_ehd.io import read_curves, write_curves  # noqa
from afm_ehd.measurements import ForceCurve, ForceMap  # noqa
from reference_curves import Truth, noisy_curve  # noqa


def map_speed(n_side, points=1000):
    rng = np.random.default_rng(0)
    half = points // 2
    z = np.concatenate([np.linspace(1e-6, -150e-9, half), np.linspace(-150e-9, 1e-6, points - half)])
    seg = np.r_[np.zeros(half, int), np.full(points - half, 2)]
    t = np.arange(points) * 1e-4
    curves = []
    for i in range(n_side * n_side):
        d = np.maximum(0.0, -z) + 1e-9 * np.exp(-np.maximum(z, 0) / 10e-9) + rng.normal(0, 0.1e-9, points)
        curves.append(ForceCurve({"time": t, "base_height": z, "deflection": d, "segment": seg},
                                 {"spring_constant": 0.1, "index": i, "grid_index": (i % n_side, i // n_side)}))
    fmap = ForceMap(curves, (n_side, n_side))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "map.h5")
        write_curves(fmap, path)
        t0, c0 = time.perf_counter(), time.process_time()
        back = read_curves(path)
        t1, c1 = time.perf_counter(), time.process_time()
        done = back.apply(preprocess)
        t2, c2 = time.perf_counter(), time.process_time()
    assert len(done) == n_side * n_side
    return (t1 - t0, c1 - c0), (t2 - t1, c2 - c1)


def drag_speed(repeats=20):
    c, _ = noisy_curve(Truth(), 0)
    p = preprocess(c)
    model = DragModel(1e-3)
    remove_drag(p, model)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(repeats):
        remove_drag(p, model)
    return ((time.perf_counter() - t0) / repeats, (time.process_time() - c0) / repeats), len(p)


def soft_drag_speed(cases=None, repeats=3):
    """Wall and CPU time (best of ``repeats``) of one soft-wall drag removal (default tolerance) per wall, with
    the model's output samples, runs, steps and rejected steps."""
    import afm_ehd as ae

    c, _ = noisy_curve(Truth(), 0, white=1e-13, coloured=0.0)
    p = preprocess(c)
    walls = {"stiff half-space, E = 1e12 Pa": ae.ElasticHalfSpace(1e12, 0.3),
             "5 um layer, E = 1 MPa, nu = 0.5": ae.ElasticLayer(1e6, 0.5, 5e-6),
             "half-space, E = 100 kPa, nu = 0.5": ae.ElasticHalfSpace(1e5, 0.5)}
    out = []
    for name, wall in walls.items():
        if cases is not None and not any(k in name for k in cases):
            continue
        model = DragModel(Truth().viscosity, wall=wall, gap_offset=Truth().core, min_separation=2e-9)
        best = (np.inf, np.inf)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                q = remove_drag(p, model)
                best = min(best, (time.process_time() - c0, time.perf_counter() - t0))
        par = q.last_step("remove_drag").parameters
        out.append((name, best[1], best[0], len(p), {k: par.get(k) for k in
                                                     ("model_samples", "model_runs", "model_steps",
                                                      "model_rejected_steps")}))
    return out


def trials(n):
    tr = Truth()
    keys = ("A", "psi", "debye_length", "offset")
    hits = dict.fromkeys(keys, 0)
    fs = []
    for seed in range(n):
        c, z_true = noisy_curve(tr, seed)
        q = remove_drag(preprocess(c), DragModel(tr.viscosity, gap_offset=tr.core))
        shift = q.last_step("zero_separation").parameters["contact"] - z_true
        law = static_law(q)
        fs.append(np.mean(np.abs(law.force - tr.static_force(law.separation + shift)) < 2 * law.force_se))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnconstrainedParameterWarning)
            fit = fit_dlvo(law, separation_range=(2e-9, 200e-9))
        true = {"A": tr.hamaker, "psi": tr.potential, "debye_length": tr.debye_length, "offset": shift}
        for k in keys:
            hits[k] += abs(fit.values[k] - true[k]) < 2 * fit.stderr[k]
    return hits, np.array(fs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--map", type=int, default=64)
    ap.add_argument("--soft", nargs="*", default=None,
                    help="time only the soft-wall drag removal (optionally only walls whose name holds these words)")
    a = ap.parse_args()
    if a.soft is not None:
        print("| soft-wall drag removal, one curve | points | model samples | runs | steps (rejected) | wall time | "
              "CPU time |\n|---|---|---|---|---|---|---|")
        for name, wall_t, cpu_t, n, st in soft_drag_speed(a.soft or None):
            print(f"| {name} | {n} | {st['model_samples']} | {st['model_runs']} | {st['model_steps']} "
                  f"({st['model_rejected_steps']}) | {wall_t:.2f} s | {cpu_t:.2f} s |")
        return
    t_read, t_pre = map_speed(a.map)
    t_drag, n = drag_speed()
    print(f"| task | wall time | CPU time |\n|---|---|---|\n"
          f"| read {a.map}x{a.map} map (1000 points each, afm_ehd HDF5) | {t_read[0]:.2f} s | {t_read[1]:.2f} s |")
    print(f"| preprocess it (baseline, constant-compliance zero, speed) | {t_pre[0]:.2f} s | {t_pre[1]:.2f} s |")
    print(f"| rigid-wall drag removal, one curve of {n} points | {t_drag[0] * 1e3:.1f} ms | {t_drag[1] * 1e3:.1f} ms |")
    if a.trials < 1:
        return
    hits, fs = trials(a.trials)
    print(f"\n{a.trials} seeded trials; F_s(D) within 2 SE: median {np.median(fs):.1%} of separations, "
          f"worst trial {fs.min():.1%}\n")
    print("| parameter | trials with truth within 2 SE |\n|---|---|")
    for k, v in hits.items():
        print(f"| {k} | {v}/{a.trials} ({v / a.trials:.0%}) |")


if __name__ == "__main__":
    main()
