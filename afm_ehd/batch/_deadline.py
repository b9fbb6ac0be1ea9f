"""Task time limits: a watchdog thread that stops a task running past its ``timeout``.

The watchdog raises :class:`TaskTimeout` in the thread running the task
(``PyThreadState_SetAsyncExc``), at its next Python bytecode, and again every
second while the task goes on (a task that catches everything is stopped all
the same). It is a ``BaseException``, so a task's ``except Exception`` does
not swallow it; :func:`~afm_ehd.batch.execute` records it as a failed task
(``error_type`` ``"TaskTimeoutError"``). Code that never returns to the
interpreter (a hung C extension) cannot be interrupted this way: on a dask
worker (``hard=True``) the watchdog then ends the worker process after
``grace`` seconds more, which costs only that task (see
:func:`~afm_ehd.batch.run_batch`); in a serial batch it waits.
"""
from __future__ import annotations

import ctypes
import os
import threading

__all__ = ["TaskTimeout", "TaskTimeoutError", "deadline"]

#: Seconds a task on a dask worker may ignore its timeout before the worker process is ended
GRACE = 10.0
#: Exit status of a worker ended by the watchdog
EXIT_STATUS = 70


class TaskTimeout(BaseException):
    """Raised inside a task that ran past its timeout (internal: recorded as ``TaskTimeoutError``)."""


class TaskTimeoutError(TimeoutError):
    """What a stored task that ran past ``run_batch(..., timeout=...)`` reports as its error type."""


def _raise_in(thread_id: int, exc) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread_id), ctypes.py_object(exc) if exc else None)


class deadline:
    """Run the ``with`` body with a time limit [s] (None: none): TaskTimeout is raised in it when it is exceeded.

    ``hard``: if the body ignores it for ``grace`` seconds more, end the process (``os._exit``; dask workers only).
    """

    def __init__(self, timeout: float | None, *, hard: bool = False, grace: float = GRACE):
        self.timeout, self.hard, self.grace = timeout, hard, grace

    def __enter__(self):
        if self.timeout is None:
            return self
        self._target = threading.get_ident()
        self._lock = threading.Lock()
        self._running, self._fired = True, False
        self._done, self._go = threading.Event(), threading.Event()
        threading.Thread(target=self._watch, name="afm_ehd-task-deadline", daemon=True).start()
        try:  # the clock starts only now: nothing can be raised inside threading's own start-up
            self._go.set()
            return self
        except TaskTimeout:  # a limit so short that it passed before the body began
            self.__exit__(TaskTimeout, None, None)
            raise

    def _watch(self):
        self._go.wait()
        if self._done.wait(self.timeout):
            return
        waited = 0.0
        while True:
            with self._lock:
                if not self._running:
                    return
                self._fired = True
                _raise_in(self._target, TaskTimeout)
            if self._done.wait(1.0):
                return
            waited += 1.0
            if self.hard and waited >= self.grace:
                os._exit(EXIT_STATUS)

    def __exit__(self, etype, exc, tb):
        if self.timeout is None:
            return False
        while True:
            try:
                with self._lock:
                    self._running = False
                    if self._fired:
                        _raise_in(self._target, None)   # one set but not yet delivered must not escape later
                break
            except TaskTimeout:   # delivered just now, before the watchdog was disarmed
                etype = TaskTimeout
        self._done.set()
        if etype is not None and issubclass(etype, TaskTimeout):
            raise TaskTimeout(f"the task ran longer than its timeout of {self.timeout:g} s and was stopped") from None
        return False
