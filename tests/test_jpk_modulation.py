"""JPK reader of afm_ehd (modulation segments): real files against afmformats, synthetic modulation maps."""
import os

import numpy as np
import pytest

from afm_ehd.io import read_curves
from afm_ehd.io.jpk_modulation import is_jpk_modulation, modulation_segments, parse_properties, read_jpk_modulation
from afm_ehd.measurements import CurveDataError, ForceCurve, UnknownFormatError

from jpk_synth import SENS, quantum, write_jpk

DATA = os.path.join(os.path.dirname(__file__), "data")
REAL = ["fmt-jpk-fd_spot3-0192.jpk-force", "fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force",
        "fmt-jpk-sr_cell1-0008.jpk-force", "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data"]


@pytest.mark.parametrize("name", REAL)
def test_real_jpk_files_match_afmformats_exactly(name):
    """Scaling chains (encoder, distance, force, nominal/calibrated heights) and segment timing on real files."""
    afmformats = pytest.importorskip("afmformats")
    path = os.path.join(DATA, name)
    ours = read_jpk_modulation(path)
    theirs = afmformats.load_data(path)
    assert len(ours) == len(theirs)
    for c, a in zip(ours, theirs):
        np.testing.assert_array_equal(c["force"], a["force"])
        np.testing.assert_array_equal(c["base_height"], a["height (measured)"])
        np.testing.assert_allclose(c["time"], a["time"], rtol=0, atol=1e-12)
        assert c.metadata.spring_constant == pytest.approx(a.metadata["spring constant"], rel=1e-12)
        assert c.metadata.sensitivity == pytest.approx(a.metadata["sensitivity"], rel=1e-12)
        # deflection and force are one conversion apart
        np.testing.assert_allclose(c["force"], c.metadata.spring_constant * c["deflection"], rtol=1e-12)
    assert not is_jpk_modulation(path)
    if "-cc_" in name:
        assert set(ours[0].segment_slices()) == {"approach", "dwell", "retract"}


def _sine_map(path, n_curves=2, freqs=(1.0, 10.0, 100.0), amp=15e-9, layout="map"):
    rng = np.random.default_rng(1)
    curves = []
    truth = []
    for i in range(n_curves):
        segs = [{"style": "extend", "duration": 0.1, "height": np.linspace(2e-6, 1e-6, 200),
                 "deflection": np.r_[np.zeros(150), np.linspace(0, 20e-9, 50)]},
                {"style": "pause", "duration": 0.05, "height": np.full(100, 1e-6), "deflection": np.full(100, 20e-9)}]
        for f in freqs:
            n = 400
            dur = 4.0 / f
            t = np.arange(n) * dur / n
            segs.append({"style": "modulation", "duration": dur, "frequency": f, "amplitude": amp,
                         "height": 1e-6 + amp * np.sin(2 * np.pi * f * t),
                         "deflection": 20e-9 - 5e-9 * np.sin(2 * np.pi * f * t + 0.3) + rng.normal(0, 1e-11, n)})
            segs.append({"style": "pause", "duration": 0.01, "height": np.full(20, 1e-6),
                         "deflection": np.full(20, 20e-9)})
        segs.append({"style": "retract", "duration": 0.1, "height": np.linspace(1e-6, 2e-6, 200),
                     "deflection": np.r_[np.linspace(20e-9, 0, 50), np.zeros(150)]})
        curves.append(segs)
        truth.append(segs)
    write_jpk(path, curves, layout=layout, grid=(n_curves, 1))
    return truth


@pytest.mark.parametrize("layout", ["map", "single"])
def test_modulation_segments_frequency_amplitude_timing(tmp_path, layout):
    path = str(tmp_path / ("m.jpk-force-map" if layout == "map" else "m.jpk-force"))
    truth = _sine_map(path, n_curves=2 if layout == "map" else 1, layout=layout)
    assert is_jpk_modulation(path)
    fmap = read_curves(path)  # detected by content, before afmformats
    assert len(fmap) == len(truth)
    for c, segs in zip(fmap, truth):
        assert isinstance(c, ForceCurve)
        assert list(c.segment_slices()) == ["approach", "dwell", "modulation", "retract"]
        mods = modulation_segments(c)
        assert [m.frequency for m in mods] == [1.0, 10.0, 100.0]
        assert all(m.amplitude == 15e-9 for m in mods)
        # segments end to end in time; each modulation segment's samples are its own
        durations = [s["duration"] for s in segs]
        starts = np.cumsum([0.0] + durations[:-1])
        for m in mods:
            sl = m.samples
            seg = segs[m.segment]
            assert seg["style"] == "modulation" and sl.stop - sl.start == len(seg["height"])
            assert c["time"][sl][0] == pytest.approx(starts[m.segment], abs=1e-12)
            np.testing.assert_allclose(np.diff(c["time"][sl]), m.duration / len(seg["height"]), rtol=1e-9)
            np.testing.assert_allclose(c["deflection"][sl], seg["deflection"], rtol=0, atol=quantum("vDeflection"))
            np.testing.assert_allclose(c["base_height"][sl], seg["height"], rtol=0, atol=quantum("height"))
            assert np.all(c["modulation_index"][sl] == m.index)
        # the pauses between modulations belong to the modulation block with index -1
        block = c.segment_slices()["modulation"]
        assert np.sum(c["modulation_index"][block] == -1) == 3 * 20
        assert c.metadata.spring_constant == pytest.approx(0.191)
    if layout == "map":
        assert fmap.shape == (2, 1)
        assert [c.metadata.grid_index for c in fmap] == [(0, 0), (1, 0)]


def test_without_modulation(tmp_path):
    from afm_ehd.io.jpk_modulation import without_modulation

    path = str(tmp_path / "m.jpk-force-map")
    _sine_map(path, n_curves=1)
    c = read_jpk_modulation(path)[0]
    plain = without_modulation(c)
    assert list(plain.segment_slices()) == ["approach", "dwell", "retract"]
    assert len(plain) == 200 + 100 + 200 and "modulation_index" not in plain
    np.testing.assert_array_equal(plain.segment("retract")["force"], c.segment("retract")["force"])
    assert modulation_segments(plain) == [] and len(plain.metadata.extra_dict["removed_modulation"]) == 3


def test_user_calibration_recomputes_deflection_and_force(tmp_path):
    path = str(tmp_path / "m.jpk-force-map")
    _sine_map(path, n_curves=1)
    a = read_jpk_modulation(path)[0]
    b = read_jpk_modulation(path, spring_constant=0.5, sensitivity=2 * SENS, probe_radius=5e-6)[0]
    np.testing.assert_allclose(b["deflection"], 2 * a["deflection"], rtol=1e-12)
    np.testing.assert_allclose(b["force"], 0.5 * b["deflection"], rtol=1e-12)
    assert b.metadata.probe_radius == 5e-6 and b.metadata.spring_constant == 0.5
    assert b.metadata.extra_dict["file_spring_constant"] == pytest.approx(0.191)


def test_bad_files(tmp_path):
    p = tmp_path / "x.jpk-force"
    p.write_text("not a zip")
    with pytest.raises(UnknownFormatError, match="not a ZIP"):
        read_jpk_modulation(str(p))
    assert not is_jpk_modulation(str(p))
    with pytest.raises(FileNotFoundError):
        read_jpk_modulation(str(tmp_path / "missing.jpk-force"))


def test_segment_order_with_modulation():
    seg = ["approach", "dwell", "modulation", "retract"]
    ForceCurve({"segment": seg, "base_height": [2e-6, 1e-6, 1e-6, 2e-6], "deflection": [0.0] * 4})
    with pytest.raises(CurveDataError, match="approach, dwell, modulation, retract"):
        ForceCurve({"segment": ["approach", "retract", "modulation"], "base_height": [2e-6, 3e-6, 3e-6],
                    "deflection": [0.0] * 3})


def test_properties_unescape():
    p = parse_properties("# c\na.b=2022-10-29 12\\:27\\:34\nx = 1.5\n")
    assert p == {"a.b": "2022-10-29 12:27:34", "x": "1.5"}
