"""Time-domain solver: closed forms, the paper's limiting cases, symmetries, weak-coupling
asymptotes, self-convergence, Jacobian, events outside the model and bad input."""
import contextlib
import functools
import math

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.defaults import representative_scene
from afm_ehd.io import read_result
from afm_ehd.solvers.problem import Problem
from afm_ehd.solvers.state import System
from afm_ehd.solvers.asymptotes import approach_force_first_order
from afm_ehd.solvers.errors import GapClosedError, OutsideModelError, SnapInError
from afm_ehd.solvers.time_domain import simulate

R, MU, V = 10e-6, 0.1, 1e-6


def approach(wall, v=V, start=100e-9, end=20e-9, forces=()):
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, ae.Approach(start, end, v), forces)


def recession(wall, v=V, start=20e-9, end=100e-9, forces=()):
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, ae.Recession(start, end, v), forces)


@functools.lru_cache(maxsize=None)
def accurate_approach(wall):
    """The accurate two-way approach on ``wall``, run once: the first-order force and deflection tests share
    the half-space runs (read only)."""
    return simulate(approach(wall), preset="accurate", coupling="two-way", samples=20)


# -- closed forms ----------------------------------------------------------------------------
def test_rigid_approach_is_reynolds_force():
    res = simulate(approach(ae.RigidWall()))
    exact = 6 * math.pi * MU * R**2 * V / res.gap
    assert np.abs(res.force / exact - 1).max() < 1e-4
    assert set(res.regime) == {"rigid"} and res.stats.regime == "rigid"
    assert not np.any(res.deflection)


# -- the paper's one-way limiting cases (section "Limiting Cases", figure limit) -----------------
def limiting_scene(L, nu):
    return ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.ElasticLayer(17.5e9, nu, L),
                    ae.Oscillation(50e-9, 45e-9, 1.0),
                    (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3)))


@pytest.fixture(scope="module")
def limiting_peaks():
    peaks = {}
    for L in (50e-9, 0.5e-3):
        for nu in (0.0, 0.45, 0.5):
            res = simulate(limiting_scene(L, nu), samples=100)
            peaks[L, nu] = res.deflection.max()
    return peaks


def test_paper_thin_film_ratio(limiting_peaks):
    ratio = limiting_peaks[50e-9, 0.0] / limiting_peaks[50e-9, 0.45]
    assert ratio == pytest.approx(3.79, abs=0.01)  # paper: 5.26 / 1.38 = 3.79
    assert limiting_peaks[50e-9, 0.5] < 1e-2 * limiting_peaks[50e-9, 0.45]  # thin PIL: ~ no deflection


def test_paper_semi_infinite_ratios(limiting_peaks):
    pcl, normal, pil = (limiting_peaks[0.5e-3, nu] for nu in (0.0, 0.45, 0.5))
    # paper: 9.29 : 7.41 : 6.97 = 2 : 1.6 : 1.5
    assert 2 * normal / pcl == pytest.approx(1.595, abs=0.02)
    assert 2 * pil / pcl == pytest.approx(1.5, abs=0.02)


# -- symmetries in weak coupling ----------------------------------------------------------------
def test_approach_and_recession_are_opposite_and_linear_in_speed():
    wall = ae.ElasticHalfSpace(1e9, 0.45)
    app = simulate(approach(wall), samples=40)
    rec = simulate(recession(wall), samples=40)
    # same apex heights, reversed order
    assert np.allclose(app.apex_height, rec.apex_height[::-1], rtol=1e-12)
    f_app, f_rec = app.force[1:], rec.force[::-1][1:]
    assert np.abs(f_app + f_rec).max() < 2e-3 * np.abs(f_app).max()
    fast = simulate(approach(wall, v=2 * V), samples=40)
    assert np.abs(fast.force[1:] / app.force[1:] - 2).max() < 2e-3


def test_dlvo_dominated_approach_and_recession_agree():
    # slow motion: the double layer dominates, hydrodynamics is 1e-4 of it
    forces = (ae.DoubleLayer(0.1, concentration=1e-3),)
    wall = ae.ElasticHalfSpace(1e6, 0.45)
    app = simulate(approach(wall, v=1e-10, start=40e-9, end=15e-9, forces=forces), samples=30)
    rec = simulate(recession(wall, v=1e-10, start=15e-9, end=40e-9, forces=forces), samples=30)
    fa, fr = app.force, rec.force[::-1]
    assert np.abs(fa - fr).max() < 1e-3 * np.abs(fa).max()
    assert np.all(app.force_components["double_layer"] > 0)


# -- weak-coupling asymptotes -----------------------------------------------------------------------
@pytest.mark.parametrize("make, moduli, warned", [
    (lambda E: ae.ElasticHalfSpace(E, 0.45), (1e8, 1e9), None),
    (lambda E: ae.ElasticLayer(E, 0.3, 1e-9), (2e5, 2e6), None),
    # 10 nm of a 2-20 kPa gel: the 1 nm, 2-20 Pa layer of the same compliance was a UnitWarning
    (lambda E: ae.ElasticLayer(E, 0.5, 10e-9), (2e3, 2e4), "thin, nearly incompressible layer"),
], ids=["half-space", "thin-compressible", "thin-incompressible"])
def test_force_converges_to_first_order_asymptote(make, moduli, warned):
    """(F - F0) / F1 -> 1 as the wall stiffens.

    The deviation is second order, O(F1 / F0) with an O(10) coefficient, so a
    wall ten times stiffer must cut it at least threefold, down to the floor
    set by the time tolerance (1e-5 of F0 against F1 ~ 1e-4 F0).
    """
    devs, couplings = [], []
    for E in moduli:
        s = approach(make(E))
        # the accurate preset's 1e-5 is out of reach on a thin incompressible layer (the floor below): said
        with pytest.warns(ae.AccuracyWarning, match=warned) if warned else contextlib.nullcontext():
            res = accurate_approach(s.wall)
        F0, F1 = approach_force_first_order(s.probe, s.fluid, s.wall, res.apex_height[-1], V)
        assert abs(F1) > 5e-5 * abs(F0)  # the correction is resolvable
        devs.append(abs((res.force[-1] - F0) / F1 - 1))
        couplings.append(abs(F1 / F0))
    assert devs[0] < 20 * couplings[0]
    assert devs[1] < max(devs[0] / 3, 2.5e-3)


# -- self-convergence on the paper's representative case ---------------------------------------------
@pytest.mark.slow  # 7.5 s; the representative case stays covered by test_representative_case_fast_vs_default
def test_representative_case_self_convergence():
    base = simulate(representative_scene())
    fine = simulate(representative_scene(), preset="accurate")
    for a, b in ((base.force.max(), fine.force.max()), (base.force.min(), fine.force.min()),
                 (np.abs(base.deflection).max(), np.abs(fine.deflection).max())):
        assert abs(a / b - 1) < 1e-3


def test_representative_case_fast_vs_default():
    fast = simulate(representative_scene(), preset="fast")
    base = simulate(representative_scene())
    assert abs(fast.force.max() / base.force.max() - 1) < 1e-2
    assert abs(np.abs(fast.deflection).max() / np.abs(base.deflection).max() - 1) < 1e-2
    assert base.stats.regime == "two-way"
    assert base.stats.steps >= 200 and base.stats.newton_iterations > 0


def test_one_way_and_two_way_agree_in_weak_coupling():
    s = ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.ElasticLayer(17.5e10, 0.45, 5e-6),
                 ae.Oscillation(50e-9, 45e-9, 1.0), (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.1, concentration=1e-3)))
    one = simulate(s, coupling="one-way", samples=60)
    two = simulate(s, coupling="two-way", samples=60)
    assert set(one.regime) == {"one-way"} and set(two.regime) == {"two-way"}
    assert abs(one.force.max() / two.force.max() - 1) < 2e-3
    assert abs(one.deflection.max() / two.deflection.max() - 1) < 2e-3
    auto = simulate(s, preset="fast", samples=60)  # one-way below 0.1 x tolerance = 1e-3
    assert "one-way" in set(auto.regime)


# -- Jacobian ---------------------------------------------------------------------------------------
def test_jacobian_matches_finite_differences():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(1e6, 0.45, 0.5e-6), ae.Oscillation(20e-9, 10e-9, 100.0),
                 (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9)))
    pb = Problem(s, "fast")
    system = System(pb)
    rng = np.random.default_rng(1)
    t = 0.3 / s.motion.frequency
    p = pb.p_scale * 0.1 * rng.standard_normal(pb.N - 1)
    w = 1e-9 * rng.standard_normal(pb.N)
    x = system.join(pressure=p, deflection=w)
    a0, xdot0 = 1e4, 1e-6 * rng.standard_normal(x.size)
    J = system.jacobian(system.evaluate(t, x, a0 * x + xdot0), a0)
    scale = system.scale
    fd = np.empty_like(J)
    for j in range(x.size):
        e = 1e-6 * scale[j]
        xp, xm = x.copy(), x.copy()
        xp[j] += e
        xm[j] -= e
        rp = system.residual(system.evaluate(t, xp, a0 * xp + xdot0))
        rm = system.residual(system.evaluate(t, xm, a0 * xm + xdot0))
        fd[:, j] = (rp - rm) / (2 * e)
    Js, fds = J * scale[None, :], fd * scale[None, :]
    err = np.abs(Js - fds).max(axis=1) / np.abs(fds).max(axis=1)
    assert err.max() < 1e-6


def test_matrix_free_reynolds_residual_is_the_assembled_matrix_times_p():
    # the residual applies A(h) p through the quadrature points; the Jacobian assembles A(h):
    # both must be the same operator (one mobility, h^3 / 12 mu, shared by the two paths)
    from afm_ehd.numerics import RadialGrid
    from afm_ehd.numerics.reynolds import ReynoldsDiscretisation
    grid = RadialGrid.stretched(1e-6, 30e-6)
    rd = ReynoldsDiscretisation(grid, MU)
    rng = np.random.default_rng(3)
    h = 10e-9 + grid.nodes**2 / (2 * R) + 1e-9 * rng.standard_normal(grid.size)
    p = rng.standard_normal(grid.size)
    ref = rd.stiffness(h) @ p
    assert np.abs(rd.stiffness_times(h, p) - ref).max() < 1e-12 * np.abs(ref).max()


# -- outside the model ----------------------------------------------------------------------------------
def test_van_der_waals_snap_in_is_a_documented_event():
    s = approach(ae.ElasticHalfSpace(1e4, 0.45), v=1e-8, start=60e-9, end=2e-9, forces=(ae.VanDerWaals(1e-19),))
    with pytest.raises(OutsideModelError) as info:
        simulate(s, samples=50)
    exc = info.value
    assert isinstance(exc, (SnapInError, GapClosedError))
    assert exc.time is not None and 0 < exc.time < s.motion.duration
    assert exc.gap is not None and np.isfinite(exc.gap)
    part = exc.partial
    assert part is not None and len(part.time) >= 2
    assert np.all(np.isfinite(part.force)) and np.all(np.isfinite(part.deflection))


def test_snap_in_at_rest_is_reported_at_time_zero():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e3, 0.45), ae.Oscillation(3e-9, 1e-9, 1.0),
                 (ae.VanDerWaals(1e-19),))
    with pytest.raises(SnapInError) as info:
        simulate(s)
    assert info.value.time == 0.0


# -- outputs ------------------------------------------------------------------------------------------------
def test_written_file_round_trips_and_profiles(tmp_path):
    s = representative_scene()
    path = tmp_path / "run.h5"
    t_prof = [0.25, 0.5]
    res = ae.simulate(s, preset="fast", samples=40, profile_times=t_prof, output=path)
    back = read_result(path)
    assert np.array_equal(back.time, res.time) and np.array_equal(back.force, res.force)
    assert back.scene == s and back.stats.to_dict() == res.stats.to_dict()
    assert res.profiles["pressure"].shape == (2, res.profiles["r"].size)
    assert np.allclose(res.profiles["time"], t_prof)
    assert np.array_equal(back.profiles["deflection"], res.profiles["deflection"])
    with pytest.raises(FileExistsError):
        ae.simulate(s, preset="fast", samples=40, output=path)


def test_partial_file_survives_an_event(tmp_path):
    s = approach(ae.ElasticHalfSpace(1e4, 0.45), v=1e-8, start=60e-9, end=2e-9, forces=(ae.VanDerWaals(1e-19),))
    path = tmp_path / "snap.h5"
    with pytest.raises(OutsideModelError):
        ae.simulate(s, samples=50, output=path)
    part = read_result(path, allow_incomplete=True)
    assert len(part.time) >= 2 and np.all(np.isfinite(part.force))


# -- bad input -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(preset="best"), ValueError, "preset"),
    (dict(rtol=0.0), ValueError, "rtol"),
    (dict(rtol=2.0), ValueError, "rtol"),
    (dict(rtol=np.nan), ValueError, "rtol"),
    (dict(samples=3), ValueError, "samples"),
    (dict(samples=10.5), TypeError, "samples"),
    (dict(coupling="strong"), ValueError, "coupling"),
    (dict(profile_times=[5.0]), ValueError, "profile_times"),
    (dict(profile_times=[-1.0]), ValueError, "profile_times"),
])
def test_bad_arguments(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        simulate(representative_scene(), **kwargs)


def test_scene_must_be_a_scene():
    with pytest.raises(TypeError, match="scene"):
        simulate({"probe": 1})


def test_deflection_converges_to_one_way_deflection():
    """First order in compliance, the deflection is the one-way w = K p_rigid."""
    devs = []
    for E in (1e8, 1e9):
        wall = ae.ElasticHalfSpace(E, 0.45)
        res = accurate_approach(wall)
        Z = res.apex_height[-1]
        ell = math.sqrt(2 * R * Z)
        p_axis = 3 * MU * R * V / Z**2
        w0 = wall.deflection(lambda r: p_axis / (1 + r**2 / ell**2) ** 2, [0.0], length_scale=ell)[0]
        devs.append(abs(res.deflection[-1] / w0 - 1))
    assert devs[0] < 0.05 and devs[1] < devs[0] / 3


@pytest.mark.parametrize("frequency", [1e-4, 1e5])
def test_frequency_extremes_and_large_amplitude(frequency):
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(1e6, 0.45, 1e-6),
                 ae.Oscillation(20e-9, 0.95 * 20e-9, frequency, cycles=1.5))
    res = simulate(s, samples=100)
    assert res.stats.message == "completed"
    for a in (res.force, res.deflection, res.gap):
        assert np.all(np.isfinite(a))
    assert res.gap.min() > 0
    # approach half of the cycle is repulsive when hydrodynamics dominates
    approaching = res.time < 0.5 / frequency
    assert res.force[approaching][1:].min() > 0


def test_large_deflection_warns_with_the_figure():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(2e3, 0.45, 10e-9), ae.Approach(60e-9, 10e-9, 1e-6))
    with pytest.warns(ae.ModelValidityWarning, match=r"peak deflection is [0-9.]+ of"):
        simulate(s, preset="fast", samples=20)


def test_progress_bar_runs(capsys):
    res = simulate(approach(ae.ElasticHalfSpace(1e6, 0.45)), samples=20, progress=True)
    assert res.stats.message == "completed"
