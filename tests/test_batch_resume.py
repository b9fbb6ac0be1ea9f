"""Opening a batch store re-reads only what a killed writer can have torn: the last record written."""
import io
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
        fh["tasks"]["k2"].attrs["status"] = np.bytes_("ok")   # fixed-length, as another HDF5 tool may write it
    with BatchStore.open(path, "a") as st:
        assert st.torn == ["k1"] and counted == keys and st.status("k2") == "ok"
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


# -- every moment a killed writer can stop at ------------------------------------------------------------------------
class WriteLog(io.BytesIO):
    """A file for h5py that keeps every write and truncation, so the file a killed writer leaves after any number of
    them can be rebuilt (a killed process leaves exactly the writes it issued, in order)."""

    def __init__(self, data):
        super().__init__(data)
        self.log = []

    def write(self, b):
        self.log.append((self.tell(), bytes(b)))
        return super().write(b)

    def truncate(self, size=None):
        self.log.append((self.tell() if size is None else size, None))
        return super().truncate(size)

    def image(self, start: bytes, k: int) -> bytes:
        buf = bytearray(start)
        for off, b in self.log[:k]:
            if b is None:
                del buf[off:]
            else:
                buf.extend(b"\0" * max(0, off - len(buf)))
                buf[off:off + len(b)] = b
        return bytes(buf)


@pytest.mark.parametrize("n_old, n_new, seed", [(10, 4, 0), pytest.param(150, 12, 1, marks=pytest.mark.slow),
                                                pytest.param(250, 10, 2, marks=pytest.mark.slow)])
def test_store_cut_after_any_write_opens_consistently(tmp_path, monkeypatch, n_old, n_new, seed):
    """Rebuild the file after each write HDF5 issued while records were added and replaced, and open it.

    What holds at every cut: the store opens or raises StoreError (HDF5 flushes metadata in address order, so a cut
    inside a flush can leave the tasks group's B-tree pointing at nodes not yet written: measured, about a third of
    the cuts inside a flush); opening agrees with a full verification; every record read back is one that was
    written under its key. At the cuts between flushes everything written is there.
    """
    rng = np.random.default_rng(seed)
    path = tmp_path / "s.h5"
    written = {}                                            # key -> values ever committed under it

    def put_random(st, key, value):
        written.setdefault(key, set()).add(value)
        put(st, key, n=int(rng.integers(10, 800)), value=value)

    with BatchStore.open(path, "a") as st:
        for i in range(n_old):
            put_random(st, f"k{i:03d}", float(i))
    start = path.read_bytes()
    log, ends = WriteLog(start), []
    real = h5py.File
    monkeypatch.setattr(h5py, "File", lambda p, mode: real(log, "r+"))
    with BatchStore.open(path, "a") as st:
        for j in range(n_new):
            key = f"k{int(rng.integers(0, n_old)):03d}" if j % 3 == 1 else f"n{j:03d}"   # a third replace one
            put_random(st, key, 1000.0 + j)
            ends.append((key, 1000.0 + j, len(log.log)))
    monkeypatch.undo()
    outcomes = {"opened": 0, "StoreError": 0}
    for k in range(len(log.log) + 1):
        cut = tmp_path / "cut.h5"
        cut.write_bytes(log.image(start, k))
        try:
            with BatchStore.open(cut) as fast, BatchStore.open(cut, verify=True) as full:
                assert (fast.keys(), fast.torn) == (full.keys(), full.torn), k
                for key in fast.keys():
                    assert fast.record(key).data["x"] in written[key], (k, key)
                if k == 0 or k in [e for _, _, e in ends]:    # between flushes: all there, nothing torn
                    expect = {f"k{i:03d}": float(i) for i in range(n_old)}
                    expect.update({key: value for key, value, e in ends if e <= k})
                    assert not fast.torn and {key: fast.record(key).data["x"] for key in fast.keys()} == expect, k
            outcomes["opened"] += 1
        except StoreError:
            outcomes["StoreError"] += 1
    print(f"{len(log.log)} cuts: {outcomes}")
    assert outcomes["opened"] > len(log.log) // 2
