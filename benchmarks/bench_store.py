"""Benchmark of the batch store: what opening (resuming) a store costs, and what writing a record costs.

Run:  python benchmarks/bench_store.py [--records 2000] [--repeat 3] [--compare main] [--markdown]

Records are shaped like a force-map ``dlvo_fit`` record: five arrays of 4176
float64, one (4176, 5) array and about 17 JSON values (~270 kB each). For
each store implementation (this tree's, and with ``--compare REF`` the
``afm_ehd/batch/store.py`` of git revision REF) the script

- writes ``--records`` records with ``BatchStore.write`` (CPU time per record,
  best of ``--repeat`` stores written alternately);
- opens the cleanly closed store for reading and for writing, and resumes it
  with ``run_batch`` (every task already stored: the whole call is the
  resume overhead);
- kills (SIGKILL) a child process writing the same records once it has
  stored ``--records`` of them and opens what it left.

Times are CPU times of this process (``time.process_time``), best of the
repeats: the VM's wall times vary by +-20 %. Run it under ``nice`` on a
shared machine.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import signal
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from _table import print_table  # noqa: E402

from afm_ehd.batch import Task, run_batch, runner, task_kind  # noqa: E402
from afm_ehd.batch import store as store_now  # noqa: E402
from afm_ehd.batch.tasks import TASK_KINDS  # noqa: E402

N_POINTS = 4176


def dlvo_like(i: int) -> dict:
    """A record of the size and shape of a force-map DLVO fit (deterministic in ``i``)."""
    rng = np.random.default_rng(i)
    rec = {k: rng.standard_normal(N_POINTS) for k in ("separation", "force", "force_se", "separation_se",
                                                      "random_se")}
    rec["systematic"] = rng.standard_normal((N_POINTS, 5))
    rec.update(segment="approach", radius=5e-6, correlation_length=3e-9, zero=float(i), excluded=10,
               curve=f"curve {i}", contact=1e-9, contact_se=1e-10, compliance_slope=1.0, noise_sigma=1e-12,
               noise_correlation_length=2.0, values={"hamaker": 1e-20, "psi": 0.05, "debye": 1e-8, "offset": 0.0},
               stderr={"hamaker": 1e-21, "psi": 0.01, "debye": 1e-9, "offset": 1e-10}, concentration=0.01,
               concentration_se=1e-3, chi2=1.0, redchi=1.0, fit_correlation_length=2.0, fit_warnings=[],
               settings={"varied": ["hamaker", "psi", "debye", "offset"]})
    return rec


if "bench_store_record" not in TASK_KINDS:
    task_kind("bench_store_record")(lambda inputs, options: dlvo_like(inputs["i"]))


def tasks(n):
    return [Task("bench_store_record", {"i": i}, {}, f"curve {i}") for i in range(n)]


def load_store_module(ref):
    """``afm_ehd/batch/store.py`` of git revision ``ref`` as a module of the afm_ehd.batch package."""
    src = subprocess.run(["git", "-C", ROOT, "show", f"{ref}:afm_ehd/batch/store.py"], check=True,
                         capture_output=True, text=True).stdout
    path = os.path.join(tempfile.mkdtemp(), "_store_ref.py")
    with open(path, "w") as fh:
        fh.write(src)
    spec = importlib.util.spec_from_file_location("afm_ehd.batch._store_ref", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod, path


def write_store(mod, path, ts, records):
    """Write every task's record with ``mod.BatchStore``; CPU time per record [s]."""
    if os.path.exists(path):
        os.remove(path)
    with mod.BatchStore.open(path, "a") as st:
        c0 = time.process_time()
        for i, t in enumerate(ts):
            st.write(t.key, kind=t.kind, label=t.label, params={"index": i, "x": 1e-6 * i, "y": 0.0}, options={},
                     status="ok", record=records[i % len(records)], wall_time=0.05, cpu_time=0.05, worker="host:1",
                     peak_rss=2e8)
        return (time.process_time() - c0) / len(ts)


def cpu(fn):
    c0 = time.process_time()
    fn()
    return time.process_time() - c0


def open_close(mod, path, mode):
    def go():
        mod.BatchStore.open(path, mode).close()
    return go


def resume(mod, path, ts):
    class Store(mod.BatchStore):
        @classmethod
        def open(cls, path, mode="r", verify=False):  # a store.py from before verify=
            st = mod.BatchStore.open(path, mode) if not verify else mod.BatchStore.open(path, mode, verify=True)
            if not hasattr(st, "discarded"):  # a store.py from before the append-only format
                st.__class__ = type("Old", (st.__class__,), {"discarded": property(lambda self: len(self.torn)),
                                                             "rerun": lambda self, key: False})
            return st

    def go():
        saved = runner.BatchStore
        runner.BatchStore = Store
        try:
            s = run_batch(ts, path, parallel=False, progress=False)
        finally:
            runner.BatchStore = saved
        assert s.skipped == len(ts), s
    return go


CHILD = textwrap.dedent("""
    import importlib.util, sys
    sys.path.insert(0, {here!r})
    import bench_store
    mod_path, path, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    if mod_path == "-":
        from afm_ehd.batch import store as mod
    else:
        spec = importlib.util.spec_from_file_location("afm_ehd.batch._store_ref", mod_path)
        mod = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    records = [bench_store.dlvo_like(i) for i in range(20)]
    with mod.BatchStore.open(path, "a") as st:
        for i, t in enumerate(bench_store.tasks(n + 1000)):
            st.write(t.key, kind=t.kind, label=t.label, params={{"index": i}}, options={{}}, status="ok",
                     record=records[i % 20])
            print(i + 1, flush=True)
""").format(here=HERE)


def killed_store(mod_path, path, n):
    """A store whose writer was SIGKILLed after storing ``n`` records (while writing the next)."""
    if os.path.exists(path):
        os.remove(path)
    script = os.path.join(os.path.dirname(path), "writer.py")
    with open(script, "w") as fh:
        fh.write(CHILD)
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, script, mod_path or "-", path, str(n)], stdout=subprocess.PIPE,
                            text=True, env=env)
    for line in proc.stdout:
        if int(line) >= n:
            proc.send_signal(signal.SIGKILL)
            break
    proc.wait()
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--compare", default=None, metavar="REF", help="also time the store.py of this git revision")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    print(f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    impls = [("this tree", store_now, None)]
    if args.compare:
        mod, mod_path = load_store_module(args.compare)
        impls.insert(0, (args.compare, mod, mod_path))
    ts = tasks(args.records)
    records = [dlvo_like(i) for i in range(50)]
    tmp = tempfile.mkdtemp(prefix="bench_store_")
    res = {name: {} for name, _, _ in impls}

    def best(name, what, value):
        res[name][what] = min(res[name].get(what, np.inf), value)

    for r in range(args.repeat):
        for name, mod, mod_path in impls:
            path = os.path.join(tmp, f"{len(res[name])}_{r}.h5")
            best(name, "write", write_store(mod, path, ts, records))
            best(name, "open_r", cpu(open_close(mod, path, "r")))
            best(name, "open_a", cpu(open_close(mod, path, "a")))
            best(name, "resume", cpu(resume(mod, path, ts)))
            os.remove(path)
            kpath = killed_store(mod_path, os.path.join(tmp, "killed.h5"), args.records)
            with mod.BatchStore.open(kpath) as st:
                res[name]["killed_records"], res[name]["killed_torn"] = len(st), len(st.torn)
            best(name, "killed_r", cpu(open_close(mod, kpath, "r")))
            best(name, "killed_a", cpu(open_close(mod, kpath, "a")))   # removes the torn record
            os.remove(kpath)
        print(f"repeat {r + 1}/{args.repeat} done", flush=True)
    n = args.records
    head = ["store", "write [ms/record]", "open r [s]", "open a [s]", "run_batch resume [s]",
            "killed: open r [s]", "killed: open a [s]", "killed: records / torn"]
    rows = [[name, f"{v['write'] * 1e3:.2f}", f"{v['open_r']:.3f}", f"{v['open_a']:.3f}", f"{v['resume']:.3f}",
             f"{v['killed_r']:.3f}", f"{v['killed_a']:.3f}", f"{v['killed_records']} / {v['killed_torn']}"]
            for name, v in res.items()]
    print(f"\n{n} dlvo-like records (~270 kB each), CPU time, best of {args.repeat}:")
    print_table(head, rows, args.markdown)
    for name, v in res.items():
        print(f"{name}: open per record {v['open_a'] / n * 1e6:.0f} us, resume per record "
              f"{v['resume'] / n * 1e6:.0f} us")
    print(f"load after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
