"""Reading instrument files: read_curves against afmformats' own load_data (the issue's target: within 1.2 x).

Run:  python benchmarks/bench_read_curves.py FILE... [--repeat 5]

For each file: afmformats.load_data plus reading every curve's columns (afmformats reads lazily, so its time
without touching the columns would be the headers' only), and read_curves (which does the same read, the checks at
reading, and builds ForceCurve objects). Best of --repeat runs each, alternating. Prints the machine's load too:
the VM is shared, so the ratio is the figure to quote, not the seconds.
"""
from __future__ import annotations

import argparse
import os
import time


def _afmformats(path):
    import afmformats

    group = afmformats.load_data(path)
    for d in group:
        for col in ("force", "height (measured)", "height (piezo)", "time", "segment"):
            if col in d.columns:
                d[col]
    return len(group)


def _ours(path):
    from afm_ehd.io import read_curves

    return len(read_curves(path))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"load before: {os.getloadavg()[0]:.2f}")
    print(f"{'file':58s} {'curves':>6s} {'afmformats s':>12s} {'read_curves s':>13s} {'ratio':>6s}")
    for path in args.files:
        best = {"a": float("inf"), "o": float("inf")}
        n = 0
        for _ in range(args.repeat):
            for key, fn in (("a", _afmformats), ("o", _ours)):
                t = time.perf_counter()
                n = fn(path)
                best[key] = min(best[key], time.perf_counter() - t)
        print(f"{os.path.basename(path)[:58]:58s} {n:6d} {best['a']:12.4f} {best['o']:13.4f} {best['o'] / best['a']:6.2f}")
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
