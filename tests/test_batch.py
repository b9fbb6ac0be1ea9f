"""afm_ehd.batch: keys, sweeps, the store, serial runs, failures, resuming and the discretisation memo."""
import os
import subprocess
import sys
import warnings

import h5py
import numpy as np
import pandas as pd
import pytest

import _batch_kinds  # noqa: F401  (registers the test task kinds)
import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.batch import (BatchStore, StoreError, Task, linear_response_tasks, modulus_tasks, run_batch, scene_grid,
                           simulate_tasks, task_key)
from afm_ehd.batch.runner import DiscretisationMemo, execute
from afm_ehd.solvers import _setup

PROBE, FLUID = ae.Sphere(10e-6), ae.Fluid(0.1)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def base_scene(wall=None, forces=()):
    return ae.Scene(PROBE, FLUID, wall or ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 5e-9, 1e3, 1), forces)


def assert_same_records(a, b):
    """Two records are the same computation: arrays bitwise, everything else equal (timing aside)."""
    assert a.key == b.key and a.kind == b.kind and a.status == b.status
    assert (a.error_type, a.error_message) == (b.error_type, b.error_message)
    assert set(a.data) == set(b.data)
    for name, va in a.data.items():
        vb = b.data[name]
        if isinstance(va, np.ndarray):
            assert va.dtype == vb.dtype and va.shape == vb.shape and va.tobytes() == vb.tobytes(), name
        else:
            assert va == vb or (va != va and vb != vb), name


def same(a: dict, b: dict) -> bool:
    """Equal dicts, NaN equal to NaN."""
    return a.keys() == b.keys() and all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for k in a)


def assert_same_stores(path_a, path_b, skip=()):
    """The same records under the same keys (``skip``: keys left out of the comparison)."""
    with BatchStore.open(path_a) as a, BatchStore.open(path_b) as b:
        assert sorted(set(a.keys()) - set(skip)) == sorted(set(b.keys()) - set(skip))
        for k in a.keys():
            if k not in skip:
                assert_same_records(a.record(k), b.record(k))


# -- keys -----------------------------------------------------------------------------------------------------------
def test_keys_depend_on_inputs_exactly_and_not_on_labels():
    s = base_scene()
    t1, = simulate_tasks([s], preset="fast")
    t2, = simulate_tasks([({"x": 1}, s)], preset="fast", samples=None)  # None is simulate's default
    assert t1.key == t2.key and t1.label != t2.label
    t3, = simulate_tasks([base_scene(ae.ElasticHalfSpace(np.nextafter(1e6, 2e6), 0.45))], preset="fast")
    assert t3.key != t1.key                                            # one ulp apart: another computation
    assert simulate_tasks([s], preset="default")[0].key != t1.key
    a = np.linspace(0, 1, 5)
    b = a.copy()
    b[2] = np.nextafter(b[2], 1)
    assert task_key("k", {"a": a}, {}) == task_key("k", {"a": a.copy()}, {}) != task_key("k", {"a": b}, {})
    assert task_key("k", {"a": 1}, {}, version=1) != task_key("k", {"a": 1}, {}, version=2)


def test_keys_are_stable_across_processes():
    code = ("import numpy as np, afm_ehd as ae; from afm_ehd.batch import simulate_tasks;"
            "s = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticHalfSpace(1e6, 0.45),"
            "ae.Oscillation(20e-9, 5e-9, 1e3, 1), ()); print(simulate_tasks([s], preset='fast')[0].key)")
    env = dict(os.environ, PYTHONHASHSEED="123", PYTHONPATH=ROOT)   # another hash seed: keys may not use hash()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == simulate_tasks([base_scene()], preset="fast")[0].key


def test_bad_tasks_and_options_are_named():
    with pytest.raises(ValueError, match="output"):
        simulate_tasks([base_scene()], output="x.h5")
    with pytest.raises(ValueError, match="unknown option.*'tolerence'"):
        simulate_tasks([base_scene()], tolerence=1e-3)
    with pytest.raises(TypeError, match=r"scenes\[0\]"):
        simulate_tasks(["not a scene"])
    with pytest.raises(ValueError, match="unknown task kind 'nope'"):
        Task("nope", {})
    with pytest.raises(TypeError, match="cannot use a object"):
        Task("simulate", {"scene": object()})


# -- sweeps -----------------------------------------------------------------------------------------------------------
def test_scene_grid_product_zip_and_paths():
    base = base_scene(forces=(ae.VanDerWaals(1e-20),))
    grid = scene_grid(base, {"wall.youngs_modulus": [1e6, 2e6, 4e6], "surface_forces.van_der_waals.hamaker": [1e-20, 3e-20]})
    assert len(grid) == 6
    params, scene = grid[3]
    assert params == {"wall.youngs_modulus": 2e6, "surface_forces.van_der_waals.hamaker": 3e-20}
    assert scene.wall == ae.ElasticHalfSpace(2e6, 0.45) and scene.surface_forces[0].hamaker == 3e-20
    assert scene.motion == base.motion and scene.probe == base.probe
    zipped = scene_grid(base, {"motion.frequency": [10.0, 100.0], "probe.radius": [5e-6, 20e-6]}, mode="zip")
    assert [(s.motion.frequency, s.probe.radius) for _, s in zipped] == [(10.0, 5e-6), (100.0, 20e-6)]
    walls = scene_grid(base, {"wall": [ae.RigidWall(), ae.ElasticLayer(1e6, 0.5, 1e-6)]})
    assert isinstance(walls[1][1].wall, ae.ElasticLayer) and walls[0][0]["wall"] == "RigidWall()"
    with pytest.raises(ValueError, match="has no field 'youngs'"):
        scene_grid(base, {"wall.youngs": [1]})
    with pytest.raises(ValueError, match="no surface force 'double_layer'"):
        scene_grid(base, {"surface_forces.double_layer.potential": [0.1]})
    with pytest.raises(ValueError, match=r"motion.amplitude = 3e-08.*amplitude must be < mean_gap"):
        scene_grid(base, {"motion.amplitude": [3e-8]})
    with pytest.raises(ValueError, match="equal length"):
        scene_grid(base, {"motion.frequency": [1.0], "probe.radius": [1e-6, 2e-6]}, mode="zip")


# -- serial runs, results, resuming ---------------------------------------------------------------------------------
def test_serial_sweep_stores_what_the_direct_call_returns_and_resumes(tmp_path):
    scenes = scene_grid(base_scene(), {"wall.youngs_modulus": [1e6, 3e6]})
    tasks = simulate_tasks(scenes, preset="fast", samples=16)
    path = tmp_path / "sweep.h5"
    summary = run_batch(tasks, path, parallel=False, progress=False)
    assert (summary.ok, summary.failed, summary.skipped, summary.mode) == (2, 0, 0, "serial")
    direct = ae.simulate(scenes[1][1], preset="fast", samples=16)
    with BatchStore.open(path) as st:
        res = st.load(tasks[1].key)
        table = st.table()
    assert isinstance(res, ae.Result)
    for name in ("time", "apex_height", "gap", "deflection", "force"):
        assert getattr(res, name).tobytes() == getattr(direct, name).tobytes()
    assert res.force_components.keys() == direct.force_components.keys()
    assert res.stats.steps == direct.stats.steps and res.scene == direct.scene
    assert list(table["wall.youngs_modulus"]) == [1e6, 3e6] and set(table.status) == {"ok"}
    assert np.all(table.peak_repulsive_force > 0) and np.all(table.peak_rss > 0)
    seen = []
    again = run_batch(tasks + simulate_tasks([base_scene(ae.ElasticHalfSpace(9e6, 0.45))], preset="fast", samples=16),
                      path, parallel=False, progress=False, callback=lambda t, o: seen.append(t.key))
    assert (again.skipped, again.ok, len(seen)) == (2, 1, 1)        # only the new task ran
    with BatchStore.open(path) as st:
        assert len(st) == 3


def test_failures_are_recorded_and_do_not_stop_the_batch(tmp_path, capsys):
    good = base_scene()
    snap_scene = ae.Scene(PROBE, FLUID, ae.ElasticHalfSpace(1e4, 0.45), ae.Oscillation(20e-9, 5e-9, 1e3, 1),
                          (ae.VanDerWaals(1e-19),))
    tasks = (linear_response_tasks([({"case": "snap"}, snap_scene)], [3e-9], [1e3])
             + [Task("test_fail", {"n": 7}, label="curve 7")]
             + linear_response_tasks([({"case": "good"}, good)], [20e-9], [1e3]))
    path = tmp_path / "fail.h5"
    summary = run_batch(tasks, path, parallel=False, progress=False)
    assert (summary.ok, summary.failed) == (1, 2)
    kinds = {f[1]: (f[2], f[3]) for f in summary.failures}
    assert kinds["case=snap"][0] == "SnapInError" and "snap-in" in kinds["case=snap"][1]
    assert kinds["curve 7"] == ("ValueError", "bad curve 7: no contact point")
    text = str(summary)
    assert "failures (2)" in text and "curve 7: ValueError: bad curve 7" in text
    with BatchStore.open(path) as st:
        rec = st.record(tasks[0].key)
        assert rec.data == {"gap": 3e-9} and "SnapInError" in rec.traceback
        with pytest.raises(ValueError, match="failed: SnapInError"):
            st.load(tasks[0].key)
        assert len(st.failures()) == 2
    # failed tasks count as done unless asked to retry; the summary lists earlier runs' failures (read back
    # from the store) like this call's, in the order stored
    again = run_batch(tasks, path, parallel=False, progress=False)
    assert again.skipped == 3 and again.failures == summary.failures
    retried = run_batch(tasks, path, parallel=False, progress=False, retry_failed=True)
    assert (retried.skipped, retried.failed) == (1, 2) and retried.failures == summary.failures
    # half of them earlier, half now: the earlier one comes first
    part = tmp_path / "part.h5"
    run_batch(tasks[1:2], part, parallel=False, progress=False)
    mixed = run_batch(tasks, part, parallel=False, progress=False)
    assert [f[1] for f in mixed.failures] == ["curve 7", "case=snap"]
    assert sorted(mixed.failures) == sorted(summary.failures)


def test_linear_response_and_modulus_tasks_match_direct_calls(tmp_path):
    layer = ae.ElasticHalfSpace(1e6, 0.45)
    gaps, freqs = [15e-9, 30e-9], [1e2, 1e3]
    lr_tasks = linear_response_tasks([base_scene(layer)], gaps, freqs, preset="fast")
    rec_scene = ae.Scene(PROBE, FLUID, layer, ae.Oscillation(20e-9, 1e-9, 1e3, 4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = ae.simulate(rec_scene, preset="fast", samples=32)
    csv = tmp_path / "rec.csv"
    result.to_dataframe()[["time", "apex_height", "force"]].to_csv(csv, index=False)
    mod_tasks = modulus_tasks({"memory": result, "file": csv}, frequency=1e3, discard_transient=True)
    path = tmp_path / "mixed.h5"
    run_batch(lr_tasks + mod_tasks, path, parallel=False, progress=False)
    direct = ae.linear_response(PROBE, FLUID, layer, gaps, freqs, preset="fast")
    fit = complex_modulus(result, frequency=1e3, discard_transient=True).to_dict()
    fit_csv = complex_modulus(pd.read_csv(csv), frequency=1e3, discard_transient=True).to_dict()
    with BatchStore.open(path) as st:
        df = st.load(lr_tasks[0].key)
        pd.testing.assert_frame_equal(df, direct, check_exact=True)
        assert df.attrs["grid_nodes"] == direct.attrs["grid_nodes"]
        assert same(st.load(mod_tasks[0].key), fit)
        assert same(st.load(mod_tasks[1].key), fit_csv)
        assert st.table().set_index("label").loc["memory", "G_loss"] == fit["G_loss"]
    csv.write_text(csv.read_text().replace("e-0", "e-1", 1))
    with pytest.raises(ValueError, match="changed since the batch was set up"):
        _batch_kinds.TASK_KINDS["complex_modulus"].run(mod_tasks[1].inputs, mod_tasks[1].options)


def test_run_batch_rejects_bad_input(tmp_path):
    t, = simulate_tasks([base_scene()], preset="fast")
    with pytest.raises(ValueError, match="same computation"):
        run_batch([t, t], tmp_path / "x.h5", parallel=False)
    with pytest.raises(TypeError, match=r"tasks\[0\] must be a Task"):
        run_batch(["x"], tmp_path / "x.h5", parallel=False)
    with pytest.raises(TypeError, match="retry_failed must be True or False, got 'yes'"):
        run_batch([t], tmp_path / "x.h5", parallel=False, retry_failed="yes")
    with pytest.raises(ValueError, match="client was given with parallel=False"):
        run_batch([t], tmp_path / "x.h5", client=object(), parallel=False)
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match=f"chunk_size must be None or an integer >= 1, got {bad!r}"):
            run_batch([t], tmp_path / "x.h5", parallel=False, chunk_size=bad)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as fh:
        fh["x"] = 1
    with pytest.raises(StoreError, match="not an afm_ehd batch store"):
        run_batch([t], other, parallel=False)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all" * 10)
    with pytest.raises(StoreError, match="junk.h5' is not an afm_ehd batch store .no part of it passes"):
        run_batch([t], junk, parallel=False)
    assert junk.read_bytes() == b"not hdf5 at all" * 10        # refused, untouched
    with pytest.raises(FileNotFoundError):
        BatchStore.open(tmp_path / "missing.h5")
    with pytest.raises(FileNotFoundError, match="the folder .*nowhere' of batch store .* does not exist"):
        run_batch([t], tmp_path / "nowhere" / "x.h5", parallel=False)


# -- integrity --------------------------------------------------------------------------------------------------------
def test_damaged_record_is_detected_and_recomputed(tmp_path):
    tasks = simulate_tasks(scene_grid(base_scene(), {"wall.youngs_modulus": [1e6, 2e6]}), preset="fast", samples=16)
    path, ref = tmp_path / "s.h5", tmp_path / "ref.h5"
    run_batch(tasks, path, parallel=False, progress=False)
    run_batch(tasks, ref, parallel=False, progress=False)
    with BatchStore.open(path) as st:
        offset = st._index[tasks[0].key].start + 64          # a byte of the first record's arrays
    with open(path, "r+b") as fh:       # flip a byte of the stored force
        fh.seek(offset)
        byte = fh.read(1)
        fh.seek(offset)
        fh.write(bytes([byte[0] ^ 0xFF]))
    with BatchStore.open(path) as st:     # not the last record written: not re-read by default, caught on reading
        assert not st.torn and len(st) == 2
        with pytest.raises(StoreError, match=f"record '{tasks[0].key}' .* is damaged .*SHA-256.*verify=True"):
            st.record(tasks[0].key)
    with BatchStore.open(path, verify=True) as st:
        assert st.torn == [tasks[0].key] and st.keys() == [tasks[1].key]
    assert run_batch(tasks, path, parallel=False, progress=False).torn == 0
    summary = run_batch(tasks, path, parallel=False, progress=False, verify=True)
    assert (summary.torn, summary.ok, summary.skipped) == (1, 1, 1)
    assert_same_stores(path, ref)
    with BatchStore.open(path) as st:
        assert not st.torn and len(st) == 2


# -- single-threaded BLAS, discretisation memo, absence of dask ------------------------------------------------------
def test_tasks_run_with_single_threaded_pools():
    out = execute(_batch_kinds.TASK_KINDS["test_threads"].run, {}, {})
    assert out["status"] == "ok" and set(out["record"]["num_threads"]) == {1}


def _blas_threads():
    from threadpoolctl import threadpool_info

    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_batch_and_chunks_limit_threads_once_and_restore(tmp_path):
    # the serial loop and a worker's chunk set the limit once for all their tasks (execute(limit_threads=False))
    from threadpoolctl import threadpool_limits

    from afm_ehd.batch.runner import _execute_chunk_on_worker

    if not _blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    probe = _batch_kinds.TASK_KINDS["test_threads"].run
    with threadpool_limits(limits=2, user_api="blas"):
        run_batch([Task("test_threads", {"i": i}) for i in range(2)], tmp_path / "t.h5", parallel=False,
                  progress=False)
        chunk = _execute_chunk_on_worker([(probe, {}, {}), (probe, {}, {})], False)
        assert set(_blas_threads()) == {2}                                    # restored after the batch / chunk
        bare = execute(probe, {}, {}, limit_threads=False)
    with BatchStore.open(tmp_path / "t.h5") as st:
        for k in st.keys():
            assert set(st.record(k).data["num_threads"]) == {1}
    assert all(set(o["record"]["num_threads"]) == {1} for o in chunk)
    assert 2 in bare["record"]["num_threads"]                                # the caller's setting is left alone


def test_discretisation_memo_is_bitwise_neutral_and_reused(tmp_path):
    # a Hamaker sweep on one wall and motion: every task asks for the same grid and wall operator
    base = base_scene(forces=(ae.VanDerWaals(1e-20),))
    tasks = simulate_tasks(scene_grid(base, {"surface_forces.van_der_waals.hamaker": [1e-21, 1e-20]}),
                           preset="fast", samples=16)
    memo = DiscretisationMemo()
    with_memo = [execute(t.spec.run, t.inputs, t.options, memo) for t in tasks]
    assert (memo.misses, memo.hits, len(memo)) == (1, 1, 1)
    without = [execute(t.spec.run, t.inputs, t.options, None) for t in tasks]
    for a, b in zip(with_memo, without):
        for name, va in a["record"].items():
            if isinstance(va, np.ndarray):
                assert va.tobytes() == b["record"][name].tobytes(), name
    lr = linear_response_tasks(scene_grid(base, {"surface_forces.van_der_waals.hamaker": [1e-21, 1e-20]}),
                               [10e-9, 20e-9, 80e-9], [1e2, 1e3])
    memo = DiscretisationMemo()
    with_memo = [execute(t.spec.run, t.inputs, t.options, memo)["record"] for t in lr]
    assert memo.hits >= 1 and memo.hits + memo.misses == 2 * len(memo)     # each grid built once, used twice
    for a, t in zip(with_memo, lr):
        b = execute(t.spec.run, t.inputs, t.options, None)["record"]
        assert all(a[c].tobytes() == b[c].tobytes() for c in a["columns"])
    run_batch(tasks, tmp_path / "a.h5", parallel=False, progress=False, cache=True)
    run_batch(tasks, tmp_path / "b.h5", parallel=False, progress=False, cache=False)
    assert_same_stores(tmp_path / "a.h5", tmp_path / "b.h5")
    assert _setup._MEMO.get() is None                       # off again outside the batch
    small = DiscretisationMemo(maxsize=2)
    for i in range(5):
        small[i] = i
    assert list(small) == [3, 4]


def test_without_distributed_the_same_call_runs_serially(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)      # import distributed -> ImportError
    tasks = simulate_tasks([base_scene()], preset="fast", samples=16)
    summary = run_batch(tasks, tmp_path / "a.h5", progress=False)
    assert summary.mode == "serial" and summary.ok == 1
    summary = run_batch(simulate_tasks([base_scene(ae.RigidWall())], preset="fast", samples=16), tmp_path / "a.h5",
                        parallel=True, progress=False)
    assert summary.mode == "serial" and summary.ok == 1
    assert "dask.distributed is not installed" in capsys.readouterr().out


def test_chunk_sizer_groups_short_tasks_and_keeps_workers_busy():
    from afm_ehd.batch.runner import _ChunkSizer

    sizer = _ChunkSizer(nthreads=2, target=0.5)
    assert sizer.size(1000) == 1                       # nothing measured yet: one task per chunk
    for _ in range(4):
        sizer.observe({"elapsed": 0.04})
    assert sizer.size(1000) == 12                      # 0.5 s of 40 ms tasks
    assert sizer.size(40) == 5                         # but every worker gets several of the last chunks
    assert sizer.size(3) == 1
    sizer.observe({"elapsed": float("nan")})           # a worker lost mid-chunk reports no time: ignored
    assert sizer.size(1000) == 12
    slow = _ChunkSizer(nthreads=2, target=0.5)
    slow.observe({"elapsed": 2.0})
    assert slow.size(1000) == 1                        # long tasks are never grouped
    assert _ChunkSizer(nthreads=2, fixed=7).size(3) == 7


def test_chunk_sizer_counts_the_tasks_cpu_time_not_their_wall_time_on_a_loaded_machine():
    from afm_ehd.batch.runner import _ChunkSizer

    sizer = _ChunkSizer(nthreads=2, target=0.5)
    for _ in range(4):
        sizer.observe({"wall_time": 0.16, "cpu_time": 0.04})   # 40 ms of work, a quarter of a core
    assert sizer.size(1000) == 12                              # as for 40 ms tasks on an idle machine
    lost = _ChunkSizer(nthreads=2, target=0.5)
    lost.observe({"wall_time": 0.1, "cpu_time": float("nan")})  # no CPU time (a lost task): its wall time
    assert lost.size(1000) == 5


def test_chunk_sizer_keeps_chunks_long_enough_for_one_client_to_serve_many_workers():
    from afm_ehd.batch.runner import CHUNK_FLOOR, _ChunkSizer

    many = _ChunkSizer(nthreads=32, target=2.0)
    many.observe({"cpu_time": 0.01})
    assert many.size(1000) == round(32 * CHUNK_FLOOR / 0.01)     # not 1000 // 128 = 7: 20 ms of work per worker
    assert many.size(10) == round(32 * CHUNK_FLOOR / 0.01)       # the last ones too (the pending ones take fewer)
    capped = _ChunkSizer(nthreads=32, target=0.5)
    capped.observe({"cpu_time": 0.04})
    assert capped.size(1000) == 12                               # never past the target's 0.5 s of work
