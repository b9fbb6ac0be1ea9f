"""Benchmark of afm_ehd.batch's scaling: serial against a 2-worker LocalCluster, what the batch layer costs per task,
and a model of the scheduler that projects the efficiency to 4-32 workers.

Run:  python benchmarks/bench_batch_scaling.py [--workers 2] [--repeat 3] [--sweep-tasks 64] [--curves 256]
      [--project 1024] [--markdown] [--quick]

Four batches (issue 29's targets: >= 80 % efficiency on 2 workers):

- ``linear_response``: tables of 24 gaps x 3 frequencies over a 1 um layer, one
  per Young's modulus (about 0.2 s each on one core);
- ``simulate``: one cycle at preset ``default`` (64 samples) of a sphere over a
  half-space, over a grid of moduli and frequencies (0.2 - 0.3 s each);
- ``indentation_fit``: a Hertz fit of every curve of a map (1200 samples per
  curve, ``indentation_tasks``), curves in memory;
- ``gstar_fit``: the complex modulus G* (``modulus_tasks``, least squares at a known
  frequency) of a 20 000-sample recording per curve, in memory.

For each, serial runs (``run_batch(parallel=False)`` in a process of its own)
and cluster runs alternate ``--repeat`` times; the best of each gives the
efficiency = serial / (workers x parallel). CPU time is measured in every
process: the serial process (its tasks' CPU and the rest: store writes and
bookkeeping), this process during the cluster run (the *parent*: client,
scheduler, nannies, store writes, progress) and the workers (their tasks'
CPU and the rest: dask, receiving the task, sending the record). The idle
cluster's own CPU per second (heartbeats, monitors) is measured first and
subtracted, so that what remains is a cost per task. A calibration batch of
no-op tasks sent one per dask task and then in chunks splits the parent's and
the workers' costs into a part per dask task (chunk) and a part per afm_ehd
task.

The model (:func:`model_time`) replays ``run_batch``'s scheduling: the same
chunk sizer, the same window of chunks in flight, the parent a single server
that stores each finished chunk and hands the worker its next one, each
worker a server that runs a chunk's tasks (their measured durations) plus
the worker-side costs. With fewer cores than workers + 1 (this machine) the
processes share the cores. It is checked against the 2-worker measurement and
then projects ``--project`` tasks (durations drawn from the measured ones) to
2-32 workers with a core per worker and one for the parent; the parent's idle
cost is taken to grow with the workers (heartbeats and nannies are per worker).

CPU time is the robust figure on a shared machine; wall-clock efficiency
needs an idle one: the load average is printed before and after each batch.
"""
from __future__ import annotations

import argparse
import heapq
import math
import os
import sys
import tempfile
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
from _table import machine_line, print_table  # noqa: E402
from bench_batch import SerialProcess, _children_cpu, load  # noqa: E402

import afm_ehd as ae  # noqa: E402
from afm_ehd.batch import (BatchStore, Task, linear_response_tasks, local_cluster, modulus_tasks,  # noqa: E402
                           run_batch, scene_grid, task_kind)
from afm_ehd.batch.runner import _ChunkSizer  # noqa: E402

WORKER_COUNTS = (2, 4, 8, 16, 32)


# -- the batches --------------------------------------------------------------------------------------------------
def linear_response_batch(n):
    base = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6), ae.Oscillation(20e-9, 5e-9, 1e3))
    grid = scene_grid(base, {"wall.youngs_modulus": np.geomspace(3e5, 3e6, n)})
    return linear_response_tasks(grid, np.geomspace(5e-9, 50e-9, 24), [1e2, 1e3, 1e4])


def simulate_batch(n):
    from bench_batch import sweep_tasks

    return sweep_tasks(n)


def indentation_batch(n):
    from afm_ehd.batch import indentation_tasks
    from afm_ehd.measurements import ForceMap
    from test_indentation_analysis import R, synthetic

    side = int(math.ceil(math.sqrt(n)))
    curves = [synthetic(seed=i, n_far=300, n_contact=300).with_metadata(grid_index=(i % side, i // side), index=i)
              for i in range(n)]
    return indentation_tasks(ForceMap(curves, (side, int(math.ceil(n / side)))), "hertz", radius=R, nu=0.5)


def gstar_batch(n):
    rng = np.random.default_rng(0)
    f, samples = 100.0, 20000
    t = np.arange(samples) / samples * 0.2   # 20 periods
    recs = {}
    for i in range(n):
        phase = 0.2 + 0.4 * i / max(n - 1, 1)
        h = 20e-9 + 5e-9 * np.sin(2 * np.pi * f * t)
        force = -1e-3 * 5e-9 * np.sin(2 * np.pi * f * t + phase) + 1e-12 * rng.standard_normal(samples)
        recs[f"curve{i}"] = (t, h, force)
    return modulus_tasks(recs, frequency=f)


BATCHES = {"linear_response": ("sweep", linear_response_batch), "simulate": ("sweep", simulate_batch),
           "indentation_fit": ("curves", indentation_batch), "gstar_fit": ("curves", gstar_batch)}


@task_kind("scaling_noop")
def _noop(inputs, options):
    """The calibration's task: nothing but a small record."""
    return {"i": inputs["i"]}


# -- measuring ----------------------------------------------------------------------------------------------------
class CountingClient:
    """A dask Client that counts the dask tasks (chunks) run_batch submits through it."""

    def __init__(self, client):
        self._client = client
        self.submitted = 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return self._client.submit(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self._client, name)


def idle_rates(client, seconds=3.0):
    """CPU seconds per second of this process and of the workers with the cluster idle."""
    c0, w0, t0 = time.process_time(), _children_cpu(), time.perf_counter()
    time.sleep(seconds)
    dt = time.perf_counter() - t0
    return (time.process_time() - c0) / dt, (_children_cpu() - w0) / dt


def cluster_run(tasks, client, path, chunk_size=None) -> dict:
    """One run_batch on ``client``: wall [s], CPU of the parent and the workers [s], the tasks' outcomes, chunks."""
    counting = CountingClient(client)
    outcomes = []
    c0, w0, t0 = time.process_time(), _children_cpu(), time.perf_counter()
    run_batch(tasks, path, client=counting, progress=False, chunk_size=chunk_size,
              callback=lambda task, o: outcomes.append(o))
    return {"wall": time.perf_counter() - t0, "parent": time.process_time() - c0, "workers": _children_cpu() - w0,
            "outcomes": outcomes, "chunks": counting.submitted}


def calibrate(client, tmp, rates, n=200) -> dict:
    """Costs per dask task and per afm_ehd task from no-op batches sent one per dask task and in chunks of 20 [s]."""
    tasks = [Task("scaling_noop", {"i": i}) for i in range(n)]
    out = {}
    for chunk in (1, 20):
        runs = [cluster_run(tasks, client, os.path.join(tmp, f"calib{chunk}-{r}"), chunk_size=chunk) for r in range(2)]
        r = min(runs, key=lambda r: r["parent"])
        out[chunk] = {"parent": r["parent"] - rates[0] * r["wall"], "workers": r["workers"] - rates[1] * r["wall"],
                      "chunks": r["chunks"]}
    a, b = out[1], out[20]
    per_chunk_p = (a["parent"] - b["parent"]) / (a["chunks"] - b["chunks"])
    per_chunk_w = (a["workers"] - b["workers"]) / (a["chunks"] - b["chunks"])
    return {"parent_per_chunk": max(per_chunk_p, 0.0), "workers_per_chunk": max(per_chunk_w, 0.0),
            "noop_parent_per_task": max((b["parent"] - per_chunk_p * b["chunks"]) / n, 0.0),
            "noop_workers_per_task": max((b["workers"] - per_chunk_w * b["chunks"]) / n, 0.0)}


def measure(name, tasks, client, tmp, repeat, workers, calib) -> dict:
    """Alternating serial and cluster runs of ``tasks``: times, CPU splits and the costs per task."""
    serial = SerialProcess(tasks, tmp)
    res = {"name": name, "n": len(tasks), "serial": [], "parallel": [], "load_before": load()}
    try:
        rates = idle_rates(client)
        for r in range(repeat):
            ser_path = os.path.join(tmp, f"{name}-serial{r}")
            wall, cpu, failed = serial.run(ser_path)
            with BatchStore.open(ser_path) as st:
                tab = st.table()
            res["serial"].append({"wall": wall, "cpu": cpu, "tasks_cpu": float(tab.cpu_time.sum()),
                                  "durations": tab[_wall_column(tab)].to_numpy(),
                                  "cpu_durations": tab.cpu_time.to_numpy(), "failed": failed})
            run = cluster_run(tasks, client, os.path.join(tmp, f"{name}-parallel{r}"))
            run["tasks_cpu"] = float(sum(o["cpu_time"] for o in run["outcomes"]))
            run["durations"] = np.array([_wall(o) for o in run["outcomes"]])
            run["rates"] = rates
            res["parallel"].append(run)
    finally:
        serial.close()
    res["load_after"] = load()
    s = min(res["serial"], key=lambda x: x["wall"])
    p = min(res["parallel"], key=lambda x: x["wall"])
    n = len(tasks)
    res["best_serial"], res["best_parallel"] = s, p
    res["efficiency"] = s["wall"] / (workers * p["wall"])
    res["cpu_efficiency"] = s["cpu"] / (p["parent"] + p["workers"])
    res["serial_per_task"] = (s["cpu"] - s["tasks_cpu"]) / n
    bp, bw = p["rates"]
    parent = p["parent"] - bp * p["wall"]
    outside = p["workers"] - p["tasks_cpu"] - bw * p["wall"]
    res["parent_per_task"] = parent / n
    res["workers_per_task"] = outside / n
    # what is per afm_ehd task once the per-chunk part (calibrated) is taken out
    res["parent_task_part"] = max((parent - calib["parent_per_chunk"] * p["chunks"]) / n, 0.0)
    res["workers_task_part"] = max((outside - calib["workers_per_chunk"] * p["chunks"]) / n, 0.0)
    res["chunks"] = p["chunks"]
    res["side_by_side"] = p["tasks_cpu"] / s["tasks_cpu"]
    return res


def _wall_column(table):
    return "wall_time" if "wall_time" in table.columns else "elapsed"   # before afm_ehd renamed it


def _wall(outcome):
    return outcome["wall_time"] if "wall_time" in outcome else outcome["elapsed"]


# -- the model ----------------------------------------------------------------------------------------------------
def model_time(durations, workers, *, parent_per_task, parent_per_chunk, workers_per_task, workers_per_chunk,
               parent_idle=0.0, workers_idle=0.0, cores=None) -> float:
    """Batch time [s] of tasks of these ``durations`` [s] on ``workers`` one-thread workers, as run_batch runs them.

    The parent is one server: a finished chunk costs it ``parent_per_chunk`` +
    ``parent_per_task`` per task (receiving, storing, submitting the next),
    and only then does that worker get its next chunk (the scheduler lives in
    the parent). A worker runs a chunk in ``workers_per_chunk`` + the sum of
    (duration + ``workers_per_task``). Chunks are sized by run_batch's own
    :class:`_ChunkSizer` from the durations seen so far, with its window of
    2 x workers + 2 chunks in flight. ``cores``: if fewer than workers + 1,
    the processes share them, and the time is at least all the CPU work
    (plus the idle costs, per second) over the cores.
    """
    sizer = _ChunkSizer(workers)
    window = 2 * workers + 2
    pending = list(reversed(list(durations)))
    queue = []      # chunks submitted, not yet given to a worker (lists of durations)
    in_flight = 0
    parent_free = 0.0
    events = []     # (time a worker finishes its chunk, worker, chunk)
    idle_workers = list(range(workers))
    busy = {"parent": 0.0, "workers": 0.0}

    def refill(now):
        nonlocal in_flight
        while in_flight < window and pending:
            k = min(sizer.size(len(pending)), len(pending))
            queue.append([pending.pop() for _ in range(k)])
            in_flight += 1

    def start(now):
        while idle_workers and queue:
            w, chunk = idle_workers.pop(), queue.pop(0)
            work = workers_per_chunk + sum(d + workers_per_task for d in chunk)
            busy["workers"] += work
            heapq.heappush(events, (now + work, w, chunk))

    refill(0.0)
    start(0.0)
    end = 0.0
    while events:
        t, w, chunk = heapq.heappop(events)
        begin = max(t, parent_free)
        cost = parent_per_chunk + parent_per_task * len(chunk)
        parent_free = begin + cost
        busy["parent"] += cost
        in_flight -= 1
        for d in chunk:
            sizer.observe({"wall_time": d, "cpu_time": d, "elapsed": d})   # read by every afm_ehd version
        idle_workers.append(w)
        refill(parent_free)
        start(parent_free)
        end = parent_free
    if cores is not None and cores < workers + 1:
        idle = parent_idle + workers_idle
        end = max(end, (busy["parent"] + busy["workers"]) / max(cores - idle, 1e-9))
    return end


def model_costs(res, calib, workers) -> dict:
    bp, bw = res["best_parallel"]["rates"]
    return {"parent_per_task": res["parent_task_part"], "parent_per_chunk": calib["parent_per_chunk"],
            "workers_per_task": res["workers_task_part"], "workers_per_chunk": calib["workers_per_chunk"],
            "parent_idle": bp, "workers_idle": bw}


def projection(res, calib, workers, n_project) -> list:
    """Modelled efficiency of ``n_project`` tasks (CPU times cycled from the serial run's) on 2-32 workers."""
    base = res["best_serial"]["cpu_durations"]
    durations = np.resize(base, n_project)
    serial = float(durations.sum()) + res["serial_per_task"] * n_project
    costs = model_costs(res, calib, workers)
    per_worker_idle = costs["parent_idle"] / workers
    out = []
    for n in WORKER_COUNTS:
        c = dict(costs, parent_idle=per_worker_idle * n, workers_idle=costs["workers_idle"] / workers * n)
        t = model_time(durations, n, cores=n + 1, **c)
        out.append((n, t, serial / (n * t)))
    return out


# -- report -------------------------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="alternating serial/cluster runs; the best of each counts")
    ap.add_argument("--sweep-tasks", type=int, default=64, help="tasks of each sweep (0.2-0.3 s each)")
    ap.add_argument("--curves", type=int, default=256, help="curves of each map fit")
    ap.add_argument("--project", type=int, default=1024, help="tasks of the projected batches")
    ap.add_argument("--only", default="", help="comma-separated batches to run (default all: "
                                               + ", ".join(BATCHES) + ")")
    ap.add_argument("--quick", action="store_true",
                    help="8 sweep tasks, at most 24 curves, one repeat: checks that it works")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.sweep_tasks, args.repeat, args.project = 8, 1, 256
        args.curves = min(args.curves, 24)
    names = [n for n in (args.only.split(",") if args.only else BATCHES)]
    unknown = sorted(set(names) - set(BATCHES))
    if unknown:
        ap.error(f"unknown batch(es) {unknown}; known: {list(BATCHES)}")
    warnings.simplefilter("ignore")
    from distributed import Client

    print(machine_line() + f"; load average {load()} (1, 5, 15 min) before; started {time.strftime('%H:%M:%S')} UTC")
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        with local_cluster(args.workers, dashboard=False) as cluster, Client(cluster) as client:
            client.wait_for_workers(args.workers)
            client.run(__import__, "afm_ehd.analysis")
            rates = idle_rates(client)
            calib = calibrate(client, tmp, rates)
            print(f"idle cluster: parent {rates[0] * 1e3:.1f} ms/s, workers {rates[1] * 1e3:.1f} ms/s of CPU; "
                  f"per dask task (chunk): parent {calib['parent_per_chunk'] * 1e3:.2f} ms, workers "
                  f"{calib['workers_per_chunk'] * 1e3:.2f} ms; per no-op afm_ehd task in a chunk: parent "
                  f"{calib['noop_parent_per_task'] * 1e3:.2f} ms, workers "
                  f"{calib['noop_workers_per_task'] * 1e3:.2f} ms")
            for name in names:
                size, build = BATCHES[name]
                tasks = build(args.sweep_tasks if size == "sweep" else args.curves)
                res = measure(name, tasks, client, tmp, args.repeat, args.workers, calib)
                results.append(res)
                print(f"{name}: serial " + ", ".join(f"{s['wall']:.2f}" for s in res["serial"]) + " s; "
                      f"{args.workers} workers " + ", ".join(f"{p['wall']:.2f}" for p in res["parallel"]) +
                      f" s; load {res['load_before']} -> {res['load_after']}", flush=True)
    rows = []
    for r in results:
        costs = model_costs(r, calib, args.workers)
        check = model_time(r["best_parallel"]["durations"], args.workers, cores=os.cpu_count(), **costs)
        ser = r["best_serial"]
        model_serial = float(ser["durations"].sum()) + r["serial_per_task"] * r["n"]
        # the same model with the tasks' CPU times: what this machine would give idle (the tasks' own slowdown
        # side by side, measured in the column before, multiplies the parallel time)
        idle_serial = float(ser["cpu_durations"].sum()) + r["serial_per_task"] * r["n"]
        idle = model_time(ser["cpu_durations"] * r["side_by_side"], args.workers, cores=os.cpu_count(), **costs)
        rows.append([r["name"], str(r["n"]), f"{np.median(ser['durations']) * 1e3:.0f}", f"{ser['wall']:.2f}",
                     f"{r['best_parallel']['wall']:.2f}", f"{r['efficiency']:.0%}", f"{r['cpu_efficiency']:.0%}",
                     f"{r['serial_per_task'] * 1e3:.2f}",
                     f"{r['parent_per_task'] * 1e3:.2f} ({r['parent_task_part'] * 1e3:.2f})",
                     f"{r['workers_per_task'] * 1e3:.2f} ({r['workers_task_part'] * 1e3:.2f})", str(r["chunks"]),
                     f"{r['side_by_side']:.2f}", f"{model_serial / (args.workers * check):.0%}",
                     f"{check / r['best_parallel']['wall']:.2f}", f"{idle_serial / (args.workers * idle):.0%}"])
    print()
    print(f"{args.workers} workers against serial, best of {args.repeat} (CPU costs per task with the idle cluster's "
          "own CPU taken out):")
    print_table(["batch", "tasks", "task [ms]", "serial [s]", f"{args.workers} workers [s]", "efficiency",
                 "CPU efficiency", "serial overhead [ms/task]", "parent [ms/task] (without per chunk)",
                 "workers outside tasks [ms/task] (without per chunk)", "dask tasks", "task CPU side by side / alone",
                 "model efficiency", "model / measured time", "model, idle machine"], rows, args.markdown)
    print()
    print(f"projected by the model ({args.project} tasks, the CPU times of the serial run's tasks, a core per worker "
          "and one for the parent; the tasks' own slowdown side by side, the column above, not included):")
    head = ["batch"] + [f"{n} workers" for n in WORKER_COUNTS]
    prow = []
    for r in results:
        proj = projection(r, calib, args.workers, args.project)
        prow.append([r["name"]] + [f"{e:.0%} ({t:.1f} s)" for _, t, e in proj])
    print_table(head, prow, args.markdown)
    print(f"load average {load()} after; finished {time.strftime('%H:%M:%S')} UTC")


if __name__ == "__main__":
    main()
