"""afm_ehd.batch on dask.distributed: LocalCluster of 2 single-threaded worker processes, bitwise like serial."""
import pytest

distributed = pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

import _batch_kinds  # noqa: E402,F401  (registers the test task kinds on this side)
import afm_ehd as ae  # noqa: E402
from afm_ehd.batch import BatchStore, Task, linear_response_tasks, run_batch, scene_grid, simulate_tasks  # noqa: E402
from test_batch import PROBE, FLUID, assert_same_stores, base_scene  # noqa: E402


def _tasks():
    base = base_scene(forces=(ae.VanDerWaals(1e-20),))
    sweep = scene_grid(base, {"surface_forces.van_der_waals.hamaker": [1e-21, 1e-20], "motion.frequency": [1e2, 1e3]})
    snap = ae.Scene(PROBE, FLUID, ae.ElasticHalfSpace(1e4, 0.45), base.motion, (ae.VanDerWaals(1e-19),))
    return (simulate_tasks(sweep, preset="fast", samples=16)
            + linear_response_tasks([({"case": "snap"}, snap)], [3e-9], [1e3])
            + [Task("test_fail", {"n": 3}, label="curve 3"), Task("test_threads", {}, label="threads")])


def _children():
    """Child processes, without multiprocessing's resource tracker (one per interpreter, started on first use)."""
    return {(p.pid, " ".join(p.cmdline())) for p in psutil.Process().children(recursive=True)
            if "resource_tracker" not in " ".join(p.cmdline())}


@pytest.mark.slow  # cluster start-up dominates: .ci/run runs it in its own step
def test_local_cluster_batch_is_bitwise_serial_and_leaves_no_process(tmp_path, capsys):
    tasks = _tasks()
    run_batch(tasks[:1], tmp_path / "par.h5", parallel=False, progress=False)   # resumed on the cluster
    before = _children()
    par = run_batch(tasks, tmp_path / "par.h5", n_workers=2, progress=False)
    assert "dask LocalCluster with 2 workers" in capsys.readouterr().out     # with its dashboard link or why not
    assert (par.mode, par.workers, par.skipped, par.ok, par.failed) == ("dask", 2, 1, 4, 2)
    assert sorted(f[2] for f in par.failures) == ["SnapInError", "ValueError"]
    ser = run_batch(tasks, tmp_path / "ser.h5", parallel=False, progress=False)
    assert ser.mode == "serial"
    with BatchStore.open(tmp_path / "par.h5") as st:
        workers = {st.record(t.key).worker for t in tasks[1:]}
        threads = st.record(tasks[-1].key).data
    assert len(workers) == 2                                                  # both workers took tasks
    assert set(threads["num_threads"]) == {1}                                 # BLAS/OpenMP single-threaded there
    assert threads["malloc_trim"] is None                                     # without dask's costly malloc setting
    # everything except the thread probe (its record holds the worker's pid) is bitwise the serial result
    assert_same_stores(tmp_path / "par.h5", tmp_path / "ser.h5", skip=[tasks[-1].key])
    assert not (_children() - before)


@pytest.mark.slow
def test_given_client_resumes_a_store(tmp_path):
    tasks = _tasks()[:4]
    run_batch(tasks[:2], tmp_path / "s.h5", parallel=False, progress=False)
    before = _children()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        summary = run_batch(tasks, tmp_path / "s.h5", client=client, progress=False)
        assert (summary.skipped, summary.ok, summary.mode) == (2, 2, "dask")
        assert len(client.run(lambda: 1)) == 2                                # the client's cluster is left running
    assert not (_children() - before)
    run_batch(tasks, tmp_path / "ref.h5", parallel=False, progress=False)
    assert_same_stores(tmp_path / "s.h5", tmp_path / "ref.h5")


@pytest.mark.slow
def test_short_tasks_are_chunked_and_stored_one_by_one_bitwise_serial(tmp_path):
    tasks = _tasks()[:4] + [Task("test_fail", {"n": i}, label=f"curve {i}") for i in range(8)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        calls, submit = [], client.submit

        def counting_submit(*args, **kwargs):
            calls.append(len(args[1]))                                         # tasks in this chunk
            return submit(*args, **kwargs)

        client.submit = counting_submit
        fixed = run_batch(tasks, tmp_path / "fixed.h5", client=client, progress=False, chunk_size=5)
        assert calls == [5, 5, 2]
        calls.clear()
        auto = run_batch(tasks, tmp_path / "auto.h5", client=client, progress=False)
        assert sum(calls) == len(tasks) and calls[:6] == [1] * 6                # the first window: one each
    run_batch(tasks, tmp_path / "ser.h5", parallel=False, progress=False)
    for summary in (fixed, auto):
        assert (summary.ok, summary.failed) == (4, 8)
    for path in ("fixed.h5", "auto.h5"):
        assert_same_stores(tmp_path / path, tmp_path / "ser.h5")


@pytest.mark.slow
def test_local_cluster_quiets_dask_monitoring_on_its_workers_only():
    import dask

    from afm_ehd.batch import local_cluster
    from afm_ehd.batch.runner import QUIET_DASK

    before = {k: dask.config.get(k) for k in QUIET_DASK}
    with local_cluster(1, dashboard=False) as cluster, distributed.Client(cluster) as client:
        got = client.run(lambda: {k: dask.config.get(k) for k in QUIET_DASK})
    assert list(got.values()) == [QUIET_DASK]                                 # the worker process runs with them
    assert {k: dask.config.get(k) for k in QUIET_DASK} == before              # this process's settings are left alone


@pytest.mark.slow  # a LocalCluster start (10-20 s)
def test_a_cluster_that_loses_every_worker_raises_cluster_lost_and_the_store_resumes(tmp_path, monkeypatch):
    import time

    from _batch_kinds import slow_tasks

    from afm_ehd.batch import ClusterLostError

    tasks = slow_tasks(6)
    monkeypatch.setenv("AFM_EHD_TEST_DELAY", "2")      # the workers' tasks run 2 s: scaled away while they run
    store = tmp_path / "s.store"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.wait_for_workers(2)
        monkeypatch.delenv("AFM_EHD_TEST_DELAY")

        def lose_every_worker(task, outcome):
            cluster.scale(0)

        t0 = time.monotonic()
        with pytest.raises(ClusterLostError, match=r"no worker for \d+ s \(no_worker_timeout = 2 s\)"):
            run_batch(tasks, store, client=client, progress=False, chunk_size=1, callback=lose_every_worker,
                      no_worker_timeout=2)
        assert time.monotonic() - t0 < 60                                   # without the guard: never
    with BatchStore.open(store) as st:
        done = st.keys()
        assert 1 <= len(done) < 6 and all(st.status(k) == "ok" for k in done)   # intact, what finished
    resumed = run_batch(tasks, store, parallel=False, progress=False)
    assert (resumed.skipped, resumed.ok, resumed.failed) == (len(done), 6 - len(done), 0)
    run_batch(tasks, tmp_path / "ref.store", parallel=False, progress=False)
    assert_same_stores(store, tmp_path / "ref.store")


class _NoWait:
    """as_completed's condition, without the 0.1 s wait (the fake clock below counts the time)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def wait(self, timeout=None):
        return False


class _FakeCompleted:
    """An as_completed that never has a finished future (every chunk waits for a worker)."""

    thread_condition = _NoWait()

    def has_ready(self):
        return False

    def is_empty(self):
        return False


class _FakeClient:
    def __init__(self, counts):
        self.counts = list(counts)

    def nthreads(self):
        n = self.counts.pop(0) if len(self.counts) > 1 else self.counts[0]
        return {f"w{i}": 1 for i in range(n)}


class _Enough(Exception):
    pass


def test_the_no_worker_guard_counts_from_the_last_worker_lost_and_waits_for_a_first_one():
    from afm_ehd.batch.runner import _WORKER_CHECK, ClusterLostError, _completed, _NoWorkerGuard

    def run(counts, timeout, seconds):
        """When (fake seconds) the guard raised, and its message; None if it had not within ``seconds``."""
        now = [0.0]

        def clock():
            now[0] += _WORKER_CHECK / 4      # each wait of the guard: a quarter of a check interval
            if now[0] > seconds:
                raise _Enough
            return now[0]

        try:
            next(_completed(_FakeCompleted(), _NoWorkerGuard(_FakeClient(counts), timeout, clock=clock)))
        except ClusterLostError as exc:
            return now[0], str(exc)
        except _Enough:
            return None
        raise AssertionError("a future came out of an as_completed that had none ready")

    # two workers at the start and at the first check, then none for good: raised once the cluster has had none for
    # the timeout (seen at the checks, every _WORKER_CHECK s), not before
    t, msg = run([2, 2, 0], 10.0, 1000)
    lost = 2 * _WORKER_CHECK    # the first check that saw none
    assert lost + 10.0 <= t < lost + 10.0 + _WORKER_CHECK + 1e-9 and "no_worker_timeout = 10 s" in msg
    # workers coming back restart the clock; a cluster that never had a worker (a job queue starting) is waited for
    assert run([2, 0, 0, 0, 1, 0, 0, 0, 3], 4 * _WORKER_CHECK, 1000) is None
    assert run([0], 1.0, 1000) is None


class _LostResult:
    """A finished chunk whose worker went before its result was fetched: back to waiting for a worker."""

    status = "pending"

    def result(self, timeout=None):
        raise TimeoutError


def test_fetching_a_result_whose_worker_went_gives_up_with_the_cluster_not_for_ever():
    from afm_ehd.batch.runner import _WORKER_CHECK, ClusterLostError, _NoWorkerGuard, _result

    now = [0.0]

    def clock():
        now[0] += _WORKER_CHECK
        return now[0]

    with pytest.raises(ClusterLostError, match="no_worker_timeout = 10 s"):
        _result(_LostResult(), _NoWorkerGuard(_FakeClient([2, 0]), 10.0, clock=clock))
    assert 10.0 <= now[0] <= 10.0 + 3 * _WORKER_CHECK
    failed = _LostResult()
    failed.status = "error"                       # the chunk's own TimeoutError is the chunk's: raised, not waited on
    with pytest.raises(TimeoutError):
        _result(failed, _NoWorkerGuard(_FakeClient([2]), 10.0, clock=clock))
