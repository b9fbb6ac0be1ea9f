"""Pressure-to-deflection operator against closed forms and an independent quadrature."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.numerics import RadialGrid
from afm_ehd.physics.elasticity import plane_strain_modulus, shear_modulus

from reference import reynolds_deflection, reynolds_pressure

E = 1e6
MU, R, V, D = 1e-3, 1e-3, 1e-6, 50e-9
C = math.sqrt(2 * R * D)      # lubrication radius sqrt(2RD)
SQ = math.sqrt(R * D)          # the paper's sqrt(RD) for script-L
R_TARGET = np.array([0.0, 0.5, 1.0, 2.0, 5.0]) * C


def reynolds(r):
    return reynolds_pressure(r, MU, R, V, D)


# -- Boussinesq closed forms (half-space) -------------------------------------------
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.5])
def test_uniform_disc_centre_and_edge(nu):
    a, p0 = 2e-6, 3e3
    wall = ae.ElasticHalfSpace(E, nu)
    es = plane_strain_modulus(E, nu)
    w = wall.deflection(lambda r: np.where(r < a, p0, 0.0), [0.0, a], length_scale=a, breakpoints=(a,))
    assert w[0] == pytest.approx(2 * p0 * a / es, rel=1e-10)
    assert w[1] == pytest.approx(4 * p0 * a / (math.pi * es), rel=1e-10)


def test_uniform_disc_far_field_is_point_load():
    # far from the load w = F / (pi E* r) (1 + a^2 / 8 r^2 + ...): the far field is not cut at r_max
    a, p0, nu = 1e-6, 1e3, 0.3
    r = np.array([50.0, 200.0, 900.0]) * a
    w = ae.ElasticHalfSpace(E, nu).deflection(lambda s: np.where(s < a, p0, 0.0), r, length_scale=a, breakpoints=(a,))
    F = math.pi * a * a * p0
    exact = F / (math.pi * plane_strain_modulus(E, nu) * r) * (1 + a * a / (8 * r * r))
    assert np.allclose(w, exact, rtol=1e-8, atol=0)


def test_hertz_pressure_over_contact():
    a, p0, nu = 1.5e-6, 2e4, 0.45
    r = np.linspace(0, a, 7)
    pressure = lambda s: p0 * np.sqrt(np.clip(1 - (s / a) ** 2, 0, None))
    w = ae.ElasticHalfSpace(E, nu).deflection(pressure, r, length_scale=a, breakpoints=(a,))
    exact = math.pi * p0 * (2 * a * a - r**2) / (4 * a * plane_strain_modulus(E, nu))
    assert np.allclose(w, exact, rtol=1e-7, atol=0)


# -- thin-layer limits ----------------------------------------------------------------
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_winkler_limit(nu):
    L = 1e-3 * C
    layer = ae.ElasticLayer(E, nu, L)
    w = layer.deflection(reynolds, R_TARGET, length_scale=C)
    exact = layer.winkler_compliance * reynolds(R_TARGET)
    # next order is O((L/C)^2) = 1e-6 relative
    assert np.allclose(w, exact, rtol=1e-4, atol=0)


def test_incompressible_thin_limit():
    L = 1e-3 * C
    layer = ae.ElasticLayer(E, 0.5, L)
    G = shear_modulus(E, 0.5)
    w = layer.deflection(reynolds, R_TARGET, length_scale=C)
    # p = P / (1 + x^2)^2 with x = r / C:  laplacian p = P (16 x^2 - 8) / (C^2 (1 + x^2)^4)
    x = R_TARGET / C
    P = 3 * MU * R * V / D**2
    lap = P * (16 * x**2 - 8) / (C**2 * (1 + x**2) ** 4)
    exact = -(L**3 / (3 * G)) * lap
    assert np.abs(w - exact).max() < 1e-3 * np.abs(exact).max()


# -- independent high-precision quadrature ------------------------------------------
@pytest.mark.parametrize("script_l", [0.01, 1.0, 100.0])
@pytest.mark.parametrize("nu", [0.0, 0.45, 0.5])
def test_reynolds_pressure_on_layers_against_quadrature(script_l, nu):
    L = script_l * SQ
    layer = ae.ElasticLayer(E, nu, L)
    w = layer.deflection(reynolds, R_TARGET, length_scale=C)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # quad's round-off notices on negligible subintervals
        ref = np.array([reynolds_deflection(r, E, nu, L, MU, R, V, D) for r in R_TARGET])
    assert np.abs(w - ref).max() <= 1e-4 * np.abs(ref).max()


@pytest.mark.parametrize("nu", [0.0, 0.5])
def test_reynolds_pressure_on_halfspace_against_quadrature(nu):
    w = ae.ElasticHalfSpace(E, nu).deflection(reynolds, R_TARGET, length_scale=C)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = np.array([reynolds_deflection(r, E, nu, None, MU, R, V, D) for r in R_TARGET])
    assert np.abs(w - ref).max() <= 1e-6 * np.abs(ref).max()


# -- array form and operator properties --------------------------------------------------
def test_array_form_on_grid_matches_callable_form():
    layer = ae.ElasticLayer(E, 0.3, SQ)
    grid = RadialGrid.stretched(C, layer.default_r_max(C), order=10)
    w_nodes = layer.deflection(reynolds(grid.nodes), grid=grid)
    w_call = layer.deflection(reynolds, grid.nodes[:40], length_scale=C)
    assert np.allclose(w_nodes[:40], w_call, rtol=1e-6, atol=1e-6 * np.abs(w_call).max())


def test_operator_scales_inversely_with_modulus_and_rigid_is_zero():
    grid = RadialGrid.stretched(C, 40 * C)
    a = ae.ElasticLayer(E, 0.45, SQ).deflection_operator(grid)
    b = ae.ElasticLayer(4 * E, 0.45, SQ).deflection_operator(grid)
    assert np.allclose(b.matrix, a.matrix / 4, rtol=1e-12, atol=0)
    assert np.allclose(a.scaled(0.25).matrix, b.matrix, rtol=1e-12, atol=0)
    assert not np.any(ae.RigidWall().deflection(reynolds, R_TARGET))
    assert ae.RigidWall().deflection_operator(grid).method == "rigid"


def test_methods_are_chosen_by_thickness():
    grid = RadialGrid.stretched(C, 40 * C)
    assert ae.ElasticHalfSpace(E, 0.3).deflection_operator(grid).method == "halfspace"
    assert ae.ElasticLayer(E, 0.3, 10 * C).deflection_operator(grid).method == "halfspace+remainder"
    assert ae.ElasticLayer(E, 0.3, 0.05 * C).deflection_operator(grid).method == "hankel+local-series"
    assert ae.ElasticLayer(E, 0.3, 0.001 * C).deflection_operator(grid).method == "local-series"
    uniform = RadialGrid(np.linspace(0.0, 10 * C, 21), order=8)
    assert ae.ElasticLayer(E, 0.3, 0.05 * C).deflection_operator(uniform).method == "hankel"


def _pure_hankel(wall, grid):
    from afm_ehd.numerics import deflection as dm
    old = dm.SERIES_RTOL, dm.SERIES_RTOL_COMPRESSIBLE
    try:
        dm.SERIES_RTOL = dm.SERIES_RTOL_COMPRESSIBLE = -1.0  # reject the series everywhere
        op = wall.deflection_operator(grid)
    finally:
        dm.SERIES_RTOL, dm.SERIES_RTOL_COMPRESSIBLE = old
    assert op.method == "hankel"
    return op


@pytest.mark.parametrize("nu", [0.0, 0.45, 0.5])
def test_hybrid_thin_layer_operator_matches_full_hankel(nu):
    # Hankel rows on the fine inner panels with local sources, series rows outside
    grid = RadialGrid.stretched(C, 40 * C, order=10)
    wall = ae.ElasticLayer(E, nu, 0.03 * C)
    hybrid = wall.deflection_operator(grid)
    assert hybrid.method == "hankel+local-series"
    full = _pure_hankel(wall, grid)
    p = reynolds(grid.nodes)
    a, b = hybrid(p), full(p)
    assert np.abs(a - b).max() < 1e-4 * np.abs(b).max()


@pytest.mark.parametrize("thickness, r_max, method", [(2.0, 20.0, "halfspace+remainder"), (0.2, 10.0, "hankel")])
def test_wavenumber_and_panel_rules_are_converged(monkeypatch, thickness, r_max, method):
    # the Hankel-space rules (points per radian of phase, oscillation periods per k-panel) are
    # sized near what Gauss-Legendre needs: a rule with 4x the points per radian and 1 period
    # per k-panel must give the same matrix to round-off (measured 1e-13 of the largest entry;
    # 0.6x the production points per radian already misses by 4e-5)
    from afm_ehd.numerics import deflection as dm
    grid = RadialGrid.stretched(C, r_max * C, order=8)
    wall = ae.ElasticLayer(E, 0.45, thickness * C)
    op = wall.deflection_operator(grid)
    assert op.method == method
    monkeypatch.setattr(dm, "S_POINTS_PER_RADIAN", 4 * dm.S_POINTS_PER_RADIAN)
    monkeypatch.setattr(dm, "K_PANEL_PERIODS", 1.0)
    ref = wall.deflection_operator(grid)
    assert ref.n_wavenumbers >= 2 * op.n_wavenumbers
    assert np.abs(op.matrix - ref.matrix).max() < 1e-11 * np.abs(ref.matrix).max()
    p = reynolds(grid.nodes)
    assert np.abs(op(p) - ref(p)).max() < 1e-12 * np.abs(ref(p)).max()


@pytest.mark.parametrize("nu", [0.0, pytest.param(0.45, marks=pytest.mark.slow), pytest.param(0.5, marks=pytest.mark.slow)])
def test_series_and_hankel_methods_agree_where_they_meet(nu):
    # just inside the local-series regime, the Hankel-space operator must give the same deflection
    grid = RadialGrid.stretched(C, 40 * C, order=10)
    # thickest layer the series criterion still accepts (scan downwards)
    for L in np.geomspace(1.0, 0.01, 60) / grid.band_limit:
        wall = ae.ElasticLayer(E, nu, L)
        series = wall.deflection_operator(grid)
        if series.method == "local-series":
            break
    assert series.method == "local-series"
    hankel = _pure_hankel(wall, grid)
    p = reynolds(grid.nodes)
    a, b = series(p)[:60], hankel(p)[:60]
    assert np.abs(a - b).max() < 1e-4 * np.abs(b).max()


def test_grid_integrates_force_exactly():
    grid = RadialGrid.stretched(C, 30 * C)
    F = grid.area_weights() @ reynolds(grid.nodes)
    rm = grid.r_max
    exact = 2 * math.pi * 12 * MU * R**3 * V * 0.5 * (1 / C**2 - 1 / (rm**2 + C**2))
    assert F == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("kwargs, word", [
    (dict(pressure=lambda r: r * 0, r=None), "r"),
    (dict(pressure=lambda r: r * 0, r=[-1e-6]), "r"),
    (dict(pressure=lambda r: r * 0, r=[np.nan]), "r"),
    (dict(pressure=lambda r: r * np.nan, r=[0.0]), "pressure"),
    (dict(pressure=lambda r: r * 0, r=[0.0], resolution="best"), "resolution"),
    (dict(pressure=lambda r: r * 0, r=[0.0], length_scale=-1.0), "length_scale"),
    (dict(pressure=np.ones(5), r=None), "grid"),
])
def test_deflection_rejects_bad_input(kwargs, word):
    with pytest.raises(ValueError, match=word):
        ae.ElasticHalfSpace(E, 0.3).deflection(**kwargs)
