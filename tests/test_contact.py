"""Static contact (afm_ehd.solvers.contact) against closed forms.

Every reference below is computed here, independently of the solver:

* Hertz: ``F = (4/3) E* R^1/2 delta^3/2``, ``a = sqrt(R delta)``,
  ``p = (2 E* a / (pi R)) sqrt(1 - r^2/a^2)``.
* Thin bonded compressible layer (Winkler): ``p = M w / L`` with the p-wave
  modulus ``M = E (1 - nu) / ((1 + nu)(1 - 2 nu))``; in contact
  ``w = delta - r^2 / 2R``, so ``a = sqrt(2 R delta)`` and
  ``F = pi M R delta^2 / L``.
* Thin bonded incompressible layer: the layer's compliance tends to
  ``C(k) = k^2 L^3 / (3 G)``, i.e. ``w = -(L^3 / 3G) laplacian(p)``. In the
  contact ``w = delta - r^2 / 2R``; with ``p`` regular on the axis,
  ``p(a) = 0`` and no pressure flux through the edge, ``p'(a) = 0`` (``p``
  must stay >= 0 and join the unloaded surface), integrating twice gives
  ``p = (3 G / (32 R L^3)) (a^2 - r^2)^2`` and ``delta = a^2 / (4 R)``, so
  ``a = 2 sqrt(R delta)`` and ``F = 2 pi G R^2 delta^3 / L^3``. The exact
  layer approaches it as ``(L/a)^2`` (force) and ``L/a`` (radius): the
  edge has a boundary layer a thickness wide.
* JKR: ``F = K a^3 / R - sqrt(6 pi W K a^3)``, ``delta = a^2/R - sqrt(2 pi W a / E*)``,
  ``K = 4 E* / 3``; pull-off ``-1.5 pi R W`` under load control.
* Maugis (1992), Dugdale zone ``c = m a``, ``A = a (K / (pi W R^2))^1/3``,
  ``lambda = 2 sigma0 (R / (pi W K^2))^1/3``:
  ``(lambda A^2 / 2) [s + (m^2 - 2) t] + (4 lambda^2 A / 3) [s t - m + 1] = 1``,
  ``F / (pi W R) = A^3 - lambda A^2 (s + m^2 t)``,
  ``delta / (pi^2 W^2 R / K^2)^1/3 = A^2 - (4/3) lambda A s``, with
  ``s = sqrt(m^2 - 1)``, ``t = arctan s``. DMT (``lambda -> 0``) pull-off
  ``-2 pi R W``, JKR (``lambda -> inf``) ``-1.5 pi R W``.
* Dimitriadis et al. (2002), bonded layer, ``chi = sqrt(R delta) / L``:
  ``F = (16 E / 9) R^1/2 delta^3/2 [1 - (2 alpha0/pi) chi + (4 alpha0^2/pi^2) chi^2
  - (8/pi^3)(alpha0^3 + 4 pi^2 beta0 / 15) chi^3 + (16 alpha0/pi^4)(alpha0^3 + 3 pi^2 beta0 / 5) chi^4]``
  with their fitted ``alpha0(nu)``, ``beta0(nu)`` (nu = 0.5 for the E* form).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize

import afm_ehd as ae
from afm_ehd.physics.adhesion import ADHESION_LAWS, JKRAdhesion, MaugisDugdale, adhesion_from_dict
from afm_ehd.solvers.contact import contact_curve, contact_state

E = 1e5


def hertz(estar, R, d):
    return 4.0 / 3.0 * estar * math.sqrt(R) * d**1.5, np.sqrt(R * d)


def maugis(lam, A):
    """Maugis (1992) parametric solution at reduced contact radius A: (m, P, Delta)."""
    def first(m):
        s = math.sqrt(m * m - 1.0)
        t = math.atan(s)
        return lam * A * A / 2.0 * (s + (m * m - 2.0) * t) + 4.0 * lam * lam * A / 3.0 * (s * t - m + 1.0) - 1.0

    m = optimize.brentq(first, 1.0 + 1e-15, 1e8, xtol=1e-15, rtol=1e-15)
    s = math.sqrt(m * m - 1.0)
    t = math.atan(s)
    return m, A**3 - lam * A * A * (s + m * m * t), A * A - 4.0 / 3.0 * lam * A * s


def maugis_pull_off(lam):
    res = optimize.minimize_scalar(lambda A: maugis(lam, A)[1], bounds=(1e-3, 3.0), method="bounded",
                                   options={"xatol": 1e-10})
    return res.fun


def md_setup(lam, R=1e-6, estar=1e6, W=0.05):
    K = 4.0 * estar / 3.0
    s0 = lam / 2.0 * (math.pi * W * K * K / R) ** (1.0 / 3.0)
    law = MaugisDugdale(W, W / s0)
    units = dict(a=(math.pi * W * R * R / K) ** (1.0 / 3.0), F=math.pi * W * R,
                 d=(math.pi**2 * W * W * R / K**2) ** (1.0 / 3.0))
    wall = ae.ElasticHalfSpace(0.75 * estar, 0.5)
    return law, units, wall, ae.Sphere(R)


# -- Hertz --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("nu", [0.5, 0.3, 0.0])
def test_hertz_force_radius_and_pressure_on_a_half_space(nu):
    R = 5e-6
    wall = ae.ElasticHalfSpace(E, nu)
    estar = E / (1 - nu**2)
    d = np.geomspace(1e-9, 5e-7, 6)
    c = contact_curve(ae.Sphere(R), wall, d)
    F, a = hertz(estar, R, d)
    assert np.max(np.abs(c.force / F - 1)) < 2e-3
    assert np.max(np.abs(c.contact_radius / a - 1)) < 2e-3
    s = c.states[-1]
    r = np.linspace(0, 0.99, 12) * s.contact_radius
    p, w, gap = s.profile(r)
    p_h = 2 * estar * s.contact_radius / (math.pi * R) * np.sqrt(1 - (r / s.contact_radius) ** 2)
    assert np.max(np.abs(p - p_h)) < 1e-6 * p_h[0]
    assert np.max(np.abs(gap)) < 1e-9 * d[-1]
    # outside: open gap, no pressure
    r_out = np.linspace(1.01, 2.0, 10) * s.contact_radius
    p, w, gap = s.profile(r_out)
    assert np.all(gap > 0) and np.all(p == 0)
    assert c.stats.penetration == 0.0 and c.stats.tension_excess == 0.0 and c.stats.residual < 1e-10
    assert c.pull_off == ()


def test_loads_and_contact_radii_give_the_same_states():
    R, wall = 5e-6, ae.ElasticLayer(E, 0.45, 1e-6)
    c = contact_curve(ae.Sphere(R), wall, [50e-9, 200e-9])
    by_load = contact_curve(ae.Sphere(R), wall, loads=c.force)
    by_radius = contact_curve(ae.Sphere(R), wall, contact_radii=c.contact_radius)
    assert np.allclose(by_load.indentation, c.indentation, rtol=1e-8)
    assert np.allclose(by_radius.force, c.force, rtol=1e-8)
    one = contact_state(ae.Sphere(R), wall, indentation=200e-9)
    assert one.force == pytest.approx(c.force[1], rel=1e-8, abs=0) and one.apex_height == -one.indentation


def test_exact_sphere_tends_to_hertz_and_a_scene_is_accepted():
    R = 5e-6
    wall = ae.ElasticHalfSpace(E, 0.5)
    d = 1e-3 * R
    F, a = hertz(E / 0.75, R, d)
    s = contact_state(ae.Sphere(R, profile="exact"), wall, indentation=d)
    assert s.force == pytest.approx(F, rel=2e-3, abs=0) and s.force != pytest.approx(F, rel=1e-8, abs=0)
    scene = ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, ae.Approach(start_gap=100e-9, end_gap=10e-9, speed=1e-6))
    assert contact_curve(scene, indentations=[d]).force[0] == pytest.approx(F, rel=1e-9, abs=0)


def test_blunted_cone_on_a_half_space_is_sneddons_solution():
    """Sneddon (1965) for any axisymmetric punch, x = sin(theta): ``delta = int_0^(pi/2) a f'(a x) dtheta``,
    ``F = 2 E* a int_0^(pi/2) x^2 a f'(a x) dtheta``, with the spherical cap's slope ``r / sqrt(R_t^2 - r^2)``
    below ``r_t = R_t cos(alpha)`` and ``cot(alpha)`` beyond (Briscoe et al. 1994 in closed form). Below r_t it is
    Hertz on the exact sphere; beyond, the cap edge inside the contact takes the kink modes (12 modes left 8.6e-3)."""
    Rt, alpha, estar = 1e-6, math.radians(70), E / 0.75
    probe = ae.BluntedCone(Rt, alpha, 60e-6)
    rt = Rt * math.cos(alpha)

    def slope(r):
        return r / math.sqrt(Rt * Rt - r * r) if r < rt else 1 / math.tan(alpha)

    def sneddon(a):
        opts = dict(points=[math.asin(rt / a)] if a > rt else None, epsabs=0, epsrel=1e-13, limit=200)
        d = integrate.quad(lambda th: a * slope(a * math.sin(th)), 0, math.pi / 2, **opts)[0]
        f = integrate.quad(lambda th: math.sin(th) ** 2 * a * slope(a * math.sin(th)), 0, math.pi / 2, **opts)[0]
        return d, 2 * estar * a * f

    a = np.array([0.5, 1.5, 10.0, 100.0]) * rt
    c = contact_curve(probe, ae.ElasticHalfSpace(E, 0.5), contact_radii=a)
    ref = np.array([sneddon(x) for x in a])
    assert c.indentation[0] / ref[0, 0] - 1 == pytest.approx(0, abs=1e-10)  # on the cap: the exact sphere
    # (the basis' error control refines 48 modes, which left 5.4e-4 at a = 100 r_t, to 96: 1.3e-4)
    assert np.max(np.abs(c.indentation / ref[:, 0] - 1)) < 3e-4
    assert np.max(np.abs(c.force / ref[:, 1] - 1)) < 3e-4
    assert c.stats.mode_refinements == 1 and c.stats.modes == 96
    by_depth = contact_curve(probe, ae.ElasticHalfSpace(E, 0.5), [ref[2, 0]])
    assert by_depth.force[0] == pytest.approx(ref[2, 1], rel=1e-3) and c.stats.penetration == 0.0


# -- the wall operator ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("wall", [ae.ElasticLayer(E, 0.5, 1e-6),
                                  pytest.param(ae.ElasticLayer(E, 0.3, 0.5e-6), marks=pytest.mark.slow),
                                  pytest.param(ae.ElasticBilayer(E, 0.5, 0.5e-6, 10 * E, 0.3, 1e-6),
                                               marks=pytest.mark.slow)], ids=["layer", "thin-layer", "bilayer"])
def test_edge_basis_deflection_matches_the_grid_operator(wall):
    """The edge basis and the solvers' panel operator are independent routes to the same deflection."""
    from scipy import special

    from afm_ehd.numerics.contact_basis import EdgeBasis

    a = 1e-6
    basis = EdgeBasis(wall.response, a, 12, 2 * a)
    x = np.linspace(0, 0.999, 60)
    V = special.eval_jacobi(np.arange(12)[None, :], 0, -0.5, (1 - 2 * x * x)[:, None])
    coef = np.linalg.lstsq(V, 1 - x * x, rcond=None)[0]  # p = sqrt(1 - r^2/a^2)
    r = np.array([0.0, 0.5, 0.9, 1.2, 2.0]) * a
    ref = wall.deflection(lambda s: np.where(s < a, np.sqrt(np.clip(1 - (s / a) ** 2, 0, None)), 0.0), r,
                          length_scale=a, breakpoints=(a,))
    assert np.max(np.abs(basis.matrix(r) @ coef - ref)) < 1e-7 * np.abs(ref).max()


@pytest.mark.parametrize("wall", [ae.ElasticLayer(E, 0.45, 1e-6), ae.ElasticBilayer(E, 0.5, 0.5e-6, 10 * E, 0.3, 1e-6),
                                  ae.ElasticHalfSpace(E, 0.3)], ids=["layer", "bilayer", "half-space"])
def test_edge_basis_inside_parts_rebuild_its_matrix(wall):
    """The parts that do not depend on the compliance, recombined with it, are the basis' matrix in the contact."""
    from afm_ehd.numerics.contact_basis import EdgeBasis

    a = 2e-6  # two layer thicknesses wide
    basis = EdgeBasis(wall.response, a, 16, 2 * a)
    r = a * np.linspace(0.0, 1.0, 9)
    H, k, wk, J, T = basis.inside_parts(r)
    estar = wall.response.plane_strain_modulus
    if k is None:
        assert wall.response.thickness is None
        rebuilt = H / estar
    else:
        rebuilt = (H + J @ ((wk * (k * wall.response.compliance(k) * estar - 2.0))[:, None] * T)) / estar
    np.testing.assert_allclose(rebuilt, basis.matrix(r), rtol=1e-12, atol=1e-14 * np.abs(basis.matrix(r)).max())
    with pytest.raises(ValueError, match="within the contact"):
        basis.inside_parts([1.01 * a])


def test_equal_bilayer_is_the_single_layer():
    R = 5e-6
    single = contact_curve(ae.Sphere(R), ae.ElasticLayer(E, 0.4, 1e-6), [0.1e-6])
    double = contact_curve(ae.Sphere(R), ae.ElasticBilayer(E, 0.4, 0.3e-6, E, 0.4, 0.7e-6), [0.1e-6])
    assert double.force[0] == pytest.approx(single.force[0], rel=1e-7, abs=0)


# -- thin layers -------------------------------------------------------------------------------------------------------

def _thin(nu, a_over_L, R=1e-4, L=1e-7):
    d = (a_over_L * L) ** 2 / (2 * R) if nu < 0.5 else (a_over_L * L) ** 2 / (4 * R)
    return contact_state(ae.Sphere(R), ae.ElasticLayer(E, nu, L), indentation=d), R, L, d


def test_thin_compressible_layer_is_winkler():
    nu = 0.3
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    errs = []
    for aL in (10, 20):
        s, R, L, d = _thin(nu, aL)
        a = s.contact_radius
        r = np.linspace(0, 0.8, 9) * a
        p, w, _ = s.profile(r)
        assert np.max(np.abs(p - M * w / L)) < 4.0 / aL**2 * p[0]  # p = M w / L, to O((L/a)^2)
        errs.append(abs(s.force / (math.pi * M * R * d * d / L) - 1))
        assert abs(a / math.sqrt(2 * R * d) - 1) < 0.2 / aL
    assert errs[1] < 1e-3
    assert 3.0 < errs[0] / errs[1] < 4.5  # (L/a)^2 convergence to the limit
    assert abs(errs[1] - (errs[0] - errs[1]) / 3) < 2e-4  # Richardson in (L/a)^2: 1.1e-4 left (the next order)


def test_thin_incompressible_layer_limit():
    G = E / 3.0
    errs = []
    for aL in (10, 20):
        s, R, L, d = _thin(0.5, aL)
        F = 2 * math.pi * G * R * R * d**3 / L**3
        errs.append(s.force / F - 1)
        a_lim = 2 * math.sqrt(R * d)
        assert -1.5 / aL < s.contact_radius / a_lim - 1 < 0
        r = np.linspace(0, 0.8, 9) * s.contact_radius
        p, _, _ = s.profile(r)
        p_lim = 3 * G / (32 * R * L**3) * (a_lim**2 - r**2) ** 2
        assert np.max(np.abs(p - p_lim)) < 25.0 / aL**2 * p_lim[0]
    assert 0 < errs[1] < 0.06
    assert 3.0 < errs[0] / errs[1] < 4.5
    assert abs(errs[1] - (errs[0] - errs[1]) / 3) < 1e-2  # Richardson in (L/a)^2: 5e-3 left of the 4.9 %


# -- finite thickness (Dimitriadis et al. 2002) -------------------------------------------------------------------------

def dimitriadis(R, d, L, nu=0.5):
    chi = math.sqrt(R * d) / L
    a0 = -(1.2876 - 1.4678 * nu + 1.3442 * nu**2) / (1 - nu)
    b0 = (0.6387 - 1.0277 * nu + 1.5164 * nu**2) / (1 - nu)
    series = (1 - 2 * a0 / math.pi * chi + 4 * a0**2 / math.pi**2 * chi**2
              - 8 / math.pi**3 * (a0**3 + 4 * math.pi**2 * b0 / 15) * chi**3
              + 16 * a0 / math.pi**4 * (a0**3 + 3 * math.pi**2 * b0 / 5) * chi**4)
    return 16 * E / 9 * math.sqrt(R) * d**1.5 * series


def test_dimitriadis_finite_thickness_correction():
    """Dimitriadis' series at small chi, and its first-order term against the compliance itself.

    The first-order term is exact from the layer's compliance alone: the
    finite thickness shifts the contact rigidly by ``-g F`` with
    ``g = (1/2pi) int (2/(E* k) - C(k)) k dk``, so ``F / F_Hertz = 1 + 2 g E* L chi + ...``.
    Dimitriadis' coefficient ``-2 alpha0 / pi`` is a fit to it (0.5 % off).
    """
    R, L = 10e-6, 1e-6
    wall = ae.ElasticLayer(E, 0.5, L)
    estar = E / 0.75
    g = integrate.quad(lambda k: (2 / (estar * k) - wall.compliance(k)) * k, 0, 60 / L, limit=500)[0] / (2 * math.pi)
    c1 = 2 * g * estar * L
    chis = np.array([0.01, 0.02])
    c = contact_curve(ae.Sphere(R), wall, (chis * L) ** 2 / R)
    slope = (c.force / hertz(estar, R, (chis * L) ** 2 / R)[0] - 1) / chis
    first = 2 * slope[0] - slope[1]  # linear extrapolation to chi = 0
    assert first == pytest.approx(c1, rel=2e-3)
    assert first == pytest.approx(2 * 1.7795 / math.pi, rel=1e-2)
    d = (0.1 * L) ** 2 / R
    assert contact_state(ae.Sphere(R), wall, indentation=d).force == pytest.approx(dimitriadis(R, d, L), rel=3e-3, abs=0)


def test_dimitriadis_at_contact_radius_near_the_thickness():
    """At a/L ~ 1 the exact layer is stiffer than Dimitriadis' series by its O(chi^2) shortfall and beyond.

    With the rigid shift ``-g F`` (see above) and the pressure shape unchanged
    to second order, ``F / F_H = 1 + c1 chi + (7/6) c1^2 chi^2 + O(chi^3)``:
    the series' ``c1^2`` under-counts the second-order term by ``c1^2 / 6``.
    """
    R, L = 10e-6, 1e-6
    wall = ae.ElasticLayer(E, 0.5, L)
    estar = E / 0.75
    g = integrate.quad(lambda k: (2 / (estar * k) - wall.compliance(k)) * k, 0, 60 / L, limit=500)[0] / (2 * math.pi)
    c1 = 2 * g * estar * L
    chis = np.array([0.01, 0.02, 0.04])
    c = contact_curve(ae.Sphere(R), wall, (chis * L) ** 2 / R)
    y = (c.force / hertz(estar, R, (chis * L) ** 2 / R)[0] - 1 - c1 * chis) / chis**2
    second = np.polyfit(chis, y, 1)[1]
    assert second == pytest.approx(7 / 6 * c1**2, rel=3e-2)
    for chi, lo, hi in ((0.5, 1.0, 1.15), (1.0, 1.0, 1.35)):
        d = (chi * L) ** 2 / R
        s = contact_state(ae.Sphere(R), wall, indentation=d)
        assert 0.9 < s.contact_radius / (chi * L) < 1.5  # a/L ~ chi
        assert lo < s.force / dimitriadis(R, d, L) < hi


# -- the exact layer against an independent route: Dimitriadis' own integral equation ----------------------------------

def bonded_layer_compliance(k, E, nu, L):
    """Bonded layer, shear-free top: ``C = (1 - nu)/(G k) [c sinh 2s - 2s] / [c cosh 2s + 2 s^2 + 5 - 12 nu + 8 nu^2]``,
    ``s = k L``, ``c = 3 - 4 nu`` (written here with exp(-2s) factored out, not taken from the package)."""
    G, s, c = E / (2 * (1 + nu)), k * L, 3 - 4 * nu
    e = np.exp(-2 * s)
    return (1 - nu) / (G * k) * (c * (1 - e * e) / 2 - 2 * s * e) / (c * (1 + e * e) / 2
                                                                     + (2 * s * s + 5 - 12 * nu + 8 * nu * nu) * e)


def fredholm_layer(R, E, nu, L, a, W=0.0, n=32, shape=None, breaks=()):
    """Indentation and force of a sphere on a bonded layer at contact radius ``a``, by the Fredholm equation of
    the second kind (Sneddon's representation ``p~(k) = int_0^a phi(t) cos(kt) dt``, as Dimitriadis et al. 2002):

        phi(t) - (2/pi) int_0^a K(t, s) phi(s) ds = (E*/pi) (delta - g(t)),
        K(t, s) = (1/2) [Hc(t + s) + Hc(t - s)],  Hc(x) = int_0^inf H(k) cos(kx) dk,  H = 1 - E* k C(k) / 2,

    with ``g(t) = t int_0^(pi/2) f'(t sin theta) dtheta`` for the probe profile ``f`` (``t^2 / R`` for the
    paraboloid; ``shape`` gives another), ``F = 2 pi int_0^a phi dt``; the edge condition is ``phi(a) = 0`` (no
    adhesion) or the Griffith value ``phi(a) = -sqrt(2 E* W a / pi)`` (JKR; the edge singularity is local, as on
    a half-space). Nystrom on ``n`` Gauss points per piece between ``breaks`` (a profile's kink); ``H`` decays
    like exp(-2kL), so ``k <= 40 / L`` on 16-point panels."""
    estar = E / (1 - nu * nu)
    shape = shape or (lambda t: t * t / R)
    xg, wg = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0, 40.0 / L, 81)
    half = (edges[1:, None] - edges[:-1, None]) / 2
    k = ((edges[:-1, None] + edges[1:, None]) / 2 + half * xg).ravel()
    wH = (half * wg).ravel() * (1 - estar * k * bonded_layer_compliance(k, E, nu, L) / 2)
    x, w = np.polynomial.legendre.leggauss(n)
    cuts = [0.0] + [b for b in breaks if 0 < b < a] + [a]
    t = np.concatenate([(lo + hi) / 2 + (hi - lo) / 2 * x for lo, hi in zip(cuts[:-1], cuts[1:])])
    wt = np.concatenate([(hi - lo) / 2 * w for lo, hi in zip(cuts[:-1], cuts[1:])])
    m = t.size
    tt = np.append(t, a)

    def Hc(x):
        return (np.cos(np.outer(x.ravel(), k)) @ wH).reshape(x.shape)

    K = 0.5 * (Hc(tt[:, None] + t[None, :]) + Hc(tt[:, None] - t[None, :]))
    A = np.eye(m) - 2 / math.pi * K[:m] * wt
    g1, g2 = np.full(m, estar / math.pi), estar / math.pi * np.array([shape(x) for x in t])
    p1, p2 = np.linalg.solve(A, g1), np.linalg.solve(A, g2)  # phi = delta p1 - p2
    e1 = estar / math.pi + 2 / math.pi * K[m] @ (wt * p1)
    e2 = estar / math.pi * shape(a) + 2 / math.pi * K[m] @ (wt * p2)
    d = (e2 - math.sqrt(2 * estar * W * a / math.pi)) / e1
    return d, 2 * math.pi * wt @ (d * p1 - p2)


def test_fredholm_reference_is_hertz_and_jkr_on_a_thick_layer():
    """The reference itself: at a/L = 0.01 the layer is a half-space (Hertz, JKR) to O(a/L)."""
    R, E, L, W = 10e-6, 1e5, 1e-6, 1e-3
    a = 0.01 * L
    estar = E / 0.75
    d, F = fredholm_layer(R, E, 0.5, L, a)
    assert d == pytest.approx(a * a / R, rel=2e-2) and F == pytest.approx(4 * estar * a**3 / (3 * R), rel=2e-2)
    d, F = fredholm_layer(R, E, 0.5, L, a, W=W)
    K = 4 * estar / 3
    assert F == pytest.approx(K * a**3 / R - math.sqrt(6 * math.pi * W * K * a**3), rel=2e-2)
    assert bonded_layer_compliance(1e-3 / L, E, 0.3, L) == pytest.approx(L * (1 - 2 * 0.3) / (2 * E / 2.6 * 0.7),
                                                                         rel=1e-5)  # Winkler: L / M


@pytest.mark.parametrize("nu, W", [(0.5, 0.0), (0.3, 0.0), (0.5, 1e-3), (0.45, 1e-3)],
                         ids=["nu=0.5", "nu=0.3", "JKR-nu=0.5", "JKR-nu=0.45"])
def test_exact_layer_at_contact_radius_near_the_thickness_matches_the_fredholm_solution(nu, W):
    """a/L = 0.5, 1, 2: force and indentation against the independent Fredholm route to 1e-8 (measured 1e-12 at
    nu = 0.3, 4e-10 at nu = 0.5), with and without JKR adhesion."""
    R, E, L = 10e-6, 1e5, 1e-6
    a = np.array([0.5, 1.0, 2.0]) * L
    c = contact_curve(ae.Sphere(R), ae.ElasticLayer(E, nu, L), contact_radii=a,
                      adhesion=JKRAdhesion(W) if W else None)
    ref = np.array([fredholm_layer(R, E, nu, L, x, W=W) for x in a])
    assert np.max(np.abs(c.indentation / ref[:, 0] - 1)) < 1e-8
    assert np.max(np.abs(c.force / ref[:, 1] - 1)) < 1e-8


def test_blunted_cone_on_a_layer_matches_the_fredholm_solution():
    """The blunted cone (R_t = 1 um, 70 deg, r_t = 0.34 um) on a 1 um layer at a/L = 1 and 2 (a = 2.9 and 5.8
    r_t): the Fredholm route with the cone's ``g(t)`` (a Gauss piece on each side of r_t; converged to 2e-8)
    against contact_curve's 48 kink modes, which leave 1e-4 - 2e-4 (as on the half-space)."""
    Rt, alpha, L = 1e-6, math.radians(70), 1e-6
    probe = ae.BluntedCone(Rt, alpha, 60e-6)
    rt = probe.transition_radius

    def slope(r):
        return r / math.sqrt(Rt * Rt - r * r) if r < rt else 1 / math.tan(alpha)

    def g(t):
        pts = [math.asin(rt / t)] if t > rt else None
        return t * integrate.quad(lambda th: slope(t * math.sin(th)), 0, math.pi / 2, points=pts, epsabs=0,
                                  epsrel=1e-13, limit=200)[0]

    a = np.array([1.0, 2.0]) * L
    c = contact_curve(probe, ae.ElasticLayer(E, 0.5, L), contact_radii=a)
    ref = np.array([fredholm_layer(Rt, E, 0.5, L, x, n=24, shape=g, breaks=(rt,)) for x in a])
    assert np.max(np.abs(c.indentation / ref[:, 0] - 1)) < 1e-3
    assert np.max(np.abs(c.force / ref[:, 1] - 1)) < 1e-3


# -- adhesion ---------------------------------------------------------------------------------------------------------

def test_jkr_curve_and_pull_off():
    R, estar, W = 2e-6, 1e6, 0.04
    K = 4 * estar / 3
    wall = ae.ElasticHalfSpace(0.75 * estar, 0.5)
    a = np.array([0.2, 0.5, 1.0, 2.0]) * (math.pi * W * R * R / K) ** (1 / 3)
    c = contact_curve(ae.Sphere(R), wall, contact_radii=a, adhesion=JKRAdhesion(W))
    F = K * a**3 / R - np.sqrt(6 * math.pi * W * K * a**3)
    d = a**2 / R - np.sqrt(2 * math.pi * W * a / estar)
    assert np.allclose(c.force, F, rtol=1e-7, atol=1e-9 * math.pi * W * R)
    assert np.allclose(c.indentation, d, rtol=1e-7, atol=1e-9 * abs(d).max())
    load = next(p for p in c.pull_off if p.control == "load")
    assert load.force == pytest.approx(-1.5 * math.pi * R * W, rel=1e-6, abs=0)
    # radii that all lie below the pull-off's own (a^3 = 3 pi W R^2 / 2K): it was the largest radius's
    # force, -1.4495 pi R W
    few = contact_curve(ae.Sphere(R), wall, contact_radii=a[1:3], adhesion=JKRAdhesion(W))
    load = next(p for p in few.pull_off if p.control == "load")
    assert load.force == pytest.approx(-1.5 * math.pi * R * W, rel=1e-6, abs=0)
    assert load.contact_radius == pytest.approx((3 * math.pi * W * R * R / (2 * K)) ** (1 / 3), rel=1e-4)


@pytest.mark.parametrize("lam, limit, tol", [(0.05, 2.0, 0.03), (5.0, 1.5, 0.03)])
def test_dmt_and_jkr_pull_off_from_one_maugis_dugdale_law(lam, limit, tol):
    law, u, wall, probe = md_setup(lam)
    assert law.maugis_parameter(probe.radius, wall.plane_strain_modulus) == pytest.approx(lam)
    c = contact_curve(probe, wall, contact_radii=[2.0 * u["a"]], adhesion=law)
    load = next(p for p in c.pull_off if p.control == "load")
    assert load.force / u["F"] == pytest.approx(maugis_pull_off(lam), abs=2e-4)
    assert load.force / u["F"] == pytest.approx(-limit, abs=tol * limit)


def test_dmt_limit_of_the_maugis_dugdale_law():
    """lambda -> 0: the load-controlled pull-off tends to DMT's -2 pi R W (Maugis: 2 - |P| = 4.8e-3 at lambda =
    0.02, 1.7e-3 at 0.01, about lambda^1.5), and the solver follows Maugis' value to 1e-6 on the way."""
    dev = []
    for lam in (0.02, 0.01):
        law, u, wall, probe = md_setup(lam)
        c = contact_curve(probe, wall, contact_radii=[2.0 * u["a"]], adhesion=law)
        f = next(p for p in c.pull_off if p.control == "load").force / u["F"]
        assert f == pytest.approx(maugis_pull_off(lam), abs=1e-6)
        dev.append(f + 2.0)
    assert 0 < dev[1] < 2e-3 and 2.5 < dev[0] / dev[1] < 3.2


@pytest.mark.parametrize("lam", [1.0, 0.3, 3.0])
def test_maugis_curve_at_intermediate_tabor_parameter(lam):
    law, u, wall, probe = md_setup(lam)
    A = np.array([0.3, 0.8, 1.5, 2.5])
    c = contact_curve(probe, wall, contact_radii=A * u["a"], adhesion=law)
    for i, Ai in enumerate(A):
        m, P, D = maugis(lam, Ai)
        assert c.cohesive_radius[i] / c.contact_radius[i] == pytest.approx(m, rel=1e-6)
        assert c.force[i] / u["F"] == pytest.approx(P, abs=1e-5 * max(1, abs(P)))
        assert c.indentation[i] / u["d"] == pytest.approx(D, abs=1e-5 * max(1, abs(D)))
    assert c.stats.penetration == 0.0 and c.stats.tension_excess == 0.0
    s = c.states[1]
    m1 = s.cohesive_radius / s.contact_radius
    p, _, gap = s.profile(np.array([0.5, 1.0 + 0.5 * (m1 - 1)]) * s.contact_radius)
    assert p[1] == -law.tension and gap[1] > 0  # the Dugdale zone, open


def test_a_dugdale_zone_too_narrow_to_resolve_is_refused_naming_lambda():
    """At lambda = 200 the zone (c/a - 1 ~ 2e-5) needs far more than 96 modes: it collapsed onto the contact and
    the force was 3.6 pi R W off Maugis; now refused. lambda = 10 is still solved (to Maugis, 1e-5; lambda = 30, 6e-6,
    costs 3 s)."""
    law, u, wall, probe = md_setup(200.0)
    with pytest.raises(ValueError, match=r"MaugisDugdale range 7\.65e-10 m.*lambda = 200\b.*use JKRAdhesion\(work=0\.05\)"):
        contact_curve(probe, wall, contact_radii=[2.0 * u["a"]], adhesion=law)
    law, u, wall, probe = md_setup(10.0)
    c = contact_curve(probe, wall, contact_radii=[u["a"]], adhesion=law)
    assert c.force[0] / u["F"] == pytest.approx(maugis(10.0, 1.0)[1], abs=1e-5)


def test_load_control_stops_or_raises_at_pull_off():
    law, u, wall, probe = md_setup(1.0)
    f_off = maugis_pull_off(1.0) * u["F"]
    loads = np.array([2.0 * u["F"], 0.0, 0.9 * f_off, 1.1 * f_off])
    with pytest.raises(ae.SnapOffError) as info:
        contact_curve(probe, wall, loads=loads, adhesion=law)
    part = info.value.partial
    assert part.force.size == 3 and np.allclose(part.force, loads[:3], rtol=1e-8, atol=1e-12 * u["F"])
    stopped = contact_curve(probe, wall, loads=loads, adhesion=law, on_pull_off="stop")
    assert stopped.force.size == 3 and "jumped off" in stopped.stats.message
    assert next(p for p in stopped.pull_off if p.control == "load").force == pytest.approx(f_off, rel=1e-4, abs=0)
    # the stable branch: dF/da > 0 at every returned point
    radii = stopped.contact_radius
    assert np.all(radii > next(p for p in stopped.pull_off if p.control == "load").contact_radius)


def test_adhesion_laws():
    md = MaugisDugdale(0.05, 1e-9)
    assert md.tension == pytest.approx(5e7)
    assert np.array_equal(md.pressure([0.0, 0.5e-9, 1e-9, 2e-9]), [-5e7, -5e7, 0.0, 0.0])
    assert md.energy_per_area(0.0) == pytest.approx(-0.05)
    for law in (md, JKRAdhesion(0.02)):
        assert adhesion_from_dict(law.to_dict()) == law
        assert ADHESION_LAWS[law.name] is type(law)


# -- bad input -----------------------------------------------------------------------------------------------------------

def test_bad_input_names_the_value():
    probe = ae.Sphere(5e-6)
    layer = ae.ElasticLayer(E, 0.5, 1e-6)
    with pytest.raises(ValueError, match=r"poisson_ratio.*0\.6"):
        ae.ElasticLayer(E, 0.6, 1e-6)
    with pytest.raises(ValueError, match=r"indentation 1\.2e-06 m reaches through the layer \(thickness 1e-06 m\)"):
        contact_curve(probe, layer, [1e-7, 1.2e-6])
    thin = ae.ElasticLayer(E, 0.45, 1e-7)
    with pytest.raises(ValueError, match=r"load 1e-06 N indents the layer 1\.3299e-07 m, through its thickness 1e-07 m"):
        contact_curve(probe, thin, loads=[1e-9, 1e-6])
    with pytest.raises(ValueError, match=r"contact radius 4e-06 m indents the layer 1\.50\d*e-06 m, through its "
                                         r"thickness 1e-06 m"):
        contact_curve(probe, ae.ElasticLayer(E, 0.45, 1e-6), contact_radii=[4e-6])
    with pytest.raises(ValueError, match=r"poisson_ratio must lie in \(-1, 0\.5\].*got 0\.51"):
        ae.ElasticHalfSpace(E, 0.51)
    with pytest.raises(ValueError, match=r"range must be > 0 m.*got -1e-09"):
        MaugisDugdale(0.05, -1e-9)
    with pytest.raises(ValueError, match=r"range must be > 0 m.*got 0\.0"):
        MaugisDugdale(0.05, 0.0)
    with pytest.raises(ValueError, match=r"work must be > 0"):
        JKRAdhesion(-1.0)
    with pytest.raises(TypeError, match="rigid wall cannot be indented"):
        contact_curve(probe, ae.RigidWall(), [1e-8])
    with pytest.raises(TypeError, match="viscoelastic creep"):
        contact_curve(probe, ae.ViscoelasticHalfSpace(ae.KelvinVoigt(E, 1.0), 0.5), [1e-8])
    with pytest.raises(ValueError, match="exactly one of"):
        contact_curve(probe, layer, [1e-8], loads=[1e-9])
    with pytest.raises(ValueError, match=r"modes must be an integer in \[2, 96\], got 200"):
        contact_curve(probe, layer, [1e-8], modes=200)
    with pytest.raises(ValueError, match=r"indentations must be > 0 m without adhesion, found -1e-08"):
        contact_curve(probe, layer, [-1e-8])
    with pytest.raises(ValueError, match="on_pull_off"):
        contact_curve(probe, layer, [1e-8], on_pull_off="maybe")
    with pytest.raises(TypeError, match="adhesion must be None or an adhesion law"):
        contact_curve(probe, layer, [1e-8], adhesion=ae.VanDerWaals(1e-20))


# -- surface forces around the contact ------------------------------------------------------------------------------------

def test_weak_hydration_around_a_hertz_contact_matches_first_order_reciprocity():
    """A weak repulsion ``q(h)`` changes the force at fixed indentation by
    ``int_{r>a} q(h_H(r)) (1 - (2/pi) arcsin(a/r)) 2 pi r dr`` (Betti: the flat-punch field of the
    contact weights the outer load; ``q(0)`` on the contact itself is carried by the punch entirely),
    with ``h_H`` Hertz's gap outside the contact,
    ``h_H = r^2/2R - delta + (p0 / 2 a E*) [(2 a^2 - r^2) arcsin(a/r) + a sqrt(r^2 - a^2)]``.
    """
    R, estar, d = 5e-6, E / 0.75, 50e-9
    a = math.sqrt(R * d)
    p0 = 2 * estar * a / (math.pi * R)
    law = ae.Hydration(1e-4 * p0, 5e-9)

    def gap(r):
        return -d + r * r / (2 * R) + p0 / (2 * a * estar) * ((2 * a * a - r * r) * math.asin(a / r)
                                                            + a * math.sqrt(r * r - a * a))

    dF = integrate.quad(lambda r: 2 * math.pi * r * float(law.pressure(max(gap(r), 1e-300)))
                        * (1 - 2 / math.pi * math.asin(a / r)), a, 20 * a, limit=1000, epsabs=0, epsrel=1e-12,
                        points=np.geomspace(a * (1 + 1e-8), 2 * a, 40))[0]
    c = contact_curve(ae.Sphere(R), ae.ElasticHalfSpace(E, 0.5), [d], surface_forces=[law])
    assert (c.force[0] - hertz(estar, R, d)[0]) / dF == pytest.approx(1.0, abs=2e-4)
    assert c.stats.penetration == 0.0 and c.pull_off == ()
    s = c.states[0]
    p, _, h = s.profile(np.array([0.5, 1.2]) * s.contact_radius)
    assert p[1] == pytest.approx(float(law.pressure(h[1])), rel=1e-12, abs=0) and h[1] > 0


def test_surface_forces_that_diverge_at_contact_are_refused():
    with pytest.raises(ValueError, match="van_der_waals.*diverges as the gap closes"):
        contact_curve(ae.Sphere(5e-6), ae.ElasticHalfSpace(E, 0.5), [1e-8], surface_forces=[ae.VanDerWaals(1e-20)])
    with pytest.raises(ValueError, match="MaugisDugdale law are not supported"):
        contact_curve(ae.Sphere(5e-6), ae.ElasticHalfSpace(E, 0.5), [1e-8], adhesion=MaugisDugdale(0.01, 1e-9),
                      surface_forces=[ae.Hydration(1e5, 1e-9)])


def test_indentation_below_the_onset_of_contact_over_a_double_layer_is_refused_naming_it():
    """A repulsive double layer holds the probe off the wall: contact starts at a positive indentation
    (the wall is pushed down by q(0) ~ 9e4 Pa before the apex touches); below it there is no contact."""
    law = ae.DoubleLayer(0.025, concentration=1e-2)
    probe, wall = ae.Sphere(5e-6), ae.ElasticLayer(1e6, 0.45, 1e-6)
    onset = contact_curve(probe, wall, contact_radii=[1e-9], surface_forces=[law])
    assert onset.indentation[0] > 0 and onset.force[0] > 0 and onset.stats.penetration == 0.0
    with pytest.raises(ValueError, match=r"indentation 1e-08 m is below the onset of contact \(3\.99"):
        contact_curve(probe, wall, [1e-8, 6e-8], surface_forces=[law])


# -- the basis size under error control ---------------------------------------------------------------------------

def test_too_few_modes_are_refined_and_the_estimate_is_honest(monkeypatch):
    """With the automatic basis made deliberately too small (3 modes on a layer at a/L up to 2.9: the force 5e-4 off, estimated 1.7e-2), the curve is solved
    again with twice the modes until the estimate (N against 2N at the widest state) is below MODES_RTOL; the
    refined curve is the default one to that tolerance, and the unrefined curve's estimate is at least half its
    true error."""
    from afm_ehd.solvers import contact as C

    layer = ae.ElasticLayer(E, 0.45, 1e-6)
    d = np.linspace(20e-9, 800e-9, 6)  # a / L up to 2.9
    ref = contact_curve(ae.Sphere(5e-6), layer, d)
    assert ref.stats.modes_error < C.MODES_RTOL and ref.stats.mode_refinements == 0
    monkeypatch.setattr(C._Contact, "_base_modes", lambda self, a, c=None: 3)
    monkeypatch.setattr(C, "MODE_REFINEMENTS", 0)
    with pytest.warns(ae.AccuracyWarning, match="changes by"):
        crude = contact_curve(ae.Sphere(5e-6), layer, d)
    true_err = np.max(np.abs(crude.force - ref.force)) / ref.force.max()
    assert true_err > 1e-4 and crude.stats.modes_error > 0.5 * true_err and crude.stats.modes == 3
    monkeypatch.setattr(C, "MODE_REFINEMENTS", 3)
    fine = contact_curve(ae.Sphere(5e-6), layer, d)
    assert fine.stats.mode_refinements >= 2 and fine.stats.modes_error < C.MODES_RTOL
    assert np.max(np.abs(fine.force / ref.force - 1)) < C.MODES_RTOL


def test_chosen_modes_too_few_warn_naming_them():
    """modes=4 on a layer at a/L ~ 2: not refined (the user's choice) but warned, naming the count and the estimate;
    enough modes do not warn."""
    layer = ae.ElasticLayer(E, 0.45, 1e-6)
    with pytest.warns(ae.AccuracyWarning, match=r"with modes=4 the force or indentation changes by .* of its scale"):
        c = contact_curve(ae.Sphere(5e-6), layer, [800e-9], modes=4)
    assert c.stats.modes == 4 and c.stats.modes_error > 1e-5
    c = contact_curve(ae.Sphere(5e-6), layer, [800e-9], modes=40)
    assert c.stats.modes_error < 1e-5


@pytest.mark.parametrize("a_over_L", [40.0, pytest.param(200.0, marks=pytest.mark.slow)])
def test_tranters_closed_form_of_the_basis_transforms_is_the_quadrature(a_over_L, monkeypatch):
    """A contact many layer thicknesses wide takes the basis' Hankel transforms from Tranter's closed form
    a^2 g_n j_2n(k a) instead of the quadrature in x = sin(theta) (whose cost grows as (a/L)^2): the two give the
    same deflections, and the same contact, to 1e-10."""
    from afm_ehd.numerics import contact_basis as cb
    from afm_ehd.solvers.contact import _Contact

    L = 0.1e-6
    layer = ae.ElasticLayer(1e6, 0.3, L)
    a = a_over_L * L
    r = a * np.r_[np.linspace(0.0, 1.0, 7), 1.3, 2.0]
    # (the closed form is taken: the quadrature would need more than CLOSED_FORM_RATIO points per mode)
    assert 40 + 8 + math.ceil(cb.S_POINTS_PER_RADIAN * cb.REMAINDER_KL_MAX * a_over_L) > cb.CLOSED_FORM_RATIO * 40
    closed = cb.EdgeBasis(layer.response, a, 40, span=2 * a)
    monkeypatch.setattr(cb, "CLOSED_FORM_RATIO", 10**9)
    quadrature = cb.EdgeBasis(layer.response, a, 40, span=2 * a)
    m_q = quadrature.matrix(r)
    monkeypatch.undo()
    m_c = closed.matrix(r)
    assert np.max(np.abs(m_c - m_q)) < 1e-10 * np.max(np.abs(m_q))
    s_c = _Contact(ae.Sphere(0.05), layer, None, None).solve(a)
    monkeypatch.setattr(cb, "CLOSED_FORM_RATIO", 10**9)
    s_q = _Contact(ae.Sphere(0.05), layer, None, None).solve(a)
    assert s_c.force == pytest.approx(s_q.force, rel=1e-10) and s_c.apex == pytest.approx(s_q.apex, rel=1e-10)
