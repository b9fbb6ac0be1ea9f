"""Messages show what the user typed (issue 17, item 12).

numpy 2 prints ``np.float64(1.0)`` for a numpy scalar; a drive that is small against its offset is
not "zero"; ``characteristic_distance`` says which gaps it scanned when its scan fails. Each of
these failed before issue 17.
"""
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.physics._checks import shown
from afm_ehd.results import SolverStats

RIGID = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(1e-7, 1e-8, 1.0))


def test_shown_writes_numpy_scalars_as_plain_numbers():
    assert shown(np.float64(1.0)) == "1.0" and shown(np.int64(3)) == "3" and shown(np.array(2.5)) == "2.5"
    assert shown((np.float64(1.0), 2)) == "(1.0, 2)" and shown([np.float32(0.5)]) == "[0.5]"
    assert shown((np.float64(1.0),)) == "(1.0,)" and shown("x") == "'x'"


@pytest.mark.parametrize("call, plain", [
    (lambda: SolverStats(np.int64(-1), 0, 0, 0, 0.0, "rigid", 1e-3), "got -1"),
    (lambda: SolverStats(1, 0, 0, 0, np.float64(-1.0), "rigid", 1e-3), "got -1.0"),
    (lambda: SolverStats(1, 0, 0, 0, 1.0, "rigid", np.float64(0.0)), "got 0.0"),
    (lambda: complex_modulus(np.array([0.0, np.nan, 2.0]), np.ones(3), np.ones(3), 1.0), "time[1] = nan"),
    (lambda: complex_modulus(np.array([0.0, 2.0, 1.0, 3.0]), np.ones(4), np.ones(4), 1.0), "time[1] = 2.0"),
    (lambda: ae.simulate(RIGID, tolerance=np.float64(0.5)), "got 0.5"),
    (lambda: ae.DoubleLayer((np.float64(0.1),) * 3, 1e-3), "(0.1, 0.1, 0.1)"),
], ids=["stats-steps", "stats-wall_time", "stats-tolerance", "time-nan", "time-order", "tolerance", "potential"])
def test_messages_show_numpy_values_as_plain_numbers(call, plain):
    with pytest.raises((TypeError, ValueError)) as info:
        call()
    msg = str(info.value)
    assert "np." not in msg and plain in msg, msg


def test_a_small_drive_on_a_large_offset_is_not_called_zero():
    t = np.linspace(0.0, 10.0, 2001)
    drive = 1e6 + 1e-9 * np.cos(2 * np.pi * t)
    force = 1e-9 * np.sin(2 * np.pi * t)
    with pytest.raises(ValueError) as info:
        complex_modulus(t, drive, force, 1.0)
    msg = str(info.value)
    assert "zero" not in msg and "e-09 m is only" in msg and "offset" in msg and "1e+06 m" in msg, msg
    # the same drive without its offset is analysed
    res = complex_modulus(t, drive - 1e6, force, 1.0)
    assert np.isfinite(res.G_loss)


def test_solver_stats_compare_by_value():
    a = SolverStats(3, 1, 4, 1, float("nan"), "one-way", float("nan"), "incomplete")
    b = SolverStats(3, 1, 4, 1, float("nan"), "one-way", float("nan"), "incomplete")
    assert a == b and hash(a) == hash(b)
    assert a != SolverStats(3, 1, 4, 2, float("nan"), "one-way", float("nan"), "incomplete")
    assert SolverStats.from_dict(a.to_dict()) == a


def test_solver_stats_equal_after_a_file_round_trip(tmp_path):
    res = ae.simulate(RIGID, samples=16, output=tmp_path / "r.h5")
    assert ae.read_result(tmp_path / "r.h5").stats == res.stats


def test_characteristic_distance_names_the_bracket_it_scanned():
    wall = ae.ElasticHalfSpace(1e6, 0.45)
    with pytest.raises(ValueError) as info:
        ae.characteristic_distance(ae.Sphere(1e-5), ae.Fluid(1e-3), wall, 1e300)
    msg = str(info.value)
    assert msg.startswith("characteristic_distance, scanning gaps over bracket = (1e-10, 1e-05) m (the default")
    assert "linear_response:" not in msg
    with pytest.raises(ValueError) as info:
        ae.characteristic_distance(ae.Sphere(1e-5), ae.Fluid(1e-3), wall, 1e300, bracket=(1e-9, 1e-7))
    msg = str(info.value)
    assert "bracket = (1e-09, 1e-07) m:" in msg and "default" not in msg
