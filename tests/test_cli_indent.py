"""``afm-ehd indent``: the Python API's numbers in a table, errors per file and curve, bad arguments exit 2."""
import warnings
from pathlib import Path

import pandas as pd
import pytest

pytest.importorskip("afmformats")

from afm_ehd.analysis.indentation import fit_indentation  # noqa: E402
from afm_ehd.cli.main import main  # noqa: E402
from afm_ehd.io import read_curves  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
SPOT = DATA / "fmt-jpk-fd_spot3-0192.jpk-force"
NTMDT = DATA / "fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51.txt"


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_help_shows_an_example(capsys):
    assert main(["indent", "--help"]) == 0
    out = capsys.readouterr().out
    assert "afm-ehd indent tests/data/fmt-jpk-fd_spot3-0192.jpk-force --radius 10e-6" in out


def test_table_matches_the_api_and_a_bad_file_is_a_row(here, capsys):
    bad = here / "broken.jpk-force"
    bad.write_bytes(b"not a jpk file")
    assert main(["indent", str(SPOT), str(NTMDT), str(bad), "--radius", "10e-6", "-o", "moduli.csv",
                 "--plot"]) == 0
    captured = capsys.readouterr()
    assert "1 of 3 curves fitted (hertz); table written to moduli.csv" in captured.out
    assert (here / "moduli.png").exists()
    err = captured.err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("afm-ehd: ") for line in err), err
    assert "--spring-constant [N/m] and --sensitivity [m/V]" in err[0]
    table = pd.read_csv(here / "moduli.csv", keep_default_na=False)
    assert list(table["error"] == "") == [True, False, False]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = fit_indentation(read_curves(SPOT)[0], radius=10e-6)
    assert float(table["E"][0]) == pytest.approx(direct.values["E"], rel=1e-12)
    assert float(table["contact_point_se"][0]) == pytest.approx(direct.stderr["contact_point"], rel=1e-12)


def test_no_curve_fitted_exits_1_and_existing_output_is_kept(here, capsys):
    (here / "t.csv").write_text("keep")
    assert main(["indent", str(NTMDT), "--radius", "10e-6", "-o", "t.csv"]) == 2  # exists: refused before work
    assert (here / "t.csv").read_text() == "keep"
    assert main(["indent", str(NTMDT), "--radius", "10e-6"]) == 1


@pytest.mark.parametrize("args,message", [
    (["--radius", "2.5"], "--radius: radius = 2.5 m is outside the plausible 1e-08 to 0.1 m"),
    (["--radius=-1e-6"], "--radius must be a finite number > 0, got -1e-06"),
    (["--radius", "1e-5", "--fit-range=-1e-6,-1e-7"], "--fit-range -1e-06 -1e-07 holds no indentation"),
    (["--radius", "1e-5", "--fit-range=-1e-6"], "--fit-range '-1e-6': give MIN,MAX in m"),
    (["--radius", "1e-5", "--nu", "0.7"], "--nu must lie in (-1, 0.5]"),
])
def test_bad_arguments_exit_2_naming_the_value(here, capsys, args, message):
    assert main(["indent", str(SPOT), *args]) == 2
    assert message in capsys.readouterr().err


def test_quiet_and_debug_after_the_subcommand(here, capsys):
    # --quiet / --debug work after 'indent' as after every other subcommand (not only before it)
    assert main(["indent", str(NTMDT), "--radius", "10e-6", "-q", "--debug"]) == 1
    assert "unrecognized arguments" not in capsys.readouterr().err


# -- afm-ehd fit on instrument files (issue 24): --model indentation delegates to fit_indentation --------------------
def test_fit_of_an_instrument_file_is_fit_indentation(here, capsys):
    from afm_ehd.analysis.fitting import load_fit

    # no --model: an instrument file (not .csv / .h5) is an indentation fit
    assert main(["fit", str(SPOT), "--radius", "10e-6", "-o", "r.json", "--plot"]) == 0
    assert (here / "r.png").exists()
    params = load_fit(here / "r.json")["params"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = fit_indentation(read_curves(SPOT)[0], radius=10e-6)
    for name in ("E", "contact_point", "baseline"):
        assert params[name].value == pytest.approx(direct.values[name], rel=1e-12)
        assert params[name].stderr == pytest.approx(direct.stderr[name], rel=1e-9)
    # a parameter file fixes nu at 0.3: E* = E / (1 - nu^2) is what the curve fixes, so E scales by 0.91 / 0.75
    # (to 0.01 SE: the fit starts from E = 1e4 Pa instead of the linear guess and stops a little elsewhere)
    (here / "p.toml").write_text('schema = "afm_ehd.parameters"\nversion = 1\n[parameters.nu]\nvalue = 0.3\n'
                                 'vary = false\n[parameters.E]\nvalue = 1e4\nmin = 1\n')
    assert main(["fit", str(SPOT), "--model", "indentation", "--radius", "10e-6", "--params", "p.toml",
                 "-o", "r3.txt"]) == 0
    report = (here / "r3.txt").read_text()
    assert "--model indentation --indentation-law hertz" in report and "nu:             0.3 (fixed)" in report
    E3 = float(report.split("E:")[1].split()[0])
    assert E3 == pytest.approx(direct.values["E"] * 0.91 / 0.75, abs=0.01 * direct.stderr["E"] * 0.91 / 0.75)


@pytest.mark.parametrize("args,message", [
    (["--wall", "layer"], "--wall is not an option of --model indentation"),
    (["--radius", "10"], "--radius: radius = 10 m is outside the plausible"),
    (["--curve-index", "3"], "--curve-index 3: "),
    (["--spring-constant", "-1"], "--spring-constant must be a finite number > 0, got -1"),
])
def test_fit_indentation_bad_arguments_exit_2(here, capsys, args, message):
    argv = ["fit", str(SPOT), "--model", "indentation", *args]
    if "--radius" not in args:
        argv += ["--radius", "10e-6"]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_fit_indentation_calibration_and_unknown_parameter(here, capsys):
    assert main(["fit", str(NTMDT), "--radius", "10e-6"]) == 2
    assert "--spring-constant [N/m] and --sensitivity [m/V]" in capsys.readouterr().err
    (here / "p.toml").write_text('schema = "afm_ehd.parameters"\nversion = 1\n[parameters.L]\nvalue = 1e-6\n')
    assert main(["fit", str(SPOT), "--radius", "10e-6", "--params", "p.toml"]) == 2
    assert "'L' is not a parameter of the indentation model" in capsys.readouterr().err


def test_map_plot_of_a_qi_map(here, capsys):
    qi = DATA / "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data"  # 4 curves at grid x = 0..3, y = 0
    assert main(["indent", str(qi), str(SPOT), "--radius", "10e-6", "-o", "q.csv", "--map-plot"]) == 0
    out = capsys.readouterr().out
    assert "map written to q_map.png" in out and (here / "q_map.png").stat().st_size > 10_000
    table = pd.read_csv(here / "q.csv", keep_default_na=False)
    assert [float(v) for v in table["ix"][:4]] == [0, 1, 2, 3] and table["ix"][4] == ""  # the single curve: no cell


def test_checks_columns(here, capsys):
    assert main(["indent", str(SPOT), "--radius", "10e-6", "--checks", "-o", "c.csv"]) == 0
    row = pd.read_csv(here / "c.csv", keep_default_na=False).iloc[0]
    # spot3: the retract reads 1.32 x the approach's E (hysteresis), the shallow half 0.73 x with the contact point
    # 11 nm farther out (depth-dependent); docs/indentation.md
    assert float(row["retract_ratio"]) == pytest.approx(1.316, abs=2e-3)
    assert float(row["depth_ratio"]) == pytest.approx(0.735, abs=2e-3)
    assert row["flags"] == "depth-dependent; hysteresis"


def test_exact_layer_from_the_command_line_is_the_api_fit(here, capsys):
    assert main(["indent", str(SPOT), "--radius", "10e-6", "--model", "exact_layer", "--thickness", "1e-6",
                 "-o", "l.csv"]) == 0
    row = pd.read_csv(here / "l.csv", keep_default_na=False).iloc[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = fit_indentation(read_curves(SPOT)[0], "exact_layer", radius=10e-6, thickness=1e-6)
    assert float(row["E"]) == pytest.approx(direct.values["E"], rel=1e-12)
    assert main(["indent", str(SPOT), "--radius", "10e-6", "--model", "exact_layer"]) == 2  # before any work
    assert "--model exact_layer needs --thickness [m]" in capsys.readouterr().err
