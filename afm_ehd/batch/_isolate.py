"""Running one task in a process of its own, so that whether it ends its process is told by that process alone.

A dask worker's death fails every task the worker held, and workers also go
for reasons of their own (a restarted worker closed by its nanny, the system
killing it for memory). Told by the worker's death, the verdict "this task
kills its process" depended on which tasks dask had put together and when.
Run in a child process, a task that kills its process ends only the child,
whose exit status is the verdict; the worker survives and reports it.
"""
from __future__ import annotations

import math
import os
import pickle
import signal
import subprocess
import sys
import tempfile

from .._core.errors import AfmEhdError

__all__ = ["execute_isolated"]

#: Seconds past the task's timeout (and the watchdog's grace) before the parent ends a child that is still running:
#: a safety net behind the child's own watchdog, wide enough for the child's start (5 s at load 10 on 2 cores)
MARGIN = 60.0


def _describe(status: int) -> str:
    if status < 0:
        try:
            return f"signal {signal.Signals(-status).name}"
        except ValueError:
            return f"signal {-status}"
    from ._deadline import EXIT_STATUS

    return "the watchdog ended it: it ignored its timeout" if status == EXIT_STATUS else f"exit status {status}"


def execute_isolated(run, inputs, options, *, timeout: float | None = None) -> dict:
    """:func:`~afm_ehd.batch.execute` of one task in a fresh Python process; the outcome of a child that died says so.

    The child gets the task by cloudpickle (functions of notebooks and scripts
    too) and this process's ``sys.path``; it writes its outcome to a file
    (the task's own prints cannot garble it). A child that ends without one
    (a signal, ``os._exit``, the watchdog ending a task deaf to its timeout)
    gives a failed outcome, ``error_type`` ``"KilledWorker"``, naming how it
    ended. A task still running ``timeout`` + the watchdog's grace +
    :data:`MARGIN` seconds after it started is killed (the same verdict).
    """
    import cloudpickle

    from ._deadline import GRACE

    fd, out_path = tempfile.mkstemp(prefix="afm_ehd-task-", suffix=".pkl")
    os.close(fd)
    try:
        payload = cloudpickle.dumps((run, inputs, options, timeout, out_path))
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        proc = subprocess.Popen([sys.executable, "-c", "from afm_ehd.batch._isolate import _child; _child()"],
                                stdin=subprocess.PIPE, env=env)
        try:
            proc.stdin.write(payload)
            proc.stdin.close()
        except BrokenPipeError:  # the child died before reading its task
            pass
        limit = None if timeout is None else timeout + GRACE + MARGIN
        overdue = False
        try:
            status = proc.wait(limit)
        except subprocess.TimeoutExpired:
            proc.kill()
            status, overdue = proc.wait(), True
        except BaseException:  # Ctrl-C, the worker closing: the child does not outlive its task's worker
            proc.kill()
            proc.wait()
            raise
        with open(out_path, "rb") as fh:
            data = fh.read()
        if status == 0 and data:
            return pickle.loads(data)
    finally:
        os.unlink(out_path)
    if _worker_closing():   # the child went with its worker (closed by dask): no verdict on the task
        raise _WorkerClosing(f"the worker closed while the task ran in its own process ({_describe(status)})")
    from ._execute import Outcome

    return Outcome({"status": "failed", "record": {}, "error_type": "KilledWorker",
                   "error_message": (f"its process died while it ran alone ("
                                     + (f"ended {limit:g} s after it began: it ignored its timeout" if overdue
                                        else _describe(status)) + "), after its worker had died "
                                     "while running it with others: the task ended the process, the system killed it "
                                     "for memory, or it ignored its timeout"),
                   "traceback": "", "warnings": [], "wall_time": math.nan, "cpu_time": math.nan, "worker": "",
                   "peak_rss": math.nan, "rerun": False})


class _WorkerClosing(AfmEhdError):
    """The dask worker closed while its isolated task ran: the run tells nothing of the task (run_batch reruns it).

    Internal (never stored): run_batch takes it as the cluster losing the task."""


def _worker_closing() -> bool:
    try:
        from distributed import get_worker

        status = get_worker().status.name
    except (ImportError, ValueError):   # not on a worker (run by hand)
        return False
    return status not in ("running", "paused")


def _child() -> None:
    """In the child: read the task from stdin, run it, write the outcome (pickle) to the file it names."""
    import cloudpickle

    from ._execute import execute

    run, inputs, options, timeout, out_path = cloudpickle.loads(sys.stdin.buffer.read())
    out = execute(run, inputs, options, timeout=timeout, _hard_timeout=timeout is not None)
    with open(out_path, "wb") as fh:
        pickle.dump(out, fh)
