"""Readers that never crash a batch: every error of a reader (afmformats' derive from BaseException) leaves
read_curves as the package's own, naming file, curve and segment; a batch and the CLI go past a bad file."""
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from afm_ehd.measurements import CurveDataError, ForceCurve, UnknownFormatError, UnsupportedSegmentError

pytest.importorskip("afmformats")

from afm_ehd.io import read_curves  # noqa: E402
from afm_ehd.io.afmformats_reader import MIN_SEGMENT_SAMPLES  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
GOOD = DATA / "fmt-jpk-fd_spot3-0192.jpk-force"
IGOR = DATA / "fmt-igor-fd_SiN_FD_plot.ibw"


def _rewrite(src, dst, change):
    """A copy of the ZIP archive ``src`` with ``change(name, data) -> [(name, data), ...]`` applied to each member."""
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
        for info in zi.infolist():
            for name, data in change(info.filename, zi.read(info.filename)):
                zo.writestr(name, data)


def modulation_file(dst):
    """The good JPK curve with a modulation segment between approach and retract (as JPK writes for microrheology)."""
    def change(name, data):
        if not name.startswith("segments/1/"):
            return [(name, data)]
        mod = data
        if name.endswith("segment-header.properties"):
            mod = data.replace(b"settings.style=retract", b"settings.style=modulation")
        return [(name, mod), (name.replace("segments/1/", "segments/2/"), data)]
    _rewrite(GOOD, dst, change)


def one_sample_file(dst):
    """The good JPK curve cut to a 1-sample approach segment (as aborted JPK curves are stored)."""
    def change(name, data):
        if name.startswith("segments/0/"):
            if name.endswith(".dat"):
                data = data[:2]   # one 16-bit sample per channel
            elif name.endswith("segment-header.properties"):
                data = re.sub(rb"num-points=\d+", b"num-points=1", data)
        return [(name, data)]
    _rewrite(GOOD, dst, change)


@pytest.fixture
def folder(tmp_path):
    """good files plus an empty, two truncated, an unsupported (modulation), a 1-sample and a foreign file."""
    d = tmp_path / "curves"
    d.mkdir()
    shutil.copy(GOOD, d / "a_good.jpk-force")
    shutil.copy(DATA / "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", d / "b_good.jpk-qi-data")
    (d / "empty.jpk-force").write_bytes(b"")
    (d / "trunc.jpk-force").write_bytes(GOOD.read_bytes()[:8000])
    (d / "trunc.ibw").write_bytes(IGOR.read_bytes()[:20000])
    modulation_file(d / "modulation.jpk-force")
    one_sample_file(d / "one.jpk-force")
    (d / "junk.csv").write_text("hello,world\n1,2\n")
    return d


BAD = {"empty.jpk-force": (CurveDataError, "empty"), "trunc.jpk-force": (CurveDataError, "not a complete ZIP"),
       "trunc.ibw": (CurveDataError, "truncated"), "modulation.jpk-force": (UnsupportedSegmentError, "modulation"),
       "one.jpk-force": (CurveDataError, "holds 1 sample"), "junk.csv": (UnknownFormatError, "no force-curve format")}


def test_every_bad_file_is_one_of_our_errors_naming_file_curve_and_segment(folder):
    for name, (cls, words) in BAD.items():
        with pytest.raises(cls) as info:
            read_curves(folder / name)
        exc = info.value
        assert type(exc) is cls, (name, type(exc))
        assert isinstance(exc, ValueError)   # so `except ValueError` and `except Exception` catch it
        text = str(exc)
        assert words in text and name in text and "\n" not in text and len(text) < 400, text
        if cls is not UnknownFormatError:
            assert exc.path == str(folder / name)
    seg = pytest.raises(UnsupportedSegmentError, read_curves, folder / "modulation.jpk-force").value
    assert seg.segment == "1 (modulation)" and seg.curve == "modulation.jpk-force[0]" and seg.field == "segment"
    short = pytest.raises(CurveDataError, read_curves, folder / "one.jpk-force").value
    assert short.segment == "approach" and short.curve == "one.jpk-force[0]"
    assert f"fewer than the {MIN_SEGMENT_SAMPLES}" in str(short)
    # the good files still read, the same as before
    assert len(read_curves(folder / "a_good.jpk-force")) == 1 and len(read_curves(folder / "b_good.jpk-qi-data")) == 4


def test_afmformats_errors_deriving_from_baseexception_are_translated(tmp_path, monkeypatch):
    import afmformats

    from afm_ehd.io import afmformats_reader

    path = tmp_path / "x.jpk-force"
    shutil.copy(GOOD, path)
    for exc, cls, field in ((afmformats.errors.DataFileBrokenError("broken"), CurveDataError, "file"),
                            (afmformats.errors.FileFormatMetaDataError("meta"), CurveDataError, "file"),
                            (afmformats.errors.InvalidFileFormatError("no"), UnknownFormatError, None),
                            (afmformats.errors.MissingMetaDataError(["spring constant"], "k"), CurveDataError,
                             "spring_constant/sensitivity"),
                            (KeyError("channel"), CurveDataError, "file")):
        assert not isinstance(exc, Exception) or isinstance(exc, KeyError)

        def boom(*a, exc=exc, **k):
            raise exc
        monkeypatch.setattr(afmformats, "load_data", boom)
        with pytest.raises(cls) as info:
            afmformats_reader.read_afmformats(path)
        assert getattr(info.value, "field", None) == field
        assert "x.jpk-force" in str(info.value)
    # interrupts are not a file's failure
    monkeypatch.setattr(afmformats, "load_data", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        afmformats_reader.read_afmformats(path)


def test_curve_checks_name_the_segment():
    n = 40
    z = np.concatenate([np.linspace(2e-6, 1e-6, n), np.linspace(1e-6, 2e-6, n)])
    seg = np.repeat([0, 2], n)
    d = np.zeros(2 * n)
    d[n + 5] = np.nan
    with pytest.raises(CurveDataError) as info:
        ForceCurve({"segment": seg, "base_height": z, "deflection": d})
    assert info.value.segment == "retract" and "(nan)" in str(info.value)
    with pytest.raises(CurveDataError) as info:
        ForceCurve({"segment": seg, "base_height": 3e-6 - z, "deflection": np.zeros(2 * n)})
    assert info.value.segment == "approach" and "wrong way" in str(info.value)
    assert "np.float64" not in str(info.value)   # plain numbers in messages


def test_own_layouts_damaged_or_foreign(tmp_path):
    from afm_ehd.io import write_curves, write_force_laws
    from afm_ehd.measurements import StaticForceLaw

    curves = read_curves(GOOD)
    write_curves(curves, tmp_path / "c.h5")
    (tmp_path / "t.h5").write_bytes((tmp_path / "c.h5").read_bytes()[:3000])
    with pytest.raises(CurveDataError, match="ChecksumError: .*t.h5 is damaged: its content does not match the SHA-256"):
        read_curves(tmp_path / "t.h5")            # the user block's SHA-256, before HDF5 is let near the file
    (tmp_path / "t.h5").write_bytes((tmp_path / "c.h5").read_bytes()[512:3000])  # no user block: HDF5's own
    with pytest.raises(CurveDataError, match="not a readable HDF5 file"):
        read_curves(tmp_path / "t.h5")
    (tmp_path / "e.h5").write_bytes(b"")
    with pytest.raises(CurveDataError, match="empty"):
        read_curves(tmp_path / "e.h5")
    law = StaticForceLaw(np.array([1e-9, 2e-9]), np.array([1e-10, 5e-11]), np.array([1e-12, 1e-12]), "approach",
                         2.5e-6, 0.0, 0.0, "free", 0, "c")
    write_force_laws([law], tmp_path / "laws.h5")
    with pytest.raises(UnknownFormatError, match="force-law file"):
        read_curves(tmp_path / "laws.h5")


def test_batch_over_a_folder_goes_past_every_bad_file(folder, tmp_path):
    from afm_ehd.analysis.forcecurves import DragModel
    from afm_ehd.batch import force_map_tasks, run_batch

    (folder / "b_good.jpk-qi-data").unlink()   # one good curve is enough here (and keeps the test short)
    tasks = force_map_tasks(folder, "force_law", drag=DragModel(1e-3, radius=2.5e-6), preprocess={"contact": "free"})
    assert len(tasks) == 1 + len(BAD)   # one task per good curve, one per unreadable file
    summary = run_batch(tasks, tmp_path / "b.h5", parallel=False, progress=False)
    assert (summary.ok, summary.failed) == (1, len(BAD))
    errors = {label: (etype, msg) for key, label, etype, msg in summary.failures}
    assert set(errors) == set(BAD)
    for name, (cls, words) in BAD.items():
        assert errors[name][0] == cls.__name__ and words in errors[name][1]


def test_cli_forcelaw_keep_going_writes_the_good_curves(folder, tmp_path, capsys):
    from afm_ehd.cli.main import main
    from afm_ehd.io import read_force_laws

    out = tmp_path / "laws.h5"
    argv = ["forcelaw", str(folder), "--contact", "free", "--radius", "2.5e-6", "-o", str(out), "-q"]
    assert main(argv) == 1   # without --keep-going: nothing written, exit 1
    err = capsys.readouterr().err.strip().splitlines()
    assert not out.exists()
    assert main(argv + ["--keep-going"]) == 0
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert all(line.startswith("afm-ehd: ") and "Traceback" not in line for line in err), err
    # one line per bad file, naming it
    for name in BAD:
        assert sum(name in line for line in err) == 1, (name, err)
    assert len(err) == len(BAD)
    assert "10 force laws from 5 curves (6 of 8 files unreadable: left out)" in captured.out
    laws = read_force_laws(out)
    assert len(laws) == 10 and all(len(law) > 0 for law in laws)


def test_cli_fit_refuses_a_bad_curve_file_in_one_line(folder, tmp_path, capsys):
    from afm_ehd.cli.main import main

    params = Path(__file__).resolve().parent.parent / "example_data" / "curve_params.toml"
    for name in ("trunc.h5", "empty.h5"):
        (tmp_path / name).write_bytes(b"" if name == "empty.h5" else b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
        assert main(["fit", str(tmp_path / name), "--params", str(params), "--radius", "1e-6"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0] and name in err[0], err


def test_force_curve_messages_print_plain_numbers():
    from afm_ehd.analysis.forcecurves import preprocess
    from afm_ehd.measurements import ForceMap
    from afm_ehd.measurements.force_law import StaticForceLaw

    curve = read_curves(GOOD)[0]
    for call, shown in ((lambda: preprocess(curve, far=np.float64(1.5)), "got 1.5"),
                        (lambda: preprocess(curve, contact=np.float64(np.nan)), "got nan"),
                        (lambda: ForceMap([curve], (np.int64(0), 1)), "got (0, 1)"),
                        (lambda: StaticForceLaw(np.array([1e-9, 2e-9]), np.array([1e-10, 5e-11]), np.array([1e-12, 1e-12]),
                                                "approach", 2.5e-6, 0.0, 0.0, "free", 0, "c").binned(np.float64(-1.0)),
                         "got -1.0")):
        with pytest.raises(ValueError) as info:
            call()
        assert shown in str(info.value) and "np." not in str(info.value), str(info.value)


def test_a_readers_own_typeerror_is_the_files_failure_unexpected_options_the_callers(monkeypatch):
    import dataclasses

    from afm_ehd.io import registry

    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        read_curves(IGOR, bogus=1)

    def broken(path, **options):
        raise TypeError("unsupported operand type(s)")
    monkeypatch.setitem(registry.CURVE_FORMATS, "afmformats",
                        dataclasses.replace(registry.CURVE_FORMATS["afmformats"], reader=broken))
    with pytest.raises(CurveDataError, match="cannot be read as afmformats .TypeError: unsupported operand"):
        read_curves(IGOR)


def test_cli_fit_names_a_damaged_or_foreign_h5_before_asking_its_kind(tmp_path, capsys):
    import h5py

    from afm_ehd.cli.main import main

    (tmp_path / "laws.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 3000)   # a force-law file cut short
    with h5py.File(tmp_path / "sim.h5", "w") as f:
        f.attrs["format"] = "afm_ehd.result"
    for name, words in (("laws.h5", "truncated or damaged"), ("sim.h5", "simulation result, not data to fit")):
        assert main(["fit", str(tmp_path / name), "--model", "force_law", "--radius", "2.5e-6"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0] and words in err[0], err


def test_a_jpk_archive_damaged_inside_a_compressed_header_is_our_error(tmp_path):
    """Issue 30's second pass: format detection decompresses the segment headers of a JPK archive, and a changed
    byte there escaped as zlib's raw ``error: Error -3 while decompressing data``."""
    src = DATA / "fmt-jpk-fd_spot3-0192.jpk-force"
    bad = tmp_path / "bad.jpk-force"
    data = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as zf:
        info = next(i for i in zf.infolist() if i.filename.startswith("segments/")
                    and i.filename.endswith("segment-header.properties") and i.compress_type == zipfile.ZIP_DEFLATED)
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)  # past the local header
    data[start:start + 8] = b"\xff" * 8                                               # an invalid deflate block
    bad.write_bytes(bytes(data))
    with pytest.raises(CurveDataError, match=r"bad\.jpk-force.*truncated or damaged"):
        read_curves(bad)
