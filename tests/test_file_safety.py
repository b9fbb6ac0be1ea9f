"""Result files under stress (issue 17, items 1-4): concurrent runs, failed runs with overwrite,
a full disk, a killed run, corrupted bytes and edited attributes.

Every test here fails on the code before issue 17: there the second run truncated the first one's
file, a failed ``overwrite`` run destroyed the old file, a full disk left an unreadable file and a
RuntimeError without ``partial``, and 12 of 40 corruptions read back as valid, altered results.
"""
import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.io import FileInUseError, OutOfSpaceError, OutputLostError, ResultWriter, read_result, write_result
from afm_ehd.io import _files

ROOT = os.path.dirname(os.path.dirname(ae.__file__))
NAMES = ["hydrodynamic", "double_layer"]


def scene():
    return ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 10e-9, 100.0, 1.0))


def rigid_long(cycles=100.0):
    return ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 10e-9, 100.0, cycles))


def result(n=50, seed=0, profiles=True):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.5, 1.5, n)) * 1e-4
    fc = {k: rng.normal(size=n) * 1e-9 for k in NAMES}
    pc = {k: rng.normal(size=n) * 1e3 for k in NAMES}
    prof = None
    if profiles:
        r = np.linspace(0.0, 1e-6, 7)
        prof = {"time": t[[3, 20]], "r": r, "pressure": rng.normal(size=(2, 7)),
                "deflection": rng.normal(size=(2, 7)) * 1e-9, "gap": 1e-8 + rng.uniform(size=(2, 7)) * 1e-8}
    regime = rng.choice(["rigid", "one-way", "two-way"], n)
    stats = ae.SolverStats(n, 2, 30, 4, 0.25, "two-way", 1e-3, "completed")
    return ae.Result(scene(), t, 5e-8 + t, 4e-8 + t, -t * 1e-3, fc["hydrodynamic"] + fc["double_layer"], fc, pc,
                     regime, prof, stats)


def same(a, b) -> bool:
    arrays = ("time", "apex_height", "gap", "deflection", "force")
    if a.n_samples != b.n_samples or a.component_names != b.component_names or a.scene != b.scene:
        return False
    if not all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays):
        return False
    if not all(np.array_equal(a.force_components[k], b.force_components[k])
               and np.array_equal(a.pressure_components[k], b.pressure_components[k]) for k in a.component_names):
        return False
    if list(a.regime) != list(b.regime) or a.stats != b.stats:
        return False
    if (a.profiles is None) != (b.profiles is None):
        return False
    return a.profiles is None or all(np.array_equal(a.profiles[k], b.profiles[k]) for k in a.profiles)


def leftovers(directory, keep):
    return sorted(set(os.listdir(directory)) - set(keep))


# -- item 1: a second run never truncates a running run's file ---------------------------------------------------
HOLDER = textwrap.dedent("""
    import sys, numpy as np
    sys.path.insert(0, {root!r})
    import afm_ehd as ae
    from afm_ehd.io import ResultWriter
    sc = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 10e-9, 100.0, 1.0))
    w = ResultWriter(sys.argv[1], sc, ["hydrodynamic"], chunk=4)
    def part(i):
        t = np.arange(i * 5, i * 5 + 5) * 1e-4 + 1e-4
        w.append(t, t, t, t, t, {{"hydrodynamic": t}}, {{"hydrodynamic": t}}, "rigid")
    part(0)
    print("ready", flush=True)
    sys.stdin.readline()
    part(1)
    w.close(ae.SolverStats(10, 0, 0, 0, 0.0, "rigid", 1e-3, "completed"))
    print("result written", flush=True)
""")


def test_overwrite_refuses_a_file_another_process_is_writing(tmp_path):
    path = tmp_path / "run.h5"
    child = subprocess.Popen([sys.executable, "-c", HOLDER.format(root=ROOT), str(path)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        size = os.path.getsize(path)
        with pytest.raises(FileInUseError, match="being written by another run") as info:
            ae.simulate(scene(), output=path, overwrite=True)
        assert isinstance(info.value, OSError) and info.value.path == str(path)
        with pytest.raises(FileInUseError):
            write_result(result(), path, overwrite=True)
        with pytest.raises(FileInUseError):
            ResultWriter(path, scene(), NAMES, overwrite=True)
        assert os.path.getsize(path) == size  # untouched: not truncated
        assert read_result(path, allow_incomplete=True).n_samples == 5  # still readable while it runs
        out, err = child.communicate("go\n", timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 0, err
    back = read_result(path)
    assert back.n_samples == 10 and back.stats.message == "completed"
    assert leftovers(tmp_path, ["run.h5"]) == []


FOREIGN = textwrap.dedent("""
    import sys, h5py
    f = h5py.File(sys.argv[1], "r+")   # any HDF5 program writing the file holds HDF5's lock
    print("ready", flush=True)
    sys.stdin.readline()
""")


def test_finished_overwrite_is_not_moved_over_a_file_taken_meanwhile(tmp_path):
    path = tmp_path / "run.h5"
    write_result(result(seed=1), path)
    before = path.read_bytes()
    w = ResultWriter(path, scene(), NAMES, overwrite=True)
    child = subprocess.Popen([sys.executable, "-c", FOREIGN, str(path)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        with pytest.raises(FileInUseError, match="finished result is in") as info:
            w.close(result().stats)
        kept = w.work_path
        assert kept != str(path) and os.path.exists(kept) and kept in str(info.value)
    finally:
        child.communicate("\n", timeout=60)
        w.abandon()
    assert path.read_bytes() == before


def test_writer_notices_its_file_was_deleted_or_replaced(tmp_path):
    r = result(profiles=False)
    for how in ("delete", "replace"):
        path = tmp_path / f"{how}.h5"
        w = ResultWriter(path, r.scene, NAMES)
        w.append(r.time[:5], r.apex_height[:5], r.gap[:5], r.deflection[:5], r.force[:5],
                 {k: v[:5] for k, v in r.force_components.items()},
                 {k: v[:5] for k, v in r.pressure_components.items()}, r.regime[:5])
        if how == "delete":
            os.remove(path)
        else:
            write_result(result(seed=2), tmp_path / "other.h5", overwrite=True)
            os.replace(tmp_path / "other.h5", path)
        with pytest.raises(OutputLostError, match="deleted" if how == "delete" else "replaced"):
            w.append(r.time[5:], r.apex_height[5:], r.gap[5:], r.deflection[5:], r.force[5:],
                     {k: v[5:] for k, v in r.force_components.items()},
                     {k: v[5:] for k, v in r.pressure_components.items()}, r.regime[5:])
        with pytest.raises(OutputLostError):
            w.close(r.stats)
        w.abandon()


# -- item 3: overwrite keeps the old file until the new run is complete -------------------------------------------
def test_failed_overwrite_run_keeps_the_old_file(tmp_path):
    path = tmp_path / "run.h5"
    old = result(seed=3)
    write_result(old, path)
    snap = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(1e3, 0.45),
                    ae.Oscillation(3e-9, 1e-9, 1.0), (ae.VanDerWaals(1e-19),))
    with pytest.raises(ae.SnapInError):
        ae.simulate(snap, output=path, overwrite=True)
    assert same(read_result(path), old)
    assert leftovers(tmp_path, ["run.h5"]) == []
    # a successful overwrite replaces it, and leaves no temporary file either
    new = ae.simulate(scene(), samples=20, output=path, overwrite=True)
    assert same(read_result(path), new)
    assert leftovers(tmp_path, ["run.h5"]) == []


def test_interrupted_overwrite_keeps_both_files(tmp_path):
    path = tmp_path / "run.h5"
    old = result(seed=4)
    write_result(old, path)
    r = result(profiles=False)
    with pytest.raises(KeyboardInterrupt):
        with ResultWriter(path, r.scene, NAMES, overwrite=True) as w:
            w.append(r.time, r.apex_height, r.gap, r.deflection, r.force, dict(r.force_components),
                     dict(r.pressure_components), r.regime)
            raise KeyboardInterrupt
    assert same(read_result(path), old)
    (kept,) = leftovers(tmp_path, ["run.h5"])
    assert kept.startswith("run.h5.") and kept.endswith(".partial")
    assert read_result(tmp_path / kept, allow_incomplete=True).n_samples == r.n_samples


def test_a_signal_between_an_append_and_its_seal_leaves_a_readable_file(tmp_path, monkeypatch):
    """Ctrl-C (or SIGTERM as SystemExit) lands after an append's attributes are written and before their digest:
    the file must read back with the samples written (deterministic: the interrupt is raised at the seal)."""
    path = tmp_path / "run.h5"
    r = result(profiles=False)
    seal = ResultWriter._seal
    hits = []

    def interrupted_seal(self):
        if self._n and not hits:  # the second append's seal: its n_samples is already written
            hits.append(1)
            raise KeyboardInterrupt
        seal(self)

    with pytest.raises(KeyboardInterrupt):
        with ResultWriter(path, r.scene, NAMES) as w:
            w.append(r.time[:20], r.apex_height[:20], r.gap[:20], r.deflection[:20], r.force[:20],
                     {k: v[:20] for k, v in r.force_components.items()},
                     {k: v[:20] for k, v in r.pressure_components.items()}, r.regime[:20])
            monkeypatch.setattr(ResultWriter, "_seal", interrupted_seal)
            w.append(r.time[20:], r.apex_height[20:], r.gap[20:], r.deflection[20:], r.force[20:],
                     {k: v[20:] for k, v in r.force_components.items()},
                     {k: v[20:] for k, v in r.pressure_components.items()}, r.regime[20:])
    assert hits
    back = read_result(path, allow_incomplete=True)
    assert back.n_samples == r.n_samples and np.array_equal(back.force, r.force)


# -- item 2: a full disk -------------------------------------------------------------------------------------------
def limit_disk(monkeypatch, limit):
    """Fault injection: the file system holds ``limit`` bytes of any one file, then reports ENOSPC."""
    real = _files._allocate

    def allocate(fd, offset, length):
        if offset + length > limit:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd, offset, length)

    monkeypatch.setattr(_files, "_allocate", allocate)


def check_full_disk_run(directory, path, flushed_files):
    with pytest.raises(OutOfSpaceError) as info:
        ae.simulate(rigid_long(), samples=100, output=path)
    exc = info.value
    assert isinstance(exc, OSError) and exc.errno == errno.ENOSPC and "no space left" in str(exc)
    part = exc.partial
    assert isinstance(part, ae.Result) and part.n_samples > 0
    saved = read_result(path, allow_incomplete=True)  # every flushed chunk is readable
    assert 0 < saved.n_samples <= part.n_samples and saved.n_samples % 200 == 0
    for k in ("time", "force", "gap"):
        assert np.array_equal(getattr(saved, k), getattr(part, k)[:saved.n_samples])
    assert leftovers(directory, flushed_files) == []
    return saved


def test_full_disk_keeps_every_flushed_chunk_fault_injection(tmp_path, monkeypatch):
    limit_disk(monkeypatch, 300_000)
    check_full_disk_run(tmp_path, tmp_path / "run.h5", ["run.h5"])
    # overwrite on a full disk: the old file stays, the temporary one is removed
    old = tmp_path / "run.h5"
    before = old.read_bytes()
    with pytest.raises(OutOfSpaceError) as info:
        ae.simulate(rigid_long(), samples=100, output=old, overwrite=True)
    assert info.value.partial.n_samples > 0
    assert old.read_bytes() == before and leftovers(tmp_path, ["run.h5"]) == []
    with pytest.raises(OutOfSpaceError):
        write_result(info.value.partial, old, overwrite=True)
    assert old.read_bytes() == before and leftovers(tmp_path, ["run.h5"]) == []


@pytest.fixture
def small_tmpfs(tmp_path):
    """A real 300 kB file system, where the machine allows mounting one (root on Linux); else skip."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if sys.platform != "linux" or shutil.which("mount") is None:
        pytest.skip("no mount here")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(mnt)], capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.decode(errors='replace').strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_full_disk_keeps_every_flushed_chunk_real_filesystem(small_tmpfs):
    check_full_disk_run(small_tmpfs, small_tmpfs / "run.h5", ["run.h5"])


# -- killed runs ------------------------------------------------------------------------------------------------------
KILLED = textwrap.dedent("""
    import signal, sys
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a background job's child starts with SIGINT ignored
    sys.path.insert(0, {root!r})
    import afm_ehd as ae
    sc = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 10e-9, 100.0, 1e4))
    ae.simulate(sc, samples=200, output=sys.argv[1])
""")


@pytest.mark.slow  # a kill at a random instant (timing-dependent): CI's slow step; the seal window is tested exactly
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT], ids=["KILL", "TERM", "INT"])
def test_killed_run_leaves_every_flushed_chunk_readable(tmp_path, sig):
    path = tmp_path / "run.h5"
    child = subprocess.Popen([sys.executable, "-c", KILLED.format(root=ROOT), str(path)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        n = 0
        while n < 600 and time.monotonic() < deadline:
            time.sleep(0.05)
            try:
                with h5py.File(path, "r", locking=False) as f:
                    n = int(f.attrs["n_samples"])
            except (OSError, KeyError):
                pass
        assert n >= 600, "the run did not get going"
        child.send_signal(sig)
        child.wait(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    part = read_result(path, allow_incomplete=True)
    assert part.n_samples >= 600 and part.n_samples % 200 == 0
    assert np.all(np.diff(part.time) > 0) and np.all(np.isfinite(part.force))
    assert leftovers(tmp_path, ["run.h5"]) == []


# -- item 4: integrity ------------------------------------------------------------------------------------------------
def corruption_outcomes(path, trials=40, width=5, seed=17):
    """Overwrite ``width`` random bytes at a random offset, ``trials`` times: how do the copies read?"""
    original = read_result(path)
    data = path.read_bytes()
    rng = np.random.default_rng(seed)
    outcome = {"refused": 0, "unchanged": 0, "altered": 0}
    for i in range(trials):
        bad = bytearray(data)
        at = int(rng.integers(0, len(data) - width))
        bad[at:at + width] = rng.integers(0, 256, width, dtype=np.uint8).tobytes()
        copy = path.with_name(f"corrupt{i}.h5")
        copy.write_bytes(bytes(bad))
        try:
            back = read_result(copy)
        except ValueError:
            outcome["refused"] += 1
        else:
            outcome["unchanged" if same(back, original) else "altered"] += 1
        copy.unlink()
    return outcome


def test_random_corruptions_never_read_back_as_altered_data(tmp_path):
    path = tmp_path / "r.h5"
    write_result(result(200), path)
    outcome = corruption_outcomes(path)
    assert outcome["altered"] == 0, outcome
    assert outcome["refused"] > 0


def test_corruptions_of_a_simulated_file(tmp_path):
    path = tmp_path / "run.h5"
    ae.simulate(rigid_long(3.0), samples=100, profile_times=[0.01], output=path)
    outcome = corruption_outcomes(path, seed=5)
    assert outcome["altered"] == 0, outcome


@pytest.mark.parametrize("edit, what", [
    (lambda f: f.attrs.__setitem__("component_names", json.dumps(NAMES[:1])), "component_names"),
    (lambda f: f.attrs.__setitem__("component_names", json.dumps(NAMES[::-1])), "digest"),
    (lambda f: f.attrs.__setitem__("n_samples", 49), "digest"),
    (lambda f: f.attrs.__setitem__("scene", f.attrs["scene"].replace("1e-05", "2e-05")), "digest"),
    (lambda f: f.attrs.__setitem__("stats", f.attrs["stats"].replace('"steps": 50', '"steps": 51')), "digest"),
    (lambda f: f["profiles"].attrs.__setitem__("n_profiles", 1), "digest"),
    (lambda f: f.attrs.__delitem__("digest"), "digest"),
], ids=["shortened-component_names", "reordered-component_names", "n_samples", "scene", "stats", "n_profiles",
        "no-digest"])
def test_consistent_looking_attribute_edits_are_refused(tmp_path, edit, what):
    path = tmp_path / "r.h5"
    write_result(result(), path)
    with h5py.File(path, "r+") as f:
        edit(f)
    with pytest.raises(ValueError, match="damaged") as info:
        read_result(path)
    assert what in str(info.value)


def test_dataset_without_checksum_is_refused(tmp_path):
    path = tmp_path / "r.h5"
    write_result(result(), path)
    with h5py.File(path, "r+") as f:
        data = f["force"][:]
        del f["force"]
        f.create_dataset("force", data=data * 2)  # plausible values, no checksum
    with pytest.raises(ValueError, match="checksum"):
        read_result(path)


def test_version_1_files_still_read(tmp_path):
    # a file in the layout of format 1 (no checksums, variable-length regimes) reads as before
    r = result(profiles=False)
    path = tmp_path / "v1.h5"
    with h5py.File(path, "w") as f:
        f.attrs.update({"format": "afm_ehd.result", "format_version": 1, "afm_ehd_version": "0",
                        "scene": json.dumps(r.scene.to_dict()), "component_names": json.dumps(NAMES),
                        "n_samples": r.n_samples, "complete": True, "created": 0.0, "last_write": 1.0,
                        "stats": json.dumps(r.stats.to_dict())})
        for k in ("time", "apex_height", "gap", "deflection", "force"):
            f.create_dataset(k, data=getattr(r, k))
        f.create_dataset("regime", data=r.regime.astype(object), dtype=h5py.string_dtype("utf-8"))
        for group, comps in (("force_components", r.force_components), ("pressure_components",
                                                                         r.pressure_components)):
            g = f.create_group(group)
            for k, v in comps.items():
                g.create_dataset(k, data=v)
    assert same(read_result(path), r)
