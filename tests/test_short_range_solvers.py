"""Solvers with an oscillatory solvation law: the static force law is multi-valued on a cantilever.

A sphere on a cantilever approaching a rigid wall through the layering
oscillations at 1-4 molecular diameters either follows its branch (stiff
spring: the force is the closed-form Derjaguin force, and agrees with an
independent scipy ODE, tests/reference_cantilever.py) or ends in the named
SnapInError (SnapOffError on the way out) at the analytic fold, where the
spring constant equals the force gradient dF/dZ = -2 pi R p(Z). Never NaN,
never a hang.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import afm_ehd as ae
from reference_cantilever import cantilever_reference

R, MU, V = 1e-6, 1e-3, 1e-9
LAW = ae.Solvation(3e7, 0.4e-9, 0.4e-9)


def scene(k, motion):
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), motion, (LAW,), ae.Cantilever(k))


def fold(k, Z0, direction):
    """First apex height from Z0 (moving down: direction -1, up: +1) where k = dF/dZ = -2 pi R p(Z)."""
    margin = lambda Z: k + 2 * math.pi * R * float(LAW.pressure(Z))  # noqa: E731
    Z = np.arange(Z0, 0.35e-9 if direction < 0 else Z0 + 2e-9, direction * 1e-12)
    i = int(np.argmax([margin(z) <= 0 for z in Z]))
    assert i > 0
    return brentq(margin, min(Z[i - 1], Z[i]), max(Z[i - 1], Z[i]), xtol=1e-18, rtol=1e-14)


def test_stiff_cantilever_follows_the_branch_through_the_layers():
    """k = 200 N/m beats the largest gradient (54 N/m at 0.5 nm): the force follows the Derjaguin law."""
    motion = ae.Approach(start_gap=1.6e-9, end_gap=0.5e-9, speed=V)  # 4 to 1.25 molecular diameters
    res = ae.simulate(scene(200.0, motion), samples=200)
    assert np.all(np.isfinite(res.force)) and np.all(np.isfinite(res.apex_height))
    # it went through the oscillations: the force changes sign at least four times
    assert np.count_nonzero(np.diff(np.sign(res.force))) >= 4
    ref = cantilever_reference(radius=R, viscosity=MU, k=200.0, base=lambda t: 1.6e-9 - V * t, base_velocity=None,
                               t_eval=res.time, laws=(LAW,))
    F_max = np.abs(ref["force"]).max()
    assert np.abs(res.force - ref["force"]).max() < 1e-3 * F_max
    assert np.abs(res.apex_height - ref["apex_height"]).max() < 1e-3 * LAW.molecular_diameter
    # quasi-static: the force is the closed-form Derjaguin force at the apex height (viscous force ~1e-5 of it)
    assert np.abs(res.force - LAW.derjaguin_force(res.apex_height, R)).max() < 1e-3 * F_max


# k = 20 N/m is also (from 3 diameters) the hard case "sim solvation oscillations at 1-3 sigma, k = 20 N/m"
@pytest.mark.parametrize("k", [1.0, pytest.param(20.0, marks=pytest.mark.slow)])
def test_soft_cantilever_snaps_in_at_the_analytic_fold(k):
    """k = 1 N/m jumps at the first attractive layer; k = 20 N/m follows two layers and jumps at a deeper one."""
    motion = ae.Approach(start_gap=1.6e-9, end_gap=0.5e-9, speed=V)
    with pytest.raises(ae.SnapInError, match="jump-to-contact") as err:
        ae.simulate(scene(k, motion), preset="fast")
    exc = err.value
    assert type(exc) is ae.SnapInError
    Z_fold = fold(k, 1.6e-9, -1)
    assert abs(exc.gap - Z_fold) < 1e-3 * LAW.molecular_diameter, (exc.gap, Z_fold)
    part = exc.partial
    assert len(part) >= 2 and np.all(np.isfinite(part.force))
    # up to the jump the sphere was on the branch: spring force = Derjaguin force at its apex height
    assert np.abs(part.force - LAW.derjaguin_force(part.apex_height, R)).max() < 1e-2 * np.abs(part.force).max()
    if k == 20.0:
        assert exc.gap < 1.6e-9 - 2 * LAW.molecular_diameter  # two layers passed before the jump


def test_retraction_snaps_off_at_the_analytic_fold():
    k = 20.0
    motion = ae.Recession(start_gap=0.5e-9, end_gap=1.6e-9, speed=V)
    with pytest.raises(ae.SnapOffError, match="snap-off") as err:
        ae.simulate(scene(k, motion), preset="fast")
    Z0 = 0.5e-9 + float(LAW.derjaguin_force(0.5e-9, R)) / k  # near the rest state at the start
    Z_fold = fold(k, Z0, +1)
    assert abs(err.value.gap - Z_fold) < 1e-3 * LAW.molecular_diameter


def test_linear_response_on_a_rigid_wall_is_the_force_gradient():
    """Rigid wall: the storage stiffness is -dF/dD = 2 pi R p(D), which changes sign layer by layer."""
    gaps = [0.6e-9, 0.8e-9, 1.0e-9, 1.2e-9, 2.0e-9, 3.0e-9]  # up to 7.5 molecular diameters
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), gaps=gaps, frequencies=[10.0],
                            surface_forces=(LAW,))
    expect = 2 * math.pi * R * LAW.pressure(np.array(gaps))
    # (the grid refined for the law's period: without it the error at 1.2 nm was 2e-2 of the largest value)
    np.testing.assert_allclose(df.G_storage.to_numpy(), expect, rtol=0, atol=1e-4 * np.abs(expect).max())


def test_grid_resolves_the_solvation_period_only_when_the_law_is_present():
    from afm_ehd.solvers._setup import discretise

    args = (ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), 2e-9, 5e-9)
    plain = discretise(*args)
    assert discretise(*args, surface_forces=(ae.VanDerWaals(1e-20),)).grid.size == plain.grid.size
    fine = discretise(*args, surface_forces=(LAW,))
    Zs = np.linspace(2e-9, 3e-9, 11)
    F_max = np.abs(LAW.derjaguin_force(Zs, R)).max()
    for grid, bound in ((fine, 1e-5), (plain, None)):
        r, W = grid.grid.nodes, grid.area_weights
        err = max(abs(W @ LAW.pressure(Z + r**2 / (2 * R)) + LAW.derjaguin_force(Z + r[-1] ** 2 / (2 * R), R)
                      - LAW.derjaguin_force(Z, R)) for Z in Zs) / F_max
        if bound is None:
            assert err > 1e-3  # what the refinement is for: the default grid alone is off by percents here
        else:
            assert err < bound
    # panels span at most half a period of gap out to 14 decay lengths; a brush asks for H / 20 out to H
    brush = discretise(*args, surface_forces=(ae.PolymerBrush(3e-9, 10e-9),)).grid.edges
    u = brush**2 / (2 * R)
    assert np.all(np.diff(u)[u[1:] < 20e-9] <= 1e-9 * (1 + 1e-9)) and np.diff(u)[u[1:] < 20e-9].size >= 20
    e = fine.grid.edges
    u = e**2 / (2 * R)
    inside = u[1:] < 14 * LAW.decay_length
    assert np.all(np.diff(u)[inside] <= 0.5 * LAW.molecular_diameter * (1 + 1e-9))


def test_brush_force_on_the_refined_grid():
    """The brush pressure has a kink at h = H that moves with the sphere; H / 20 panels keep its force to 1e-4."""
    from afm_ehd.solvers._setup import discretise

    R_b, brush = 10e-6, ae.PolymerBrush(3e-9, 10e-9)
    disc = discretise(ae.Sphere(R_b), ae.Fluid(MU), ae.RigidWall(), 10e-9, 25e-9, surface_forces=(brush,))
    r, W = disc.grid.nodes, disc.area_weights
    Zs = np.linspace(10e-9, 19.9e-9, 40)
    F = np.array([W @ brush.pressure(Z + r**2 / (2 * R_b)) for Z in Zs])  # the brush ends inside the grid
    exact = brush.derjaguin_force(Zs, R_b)
    assert np.abs(F - exact).max() < 1e-4 * np.abs(exact).max()


def test_a_law_out_of_its_range_costs_no_grid():
    """Hydration at 30+ decay lengths, or a brush never compressed, leaves the run's grid as without it."""
    from afm_ehd.solvers.problem import Problem

    def nodes(forces, motion):
        sc = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), motion, forces)
        return Problem(sc, "fast").N

    far = ae.Approach(30e-9, 10e-9, 1e-6)
    base = nodes((ae.VanDerWaals(1e-20),), far)
    assert nodes((ae.VanDerWaals(1e-20), ae.Hydration(1e7, 0.3e-9)), far) == base
    assert nodes((ae.VanDerWaals(1e-20), ae.PolymerBrush(3e-9, 4e-9)), far) == base  # onset 8 nm < 10 nm
    near = ae.Approach(3e-9, 1e-9, 1e-6)
    assert nodes((ae.Hydration(1e7, 0.3e-9),), near) > nodes((), near)
