"""Tasks that hang, exit, raise what is not an Exception or kill their worker: each costs only itself."""
import math
import time

import pytest

import _batch_kinds
from afm_ehd.batch import BatchStore, TaskTimeoutError, execute, run_batch
from afm_ehd.batch._deadline import deadline


def by_label(store):
    with BatchStore.open(store) as st:
        return {st.record(k).label: (st.status(k), st.record(k).error_type) for k in st.keys()}


def test_serial_batch_records_hangs_exits_and_base_exceptions_and_goes_on(tmp_path):
    # the issue: serially a SystemExit or BaseException from a task ended the batch, a hanging task blocked it forever
    tasks = _batch_kinds.cheap_tasks(5, actions={1: "hang", 2: "exit", 3: "base"})
    t0 = time.perf_counter()
    summary = run_batch(tasks, tmp_path / "s.h5", parallel=False, progress=False, timeout=0.3)
    assert time.perf_counter() - t0 < 5
    assert (summary.ok, summary.failed) == (2, 3)
    assert by_label(tmp_path / "s.h5") == {"c0": ("ok", ""), "c1": ("failed", "TaskTimeoutError"),
                                           "c2": ("failed", "SystemExit"), "c3": ("failed", "Unusual"),
                                           "c4": ("ok", "")}
    msgs = {f[1]: f[3] for f in summary.failures}
    assert msgs["c1"] == "the task ran longer than its timeout of 0.3 s and was stopped"
    assert msgs["c2"] == "the task called sys.exit(3)" and msgs["c3"] == "not an Exception"
    again = run_batch(tasks, tmp_path / "s.h5", parallel=False, progress=False, timeout=0.3)
    assert (again.skipped, again.ok, again.failed) == (5, 0, 0)     # a task's own failure counts as done
    assert issubclass(TaskTimeoutError, TimeoutError)


def test_timeout_is_checked():
    for bad in (0, -1.0, math.nan, math.inf, True, "1"):
        with pytest.raises(ValueError, match="timeout must be None or a number of seconds > 0"):
            run_batch([], "unused.h5", parallel=False, timeout=bad)


def test_ctrl_c_in_a_task_still_stops_the_batch():
    def interrupted(inputs, options):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        execute(interrupted, {}, {})


def test_deadline_leaves_no_exception_behind_and_finished_work_alone():
    for _ in range(50):                     # a limit that just misses: nothing fires later
        with deadline(0.001):
            sum(range(1000))
    time.sleep(0.01)
    with deadline(None):
        pass
    out = execute(lambda i, o: {"x": 1.0}, {}, {}, timeout=10.0)
    assert out["status"] == "ok"


@pytest.mark.slow
def test_a_task_that_catches_everything_is_stopped_all_the_same():
    def stubborn(inputs, options):
        caught = 0
        while True:
            try:
                while True:
                    time.sleep(0.001)
            except BaseException:
                caught += 1
                if caught == 3:
                    raise

    t0 = time.perf_counter()
    out = execute(stubborn, {}, {}, timeout=0.2)
    assert out["error_type"] == "TaskTimeoutError" and 2.0 < time.perf_counter() - t0 < 4.0


def test_failures_from_outside_a_task_are_run_again(tmp_path):
    tasks = _batch_kinds.cheap_tasks(3)
    path = tmp_path / "s.h5"
    with BatchStore.open(path, "a") as st:                       # a task the cluster lost, one that failed itself
        for t, rerun in ((tasks[0], True), (tasks[1], False)):
            st.write(t.key, kind=t.kind, label=t.label, params={}, options={}, status="failed", record={},
                     error_type="LostTask", error_message="lost", rerun=rerun)
    ran = []
    summary = run_batch(tasks, path, parallel=False, progress=False, callback=lambda t, o: ran.append(t.label))
    assert sorted(ran) == ["c0", "c2"] and summary.skipped == 1
    with BatchStore.open(path) as st:
        assert not st.rerun(tasks[0].key) and st.status(tasks[0].key) == "ok"


@pytest.mark.slow
def test_on_dask_a_worker_killing_task_costs_only_itself(tmp_path):
    pytest.importorskip("distributed")
    # chunks of 4: c4 kills its worker (the issue: its chunk's innocent tasks were stored as KilledWorker failures),
    # c7 hangs, c9 calls sys.exit, c10 raises a BaseException
    tasks = _batch_kinds.cheap_tasks(12, actions={4: "kill", 7: "hang", 9: "exit", 10: "base"})
    summary = run_batch(tasks, tmp_path / "d.h5", n_workers=2, progress=False, timeout=1.0, chunk_size=4)
    assert summary.mode == "dask" and (summary.ok, summary.failed) == (8, 4)
    got = by_label(tmp_path / "d.h5")
    assert {k: v for k, v in got.items() if v[0] == "failed"} == {
        "c4": ("failed", "KilledWorker"), "c7": ("failed", "TaskTimeoutError"), "c9": ("failed", "SystemExit"),
        "c10": ("failed", "Unusual")}
    serial = run_batch(_batch_kinds.cheap_tasks(12), tmp_path / "s.h5", parallel=False, progress=False)
    assert serial.ok == 12
    with BatchStore.open(tmp_path / "d.h5") as d, BatchStore.open(tmp_path / "s.h5") as s:
        for t in tasks:
            if t.label not in ("c4", "c7", "c9", "c10"):
                assert (d.record(t.key).data["a"] == s.record(_batch_kinds.cheap_tasks(12)[int(t.label[1:])].key)
                        .data["a"]).all()
    again = run_batch(tasks, tmp_path / "d.h5", parallel=False, progress=False, timeout=1.0)
    assert again.skipped == 12                                  # stored failures are the tasks' own: done


@pytest.mark.slow
def test_a_worker_killing_task_costs_only_itself_where_dask_queues_several_tasks_per_worker(tmp_path):
    # dask sends a worker more tasks than it has threads (tasks it does not count as root-ish, a cluster with
    # worker-saturation > 1, the default 1.1 included): the worker's death failed every one of them with KilledWorker,
    # and an innocent task retried "alone" next to the one that kills was stored as failed (one CI run in four: 7 ok /
    # 5 failed). Forced here: one worker that is sent every task at once; c0 kills it. On main: 0-2 of 3 ok.
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.scheduler.worker-saturation": "inf",
                          "distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cl, \
            distributed.Client(cl) as client:
        tasks = _batch_kinds.cheap_tasks(3, actions={0: "kill"})
        summary = run_batch(tasks, tmp_path / "d.h5", client=client, progress=False, chunk_size=1)
    assert (summary.ok, summary.failed) == (2, 1)
    assert by_label(tmp_path / "d.h5") == {"c0": ("failed", "KilledWorker"), "c1": ("ok", ""), "c2": ("ok", "")}
    with BatchStore.open(tmp_path / "d.h5") as st:
        assert "(signal SIGKILL)" in st.record(tasks[0].key).error_message


@pytest.mark.slow
def test_on_dask_a_task_deaf_to_its_timeout_is_stopped_by_ending_its_worker(tmp_path):
    pytest.importorskip("distributed")
    tasks = _batch_kinds.cheap_tasks(4, actions={1: "block"})
    t0 = time.perf_counter()
    summary = run_batch(tasks, tmp_path / "d.h5", n_workers=2, progress=False, timeout=1.0, chunk_size=2)
    assert (summary.ok, summary.failed) == (3, 1) and time.perf_counter() - t0 < 120
    assert by_label(tmp_path / "d.h5")["c1"] == ("failed", "KilledWorker")
    with BatchStore.open(tmp_path / "d.h5") as st:
        assert "(the watchdog ended it: it ignored its timeout)" in st.record(tasks[1].key).error_message


@pytest.mark.slow
def test_a_task_run_in_a_process_of_its_own_gives_its_record_or_its_own_death_as_verdict():
    from afm_ehd.batch._isolate import execute_isolated

    ok, killer = _batch_kinds.cheap_tasks(2, actions={1: "kill"})
    out = execute_isolated(ok.spec.run, ok.inputs, ok.options, timeout=5.0)
    assert out["status"] == "ok" and (out["record"]["a"] == execute(ok.spec.run, ok.inputs, {})["record"]["a"]).all()
    dead = execute_isolated(killer.spec.run, killer.inputs, killer.options)
    assert (dead["status"], dead["error_type"], dead["rerun"]) == ("failed", "KilledWorker", False)
    assert "(signal SIGKILL)" in dead["error_message"]
