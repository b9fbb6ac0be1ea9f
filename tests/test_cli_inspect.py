"""afm-ehd inspect: what a file holds (curves, segments, calibration, modality) before anything is computed."""
from pathlib import Path

import pytest

from afm_ehd.cli.main import main

DATA = Path(__file__).resolve().parent / "data"
SPM = DATA / "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm"


def test_inspect_a_nanoscope_curve(capsys):
    assert main(["inspect", str(SPM)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("1 curve (reader nanoscope, Bruker NanoScope, MultiMode 8)")
    assert "  segments of curve 0: approach 1024, retract 1024 samples" in out
    assert "  calibration (from the file): spring constant 0.1332 N/m, sensitivity 27.39 nm/V" in out
    assert "  speeds: approach 6.104 um/s, retract 6.104 um/s; duration 0.9826 s" in out
    assert "  modality: force-distance" in out


def test_inspect_jpk_files_and_one_bad_file(tmp_path, capsys):
    pytest.importorskip("afmformats")
    (tmp_path / "empty.jpk-force").write_bytes(b"")
    files = [DATA / "fmt-jpk-sr_cell1-0008.jpk-force", DATA / "fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv",
             tmp_path / "empty.jpk-force"]
    assert main(["inspect", *map(str, files)]) == 1
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert "  segments of curve 0: approach 2304, dwell 7680, retract 1951 samples" in out
    assert any(line.startswith("  modality: stress-relaxation") for line in out)
    assert any("calibration: not stored in the file" in line for line in out)   # the AFM Workshop file
    err = captured.err.strip().splitlines()
    assert len(err) == 2 and "empty.jpk-force" in err[0] and "empty (0 bytes)" in err[0]
    assert err[1] == "afm-ehd: 1 of 3 files unreadable"
