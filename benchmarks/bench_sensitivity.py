"""Forward sensitivities in the force-curve fit (issue 29): cost of a run with its tangent, and the
4-parameter fit with the model's Jacobian against lmfit's forward differences.

Run:  python benchmarks/bench_sensitivity.py [--repeat N] [--skip-fit]

Scene: bench_fitting's force curve (R = 10 um on a k = 5 N/m cantilever in water, 5 um/s from 150 nm to
5 nm and back, 2 x 500 samples, a 5 um layer E = 1 MPa, nu = 0.45, A = 1e-20 J, psi = 40 mV, Debye
length 10 nm, offset 1 nm, noise 0.05 nm); E, A, psi and the offset fitted from E = 0.7 MPa,
A = 0.5e-20 J, psi = 30 mV, offset 0, default tolerance.

1. One model run (``simulate``) against the same run with the sensitivities of the four parameters
   (:func:`afm_ehd.solvers.sensitivity.simulate_sensitivities`), CPU time, best of --repeat.
2. The fit (guess to identifiability analysis inclusive) with lmfit's forward differences (the model's
   Jacobian declined) and with the model's Jacobian (the default), CPU time, best of --repeat;
   the minima and standard errors of the two compared in units of the standard error.

CPU time (time.process_time; BLAS is single-threaded) barely depends on the machine's load, which is
printed; the two variants are run alternately.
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
from bench_fitting import CURVE, synthetic_curve  # noqa: E402

from afm_ehd.analysis.fitting import ForceCurveModel, fit, guess_parameters  # noqa: E402

FREE = ("E", "A", "psi", "offset")
LAWS = ("van_der_waals", "double_layer")


def model_of():
    return ForceCurveModel(CURVE["radius"], "layer", LAWS)


def run_costs(data, truth, repeat):
    model = model_of()
    model.predict(truth, data)  # grid and operator built once, as in a fit
    best = {"run": np.inf, "tangent": np.inf}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(repeat):
            for kind in ("run", "tangent"):
                c0 = time.process_time()
                if kind == "run":
                    model._run(truth, data, None)
                else:
                    model._run(truth, data, FREE)
                best[kind] = min(best[kind], time.process_time() - c0)
    print(f"one run {best['run']:.2f} s CPU; with the sensitivities of {', '.join(FREE)}: {best['tangent']:.2f} s "
          f"= {best['tangent'] / best['run']:.2f} runs (forward differences: {len(FREE)} more runs, "
          f"{1 + len(FREE)} in all)")
    return best


def timed_fit(data, truth, jacobian):
    model = model_of()
    if jacobian == "finite differences":
        model.jacobian = lambda *args: None  # declined: fit falls back to lmfit's forward differences
    params = guess_parameters(data, model=model, vary=FREE,
                              values={k: truth[k] for k in ("viscosity", "nu", "L", "debye_length", "spring_constant")})
    params["E"].value, params["A"].value, params["psi"].value = 0.7e6, 0.5e-20, 0.03
    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(data, params, model=model)
    return res, time.process_time() - c0, model


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-fit", action="store_true")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores (one used: BLAS serial), load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; python {platform.python_version()}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data, truth = synthetic_curve(model_of())
    run_costs(data, truth, max(1, args.repeat))
    if args.skip_fit:
        return
    best = {}
    for _ in range(max(1, args.repeat)):
        for kind in ("finite differences", "model"):
            res, cpu, model = timed_fit(data, truth, kind)
            if kind not in best or cpu < best[kind][1]:
                best[kind] = (res, cpu, model)
    for kind, (res, cpu, model) in best.items():
        print(f"\nfit with {kind} (FitResult.jacobian = {res.jacobian!r}): {cpu:.1f} s CPU, {res.nfev} fit "
              f"evaluations, {model.evaluations} model runs in all, reduced chi-square {res.redchi:.4f}")
        for n in FREE:
            print(f"  {n:7s} {res.values[n]:.8g} +/- {res.stderr[n]:.4g}  (truth {truth[n]:.6g})")
    fd, mj = best["finite differences"][0], best["model"][0]
    print(f"\nCPU ratio (finite differences / model Jacobian): {best['finite differences'][1] / best['model'][1]:.2f}; "
          f"load now {os.getloadavg()[0]:.2f}")
    print("model-Jacobian fit against the finite-difference fit, in units of the latter's standard error:")
    worst = 0.0
    for n in FREE:
        dv = (mj.values[n] - fd.values[n]) / fd.stderr[n]
        ds = (mj.stderr[n] - fd.stderr[n]) / fd.stderr[n]
        worst = max(worst, abs(dv), abs(ds))
        print(f"  {n:7s} minimum {dv:+.4f} SE, standard error {ds:+.4f} SE")
    print(f"largest {worst:.4f} SE; target <= 0.05 SE: {'met' if worst <= 0.05 else 'NOT met'}")


if __name__ == "__main__":
    main()
