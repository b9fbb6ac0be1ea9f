"""Task time limits: a watchdog thread that stops a task running past its ``timeout``.

The watchdog raises ``SystemExit`` in the thread running the task
(``PyThreadState_SetAsyncExc``), at its next Python bytecode, and again every
second while the task goes on (a task that catches everything is stopped all
the same): not an ``Exception``, so a task's ``except Exception`` does not
swallow it. Leaving the time limit turns it into :class:`TaskTimeoutError`,
which :func:`~afm_ehd.batch.execute` records as the task's error. Code that never returns to the
interpreter (a hung C extension) cannot be interrupted this way: on a dask
worker (``hard=True``) the watchdog then ends the worker process after
``grace`` seconds more, which costs only that task (see
:func:`~afm_ehd.batch.run_batch`); in a serial batch it waits.
"""
from __future__ import annotations

import ctypes
import math
import os
import threading

from .._core.errors import AfmEhdError

__all__ = ["TaskTimeoutError", "deadline"]

#: Seconds a task on a dask worker may ignore its timeout before the worker process is ended
GRACE = 10.0
#: Exit status of a worker ended by the watchdog
EXIT_STATUS = 70


class TaskTimeoutError(AfmEhdError, TimeoutError):
    """A task ran longer than ``run_batch(..., timeout=...)`` and was stopped (stored as its error)."""


def _raise_in(thread_id: int, exc) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread_id), ctypes.py_object(exc) if exc else None)


class _Watchdog:
    """One thread per process that raises SystemExit in the threads whose deadline passed (a thread per task cost
    ~1 ms a task at load 18; arming and disarming this one costs a lock and a notify)."""

    def __init__(self):
        self.cv = threading.Condition()
        self.jobs = {}
        self.thread = None
        self.wake = math.inf   # when the thread wakes next (monotonic s)

    def arm(self, job) -> None:
        with self.cv:
            if self.thread is None or not self.thread.is_alive():  # a fork leaves the thread behind
                self.thread = threading.Thread(target=self._run, name="afm_ehd-task-deadlines", daemon=True)
                self.thread.start()
            self.jobs[id(job)] = job
            if job.due < self.wake:   # otherwise it wakes early enough anyway: no context switch per task
                self.cv.notify()

    def disarm(self, job) -> None:
        with self.cv:
            self.jobs.pop(id(job), None)
            if job.fired:
                _raise_in(job.target, None)   # one set but not yet delivered must not escape later

    def _run(self):
        import time

        with self.cv:
            while True:
                now = time.monotonic()
                for job in list(self.jobs.values()):
                    if job.due <= now:
                        job.fired = True
                        _raise_in(job.target, SystemExit)
                        job.due = now + 1.0          # again every second while the task goes on
                        if job.hard and now >= job.start + job.timeout + job.grace:
                            os._exit(EXIT_STATUS)
                self.wake = min((j.due for j in self.jobs.values()), default=math.inf)
                self.cv.wait(None if self.wake == math.inf else max(self.wake - now, 0.0))


_WATCHDOG = _Watchdog()


class deadline:
    """Run the ``with`` body with a time limit [s] (None: none): stopped (SystemExit) when it is exceeded, it raises
    :class:`TaskTimeoutError`.

    ``hard``: if the body ignores it for ``grace`` seconds more, end the process (``os._exit``; dask workers only).
    """

    def __init__(self, timeout: float | None, *, hard: bool = False, grace: float = GRACE):
        self.timeout, self.hard, self.grace = timeout, hard, grace
        self.fired = False

    def __enter__(self):
        if self.timeout is None:
            return self
        import time

        self.target = threading.get_ident()
        self.start = time.monotonic()
        self.due = self.start + self.timeout
        try:  # the clock is armed last: nothing can be raised inside the watchdog's own start-up
            _WATCHDOG.arm(self)
            return self
        except SystemExit:  # a limit so short that it passed before the body began
            self.__exit__(SystemExit, None, None)
            raise

    def __exit__(self, etype, exc, tb):
        if self.timeout is None:
            return False
        while True:
            try:
                _WATCHDOG.disarm(self)
                break
            except SystemExit:   # delivered just now, before the watchdog was disarmed
                etype = SystemExit
        if self.fired and etype is not None and issubclass(etype, SystemExit):
            raise TaskTimeoutError(f"the task ran longer than its timeout of {self.timeout:g} s and was "
                                   "stopped") from None
        return False
