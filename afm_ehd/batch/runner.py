"""Running a batch: serially in this process or on a dask.distributed cluster, saving as it goes."""
from __future__ import annotations

import importlib
import importlib.util
import math
import os
import time as _time
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..physics._checks import shown as _shown
from ._deadline import TaskTimeoutError
from ._execute import MEMO_SIZE, TERMINATING, DiscretisationMemo, Outcome, _peak_rss, execute
from ._no_worker import _WORKER_CHECK, NO_WORKER_TIMEOUT, ClusterLostError, _completed, _NoWorkerGuard, _result
from .store import BatchStore
from .tasks import Task, canonical

_MOVED = (MEMO_SIZE, _peak_rss, _WORKER_CHECK)  # to afm_ehd.batch._execute and _no_worker; still importable here
__all__ = ["run_batch", "BatchSummary", "execute", "DiscretisationMemo", "local_cluster", "TaskTimeoutError",
           "ClusterLostError", "NO_WORKER_TIMEOUT"]

#: Work [s] aimed at per dask task when short tasks are grouped (see :class:`_ChunkSizer`).
CHUNK_SECONDS = 0.5
#: Least work [s] per worker of the cluster in a chunk of short tasks (see :class:`_ChunkSizer`)
CHUNK_FLOOR = 0.02
_PLUGIN = "afm_ehd-discretisations"
#: dask settings of :func:`local_cluster`: monitoring slowed to what a batch needs (the dashboard's profile page
#: stays empty; a worker past its memory limit is caught within 0.5 s instead of 0.1 s)
QUIET_DASK = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
              "distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "500ms"}

#: dask settings of :func:`local_cluster` so that a worker that dies fails few dask tasks besides the one it was
#: running, at once: one root-ish task sent to a worker per thread (dask's default 1.1 sends a second, which shares
#: the first one's fate: the scheduler fails every task a dead worker held), and no dask retries (with dask's 3 a
#: task that killed its worker took 4 restarts per try). They only save work: tasks dask does not count as root-ish
#: are still sent several to a worker, so run_batch's verdict on a worker's death does not rely on them (it reruns
#: each afm_ehd task of a failed chunk in a process of its own; see _run_on_client)
ISOLATING_DASK = {"distributed.scheduler.worker-saturation": 1.0, "distributed.scheduler.allowed-failures": 0}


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
              chunk_size: int | None = None, verify: bool = False, timeout: float | None = None,
              no_worker_timeout: float = NO_WORKER_TIMEOUT) -> BatchSummary:
    """Run many tasks, storing each as it finishes; a re-run with the same store resumes.

    Parameters
    ----------
    tasks : sequence of Task
        From :func:`simulate_tasks`, :func:`linear_response_tasks`,
        :func:`modulus_tasks` or built by hand; keys must be distinct.
    store : str or path
        Batch store file, created if absent. Tasks whose key it already holds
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
    timeout : float, optional
        Longest a task may run [s]: one running longer is stopped and stored
        as failed (``error_type`` ``"TaskTimeoutError"``), serially and on a
        cluster. Code that never returns to Python (a hung C extension) is
        stopped on a cluster by ending its worker after 10 s more (costing
        only that task); serially it cannot be.
    no_worker_timeout : float
        On a cluster: longest the batch waits [s] once the cluster, which had
        workers, has none (a remote cluster shut down, every worker lost for
        good) before it raises :class:`ClusterLostError`. The clock starts
        only after the cluster had a worker, so a job queue that is slow to
        start the first ones is waited for; workers coming back (a restart)
        stop it.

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
        ``parallel=False``, ``n_workers`` < 1, or a ``timeout`` or
        ``no_worker_timeout`` that is not a number of seconds > 0.
    ClusterLostError
        The cluster had no worker for ``no_worker_timeout`` seconds; the
        store holds every finished task and a re-run resumes.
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
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                or not math.isfinite(timeout) or timeout <= 0):
        raise ValueError(f"timeout must be None or a number of seconds > 0, got {_shown(timeout)}")
    timeout = None if timeout is None else float(timeout)
    if isinstance(no_worker_timeout, bool) or not isinstance(no_worker_timeout, (int, float)) \
            or not math.isfinite(no_worker_timeout) or no_worker_timeout <= 0:
        raise ValueError(f"no_worker_timeout must be a number of seconds > 0, got {_shown(no_worker_timeout)}")
    no_worker_timeout = float(no_worker_timeout)
    with _terminate_as_exit(), BatchStore.open(store, "a", verify=verify) as st:
        torn = st.discarded
        todo = [t for t in tasks if t.key not in st or (st.status(t.key) == "failed" and (retry_failed or st.rerun(t.key)))]
        skipped = len(tasks) - len(todo)
        counts = {"ok": 0, "failed": 0}
        fresh_failures = []  # this call's, in the order stored: no store reads for them at the end
        bar = _bar(len(todo), progress)

        def finished(task, outcome):
            st.write(task.key, kind=task.kind, label=task.label, params=dict(task.params),
                     options=canonical(task.options), status=outcome["status"], record=outcome["record"],
                     error_type=outcome["error_type"], error_message=outcome["error_message"],
                     traceback=outcome["traceback"], wall_time=outcome["wall_time"],
                     cpu_time=outcome.get("cpu_time", math.nan), worker=outcome["worker"],
                     peak_rss=outcome["peak_rss"], warnings=outcome["warnings"], rerun=outcome.get("rerun", False))
            counts[outcome["status"]] += 1
            if outcome["status"] == "failed":
                fresh_failures.append((task.key, task.label, outcome["error_type"], outcome["error_message"]))
            if bar is not None:
                bar.set_postfix(ok=counts["ok"], failed=counts["failed"], refresh=False)
                bar.update(1)
            if callback is not None:
                callback(task, outcome)

        try:
            mode, workers, dashboard = _dispatch(todo, finished, client, parallel, n_workers, cache, chunk_size,
                                                 timeout, no_worker_timeout)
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

    Killed by the default SIGTERM action, the process would stop at once
    (the store survives that too: at most a torn last record), without
    shutting down a cluster it started. Raising ``SystemExit(128 + SIGTERM)`` instead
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
        TERMINATING.set()  # so that a task running now passes it on instead of storing it
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        TERMINATING.clear()


def _bar(total, progress):
    if not progress:
        return None
    from afm_ehd._core.progress import tqdm

    return tqdm(total=total, desc="batch", unit="task")


def _dispatch(todo, finished, client, parallel, n_workers, cache, chunk_size, timeout=None,
              no_worker_timeout=NO_WORKER_TIMEOUT):
    """Run ``todo``, calling ``finished(task, outcome)`` in this process as each ends; (mode, workers, dashboard)."""
    if client is None and parallel is not False:
        dist = _distributed()
        if dist is None:
            if parallel:
                print("dask.distributed is not installed (pip install 'afm_ehd[parallel]'): running serially")
        elif todo:
            return _run_local_cluster(dist, todo, finished, n_workers, cache, chunk_size, timeout, no_worker_timeout)
    if client is not None:
        return "dask", _run_on_client(client, todo, finished, cache, chunk_size, timeout, no_worker_timeout), ""
    from threadpoolctl import threadpool_limits

    memo = DiscretisationMemo() if cache else None
    with threadpool_limits(limits=1):  # once for the batch, as on a worker for a chunk
        for task in todo:
            finished(task, execute(task.spec.run, task.inputs, task.options, memo, limit_threads=False,
                                   timeout=timeout))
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
        with dask.config.set({f"distributed.nanny.pre-spawn-environ.{key}": None, **QUIET_DASK, **ISOLATING_DASK}):
            return distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                            dashboard_address=":0" if dashboard and has_bokeh else None)
    finally:
        if saved is not None:
            os.environ[key] = saved


#: dask setting while :func:`run_batch` runs on a cluster it started. dask's 15 s: a worker not back within 15 s of its
#: death had its nanny closed for good by the cluster (read when a worker leaves); under load (10-15 on 2 cores) a
#: restart took longer, so the restarted worker was closed some 20 s after it began, the task it ran stored as
#: KilledWorker, and with every worker so gone the batch waited forever
PATIENT_DASK = {"distributed.deploy.lost-worker-timeout": "1h"}


def _run_local_cluster(dist, todo, finished, n_workers, cache, chunk_size, timeout=None,
                       no_worker_timeout=NO_WORKER_TIMEOUT):
    import dask

    with dask.config.set(PATIENT_DASK):
        return _run_patient_local_cluster(dist, todo, finished, n_workers, cache, chunk_size, timeout,
                                          no_worker_timeout)


def _run_patient_local_cluster(dist, todo, finished, n_workers, cache, chunk_size, timeout=None,
                               no_worker_timeout=NO_WORKER_TIMEOUT):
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
            workers = _run_on_client(client, todo, finished, cache, chunk_size, timeout, no_worker_timeout)
    finally:
        cluster.close()
    return "dask", workers, dashboard


def _execute_chunk_on_worker(items, use_memo, timeout=None, isolated=False):
    if isolated:   # suspects of a worker's death: each in a process of its own (see _run_on_client)
        from ._isolate import execute_isolated

        return [execute_isolated(run, inputs, options, timeout=timeout) for run, inputs, options in items]
    from threadpoolctl import threadpool_limits

    state = _worker_state()
    memo = state.memo if use_memo and state is not None else None
    with threadpool_limits(limits=1) if state is None else state.one_thread():
        return [execute(run, inputs, options, memo, limit_threads=False, timeout=timeout,
                        _hard_timeout=state is not None) for run, inputs, options in items]


#: Times a suspect is run in a process of its own before a cluster that keeps losing it is given up on (LostTask)
ISOLATED_TRIES = 3


def _worker_loss(exc) -> bool:
    """Whether a dask task failed because the cluster lost it (its worker died or closed), not by its own error."""
    return exc is None or type(exc).__name__ in ("KilledWorker", "CancelledError", "CommClosedError",
                                                 "FutureCancelledError", "_WorkerClosing")


def _failed_outcome(exc, tries: int = 0) -> dict:
    """The outcome of a task whose dask task did not finish: lost ``tries`` times, or failed to be sent or run."""
    if _worker_loss(exc):
        etype, rerun = "LostTask", True
        message = (f"the cluster lost the task {tries} times while it ran in a process of its own (its worker died "
                   f"or closed; last: {type(exc).__name__}: {exc}); a later run_batch on this store runs it again")
    else:  # e.g. the chunk could not be pickled
        etype, message, rerun = type(exc).__name__, str(exc), False
    return Outcome({"status": "failed", "record": {}, "error_type": etype, "error_message": message, "traceback": "",
                    "warnings": [], "wall_time": math.nan, "cpu_time": math.nan, "worker": "", "peak_rss": math.nan,
                    "rerun": rerun})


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
        # the task's CPU time where known: its wall time on a loaded machine (3-4 x the CPU time at load 8 on 2
        # cores) made chunks of a few tasks, each paying dask's few milliseconds of the client's CPU
        t = outcome.get("cpu_time", math.nan)
        if not (isinstance(t, float) and math.isfinite(t)):
            t = outcome.get("wall_time", outcome.get("elapsed", math.nan))   # the old name, from a caller's dict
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
        # every chunk costs the client, one process for the whole cluster, some 5 ms of CPU (dask's messages, the
        # submission, the result): with many workers the balanced share got so small that the client was busy all
        # the time. At least CHUNK_FLOOR s of work per worker in a chunk: bench_batch_scaling's model of 1024 fits
        # of 40 ms on 16 / 32 workers, 69 % / 32 % efficiency before, 81 % / 55 % with it; on 2 workers no change
        floor = math.ceil(round(self.nthreads * CHUNK_FLOOR / mean, 9))
        return max(1, min(int(self.target / mean), max(balanced, floor)))


def _run_on_client(client, todo, finished, cache, chunk_size=None, timeout=None, no_worker_timeout=NO_WORKER_TIMEOUT):
    """Run ``todo`` in chunks on ``client``; a chunk whose worker died has each of its tasks run again alone.

    So a task that kills its worker costs only itself: the others of its chunk
    (innocent, or already finished when the worker died) are retried
    automatically, and it is stored as failed (``KilledWorker``) when it
    ends its process alone too.

    "Alone" means in a child process of its own, started by the worker
    (:func:`~afm_ehd.batch._isolate.execute_isolated`): the verdict is that
    process's exit status. It used to be the worker's death, which is not the
    task's own: dask sends a worker more tasks than threads when it does not
    count them as root-ish (a group of at most twice the cluster's threads,
    fewer while a killed worker restarts) or ``worker-saturation`` exceeds 1
    (dask's default 1.1), a worker's death fails every task it holds, and a
    restarted worker was seen closed by dask some 20 s later under load. An
    innocent task retried next to the one that kills, or on such a worker,
    was stored as ``KilledWorker`` (one CI run in four). A worker lost while a
    suspect runs in its child is not held against the suspect: it runs again,
    up to :data:`ISOLATED_TRIES` times, after which it is stored as failed
    with ``rerun`` (``LostTask``): the next ``run_batch`` runs it again. A
    suspect costs the start of a Python process (about 0.5-1 s of CPU),
    paid only after a worker died.
    """
    from distributed import as_completed

    register = getattr(client, "register_plugin", None) or client.register_worker_plugin  # before 2023.9.2
    register(_state_plugin())
    nthreads = max(sum(client.nthreads().values()), 1)
    sizer = _ChunkSizer(nthreads, chunk_size)
    # a bounded window of submitted chunks: workers never idle (two per thread queued), the client holds few
    # results, and a killed client leaves little half-done work
    window = 2 * nthreads + 2
    pending = list(reversed(todo))
    alone, tries = [], {}   # tasks to run on their own, in a process of their own; how often they were
    by_future = {}
    ac = as_completed()

    def submit():
        isolated = bool(alone)
        if alone:
            chunk = [alone.pop()]
        elif pending:
            chunk = [pending.pop() for _ in range(min(sizer.size(len(pending)), len(pending)))]
        else:
            return False
        items = [(t.spec.run, t.inputs, t.options) for t in chunk]
        fut = client.submit(_execute_chunk_on_worker, items, cache, timeout, isolated, pure=False,
                            key=f"{chunk[0].kind}-{chunk[0].key[:16]}-{len(chunk)}-{os.urandom(4).hex()}")
        by_future[fut] = chunk
        ac.add(fut)
        return True

    while len(by_future) < window and submit():
        pass
    try:
        guard = _NoWorkerGuard(client, no_worker_timeout)
        for fut in _completed(ac, guard):
            chunk = by_future.pop(fut)
            outcomes, exc = None, None
            if fut.status == "finished":
                try:
                    outcomes = _result(fut, guard)
                except BaseException as err:  # its worker died before the result was fetched, and so did dask's rerun
                    if isinstance(err, (KeyboardInterrupt, SystemExit, ClusterLostError)):  # Ctrl-C, SIGTERM, no worker
                        raise
                    exc = err
            else:  # the worker died, the chunk was lost (a finished result on a worker that died since: "lost")...
                try:
                    exc = fut.exception() if fut.status == "error" else None
                except BaseException as err:  # a cancelled future raises its CancelledError
                    if isinstance(err, (KeyboardInterrupt, SystemExit)):
                        raise
                    exc = err
            fut.release()
            if outcomes is not None:
                for task, outcome in zip(chunk, outcomes):
                    sizer.observe(outcome)
                    finished(task, outcome)
            else:
                for task in reversed(chunk):
                    n = tries.get(task.key, 0)
                    if n and not _worker_loss(exc) or n >= ISOLATED_TRIES:
                        finished(task, _failed_outcome(exc, n))
                    else:   # the cluster lost it: never the verdict on the task, which only its own process gives
                        tries[task.key] = n + 1
                        alone.append(task)
            while len(by_future) < window and submit():
                pass
    finally:
        for fut in by_future:
            fut.cancel()
    return len(client.nthreads())
