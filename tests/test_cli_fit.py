"""``afm-ehd fit``: a G* table and a parameter file in, the fit of the Python API out; bad input exit 2 naming it."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from afm_ehd.analysis.fitting import GStarData, GStarModel, fit, load_fit
from afm_ehd.cli.fit import lmfit_parameters
from afm_ehd.cli.main import main
from afm_ehd.io.parameter_toml import read_parameters

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / "example_data" / "gstar_table.csv"
PARAMS = ROOT / "example_data" / "gstar_params.toml"
LAYER = ["--radius", "10e-6", "--wall", "layer"]


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def one_line_error(capsys, *must):
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err and err.startswith("afm-ehd: "), err
    for text in must:
        assert text in err, err
    return err


def _values(saved):
    params = saved["params"]
    return {k: p.value for k, p in params.items()}, {k: p.stderr for k, p in params.items()}


def test_help_shows_an_example(capsys):
    assert main(["fit", "--help"]) == 0
    out = capsys.readouterr().out
    assert "examples:\n  afm-ehd fit example_data/gstar_table.csv --params example_data/gstar_params.toml" in out


def test_fit_of_the_shipped_table_is_the_api_fit_and_finds_the_truth(here, capsys):
    assert main(["fit", str(TABLE), "--params", str(PARAMS), *LAYER, "-o", "report.txt", "--plot", "-q"]) == 0
    assert "report written to report.txt" in capsys.readouterr().out
    report = (here / "report.txt").read_text()
    assert report.startswith(f"# afm-ehd fit {TABLE} --params {PARAMS}\n# probe radius 1e-05 m, wall layer")
    for section in ("[[Fit Statistics]]", "[[Variables]]", "[[Correlations]]", "[[Identifiability]]"):
        assert section in report
    assert (here / "report.png").stat().st_size > 10_000

    assert main(["fit", str(TABLE), "--params", str(PARAMS), *LAYER, "-o", "fit.json", "-q"]) == 0
    saved = load_fit(here / "fit.json")
    # the same fit through the Python API, from the same file
    data = GStarData.from_frame(pd.read_csv(TABLE))
    model = GStarModel(radius=10e-6, wall="layer")
    direct = fit(data, lmfit_parameters(read_parameters(PARAMS), model, data, str(PARAMS)), model=model)
    values, stderr = _values(saved)
    for name in ("E", "nu", "offset"):
        assert values[name] == pytest.approx(direct.values[name], rel=1e-9), name
        assert f"{name}:" in report and f"{direct.values[name]:.6g}"[:5] in report
    assert values["L"] == 2e-6 and values["viscosity"] == 0.1  # held fixed, as the file says
    # the table's truth (example_data/make_gstar_table.py) within 3 standard errors
    for name, truth in (("E", 0.5e6), ("nu", 0.4), ("offset", 1.5e-9)):
        assert abs(values[name] - truth) < 3 * stderr[name], (name, values[name], stderr[name])


def test_a_table_with_the_old_err_columns_still_fits(here, capsys):
    # tables written before issue 32 call the standard errors G_storage_err, G_loss_err: read under the new names,
    # with one line on stderr naming the file and the names to use
    pd.read_csv(TABLE).rename(columns={"G_storage_se": "G_storage_err", "G_loss_se": "G_loss_err"}).to_csv(
        here / "old.csv", index=False, float_format="%.10g")
    assert main(["fit", "old.csv", "--params", str(PARAMS), *LAYER, "-o", "fit.json", "-q"]) == 0
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("afm-ehd: DeprecationWarning: old.csv: its columns ["), err
    assert "G_storage_err (now G_storage_se), G_loss_err (now G_loss_se)" in err and "rename them" in err
    data = GStarData.from_frame(pd.read_csv(TABLE))
    model = GStarModel(radius=10e-6, wall="layer")
    direct = fit(data, lmfit_parameters(read_parameters(PARAMS), model, data, str(PARAMS)), model=model)
    values, stderr = _values(load_fit(here / "fit.json"))
    for name in ("E", "nu", "offset"):  # the same numbers as the shipped (_se) table: the same fit
        assert values[name] == pytest.approx(direct.values[name], rel=1e-9), name
        assert stderr[name] == pytest.approx(direct.stderr[name], rel=1e-6), name


def test_fit_of_a_modulus_table(here, capsys):
    """The pipeline of the README: recordings -> afm-ehd modulus -> table.csv -> afm-ehd fit."""
    rec = ROOT / "example_data" / "recordings"
    files = [str(p) for p in sorted(rec.glob("*_f001000Hz.csv"))]
    assert main(["modulus", *files, "-o", "table.csv", "-q"]) == 0
    (here / "p.toml").write_text('schema = "afm_ehd.parameters"\nversion = 1\n'
                                 "[parameters.E]\nvalue = 3e6\nmin = 1e4\n"
                                 "[parameters.nu]\nvalue = 0.45\nvary = false\n"
                                 "[parameters.viscosity]\nvalue = 0.1\nvary = false\n"
                                 "[parameters.offset]\nvalue = 0.0\nvary = false\n"
                                 '[parameters.E_star]\nexpr = "E / (1 - nu**2)"\n')
    assert main(["fit", "table.csv", "--params", "p.toml", "--radius", "1e-5", "-o", "fit.json", "-q"]) == 0
    values = _values(load_fit(here / "fit.json"))[0]
    E = values["E"]
    assert values["E_star"] == pytest.approx(E / (1 - 0.45 ** 2), rel=1e-12)  # a derived quantity of the file
    assert E == pytest.approx(1e6, rel=0.03)  # recordings' truth: E = 1 MPa, nu = 0.45 (their truth.json)


@pytest.mark.parametrize("argv, says", [
    (["nothere.csv", "--params", str(PARAMS), *LAYER], "nothere.csv does not exist"),
    ([str(TABLE), "--params", "nothere.toml", *LAYER], "--params nothere.toml does not exist"),
    ([str(TABLE), "--params", "extra.toml", *LAYER], "['A'] are read by no part of the layer model"),
    ([str(TABLE), "--params", "short.toml", *LAYER], "lacks ['L', 'offset'], read by the layer model"),
    ([str(TABLE), "--params", "badkey.toml", *LAYER], "badkey.toml: parameters.E.step: unknown field"),
    ([str(TABLE), "--params", "unit.toml", *LAYER], "parameters.E.value: a number in SI units is needed"),
    ([str(TABLE), "--params", str(PARAMS), "--radius", "-1"], "--radius must be a finite number > 0 m"),
    ([str(TABLE), "--params", str(PARAMS), *LAYER, "-o", "r.xlsx"], "unknown report type '.xlsx'"),
    ([str(TABLE), "--params", str(PARAMS), *LAYER, "-o", "old.txt"], "old.txt already exists"),
    ([str(TABLE), "--params", str(PARAMS), "--radius", "1e-5"], "['L'] are read by no part of the half_space"),
    (["noerr.csv", "--params", str(PARAMS), *LAYER], "G_storage_se"),
    ([str(TABLE), "--params", str(PARAMS), *LAYER, "--surface-forces", "magic"], "surface_forces must be"),
])
def test_bad_input_exits_2(argv, says, here, capsys):
    head = 'schema = "afm_ehd.parameters"\nversion = 1\n'
    (here / "short.toml").write_text(head + "[parameters.E]\nvalue = 1e6\n[parameters.nu]\nvalue = 0.4\n"
                                            "[parameters.viscosity]\nvalue = 0.1\nvary = false\n")
    (here / "badkey.toml").write_text(head + "[parameters.E]\nvalue = 1e6\nstep = 2\n")
    (here / "unit.toml").write_text(head + '[parameters.E]\nvalue = "1 MPa"\n')
    (here / "extra.toml").write_text(PARAMS.read_text() + "[parameters.A]\nvalue = 1e-20\n")
    (here / "old.txt").write_text("old")
    pd.read_csv(TABLE).drop(columns=["G_storage_se", "G_loss_se"]).to_csv(here / "noerr.csv", index=False)
    assert main(["fit"] + argv) == 2
    one_line_error(capsys, says)
    assert (here / "old.txt").read_text() == "old"


def test_relative_error_for_tables_without_errors(here, capsys):
    pd.read_csv(TABLE).drop(columns=["G_storage_se", "G_loss_se"]).to_csv(here / "noerr.csv", index=False)
    assert main(["fit", "noerr.csv", "--params", str(PARAMS), *LAYER, "--relative-error", "0.02", "-o", "f.json",
                 "-q"]) == 0
    table = pd.read_csv(TABLE)
    # the shipped errors are 2 % of |G*| of the noise-free table: nearly the same weights, nearly the same fit
    assert _values(load_fit(here / "f.json"))[0]["E"] == pytest.approx(0.52e6, rel=0.05)
    assert np.allclose(table.G_storage_se / np.hypot(table.G_storage, table.G_loss), 0.02, rtol=0.1)


CURVE = ROOT / "example_data" / "synthetic_dlvo_curve.h5"
CURVE_PARAMS = ROOT / "example_data" / "curve_params.toml"
CURVE_ARGS = ["--radius", "2.5e-6", "--wall", "rigid", "--surface-forces", "van_der_waals,double_layer",
              "--tip-trajectory", "--min-separation", "2e-9", "--max-separation", "60e-9"]


def test_force_curve_file_fits_as_the_api_does(here, capsys):
    """A force-curve file: the same numbers as CurveData.from_force_curve + ForceCurveModel + fit."""
    from afm_ehd.analysis.fitting import CurveData, ForceCurveModel
    from afm_ehd.analysis.forcecurves import preprocess
    from afm_ehd.io import read_curves

    assert main(["fit", str(CURVE), "--params", str(CURVE_PARAMS), *CURVE_ARGS, "-o", "fit.json", "--quiet"]) == 0
    values, errors = _values(load_fit("fit.json"))
    data = CurveData.from_force_curve(preprocess(read_curves(str(CURVE))[0]), cantilever=False,
                                      min_separation=2e-9, max_separation=60e-9)
    model = ForceCurveModel(2.5e-6, "rigid", ("van_der_waals", "double_layer"), cantilever=False)
    params = lmfit_parameters(read_parameters(CURVE_PARAMS), model, data, str(CURVE_PARAMS))
    res = fit(data, params, model=model)
    for n in ("A", "psi", "debye_length", "offset"):
        assert values[n] == pytest.approx(res.values[n], rel=1e-6, abs=1e-3 * errors[n])
    assert main(["fit", str(CURVE), "--params", str(CURVE_PARAMS), *CURVE_ARGS, "--curve-index", "3"]) == 2
    one_line_error(capsys, "--curve-index 3", "holds 1 curve")


FORCE_CURVES = ROOT / "example_data" / "force_curves"


@pytest.fixture(scope="module")
def shared_laws(tmp_path_factory):
    out = tmp_path_factory.mktemp("laws") / "laws.h5"
    assert main(["forcelaw", str(FORCE_CURVES), "-o", str(out), "--gap-offset", "1e-9", "-q"]) == 0
    return out


@pytest.fixture
def laws_file(here, shared_laws):
    import shutil

    return Path(shutil.copy(shared_laws, here / "laws.h5"))


def test_force_law_file_fits_dlvo_as_fit_dlvo_does(laws_file, capsys):
    """`afm-ehd fit laws.h5` (the dlvo model by default) reports what fit_dlvo gives on the same law."""
    import warnings

    from afm_ehd.analysis.fitting import DLVOModel, guess_parameters
    from afm_ehd.io import read_force_laws

    capsys.readouterr()
    assert main(["fit", str(laws_file), "--curve-index", "2", "-o", "fit.json", "--plot"]) == 0
    out = capsys.readouterr().out
    assert "points of force law 2" in out and "fit result written to fit.json" in out
    values, errors = _values(load_fit("fit.json"))
    law = read_force_laws(laws_file)[2]
    model = DLVOModel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = fit(law, guess_parameters(law, model=model, vary=model.parameter_names()), model=model)
    for name in ("A", "psi", "debye_length", "offset"):
        assert values[name] == pytest.approx(direct.values[name], rel=1e-9), name
        assert errors[name] == pytest.approx(direct.stderr[name], rel=1e-9), name
    assert (laws_file.parent / "fit.png").stat().st_size > 10_000


def test_force_law_fit_options_and_errors(laws_file, capsys):
    assert main(["fit", str(laws_file), "--model", "force_law", "--surface-forces", "double_layer",
                 "--min-separation", "5e-9"]) == 0
    out = capsys.readouterr().out
    assert "[[Variables]]" in out and "debye_length" in out and " A:" not in out
    for argv, says in (
            (["--model", "gstar"], "laws.h5, which is a force-law file (models for it: force_law, dlvo)"),
            (["--radius", "1e-6"], "differs from the force law's own radius"),
            (["--curve-index", "99"], "holds 6 force law(s)"),
            (["--model", "dlvo", "--surface-forces", "hydration"], "the dlvo model is van_der_waals and"),
    ):
        assert main(["fit", str(laws_file), *argv]) == 2
        one_line_error(capsys, says)
    assert main(["fit", str(TABLE), "--radius", "1e-5"]) == 2
    one_line_error(capsys, "--params is required to fit a G* table")
    assert main(["fit", str(TABLE), "--params", str(PARAMS), "--salt", "1e-3", *LAYER]) == 2
    one_line_error(capsys, "--salt is for --model dlvo")
