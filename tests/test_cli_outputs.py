"""No command writes its output over one of its inputs, not even with --overwrite (issue 30, item 2): the
recording or curve is left as it was and the command exits 2 with one line naming both. (`afm-ehd fit` writes
only .txt, .json and .png, which none of its inputs can be.)"""
import shutil
from pathlib import Path

import pytest

from afm_ehd.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
RECORDING = ROOT / "example_data" / "small_oscillation.csv"
CURVE = ROOT / "example_data" / "synthetic_dlvo_curve.h5"
CSV_CURVE = ROOT / "example_data" / "force_curves" / "curve_20um_per_s.csv"
TABLE = ROOT / "example_data" / "gstar_table.csv"
PARAMS = ROOT / "example_data" / "gstar_params.toml"


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for src in (RECORDING, CURVE, CSV_CURVE, TABLE, PARAMS):
        shutil.copy(src, tmp_path / src.name)
    return tmp_path


@pytest.mark.parametrize("argv, victim", [
    (["modulus", "small_oscillation.csv", "-o", "small_oscillation.csv", "--overwrite"], "small_oscillation.csv"),
    (["forcelaw", "synthetic_dlvo_curve.h5", "-o", "synthetic_dlvo_curve.h5", "--overwrite"],
     "synthetic_dlvo_curve.h5"),
    (["forcelaw", "curve_20um_per_s.csv", "-o", "laws.h5", "--csv", "./curve_20um_per_s.csv", "--overwrite"],
     "curve_20um_per_s.csv"),
])
def test_an_output_never_replaces_an_input(argv, victim, here, capsys):
    before = (here / victim).read_bytes()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is an input of this command" in err and "Traceback" not in err, err
    assert (here / victim).read_bytes() == before
