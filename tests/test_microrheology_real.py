"""Microrheology on a real JPK map (PyFMReader's test map, MIT; tests/data/LICENSE-pyfmreader), against PyFMRheo.

The map: 4 x 4 curves, each approach, pause, six z modulations of 15 nm at 300, 3, 100, 30, 1
and 10 Hz, retract. PyFMRheo 0.1.3's numbers on it (its transfer function F/delta per segment and
its whole routine with a pyramid of 35 degrees) were written by ``benchmarks/against_pyfmrheo.py
--peer`` into ``tests/data/pyfmrheo-0.1.3_...json``: an independent computation (another reader,
another estimator: an FFT after a rolling-average detrend).
"""
import json
import math
import os
import warnings

import numpy as np
import pytest

from afm_ehd.analysis.microrheology import Indenter, analyse_curve, analyse_map
from afm_ehd.analysis.microrheology.segment import NegativeStorageWarning
from afm_ehd.io import read_curves
from afm_ehd.io.jpk_modulation import modulation_segments

DATA = os.path.join(os.path.dirname(__file__), "data")
MAP = os.path.join(DATA, "pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map")
PEER = os.path.join(DATA, "pyfmrheo-0.1.3_map-data-2021.11.05-17.37.44.432.json")
PYRAMID = Indenter("pyramid", half_angle=math.radians(35.0))
FREQUENCIES = [300.0, 3.0, 100.0, 30.0, 1.0, 10.0]  # in the order of the segments


@pytest.fixture(scope="module")
def fmap():
    return read_curves(MAP)


@pytest.fixture(scope="module")
def peer():
    with open(PEER) as fh:
        return json.load(fh)


def _rows(fmap, indices):
    """analyse_curve rows of the given curves, the warnings recorded (300 Hz warns: see below)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rows = {i: analyse_curve(fmap[i], PYRAMID, 0.5) for i in indices}
    return rows, caught


def test_the_real_map_reads_as_sixteen_curves_with_six_modulations(fmap):
    assert len(fmap) == 16 and fmap.shape == (4, 4)
    for curve in fmap:
        info = modulation_segments(curve)
        assert [m.frequency for m in info] == FREQUENCIES
        assert all(m.amplitude == pytest.approx(15e-9) for m in info)
        # whole periods in every segment (the headers' duration x frequency)
        assert [round(m.frequency * m.duration, 9) for m in info] == [20, 10, 20, 20, 5, 20]
        assert curve.metadata.spring_constant == pytest.approx(0.009727186009888375, rel=1e-15)


def _check_against_peer(rows, peer):
    zs, rel = [], {}
    for i, curve_rows in rows.items():
        ref = {r["frequency"]: complex(r["stiffness_real"], r["stiffness_imag"])
               for r in peer["curves"][i]["stiffness"]}
        for r in curve_rows:
            k_peer = ref[r.frequency]
            se = np.sqrt(np.diag(r.stiffness_raw_cov))
            zs += [(k_peer.real - r.stiffness_raw.real) / se[0], (k_peer.imag - r.stiffness_raw.imag) / se[1]]
            rel.setdefault(r.frequency, []).append(abs(k_peer / r.stiffness_raw - 1))
    zs = np.abs(zs)
    return zs, rel


def test_contact_stiffness_agrees_with_pyfmrheo_on_three_real_curves(fmap, peer):
    rows, _ = _rows(fmap, (0, 5, 12))
    zs, rel = _check_against_peer(rows, peer)
    # the same F*/delta* within the estimator's standard errors on every segment
    assert zs.max() < 2.0 and np.median(zs) < 0.6, zs
    # where a segment holds 20 periods and drift is small the two agree to ~1 %; at 1-3 Hz (5-10 periods)
    # PyFMRheo's rolling-average detrend loses a period of the record and leaves drift in (a few %)
    for f in (10.0, 30.0, 100.0, 300.0):
        assert max(rel[f]) < 0.025, (f, rel[f])


@pytest.mark.slow
def test_contact_stiffness_agrees_with_pyfmrheo_on_the_whole_map(fmap, peer):
    rows, _ = _rows(fmap, range(16))
    zs, rel = _check_against_peer(rows, peer)
    assert zs.max() < 2.0 and np.median(zs) < 0.5, zs
    assert np.median(rel[300.0]) < 0.01 and np.median(rel[10.0]) < 0.02


def test_modulus_with_pyfmrheos_working_indentation_is_pyfmrheos_modulus(fmap, peer):
    """Alcaraz 2003's pyramid conversion on real data: given PyFMRheo's working indentation, its G', G''."""
    i = 0
    routine = peer["curves"][i]["routine"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 300 Hz: G' < 0, and transients (tested below)
        rows = analyse_curve(fmap[i], PYRAMID, 0.5, indentation=routine["working_indentation"])
    by_f = {r.frequency: r for r in rows}
    for f, gs, gl in zip(routine["frequency"], routine["G_storage"], routine["G_loss"]):
        r = by_f[f]
        se = np.sqrt(np.diag(r.G_cov))
        assert abs(gs - r.G.real) < 2 * se[0] and abs(gl - r.G.imag) < 2 * se[1], (f, gs, gl, r.G, se)


def test_storage_below_zero_at_300_hz_is_never_silent(fmap):
    """Without a piezo calibration the 300 Hz rows come out with G' < 0 (the classic uncorrected lag):
    each such row warns and carries the warning in its table row."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frame = analyse_map([fmap[0], fmap[12]], PYRAMID, 0.5).frame
    negative_warnings = [w for w in caught if issubclass(w.category, NegativeStorageWarning)]
    assert negative_warnings and all("300 Hz" in str(w.message) for w in negative_warnings)
    negative = frame[frame["G_storage"] < 0]
    assert len(negative) >= 1 and set(negative["frequency"]) == {300.0}
    assert negative["warnings"].str.contains("NegativeStorageWarning").all()
    assert (frame[frame["frequency"] <= 100.0]["G_storage"] > 0).all()


def test_working_indentation_includes_the_dwell_creep(fmap):
    """The modulations run after a pause at constant force in which the base moves on into the sample
    (0.13-0.22 um on this map): the working indentation is taken at the modulations' base height, not at
    the end of the approach (PyFMRheo takes the approach's deepest indentation)."""
    from afm_ehd.analysis.microrheology.indentation import contact_point

    curve = fmap[0]
    rows, _ = _rows(fmap, (0,))
    cp = contact_point(curve, PYRAMID.hertz_exponent)
    approach, mod = curve.segment("approach"), curve.segment("modulation")
    creep = approach["base_height"][-1] - np.mean(mod["base_height"])
    assert 0.1e-6 < creep < 0.3e-6
    at_end = (cp.base_height - approach["base_height"][-1]) - (approach["deflection"][-1] - cp.baseline)
    assert rows[0][0].indentation > at_end + 0.5 * creep
