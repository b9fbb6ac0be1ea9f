"""The batch store survives what an HDF5 file could not: a writer killed at any instant, damaged bytes, a full disk."""
import errno
import os
import signal
import subprocess
import sys
import textwrap
import warnings

import h5py
import numpy as np
import pytest

import _batch_kinds
from afm_ehd.batch import BatchStore, StoreError, run_batch
from afm_ehd.batch import _frames
from afm_ehd.batch import store as store_mod
from afm_ehd.io import _files
from afm_ehd.io.errors import OutOfSpaceError
from test_batch import assert_same_stores

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def put(st, key, n=50, status="ok", value=0.0):
    st.write(key, kind="test_fail", label=key, params={"n": n}, options={}, status=status,
             record={"a": np.full(n, value), "b": np.arange(3 * n, dtype=float).reshape(n, 3), "x": value})


def values(path, verify=True):
    with BatchStore.open(path, verify=verify) as st:
        return {k: st.record(k).data["x"] for k in st.keys()}


@pytest.fixture
def checked(monkeypatch):
    """Offsets of the frames whose payload was checked on opening."""
    calls = []
    inner = _frames.payload_ok

    def payload_ok(fd, frame):
        calls.append(frame.header.get("key"))
        return inner(fd, frame)

    monkeypatch.setattr(_frames, "payload_ok", payload_ok)
    return calls


def test_records_round_trip_exactly(tmp_path):
    arrays = {"f": np.array([0.1, np.nan, -np.inf, 5e-324]), "c": np.array([1 + 2j, np.nan * 1j]),
              "i": np.arange(-3, 3, dtype=np.int16).reshape(2, 3), "u": np.array([2 ** 64 - 1], dtype=np.uint64),
              "b": np.array([True, False]), "s": np.array(["", "µm ü", "x" * 40]),
              "big": np.arange(4, dtype=">f8"), "empty": np.zeros((0, 3))}
    meta = {"x": 1.5, "n": None, "v": {"a": [1, 2.5, "z"]}, "nan": float("nan"), "np": np.float32(0.5)}
    with BatchStore.open(tmp_path / "s.h5", "a") as st:
        st.write("k", kind="test_fail", label="lbl", params={"p": 1}, options={"o": [1]}, status="failed",
                 record={**arrays, **meta, "timing": {"t": 0.1}}, error_type="E", error_message="m ü",
                 traceback="tb", wall_time=0.5, cpu_time=0.25, worker="h:1", peak_rss=3e8, warnings=["W: w"])
    with BatchStore.open(tmp_path / "s.h5") as st:
        rec = st.record("k")
    for k, a in arrays.items():
        assert rec.data[k].dtype == (a.dtype.newbyteorder("=") if k == "big" else a.dtype) and rec.data[k].shape == a.shape
        np.testing.assert_array_equal(rec.data[k], a)
    assert rec.data["v"] == {"a": [1, 2.5, "z"]} and rec.data["n"] is None and np.isnan(rec.data["nan"])
    assert rec.data["np"] == 0.5 and rec.timing == {"t": 0.1} and rec.warnings == ["W: w"]
    assert (rec.status, rec.error_type, rec.error_message, rec.wall_time, rec.peak_rss) == ("failed", "E", "m ü", 0.5, 3e8)
    rec.data["f"][0] = 2.0                                         # writable copies


def test_opening_checks_headers_and_only_the_last_payload(tmp_path, checked):
    path = tmp_path / "s.h5"
    keys = [f"k{i}" for i in range(6)]
    with BatchStore.open(path, "a") as st:
        for i, k in enumerate(keys):
            put(st, k, status="failed" if i == 2 else "ok", value=i)
        put(st, "k1", value=10.0)                                  # replaced: the later frame is the record
    assert checked == []
    for mode in ("r", "a"):
        with BatchStore.open(path, mode) as st:
            assert st.keys() == ["k0", "k2", "k3", "k4", "k5", "k1"] and not st.torn and not st.damage
            assert [st.status(k) for k in keys] == ["ok", "ok", "failed", "ok", "ok", "ok"]
    assert checked == ["k1", "k1"]
    assert values(path) == {"k0": 0, "k1": 10, "k2": 2, "k3": 3, "k4": 4, "k5": 5} and checked[2:] == keys + ["k1"]
    with pytest.raises(KeyError, match="no finished task 'nope'"):
        BatchStore.open(path).status("nope")
    with pytest.raises(TypeError, match="verify must be True or False, got 'yes'"):
        BatchStore.open(path, verify="yes")
    with pytest.raises(TypeError, match="verify must be True or False, got 1"):
        run_batch([], path, parallel=False, verify=1)
    with BatchStore.open(path, "a") as st:
        with pytest.raises(StoreError, match="being written by another batch"):
            BatchStore.open(path, "a")
        with BatchStore.open(path) as reader:                     # reading while a batch writes is fine
            assert len(reader) == 6
    with BatchStore.open(path) as st, pytest.raises(StoreError, match="open for reading"):
        put(st, "k9")


# -- a writer killed at any instant ----------------------------------------------------------------------------------
class Recorder:
    """The writes (pwrite, ftruncate, posix_fallocate) a store issues, to rebuild the file any kill can leave."""

    def __init__(self, monkeypatch):
        self.log = []
        real_pwrite, real_truncate, real_alloc = os.pwrite, os.ftruncate, _files._allocate

        def pwrite(fd, data, off):
            self.log.append(("w", off, bytes(data)))
            return real_pwrite(fd, data, off)

        def ftruncate(fd, size):
            self.log.append(("t", size, None))
            return real_truncate(fd, size)

        def allocate(fd, off, n):
            self.log.append(("a", off, n))
            return real_alloc(fd, off, n)

        monkeypatch.setattr(store_mod.os, "pwrite", pwrite)
        monkeypatch.setattr(store_mod.os, "ftruncate", ftruncate)
        monkeypatch.setattr(_files, "_allocate", allocate)

    def images(self, start: bytes, every: int):
        """(label, file) after every prefix of the log, and inside every write after the bytes of its frame's parts
        (magic, lengths, checksum, the header's first and last bytes) and every ``every``-th byte."""
        buf = bytearray(start)
        yield "start", bytes(buf)
        for i, (op, off, data) in enumerate(self.log):
            if op == "w":
                head = _frames.PREFIX.size + _frames.LENGTHS.unpack(data[8:20])[0]
                cuts = sorted({*range(0, _frames.PREFIX.size + 3), head - 1, head, head + 1, *range(0, len(data), every),
                               len(data) - 1} - {len(data)})
                for c in cuts:                                     # killed after c bytes of this write
                    img = bytearray(buf)
                    img[off:off + c] = data[:c]
                    yield f"{i}:{c}", bytes(img)
                buf[off:off + len(data)] = data
            elif op == "t":
                del buf[off:]
            else:
                buf.extend(b"\0" * max(0, off + data - len(buf)))
            yield f"{i}", bytes(buf)


@pytest.mark.parametrize("every", [401, pytest.param(1, marks=pytest.mark.slow)])
def test_store_cut_at_any_byte_of_any_write_opens_with_every_finished_record(tmp_path, monkeypatch, every):
    """Rebuild the file a kill leaves at every write the store issued -- and at ~100 bytes inside each -- while
    records were added and replaced, and open it: it always opens, a full check agrees, every record finished before
    the kill is there with its value, the one being written is there whole or listed as torn, nothing else."""
    rng = np.random.default_rng(0)
    path = tmp_path / "s.h5"
    with BatchStore.open(path, "a") as st:
        for i in range(8):
            put(st, f"k{i}", n=int(rng.integers(1, 300)), value=float(i))
    start = path.read_bytes()
    rec = Recorder(monkeypatch)
    plan = [("n0", 100.0), ("k3", 101.0), ("k3", 103.0), ("n2", 105.0)]
    marks = []                                                   # (log length after the record, key, value)
    with BatchStore.open(path, "a") as st:
        for key, value in plan:
            put(st, key, n=int(rng.integers(1, 300)), value=value)
            marks.append((len(rec.log), key, value))
    monkeypatch.undo()
    done = {f"k{i}": float(i) for i in range(8)}
    cut, n = tmp_path / "cut.h5", 0
    for label, image in rec.images(start, every):
        ndone = 0 if label == "start" else int(label.split(":")[0]) + (":" not in label)   # log entries complete
        before = dict(done)
        before.update({key: value for end, key, value in marks if end <= ndone})
        inflight = next(((key, value) for end, key, value in marks if end > ndone), None)
        cut.write_bytes(image)
        with BatchStore.open(cut) as fast, BatchStore.open(cut, verify=True) as full:
            got = {k: fast.record(k).data["x"] for k in fast.keys()}
            assert (fast.keys(), fast.torn) == (full.keys(), full.torn), label
            assert not [d for d in fast.damage if not d.torn], label          # a kill leaves damage at the end only
        if got != before:                                          # the record in flight, whole (or torn:
            assert inflight is not None and got == {**before, inflight[0]: inflight[1]}, label  # a replaced one stays)
        assert fast.torn in ([], [inflight and inflight[0]]), label
        if n % 4 == 0:
            with BatchStore.open(cut, "a") as st:                  # resuming cuts the torn end off and goes on
                put(st, "z", value=-1.0)
            with BatchStore.open(cut) as st:
                assert not st.damage, label
            assert values(cut) == {**got, "z": -1.0}, label
        n += 1
    assert n > (200 if every > 1 else 10000)
    print(f"{n} cut files, all opened")


WRITER = textwrap.dedent("""
    import os, sys, time
    import numpy as np
    from afm_ehd.batch import store
    from afm_ehd.batch.store import BatchStore

    path, seed, stop = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    rng = np.random.default_rng(seed)
    if stop >= 0:      # part-way through the stop-th write: signal, then wait for the kill
        real, count = os.pwrite, [0]

        def pwrite(fd, data, off):
            count[0] += 1
            if count[0] == stop:
                n = real(fd, bytes(data)[: int(rng.integers(0, len(data)))], off)
                print("cut", flush=True)
                time.sleep(60)
            return real(fd, data, off)

        store.os.pwrite = pwrite
    with BatchStore.open(path, "a") as st:
        for i in range(100000):
            key = f"k{rng.integers(0, 60)}"     # a third are replacements once the store fills
            n = int(rng.integers(1, 3000))
            st.write(key, kind="test_fail", label=key, params={"i": i}, options={}, status="ok",
                     record={"a": rng.standard_normal(n), "b": rng.standard_normal((n, 2)), "x": seed * 1e6 + i})
            print(i, flush=True)
""")


def kill_writer(tmp_path, store, seed, stop=-1, after=0.0):
    """SIGKILL a writer of ``store``: inside its ``stop``-th write, or (``stop`` < 0) ``after`` s after it began."""
    import time

    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    proc = subprocess.Popen([sys.executable, str(script), str(store), str(seed), str(stop)], stdout=subprocess.PIPE,
                            text=True, env=dict(os.environ, PYTHONPATH=ROOT))
    lines = []
    try:
        if stop >= 0:
            for line in proc.stdout:
                lines.append(line.strip())
                if line.strip() == "cut":
                    break
        else:
            lines.append(proc.stdout.readline().strip())          # writing has begun
            time.sleep(after)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        lines += [x.strip() for x in proc.stdout.read().splitlines()]
    finally:
        proc.kill()
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    return [int(x) for x in lines if x.isdigit()]


def check_after_kill(store, before: dict, stored: list):
    """Every record stored before and reported stored now is there with its value; a full check agrees."""
    with BatchStore.open(store) as fast, BatchStore.open(store, verify=True) as full:
        assert (fast.keys(), fast.torn) == (full.keys(), full.torn)
        got = {k: fast.record(k).data["x"] for k in fast.keys()}
        torn = fast.discarded
    for k, v in before.items():                                   # nothing stored before is lost (or went back)
        assert k in got and (got[k] == v or got[k] > max(before.values()))
    this = {x % 1e6 for x in got.values() if x >= max(before.values(), default=-1) + 1} if stored else set()
    assert not stored or max(this) >= stored[-1]                  # every record reported stored is there
    with BatchStore.open(store, "a") as st:
        pass
    with BatchStore.open(store) as st:
        assert not st.damage and st.discarded == 0
    return got, torn


@pytest.mark.parametrize("stops", [(30,), pytest.param((5, 40, 17), marks=pytest.mark.slow)])
def test_writer_killed_inside_signalled_writes_resumes_with_every_record(tmp_path, stops):
    """SIGKILL a writer process while it is inside a write (it signals, part of the frame written, and waits)."""
    store, got, torn = tmp_path / "s.h5", {}, 0
    for trial, stop in enumerate(stops):                          # each resumes the store the last one left
        stored = kill_writer(tmp_path, store, trial + 1, stop=stop)
        assert len(stored) == stop - 1 - (trial == 0)             # the first write of a new store is its own frame
        got, t = check_after_kill(store, got, stored)
        torn += t
    assert torn <= len(stops) and len(got) > 15   # a cut write is torn (or whole, if the random cut fell at its end)


@pytest.mark.slow
def test_writer_killed_at_40_random_instants_resumes_with_every_record(tmp_path):
    import random

    store, got, torn = tmp_path / "s.h5", {}, 0
    for seed in range(1, 41):
        stored = kill_writer(tmp_path, store, seed, after=random.Random(seed).uniform(0.05, 0.6))
        got, t = check_after_kill(store, got, stored)
        torn += t
    assert torn <= 40
    print(f"40 kills, {torn} torn records, {len(got)} records")


# -- damaged bytes -----------------------------------------------------------------------------------------------------
def damaged_copy(src, dst, rng, n_bytes=5):
    data = bytearray(src.read_bytes())
    offsets = sorted(int(o) for o in rng.choice(len(data), n_bytes, replace=False))
    for o in offsets:
        data[o] ^= int(rng.integers(1, 256))
    dst.write_bytes(bytes(data))
    return offsets


def frames_of(path):
    """(offset, end, key or None) of every frame of an undamaged store, and key -> its record's frame."""
    with BatchStore.open(path) as st:
        frames, _ = _frames.scan(st._fd, os.fstat(st._fd).st_size, True)
        current = {k: (f.offset, f.end) for k, f in st._index.items()}
    return [(f.offset, f.end, f.header.get("key")) for f in frames], current


@pytest.mark.parametrize("trials", [30])
def test_five_damaged_bytes_cost_exactly_the_records_they_hit(tmp_path, trials):
    """30 copies of a 40-record store (a quarter of the records stored twice), 5 random bytes changed in each:
    opening never refuses, salvage keeps every record not hit and names the others, run_batch(verify=True)
    recomputes exactly those and ends equal to an undamaged run (the issue: 10 of 30 stores refused, all lost)."""
    tasks = _batch_kinds.cheap_tasks(40)
    ref, clean = tmp_path / "ref.h5", tmp_path / "clean.h5"
    run_batch(tasks, ref, parallel=False, progress=False)
    run_batch(tasks, clean, parallel=False, progress=False)
    with BatchStore.open(clean, "a") as st:                       # replaced records: stale frames stay in the file
        for t in tasks[::4]:
            rec = st.record(t.key)
            st.write(t.key, kind=rec.kind, label=rec.label, params=rec.params, options=rec.options, status=rec.status,
                     record={**rec.data, "timing": rec.timing}, worker=rec.worker)
    frames, current = frames_of(clean)
    extents = {}                                                  # key -> (offset, end) of each of its frames
    for a, b, key in frames:
        if key is not None:
            extents.setdefault(key, []).append((a, b))
    rng = np.random.default_rng(7)
    stats = {"lost": 0, "refused": 0}
    for trial in range(trials):
        bad = tmp_path / f"bad{trial}.h5"
        hits = damaged_copy(clean, bad, rng)
        # a key is lost when every frame it has is hit (a replaced record falls back to the one it replaced)
        hit = sorted(k for k, ext in extents.items() if all(any(a <= o < b for o in hits) for a, b in ext))
        report = BatchStore.salvage(bad, tmp_path / f"salvaged{trial}.h5")
        assert sorted(report.lost) == hit and sorted(report.kept) == sorted(set(current) - set(hit)), trial
        with BatchStore.open(tmp_path / f"salvaged{trial}.h5", verify=True) as st:
            assert not st.damage and sorted(st.keys()) == sorted(report.kept)
        run = []
        summary = run_batch(tasks, bad, parallel=False, progress=False, verify=True,
                            callback=lambda task, out: run.append(task.key))
        assert sorted(run) == hit and summary.skipped == 40 - len(hit), trial
        assert_same_stores(bad, ref)
        with BatchStore.open(bad) as st:
            st.table()
        stats["lost"] += len(hit)
    print(f"{trials} stores with 5 damaged bytes: {stats['lost']} records hit and recomputed, none refused")


def test_salvage_reports_and_refuses(tmp_path):
    src = tmp_path / "s.h5"
    with BatchStore.open(src, "a") as st:
        for i in range(5):
            put(st, f"k{i}", value=i)
        off = st._index["k2"].offset
    data = bytearray(src.read_bytes())
    data[off + 30] ^= 1                                          # k2's header
    data[:8] = b"\0" * 8                                         # and the store's own frame
    src.write_bytes(bytes(data))
    report = BatchStore.salvage(src, tmp_path / "t.h5")
    assert report.kept == ["k0", "k1", "k3", "k4"] and report.lost == ["k2"] and len(report.damage) == 2
    assert "4 records" in str(report) and "k2" in str(report)
    assert src.read_bytes() == bytes(data)                        # the source is not changed
    with pytest.raises(FileExistsError, match="exists"):
        BatchStore.salvage(src, tmp_path / "t.h5")
    junk = tmp_path / "junk"
    junk.write_bytes(os.urandom(3000))
    with pytest.raises(StoreError, match="not an afm_ehd batch store"):
        BatchStore.salvage(junk, tmp_path / "u.h5")


def test_format_1_hdf5_stores_are_refused_and_converted_by_salvage(tmp_path):
    from afm_ehd.batch._store_v1 import _digest

    old = tmp_path / "old.h5"
    with h5py.File(old, "w") as fh:
        fh.attrs.update({"format": "afm_ehd.batch", "format_version": 1})
        tasks = fh.create_group("tasks")
        for i in range(3):
            g = tasks.create_group(f"k{i}")
            a = np.full(4, float(i))
            g.create_dataset("a", data=a, fletcher32=True, chunks=True)
            meta = '{"x":%d}' % i
            g.attrs.update({"kind": "test_fail", "label": f"k{i}", "params": "{}", "options": "{}", "status": "ok",
                            "error_type": "", "error_message": "", "traceback": "", "warnings": "[]", "meta": meta,
                            "timing": "{}", "elapsed": 0.1, "worker": "w", "peak_rss": 1.0, "stored_at": float(i),
                            "seq": i, "sha256": _digest({"a": a}, meta, "ok", "", "")})
        tasks["k1"].attrs["sha256"] = "0" * 64                   # a torn record
    with pytest.raises(StoreError, match="HDF5 file.*format 1.*BatchStore.salvage"):
        BatchStore.open(old)
    report = BatchStore.salvage(old, tmp_path / "new.h5")
    assert report.kept == ["k0", "k2"] and report.lost == ["k1"]
    assert values(tmp_path / "new.h5") == {"k0": 0, "k2": 2}


# -- a full disk ---------------------------------------------------------------------------------------------------
def test_full_disk_ends_the_batch_with_out_of_space_and_the_store_intact(tmp_path, monkeypatch):
    tasks = _batch_kinds.cheap_tasks(6)
    ref, path = tmp_path / "ref.h5", tmp_path / "s.h5"
    run_batch(tasks, ref, parallel=False, progress=False)
    real_alloc, real_pwrite, count = _files._allocate, os.pwrite, [0]

    def alloc(fd, off, n):                                       # the fourth record finds no room
        count[0] += 1
        if count[0] == 5:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_alloc(fd, off, n)

    monkeypatch.setattr(_files, "_allocate", alloc)
    with pytest.raises(OutOfSpaceError, match="no space left .* batch store .* holds every record written before"):
        run_batch(tasks, path, parallel=False, progress=False)
    monkeypatch.undo()
    with BatchStore.open(path, verify=True) as st:
        assert len(st) == 3 and not st.damage
    # no fallocate on this file system, and the write itself fails half-way: cut off again
    count[0] = 0

    def unsupported(fd, off, n):
        raise OSError(errno.EOPNOTSUPP, "not supported")

    def half(fd, data, off):
        count[0] += 1
        if count[0] == 2:
            real_pwrite(fd, bytes(data)[: len(data) // 2], off)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_pwrite(fd, data, off)

    monkeypatch.setattr(_files, "_allocate", unsupported)
    monkeypatch.setattr(store_mod.os, "pwrite", half)
    with pytest.raises(OutOfSpaceError):
        run_batch(tasks, path, parallel=False, progress=False)
    monkeypatch.undo()
    with BatchStore.open(path) as st:
        assert len(st) == 4 and not st.damage
    run_batch(tasks, path, parallel=False, progress=False)
    assert_same_stores(path, ref)


@pytest.fixture
def small_tmpfs(tmp_path):
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_really_full_disk(small_tmpfs, tmp_path):
    tasks = _batch_kinds.cheap_tasks(40, size=2000)              # ~16 kB each: 256 kB holds about 15
    with pytest.raises(OutOfSpaceError):
        run_batch(tasks, small_tmpfs / "s.h5", parallel=False, progress=False)
    with BatchStore.open(small_tmpfs / "s.h5", verify=True) as st:
        n = len(st)
        assert 5 < n < 40 and not st.damage
        for k in st.keys():
            st.record(k)
    assert os.path.getsize(small_tmpfs / "s.h5") == max(f.end for f in [st._index[k] for k in st.keys()])


def test_durations_are_wall_time_and_the_old_name_elapsed_still_reads(tmp_path):
    from afm_ehd.batch._frames import encode_frame

    tasks = _batch_kinds.cheap_tasks(2)
    seen = []
    run_batch(tasks[:1], tmp_path / "s.h5", parallel=False, progress=False, callback=lambda t, o: seen.append(o))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert seen[0]["wall_time"] > 0                                     # the new name, no warning
    with pytest.warns(DeprecationWarning, match=r'outcome\["elapsed"\] is deprecated.*wall_time'):
        assert seen[0]["elapsed"] == seen[0]["wall_time"]                   # a callback written for the old name
    with BatchStore.open(tmp_path / "s.h5", "a") as st:
        rec = st.record(tasks[0].key)
        assert "wall_time" in st.table().columns and "elapsed" not in st.table().columns
        assert st._index[tasks[0].key].header["elapsed"] == rec.wall_time   # what an afm_ehd before the rename reads
        with pytest.warns(DeprecationWarning, match="TaskRecord.elapsed is deprecated"):
            assert rec.elapsed == rec.wall_time > 0
        with pytest.warns(DeprecationWarning, match=r"write\(elapsed=...\) is deprecated"):
            st.write(tasks[1].key, kind="test_cheap", label="old", params={}, options={}, status="ok",
                     record={"x": 1.0}, elapsed=0.75)
        assert st.record(tasks[1].key).wall_time == 0.75
        # a record frame as an earlier afm_ehd wrote it, its duration under "elapsed"
        h = dict(st._index[tasks[1].key].header)
        for k in ("arrays", "payload_sha256", "wall_time"):
            h.pop(k)
        h.update(key="old" + "0" * 29, elapsed=0.5, seq=h["seq"] + 1)
        st._copy_frame(encode_frame(h, {}), None)
    with BatchStore.open(tmp_path / "s.h5") as st:
        assert st.record("old" + "0" * 29).wall_time == 0.5
        assert st.table().set_index("key").loc["old" + "0" * 29, "wall_time"] == 0.5
