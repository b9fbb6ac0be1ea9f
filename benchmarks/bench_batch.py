"""Benchmark of afm_ehd.batch: a sweep of scenes serially and on a LocalCluster of single-threaded workers.

Run:  python benchmarks/bench_batch.py [--tasks 64] [--workers 2] [--markdown] [--ceiling] [--quick]

Sweep: ``simulate`` (preset "default", one cycle, 64 samples) of a sphere
(R = 10 um, mu = 0.1 Pa s) oscillating at D = 20 nm, h0 = 5 nm against an
elastic half-space (nu = 0.45), over a grid of Young's moduli (0.3 - 3 MPa)
and frequencies (100 Hz - 3 kHz); each task takes 0.2 - 1 s on one core.

Figures: serial time (one core, in a process of its own without a cluster), the batch time on a
LocalCluster of --workers single-threaded worker processes (without and with
the cluster's start-up, which includes importing afm_ehd on the workers), parallel efficiency = serial / (workers x parallel),
peak memory per worker process (largest ``peak_rss`` of its tasks), per-task
wall and CPU time (their ratio is the share of a core a task got), and what
the per-worker discretisation memo saves on a Hamaker sweep over one layer
(every task asks for the same grid and wall operator). Results of the two runs
are checked to be bitwise identical. Serial and parallel runs alternate
--repeat times (default 3) and the best of each counts: this VM's speed
drifts by +-20 % over minutes. Each repeat's efficiency is printed as well,
with the CPU time of this process (client, scheduler, nannies, store
writes) and of the workers, and each worker's busy share and idle time;
--ceiling also times the tasks in plain processes without dask, alone and
side by side (:class:`Ceiling`), between the repeats.

The 16 x 16 force-map fit of the issue is benchmarks/bench_force_map.py.

Efficiency needs an idle machine: the load average (os.getloadavg) is
printed before and after; with other work running the figures are lower
bounds.
"""
from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import tempfile
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402

import afm_ehd as ae  # noqa: E402
from afm_ehd.batch import (BatchStore, linear_response_tasks, local_cluster, run_batch, scene_grid,  # noqa: E402
                           simulate_tasks)


def sweep_tasks(n):
    base = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 5e-9, 1e3))
    n_e = int(np.ceil(np.sqrt(n)))
    n_f = int(np.ceil(n / n_e))
    grid = scene_grid(base, {"wall.youngs_modulus": np.geomspace(3e5, 3e6, n_e),
                             "motion.frequency": np.geomspace(100.0, 3e3, n_f)})[:n]
    return simulate_tasks(grid, samples=64)


def memo_tasks(n):
    base = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                    ae.Oscillation(20e-9, 5e-9, 1e3), (ae.VanDerWaals(1e-20),))
    grid = scene_grid(base, {"surface_forces.van_der_waals.hamaker": np.geomspace(1e-21, 1e-20, n)})
    return simulate_tasks(grid, preset="fast", samples=32)


def memo_lr_tasks(n):
    base = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                    ae.Oscillation(20e-9, 5e-9, 1e3), (ae.VanDerWaals(1e-20),))
    grid = scene_grid(base, {"surface_forces.van_der_waals.hamaker": np.geomspace(1e-21, 1e-20, n)})
    return linear_response_tasks(grid, np.geomspace(5e-9, 50e-9, 20), [1e2, 1e3, 1e4])


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def identical(path_a, path_b) -> bool:
    with BatchStore.open(path_a) as a, BatchStore.open(path_b) as b:
        if sorted(a.keys()) != sorted(b.keys()):
            return False
        for k in a.keys():
            ra, rb = a.record(k), b.record(k)
            for name, va in ra.data.items():
                vb = rb.data[name]
                same = va.tobytes() == vb.tobytes() if isinstance(va, np.ndarray) else va == vb
                if not same:
                    return False
    return True


def _children_cpu() -> float:
    """CPU time [s] of this process's child processes (the LocalCluster's workers)."""
    import psutil

    total = 0.0
    for ch in psutil.Process().children(recursive=True):
        try:
            t = ch.cpu_times()
        except psutil.Error:
            continue
        total += t.user + t.system
    return total


def _warmed_tasks(path, results):
    """In a plain benchmark process: the tasks pickled at ``path``, after one untimed run (imports, caches)."""
    import pickle
    import warnings as _w

    from afm_ehd.batch.runner import execute

    _w.simplefilter("ignore")
    with open(path, "rb") as fh:
        tasks = pickle.load(fh)
    execute(tasks[0].spec.run, tasks[0].inputs, tasks[0].options)
    results.put("ready")
    return tasks


def _ceiling_worker(path, commands, results):
    """A plain process (no dask) that runs its share of the tasks (pickled at ``path``) as the serial path does."""
    from threadpoolctl import threadpool_limits

    from afm_ehd.batch.runner import execute

    tasks = _warmed_tasks(path, results)
    while commands.get():
        t0, c0 = time.perf_counter(), time.process_time()
        with threadpool_limits(limits=1):
            for t in tasks:
                execute(t.spec.run, t.inputs, t.options, limit_threads=False)
        results.put((time.perf_counter() - t0, time.process_time() - c0))


def _serial_worker(path, commands, results):
    """A plain process (no dask, no cluster) that runs the whole batch serially, as a user without dask would."""
    tasks = _warmed_tasks(path, results)
    while True:
        store = commands.get()
        if not store:
            return
        t0, c0 = time.perf_counter(), time.process_time()
        summary = run_batch(tasks, store, parallel=False, progress=False)
        results.put((time.perf_counter() - t0, time.process_time() - c0, summary.failed))


class SerialProcess:
    """The serial reference: ``run_batch(parallel=False)`` in a process of its own, with no cluster in it.

    Run in the benchmark's own process, the serial batch shared it with the
    LocalCluster's scheduler, nannies and client threads, which took the GIL
    for their periodic work even with the cluster idle: the same serial batch
    took about 5 % longer there (16 x 16 force map, best of 6: 7.65 s
    against 7.18 s), which flattered the parallel efficiency.
    """

    def __init__(self, tasks, tmp):
        import multiprocessing as mp
        import pickle

        path = os.path.join(tmp, "serial_tasks.pkl")
        with open(path, "wb") as fh:
            pickle.dump(tasks, fh, protocol=pickle.HIGHEST_PROTOCOL)
        ctx = mp.get_context("spawn")
        self.cmd, self.res = ctx.Queue(), ctx.Queue()
        self.proc = ctx.Process(target=_serial_worker, args=(path, self.cmd, self.res), daemon=True)
        self.proc.start()
        assert self.res.get(timeout=600) == "ready"

    def run(self, store):
        """(wall time [s], CPU time [s], failed tasks) of one serial batch into ``store``."""
        self.cmd.put(os.fspath(store))
        return self.res.get()

    def close(self):
        self.cmd.put("")
        self.proc.join(timeout=30)


class Ceiling:
    """What this machine allows without dask: ``workers`` plain processes, each running ``tasks[i::workers]``.

    :meth:`measure` times each share alone (one process running at a time) and
    all at once; the ceiling efficiency, (sum of the alone times) / (workers x
    the slowest of the simultaneous ones), is what the cores give when they
    run side by side (shared caches, memory bandwidth, the host's
    scheduling), with no scheduler, transfers or store writes.
    """

    def __init__(self, tasks, workers, tmp):
        import multiprocessing as mp
        import pickle

        ctx = mp.get_context("spawn")
        self.procs = []
        for i in range(workers):
            # through a file: handing the tasks to Process would pickle them into memory here, which raised
            # this process's peak RSS (reported as the serial run's) by 140 MB for the force map
            path = os.path.join(tmp, f"ceiling{i}.pkl")
            with open(path, "wb") as fh:
                pickle.dump(tasks[i::workers], fh, protocol=pickle.HIGHEST_PROTOCOL)
            cmd, res = ctx.Queue(), ctx.Queue()
            p = ctx.Process(target=_ceiling_worker, args=(path, cmd, res), daemon=True)
            p.start()
            self.procs.append((p, cmd, res))
        for _, _, res in self.procs:
            assert res.get(timeout=600) == "ready"

    def measure(self) -> dict:
        alone = []
        for _, cmd, res in self.procs:
            cmd.put(True)
            alone.append(res.get())
        for _, cmd, _ in self.procs:
            cmd.put(True)
        both = [res.get() for _, _, res in self.procs]
        n = len(self.procs)
        return {"alone": alone, "together": both,
                "efficiency": sum(w for w, _ in alone) / (n * max(w for w, _ in both)),
                "cpu_efficiency": sum(c for _, c in alone) / sum(c for _, c in both)}

    def close(self):
        for p, cmd, _ in self.procs:
            cmd.put(False)
            p.join(timeout=30)


def timeline(outcomes, t0: float, t1: float) -> dict:
    """Per worker: tasks, busy share of [t0, t1] (wall clock), idle before the first and after the last task [s]."""
    out = {}
    for o in outcomes:
        out.setdefault(o["worker"], []).append((o["started"], o["started"] + o["wall_time"]))
    return {w: {"tasks": len(v), "busy": sum(b - a for a, b in v) / (t1 - t0), "idle_start": min(a for a, _ in v) - t0,
                "idle_end": t1 - max(b for _, b in v)} for w, v in out.items()}


def timed_runs(tasks, tmp, workers, repeat, warm_module, ceiling=False) -> dict:
    """Serial and cluster runs of ``tasks``, ``repeat`` times each, alternating.

    This VM's speed drifts by +-20 % over minutes (other guests on the host),
    so one serial and one parallel run taken a minute apart can disagree by
    more than the effect measured; alternating and keeping the best of each
    (as timeit does) removes most of that. Each repeat also records the CPU
    time of this process (the client, the scheduler and the nannies of the
    LocalCluster, the store writes) and of the worker processes, and the
    workers' timeline; with ``ceiling`` each repeat also measures
    :class:`Ceiling` (the same tasks in ``workers`` plain processes). The
    serial runs take place in a :class:`SerialProcess`, away from the cluster.

    Returns a dict: ``serial``, ``parallel`` (lists of batch times [s]),
    ``start`` (cluster start-up [s]), ``runs`` (per repeat: ``client_cpu``,
    ``workers_cpu``, ``serial_cpu`` [s], ``timeline``, ``ceiling``),
    ``ser_path``, ``par_path`` (the last stores) and their tables
    ``ser_table``, ``table``.
    """
    from distributed import Client

    res = {"serial": [], "parallel": [], "runs": []}
    t0 = time.perf_counter()
    ceil = Ceiling(tasks, workers, tmp) if ceiling else None
    serial = SerialProcess(tasks, tmp)
    try:
        with local_cluster(workers, dashboard=False) as cluster, Client(cluster) as client:
            client.wait_for_workers(workers)
            client.run(importlib.import_module, warm_module)  # start-up, not batch time: imports on workers
            res["start"] = time.perf_counter() - t0
            for r in range(repeat):
                run = {}
                ser_path, par_path = os.path.join(tmp, f"serial{r}.h5"), os.path.join(tmp, f"parallel{r}.h5")
                wall, cpu, ser_failed = serial.run(ser_path)
                res["serial"].append(wall)
                run["serial_cpu"] = cpu
                outcomes = []
                c1, w1, t1, wall1 = time.process_time(), _children_cpu(), time.perf_counter(), time.time()
                par = run_batch(tasks, par_path, client=client, progress=False,
                                callback=lambda task, o: outcomes.append(o))
                res["parallel"].append(time.perf_counter() - t1)
                run.update(client_cpu=time.process_time() - c1, workers_cpu=_children_cpu() - w1,
                           timeline=timeline(outcomes, wall1, time.time()))
                assert ser_failed == par.failed, (ser_failed, par.failed)
                run["ceiling"] = ceil.measure() if ceil is not None else None
                res["runs"].append(run)
    finally:
        serial.close()
        if ceil is not None:
            ceil.close()
    res["ser_path"], res["par_path"] = ser_path, par_path
    for name, path in (("ser_table", ser_path), ("table", par_path)):
        with BatchStore.open(path) as st:
            res[name] = st.table()
    return res


def report_runs(res, workers, ser_table, table):
    """Print each repeat's efficiency, where the parallel run's CPU went, the workers' idle time and the ceiling."""
    for r, (ts, tp, run) in enumerate(zip(res["serial"], res["parallel"], res["runs"])):
        line = (f"repeat {r + 1}: serial {ts:.2f} s, {workers} workers {tp:.2f} s -> efficiency {ts / (workers * tp):.1%}"
                f"; CPU [s]: serial process {run['serial_cpu']:.2f}, parallel: workers {run['workers_cpu']:.2f} + "
                f"client {run['client_cpu']:.2f} -> CPU efficiency "
                f"{run['serial_cpu'] / (run['workers_cpu'] + run['client_cpu']):.1%}")
        c = run["ceiling"]
        if c is not None:
            line += (f"; ceiling (plain processes, no dask): alone " + " + ".join(f"{w:.2f}" for w, _ in c["alone"])
                     + " s, side by side " + ", ".join(f"{w:.2f}" for w, _ in c["together"])
                     + f" s -> {c['efficiency']:.1%} (CPU {c['cpu_efficiency']:.1%})")
        print(line)
        print("    workers: " + "; ".join(f"{v['tasks']} tasks, busy {v['busy']:.0%} of the batch, idle "
                                         f"{v['idle_start']:.2f} s before the first and {v['idle_end']:.2f} s after "
                                         f"the last task" for v in run["timeline"].values()))
    run = res["runs"][-1]
    in_tasks = table.cpu_time.sum()
    ser_in = ser_table.cpu_time.sum()
    print(f"last repeat's CPU time [s]: serial {run['serial_cpu']:.2f} = tasks {ser_in:.2f} + store writes and "
          f"bookkeeping {run['serial_cpu'] - ser_in:.2f}; parallel {run['workers_cpu'] + run['client_cpu']:.2f} = "
          f"tasks {in_tasks:.2f} + workers outside tasks (dask, transfers) {run['workers_cpu'] - in_tasks:.2f} + "
          f"client (store writes, scheduler, nannies, transfers) {run['client_cpu']:.2f}")
    if run["ceiling"] is not None:
        effs = [a / (workers * b) for a, b in zip(res["serial"], res["parallel"])]
        ceil = [r["ceiling"]["efficiency"] for r in res["runs"]]
        print(f"efficiency with dask / ceiling without: best {max(effs):.1%} / {max(ceil):.1%}, median "
              f"{np.median(effs):.1%} / {np.median(ceil):.1%}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=64)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memo-tasks", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3, help="alternating serial/parallel runs; the best of each counts")
    ap.add_argument("--ceiling", action="store_true",
                    help="also time the tasks in plain processes without dask, alone and side by side")
    ap.add_argument("--quick", action="store_true", help="8 tasks, 4 memo tasks: checks that it works")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.tasks, args.memo_tasks, args.repeat = 8, 4, 1
    warnings.simplefilter("ignore", ae.ModelValidityWarning)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"numpy {np.__version__}; load average {load()} (1, 5, 15 min) before")
    tasks = sweep_tasks(args.tasks)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        res = timed_runs(tasks, tmp, args.workers, args.repeat, "afm_ehd.batch", ceiling=args.ceiling)
        ser_times, par_times, t_start = res["serial"], res["parallel"], res["start"]
        ser_path, par_path, ser_table, table = res["ser_path"], res["par_path"], res["ser_table"], res["table"]
        t_ser, t_par = min(ser_times), min(par_times)
        t_par_total = t_par + t_start
        per_task = ser_table.wall_time.to_numpy()
        rss = table.groupby("worker").peak_rss.max() / 2**20
        same = identical(ser_path, par_path)
        assert table.status.eq("ok").all()
        eff = t_ser / (args.workers * t_par)
        eff_total = t_ser / (args.workers * t_par_total)
        effs = [a / (args.workers * b) for a, b in zip(ser_times, par_times)]
        rows.append([str(len(tasks)), "1 (serial)", f"{t_ser:.1f}", "-", f"{ser_table.cpu_time.sum():.1f}", "-", "-",
                     "-"])
        rows.append([str(len(tasks)), str(args.workers), f"{t_par:.1f}", f"{t_par_total:.1f}",
                     f"{table.cpu_time.sum():.1f}", f"{eff:.0%}",
                     f"{ser_table.cpu_time.sum() / table.cpu_time.sum():.0%}", f"{rss.max():.0f}"])

        # what the per-worker memo saves when tasks share a discretisation
        memo = []
        for what, mt in (("simulate, preset fast", memo_tasks(args.memo_tasks)),
                         ("linear_response, 20 gaps x 3 frequencies", memo_lr_tasks(args.memo_tasks))):
            times = {}
            for cache in (False, True):
                path = os.path.join(tmp, f"memo{cache}{len(memo)}.h5")
                t0 = time.perf_counter()
                run_batch(mt, path, parallel=False, progress=False, cache=cache)
                with BatchStore.open(path) as st:
                    times[cache] = (time.perf_counter() - t0, st.table().cpu_time.sum())
            same_memo = identical(os.path.join(tmp, f"memoFalse{len(memo)}.h5"),
                                  os.path.join(tmp, f"memoTrue{len(memo)}.h5"))
            memo.append((what, len(mt), times, same_memo))

    print(f"sweep: {len(tasks)} simulate tasks (half-space E 0.3-3 MPa x 100 Hz-3 kHz, preset default); "
          f"per task {per_task.min():.2f}-{per_task.max():.2f} s serially (median {np.median(per_task):.2f} s)")
    print_table(["tasks", "workers", "batch [s]", "incl. cluster start [s]", "CPU time in tasks [s]",
                 "efficiency, wall", "efficiency, CPU time", "peak RSS per worker [MB]"], rows, args.markdown)
    print(f"best of {args.repeat} alternating runs: serial " + ", ".join(f"{t:.1f}" for t in ser_times)
          + " s; parallel " + ", ".join(f"{t:.1f}" for t in par_times) + " s; efficiency of each pair "
          + ", ".join(f"{e:.0%}" for e in effs))
    print(f"parallel efficiency serial / ({args.workers} x parallel) = {eff:.1%} without, {eff_total:.1%} with the "
          f"cluster start-up ({t_start:.1f} s); results bitwise identical to serial: {same}")
    print("peak RSS per worker [MB]: " + ", ".join(f"{v:.0f}" for v in rss.to_numpy()))
    report_runs(res, args.workers, ser_table, table)
    # on a shared machine a worker gets less than its core: CPU time / wall time per task shows how much
    for name, t in (("serial", ser_table), ("parallel", table)):
        print(f"{name:>8}: per task median wall {np.median(t.wall_time):.2f} s, CPU {np.median(t.cpu_time):.2f} s; "
              f"total CPU {t.cpu_time.sum():.1f} s; CPU share of the tasks' wall time {t.cpu_time.sum() / t.wall_time.sum():.0%}")
    print(f"CPU-time efficiency (serial CPU / parallel CPU; what an idle machine would approach): "
          f"{ser_table.cpu_time.sum() / table.cpu_time.sum():.0%}")
    for what, n, times, same_memo in memo:
        (w0, c0), (w1, c1) = times[False], times[True]
        print(f"discretisation memo, Hamaker sweep on one L = 1 um layer, {n} tasks of {what}: serially "
              f"{w0:.2f} s wall / {c0:.2f} s CPU without, {w1:.2f} s / {c1:.2f} s with the memo "
              f"({(c0 - c1) / n * 1e3:.0f} ms CPU saved per task, {1 - c1 / c0:.0%}); bitwise identical: {same_memo}")
    print("16 x 16 force-map fit: python benchmarks/bench_force_map.py")
    print(f"load average {load()} after")


if __name__ == "__main__":
    main()
