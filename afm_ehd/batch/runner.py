"""Running a batch: serially in this process or on a dask.distributed cluster, saving as it goes."""
from __future__ import annotations

import importlib
import importlib.util
import math
import os
import socket
import sys
import time as _time
import traceback as _traceback
import warnings as _warnings
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..physics._checks import shown as _shown
from .store import BatchStore
from .tasks import Task, canonical

__all__ = ["run_batch", "BatchSummary", "execute", "DiscretisationMemo", "local_cluster"]

#: Grids and wall operators kept per worker (a few MB each at most).
MEMO_SIZE = 16
#: Work [s] aimed at per dask task when short tasks are grouped (see :class:`_ChunkSizer`).
CHUNK_SECONDS = 0.5
_PLUGIN = "afm_ehd-discretisations"
#: dask settings of :func:`local_cluster`: monitoring slowed to what a batch needs (the dashboard's profile page
#: stays empty; a worker past its memory limit is caught within 0.5 s instead of 0.1 s)
QUIET_DASK = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
              "distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "500ms"}


class DiscretisationMemo(OrderedDict):
    """Least-recently-used mapping of discretisations, ``maxsize`` entries."""

    def __init__(self, maxsize: int = MEMO_SIZE):
        super().__init__()
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0

    def __contains__(self, key):
        hit = super().__contains__(key)
        if hit:
            self.hits += 1
            self.move_to_end(key)
        else:
            self.misses += 1
        return hit

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        while len(self) > self.maxsize:
            self.popitem(last=False)


def _peak_rss() -> float:
    # Linux keeps ru_maxrss across exec, so a worker process spawned by a client holding a large map would report
    # the client's peak; the high-water mark of the process's own memory (VmHWM) is reset by exec
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) * 1024.0
    except (OSError, ValueError, IndexError):
        pass
    try:
        import resource
    except ImportError:  # pragma: no cover - not on Windows
        return math.nan
    scale = 1 if sys.platform == "darwin" else 1024  # bytes on macOS, KiB on Linux
    return float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale)


def execute(run, inputs, options, memo=None, *, limit_threads: bool = True) -> dict:
    """Run one task where it is (worker or client) and report; never raises for a failing task.

    BLAS and OpenMP are limited to one thread (workers already run one task
    per core); ``limit_threads=False`` leaves that to the caller, who sets the
    limit once for many tasks (entering and leaving ``threadpool_limits``
    scans every loaded library: 2-3 ms, about 6 % of a force-curve fit).
    ``memo`` (a mapping) lets tasks with the same discretisation share it.
    Returns ``{"status", "record", "error_type", "error_message",
    "traceback", "warnings", "started", "elapsed", "cpu_time", "worker",
    "peak_rss"}`` (times in s, memory in bytes; ``started`` is the
    wall-clock start, ``time.time()``, for timelines of where workers idled).
    """
    from contextlib import nullcontext

    from threadpoolctl import threadpool_limits

    from ..solvers._setup import reuse_discretisations

    started = _time.time()
    t0, c0 = _time.perf_counter(), _time.process_time()
    out = {"started": started, "status": "ok", "record": None, "error_type": "", "error_message": "", "traceback": ""}
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        try:
            with threadpool_limits(limits=1) if limit_threads else nullcontext():
                if memo is None:
                    out["record"] = run(inputs, options)
                else:
                    with reuse_discretisations(memo):
                        out["record"] = run(inputs, options)
        except Exception as exc:  # every failure is recorded, none stops the batch
            out.update(status="failed", record=_error_details(exc), error_type=type(exc).__name__,
                       error_message=str(exc), traceback="".join(_traceback.format_exception(exc)[-12:]))
    out["warnings"] = list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))
    out["elapsed"] = _time.perf_counter() - t0
    out["cpu_time"] = _time.process_time() - c0
    out["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    out["peak_rss"] = _peak_rss()
    return out


def _error_details(exc) -> dict:
    # where a case left the model (OutsideModelError carries time [s] and gap [m])
    return {k: float(getattr(exc, k)) for k in ("time", "gap") if isinstance(getattr(exc, k, None), (int, float))}


def _worker_state():
    """This worker's :class:`_WorkerState` plugin (None outside a worker or before it is registered)."""
    from distributed import get_worker

    try:
        return get_worker().plugins.get(_PLUGIN)
    except ValueError:  # not in a worker (a chunk run by hand)
        return None


def _state_plugin():
    from distributed.diagnostics.plugin import WorkerPlugin

    class _WorkerState(WorkerPlugin):
        """What a worker process keeps across tasks: the discretisation memo and a BLAS/OpenMP thread limiter."""

        name = _PLUGIN
        idempotent = True

        def setup(self, worker):
            self.memo = DiscretisationMemo()
            self._controller = None

        def one_thread(self):
            # a controller scans the loaded libraries once; threadpool_limits() rescanned them for every chunk
            # (py-spy: 1 % of a force-map batch's worker samples)
            if self._controller is None:
                from threadpoolctl import ThreadpoolController

                self._controller = ThreadpoolController()
            return self._controller.limit(limits=1)

    return _WorkerState()


def _distributed():
    """The distributed module, or None if it is not installed."""
    try:
        return importlib.import_module("distributed")
    except ImportError:
        return None


@dataclass(frozen=True)
class BatchSummary:
    """What a :func:`run_batch` call did.

    Attributes
    ----------
    store : str
        Path of the store.
    total : int
        Tasks asked for.
    skipped : int
        Tasks already in the store (not run again).
    ok, failed : int
        Tasks run by this call that succeeded / failed.
    torn : int
        Torn records (from a killed run) found and discarded.
    failures : list of (key, label, error_type, error_message)
        Every failed task of the batch, including earlier runs'.
    wall_time : float
        Duration of the call [s].
    mode : str
        ``"serial"`` or ``"dask"``.
    workers : int
        Workers used (1 for serial).
    dashboard : str
        Dashboard address of a cluster started by the call ("" otherwise).
    """

    store: str
    total: int
    skipped: int
    ok: int
    failed: int
    torn: int
    failures: list = field(default_factory=list)
    wall_time: float = 0.0
    mode: str = "serial"
    workers: int = 1
    dashboard: str = ""

    def __str__(self) -> str:
        lines = [f"batch: {self.total} tasks in {self.store}: {self.ok} ok, {self.failed} failed, "
                 f"{self.skipped} already done, {self.torn} torn records redone; {self.wall_time:.3g} s "
                 f"({self.mode}, {self.workers} worker{'s' if self.workers != 1 else ''})"]
        if self.failures:
            lines.append(f"failures ({len(self.failures)}):")
            lines += [f"  {label or key}: {etype}: {msg}" for key, label, etype, msg in self.failures]
        return "\n".join(lines)

    def table(self):
        """The store's summary table (see :meth:`BatchStore.table`)."""
        with BatchStore.open(self.store) as st:
            return st.table()


def run_batch(tasks, store, *, client=None, parallel: bool | None = None, n_workers: int | None = None,
              cache: bool = True, retry_failed: bool = False, progress: bool = True, callback=None,
              chunk_size: int | None = None, verify: bool = False) -> BatchSummary:
    """Run many tasks, storing each as it finishes; a re-run with the same store resumes.

    Parameters
    ----------
    tasks : sequence of Task
        From :func:`simulate_tasks`, :func:`linear_response_tasks`,
        :func:`modulus_tasks` or built by hand; keys must be distinct.
    store : str or path
        HDF5 batch store, created if absent. Tasks whose key it already holds
        are skipped, so a killed run resumes where it stopped.
    client : distributed.Client, optional
        Run on this cluster (local, SSH, Kubernetes, HPC via dask-jobqueue).
    parallel : bool, optional
        Without ``client``: ``True`` starts a ``LocalCluster`` with one
        single-threaded worker process per core (and prints its dashboard
        link), ``False`` runs serially in this process. Default: parallel if
        dask.distributed is installed, else serial.
    n_workers : int, optional
        Worker processes of the started ``LocalCluster`` (default: usable cores).
    cache : bool
        Reuse grids and wall operators across a worker's tasks with the same
        discretisation (results are bitwise the same either way).
    retry_failed : bool
        Run tasks stored as failed again (by default they count as done).
    progress : bool
        tqdm progress bar with ok / failed counts.
    callback : callable, optional
        ``callback(task, outcome)`` after each task is stored (outcome: the
        dict of :func:`execute`).
    chunk_size : int, optional
        Tasks sent to a worker as one dask task (cluster runs only). Default:
        chosen from the measured task times so that a chunk holds about
        :data:`CHUNK_SECONDS` of work (1 for tasks longer than that), which
        keeps dask's per-task overhead small for short tasks such as
        force-curve fits. Results do not depend on it; each task is still
        stored on its own as its chunk returns.
    verify : bool
        Re-read every stored record before resuming and recompute the damaged
        ones (see :meth:`BatchStore.open`); by default only the records a
        killed run can have left torn are checked.

    Returns
    -------
    BatchSummary
        Counts, failures (of all runs on this store) and timing.

    Raises
    ------
    TypeError
        An entry of ``tasks`` that is not a Task, a flag that is not a bool,
        a ``callback`` that is not callable.
    ValueError
        Two tasks with the same key, a ``client`` together with
        ``parallel=False``, or ``n_workers`` < 1.
    StoreError
        The store cannot be used (see :meth:`BatchStore.open`).
    KeyboardInterrupt
        Re-raised after the store is closed and the cluster shut down; what
        was stored is kept.
    SystemExit
        On SIGTERM (a scheduler's time limit, ``kill``), with status 143,
        after the same clean-up; unless the caller set its own SIGTERM
        handler, which is then left in charge.

    Notes
    -----
    Only this process writes the store, after every finished task (then
    flushes it): killing it loses at most the tasks in flight (on a cluster,
    the chunks in flight: under a second of work each by default). Task failures
    (any exception: :class:`~afm_ehd.SnapInError`, bad input...) are stored
    with their type and message and do not stop the batch. On a cluster,
    recordings given as paths must be readable by the workers.
    """
    t_start = _time.perf_counter()
    tasks = list(tasks)
    seen = {}
    for i, t in enumerate(tasks):
        if not isinstance(t, Task):
            raise TypeError(f"tasks[{i}] must be a Task, got {type(t).__name__}")
        if t.key in seen:
            j = seen[t.key]
            raise ValueError(f"tasks[{j}] ({tasks[j].label}) and tasks[{i}] ({t.label}) are the same computation "
                             f"(key {t.key}); drop one")
        seen[t.key] = i
    for name, flag in (("cache", cache), ("retry_failed", retry_failed), ("progress", progress), ("verify", verify)):
        if not isinstance(flag, bool):
            raise TypeError(f"{name} must be True or False, got {_shown(flag)}")
    if parallel is not None and not isinstance(parallel, bool):
        raise TypeError(f"parallel must be True, False or None, got {_shown(parallel)}")
    if client is not None and parallel is False:
        raise ValueError("a client was given with parallel=False; pass one or the other")
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size must be None or an integer >= 1, got {_shown(chunk_size)}")
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be callable, got {type(callback).__name__}")
    with _terminate_as_exit(), BatchStore.open(store, "a", verify=verify) as st:
        torn = st.discarded
        todo = [t for t in tasks if t.key not in st or (retry_failed and st.status(t.key) == "failed")]
        skipped = len(tasks) - len(todo)
        counts = {"ok": 0, "failed": 0}
        fresh_failures = []  # this call's, in the order stored: no store reads for them at the end
        bar = _bar(len(todo), progress)

        def finished(task, outcome):
            st.write(task.key, kind=task.kind, label=task.label, params=dict(task.params),
                     options=canonical(task.options), status=outcome["status"], record=outcome["record"],
                     error_type=outcome["error_type"], error_message=outcome["error_message"],
                     traceback=outcome["traceback"], elapsed=outcome["elapsed"],
                     cpu_time=outcome.get("cpu_time", math.nan), worker=outcome["worker"],
                     peak_rss=outcome["peak_rss"], warnings=outcome["warnings"])
            counts[outcome["status"]] += 1
            if outcome["status"] == "failed":
                fresh_failures.append((task.key, task.label, outcome["error_type"], outcome["error_message"]))
            if bar is not None:
                bar.set_postfix(ok=counts["ok"], failed=counts["failed"], refresh=False)
                bar.update(1)
            if callback is not None:
                callback(task, outcome)

        try:
            mode, workers, dashboard = _dispatch(todo, finished, client, parallel, n_workers, cache, chunk_size)
        finally:
            if bar is not None:
                bar.close()
        # earlier runs' failures (in the order stored) are read back; reading every record's status took ~0.2 ms
        # per task, a fixed cost of the serial and the parallel call alike that lowered the parallel efficiency
        earlier = set(seen).difference(t.key for t in todo)
        failures = []
        if earlier:
            for key in st.keys():
                if key in earlier and st.status(key) == "failed":
                    rec = st.record(key)
                    failures.append((key, rec.label, rec.error_type, rec.error_message))
        failures += fresh_failures
    return BatchSummary(os.fspath(store), len(tasks), skipped, counts["ok"], counts["failed"], torn, failures,
                        _time.perf_counter() - t_start, mode, workers, dashboard)


@contextmanager
def _terminate_as_exit():
    """While a batch runs, SIGTERM (a job scheduler's time limit, ``kill``) exits like Ctrl-C does, not abruptly.

    Killed by the default SIGTERM action, the process could stop inside an
    HDF5 flush and leave the store's own structures half-written, so that it
    cannot be opened at all. Raising ``SystemExit(128 + SIGTERM)`` instead
    lets the store close (a record being written stays torn and runs
    again) and a started cluster shut down; the exit status is the one the
    signal would have given. Only the main thread can set handlers, and a
    handler the caller installed is left alone.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def handler(signum, frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _bar(total, progress):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="batch", unit="task")


def _dispatch(todo, finished, client, parallel, n_workers, cache, chunk_size):
    """Run ``todo``, calling ``finished(task, outcome)`` in this process as each ends; (mode, workers, dashboard)."""
    if client is None and parallel is not False:
        dist = _distributed()
        if dist is None:
            if parallel:
                print("dask.distributed is not installed (pip install 'afm_ehd[parallel]'): running serially")
        elif todo:
            return _run_local_cluster(dist, todo, finished, n_workers, cache, chunk_size)
    if client is not None:
        return "dask", _run_on_client(client, todo, finished, cache, chunk_size), ""
    from threadpoolctl import threadpool_limits

    memo = DiscretisationMemo() if cache else None
    with threadpool_limits(limits=1):  # once for the batch, as on a worker for a chunk
        for task in todo:
            finished(task, execute(task.spec.run, task.inputs, task.options, memo, limit_threads=False))
    return "serial", 1, ""


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def local_cluster(n_workers: int | None = None, *, dashboard: bool = True):
    """A dask ``LocalCluster`` suited to afm_ehd tasks: one single-threaded worker process per core.

    Workers are started without dask's ``MALLOC_TRIM_THRESHOLD_=65536``: with
    it glibc returns every freed array to the system and maps it again, which
    made the solvers' tasks take 30 % more CPU time (measured on simulate
    sweeps). dask's own monitoring is slowed to what a batch needs
    (:data:`QUIET_DASK`: no statistical profiler sampling the workers' stacks
    100 times a second, event-loop and system checks every 1-2 s instead of
    20-500 ms): by default it took 0.1 of a core on an idle 2-core cluster,
    5 % of the machine. ``dashboard`` needs bokeh (ignored without it).

    Raises ImportError without dask.distributed and ValueError for ``n_workers`` < 1.
    """
    import dask
    import distributed

    n = _usable_cores() if n_workers is None else n_workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n_workers must be an integer >= 1, got {_shown(n_workers)}")
    has_bokeh = importlib.util.find_spec("bokeh") is not None
    # an earlier dask cluster of this process leaves its setting in os.environ, which workers would inherit
    key = "MALLOC_TRIM_THRESHOLD_"
    leaked = os.environ.get(key) == str(dask.config.get(f"distributed.nanny.pre-spawn-environ.{key}", None))
    saved = os.environ.pop(key) if leaked else None
    try:
        with dask.config.set({f"distributed.nanny.pre-spawn-environ.{key}": None, **QUIET_DASK}):
            return distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                            dashboard_address=":0" if dashboard and has_bokeh else None)
    finally:
        if saved is not None:
            os.environ[key] = saved


def _run_local_cluster(dist, todo, finished, n_workers, cache, chunk_size):
    cluster = local_cluster(n_workers)
    try:
        with dist.Client(cluster) as client:
            n = len(client.nthreads())
            if importlib.util.find_spec("bokeh") is not None:
                dashboard = client.dashboard_link
                print(f"dask LocalCluster with {n} workers; dashboard: {dashboard}")
            else:
                dashboard = ""
                print(f"dask LocalCluster with {n} workers; no dashboard (it needs bokeh: pip install bokeh)")
            workers = _run_on_client(client, todo, finished, cache, chunk_size)
    finally:
        cluster.close()
    return "dask", workers, dashboard


def _execute_chunk_on_worker(items, use_memo):
    from threadpoolctl import threadpool_limits

    state = _worker_state()
    memo = state.memo if use_memo and state is not None else None
    with threadpool_limits(limits=1) if state is None else state.one_thread():
        return [execute(run, inputs, options, memo, limit_threads=False) for run, inputs, options in items]


def _failed_outcome(exc) -> dict:
    return {"status": "failed", "record": {}, "error_type": type(exc).__name__, "error_message": str(exc),
            "traceback": "", "warnings": [], "elapsed": math.nan, "cpu_time": math.nan, "worker": "",
            "peak_rss": math.nan}


class _ChunkSizer:
    """How many tasks go into one dask task, from the measured task times.

    Tasks of tens of milliseconds (force-curve fits) would spend a good part of
    their time in dask's per-task bookkeeping and in round trips to the
    scheduler, on the same cores; grouping them into chunks of about
    ``target`` seconds of work amortises it. Chunks stay small enough that
    every worker gets several of the remaining ones (no idle worker at the
    end) and that a killed client loses little. ``fixed`` overrides.
    """

    def __init__(self, nthreads: int, fixed: int | None = None, target: float = CHUNK_SECONDS):
        self.nthreads, self.fixed, self.target = nthreads, fixed, target
        self.time = 0.0
        self.count = 0

    def observe(self, outcome):
        t = outcome.get("elapsed", math.nan)
        if isinstance(t, float) and math.isfinite(t):
            self.time += t
            self.count += 1

    def size(self, remaining: int) -> int:
        if self.fixed is not None:
            return self.fixed
        if self.count == 0:
            return 1
        mean = max(self.time / self.count, 1e-6)
        balanced = max(1, remaining // (4 * self.nthreads))
        return max(1, min(int(self.target / mean), balanced))


def _run_on_client(client, todo, finished, cache, chunk_size=None):
    from distributed import as_completed

    register = getattr(client, "register_plugin", None) or client.register_worker_plugin  # before 2023.9.2
    register(_state_plugin())
    nthreads = max(sum(client.nthreads().values()), 1)
    sizer = _ChunkSizer(nthreads, chunk_size)
    # a bounded window of submitted chunks: workers never idle (two per thread queued), the client holds few
    # results, and a killed client leaves little half-done work
    window = 2 * nthreads + 2
    pending = list(reversed(todo))
    by_future = {}

    def submit(ac=None):
        if not pending:
            return False
        chunk = [pending.pop() for _ in range(min(sizer.size(len(pending)), len(pending)))]
        items = [(t.spec.run, t.inputs, t.options) for t in chunk]
        fut = client.submit(_execute_chunk_on_worker, items, cache, pure=False,
                            key=f"{chunk[0].kind}-{chunk[0].key[:16]}-{len(chunk)}-{os.urandom(4).hex()}")
        by_future[fut] = chunk
        if ac is not None:
            ac.add(fut)
        return True

    for _ in range(window):
        if not submit():
            break
    ac = as_completed(list(by_future))
    try:
        for fut in ac:
            chunk = by_future.pop(fut)
            if fut.status == "finished":
                outcomes = fut.result()
            else:  # the worker died, the chunk could not be pickled...
                outcomes = [_failed_outcome(fut.exception())] * len(chunk)
            fut.release()
            for task, outcome in zip(chunk, outcomes):
                sizer.observe(outcome)
                finished(task, outcome)
            submit(ac)
    finally:
        for fut in by_future:
            fut.cancel()
    return len(client.nthreads())
