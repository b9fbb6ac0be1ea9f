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
