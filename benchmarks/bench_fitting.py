"""Benchmark of the fitting layer: a 3-parameter fit (E, nu, offset) to a 50-gap x 5-frequency G* table.

Run:  python benchmarks/bench_fitting.py [--repeat N]

Scene (the linear_response benchmark's): R = 10 um, mu = 0.1 Pa s, a 1 um
layer of E = 1 MPa, nu = 0.45 on a rigid base (L / sqrt(2 R D) = 0.4-1.4,
where E and nu are both measurable), gaps 5..50 nm recorded 1 nm short
(offset 1 nm), 10 Hz..10 kHz, noise 1 % of |G*| on G' and G''. The fit
starts from the data's own guesses (E from the G'/G'' crossover, nu 0.45
nominal moved to 0.35, offset 0) and is timed from the guess to the
identifiability analysis inclusive. Also: a half-space fit of (E, offset),
and the error of the fit grid (GStarModel's default) against an accurate
linear_response on four scenes, against the 1 % noise.

Target (issue 12, one core): the 3-parameter fit under 5 s.
The machine may be shared: the load average is printed; times are the best of
--repeat, as wall time and as the process's CPU time (BLAS runs single-threaded,
so CPU time is the time on one core and barely depends on the load).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import afm_ehd as ae  # noqa: E402
from afm_ehd.analysis.fitting import GStarData, GStarModel, fit, guess_parameters  # noqa: E402

R, MU = 10e-6, 0.1
GAPS = np.geomspace(5e-9, 50e-9, 50)
FREQS = np.geomspace(10.0, 1e4, 5)
OFFSET, NOISE, TARGET = 1e-9, 0.01, 5.0


def synthetic(wall, seed=0):
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS)
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    rng = np.random.default_rng(seed)
    err = NOISE * mag
    return GStarData(df.gap.to_numpy() - OFFSET, df.frequency.to_numpy(),
                     df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                     df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)


def timed_fit(data, kind, vary, values):
    model = GStarModel(R, kind)
    calls = {"t": 0.0}
    inner = model.predict

    def predict(v, d):
        t0 = time.perf_counter()
        try:
            return inner(v, d)
        finally:
            calls["t"] += time.perf_counter() - t0

    model.predict = predict
    t0, c0 = time.perf_counter(), time.process_time()
    params = guess_parameters(data, model=model, vary=vary, values=values)
    if "nu" in vary:
        params["nu"].value = 0.35
    t_guess = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(data, params, model=model)
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    return res, total, t_guess, calls["t"], model, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-grid-check", action="store_true", help="skip the fit-grid error check (slow)")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores (one used: BLAS serial), load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; python {platform.python_version()}")
    layer = ae.ElasticLayer(1e6, 0.45, 1e-6)
    hs = ae.ElasticHalfSpace(1e6, 0.45)
    print(f"table: {GAPS.size} gaps x {FREQS.size} frequencies, noise {NOISE:.0%} of |G*|, true offset {OFFSET:g} m")
    for label, wall, kind, vary, values, truth in (
            ("layer L=1um: E, nu, offset", layer, "layer", ("E", "nu", "offset"), {"L": 1e-6, "viscosity": MU},
             {"E": 1e6, "nu": 0.45, "offset": OFFSET}),
            ("half-space: E, offset", hs, "half_space", ("E", "offset"), {"nu": 0.45, "viscosity": MU},
             {"E": 1e6, "offset": OFFSET})):
        data = synthetic(wall)
        best = None
        for _ in range(max(1, args.repeat)):
            out = timed_fit(data, kind, vary, values)
            if best is None or out[1] < best[1]:
                best = out
        res, total, t_guess, t_model, model, cpu = best
        print(f"\n{label}: {total:.2f} s wall, {cpu:.2f} s CPU in total (guess {t_guess:.2f} s wall, fit + "
              f"identifiability {total - t_guess:.2f} s), {res.nfev} fit evaluations, {model.evaluations} model "
              f"evaluations in all, model time {t_model:.2f} s ({t_model / total:.0%} of wall); cache "
              f"{model.cache.stats}; target < {TARGET:g} s on one core: "
              f"{'met' if cpu < TARGET else 'NOT met'} by CPU time, {'met' if total < TARGET else 'NOT met'} by wall "
              "time on this (shared) machine")
        for n, t in truth.items():
            print(f"  {n:7s} fitted {res.values[n]:.6g} +/- {res.stderr[n]:.2g}  truth {t:.6g}  "
                  f"({(res.values[n] - t) / res.stderr[n]:+.2f} SE)")
    if args.skip_grid_check:
        return
    print("\nfit grid (GStarModel default) against linear_response(preset='accurate'), max over the table, "
          "in units of |G*| and of the 1 % noise:")
    for label, wall, kind in (("half-space", hs, "half_space"), ("layer 1 um", layer, "layer"),
                              ("layer 50 nm nu=0.3", ae.ElasticLayer(1e6, 0.3, 50e-9), "layer"),
                              ("layer 30 nm nu=0.5", ae.ElasticLayer(1e6, 0.5, 30e-9), "layer")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS, preset="accurate")
        data = GStarData.from_frame(ref, relative_error=NOISE)
        gs, gl = GStarModel(R, kind).predict({"E": wall.youngs_modulus, "nu": wall.poisson_ratio,
                                              "L": getattr(wall, "thickness", 0.0), "viscosity": MU,
                                              "offset": 0.0}, data)
        mag = np.hypot(ref.G_storage, ref.G_loss).to_numpy()
        err = max(np.max(np.abs(gs - ref.G_storage) / mag), np.max(np.abs(gl - ref.G_loss) / mag))
        print(f"  {label:20s} {err:.1e} of |G*| = {err / NOISE:.1e} noise SE")


if __name__ == "__main__":
    main()
