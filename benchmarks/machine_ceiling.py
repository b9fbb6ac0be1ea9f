"""What two cores of this machine give two independent processes, without afm_ehd or dask.

Run:  python benchmarks/machine_ceiling.py [--rounds 5] [--seconds 2] [--workers 2]

Each round times a fixed amount of work in one process alone, then the same
work in --workers processes side by side, for two kinds of work: a pure
Python integer loop (the interpreter; no memory traffic beyond L1) and a
NumPy loop of small-array arithmetic (about 1 MB in use, like a force-curve
fit). The efficiency (alone / side by side, the same formula as the batch
benchmarks' serial / (workers x parallel)) is the most a parallel batch can
reach at that moment. Below 100 % on an otherwise idle machine it is the
hardware or the host: on this project's 2-core KVM guest it spans about
70-100 % from minute to minute even for the pure Python loop, whose working
set fits in L1, so shared caches are not the cause; the vCPUs share the
host's cores with other guests. Run it next to bench_batch.py and
bench_force_map.py to read their efficiencies against it.
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time

import numpy as np


def python_loop(n):
    s = 0
    for i in range(n):
        s += i * i % 7
    return s


def numpy_loop(n):
    a = np.linspace(0.0, 1.0, 16384)
    for _ in range(n):
        a = np.sqrt(a * a + 1.0) - 0.999
    return float(a[0])


KINDS = {"pure Python loop": python_loop, "NumPy loop (1 MB arrays)": numpy_loop}


def _timed(fn, n, out):
    t0 = time.perf_counter()
    fn(n)
    out.put(time.perf_counter() - t0)


def run(fn, n, workers):
    """Wall times [s] of ``workers`` processes each running fn(n), started together."""
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    procs = [ctx.Process(target=_timed, args=(fn, n, q)) for _ in range(workers)]
    for p in procs:
        p.start()
    times = [q.get() for _ in procs]
    for p in procs:
        p.join()
    return times


def calibrate(fn, seconds):
    n = 1000
    while True:
        t = run(fn, n, 1)[0]
        if t > 0.2:
            return max(1, int(n * seconds / t))
        n *= 4


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=2.0, help="work per process, timed alone")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    for name, value, ok, rule in (("--rounds", args.rounds, args.rounds >= 1, ">= 1"),
                                  ("--seconds", args.seconds, args.seconds > 0, "> 0"),
                                  ("--workers", args.workers, args.workers >= 2, ">= 2")):
        if not ok:
            ap.error(f"{name} must be {rule}, got {value}")
    print(f"{os.cpu_count()} cores; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} before")
    for name, fn in KINDS.items():
        n = calibrate(fn, args.seconds)
        effs = []
        for r in range(args.rounds):
            alone = run(fn, n, 1)[0]
            together = max(run(fn, n, args.workers))
            effs.append(alone / together)
            print(f"{name}, round {r + 1}: alone {alone:.2f} s, {args.workers} side by side {together:.2f} s "
                  f"-> {effs[-1]:.1%}", flush=True)
        print(f"{name}: efficiency min {min(effs):.1%}, median {np.median(effs):.1%}, max {max(effs):.1%}")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} after")


if __name__ == "__main__":
    main()
