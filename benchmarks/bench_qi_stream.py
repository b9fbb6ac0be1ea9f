"""Big JPK QI maps read curve by curve (read_curves(path, lazy=True)): peak memory against file size, and read time
against afmformats' own reading of the same file.

Run:  python benchmarks/bench_qi_stream.py [--sizes 20 80 320 500] [--afmformats-curves 250 1000] [--dir /tmp/...]

The maps are the real QI file of tests/data (4 curves of 2 x 300 samples, 13.4 kB a curve in the archive) tiled
to the size asked (tests/jpk_synth.tile_jpk_map: every curve at its own grid cell, data copied byte for byte).

Memory: each measurement runs in a fresh interpreter that opens the map lazily and iterates over every curve,
reading its arrays; it reports the peak resident memory (VmHWM of /proc/self/status) after the imports, after the
opening and at the end, and tracemalloc's peak of Python allocations during the iteration alone.

Time: CPU time (time.process_time, best of --repeat, in fresh interpreters alternating) of
  afmformats: afmformats.load_data plus reading every curve's columns (afmformats reads lazily);
  lazy:       read_curves(path, lazy=True) and iterating over every curve (ForceCurve objects, checks included);
  eager:      read_curves(path) (afmformats underneath, all curves built).
afmformats' time grows with the square of the number of curves (it searches the archive's whole file list for every
segment and channel), so it is timed on the smaller maps only (--afmformats-curves).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
QI = os.path.join(ROOT, "tests", "data", "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data")
BYTES_PER_CURVE = 13_400

_CHILD = r"""
import os, sys, time, tracemalloc
def hwm():
    with open("/proc/self/status") as fh:
        return next(int(l.split()[1]) * 1024 for l in fh if l.startswith("VmHWM"))
mode, path = sys.argv[1], sys.argv[2]
import numpy, afm_ehd.io
from afm_ehd.io import read_curves
m0 = hwm()
t0 = time.process_time()
if mode == "afmformats":
    import afmformats
    group = afmformats.load_data(path)
    for d in group:
        for col in ("force", "height (measured)", "height (piezo)", "time", "segment"):
            d[col]
    n = len(group)
    m1 = hwm()
elif mode == "eager":
    n = len(read_curves(path))
    m1 = hwm()
else:
    fmap = read_curves(path, lazy=True)
    m1 = hwm()
    if mode == "lazy-traced":
        tracemalloc.start()
    n = 0
    for c in fmap:
        n += 1
t = time.process_time() - t0
peak = tracemalloc.get_traced_memory()[1] if tracemalloc.is_tracing() else -1
print(n, t, m0, m1, hwm(), peak)
"""


def _child(mode, path):
    env = {**os.environ, "PYTHONPATH": ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", _CHILD, mode, path], capture_output=True, text=True, env=env,
                         check=True)
    n, t, m0, m1, m2, peak = out.stdout.split()
    return int(n), float(t), int(m0), int(m1), int(m2), int(peak)


def _build(folder, n):
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from jpk_synth import tile_jpk_map

    path = os.path.join(folder, f"qi_{n}.jpk-qi-data")
    if not os.path.exists(path):
        t = time.time()
        tile_jpk_map(QI, path + ".part", n)
        os.replace(path + ".part", path)
        print(f"  built {path}: {os.path.getsize(path) / 1e6:.1f} MB in {time.time() - t:.0f} s", flush=True)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="*", default=[20, 80, 320, 500], help="map sizes [MB]")
    ap.add_argument("--afmformats-curves", type=int, nargs="*", default=[250, 1000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dir", default=os.path.join(tempfile.gettempdir(), "afm_ehd_qi_bench"))
    args = ap.parse_args(argv)
    os.makedirs(args.dir, exist_ok=True)
    print(f"load before: {os.getloadavg()}; {os.cpu_count()} cores")
    print("\n# read time, CPU s (best of %d)" % args.repeat)
    print(f"{'curves':>7s} {'MB':>6s} {'afmformats':>10s} {'lazy':>8s} {'eager':>8s} {'lazy/afmf':>9s} {'eager/afmf':>10s}")
    for n in args.afmformats_curves:
        path = _build(args.dir, n)
        best = {m: float("inf") for m in ("afmformats", "lazy", "eager")}
        for _ in range(args.repeat):
            for m in best:
                best[m] = min(best[m], _child(m, path)[1])
        print(f"{n:7d} {os.path.getsize(path) / 1e6:6.1f} {best['afmformats']:10.2f} {best['lazy']:8.2f} "
              f"{best['eager']:8.2f} {best['lazy'] / best['afmformats']:9.3f} "
              f"{best['eager'] / best['afmformats']:10.3f}", flush=True)
    print("\n# lazy iteration over every curve: memory (MB) and CPU time")
    print(f"{'curves':>7s} {'file MB':>8s} {'imports':>8s} {'opened':>7s} {'end':>7s} {'end-imp':>8s} "
          f"{'traced peak':>11s} {'CPU s':>7s} {'ms/curve':>8s}")
    for mb in args.sizes:
        n = int(mb * 1e6 / BYTES_PER_CURVE)
        path = _build(args.dir, n)
        got, t, m0, m1, m2, _ = _child("lazy", path)
        _, _, _, _, _, peak = _child("lazy-traced", path)
        assert got == n
        print(f"{n:7d} {os.path.getsize(path) / 1e6:8.1f} {m0 / 1e6:8.1f} {m1 / 1e6:7.1f} {m2 / 1e6:7.1f} "
              f"{(m2 - m0) / 1e6:8.1f} {peak / 1e6:11.3f} {t:7.1f} {1e3 * t / n:8.2f}", flush=True)
    print(f"\nload after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
