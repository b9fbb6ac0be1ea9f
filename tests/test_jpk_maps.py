"""JPK maps read curve by curve (read_curves(path, lazy=True), afm_ehd.io.jpk_maps): the same curves as the eager
read through afmformats, bit for bit, without holding the map in memory."""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from pathlib import Path

from afm_ehd.io import read_curves
from afm_ehd.measurements import CurveDataError, ForceMap

sys.path.insert(0, os.path.dirname(__file__))
from jpk_synth import tile_jpk_map  # noqa: E402

DATA = os.path.join(os.path.dirname(__file__), "data")
QI = os.path.join(DATA, "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data")
JPK_FILES = sorted(os.path.join(DATA, n) for n in os.listdir(DATA) if n.endswith((".jpk-force", ".jpk-qi-data")))

pytest.importorskip("afmformats")  # the eager read, the reference


def assert_same(eager: ForceMap, lazy: ForceMap):
    assert not eager.lazy and lazy.lazy
    assert len(eager) == len(lazy) and eager.shape == lazy.shape
    n = 0
    for a, b in zip(eager, lazy):
        assert a.columns == b.columns
        for k in a.columns:
            x, y = a[k], b[k]
            assert x.dtype == y.dtype and x.shape == y.shape, k
            assert x.tobytes() == y.tobytes(), f"{a.name} column {k} differs"
        assert a.metadata == b.metadata, a.name
        assert a.info() == b.info()
        n += 1
    assert n == len(eager)


@pytest.mark.parametrize("path", JPK_FILES, ids=os.path.basename)
def test_lazy_equals_eager_on_real_files(path):
    assert len(JPK_FILES) == 4  # the QI map, and force-distance, creep-compliance and stress-relaxation curves
    assert_same(read_curves(path), read_curves(path, lazy=True))


def test_lazy_equals_eager_with_given_calibration():
    opts = {"spring_constant": 0.05, "sensitivity": 3e-8, "probe_radius": 2.5e-6}
    eager, lazy = read_curves(QI, **opts), read_curves(QI, lazy=True, **opts)
    assert_same(eager, lazy)
    assert lazy[0].metadata.spring_constant == 0.05
    # the force was recomputed from the volts with the given values, as afmformats does
    assert not np.array_equal(lazy[0]["force"], read_curves(QI, lazy=True)[0]["force"])


def test_lazy_equals_eager_on_a_tiled_map(tmp_path):
    path = tmp_path / "big.jpk-qi-data"
    tile_jpk_map(QI, path, 30, nx=6)
    eager, lazy = read_curves(path), read_curves(path, lazy=True)
    assert lazy.shape == (6, 5)
    assert_same(eager, lazy)
    # every curve at its own grid cell, the grid filled row by row
    assert [c.metadata.grid_index for c in lazy] == [(i % 6, i // 6) for i in range(30)]


def test_lazy_map_indexing_and_slices(tmp_path):
    path = tmp_path / "m.jpk-qi-data"
    tile_jpk_map(QI, path, 12)
    fmap = read_curves(path, lazy=True)
    assert "read on access" in repr(fmap)
    sub = fmap[3:9:2]
    assert sub.lazy and len(sub) == 3 and sub.shape == fmap.shape
    assert [c.metadata.index for c in sub] == [3, 5, 7]
    assert fmap[-1].metadata.index == 11
    assert fmap[4]["force"].tobytes() == fmap[4]["force"].tobytes()  # read twice, same arrays
    with pytest.raises(IndexError):
        fmap[12]
    assert len(fmap.positions()) == 12
    assert fmap.grid(np.arange(12.0)).count() == 12


def test_lazy_is_ignored_for_formats_read_whole(tmp_path):
    csv = os.path.join(DATA, "fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv")
    fmap = read_curves(csv, lazy=True, spring_constant=0.1, sensitivity=5e-8)
    assert not fmap.lazy and len(fmap) == 1


def test_a_damaged_curve_fails_alone_on_access(tmp_path):
    good = tmp_path / "good.jpk-qi-data"
    tile_jpk_map(QI, good, 6)
    bad = tmp_path / "bad.jpk-qi-data"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "index/2/segments/0/channels/vDeflection.dat":
                continue  # curve 2 without its deflection on approach
            out.writestr(info, data)
    fmap = read_curves(bad, lazy=True)
    assert fmap[1].metadata.index == 1 and fmap[3].metadata.index == 3
    with pytest.raises(CurveDataError, match=r"bad\.jpk-qi-data\[2\].*vDeflection") as exc:
        fmap[2]
    assert exc.value.path == os.fspath(bad)
    with pytest.raises(ValueError):  # the eager read refuses the whole file (afmformats' error, translated)
        read_curves(bad)


def test_a_truncated_map_is_refused_at_opening(tmp_path):
    path = tmp_path / "cut.jpk-qi-data"
    with open(QI, "rb") as fh:
        path.write_bytes(fh.read()[:30000])
    with pytest.raises(CurveDataError, match="truncated or damaged"):
        read_curves(path, lazy=True)


_MEMORY = r"""
import sys, tracemalloc
from afm_ehd.io import read_curves
fmap = read_curves(sys.argv[1], lazy=True)
tracemalloc.start()
n = 0
for curve in fmap:
    n += 1
print(n, tracemalloc.get_traced_memory()[1])
"""


@pytest.mark.slow
def test_memory_is_flat_in_the_map_size(tmp_path):
    """Peak memory (tracemalloc) while iterating over a ~50 MB QI map is that of a 200-curve map: a curve at a
    time (the archive's directory, read at opening, is outside the measured span)."""
    peaks = {}
    for n in (200, 3800):  # 2.7 MB and ~51 MB
        path = tmp_path / f"m{n}.jpk-qi-data"
        tile_jpk_map(QI, path, n)
        out = subprocess.run([sys.executable, "-c", _MEMORY, str(path)], capture_output=True, text=True, check=True,
                             env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
        curves, peak = map(int, out.stdout.split())
        assert curves == n
        peaks[n] = peak
    assert os.path.getsize(tmp_path / "m3800.jpk-qi-data") > 50e6
    assert peaks[3800] < 1.2 * peaks[200] + 100_000, peaks
    assert peaks[3800] < 2_000_000, peaks  # a few curves' worth (one curve: ~40 kB of arrays)


def test_batch_tasks_of_a_map_read_one_curve_each(tmp_path):
    from afm_ehd.batch import force_map_tasks
    from afm_ehd.batch.curve_tasks import _curve, _read_file

    good = tmp_path / "good.jpk-qi-data"
    tile_jpk_map(QI, good, 6, nx=3)
    bad = tmp_path / "bad.jpk-qi-data"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            if info.filename != "index/4/segments/1/channels/measuredHeight.dat":
                out.writestr(info, src.read(info))
    tasks = force_map_tasks(bad, "force_law", drag={"viscosity": 1e-3})
    assert len(tasks) == 6  # one per curve, the damaged one too (eagerly: one task for the whole file)
    assert [(t.params["grid_x"], t.params["grid_y"]) for t in tasks] == [(0, 0), (1, 0), (2, 0), (0, 1), (-1, -1),
                                                                         (2, 1)]
    assert all(t.params["grid_nx"] == 3 for t in tasks)
    _read_file.cache_clear()
    assert _read_file(str(bad), tasks[0].inputs["sha256"], *(lambda s: (s.st_size, s.st_mtime_ns))(
        os.stat(bad))).lazy
    eager = read_curves(good)
    for t in tasks:
        if t.params["index"] == 4:
            with pytest.raises(CurveDataError, match=r"\[4\]"):
                _curve(t.inputs)
        else:
            c = _curve(t.inputs)
            assert c["force"].tobytes() == eager[t.params["index"]]["force"].tobytes()


@pytest.mark.parametrize("zip64", [False, True])
def test_zip_index_reads_members_as_zipfile_does(tmp_path, zip64):
    from afm_ehd.io._zip_index import ZipIndex

    path = tmp_path / "a.zip"
    rng = np.random.default_rng(1)
    members = {f"d/{i}.bin": rng.bytes(int(rng.integers(0, 3000))) for i in range(20)}
    with zipfile.ZipFile(path, "w") as zf:
        for i, (name, data) in enumerate(members.items()):
            zf.writestr(name, b"")  # a member left out of the index
            info = zipfile.ZipInfo(name + "x")
            info.compress_type = zipfile.ZIP_DEFLATED if i % 2 else zipfile.ZIP_STORED
            with zf.open(info, "w", force_zip64=zip64) as fh:  # ZIP64 local headers (zipfile keeps the central
                fh.write(data)                                  # directory 32-bit for small members)
    names = []
    index = ZipIndex(path, lambda n: (names.append(n), len(names) - 1)[1] if n.endswith("x") else None)
    assert len(names) == 20 and index.nbytes() == 20 * 40
    with zipfile.ZipFile(path) as zf:
        for key, name in enumerate(names):
            assert index.read(key, name) == zf.read(name) == members[name[:-1]]
    with pytest.raises(KeyError):
        index.read(99)
    # a flipped byte in a stored member: its CRC no longer matches
    raw = bytearray(path.read_bytes())
    at = raw.find(members["d/0.bin"][:50]) if len(members["d/0.bin"]) >= 50 else -1
    assert at > 0
    raw[at] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(zipfile.BadZipFile, match="CRC"):
        ZipIndex(path, lambda n: 0 if n == "d/0.binx" else None).read(0, "d/0.binx")
    path.write_bytes(bytes(raw[: len(raw) // 2]))
    with pytest.raises(zipfile.BadZipFile):
        ZipIndex(path, lambda n: 0)


def test_zip64_extra_field():
    import struct

    from afm_ehd.io._zip_index import _zip64

    big = 0xFFFFFFFF
    assert _zip64(struct.pack("<2H3Q", 1, 24, 5, 6, 7), big, big, big) == (5, 6, 7)
    # only the fields at 0xFFFFFFFF are in the extra field, in this order, after other extra blocks
    assert _zip64(struct.pack("<2HI2HQ", 0x5455, 4, 0, 1, 8, 2**33), 10, 11, big) == (10, 11, 2**33)
    with pytest.raises(zipfile.BadZipFile):
        _zip64(b"", big, 1, 2)


def test_lazy_must_be_a_bool():
    from afm_ehd.io import read_curves

    with pytest.raises(TypeError, match="lazy must be True or False, got 'no'"):
        read_curves(Path(__file__).parent / "data" / "fmt-jpk-fd_spot3-0192.jpk-force", lazy="no")
