"""Time and memory of complex_modulus against a plain numpy least-squares fit, in one run.

Run:  python benchmarks/bench_modulus.py [--samples 1000000] [--repeat 3] [--markdown]

The reference is what a user would write by hand: ``np.linalg.lstsq`` on the
design matrix [cos wt, sin wt, 1, t] of the force (one signal, known
frequency).  ``complex_modulus`` is run with its default model (drift order
and harmonic count chosen from the data, drive and force fitted, per-cycle
transient analysis, settling test, residual-spectrum tests) at the same known
frequency, and once with the frequency estimated.  Time is the best of
``--repeat`` runs (perf_counter); memory is the tracemalloc peak of one run
(numpy's allocations are traced) above the inputs.  Target (issue 13):
within 3x of the plain fit in both.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import tracemalloc
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402

from afm_ehd.analysis import complex_modulus  # noqa: E402


def plain_fit(t, h, F, f):
    w = 2 * np.pi * f
    x = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(x, F, rcond=None)
    return coef


def measure(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return best, peak / 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    n, f, spc = args.samples, 137.0, 47.3
    t = np.arange(n) / (spc * f)
    h = 2e-7 + 1e-9 * np.cos(2 * np.pi * f * t + 0.3) + rng.normal(0, 1e-11, n)
    F = -(2.0 + 1.0j) * 1e-9 * np.exp(1j * (2 * np.pi * f * t + 0.3))
    F = F.real + 1e-12 * t + rng.normal(0, 2e-10, n)
    warnings.simplefilter("ignore", UserWarning)
    rows = []
    ref_t, ref_m = measure(lambda: plain_fit(t, h, F, f), args.repeat)
    rows.append(["numpy lstsq [cos, sin, 1, t], force only", f"{ref_t:.3f}", f"{ref_m:.0f}", "1.0", "1.0"])
    for label, kw in (("complex_modulus, frequency given (default model)", dict(frequency=f)),
                      ("complex_modulus, frequency estimated", dict())):
        dt, mem = measure(lambda kw=kw: complex_modulus(t, h, F, **kw), args.repeat)
        rows.append([label, f"{dt:.3f}", f"{mem:.0f}", f"{dt / ref_t:.2f}", f"{mem / ref_m:.2f}"])
    print(f"{n} samples, {spc} samples per cycle; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}")
    print_table(["fit", "time [s]", "peak memory [MB]", "time / plain", "memory / plain"], rows,
                markdown=args.markdown)


if __name__ == "__main__":
    main()
