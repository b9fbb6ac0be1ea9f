"""Navier slip at the probe and the wall (issue 16, "Slip at either surface").

Checked against independent computations:

* the mobility factor against the flux of plane Poiseuille flow with Navier
  conditions, solved here numerically (mpmath: the 2x2 system for the
  profile's constants, the flux by quadrature), and its limits;
* Vinogradova's closed-form drag corrections (equal slip; one surface)
  against a direct mpmath quadrature of the Reynolds force, and the
  package's general f*(D; b1, b2) and outer-pressure factor likewise;
* ``simulate`` (rigid wall, constant-speed approach) and ``linear_response``
  (rigid wall, G'') against f*, to the tolerance they promise;
* zero slip gives today's results bit for bit; the Newton Jacobian with
  slip against finite differences; a small oscillation with slip on a soft
  wall in the time domain against linear_response.
"""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.io.scene_toml import SceneFileError, scene_from_toml, scene_to_toml
from afm_ehd.physics import slip as law
from afm_ehd.solvers.problem import Problem
from afm_ehd.solvers.state import System
from jacobian_check import jacobian_error

R, MU = 10e-6, 1e-3
mp.mp.dps = 20


# -- the law -------------------------------------------------------------------------------------------
def _poiseuille_flux_factor(h, b1, b2):
    """Flux of u = g z (h - z) + c1 + c2 z (g = 1) with u = b2 u' at z = 0 and u = -b1 u' at z = h, over h^3/6."""
    # in units of h (z = h t, b = h beta; quad's absolute floor would swamp a flux of 1e-31 m^3/s)
    b1, b2 = mp.mpf(b1) / mp.mpf(h), mp.mpf(b2) / mp.mpf(h)
    # u(0) - b2 u'(0) = 0:  c1 - b2 (1 + c2) = 0 ;  u(1) + b1 u'(1) = 0:  c1 + c2 + b1 (-1 + c2) = 0
    c1, c2 = mp.lu_solve(mp.matrix([[1, -b2], [1, 1 + b1]]), mp.matrix([b2, b1]))
    q = mp.quad(lambda t: t * (1 - t) + c1 + c2 * t, [0, 1])
    return 6 * q


@pytest.mark.parametrize("b1, b2", [(0.0, 0.0), (3e-9, 0.0), (0.0, 3e-9), (2e-9, 2e-9), (1e-9, 7e-9), (5e-7, 2e-8)])
def test_mobility_factor_is_the_navier_poiseuille_flux(b1, b2):
    for h in (1e-10, 1e-9, 1e-8, 1e-6):
        ref = _poiseuille_flux_factor(h, b1, b2)
        assert float(law.mobility_factor(h, b1, b2)) == pytest.approx(float(ref), rel=1e-14)
        assert float(law.mobility(h, MU, b1, b2)) == pytest.approx(float(h**3 / (12 * MU) * ref), rel=1e-14)


def test_mobility_factor_limits_and_gap_derivative():
    h = np.geomspace(1e-10, 1e-6, 9)
    b = 4e-9
    assert np.all(law.mobility_factor(h, 0.0, 0.0) == 1.0)
    np.testing.assert_allclose(law.mobility_factor(h, b, b), 1 + 6 * b / h, rtol=1e-14)
    np.testing.assert_allclose(law.mobility_factor(h, b, 0.0), (h + 4 * b) / (h + b), rtol=1e-14)
    np.testing.assert_allclose(law.mobility_factor(h, 0.0, b), (h + 4 * b) / (h + b), rtol=1e-14)
    for b1, b2 in ((b, 0.0), (b, 3 * b), (0.0, 0.0)):
        for hh in h:
            ref = mp.diff(lambda x: x**3 * (x * x + 4 * x * (b1 + b2) + 12 * b1 * b2) / (x * (x + b1 + b2))
                          / (12 * MU), mp.mpf(hh))
            assert float(law.mobility_gap_derivative(hh, MU, b1, b2)) == pytest.approx(float(ref), rel=1e-13)


def _reynolds_force_factor(D, b1, b2):
    """F / (6 pi mu R^2 V / D) by quadrature in r of the Reynolds solution.

    ``r h^3 f p' = 6 mu Z' r^2 / 2`` from the axis; by parts ``F = -pi int r^2 p' dr = 6 pi mu V int r^3 / (h^3 f) dr``,
    written with ``r = sqrt(2 R D) s``, ``h = D u``, ``u = 1 + s^2`` as ``4 int s^3 / (u^3 f) ds`` (no dimensions,
    so that mpmath's absolute error floor cannot matter).
    """
    B1, B2 = mp.mpf(b1) / mp.mpf(D), mp.mpf(b2) / mp.mpf(D)

    def g(s):
        u = 1 + s * s
        return 4 * s**3 * (u + B1 + B2) / (u * u * (u * u + 4 * u * (B1 + B2) + 12 * B1 * B2))

    return mp.quad(g, [0] + [mp.mpf(10) ** k for k in range(-1, 7)] + [mp.inf])


def _reynolds_pressure_factor(h, b1, b2):
    """p(h) / (3 mu R V / h^2) with p = 6 mu R V int_h^inf dh / (h^3 f) (as 2 int_1^inf du / (u^3 f), h' = h u)."""
    B1, B2 = mp.mpf(b1) / mp.mpf(h), mp.mpf(b2) / mp.mpf(h)
    return 2 * mp.quad(lambda u: (u + B1 + B2) / (u * u * (u * u + 4 * u * (B1 + B2) + 12 * B1 * B2)),
                       [1] + [mp.mpf(10) ** k for k in range(1, 13)] + [mp.inf])


def vinogradova_equal(D, b):
    """f* for slip length b on both surfaces (Vinogradova 1995)."""
    D, b = mp.mpf(D), mp.mpf(b)
    x = D / (6 * b)
    return (D / (3 * b)) * ((1 + x) * mp.log(1 + 1 / x) - 1)


def vinogradova_one(D, b):
    """f* for slip on one surface only, as derived here: (1/4) {1 + (3D/2b) [(1 + D/4b) ln(1 + 4b/D) - 1]}."""
    D, b = mp.mpf(D), mp.mpf(b)
    x = D / (4 * b)
    return (1 + (3 * D / (2 * b)) * ((1 + x) * mp.log(1 + 1 / x) - 1)) / 4


@pytest.mark.parametrize("ratio", [1e-4, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e4])
def test_drag_factor_equals_vinogradova_and_direct_quadrature(ratio):
    D = 1e-8
    b = ratio * D
    eq = _reynolds_force_factor(D, b, b)
    one = _reynolds_force_factor(D, b, 0.0)
    assert float(vinogradova_equal(D, b)) == pytest.approx(float(eq), rel=1e-12)
    assert float(vinogradova_one(D, b)) == pytest.approx(float(one), rel=1e-12)
    assert float(law.drag_factor(D, b, b)) == pytest.approx(float(eq), rel=1e-13)
    assert float(law.drag_factor(D, b, 0.0)) == pytest.approx(float(one), rel=1e-13)
    assert float(law.drag_factor(D, 0.0, b)) == pytest.approx(float(one), rel=1e-13)


def test_the_one_surface_formula_quoted_in_the_brief_is_not_the_reynolds_drag():
    """(D/6b)[(1 + D/4b) ln(1 + 4b/D) - 1] tends to 1/3, not 1, as b -> 0: the 1/4 + 3/4 split is missing."""
    D, b = 1e-8, 1e-12
    quoted = (D / (6 * b)) * ((1 + D / (4 * b)) * math.log1p(4 * b / D) - 1)
    assert quoted == pytest.approx(1 / 3, rel=1e-3)
    assert float(law.drag_factor(D, b, 0.0)) == pytest.approx(1 - b / D, abs=1e-7)  # O((b/D)^2) = 2e-8 left


@pytest.mark.parametrize("b1, b2", [(1e-9, 0.0), (2e-9, 2e-9), (1e-9, 6e-9), (3e-7, 1e-10), (1e-13, 2e-13)])
def test_general_slip_factors_against_quadrature(b1, b2):
    for h in (1e-10, 1e-9, 1e-8, 1e-7, 1e-5):
        assert float(law.drag_factor(h, b1, b2)) == pytest.approx(float(_reynolds_force_factor(h, b1, b2)), rel=1e-13)
        assert float(law.outer_pressure_factor(h, b1, b2)) == pytest.approx(
            float(_reynolds_pressure_factor(h, b1, b2)), rel=1e-13)


def test_drag_factor_derivative_against_differentiated_quadrature():
    b1, b2, h = 1e-9, 6e-9, 5e-9
    with mp.workdps(20):
        ref = mp.diff(lambda d: _reynolds_force_factor(d, b1, b2), mp.mpf(h))
    assert float(law.drag_factor_derivative(h, b1, b2)) == pytest.approx(float(ref), rel=1e-8)


def test_series_and_closed_form_meet():
    # both branches of J1, J2 at the switch (x = 0.05) agree to rounding
    D, b = 1.0, 0.05 / 6
    lo, hi = law.drag_factor(np.array([D * (1 + 1e-12), D * (1 - 1e-12)]), b, b)
    assert abs(lo - hi) < 1e-13
    lo, hi = law.outer_pressure_factor(np.array([D * (1 + 1e-12), D * (1 - 1e-12)]), b, b)
    assert abs(lo - hi) < 1e-13


# -- the scene component -------------------------------------------------------------------------------
def _approach(wall=None, slip=None, cantilever=None):
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall or ae.RigidWall(), ae.Approach(100e-9, 10e-9, 1e-6),
                    slip=slip, cantilever=cantilever)


def test_slip_validation_names_parameter_value_and_range():
    with pytest.raises(ValueError, match=r"probe \(slip length\) must be >= 0 m, got -1e-09"):
        ae.Slip(-1e-9)
    with pytest.raises(ValueError, match=r"wall \(slip length\) must be finite, got nan"):
        ae.Slip(0.0, math.nan)
    with pytest.raises(ValueError, match=r"wall \(slip length\) must be finite, got inf"):
        ae.Slip(wall=math.inf)
    with pytest.raises(TypeError, match=r"probe \(slip length\) must be a real number, got str"):
        ae.Slip("5 nm")
    with pytest.raises(TypeError, match="slip must be a Slip or None, got float"):
        _approach(slip=1e-9)
    with pytest.raises(TypeError, match="slip must be a Slip or None"):
        ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), [1e-8], [1.0], slip=(1e-9, 0))
    with pytest.raises(ValueError, match="probe"):
        ae.Scene.from_dict({**_approach().to_dict(), "slip": {"probe": -1.0, "wall": 0.0}})
    with pytest.raises(ValueError, match="unexpected"):
        ae.Scene.from_dict({**_approach().to_dict(), "slip": {"prob": 1.0}})


def test_describe_shows_slip_only_when_present():
    plain = _approach().describe()
    assert "slip" not in str(plain).lower()
    d = _approach(slip=ae.Slip(10e-9, 0.0)).describe()
    assert d.groups["b_probe/D_min"][0] == pytest.approx(1.0)
    assert d.groups["f*(D_min)"][0] == pytest.approx(float(law.drag_factor(10e-9, 10e-9, 0.0)))
    assert d.scales["b_wall"][0] == 0.0
    assert any("Navier slip" in e for e in d.effects) and "b_probe = 1e-08 m" in d.title
    assert "b_probe/D_min" in d.to_dict()["groups"]


def test_slip_round_trips_through_scene_toml_and_result_files(tmp_path):
    s = _approach(slip=ae.Slip(3e-9, 7e-9))
    text = scene_to_toml(s)
    assert "[slip]" in text and "probe = 3e-09" in text.replace("  ", " ")
    assert scene_from_toml(text) == s
    assert ae.Scene.from_dict(s.to_dict()) == s
    assert "slip" not in _approach().to_dict() and "[slip]" not in scene_to_toml(_approach())
    res = ae.simulate(s, samples=8, output=tmp_path / "run.h5")
    back = ae.read_result(tmp_path / "run.h5")
    assert back.scene == s and back.scene.slip == ae.Slip(3e-9, 7e-9)
    np.testing.assert_array_equal(back.force, res.force)
    with pytest.raises(SceneFileError, match=r"slip\.wall: .*must be >= 0 m, got -1"):
        scene_from_toml(text.replace("7e-09", "-1.0"))
    with pytest.raises(SceneFileError, match=r"slip\.probe: a number in m is needed, got the string '3 nm' "
                                             r"\(write probe = 3e-09\)"):
        scene_from_toml(text.replace("3e-09", '"3 nm"'))


# -- the solvers ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("b", [(5e-9, 5e-9), (20e-9, 0.0), (0.0, 1e-6), (3e-9, 7e-9)])
def test_simulated_rigid_drag_with_slip_is_vinogradova(b):
    res = ae.simulate(_approach(slip=ae.Slip(*b)))  # default preset: tolerance 1e-3
    D = res.apex_height
    F = 6 * math.pi * MU * R**2 * 1e-6 / D * law.drag_factor(D, *b)
    assert np.max(np.abs(res.force / F - 1)) < 1e-3
    # the slip lowers the drag by f* (the no-slip force is 1 / f* times larger)
    assert np.all(res.force < 6 * math.pi * MU * R**2 * 1e-6 / D)


def test_simulated_rigid_drag_with_slip_and_cantilever_is_vinogradova():
    """The integrated path (apex unknown, Newton on the slip Jacobian) with a stiff spring."""
    b = (10e-9, 10e-9)
    res = ae.simulate(_approach(slip=ae.Slip(*b), cantilever=ae.Cantilever(1e3)), samples=50)
    Z = res.apex_height
    dZ = np.gradient(Z, res.time)
    F = -6 * math.pi * MU * R**2 * dZ / Z * law.drag_factor(Z, *b)
    inner = slice(5, -5)
    assert np.max(np.abs(res.force[inner] / F[inner] - 1)) < 1e-3


@pytest.mark.parametrize("b", [(5e-9, 5e-9), (20e-9, 0.0), (2e-6, 1e-6)])
def test_linear_response_rigid_loss_with_slip_is_vinogradova(b):
    gaps = np.array([5e-9, 20e-9, 100e-9])
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), gaps, [10.0, 1e3], slip=ae.Slip(*b))
    omega = 2 * math.pi * df.frequency.to_numpy()
    ref = 6 * math.pi * MU * R**2 * omega / df.gap.to_numpy() * law.drag_factor(df.gap.to_numpy(), *b)
    assert np.max(np.abs(df.G_loss / ref - 1)) < 1e-3
    np.testing.assert_allclose(df.G_loss_rigid, ref, rtol=1e-14)
    assert np.all(df.G_storage == 0.0)


SOFT = ae.ElasticLayer(1e6, 0.45, 1e-6)
DLVO = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))


def test_zero_slip_is_the_no_slip_result_bit_for_bit():
    osc = ae.Oscillation(20e-9, 10e-9, 100.0)
    kw = dict(samples=40, preset="fast")
    plain = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(0.1), SOFT, osc, DLVO), **kw)
    zero = ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(0.1), SOFT, osc, DLVO, slip=ae.Slip()), **kw)
    np.testing.assert_array_equal(plain.force, zero.force)
    np.testing.assert_array_equal(plain.deflection, zero.deflection)
    args = (ae.Sphere(R), ae.Fluid(0.1), SOFT, [10e-9, 30e-9], [10.0, 1e3], DLVO)
    a, b = ae.linear_response(*args), ae.linear_response(*args, slip=ae.Slip(0.0, 0.0))
    for col in ("G_storage", "G_loss", "G_loss_rigid"):
        np.testing.assert_array_equal(a[col], b[col])
    # and the slip results tend to it continuously: a 1e-4 D slip moves G* by ~ 2e-4 (f* = 1 - 2 b / D)
    c = ae.linear_response(*args, slip=ae.Slip(1e-12, 1e-12))
    rel = np.abs((c.G_loss - a.G_loss) / a.G_loss)
    assert 0 < rel.max() < 5e-4


def test_jacobian_with_slip_matches_finite_differences():
    s = ae.Scene(ae.Sphere(R), ae.Fluid(0.1), ae.ElasticHalfSpace(1e6, 0.45), ae.Oscillation(20e-9, 10e-9, 100.0),
                 DLVO, cantilever=ae.Cantilever(0.3, 2e-9), slip=ae.Slip(15e-9, 4e-9))
    pb = Problem(s, "fast")
    system = System(pb)
    rng = np.random.default_rng(5)
    t = 0.3 / s.motion.frequency
    x = system.join(pressure=pb.p_scale * 0.1 * rng.standard_normal(pb.N - 1),
                    deflection=1e-9 * rng.standard_normal(pb.N), apex=18e-9)
    a0, xdot0 = 1e4, 1e-6 * rng.standard_normal(x.size)
    assert jacobian_error(system, t, x, a0, xdot0) < 1e-6


def test_reynolds_matrix_with_slip_is_symmetric_and_uses_the_slip_mobility():
    pb = Problem(_approach(slip=ae.Slip(5e-9, 5e-9)), "fast")
    rey = pb.disc.reynolds
    assert rey.slip == (5e-9, 5e-9)
    h = pb.gap(0.0, np.zeros(pb.N))
    A = rey.stiffness(h)
    np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-14 * np.abs(A).max())
    # A p for p = 1 + r^2 (p' = 2 r) integrates phi_i' 2 r mob r; with phi = 1 the row sums vanish
    np.testing.assert_allclose(A.sum(axis=1), 0.0, atol=1e-12 * np.abs(A).max())
    plain = Problem(_approach(), "fast").disc.reynolds.stiffness(h)
    assert np.all(np.abs(np.diagonal(A)) > np.abs(np.diagonal(plain)))  # slip raises the mobility


def test_small_oscillation_with_slip_on_a_soft_wall_matches_linear_response():
    from afm_ehd.analysis import complex_modulus

    probe, fluid, slip = ae.Sphere(R), ae.Fluid(0.1), ae.Slip(10e-9, 10e-9)
    gap, f = 10e-9, 100.0
    res = ae.simulate(ae.Scene(probe, fluid, SOFT, ae.Oscillation(gap, 0.01 * gap, f, cycles=6), slip=slip),
                      samples=32, preset="fast")  # measured agreement: 1e-4 (default preset), 8e-4 (fast)
    fit = complex_modulus(res, frequency=f, discard_transient=True)
    lin = ae.linear_response(probe, fluid, SOFT, [gap], [f], slip=slip).iloc[0]
    mag = abs(complex(lin.G_storage, lin.G_loss))
    assert abs(fit.G_storage - lin.G_storage) < 1e-2 * mag
    assert abs(fit.G_loss - lin.G_loss) < 1e-2 * mag
    # slip really matters here: G* is far from the no-slip one
    plain = ae.linear_response(probe, fluid, SOFT, [gap], [f]).iloc[0]
    assert abs(complex(lin.G_storage - plain.G_storage, lin.G_loss - plain.G_loss)) > 0.2 * mag


def test_scene_file_slip_reaches_the_simulate_and_linear_response_commands(tmp_path, monkeypatch, capsys):
    import pandas as pd

    from afm_ehd.cli.main import main
    from afm_ehd.io.scene_toml import write_scene

    monkeypatch.chdir(tmp_path)
    slip = ae.Slip(0.0, 10e-9)
    scene = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.Oscillation(20e-9, 10e-9, 100.0, cycles=1),
                     slip=slip)
    write_scene(scene, tmp_path / "slip.toml")
    assert main(["linear-response", "slip.toml", "--gaps", "10e-9,40e-9", "--frequencies", "100", "-o", "lr.csv"]) == 0
    assert "b_wall = 1e-08 m" in capsys.readouterr().out
    table = pd.read_csv(tmp_path / "lr.csv")
    ref = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), [10e-9, 40e-9], [100.0], slip=slip)
    np.testing.assert_allclose(table.G_loss, ref.G_loss, rtol=1e-12)
    assert main(["simulate", "slip.toml", "-o", "run.h5", "--preset", "fast", "-q"]) == 0
    assert ae.read_result(tmp_path / "run.h5").scene.slip == slip
