"""Probe profiles: the exact sphere and the blunted cone beside the paraboloid.

Rigid-wall drags against an independent mpmath quadrature of the
axisymmetric Reynolds solution, the approach to Taylor's law, the sphere
limit of the blunted cone, soft walls (exact vs paraboloid), the far-field
Jacobians, describe(), files and bad input.
"""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.io.scene_toml import SceneFileError, scene_from_toml, scene_to_toml
from afm_ehd.physics import profiles
from afm_ehd.scene.bodies import BluntedCone
from afm_ehd.scene.scene import profile_groups
from afm_ehd.solvers._setup import discretise
from afm_ehd.solvers.problem import Problem
from afm_ehd.solvers.state import System
from jacobian_check import jacobian_error

R, MU = 10e-6, 1e-3
FREQ = 10.0


def mp_drag(height, a, gap, breaks=(), dps=25):
    """Rigid-wall drag coefficient F / (mu V) of the profile ``height`` (mpmath), p(a) = 0.

    p(r) = 6 mu V int_r^a s / h^3 ds and F = 2 pi int_0^a p r dr; integrated by
    parts (p(a) = 0) F = 6 pi mu V int_0^a r^3 / h^3 dr, a single integral that
    mpmath evaluates to ``dps`` digits on intervals split at the lubrication
    radius's multiples and at the profile's breakpoints.
    """
    with mp.workdps(dps):
        gap, a = mp.mpf(gap), mp.mpf(a)
        c = mp.sqrt(2 * R * gap)
        pts = sorted({mp.mpf(0), a, *(mp.mpf(b) for b in breaks if 0 < b < a),
                      *(c * 2**j for j in range(-1, 12) if c * 2**j < a)})
        return float(6 * mp.pi * mp.quad(lambda r: r**3 / (gap + height(r)) ** 3, pts))


def mp_sphere(r):
    big = mp.mpf(R)
    return big - mp.sqrt(big * big - r * r)


def mp_cone(tip, alpha):
    r_t, f_t = tip * mp.cos(alpha), tip * (1 - mp.sin(alpha))

    def f(r):
        return tip - mp.sqrt(tip * tip - r * r) if r <= r_t else f_t + (r - r_t) / mp.tan(alpha)
    return f


def rigid_drag(probe, gap):
    """Drag coefficient F / (mu V) from linear_response on a rigid wall (G'' = mu omega F/(mu V))."""
    g = ae.linear_response(probe, ae.Fluid(MU), ae.RigidWall(), [gap], [FREQ])
    return float(g.G_loss.iloc[0]) / (MU * 2 * math.pi * FREQ)


def taylor(gap, radius=R):
    return 6 * math.pi * radius**2 / gap


# -- profiles ---------------------------------------------------------------------------------------
def test_profile_functions_against_mpmath_and_each_other():
    r = np.array([0.0, 1e-9, 1e-7, 3e-6, 9.9e-6, R])
    with mp.workdps(30):
        ref = np.array([float(mp_sphere(mp.mpf(x))) for x in r])
    assert np.allclose(profiles.sphere_height(r, R), ref, rtol=1e-14, atol=1e-30)
    assert np.allclose(profiles.sphere_height(r[:3], R), r[:3] ** 2 / (2 * R), rtol=1e-9)  # the apex is a paraboloid
    alpha = math.radians(30)
    cone = BluntedCone(R, alpha, 5 * R)
    r_t = cone.transition_radius
    # tangent at the transition: height and slope continuous, the slope is cot(alpha) there
    for f in (cone.height, cone.slope):
        below, above = float(f(r_t * (1 - 1e-12))), float(f(r_t * (1 + 1e-12)))
        assert abs(below - above) <= 1e-9 * abs(above)
    assert float(cone.slope(r_t)) == pytest.approx(1 / math.tan(alpha), rel=1e-12)
    # lubrication_radius inverts the height
    for probe in (ae.Sphere(R), ae.Sphere(R, "exact"), cone):
        for h in (1e-9, 1e-7, 2e-6, 4e-6):
            assert float(probe.height(probe.lubrication_radius(h))) == pytest.approx(h, rel=1e-12)
    assert ae.Sphere(R).lubrication_radius(1e-8) == math.sqrt(2 * R * 1e-8)


def test_paraboloid_discretisation_is_the_old_one():
    # the default path: no far-field object, the gap shape is the same floating-point expression as before
    disc = discretise(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), 1e-8, 1e-7)
    assert disc.far is None
    assert np.array_equal(disc.shape, disc.grid.nodes**2 / (2.0 * R))
    ex = discretise(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.RigidWall(), 1e-8, 1e-7)
    assert ex.grid.r_max <= 0.5 * R < disc.grid.r_max  # the exact sphere's grid stays inside r < R
    cone = BluntedCone(R, math.radians(60), 5 * R)
    cd = discretise(cone, ae.Fluid(MU), ae.RigidWall(), 1e-8, 1e-7)
    assert np.any(np.isclose(cd.grid.edges, cone.transition_radius, rtol=1e-14, atol=0))  # kink at a panel edge


# -- rigid-wall drag ------------------------------------------------------------------------------
@pytest.mark.parametrize("gap", [1e-7, 1e-8, 1e-9])
def test_exact_sphere_drag_against_mpmath(gap):
    ref = mp_drag(mp_sphere, R, gap)
    assert rigid_drag(ae.Sphere(R, "exact"), gap) / ref - 1 == pytest.approx(0, abs=1e-8)


def test_exact_sphere_drag_approaches_taylor_like_d_over_r():
    # F / F_Taylor - 1 = (D/R) (3.5 - 3 ln(R/D)) + O((D/R)^2 ln(R/D)), from the closed form of the
    # integral in the gap q = h: int_D^(D+R) (r^2 (q)) (D + R - q) / q^3 dq
    for gap in (1e-7, 1e-8, 1e-9):
        eps = gap / R
        rel = mp_drag(mp_sphere, R, gap) / taylor(gap) - 1
        assert abs(rel - eps * (3.5 - 3 * math.log(1 / eps))) < eps**2 * (3 * math.log(1 / eps) + 10)
        assert abs(rigid_drag(ae.Sphere(R, "exact"), gap) / taylor(gap) - 1 - rel) < 1e-8
    assert rigid_drag(ae.Sphere(R), 1e-8) / taylor(1e-8) - 1 == pytest.approx(0, abs=1e-8)


@pytest.mark.parametrize("degrees, outer", [(30, 3 * R), (80, 3 * R)])
def test_blunted_cone_drag_against_mpmath(degrees, outer):
    alpha = math.radians(degrees)
    cone = BluntedCone(R, alpha, outer)
    with mp.workdps(25):
        ref = mp_drag(mp_cone(mp.mpf(R), mp.mpf(alpha)), outer, 1e-8, breaks=(cone.transition_radius,))
    assert rigid_drag(cone, 1e-8) / ref - 1 == pytest.approx(0, abs=1e-8)


def test_blunted_cone_tends_to_the_sphere_when_the_cone_starts_far_out():
    # transition radius 0.87 R >> sqrt(2 R D): the cone only changes the gap where h ~ R, which adds an
    # O(mu V R) drag to the O(mu V R^2 / D) of the cap: the difference falls like D/R
    cone = BluntedCone(R, math.radians(30), 3 * R)
    ratios = [(rigid_drag(cone, g) / rigid_drag(ae.Sphere(R, "exact"), g) - 1) / (g / R) for g in (1e-8, 1e-9)]
    assert 0 < ratios[0] < 5 and ratios[1] == pytest.approx(ratios[0], rel=0.05)
    # a 10 degree cone ending at r = R differs from the sphere only on [0.985 R, R]
    thin = BluntedCone(R, math.radians(10), R)
    assert abs(rigid_drag(thin, 1e-8) / rigid_drag(ae.Sphere(R, "exact"), 1e-8) - 1) < 1e-2 * 1e-8 / R


def test_time_domain_approach_uses_the_profile():
    V = 1e-6
    for probe, f in ((ae.Sphere(R, "exact"), mp_sphere),
                     (BluntedCone(R, math.radians(30), 3 * R), mp_cone(mp.mpf(R), mp.mpf(math.radians(30))))):
        scene = ae.Scene(probe, ae.Fluid(MU), ae.RigidWall(), ae.Approach(100e-9, 10e-9, V))
        res = ae.simulate(scene, samples=8)
        a = probe.domain_radius
        for Z, F in zip(res.apex_height[1:], res.force[1:]):
            ref = MU * V * mp_drag(f, a, float(Z), breaks=probe.breakpoints)
            assert F / ref - 1 == pytest.approx(0, abs=1e-6)


# -- soft walls ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("modulus", [1e6, 1e8])
def test_half_space_exact_vs_paraboloid_differs_like_the_rigid_drag(modulus):
    # D << R: the exact sphere's gap is wider than the paraboloid's by ~ r^2 / (4 R^2) of itself, so both
    # G' and G'' drop, by about the rigid drag's relative difference (D/R) (3 ln(R/D) - 3.5); a soft wall
    # spreads the pressure to sqrt(2 R D_c) (D_c ~ 1.5 nm for 1 MPa at 100 Hz), which raises it at D ~ D_c
    wall = ae.ElasticHalfSpace(modulus, 0.5)
    gaps = [1e-9, 1e-8]  # ascending, the frame's row order
    par = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, gaps, [100.0])
    ex = ae.linear_response(ae.Sphere(R, "exact"), ae.Fluid(MU), wall, gaps, [100.0])
    rigid = []
    for i, D in enumerate(gaps):
        rigid.append(abs(mp_drag(mp_sphere, R, D) / taylor(D) - 1))
        rel_loss = float(ex.G_loss.iloc[i] / par.G_loss.iloc[i]) - 1
        rel_storage = float(ex.G_storage.iloc[i] / par.G_storage.iloc[i]) - 1
        assert -3 * rigid[i] < rel_loss < -0.5 * rigid[i]
        assert -3 * rigid[i] < rel_storage < -0.2 * rigid[i]
    assert rigid[0] < 0.2 * rigid[1]  # and the difference vanishes as D/R -> 0


def test_simulate_small_oscillation_matches_linear_response_for_the_exact_sphere():
    wall = ae.ElasticHalfSpace(1e6, 0.5)
    probe = ae.Sphere(R, "exact")
    D, h0, f = 20e-9, 0.2e-9, 100.0
    res = ae.simulate(ae.Scene(probe, ae.Fluid(MU), wall, ae.Oscillation(D, h0, f, cycles=2)), samples=64,
                      tolerance=1e-4)
    t, F = np.asarray(res.time), np.asarray(res.force)
    last = t >= 1 / f
    basis = np.column_stack([np.cos(2 * np.pi * f * t[last]), np.sin(2 * np.pi * f * t[last]), np.ones(last.sum())])
    c, s, _ = np.linalg.lstsq(basis, F[last], rcond=None)[0]
    g = ae.linear_response(probe, ae.Fluid(MU), wall, [D], [f])
    # F = -(G' cos - G'' sin) h0 for Z = D + h0 cos(omega t); the exact sphere's G' and G'' differ from
    # the paraboloid's by 2-3 % here, well outside these tolerances (measured 5e-4 and 3e-5)
    assert -c / h0 == pytest.approx(float(g.G_storage.iloc[0]), rel=3e-3)
    assert s / h0 == pytest.approx(float(g.G_loss.iloc[0]), rel=5e-4)


def far_field_jacobian_error(scene):
    pb = Problem(scene, "fast")
    system = System(pb)
    rng = np.random.default_rng(5)
    t = 0.3 / scene.motion.frequency
    parts = dict(pressure=pb.p_scale * 0.1 * rng.standard_normal(pb.N - 1))
    if not pb.rigid:
        parts["deflection"] = 1e-9 * rng.standard_normal(pb.N)
    if scene.cantilever is not None:
        parts["apex"] = 18e-9
    x = system.join(**parts)
    a0, xdot0 = 1e4, 1e-6 * rng.standard_normal(x.size)
    return jacobian_error(system, t, x, a0, xdot0)


@pytest.mark.parametrize("probe", [ae.Sphere(R, "exact"), BluntedCone(R, math.radians(45), 2 * R)],
                         ids=["exact", "cone"])
def test_far_field_jacobian_matches_finite_differences(probe):
    laws = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))
    scene = ae.Scene(probe, ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 10e-9, 100.0), laws,
                     cantilever=ae.Cantilever(0.3, 2e-9))
    assert far_field_jacobian_error(scene) < 1e-6


def test_surface_forces_beyond_the_grid_for_other_profiles():
    # the grid part plus the far-field quadrature against mpmath for a rigid exact sphere at rest
    law = ae.DoubleLayer(0.05, debye_length=200e-9)  # long-ranged: a good part lies beyond the grid
    D = 50e-9
    g = ae.linear_response(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.RigidWall(), [D], [FREQ], [law])
    with mp.workdps(20):
        pts = [mp.mpf(0), mp.mpf(1e-6), mp.mpf(3e-6), mp.mpf(R)]
        ref = float(2 * mp.pi * mp.quad(lambda r: float(law.pressure(float(D + mp_sphere(r)))) * r, pts))
    assert float(g.static_force.iloc[0]) == pytest.approx(ref, rel=1e-8)


# -- describe, files ---------------------------------------------------------------------------------
def test_describe_reports_the_profile_and_the_paraboloid_error():
    motion = ae.Approach(100e-9, 10e-9, 1e-6)
    d = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), motion).describe()
    r = 10 * math.sqrt(2 * R * 10e-9)
    gap_err = (10e-9 + r * r / (2 * R)) / (10e-9 + R - math.sqrt(R * R - r * r)) - 1
    assert d.groups["paraboloid gap error"][0] == pytest.approx(gap_err, rel=1e-10)
    assert d.groups["paraboloid gap error"][0] == pytest.approx(-r * r / (4 * R * R), rel=0.1)  # too narrow
    assert d.groups["paraboloid drag error"][0] == pytest.approx(taylor(10e-9) / mp_drag(mp_sphere, R, 10e-9) - 1,
                                                                 rel=1e-8)
    ex = ae.Scene(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.RigidWall(), motion).describe()
    assert "exact profile" in ex.title
    assert ex.groups["exact sphere drag / Taylor - 1"][0] == pytest.approx(
        mp_drag(mp_sphere, R, 10e-9) / taylor(10e-9) - 1, rel=1e-8)
    cone = ae.Scene(BluntedCone(R, math.radians(60), 2 * R), ae.Fluid(MU), ae.RigidWall(), motion).describe()
    assert "blunted cone" in cone.title and "blunted cone drag / Taylor - 1" in cone.groups
    assert set(profile_groups(ae.Sphere(R), 1e-8, 1e-7)) == {"paraboloid gap error", "paraboloid drag error"}


@pytest.mark.parametrize("probe", [ae.Sphere(R), ae.Sphere(R, "exact"), BluntedCone(R, math.radians(60), 2 * R)],
                         ids=["paraboloid", "exact", "cone"])
def test_probes_round_trip_through_scene_toml_and_results(probe, tmp_path):
    scene = ae.Scene(probe, ae.Fluid(MU), ae.RigidWall(), ae.Approach(100e-9, 20e-9, 1e-6))
    text = scene_to_toml(scene)
    assert scene_from_toml(text) == scene
    assert ae.Scene.from_dict(scene.to_dict()) == scene
    res = ae.simulate(scene, samples=8)
    ae.write_result(res, tmp_path / "r.h5")
    back = ae.io.read_result(tmp_path / "r.h5")
    assert back.scene.probe == probe and np.array_equal(back.force, res.force)


def test_old_probe_tables_still_read():
    assert ae.Sphere(R).to_dict() == {"radius": R}  # files written before profiles existed hold this
    text = scene_to_toml(ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.Approach(1e-7, 2e-8, 1e-6)))
    assert "profile" not in text


# -- bad input --------------------------------------------------------------------------------------
@pytest.mark.parametrize("make, word", [
    (lambda: ae.Sphere(R, "cone"), "profile must be one of"),
    (lambda: ae.Sphere(-1.0, "exact"), "radius must be > 0"),
    (lambda: BluntedCone(R, 0.0, 2 * R), "half_angle must be in (0, pi/2)"),
    (lambda: BluntedCone(R, math.pi / 2, 2 * R), "half_angle must be in (0, pi/2)"),
    (lambda: BluntedCone(R, 30.0, 2 * R), "half_angle must be in (0, pi/2)"),  # degrees by mistake
    (lambda: BluntedCone(R, math.nan, 2 * R), "half_angle must be finite"),
    (lambda: BluntedCone(0.0, 0.5, 2 * R), "tip_radius must be > 0"),
    (lambda: BluntedCone(R, math.radians(30), 0.5 * R), "outer_radius must be > the transition radius"),
    (lambda: ae.Sphere(R, "exact").height(1.5 * R), "r must lie in [0, 1e-05]"),
    (lambda: ae.Sphere(R, "exact").slope(R), "r must lie in [0, 1e-05)"),
    (lambda: BluntedCone(R, 0.5, 2 * R).height(-1.0), "r must lie in [0, 2e-05]"),
])
def test_bad_probe_input_names_the_parameter(make, word):
    with pytest.raises(ValueError) as err:
        make()
    assert word in str(err.value)


def test_bad_probe_files_and_closed_forms():
    with pytest.raises(SceneFileError, match=r"probe.probe.*unknown probe 'pyramid'"):
        scene_from_toml("[probe]\nprobe = 'pyramid'\nradius = 1e-5\n[fluid]\nviscosity = 1e-3\n"
                              "[wall]\nwall = 'rigid'\n[motion]\nmotion = 'approach'\nstart_gap = 1e-7\n"
                              "end_gap = 2e-8\nspeed = 1e-6\n")
    with pytest.raises(SceneFileError, match="half_angle"):
        scene_from_toml("[probe]\nprobe = 'blunted_cone'\ntip_radius = 1e-5\nhalf_angle = 2.0\n"
                              "outer_radius = 2e-5\n[fluid]\nviscosity = 1e-3\n[wall]\nwall = 'rigid'\n"
                              "[motion]\nmotion = 'approach'\nstart_gap = 1e-7\nend_gap = 2e-8\nspeed = 1e-6\n")
    from afm_ehd.solvers.asymptotes import approach_force_first_order
    with pytest.raises(ValueError, match="paraboloid"):
        approach_force_first_order(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.5), 1e-8, 1e-6)
    with pytest.raises(TypeError, match="Sphere or BluntedCone"):
        ae.linear_response("sphere", ae.Fluid(MU), ae.RigidWall(), [1e-8], [1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(TypeError, match="probe must be one of Sphere, BluntedCone"):
            ae.Scene(R, ae.Fluid(MU), ae.RigidWall(), ae.Approach(1e-7, 2e-8, 1e-6))


def test_linear_response_on_refuses_a_grid_built_for_another_profile():
    from afm_ehd.solvers._setup import Discretisation
    from afm_ehd.solvers.linear_response import linear_response_on

    fluid, wall = ae.Fluid(MU), ae.RigidWall()
    exact = discretise(ae.Sphere(R, "exact"), fluid, wall, 1e-8, 1e-7)
    with pytest.raises(ValueError, match="built for the probe"):
        linear_response_on(exact, ae.Sphere(R), fluid, wall, [1e-8], [FREQ])
    # a grid built by hand (no probe recorded) serves only the paraboloid
    par = discretise(ae.Sphere(R), fluid, wall, 1e-8, 1e-7)
    bare = Discretisation(par.grid, par.reynolds, par.deflection, par.area_weights, R)
    assert np.array_equal(bare.shape, par.shape)
    with pytest.raises(ValueError, match="built for the probe"):
        linear_response_on(bare, ae.Sphere(R, "exact"), fluid, wall, [1e-8], [FREQ])
    g = linear_response_on(bare, ae.Sphere(R), fluid, wall, [1e-8], [FREQ])
    assert float(g.G_loss.iloc[0]) / (MU * 2 * math.pi * FREQ) == pytest.approx(taylor(1e-8), rel=1e-8)
