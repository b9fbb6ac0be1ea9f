"""Bruker NanoScope force files: arrays against PyFMReader's own export of the same curve (its UFF file), the
calibration against the header's figures, a force volume against the ADC range and the trigger, and every damaged
variant refused with one line naming the file."""
import lzma
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from afm_ehd.io import read_curves
from afm_ehd.io.nanoscope import nanoscope_header, read_nanoscope
from afm_ehd.measurements import CurveDataError, UnknownFormatError, UnsupportedSegmentError

DATA = Path(__file__).resolve().parent / "data"
SPM = DATA / "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.spm"
UFF = DATA / "pyfm-nanoscope-fd_20200904_Egel4-Z1.0_00025.uff"
FV_XZ = DATA / "pyfm-nanoscope-fv_20200903_Egel2.0_00023.spm.xz"


def _uff(code):
    """(displacement [m], deflection [V]) of one segment of the UFF file, in the file's (stored) order."""
    rows = [line.split()[2:] for line in UFF.read_text(encoding="latin-1").splitlines() if line.startswith(code + " ")]
    return np.array(rows, dtype=float).T


@pytest.fixture(scope="module")
def fv_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("nanoscope") / "fv_Egel2.0_00023.spm"
    path.write_bytes(lzma.decompress(FV_XZ.read_bytes()))
    return path


def test_single_curve_against_pyfmreader_export():
    curves = read_curves(SPM)
    assert len(curves) == 1 and curves.shape is None
    c = curves[0]
    app, ret = c.segment("approach"), c.segment("retract")
    assert len(app["segment"]) == len(ret["segment"]) == 1024
    for seg, code in ((app, "AP"), (ret, "RE")):
        d, volts = _uff(code)
        assert d.size == 1024
        # the UFF lists the samples from the turning point outwards: the approach reversed in time, the retract not
        mine_v = seg["deflection_voltage"][::-1] if code == "AP" else seg["deflection_voltage"]
        mine_z = seg["base_height"][::-1] if code == "AP" else seg["base_height"]
        np.testing.assert_allclose(mine_v, volts, rtol=5e-7, atol=0)        # UFF prints 7 significant digits
        np.testing.assert_allclose(mine_z, d + 3e-6 / 1024, rtol=5e-7, atol=1e-15)
    # 4264 LSB at the turn x 0.000375 V/LSB (the Z scale's hard scale)
    assert app["deflection_voltage"][-1] == pytest.approx(1.599, abs=1e-12)


def test_single_curve_calibration_and_timing_from_the_header():
    c = read_nanoscope(SPM)[0]
    m = c.metadata
    assert m.spring_constant == pytest.approx(0.1332, rel=1e-12)                 # \Spring Constant: 0.1332
    assert m.sensitivity == pytest.approx(27.39e-9, rel=1e-12)                   # \@Sens. DeflSens: V 27.39000
    assert m.approach_speed == pytest.approx(462.282 * 13.203e-9, rel=1e-12)     # Forward vel. x Zsens
    assert m.approach_speed == pytest.approx(6.103509e-6, rel=1e-6)              # the UFF's velocity
    assert np.ptp(c["base_height"]) == pytest.approx(227.2211 * 13.203e-9 * 1023 / 1024, rel=1e-12)
    # the ramp at the speeds takes 1 / Scan rate (1.01725 Hz) for approach + retract
    t = c["time"]
    assert t[-1] + (t[-1] - t[-2]) == pytest.approx(1 / 1.01725, rel=2e-4)
    extra = dict(m.extra)
    assert extra["deflection channel"] == "Deflection Error" and extra["bytes per sample"] == 4
    assert "nominal ramp" in extra["base_height"]


def test_force_volume_is_a_16_by_16_grid_within_the_adc_range_and_the_trigger(fv_path):
    curves = read_curves(fv_path)
    assert len(curves) == 256 and curves.shape == (16, 16)
    assert curves[17].metadata.grid_index == (1, 1)
    assert "/ 256" in dict(curves[0].metadata.extra)["deflection scale"]
    header = {k: v for _, s in nanoscope_header(fv_path) for k, v in s.items()}
    assert "Relative" in header["Trigger mode"] and "1.200000 V" in header["@4:Trig Threshold Deflection"]
    rises = []
    for c in curves:
        v = c.segment("approach")["deflection_voltage"]
        assert np.max(np.abs(c["deflection_voltage"])) < 12.288   # the ADC's range: 2**15 x 0.000375 V
        rises.append(v[-1] - np.median(v[:200]))
    # a relative trigger at 1.2 V stops each approach 1.2 V above its baseline (at 1/256 of the 16-bit scale: PyFMReader
    # reads this file 256 x too large, 309 V at the turn)
    assert 1.1 < min(rises) and max(rises) < 1.35, (min(rises), max(rises))


def test_numbered_suffix_and_preprocess(tmp_path):
    from afm_ehd.analysis.forcecurves import preprocess

    p = tmp_path / "capture.001"
    shutil.copy(SPM, p)
    c = read_curves(p)[0]
    from afm_ehd.cli.forcelaw import curve_files

    assert curve_files([str(tmp_path)]) == [p]   # afm-ehd forcelaw FOLDER finds numbered captures
    pre = preprocess(c, contact="free")
    np.testing.assert_allclose(pre["deflection"], c["deflection_voltage"] * 27.39e-9, rtol=1e-12)


def _edit(tmp_path, name, change, data=None):
    raw = SPM.read_bytes()
    end = raw.find(b"\\*File list end")
    head = change(raw[:end].decode("latin-1")).encode("latin-1")
    p = tmp_path / name
    p.write_bytes(head + raw[end:] if data is None else data(head + raw[end:]))
    return p


def test_damaged_or_unsupported_files_are_refused_in_one_line(tmp_path):
    cases = {
        "trunc.spm": (lambda h: h, lambda b: b[:85000], CurveDataError, "truncated"),
        "head.spm": (lambda h: h, lambda b: b[:20000], CurveDataError, "no '\\*File list end'"),
        "pfc.pfc": (lambda h: h.replace("PeakForce Capture: Never", "PeakForce Capture: Allow"), None,
                    UnsupportedSegmentError, "PeakForce capture"),
        "skip.spm": (lambda h: h.replace("\\Bytes/pixel: 2", "\\Bytes/pixel: 0", 1), None, CurveDataError,
                     "skipped-point"),
        "length.spm": (lambda h: h.replace("\\Data length: 8192", "\\Data length: 8000"), None, CurveDataError,
                       "does not hold 1 curve"),
        "short.spm": (lambda h: re.sub(r"Samps/line: 1024 1024", "Samps/line: 1 1024", h), None, CurveDataError,
                      "holds 1 sample"),
        "nodefl.spm": (lambda h: h.replace("[DeflectionError]", "[Height]"), None, CurveDataError,
                       "no deflection channel"),
        "image.000": (lambda h: h.replace("Force file list", "File list").replace("Ciao force image list", "Other"),
                      None, UnknownFormatError, "image file"),
    }
    for name, (change, data, cls, words) in cases.items():
        p = _edit(tmp_path, name, change, data)
        with pytest.raises(cls) as info:
            read_curves(p)
        text = str(info.value)
        assert type(info.value) is cls and words in text and name in text and "\n" not in text, (name, text)
    (tmp_path / "foreign.spm").write_bytes(b"not a nanoscope file at all")
    with pytest.raises(UnknownFormatError, match="not a NanoScope file"):
        read_curves(tmp_path / "foreign.spm")
