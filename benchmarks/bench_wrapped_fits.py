"""CPU time of the fit wrappers of analysis.forcecurves (fit_dlvo, fit_force_law, fit_slip), optionally beside
another checkout of the package (e.g. the release before the wrappers went through analysis.fitting).

Run:  python benchmarks/bench_wrapped_fits.py [--repeat N] [--compare PATH_TO_OTHER_CHECKOUT]

Cases: a DLVO law (60 separations 2..60 nm, R = 2.5 um, A = 1e-20 J, psi = 30 mV, Debye length 10 nm,
offset 1 nm, noise 2 % + 2 pN) fitted from 0.7 x the truth; a hydration law (80 separations 0.2..3 nm,
50 pN noise, P0 and lambda free from 5e6 Pa and 0.6 nm); drag forces at three speeds (40 gaps each,
20..500 nm, b = 10 nm on both surfaces, 1 % + 0.1 pN noise), b and the viscosity free. Each figure is the
best of --repeat rounds of 15 fits, CPU time of one process (single-threaded BLAS); with --compare the
two checkouts run alternately in fresh processes, round by round, so a drift of the machine's speed
reaches both.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CHILD = r"""
import json, time, warnings
import numpy as np
import afm_ehd as ae
from afm_ehd.analysis.forcecurves import (StaticForceLaw, dlvo_force, fit_dlvo, fit_force_law, fit_slip,
                                          force_law_force, slip_drag)
rng = np.random.default_rng(1)
D = np.linspace(2e-9, 60e-9, 60)
F = dlvo_force(D, 2.5e-6, 1e-20, 0.03, 10e-9, 1e-9)
se = 0.02 * abs(F) + 2e-12
dlvo = StaticForceLaw(D, F + se * rng.standard_normal(D.size), se, "binned", 2.5e-6)
D2 = np.linspace(0.2e-9, 3e-9, 80)
F2 = force_law_force([ae.Hydration(2e7, 0.3e-9)], D2, 5e-6) + 50e-12 * rng.standard_normal(D2.size)
hyd = StaticForceLaw(D2, F2, np.full(D2.size, 50e-12), "approach", 5e-6)
v = np.repeat([-1e-6, -5e-6, -2e-5], 40)
Ds = np.tile(np.linspace(20e-9, 500e-9, 40), 3)
Fd = slip_drag(Ds, v, 1e-3, 2.5e-6, 10e-9)
sd = 0.01 * abs(Fd) + 1e-13
Fn = Fd + sd * rng.standard_normal(Fd.size)
cases = {
    "fit_dlvo": lambda: fit_dlvo(dlvo, hamaker=0.7e-20, potential=0.021, debye_length=7e-9),
    "fit_force_law": lambda: fit_force_law(ae.Hydration(5e6, 0.6e-9), hyd, vary=("contact_pressure", "decay_length")),
    "fit_slip": lambda: fit_slip(Ds, v, Fn, sd, 2.5e-6),
}
out = {}
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for name, f in cases.items():
        f()
        t = time.process_time()
        for _ in range(15):
            f()
        out[name] = (time.process_time() - t) / 15
print(json.dumps(out))
"""


def run(path):
    env = dict(os.environ, PYTHONPATH=path, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--compare", default=None, metavar="PATH", help="another checkout to time alternately")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    trees = {"this": ROOT} | ({"other": os.path.abspath(args.compare)} if args.compare else {})
    best = {k: {} for k in trees}
    for _ in range(args.repeat):
        for label, path in trees.items():
            for name, t in run(path).items():
                best[label][name] = min(t, best[label].get(name, float("inf")))
    print(f"load average {os.getloadavg()[0]:.2f}; CPU ms per fit, best of {args.repeat} rounds of 15")
    for name in best["this"]:
        line = f"  {name:14s} this {1e3 * best['this'][name]:7.2f}"
        if "other" in best:
            o = best["other"][name]
            line += f"   other {1e3 * o:7.2f}   ratio this/other {best['this'][name] / o:.2f}"
        print(line)


if __name__ == "__main__":
    main()
