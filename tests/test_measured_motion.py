"""MeasuredMotion: a motion made from samples, run point by point."""
import warnings

import numpy as np
import pytest

import afm_ehd as ae

R, MU = 10e-6, 1e-3


def sampled(motion, n=201):
    t = np.linspace(0.0, motion.duration, n)
    return ae.MeasuredMotion(t, motion.apex_height(t))


def dwell_trajectory(n=61):
    """Approach 100 -> 20 nm, dwell, retract to 100 nm (piecewise linear, 10 um/s)."""
    t_ramp = 80e-9 / 1e-5
    t = np.linspace(0.0, 3 * t_ramp, 3 * (n - 1) + 1)
    z = np.interp(t, [0, t_ramp, 2 * t_ramp, 3 * t_ramp], [100e-9, 20e-9, 20e-9, 100e-9])
    return t, z


@pytest.mark.parametrize("time, height, word", [
    ([0, 1, 2, np.nan], [1e-8, 2e-8, 3e-8, 4e-8], "time"),
    ([0, 1, 2, 3], [1e-8, np.inf, 3e-8, 4e-8], "height"),
    ([0, 1, 1, 3], [1e-8, 2e-8, 3e-8, 4e-8], "strictly increasing"),
    ([0, 2, 1, 3], [1e-8, 2e-8, 3e-8, 4e-8], "time\\[1\\]"),
    ([0, 1, 2], [1e-8, 2e-8, 3e-8], "at least 4"),
    ([0, 1, 2, 3], [1e-8, 2e-8, 3e-8], "same length"),
    ([0, 1, 2, 3], [2e-8, 2e-8, 2e-8, 2e-8], "vary"),
    ("abc", [1e-8, 2e-8, 3e-8, 4e-8], "time"),
])
def test_bad_samples_are_named(time, height, word):
    with pytest.raises((ValueError, TypeError), match=word):
        ae.MeasuredMotion(time, height)


def test_non_positive_heights_are_refused_by_the_scene():
    m = ae.MeasuredMotion([0, 1, 2, 3], [3e-8, 1e-8, -1e-9, 2e-8])
    with pytest.raises(ValueError, match="smallest apex height"):
        ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), m)


def test_interpolant_is_exact_on_ramps_and_never_leaves_the_samples():
    t, z = dwell_trajectory(21)
    m = ae.MeasuredMotion(t, z)
    fine = np.linspace(t[0], t[-1], 5001)
    # straight stretches are reproduced exactly, except the one interval on each side of a kink,
    # which is rounded (C1) without overshoot
    kinks = t[[20, 40]]
    dt = t[1] - t[0]
    away = np.all(np.abs(fine[:, None] - kinks[None, :]) > dt * (1 + 1e-9), axis=1)
    np.testing.assert_allclose(m.apex_height(fine[away]), np.interp(fine[away], t, z), rtol=0, atol=1e-12 * z.max())
    assert m.apex_height(fine).min() >= z.min() - 1e-21
    assert 1e-5 <= m.max_speed <= 4 / 3 * 1e-5 * (1 + 1e-12)  # the rounded kink interval peaks at 4/3 V
    dwell = (fine > t[21]) & (fine < t[39])
    assert np.all(m.apex_velocity(fine[dwell]) == 0.0)


def test_output_at_the_motions_own_samples_for_model_based_drag_removal():
    # the call the force-curve code makes: rigid Reynolds drag of a measured trajectory
    t, z = dwell_trajectory(31)
    rng = np.random.default_rng(0)
    t = t + 5.0 + rng.uniform(0, 0.2, t.size) * (t[1] - t[0])  # an irregular clock starting at 5 s
    motion = ae.MeasuredMotion(t, z)
    probe, fluid, wall = ae.Sphere(R), ae.Fluid(MU), ae.RigidWall()
    res = ae.simulate(ae.Scene(probe, fluid, wall, motion=motion, surface_forces=()), tolerance=1e-4)
    force = res.to_dataframe()["force"].to_numpy()
    np.testing.assert_array_equal(res.time, t)
    # closed form on a rigid wall: F = -6 pi mu R^2 Z' / Z
    expected = -6 * np.pi * MU * R**2 * motion.apex_velocity(t) / z
    np.testing.assert_allclose(force, expected, rtol=1e-4, atol=1e-4 * np.abs(expected).max())


@pytest.mark.parametrize("wall", [ae.RigidWall(), ae.ElasticHalfSpace(3e6, 0.45)], ids=["rigid", "half-space"])
def test_measured_approach_reproduces_the_analytic_approach(wall):
    a = ae.Approach(100e-9, 10e-9, 1e-5)
    laws = (ae.DoubleLayer(0.05, debye_length=5e-9),)
    ref = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, a, laws), tolerance=1e-4, samples=40)
    res = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, sampled(a, 41), laws), tolerance=1e-4)
    np.testing.assert_allclose(res.time, ref.time, rtol=1e-12)
    scale = np.abs(ref.force).max()
    assert np.abs(res.force - ref.force).max() / scale < 1e-4
    if not isinstance(wall, ae.RigidWall):
        assert np.abs(res.deflection - ref.deflection).max() / np.abs(ref.deflection).max() < 1e-4


def test_approach_dwell_retract_in_one_run():
    t, z = dwell_trajectory(21)
    m = ae.MeasuredMotion(t, z)
    rigid = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), m))
    n = t.size // 3
    assert np.all(rigid.force[1:n] > 0) and np.all(rigid.force[2 * n + 1:-1] < 0)
    np.testing.assert_array_equal(rigid.force[n + 1:2 * n], 0.0)  # no motion, no drag
    # a soft wall on a cantilever: the run goes through both turning points; the force relaxes in the dwell
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        soft = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.45), m,
                                    cantilever=ae.Cantilever(1.0)), tolerance=1e-3)
    assert soft.stats.message == "completed" and soft.time.size == t.size
    dwell = soft.force[n + 1:2 * n]
    assert dwell[0] > 0 and np.all(np.diff(dwell[:3]) < 0) and np.abs(dwell[3:]).max() < 1e-3 * dwell[0]
    assert soft.force[2 * n + 2:].max() < 0


def test_large_measured_scene_round_trips_through_files(tmp_path):
    t = np.linspace(0.0, 1e-2, 3000)
    m = ae.MeasuredMotion(t, 60e-9 - 40e-9 * np.sin(np.pi * t / 1e-2) + 1e-12 * np.cos(7e3 * t))
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), m)
    res = ae.simulate(s, samples=20)
    ae.write_result(res, tmp_path / "r.h5")
    back = ae.read_result(tmp_path / "r.h5")
    assert back.scene == s and back.scene.motion == m
    np.testing.assert_array_equal(back.scene.motion.height, m.height)
    assert ae.Scene.from_dict(s.to_dict()) == s and hash(m) == hash(ae.MeasuredMotion(t, m.height))
    with pytest.raises(AttributeError):
        m.foo = 1


def test_spline_interpolation_is_c2_and_exact_on_cubics(tmp_path):
    """interpolation='spline': a not-a-knot C2 cubic spline, exact on a cubic, its acceleration continuous where
    PCHIP's jumps; its true extrema bound the motion; named in files; the default stays PCHIP."""
    t = np.sort(np.random.default_rng(1).uniform(0.0, 1e-2, 40))
    t[[0, -1]] = 0.0, 1e-2
    z = 50e-9 - 3e-6 * t + 2e-4 * t ** 2 + 1e-2 * t ** 3  # a cubic: reproduced exactly, D and D'
    m = ae.MeasuredMotion(t, z, interpolation="spline")
    fine = np.linspace(0.0, 1e-2, 2001)
    np.testing.assert_allclose(m.apex_height(fine), 50e-9 - 3e-6 * fine + 2e-4 * fine ** 2 + 1e-2 * fine ** 3,
                               rtol=1e-10)
    np.testing.assert_allclose(m.apex_velocity(fine), -3e-6 + 4e-4 * fine + 3e-2 * fine ** 2, rtol=1e-8, atol=1e-15)
    # acceleration across the inner samples: continuous for the spline, jumping for PCHIP
    tk, eps = t[5:-5], 1e-9
    for kind, small in (("spline", True), ("pchip", False)):
        acc = ae.MeasuredMotion(t, z, interpolation=kind)._spline.derivative(2)
        jump = np.abs(acc(tk + eps) - acc(tk - eps)).max() / np.abs(acc(fine)).max()
        assert (jump < 1e-6) == small, (kind, jump)
    # a spline overshoots between samples: min_gap is the interpolant's, not the samples'
    ts = np.linspace(0.0, 1.0, 8)
    zs = np.array([5.0, 4.0, 3.0, 1.0, 1.0, 3.0, 4.0, 5.0]) * 1e-9
    over = ae.MeasuredMotion(ts, zs, interpolation="spline")
    assert over.min_gap < 1e-9 and over.min_gap == pytest.approx(over.apex_height(np.linspace(0, 1, 20001)).min(),
                                                                    rel=1e-6)
    assert ae.MeasuredMotion(ts, zs).min_gap == 1e-9
    with pytest.raises(ValueError, match="smallest apex height"):
        ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.MeasuredMotion(ts, zs - 0.9e-9, interpolation="spline"))
    with pytest.raises(ValueError, match="interpolation must be one of"):
        ae.MeasuredMotion(ts, zs, interpolation="linear")
    # identity and files: the kind is part of the motion; PCHIP's dict is unchanged
    assert m != ae.MeasuredMotion(t, z) and m == ae.MeasuredMotion(t, z, interpolation="spline")
    assert "interpolation" not in ae.MeasuredMotion(t, z).to_dict()
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), m)
    assert ae.Scene.from_dict(s.to_dict()) == s
    res = ae.simulate(s, samples=20)
    ae.write_result(res, tmp_path / "r.h5")
    assert ae.read_result(tmp_path / "r.h5").scene.motion.interpolation == "spline"
