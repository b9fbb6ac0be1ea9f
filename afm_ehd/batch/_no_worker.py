"""The guard of a cluster run against a cluster that lost every worker for good (run_batch waited for ever)."""
from __future__ import annotations

import time as _time

from .._core.errors import AfmEhdError

__all__ = ["ClusterLostError", "NO_WORKER_TIMEOUT"]

#: Seconds a cluster run may go on with no worker (after it had some) before run_batch gives up (ClusterLostError)
NO_WORKER_TIMEOUT = 300.0
#: Seconds between two looks at the cluster's workers while no finished chunk is waiting
_WORKER_CHECK = 2.0


class ClusterLostError(AfmEhdError, RuntimeError):
    """The dask cluster of a batch lost every worker and got none back within ``run_batch(..., no_worker_timeout=T)``.

    Raised by :func:`run_batch` after the store is closed (it holds every task
    finished so far) and the chunks in flight are cancelled: ``run_batch`` on
    the same store, with a cluster that has workers (or serially), resumes.
    """


def _worker_count(client) -> int:
    """Workers the scheduler knows now (0 if it cannot be asked: a cluster gone with its scheduler)."""
    try:
        return len(client.nthreads())
    except Exception:   # noqa: BLE001 - a closed comm, a timeout, a scheduler gone: no worker reachable
        return 0


class _NoWorkerGuard:
    """Raises ClusterLostError once the cluster has had no worker for ``timeout`` seconds, counted from when it had
    workers and lost the last (a cluster that never had one, a job queue starting, is waited for).

    :meth:`check` asks the scheduler at most every :data:`_WORKER_CHECK` seconds; call it whenever the batch waits.
    """

    def __init__(self, client, timeout, clock=_time.monotonic):
        self.client, self.timeout, self.clock = client, timeout, clock
        self.had_workers = _worker_count(client) > 0
        self.lost_since = None
        self.next_check = clock() + _WORKER_CHECK

    def check(self) -> None:
        now = self.clock()
        if now < self.next_check:
            return
        self.next_check = now + _WORKER_CHECK
        if _worker_count(self.client):
            self.had_workers, self.lost_since = True, None
        elif self.had_workers:
            self.lost_since = now if self.lost_since is None else self.lost_since
            if now - self.lost_since >= self.timeout:
                raise ClusterLostError(
                    f"the dask cluster has had no worker for {now - self.lost_since:.0f} s (no_worker_timeout = "
                    f"{self.timeout:g} s): its workers were lost and none came back. The store holds every task "
                    "finished so far; run_batch on the same store with a cluster that has workers (or serially) "
                    "resumes")


def _completed(ac, guard):
    """The futures of ``ac`` as they complete, like iterating ``ac``, with ``guard`` checked while none is ready.

    It waits on as_completed's own condition in steps of 0.1 s (as its iterator does); a ready future is taken
    with ``next``, which then never blocks. An empty ``ac`` ends the iteration.
    """
    while True:
        if ac.has_ready() or ac.is_empty():
            try:
                fut = next(ac)
            except StopIteration:
                return
            yield fut
            continue
        with ac.thread_condition:
            ac.thread_condition.wait(timeout=0.1)
        guard.check()


def _result(fut, guard):
    """``fut.result()``, with ``guard`` checked while it waits: a finished chunk whose worker went before its result
    was fetched goes back to waiting for a worker to compute it again (without one, ``result()`` never returned)."""
    while True:
        try:
            return fut.result(timeout=_WORKER_CHECK)
        except TimeoutError:
            if fut.status in ("error", "cancelled"):   # the chunk's own failure, raised as such
                raise
            guard.check()
