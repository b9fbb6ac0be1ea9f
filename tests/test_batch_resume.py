"""Opening a batch store re-reads only what a killed writer can have torn: the last record written."""
import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import _batch_kinds
from afm_ehd.batch import BatchStore, StoreError, run_batch
from afm_ehd.batch import store as store_mod
from test_batch import assert_same_stores

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def put(st, key, n=50, status="ok", value=0.0):
    st.write(key, kind="test_fail", label=key, params={"n": n}, options={}, status=status,
             record={"a": np.full(n, value), "b": np.arange(3 * n, dtype=float).reshape(n, 3), "x": value})


@pytest.fixture
def counted(monkeypatch):
    """Keys of the records fully re-read (arrays and SHA-256), in order."""
    calls = []
    inner = BatchStore._committed

    def committed(group):
        calls.append(group.name.rsplit("/", 1)[1])
        return inner(group)

    monkeypatch.setattr(BatchStore, "_committed", staticmethod(committed))
    return calls


def test_opening_rereads_only_the_last_record(tmp_path, counted):
    path = tmp_path / "s.h5"
    keys = [f"k{i}" for i in range(6)]
    with BatchStore.open(path, "a") as st:
        for i, k in enumerate(keys):
            put(st, k, status="failed" if i == 2 else "ok", value=i)
    assert counted == []                                    # writing checks nothing
    reads = []
    inner = BatchStore._read_array
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(BatchStore, "_read_array", staticmethod(lambda g, name: reads.append(g.name) or inner(g, name)))
        for mode in ("r", "a"):
            with BatchStore.open(path, mode) as st:
                assert st.keys() == keys and not st.torn and len(st) == 6
                assert [st.status(k) for k in keys] == ["ok", "ok", "failed", "ok", "ok", "ok"]
    assert counted == ["k5", "k5"] and set(reads) == {"/tasks/k5"}
    with BatchStore.open(path, verify=True) as st:
        assert not st.torn
    assert counted[2:] == keys
    with pytest.raises(KeyError, match="no finished task 'nope'"):
        BatchStore.open(path).status("nope")
    with pytest.raises(TypeError, match="verify must be True or False, got 'yes'"):
        BatchStore.open(path, verify="yes")
    with pytest.raises(TypeError, match="verify must be True or False, got 1"):
        run_batch([], path, parallel=False, verify=1)


def test_last_record_with_wrong_content_or_any_without_sha256_is_torn_and_redone(tmp_path):
    tasks = _batch_kinds.slow_tasks(4)
    ref, path = tmp_path / "ref.h5", tmp_path / "s.h5"
    run_batch(tasks, ref, parallel=False, progress=False)
    run_batch(tasks, path, parallel=False, progress=False)
    with BatchStore.open(path) as st:
        order = st.keys()
    with h5py.File(path, "a") as fh:
        g = fh["tasks"][order[-1]]
        name = next(n for n in g if g[n].dtype.kind == "f")
        g[name][0] = g[name][0] + 1          # rewritten with a valid fletcher32: only the SHA-256 sees it
        del fh["tasks"][order[1]].attrs["sha256"]
    with BatchStore.open(path) as st:
        assert st.torn == sorted([order[1], order[-1]]) and st.keys() == [order[0], order[2]]
    summary = run_batch(tasks, path, parallel=False, progress=False)
    assert (summary.torn, summary.ok, summary.skipped) == (2, 2, 2)
    assert_same_stores(path, ref)
    with BatchStore.open(path) as st:
        assert not st.torn and st.keys()[2:] == [order[1], order[-1]]   # numbered after the others


def test_stores_without_record_numbers_are_checked_in_full(tmp_path, counted):
    # what the first release wrote (no "seq"): every record is re-read, as it then did
    path = tmp_path / "old.h5"
    keys = [f"k{i}" for i in range(5)]
    with BatchStore.open(path, "a") as st:
        for i, k in enumerate(keys):
            put(st, k, value=i)
    with h5py.File(path, "a") as fh:
        for k in keys:
            del fh["tasks"][k].attrs["seq"]
        fh["tasks"]["k1"]["a"][3] = 7.0
    with BatchStore.open(path, "a") as st:
        assert st.torn == ["k1"] and counted == keys
        put(st, "k1", value=1)                              # numbered from 0: checked as the last record
    counted.clear()
    with BatchStore.open(path) as st:
        assert not st.torn and sorted(st.keys()) == keys and st.record("k1").data["x"] == 1
    assert counted == keys


def test_replacing_flushes_the_deletion_first_and_numbers_the_record_last(tmp_path, counted, monkeypatch):
    path = tmp_path / "s.h5"
    flushes = []
    inner = h5py.File.flush
    monkeypatch.setattr(h5py.File, "flush", lambda self: flushes.append(1) or inner(self))
    with BatchStore.open(path, "a") as st:
        for k in ("a", "b", "c"):
            put(st, k)
        n = len(flushes)
        put(st, "a", value=5.0)
        assert len(flushes) == n + 2                        # the deletion, then the record
    with BatchStore.open(path) as st:
        assert st.keys() == ["b", "c", "a"] and st.record("a").data["x"] == 5.0
    assert counted == ["a"]


def test_records_after_a_write_that_failed_half_way_are_always_checked(tmp_path, counted, monkeypatch):
    path = tmp_path / "s.h5"
    commit = BatchStore._commit

    def failing(self, group, digest):
        if group.name.endswith("/k1"):
            raise OSError("disk full")
        commit(self, group, digest)

    with BatchStore.open(path, "a") as st:
        put(st, "k0")
        with monkeypatch.context() as mp:
            mp.setattr(BatchStore, "_commit", failing)
            with pytest.raises(OSError, match="disk full"):
                put(st, "k1")
        assert "k1" not in st
        put(st, "k2")
        put(st, "k3")
    with BatchStore.open(path, "a") as st:
        assert st.torn == ["k1"] and st.keys() == ["k0", "k2", "k3"]
    assert counted == ["k0", "k2", "k3"]


def test_every_damaged_hdf5_structure_gives_a_usable_store_or_a_store_error(tmp_path):
    src = tmp_path / "src.h5"
    with BatchStore.open(src, "a") as st:
        for i in range(5):
            put(st, f"k{i}", n=20, value=i)
    data = src.read_bytes()
    offsets = [i for sig in (b"TREE", b"SNOD", b"HEAP") for i in range(len(data)) if data.startswith(sig, i)]
    assert len(offsets) > 20
    outcomes = set()
    for off in offsets:
        path = tmp_path / "d.h5"
        path.write_bytes(data[:off] + b"\0\0\0\0" + data[off + 4:])
        for mode in ("r", "a"):
            try:
                with BatchStore.open(path, mode) as st:
                    for k in st.keys():
                        st.record(k)
                outcomes.add("ok")
            except StoreError:
                outcomes.add("StoreError")
    assert outcomes == {"ok", "StoreError"}               # nothing else escapes (h5py raised KeyError, RuntimeError)


WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from afm_ehd.batch.store import BatchStore

    rng = np.random.default_rng(int(sys.argv[2]))
    with BatchStore.open(sys.argv[1], "a") as st:
        for i in range(100000):
            key = f"k{rng.integers(0, 60)}"     # a third are replacements once the store fills
            n = int(rng.integers(1, 3000))
            st.write(key, kind="test_fail", label=key, params={"i": i}, options={}, status="ok",
                     record={"a": rng.standard_normal(n), "b": rng.standard_normal((n, 2)), "i": i})
            print(i, flush=True)
""")


def kill_writer_at_random(tmp_path, store, seed):
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    proc = subprocess.Popen([sys.executable, str(script), str(store), str(seed)], stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=ROOT))
    try:
        proc.stdout.readline()                              # writing has begun
        time.sleep(random.Random(seed).uniform(0.05, 0.6))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        proc.kill()
    return proc.returncode


def check_against_full_verification(store):
    with BatchStore.open(store) as fast, BatchStore.open(store, verify=True) as full:
        assert (fast.keys(), fast.torn) == (full.keys(), full.torn)
        torn = list(fast.torn)
        for k in fast.keys():
            fast.record(k)
    with BatchStore.open(store, "a") as st:
        assert st.torn == torn
    with BatchStore.open(store) as st:
        assert not st.torn
    return torn


@pytest.mark.parametrize("trials", [3, pytest.param(40, marks=pytest.mark.slow)])
def test_writer_killed_at_random_moments_leaves_what_a_full_check_finds(tmp_path, trials):
    store = tmp_path / "s.h5"
    torn = 0
    for seed in range(trials):                              # each trial resumes the store the last one left
        assert kill_writer_at_random(tmp_path, store, seed) == -signal.SIGKILL
        torn += len(check_against_full_verification(store))
    print(f"{trials} kills, {torn} torn records")
