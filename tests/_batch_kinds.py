"""Task kinds used by the batch tests (importable by worker and child processes)."""
import os
import time

import numpy as np
from threadpoolctl import threadpool_info

import afm_ehd as ae
from afm_ehd.batch import task_kind
from afm_ehd.batch.tasks import TASK_KINDS

PROBE, FLUID = ae.Sphere(10e-6), ae.Fluid(0.1)


@task_kind("test_slow_lr", load=TASK_KINDS["linear_response"].load, row=TASK_KINDS["linear_response"].row)
def slow_linear_response(inputs, options):
    """linear_response of a half-space at one gap, then a pause (AFM_EHD_TEST_DELAY seconds) so a
    signal sent when a task is reported finished lands while the next one is being computed."""
    rec = TASK_KINDS["linear_response"].run(inputs, options)
    time.sleep(float(os.environ.get("AFM_EHD_TEST_DELAY", "0")))
    return rec


@task_kind("test_threads")
def threads(inputs, options):
    """Thread counts of the BLAS/OpenMP pools where the task runs."""
    info = threadpool_info()
    return {"num_threads": np.array([p["num_threads"] for p in info] or [1]), "pid": os.getpid(),
            "malloc_trim": os.environ.get("MALLOC_TRIM_THRESHOLD_")}


@task_kind("test_fail")
def fail(inputs, options):
    raise ValueError(f"bad curve {inputs['n']}: no contact point")


def slow_tasks(n=6):
    from afm_ehd.batch import Task

    return [Task("test_slow_lr", {"probe": PROBE, "fluid": FLUID, "wall": ae.ElasticHalfSpace(1e6 * (1 + i), 0.45),
                                  "surface_forces": (), "gaps": np.array([20e-9]), "frequencies": np.array([1e3])},
                 {}, f"E{i}") for i in range(n)]


@task_kind("test_cheap")
def cheap(inputs, options):
    """A record of ``size`` numbers fixed by ``i``; what a task does per ``action``: hang (a Python loop that never
    ends), block (one call that does not return for an hour), exit (SystemExit), base (a BaseException that is not an Exception), kill (SIGKILL its own process)."""
    action = inputs.get("action", "")
    if action == "hang":
        while True:
            time.sleep(0.005)
    if action == "block":       # one call that never returns to the interpreter in a worker thread
        time.sleep(3600)
    if action == "exit":
        raise SystemExit(3)
    if action == "base":
        raise Unusual("not an Exception")
    if action == "kill":
        import signal

        os.kill(os.getpid(), signal.SIGKILL)
    rng = np.random.default_rng(inputs["i"])
    return {"a": rng.standard_normal(inputs["size"]), "x": float(inputs["i"])}


class Unusual(BaseException):
    pass


def cheap_tasks(n, size=200, actions=None):
    from afm_ehd.batch import Task

    actions = actions or {}
    return [Task("test_cheap", {"i": i, "size": size, **({"action": actions[i]} if i in actions else {})}, {}, f"c{i}")
            for i in range(n)]
