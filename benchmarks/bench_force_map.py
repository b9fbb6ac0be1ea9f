"""Benchmark of a force-map DLVO fit batch: serially and on a LocalCluster of single-threaded workers.

Run:  python benchmarks/bench_force_map.py [--size 16] [--workers 2] [--markdown] [--plot docs/force_map_example.png]

Map: size x size synthetic colloidal-probe curves from the independent
generator of ``tests/reference_curves.py`` (R = 2.5 um, k = 0.1 N/m, 5 um/s
in water, A = 1e-20 J, Debye length 10 nm, hard wall at 1 nm; 8800 samples
per curve, white plus coloured noise, a new noise seed per curve), with the
surface potential 30 mV inside a disk of radius size/4 about the map's
centre and 40 mV outside (not higher: at 50 mV the double layer at the hard
wall pushes harder than the 40 nm push of the ramp, the tip never reaches
hard contact, and every such curve fails with ContactPointError). Each task (kind ``dlvo_fit``) preprocesses its
curve, removes the rigid-wall drag, takes the approach's static law and fits
the DLVO model over D = 2-200 nm with all four parameters free (about 0.1 s
of CPU per curve).

Figures: serial time (one core, in a process of its own without a cluster), the batch time on a
LocalCluster of --workers worker processes (without and with the cluster's
start-up), parallel efficiency = serial / (workers x parallel) in wall time
and in CPU time spent in tasks, peak memory per worker process, the load
average before and after (efficiency needs an idle machine; with other work
running the wall-time figures are lower bounds), whether the two stores are
bitwise identical, and how many cells recover the true potential within 2 SE.
Serial and parallel runs alternate --repeat times (default 3) and the best
of each counts (this VM's speed drifts by +-20 % over minutes); each
repeat's efficiency is printed too, with where the parallel run's CPU time
went (tasks, workers outside tasks, the client: store writes, scheduler,
nannies, transfers) and each worker's busy share and idle time at the start
and end. The ceiling (skip it with --no-ceiling): the same tasks in two
plain processes without dask, each taking every other curve, timed alone
and side by side; its efficiency is what the two cores give when both
compute (shared caches, memory bandwidth, the host), so the gap between it
and the dask figure is dask's and the client's share. Short tasks
go to the workers in chunks of about 0.5 s of work (``run_batch``'s
``chunk_size``, chosen from the measured task times).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
from _table import print_table  # noqa: E402
from bench_batch import identical, load, report_runs, timed_runs  # noqa: E402
from reference_curves import Truth, noisy_curve  # noqa: E402

from afm_ehd.batch import force_map_tasks, map_grid, plot_map  # noqa: E402
from afm_ehd.measurements import ForceMap  # noqa: E402

DRAG = {"viscosity": 1e-3, "gap_offset": 1e-9}
FIT = {"separation_range": (2e-9, 200e-9)}


def potential_of(ix, iy, n):
    c = (n - 1) / 2
    return 0.03 if (ix - c) ** 2 + (iy - c) ** 2 <= (n / 4) ** 2 else 0.04


def synthetic_map(n) -> ForceMap:
    curves = []
    for i in range(n * n):
        ix, iy = i % n, i // n
        c, _ = noisy_curve(Truth(potential=potential_of(ix, iy, n)), seed=i)
        curves.append(c.with_metadata(grid_index=(ix, iy), position=(ix * 1e-6, iy * 1e-6), index=i))
    return ForceMap(curves, (n, n))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=16, help="map of size x size curves")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="alternating serial/parallel runs; the best of each counts")
    ap.add_argument("--no-ceiling", action="store_true",
                    help="skip the ceiling: the same tasks in plain processes without dask, alone and side by side")
    ap.add_argument("--from-file", action="store_true",
                    help="write the map to an afm_ehd HDF5 file first and give the batch its path: each worker reads "
                         "the file once, instead of the client shipping every curve")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--plot", default="", help="save the fitted-potential map to this PNG")
    args = ap.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"numpy {np.__version__}; load average {load()} (1, 5, 15 min) before")
    t0 = time.perf_counter()
    fmap = synthetic_map(args.size)
    print(f"map: {len(fmap)} curves of {len(fmap[0])} samples made in {time.perf_counter() - t0:.1f} s")
    with tempfile.TemporaryDirectory() as tmp:
        if args.from_file:
            from afm_ehd.io.curves_hdf5 import write_curves_hdf5

            map_path = os.path.join(tmp, "map.h5")
            write_curves_hdf5(fmap, map_path)
            tasks = force_map_tasks(map_path, "dlvo_fit", drag=DRAG, fit=FIT)
            print(f"tasks read the map from {os.path.getsize(map_path) / 2**20:.0f} MB of HDF5")
        else:
            tasks = force_map_tasks(fmap, "dlvo_fit", drag=DRAG, fit=FIT)
        res = timed_runs(tasks, tmp, args.workers, args.repeat, "afm_ehd.analysis.forcecurves",
                         ceiling=not args.no_ceiling)
        ser_times, par_times, t_start = res["serial"], res["parallel"], res["start"]
        ser_path, par_path, ser_table, table = res["ser_path"], res["par_path"], res["ser_table"], res["table"]
        t_ser, t_par = min(ser_times), min(par_times)
        t_total = t_par + t_start
        same = identical(ser_path, par_path)
        psi, se = map_grid(table, "potential"), map_grid(table, "potential_se")
        if args.plot:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
            plot_map(table, "potential", scale=1e-3, unit="mV", ax=a1)
            a1.set_title(f"fitted potential, {args.size} x {args.size} map")
            plot_map(table, "debye_length", scale=1e-9, unit="nm", ax=a2, cmap="magma")
            a2.set_title("fitted Debye length (true 10 nm)")
            fig.tight_layout()
            fig.savefig(args.plot, dpi=90)
            print(f"plot saved to {args.plot}")
    truth = np.array([[potential_of(ix, iy, args.size) for ix in range(args.size)] for iy in range(args.size)])
    hits = int(np.sum(np.abs(psi - truth) < 2 * se))
    rss = table.groupby("worker").peak_rss.max() / 2**20
    eff = t_ser / (args.workers * t_par)
    eff_cpu = ser_table.cpu_time.sum() / table.cpu_time.sum()
    rows = [[str(len(tasks)), "1 (serial)", f"{t_ser:.1f}", "-", f"{ser_table.cpu_time.sum():.1f}", "-", "-",
             f"{ser_table.peak_rss.max() / 2**20:.0f}"],
            [str(len(tasks)), str(args.workers), f"{t_par:.1f}", f"{t_total:.1f}", f"{table.cpu_time.sum():.1f}",
             f"{eff:.0%}", f"{eff_cpu:.0%}", f"{rss.max():.0f}"]]
    n_ok, n_par_ok = int(ser_table.status.eq("ok").sum()), int(table.status.eq("ok").sum())
    print(f"{args.size} x {args.size} force-map DLVO fit ({n_ok} ok, {len(tasks) - n_ok} failed serially; "
          f"{n_par_ok} ok, {len(tasks) - n_par_ok} failed in parallel):")
    print(f"best of {args.repeat} alternating runs: serial " + ", ".join(f"{t:.1f}" for t in ser_times)
          + " s; parallel " + ", ".join(f"{t:.1f}" for t in par_times) + " s")
    print_table(["curves", "workers", "batch [s]", "incl. cluster start [s]", "CPU time in tasks [s]",
                 "efficiency, wall", "efficiency, CPU time", "peak RSS per worker [MB]"], rows, args.markdown)
    print(f"cluster start-up {t_start:.1f} s; peak RSS per worker [MB]: "
          + ", ".join(f"{v:.0f}" for v in rss.to_numpy()) + "; results bitwise identical to serial: " + str(same))
    for name, t in (("serial", ser_table), ("parallel", table)):
        print(f"{name:>8}: per task median wall {np.median(t.wall_time) * 1e3:.0f} ms, CPU "
              f"{np.median(t.cpu_time) * 1e3:.0f} ms; CPU share of the tasks' wall time "
              f"{t.cpu_time.sum() / t.wall_time.sum():.0%}")
    report_runs(res, args.workers, ser_table, table)
    # the last serial run's own time: ser_table is its store (the best run may be another repeat)
    outside = (ser_times[-1] - ser_table.wall_time.sum()) / len(tasks)
    print(f"serial work per task outside the task (last serial batch time - its task times, mostly writing the "
          f"record): {outside * 1e3:.1f} ms")
    print(f"true potential within 2 SE in {hits} / {psi.count()} cells")
    print(f"load average {load()} after")


if __name__ == "__main__":
    main()
