"""Navier slip with probe profiles other than the paraboloid.

Beyond the grid the solvers integrate the rigid Reynolds pressure of the
profile numerically (:class:`~afm_ehd.numerics.far_field.ProfileFarField`);
with slip its integrands carry the flux factor ``f(h)``. Checked against the
paraboloid's closed forms with slip (two independent routes), against an
mpmath quadrature of the exact sphere's rigid drag with slip (frequency and
time domain), and by finite differences of the far-field Jacobian.
"""
import math

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.numerics.far_field import ProfileFarField
from afm_ehd.physics import slip as law
from afm_ehd.scene.bodies import BluntedCone

from test_probe_geometry import far_field_jacobian_error

R, MU, FREQ = 10e-6, 1e-3, 10.0


def mp_slip_factor(h, b1, b2):
    """Flux factor of plane Poiseuille flow with Navier slip b1, b2 (written out again, in mpmath)."""
    return (h * h + 4 * h * (b1 + b2) + 12 * b1 * b2) / (h * (h + b1 + b2))


def mp_sphere_slip_drag(gap, b1, b2, dps=25):
    """Rigid drag F / (mu V) of the exact sphere with slip: 6 pi int_0^R r^3 / (h^3 f(h)) dr.

    From p(r) = 6 mu V int_r^R s / (h^3 f) ds and F = 2 pi int_0^R p r dr,
    integrated by parts with p(R) = 0 (the equator ends the lubrication domain).
    """
    with mp.workdps(dps):
        gap, big, b1, b2 = mp.mpf(gap), mp.mpf(R), mp.mpf(b1), mp.mpf(b2)
        c = mp.sqrt(2 * big * gap)
        pts = sorted({mp.mpf(0), big, *(c * 2**j for j in range(-1, 12) if c * 2**j < big)})

        def integrand(r):
            h = gap + big - mp.sqrt(big * big - r * r)
            return r**3 / (h**3 * mp_slip_factor(h, b1, b2))
        return float(6 * mp.pi * mp.quad(integrand, pts))


SLIPS = [(5e-9, 0.0), (20e-9, 20e-9), (3e-9, 40e-9)]


@pytest.mark.parametrize("b", SLIPS)
def test_quadrature_with_slip_matches_the_paraboloid_closed_forms(b):
    # the same far field by two routes: ProfileFarField on the paraboloid's height (numerical) against the
    # closed-form factors of physics.slip; the domain's edge at 1e5 R truncates the force at h_b / h(a) ~ 5e-12
    r_b, h_b, a = 2e-6, 30e-9 + (2e-6) ** 2 / (2 * R), 1e5 * R
    far = ProfileFarField(lambda s: s * s / (2 * R), r_b, a, slip=b)
    assert far.pressure(h_b) == pytest.approx(3 * R / h_b**2 * float(law.outer_pressure_factor(h_b, *b)), rel=1e-9)
    assert far.force(h_b) == pytest.approx(6 * math.pi * R**2 / h_b * float(law.drag_factor(h_b, *b)), rel=1e-9)
    # the slopes: P' = -2R / (h^3 f) on the paraboloid (dh = r dr / R), and finite differences
    assert far.pressure_slope(h_b) == pytest.approx(-6 * R / (h_b**3 * float(law.mobility_factor(h_b, *b))),
                                                    rel=1e-9)
    e = 1e-6 * h_b
    assert far.force_slope(h_b) == pytest.approx((far.force(h_b + e) - far.force(h_b - e)) / (2 * e), rel=1e-7)
    # slip lowers both against the no-slip quadrature
    plain = ProfileFarField(lambda s: s * s / (2 * R), r_b, a)
    assert far.pressure(h_b) < plain.pressure(h_b) and far.force(h_b) < plain.force(h_b)


def test_zero_slip_is_the_plain_quadrature_bit_for_bit():
    height = ae.Sphere(R, "exact").height
    plain = ProfileFarField(height, 1e-6, R)
    zero = ProfileFarField(height, 1e-6, R, slip=(0.0, 0.0))
    assert zero.slip is None
    for h in (1e-9, 1e-8):
        assert (zero.pressure(h), zero.force(h), zero.pressure_slope(h), zero.force_slope(h)) == (
            plain.pressure(h), plain.force(h), plain.pressure_slope(h), plain.force_slope(h))
    with pytest.raises(ValueError, match="slip lengths"):
        ProfileFarField(height, 1e-6, R, slip=(-1e-9, 0.0))


@pytest.mark.parametrize("gap", [1e-8, 1e-9])
@pytest.mark.parametrize("b", SLIPS)
def test_exact_sphere_rigid_drag_with_slip_against_mpmath(gap, b):
    g = ae.linear_response(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.RigidWall(), [gap], [FREQ], slip=ae.Slip(*b))
    drag = float(g.G_loss.iloc[0]) / (MU * 2 * math.pi * FREQ)
    ref = mp_sphere_slip_drag(gap, *b)
    assert drag / ref - 1 == pytest.approx(0, abs=1e-8)
    # the slip reduction is visible (not the no-slip drag passed through)
    assert ref < 0.99 * mp_sphere_slip_drag(gap, 0.0, 0.0)


def test_time_domain_approach_of_the_exact_sphere_with_slip():
    V, b = 1e-6, (10e-9, 5e-9)
    scene = ae.Scene(ae.Sphere(R, "exact"), ae.Fluid(MU), ae.RigidWall(), ae.Approach(100e-9, 10e-9, V),
                     slip=ae.Slip(*b))
    res = ae.simulate(scene, samples=8)
    for Z, F in zip(res.apex_height[1:], res.force[1:]):
        assert F / (MU * V * mp_sphere_slip_drag(float(Z), *b)) - 1 == pytest.approx(0, abs=1e-6)


@pytest.mark.parametrize("probe", [ae.Sphere(R, "exact"), BluntedCone(R, math.radians(45), 2 * R)],
                         ids=["exact", "cone"])
def test_far_field_jacobian_with_slip_matches_finite_differences(probe):
    laws = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))
    scene = ae.Scene(probe, ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 10e-9, 100.0), laws,
                     cantilever=ae.Cantilever(0.3, 2e-9), slip=ae.Slip(8e-9, 3e-9))
    assert far_field_jacobian_error(scene) < 1e-6


def test_linear_response_on_refuses_a_profile_grid_built_without_the_slip():
    from afm_ehd.solvers._setup import discretise
    from afm_ehd.solvers.linear_response import linear_response_on
    probe, wall = ae.Sphere(R, "exact"), ae.RigidWall()
    disc = discretise(probe, ae.Fluid(MU), wall, 1e-8, 1e-8)
    assert disc.far is not None and disc.far.slip is None
    with pytest.raises(ValueError, match="slip"):
        linear_response_on(disc, probe, ae.Fluid(MU), wall, [1e-8], [FREQ], slip=ae.Slip(5e-9, 0.0))
    with_slip = discretise(probe, ae.Fluid(MU), wall, 1e-8, 1e-8, slip=ae.Slip(5e-9, 0.0))
    assert with_slip.far.slip == (5e-9, 0.0)
    assert np.isfinite(linear_response_on(with_slip, probe, ae.Fluid(MU), wall, [1e-8], [FREQ],
                                          slip=ae.Slip(5e-9, 0.0)).G_loss).all()
