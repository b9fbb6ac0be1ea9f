"""``afm-ehd forcelaw``: curves in, static force laws out -- the same laws as the Python API, files that round-trip,
one line per failed curve, exit 1 unless --keep-going, bad input exit 2 before any work."""
import json
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from afm_ehd.analysis.forcecurves import DragModel, StaticForceLaw, preprocess, remove_drag, static_law
from afm_ehd.cli.main import main
from afm_ehd.io import read_curves, read_force_laws, write_force_laws

ROOT = Path(__file__).resolve().parent.parent
SET = ROOT / "example_data" / "force_curves"
SINGLE = ROOT / "example_data" / "synthetic_dlvo_curve.h5"
DATA = ROOT / "tests" / "data"
sys.path.insert(0, str(ROOT / "tests"))
from reference_curves import Truth  # noqa: E402


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def error_lines(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("afm-ehd: ") and "Traceback" not in line for line in err), err
    return err


def test_help_shows_an_example(capsys):
    assert main(["forcelaw", "--help"]) == 0
    out = capsys.readouterr().out
    assert "examples:\n  afm-ehd forcelaw example_data/force_curves" in out
    for option in ("--degree", "--contact", "--viscosity", "--gap-offset", "--segment", "--keep-going"):
        assert option in out


def test_example_set_gives_the_laws_of_the_python_api(here, capsys):
    assert main(["forcelaw", str(SET), "-o", "laws.h5", "--gap-offset", "1e-9", "--csv", "--plot"]) == 0
    out = capsys.readouterr().out
    assert "6 force laws from 3 curves written to laws.h5" in out
    laws, settings, sources = read_force_laws(here / "laws.h5", with_info=True)
    files = sorted(p for p in SET.iterdir() if p.suffix in (".h5", ".csv"))
    assert [s["file"] for s in sources] == [str(p) for p in files for _ in (0, 1)]
    assert [law.segment for law in laws] == ["approach", "retract"] * 3
    assert settings["gap_offset"] == 1e-9 and settings["degree"] == 1 and settings["contact"] == "constant_compliance"
    model = DragModel(1e-3, gap_offset=1e-9)
    for i, path in enumerate(files):
        curve = remove_drag(preprocess(read_curves(path)[0]), model)
        for j, seg in enumerate(("approach", "retract")):
            direct, got = static_law(curve, seg), laws[2 * i + j]
            for name in ("separation", "force", "force_se", "random_se", "systematic"):
                np.testing.assert_array_equal(getattr(got, name), getattr(direct, name), err_msg=name)
            assert (got.curve, got.excluded, got.radius, got.zero) == (direct.curve, direct.excluded, direct.radius,
                                                                       direct.zero)
    table = pd.read_csv(here / "laws.csv")
    assert list(table.columns) == ["file", "curve", "segment", "separation", "force", "force_se", "energy",
                                   "energy_se"]
    assert len(table) == sum(len(law) for law in laws)
    np.testing.assert_array_equal(table.force.to_numpy(), np.concatenate([law.force for law in laws]))
    assert (here / "laws.png").stat().st_size > 10_000


def test_example_set_laws_match_the_truth_within_their_errors(here):
    """The laws the command writes carry honest errors: the independent model's force within 2 SE at most points."""
    assert main(["forcelaw", str(SET), "-o", "laws.h5", "--gap-offset", "1e-9", "-q"]) == 0
    truth = json.loads((SET / "truth.json").read_text())
    assert {c["truth"]["speed"] for c in truth["curves"]} == {2e-6, 5e-6, 20e-6}
    base = Truth()
    for law in read_force_laws(here / "laws.h5"):
        m = (law.separation > 3e-9) & (law.separation < 100e-9)
        # the zero of separation sits on the hard core, 1 nm from the no-slip planes of the model
        z = (law.force[m] - base.static_force(law.separation[m] + base.core)) / law.force_se[m]
        assert m.sum() > 150
        assert np.mean(np.abs(z) < 2) > 0.75, (law.curve, law.segment)


def test_writer_round_trips_exactly(here):
    rng = np.random.default_rng(1)
    # random values at SI scales (separations to 100 nm, forces to 1 nN): a law over 1 m draws a UnitWarning
    a = StaticForceLaw(1e-7 * rng.random(5), 1e-9 * rng.random(5), 1e-11 * rng.random(5), "approach", 2.5e-6, 3.5,
                       1e-10, "given", 4, "x[0]", 1e-11 * rng.random(5), 1e-11 * rng.random((5, 3)))
    b = StaticForceLaw(1e-7 * rng.random(3), 1e-9 * rng.random(3), 1e-11 * rng.random(3), "binned", 1e-5, curve="y[2]")
    write_force_laws([a, b], here / "l.h5", settings={"note": "test"}, sources=[{"file": "a"}, {"file": "b"}])
    back, settings, sources = read_force_laws(here / "l.h5", with_info=True)
    assert settings == {"note": "test"} and sources == [{"file": "a"}, {"file": "b"}]
    for orig, got in zip([a, b], back):
        for name in ("segment", "radius", "correlation_length", "separation_se", "zero", "excluded", "curve"):
            assert getattr(got, name) == getattr(orig, name)
        for name in ("separation", "force", "force_se", "random_se", "systematic"):
            if getattr(orig, name) is None:
                assert getattr(got, name) is None
            else:
                np.testing.assert_array_equal(getattr(got, name), getattr(orig, name))
    with pytest.raises(FileExistsError):
        write_force_laws([a], here / "l.h5")
    with pytest.raises(ValueError, match="not a force-law file"):
        read_force_laws(SINGLE)


def test_real_instrument_files(here, capsys):
    """The real files: each failure is one line naming its curve and the option that would help."""
    pytest.importorskip("afmformats")
    assert main(["forcelaw", str(DATA), "-o", "laws.h5"]) == 1
    err = error_lines(capsys)
    # summary; 2 files without calibration; 4 + 1 force-distance JPK curves, 2 with a dwell, the 16 of the
    # microrheology map; the .ibw; the NanoScope
    assert len(err) == 1 + 2 + 4 + 1 + 2 + 16 + 1 + 1
    assert sum("ContactPointError" in line and "jpk" in line and "--contact free" in line for line in err) == 23
    assert sum("spring_constant/sensitivity" in line and "--spring-constant" in line for line in err) == 2
    assert sum("ContactPointError" in line and "nanoscope" in line and "--contact free" in line for line in err) == 1
    assert err[-1] == "afm-ehd: 2 of 9 files unreadable, 25 of 25 curves failed; nothing written"
    assert not (here / "laws.h5").exists()

    argv = ["forcelaw", str(DATA), "-o", "laws.h5", "--contact", "free", "--radius", "5e-6",
            "--spring-constant", "0.05", "--sensitivity", "50e-9"]
    assert main(argv) == 1  # the three files without a time column cannot have their drag removed
    err = error_lines(capsys)
    assert sum("has no time column" in line for line in err) == 3 and not (here / "laws.h5").exists()
    # the stress-relaxation file's constant-height lead-in (part of its approach) is sampled 8 x slower
    assert sum("sr_cell1" in line and "not evenly spaced" in line for line in err) == 1
    assert main(argv + ["--keep-going"]) == 0
    captured = capsys.readouterr()
    # the map's curves too: their modulations, each sampled at its own rate, no longer stop the drag removal
    assert "46 force laws from 23 curves (4 of 27 curves failed: left out) written to laws.h5" in captured.out
    laws = read_force_laws(here / "laws.h5")
    assert {law.curve.split("[")[0] for law in laws} == {"fmt-jpk-fd_spot3-0192.jpk-force",
                                                        "pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map",
                                                        "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data",
                                                        "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force",
                                                        "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm"}
    for law in laws:
        assert law.zero.startswith("free") and law.radius == 5e-6
        assert np.all(np.isfinite(law.force)) and np.all(law.force_se > 0)


def test_missing_probe_radius_names_the_option(here, capsys):
    pytest.importorskip("afmformats")
    assert main(["forcelaw", str(DATA / "fmt-jpk-fd_spot3-0192.jpk-force"), "--contact", "free"]) == 1
    err = error_lines(capsys)
    assert "probe_radius" in err[0] and "[command line: --radius [m]]" in err[0]


def test_segment_and_options_reach_the_analysis(here, capsys):
    assert main(["forcelaw", str(SINGLE), "-o", "a.h5", "--segment", "approach", "--degree", "2", "--far", "0.4",
                 "--viscosity", "1.1e-3", "--viscosity-rel-se", "0.02", "--min-separation", "2e-9", "-q"]) == 0
    (law,) = read_force_laws(here / "a.h5")
    curve = remove_drag(preprocess(read_curves(SINGLE)[0], degree=2, far=0.4),
                        DragModel(1.1e-3, viscosity_rel_se=0.02, min_separation=2e-9))
    np.testing.assert_array_equal(law.force_se, static_law(curve, "approach").force_se)
    assert law.segment == "approach" and law.separation.min() >= 2e-9


@pytest.mark.parametrize("argv, says", [
    (["nothere.h5"], "nothere.h5 does not exist"),
    (["notes.txt2"], "unknown force-curve file type '.txt2'"),
    (["empty"], "the folder holds no force-curve file"),
    ([str(SINGLE), "--contact", "soft"], "--contact 'soft': give constant_compliance, free"),
    ([str(SINGLE), "--viscosity", "-1"], "--viscosity must be a finite number > 0, got -1"),
    ([str(SINGLE), "--far", "1.5"], "--far must be a fraction in (0, 1), got 1.5"),
    ([str(SINGLE), "-o", "laws.csv"], "-o laws.csv: unknown file type '.csv'; use .h5"),
    ([str(SINGLE), "-o", "old.h5"], "old.h5 already exists; pass --overwrite"),
    ([str(SINGLE), "--plot", "x.txt"], "'.txt' is not a figure file type"),
])
def test_bad_input_exits_2_before_any_work(argv, says, here, capsys):
    (here / "notes.txt2").write_text("x")
    (here / "empty").mkdir()
    (here / "old.h5").write_bytes(b"old")
    assert main(["forcelaw"] + argv) == 2
    err = error_lines(capsys)
    assert len(err) == 1 and says in err[0], err
    assert (here / "old.h5").read_bytes() == b"old"
    assert sorted(p.name for p in here.iterdir()) == ["empty", "notes.txt2", "old.h5"]


def test_a_failed_curve_among_good_ones(here, capsys):
    """A curve that cannot be processed: exit 1 and nothing written; --keep-going writes the others, exit 0."""
    bad = here / "flat.h5"
    curve = read_curves(SINGLE)[0]
    from afm_ehd.io import write_curves

    from afm_ehd.measurements import ForceCurve

    # the same curve without its time column: its drag cannot be removed
    raw = {k: curve[k] for k in ("base_height", "deflection_voltage", "segment")}
    write_curves([ForceCurve(raw, curve.metadata)], bad)
    assert main(["forcelaw", str(SINGLE), str(bad), "-o", "laws.h5"]) == 1
    err = error_lines(capsys)
    assert len(err) == 2 and "synthetic-0[0]" in err[0] and "no time column" in err[0]
    assert err[0].endswith(f"(file {bad})")
    assert not (here / "laws.h5").exists()
    assert main(["forcelaw", str(SINGLE), str(bad), "-o", "laws.h5", "--keep-going"]) == 0
    assert len(read_force_laws(here / "laws.h5")) == 2
    assert "(1 of 2 curves failed: left out)" in capsys.readouterr().out


def test_progress_bar_only_when_asked_or_on_a_terminal(here, capsys):
    assert main(["forcelaw", str(SET), "--progress"]) == 0
    assert "forcelaw:" in capsys.readouterr().err  # tqdm's bar over the files
    assert main(["forcelaw", str(SET), "-q"]) == 0  # stderr is not a terminal here
    assert capsys.readouterr().err == ""
