"""The sphere on a massless cantilever: against an independent ODE, limits, events, files."""
import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

import afm_ehd as ae
from afm_ehd.solvers.problem import Problem
from afm_ehd.solvers.state import System
from reference_cantilever import cantilever_reference
from jacobian_check import jacobian_error

R, MU = 10e-6, 1e-3
DLVO = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))


def rigid_scene(k, motion=None, laws=DLVO, offset=0.0):
    motion = motion or ae.Approach(60e-9, 10e-9, 1e-5)
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), motion, laws, cantilever=ae.Cantilever(k, offset))


@pytest.mark.parametrize("k, offset", [(1.0, 0.0), (0.05, 5e-9)])
def test_rigid_wall_matches_independent_ode(k, offset):
    # the acceptance: 1e-4 against our own Reynolds + Derjaguin DLVO + spring ODE (Radau, rtol 1e-11)
    s = rigid_scene(k, offset=offset)
    res = ae.simulate(s, tolerance=1e-4, initial="rest", samples=20)
    m = s.motion
    ref = cantilever_reference(radius=R, viscosity=MU, k=k, base=lambda t: float(m.apex_height(t)), base_velocity=None,
                               t_eval=res.time, offset=offset, laws=DLVO)
    assert np.abs(res.force - ref["force"]).max() / np.abs(ref["force"]).max() < 1e-4
    assert np.abs(res.apex_height - ref["apex_height"]).max() / ref["apex_height"].min() < 1e-4
    # the columns obey the stated conventions: d = Z - Z_base - offset, F = k d
    np.testing.assert_allclose(res.base_height, m.apex_height(res.time), rtol=1e-15)
    np.testing.assert_allclose(res.cantilever_deflection, res.apex_height - res.base_height - offset, rtol=0,
                               atol=1e-15 * m.max_gap)
    np.testing.assert_allclose(res.force, k * res.cantilever_deflection, rtol=1e-6, atol=1e-9 * np.abs(res.force).max())


def test_stiff_spring_reduces_to_prescribed_apex_like_one_over_k():
    m = ae.Approach(60e-9, 10e-9, 1e-5)
    laws = (ae.DoubleLayer(0.05, debye_length=5e-9),)
    ref = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), m, laws), samples=20)
    errs = []
    for k in (10.0, 100.0, 1000.0):
        res = ae.simulate(rigid_scene(k, m, laws), samples=20, tolerance=1e-4)
        errs.append(np.abs(res.force - ref.force).max() / np.abs(ref.force).max())
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(7.0 < q < 13.0 for q in ratios), (errs, ratios)  # error ~ 1/k
    assert errs[-1] < 3e-3


def test_soft_spring_jumps_to_contact_as_a_named_event():
    k, A = 0.01, 1e-20
    s = rigid_scene(k, ae.Approach(30e-9, 3e-9, 1e-8), (ae.VanDerWaals(A),))  # slow: quasi-static
    with pytest.raises(ae.SnapInError) as info:
        ae.simulate(s, samples=50)
    exc = info.value
    assert not isinstance(exc, ae.SnapOffError) and "jump-to-contact" in str(exc)
    # static instability of k (Z - Z_rest) = -A R / 6 Z^2: A R / (3 Z^3) = k
    z_jump = (A * R / (3 * k)) ** (1 / 3)
    assert 0.9 * z_jump < exc.gap < 1.01 * z_jump
    assert 0 < exc.time < s.motion.duration
    part = exc.partial
    assert part is not None and len(part.time) >= 10 and np.all(np.isfinite(part.force))
    assert np.all(part.cantilever_deflection < 0)  # pulled towards the wall (drag is negligible this slowly)


def test_pull_off_from_an_adhesive_minimum_is_a_named_snap_off():
    # high salt (Debye length 1 nm): the double layer holds the sphere off the wall at ~6 nm while van der Waals
    # pulls it back; retracting the base slowly (quasi-static: drag shifts Z by ~0.02 nm) stretches the spring
    # until the balance k (Z - Z_base) = F(Z) folds where dF/dZ = -2 pi R P(Z) = k, on the far side of the
    # force's minimum
    k, laws = 0.01, (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=1e-9))
    s = rigid_scene(k, ae.Recession(4e-9, 40e-9, 1e-9), laws)
    with pytest.raises(ae.SnapOffError) as info:
        ae.simulate(s, samples=600, initial="rest")
    exc = info.value
    assert "snap-off" in str(exc)

    def margin(z):
        return k + 2 * math.pi * R * sum(float(law.pressure(z)) for law in laws)

    z_fold = brentq(margin, 7.5e-9, 10e-9, xtol=1e-15)       # inner edge of the unstable band 8.2 - 14.9 nm
    assert abs(exc.gap / z_fold - 1) < 5e-3, (exc.gap, z_fold)
    force_fold = sum(float(law.derjaguin_force(z_fold, R)) for law in laws)
    base_fold = z_fold - force_fold / k                         # where the base is when the fold is reached
    assert abs(s.motion.apex_height(exc.time) / base_fold - 1) < 5e-3
    part = exc.partial
    assert part is not None and np.all(np.isfinite(part.force)) and np.all(part.cantilever_deflection[-10:] < 0)


def test_unstable_rest_state_is_snap_in_at_time_zero():
    s = rigid_scene(1e-4, ae.Approach(10e-9, 5e-9, 1e-6), (ae.VanDerWaals(1e-20),))
    with pytest.raises(ae.SnapInError) as info:
        ae.simulate(s, samples=20)
    assert info.value.time == 0.0


@pytest.mark.slow  # ~7 s alone (the layer operator); a half-space cantilever run is in test_measured_motion
def test_soft_wall_cantilever_converges_under_refined_tolerance():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(1e6, 0.45, 1e-6), ae.Approach(60e-9, 10e-9, 1e-5),
                 (ae.DoubleLayer(0.05, debye_length=5e-9),), cantilever=ae.Cantilever(0.5))
    coarse = ae.simulate(s, tolerance=1e-2, samples=16)
    fine = ae.simulate(s, tolerance=1e-4, samples=16)
    assert set(fine.regime) == {"two-way"}
    scale = np.abs(fine.force).max()
    assert np.abs(coarse.force - fine.force).max() / scale < 1e-2
    assert np.abs(coarse.deflection - fine.deflection).max() / np.abs(fine.deflection).max() < 1e-2
    assert np.all(fine.deflection[1:] > 0)  # repulsion pushes the wall away


def test_jacobian_with_cantilever_matches_finite_differences():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 10e-9, 100.0),
                 DLVO, cantilever=ae.Cantilever(0.3, 2e-9))
    pb = Problem(s, "fast")
    system = System(pb)
    rng = np.random.default_rng(3)
    t = 0.3 / s.motion.frequency
    x = system.join(pressure=pb.p_scale * 0.1 * rng.standard_normal(pb.N - 1),
                    deflection=1e-9 * rng.standard_normal(pb.N), apex=18e-9)
    a0, xdot0 = 1e4, 1e-6 * rng.standard_normal(x.size)
    assert jacobian_error(system, t, x, a0, xdot0) < 1e-6


def test_cantilever_result_round_trips_through_files(tmp_path):
    s = rigid_scene(1.0, laws=())
    res = ae.simulate(s, samples=10, output=tmp_path / "run.h5")
    for back in (ae.read_result(tmp_path / "run.h5"), _rewritten(res, tmp_path / "copy.h5")):
        assert back.scene == s and back.scene.cantilever == ae.Cantilever(1.0)
        np.testing.assert_array_equal(back.base_height, res.base_height)
        np.testing.assert_array_equal(back.cantilever_deflection, res.cantilever_deflection)
        np.testing.assert_array_equal(back.force, res.force)
    df = res.to_dataframe()
    assert {"base_height", "cantilever_deflection"} <= set(df.columns)
    assert df.attrs["units"]["cantilever_deflection"] == "m"
    assert ae.Scene.from_dict(s.to_dict()) == s


def _rewritten(res, path):
    ae.write_result(res, path)
    return ae.read_result(path)


def test_cantilever_and_scene_validation():
    with pytest.raises(ValueError, match="spring_constant"):
        ae.Cantilever(-1.0)
    with pytest.raises(ValueError, match="offset"):
        ae.Cantilever(1.0, math.nan)
    with pytest.raises(TypeError, match="cantilever"):
        ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.Approach(60e-9, 10e-9, 1e-5), cantilever=1.0)
    with pytest.raises(ValueError, match="largest base height plus the cantilever offset"):
        rigid_scene(1.0, offset=-70e-9)  # the whole motion past the wall (a base passing it is accepted)
    with pytest.raises(ValueError, match="cantilever"):
        ae.Result(rigid_scene(1.0), [0.0], [1e-8], [1e-8], [0.0], [0.0], {"h": [0.0]}, {"h": [0.0]}, "rigid", None,
                  ae.SolverStats(0, 0, 0, 0, 0.0, "rigid", 1e-3))
    text = str(rigid_scene(0.2).describe())
    assert "cantilever k = 0.2 N/m" in text and "F = k d" in text
    assert ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.Approach(60e-9, 10e-9, 1e-5)).cantilever is None
