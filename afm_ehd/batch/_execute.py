"""Running one task where it is (a worker, or the client of a serial batch) and reporting how it went."""
from __future__ import annotations

import math
import os
import socket
import sys
import time as _time
import traceback as _traceback
import warnings as _warnings
from collections import OrderedDict

import threading

from ._deadline import deadline

__all__ = ["execute", "DiscretisationMemo", "MEMO_SIZE", "Outcome"]

#: Grids and wall operators kept per worker (a few MB each at most).
MEMO_SIZE = 16


class Outcome(dict):
    """What :func:`execute` reports of one task (a dict); ``outcome["elapsed"]``, the old name of ``"wall_time"``,
    still reads it, with a DeprecationWarning (docs/design.md, "Names")."""

    def __missing__(self, key):
        if key == "elapsed" and "wall_time" in self:
            from .._core.deprecation import deprecated_name

            deprecated_name('outcome["elapsed"]', 'outcome["wall_time"]', what="durations are named wall_time")
            return self["wall_time"]
        raise KeyError(key)


#: Set by the batch's SIGTERM handler before it raises SystemExit: that one stops the batch (a task's own is stored)
TERMINATING = threading.Event()



class DiscretisationMemo(OrderedDict):
    """Least-recently-used mapping of discretisations, ``maxsize`` entries, and the worker's wall operators.

    ``operators`` (a :class:`~afm_ehd.solvers.WallOperatorCache`) serves what the mapping misses: tasks on one
    grid that differ in the viscosity or surface forces share the operator, a new modulus or nu costs a matrix
    product on the grid's kept Bessel pieces (not rescaled: bitwise a fresh build, whatever the task order).
    """

    def __init__(self, maxsize: int = MEMO_SIZE):
        from ..solvers._setup import WallOperatorCache

        super().__init__()
        self.maxsize = maxsize
        self.operators = WallOperatorCache(rescale=False)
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


def execute(run, inputs, options, memo=None, *, limit_threads: bool = True, timeout: float | None = None,
            _hard_timeout: bool = False) -> dict:
    """Run one task where it is (worker or client) and report; never raises for a failing task.

    Every exception a task raises is recorded, ``SystemExit`` and other
    ``BaseException`` subclasses included (``error_type`` names it); only
    ``KeyboardInterrupt`` and the batch's own SIGTERM exit pass. ``timeout``
    [s] stops a task running longer (recorded as ``TaskTimeoutError``; see
    :mod:`afm_ehd.batch._deadline` for what can and cannot be stopped).

    BLAS and OpenMP are limited to one thread (workers already run one task
    per core); ``limit_threads=False`` leaves that to the caller, who sets the
    limit once for many tasks (entering and leaving ``threadpool_limits``
    scans every loaded library: 2-3 ms, about 6 % of a force-curve fit).
    ``memo`` (a mapping) lets tasks with the same discretisation share it.
    Returns ``{"status", "record", "error_type", "error_message",
    "traceback", "warnings", "started", "wall_time", "cpu_time", "worker",
    "peak_rss"}`` (times in s, memory in bytes; ``started`` is the
    wall-clock start, ``time.time()``, for timelines of where workers idled).
    """
    from contextlib import nullcontext

    from threadpoolctl import threadpool_limits

    from ..solvers._setup import reuse_discretisations

    started = _time.time()
    t0, c0 = _time.perf_counter(), _time.process_time()
    out = Outcome(started=started, status="ok", record=None, error_type="", error_message="", traceback="")
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        try:
            with deadline(timeout, hard=_hard_timeout), \
                    threadpool_limits(limits=1) if limit_threads else nullcontext():
                if memo is None:
                    out["record"] = run(inputs, options)
                else:
                    with reuse_discretisations(memo, memo.operators if isinstance(memo, DiscretisationMemo) else None):
                        out["record"] = run(inputs, options)
        except BaseException as exc:  # every failure is recorded, none stops the batch (SystemExit neither)
            if isinstance(exc, KeyboardInterrupt) or (isinstance(exc, SystemExit) and TERMINATING.is_set()):
                raise  # the user's Ctrl-C, the batch's SIGTERM: stop the batch
            message = str(exc) if not isinstance(exc, SystemExit) else f"the task called sys.exit({exc.code!r})"
            out.update(status="failed", record=_error_details(exc), error_type=type(exc).__name__,
                       error_message=message, traceback="".join(_traceback.format_exception(exc)[-12:]))
    out["warnings"] = list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))
    out["wall_time"] = _time.perf_counter() - t0
    out["cpu_time"] = _time.process_time() - c0
    out["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    out["peak_rss"] = _peak_rss()
    return out


def _error_details(exc) -> dict:
    # where a case left the model (OutsideModelError carries time [s] and gap [m])
    return {k: float(getattr(exc, k)) for k in ("time", "gap") if isinstance(getattr(exc, k, None), (int, float))}
