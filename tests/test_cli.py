"""The ``afm-ehd`` command: subcommands, exit status, one-line errors, outputs checked before the run."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.cli import _common
from afm_ehd.cli.main import main
from afm_ehd.io.scene_toml import read_scene, scene_from_toml, write_scene

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "example_data" / "scenes"
RECORDING = ROOT / "example_data" / "small_oscillation.csv"
FAST = ["--preset", "fast", "--cycles", "0.1"]  # the default job, cheaply


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def rigid_scene(here):
    scene = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 20e-9, 100.0, cycles=2),
                     (ae.VanDerWaals(1e-20),))
    write_scene(scene, here / "rigid.toml")
    return scene


def one_line_error(capsys, *must):
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert err.startswith("afm-ehd: "), err
    for text in must:
        assert text in err, err
    return err


# -- help and exit status ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["describe", "--help"], ["modulus", "--help"],
                                  ["linear-response", "--help"]])
def test_help_shows_an_example(argv, capsys):
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "examples:\n  afm-ehd" in out


def test_usage_errors_exit_2(capsys):
    assert main(["nonsense"]) == 2
    assert main(["simulate", "--tolerance"]) == 2
    assert main(["modulus"]) == 2  # RECORDING is required
    assert "usage:" in capsys.readouterr().err


def test_version(capsys):
    assert main(["--version"]) == 0
    assert ae.__version__ in capsys.readouterr().out


# -- the default job (issue 17 item 11) ---------------------------------------------------------------------------
def test_png_of_wrong_type_is_refused_before_the_run(here, capsys):
    assert main(["--png", "foo.txt"]) == 2
    one_line_error(capsys, "--png foo.txt", "'.txt' is not a figure file type", "png")
    assert capsys.readouterr().out == ""  # nothing ran: not even the description
    assert not list(here.iterdir())


def test_png_directory_gets_the_default_name_and_says_so(here, capsys):
    (here / "figs").mkdir()
    assert main(FAST + ["-q", "--png", "figs"]) == 0
    out = capsys.readouterr().out
    target = Path("figs") / "afm_ehd_default.png"
    assert (here / target).stat().st_size > 10_000
    assert f"panels written to {target}\n" in out
    assert not (here / "figs.png").exists()


def test_existing_output_needs_overwrite(here, capsys):
    (here / "run.h5").write_bytes(b"old")
    assert main(FAST + ["--output", "run.h5"]) == 2
    one_line_error(capsys, "run.h5 already exists", "--overwrite")
    assert (here / "run.h5").read_bytes() == b"old"
    assert main(FAST + ["-q", "--output", "run.h5", "--overwrite"]) == 0
    assert len(ae.read_result(here / "run.h5")) > 10
    assert "result written to run.h5" in capsys.readouterr().out


def test_output_csv_writes_csv_not_hdf5(here, capsys):
    assert main(FAST + ["-q", "--output", "cli.csv"]) == 0
    raw = (here / "cli.csv").read_bytes()
    assert not raw.startswith(b"\x89HDF")
    df = pd.read_csv(here / "cli.csv")
    assert list(df.columns[:5]) == ["time", "apex_height", "gap", "deflection", "force"]
    assert "time series written to cli.csv" in capsys.readouterr().out


def test_output_of_unknown_type_is_refused(here, capsys):
    assert main(["--output", "run.txt"]) == 2
    one_line_error(capsys, "unknown file type '.txt'", ".h5", ".csv")


# -- simulate ---------------------------------------------------------------------------------------------------
def test_simulate_scene_file_writes_what_was_asked(rigid_scene, here, capsys):
    assert main(["simulate", "rigid.toml", "-o", "run.h5", "--csv", "--plot", "--samples", "50"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Scene: sphere R = 1e-05 m")
    result = ae.read_result(here / "run.h5")
    assert result.scene == rigid_scene
    assert len(result) == 2 * 50 + 1  # samples per cycle, both ends included
    np.testing.assert_array_equal(pd.read_csv(here / "run.csv")["force"], result.force)
    assert (here / "run.png").stat().st_size > 10_000
    for line in ("result written to run.h5", "time series written to run.csv", "panels written to run.png"):
        assert line in out


def test_simulate_a_result_file_reruns_its_scene(rigid_scene, here, capsys):
    assert main(["simulate", "rigid.toml", "-o", "a.h5", "-q"]) == 0
    assert main(["simulate", "a.h5", "-o", "b.h5", "-q"]) == 0
    np.testing.assert_array_equal(ae.read_result(here / "a.h5").force, ae.read_result(here / "b.h5").force)


def test_bad_scene_file_is_one_line_naming_file_and_key(here, capsys):
    text = (SCENES / "representative.toml").read_text().replace("mean_gap  = 5e-08", 'mean_gap = "50 nm"')
    (here / "bad.toml").write_text(text)
    assert main(["simulate", "bad.toml"]) == 2
    one_line_error(capsys, "bad.toml: motion.mean_gap:", "'50 nm'", "mean_gap = 5e-08")
    assert main(["simulate", "missing.toml"]) == 2
    one_line_error(capsys, "missing.toml does not exist")


def test_debug_shows_the_traceback(here):
    with pytest.raises(Exception, match="missing.toml does not exist"):
        main(["simulate", "missing.toml", "--debug"])


def test_outside_model_exits_1_with_its_name(rigid_scene, monkeypatch, capsys):
    from afm_ehd.solvers import time_domain

    def snap(*args, **kwargs):
        raise ae.SnapInError("attraction runs away at t = 0.1 s", time=0.1, gap=1e-9, partial=None)

    monkeypatch.setattr(time_domain, "simulate", snap)
    assert main(["simulate", "rigid.toml", "-q"]) == 1
    one_line_error(capsys, "SnapInError", "attraction runs away")


def test_tolerance_out_of_range(rigid_scene, capsys):
    assert main(["simulate", "rigid.toml", "--tolerance", "1"]) == 2
    one_line_error(capsys, "--tolerance must be in [1e-06, 0.1], got 1")


def test_cycles_needs_an_oscillation(here, capsys):
    assert main(["simulate", str(SCENES / "approach_strong_coupling.toml"), "--cycles", "2"]) == 2
    one_line_error(capsys, "--cycles applies to an oscillation")


# -- describe ---------------------------------------------------------------------------------------------------
def test_describe_files_and_toml(capsys):
    assert main(["describe", str(SCENES / "representative.toml"), str(SCENES / "one_way_limit.toml")]) == 0
    out = capsys.readouterr().out
    assert out.count("Scene: sphere") == 2 and out.count("elastic coupling: two-way") == 2
    assert main(["describe", "--toml"]) == 0
    from afm_ehd.defaults import representative_scene

    assert scene_from_toml(capsys.readouterr().out) == representative_scene()


# -- modulus ----------------------------------------------------------------------------------------------------
def test_modulus_table_from_files_and_folders(here, capsys):
    folder = here / "recs"
    folder.mkdir()
    rec = pd.read_csv(RECORDING)
    rec.to_csv(folder / "a.csv", index=False)
    rec.assign(force=2 * rec.force).to_csv(folder / "b.csv", index=False)
    (folder / "notes.txt").write_text("not a recording")
    assert main(["modulus", "recs", str(RECORDING), "-o", "table.csv", "--plot", "--frequency", "1e3",
                 "--discard-transient"]) == 0
    table = pd.read_csv(here / "table.csv")
    assert list(table.file) == [str(Path("recs") / "a.csv"), str(Path("recs") / "b.csv"), str(RECORDING)]
    direct = complex_modulus(rec, frequency=1e3, discard_transient=True)
    assert table.G_storage[0] == pytest.approx(direct.G_storage, rel=1e-12)
    assert table.G_loss[1] == pytest.approx(2 * direct.G_loss, rel=1e-9)
    assert (here / "table.png").stat().st_size > 10_000
    assert "3 recordings" in capsys.readouterr().out


def test_modulus_of_a_result_file_uses_its_frequency(rigid_scene, here, capsys):
    assert main(["simulate", "rigid.toml", "-o", "run.h5", "-q", "--samples", "100"]) == 0
    capsys.readouterr()
    assert main(["modulus", "run.h5"]) == 0
    out = capsys.readouterr().out
    G_loss = float(out.splitlines()[1].split()[5])
    R, mu, D, f = 1e-5, 1e-3, 50e-9, 100.0  # the rigid wall's G'' = 6 pi mu R^2 omega / D (vdW adds only to G')
    assert G_loss == pytest.approx(6 * np.pi * mu * R**2 * 2 * np.pi * f / D, rel=0.05)


@pytest.mark.parametrize("argv, says", [
    (["modulus", "nothere.csv"], "nothere.csv does not exist"),
    (["modulus", "notes.txt"], "unknown recording type '.txt'"),
    (["modulus", "empty"], "the folder holds no recording"),
    (["modulus", str(RECORDING), "-o", "t.xlsx"], "unknown file type '.xlsx'"),
    (["modulus", str(RECORDING), "--columns", "t"], "name=column pairs"),
])
def test_modulus_bad_input(argv, says, here, capsys):
    (here / "notes.txt").write_text("x")
    (here / "empty").mkdir()
    assert main(argv) == 2
    one_line_error(capsys, says)


def test_modulus_bad_recording_names_it(here, capsys):
    pd.DataFrame({"t": [0, 1, 2], "z": [1, 2, 3]}).to_csv(here / "odd.csv", index=False)
    assert main(["modulus", "odd.csv"]) == 2
    one_line_error(capsys, "odd.csv", "lacks columns")


# -- linear-response --------------------------------------------------------------------------------------------
def test_linear_response_table(here, capsys):
    scene = SCENES / "high_frequency.toml"
    assert main(["linear-response", str(scene), "--gaps", "5e-9:50e-9:3", "--frequencies", "100,1e3",
                 "-o", "lr.csv", "--plot"]) == 0
    table = pd.read_csv(here / "lr.csv")
    s = read_scene(scene)
    ref = ae.linear_response(s.probe, s.fluid, s.wall, np.geomspace(5e-9, 50e-9, 3), [100.0, 1e3])
    np.testing.assert_allclose(table.G_storage, ref.G_storage, rtol=1e-12)
    np.testing.assert_allclose(table.G_loss, ref.G_loss, rtol=1e-12)
    assert (here / "lr.png").stat().st_size > 10_000


def test_linear_response_prints_without_output(capsys):
    assert main(["linear-response", str(SCENES / "high_frequency.toml"), "-q"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["gap", "frequency", "G_storage", "G_loss", "G_loss_rigid"] and len(lines) == 2


@pytest.mark.parametrize("extra, says", [
    (["--gaps", "5 nm"], "'start:stop:n'"),
    (["--gaps=-1e-9"], "> 0 m"),
    (["--frequencies", "1:10"], "'start:stop:n'"),
])
def test_linear_response_bad_lists(extra, says, capsys):
    assert main(["linear-response", str(SCENES / "high_frequency.toml")] + extra) == 2
    one_line_error(capsys, says)


def test_linear_response_of_a_ramp_needs_frequencies(capsys):
    assert main(["linear-response", str(SCENES / "approach_strong_coupling.toml")]) == 2
    one_line_error(capsys, "give --frequencies")


# -- progress -------------------------------------------------------------------------------------------------------
def test_progress_only_for_a_terminal(monkeypatch):
    from types import SimpleNamespace

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert not _common.show_progress(SimpleNamespace(quiet=False, progress=False))
    assert _common.show_progress(SimpleNamespace(quiet=False, progress=True))
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert _common.show_progress(SimpleNamespace(quiet=False, progress=False))
    assert not _common.show_progress(SimpleNamespace(quiet=True, progress=True))


def test_float_lists():
    assert _common.float_list("--gaps", "1e-9, 2e-9", "m") == [1e-9, 2e-9]
    np.testing.assert_allclose(_common.float_list("--gaps", "1e-9:1e-7:3", "m"), [1e-9, 1e-8, 1e-7])


# -- the installed entry point ----------------------------------------------------------------------------------
def test_module_entry_point_in_a_subprocess(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    ok = subprocess.run([sys.executable, "-m", "afm_ehd", "describe", str(SCENES / "representative.toml")],
                        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert ok.returncode == 0 and ok.stdout.startswith("Scene: sphere R = 0.001 m"), ok.stderr
    bad = subprocess.run([sys.executable, "-m", "afm_ehd", "simulate", "nothere.toml"], capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip() == "afm-ehd: error: nothere.toml does not exist"


def test_third_party_deprecations_are_not_printed(monkeypatch, capsys):
    # mpmath's DeprecationWarnings (issued when its lazy modules are walked) reached the CLI's output
    import warnings

    import afm_ehd.cli.main as cli_main

    def dispatch(args):
        warnings.warn("the math2 module is deprecated", DeprecationWarning)
        warnings.warn("a pending one", PendingDeprecationWarning)
        warnings.warn("a user-facing one", UserWarning)
        return 0

    monkeypatch.setattr(cli_main, "_dispatch", dispatch)
    assert cli_main.main([]) == 0
    err = capsys.readouterr().err
    assert "a user-facing one" in err
    assert "deprecated" not in err and "pending" not in err
