"""Frequency-domain linear response G*(D, omega) = G' + i G'' against closed forms,
asymptotes, an over-resolved solution and itself.

Convention (see :mod:`afm_ehd.solvers.linear_response`): ``F = -(G' + i G'') dZ e^{i omega t}``;
a rigid wall gives ``G' = 0``, ``G'' = 6 pi mu R^2 omega / D``.
"""
import math

import numpy as np
import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.scene import walls as walls_mod
from afm_ehd.solvers import (characteristic_distance, linear_response, master_curves,
                             weak_coupling_storage)
from afm_ehd.solvers.errors import SnapInError
from afm_ehd.solvers.linear_response import weak_coupling_distance

# the paper's high-frequency scene
R, MU, E, NU, L_PAPER, F_HI = 10e-6, 0.1, 1e6, 0.45, 1e-6, 1e3
PROBE, FLUID = ae.Sphere(R), ae.Fluid(MU)
OVER = dict(order=14, core_panel=0.25, growth=1.3)  # over-resolved grid preset for references


def rigid_loss(D, f):
    return 6.0 * math.pi * MU * R**2 * 2.0 * math.pi * np.asarray(f) / np.asarray(D)


def freq_for_ratio(wall, D, ratio):
    """Frequency [Hz] at which the first-order G'/G''_rigid equals ``ratio`` at gap D (G'_1/G'' ~ omega)."""
    per_hz = float(weak_coupling_storage(PROBE, FLUID, wall, D, 1.0)) / float(rigid_loss(D, 1.0))
    return ratio / per_hz


# -- 1. rigid wall -------------------------------------------------------------------
def test_rigid_wall_is_reynolds_damping():
    gaps = [1e-9, 1e-8, 1e-7, 1e-6]
    freqs = [1.0, 1e3, 1e5]
    df = linear_response(PROBE, FLUID, ae.RigidWall(), gaps, freqs)
    assert len(df) == 12
    exact = rigid_loss(df.gap.to_numpy(), df.frequency.to_numpy())
    np.testing.assert_allclose(df.G_loss, exact, rtol=1e-6, atol=0)
    np.testing.assert_allclose(df.G_loss_rigid, exact, rtol=1e-14, atol=0)
    assert np.all(np.abs(df.G_storage) <= 1e-12 * df.G_loss)
    assert np.all(df.deflection_amplitude == 0) and np.all(df.static_force == 0)


# -- 2. weak coupling (first order in compliance) --------------------------------------
HALF = ae.ElasticHalfSpace(E, NU)
D_THIN = 100e-9
L_THIN = 1e-3 * math.sqrt(2 * R * D_THIN)  # L / sqrt(2 R D) = 1e-3 at D_THIN
THIN_COMP = ae.ElasticLayer(E, 0.3, L_THIN)
THIN_INCOMP = ae.ElasticLayer(E, 0.5, L_THIN)


def closed_form_storage(wall, D, f):
    """The three closed forms, written out here independently of weak_coupling_storage."""
    w = 2 * math.pi * f
    if isinstance(wall, ae.ElasticHalfSpace):
        es = wall.youngs_modulus / (1 - wall.poisson_ratio**2)
        return 27 * math.pi**3 / 2**3.5 * w**2 * MU**2 * R**3.5 / (es * D**2.5)
    if wall.poisson_ratio < 0.5:
        return 6 * math.pi * wall.winkler_compliance * w**2 * MU**2 * R**3 / D**3
    G = wall.youngs_modulus / (2 * (1 + wall.poisson_ratio))
    return 2.4 * math.pi * w**2 * MU**2 * R**2 * wall.thickness**3 / (G * D**4)


# (wall, reference gap D0 where G'_1/G'' = 1e-3 at the chosen frequency, exponent n of
# G'_1/G'' ~ D^-n). The frequency is whatever makes the ratio 1e-3 at D0 (469 MHz for the
# incompressible layer, which is very stiff: a mathematical check, not a physical scene).
WEAK_CASES = {
    "half-space": (HALF, 1e-6, 1.5),
    "thin compressible layer nu=0.3": (THIN_COMP, D_THIN, 2.0),
    "thin incompressible layer nu=0.5": (THIN_INCOMP, D_THIN, 3.0),
}


# a check against closed forms, deep in the weak range (D up to 0.5 R; 469 MHz for the stiff thin layer, see
# above): the lubrication model's validity is not the point
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.ModelValidityWarning")
@pytest.mark.parametrize("case", list(WEAK_CASES))
def test_weak_coupling_asymptote(case):
    """Deep in the weak-coupling range (G'/G'' = 1e-3 .. 1e-4, D >> D_c) G' is the closed-form
    first-order storage and G'' the rigid damping; towards D_c the deviation grows like (G'/G'')^2."""
    wall, D0, n = WEAK_CASES[case]
    f = freq_for_ratio(wall, D0, 1e-3)
    # deep range: G'/G'' = 1e-3, 3e-4, 1e-4
    deep = D0 * (np.array([1e-3, 3e-4, 1e-4]) / 1e-3) ** (-1.0 / n)
    df = linear_response(PROBE, FLUID, wall, deep, [f])
    ratio = (df.G_storage / df.G_loss).to_numpy()
    assert ratio.min() > 9e-5 and ratio.max() < 1.1e-3  # far above the ~1e-13 noise of the complex solve
    exact = np.array([closed_form_storage(wall, D, f) for D in df.gap])
    np.testing.assert_allclose(df.G_storage, exact, rtol=1e-3)
    np.testing.assert_allclose(df.G_storage, weak_coupling_storage(PROBE, FLUID, wall, df.gap.to_numpy(), f),
                               rtol=1e-3)
    np.testing.assert_allclose(df.G_loss / df.G_loss_rigid, 1.0, rtol=1e-4)

    # convergence: at three gaps nearer D_c (G'/G'' ~ 1e-2 .. 1e-1) the deviation from the
    # first-order forms is well above the discretisation floor and must fall steadily with D
    near = D0 * (np.array([0.1, 0.2, 0.4]) if wall is HALF else np.array([0.25, 0.4, 0.6]))
    dn = linear_response(PROBE, FLUID, wall, near, [f])
    dev_s = np.abs(dn.G_storage.to_numpy() / np.array([closed_form_storage(wall, D, f) for D in dn.gap]) - 1)
    dev_l = np.abs(dn.G_loss.to_numpy() / dn.G_loss_rigid.to_numpy() - 1)
    assert dev_s[0] > 1e-4  # the asymptote is not trivially met (the comparison can fail)
    assert np.all(dev_s[1:] < 0.5 * dev_s[:-1]), dev_s
    assert np.all(dev_l[1:] < 0.5 * dev_l[:-1]), dev_l
    # ... and joins the deep range
    assert dev_s[-1] > abs(df.G_storage.iloc[-1] / exact[-1] - 1)


def test_weak_coupling_general_layer_quadrature():
    """A layer with L ~ sqrt(2 R D) (neither thin nor half-space) against the Hankel quadrature form."""
    wall = ae.ElasticLayer(E, NU, L_PAPER)
    gaps = np.array([50e-9, 100e-9])  # L / sqrt(2 R D) = 1.0 and 0.71
    f = freq_for_ratio(wall, gaps[0], 1e-3)
    df = linear_response(PROBE, FLUID, wall, gaps, [f])
    ratio = df.G_storage / df.G_loss
    assert ratio.min() > 1e-4 and ratio.max() < 2e-3
    wc = weak_coupling_storage(PROBE, FLUID, wall, df.gap.to_numpy(), f)
    np.testing.assert_allclose(df.G_storage, wc, rtol=1e-3)
    # genuinely intermediate: both limiting closed forms are far off
    hs = closed_form_storage(ae.ElasticHalfSpace(E, NU), df.gap.to_numpy(), f)
    thin = np.array([closed_form_storage(wall, D, f) for D in df.gap])
    assert np.all(np.abs(wc / hs - 1) > 0.05) and np.all(np.abs(wc / thin - 1) > 0.05)
    np.testing.assert_allclose(df.G_loss / df.G_loss_rigid, 1.0, rtol=1e-4)


# -- 3. self-convergence against an over-resolved solution -------------------------------
def _rel_errors(df, ref):
    """Max relative error of G', G''. G' is measured against max(|G'|, 1e-3 |G*|): far outside
    D_c, G' is a tiny in-phase part of a response dominated by G'' -- its relative error there
    says nothing about the accuracy of the force, and at G'/G'' < ~1e-9 it would only measure
    the round-off of the complex solve."""
    assert np.array_equal(df.gap.to_numpy(), ref.gap.to_numpy())
    g_abs = np.hypot(ref.G_storage, ref.G_loss).to_numpy()
    scale = np.maximum(np.abs(ref.G_storage.to_numpy()), 1e-3 * g_abs)
    e_s = np.abs(df.G_storage.to_numpy() - ref.G_storage.to_numpy()) / scale
    e_l = np.abs(df.G_loss.to_numpy() - ref.G_loss.to_numpy()) / ref.G_loss.to_numpy()
    return e_s.max(), e_l.max()


@pytest.fixture(scope="module")
def halfspace_dc():
    return characteristic_distance(PROBE, FLUID, HALF, F_HI)


def _scaled_r_max(monkeypatch, cls, factor):
    orig = cls.default_r_max
    monkeypatch.setattr(cls, "default_r_max", lambda self, ell: factor * orig(self, ell))


# a check of the equations' solution over D up to ~R (D/D_c to 100): the lubrication model's validity is not the point
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.ModelValidityWarning")
def test_self_convergence_halfspace(monkeypatch, halfspace_dc):
    """Paper scene on a half-space, D/D_c = 0.01 .. 100 at 1 kHz, D_c = characteristic_distance.

    Two references: the over-resolved preset on the same outer radius (panel/order error only),
    and the over-resolved preset with the outer radius tripled (also the truncation of the
    half-space's slow far field at r_max)."""
    monkeypatch.setitem(walls_mod.RESOLUTIONS, "over", OVER)
    gaps = halfspace_dc * np.geomspace(0.01, 100.0, 9)
    df = linear_response(PROBE, FLUID, HALF, gaps, [F_HI])
    ref = linear_response(PROBE, FLUID, HALF, gaps, [F_HI], resolution="over")
    assert sum(ref.attrs["grid_nodes"]) > 2 * sum(df.attrs["grid_nodes"])
    # the range really spans strong to weak coupling
    ratio = (ref.G_storage / ref.G_loss).to_numpy()
    assert ratio[0] > 1.5 and ratio[-1] < 2e-3
    e_s, e_l = _rel_errors(df, ref)
    assert e_s < 1e-4 and e_l < 1e-4, (e_s, e_l)
    _scaled_r_max(monkeypatch, ae.ElasticHalfSpace, 3.0)
    ref3 = linear_response(PROBE, FLUID, HALF, gaps, [F_HI], resolution="over")
    e_s, e_l = _rel_errors(df, ref3)
    assert e_s < 1e-4 and e_l < 1e-4, (e_s, e_l)


def _layer_convergence(monkeypatch, r_max_factor):
    monkeypatch.setitem(walls_mod.RESOLUTIONS, "over", OVER)
    wall = ae.ElasticLayer(E, NU, L_PAPER)
    d_c = weak_coupling_distance(PROBE, FLUID, wall, F_HI)
    if r_max_factor != 1.0:  # (slow variant) there is no G' = G'' crossing to find
        with pytest.raises(ValueError, match="does not change sign"):
            characteristic_distance(PROBE, FLUID, wall, F_HI, bracket=(1e-11, 1e-5), resolution="fast")
    gaps = d_c * np.geomspace(0.01, 100.0, 5)
    df = linear_response(PROBE, FLUID, wall, gaps, [F_HI])
    if r_max_factor != 1.0:
        _scaled_r_max(monkeypatch, ae.ElasticLayer, r_max_factor)
    ref = linear_response(PROBE, FLUID, wall, gaps, [F_HI], resolution="over")
    ratio = (ref.G_storage / ref.G_loss).to_numpy()
    assert ratio[0] > 0.5 and ratio[-1] < 1e-4
    assert np.all(ratio < 1.0)  # strong coupling, but G' stays below G'' down to D_c / 100
    return _rel_errors(df, ref)


# a check of the equations' solution over D up to ~R (D/D_c to 100): the lubrication model's validity is not the point
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.ModelValidityWarning")
def test_self_convergence_layer(monkeypatch):
    """Paper scene, L = 1 um layer, D/D_c = 0.01 .. 100 at 1 kHz.

    For L = 1 um at 1 kHz G' never reaches G'' (the layer's compliance saturates at small gaps),
    so characteristic_distance has no crossing to find (checked over 0.01..100 D_c here, and over
    1e-11..1e-5 m in the slow variant); D_c here is the weak-coupling
    estimate weak_coupling_distance (where the first-order G' would equal G''_rigid)."""
    e_s, e_l = _layer_convergence(monkeypatch, 1.0)
    assert e_s < 1e-4 and e_l < 1e-4, (e_s, e_l)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.ModelValidityWarning")  # as test_self_convergence_layer
def test_self_convergence_layer_wider_r_max(monkeypatch):
    """As test_self_convergence_layer with the reference's outer radius tripled (~45 s)."""
    e_s, e_l = _layer_convergence(monkeypatch, 3.0)
    assert e_s < 1e-4 and e_l < 1e-4, (e_s, e_l)


# -- 4. surface forces on a rigid wall ------------------------------------------------
EDL = ae.DoubleLayer(0.05, concentration=1e-3)  # lambda_D = 9.6 nm
VDW = ae.VanDerWaals(1e-20)


@pytest.mark.parametrize("forces", [(EDL,), (VDW,), (EDL, VDW)], ids=["edl", "vdw", "edl+vdw"])
def test_surface_forces_rigid_wall(forces):
    gaps = np.geomspace(1e-9, 200e-9, 8)
    df = linear_response(PROBE, FLUID, ae.RigidWall(), gaps, [1.0, 1e3], forces)
    D = df.gap.to_numpy()
    g_edl = 2 * math.pi * R * EDL.contact_pressure * np.exp(-D / EDL.debye_length)  # = -d/dD (2 pi R lambda p)
    g_vdw = -VDW.hamaker * R / (3 * D**3)
    expected = sum(g_edl if f is EDL else g_vdw for f in forces)
    np.testing.assert_allclose(df.G_storage, expected, rtol=1e-8, atol=0)
    np.testing.assert_allclose(df.static_force, sum(f.derjaguin_force(D, R) for f in forces), rtol=1e-8, atol=0)
    # surface forces do not touch the damping of a rigid wall, nor deflect it
    np.testing.assert_allclose(df.G_loss, rigid_loss(D, df.frequency.to_numpy()), rtol=1e-6)
    assert np.all(df.static_deflection == 0)


# -- 5. soft wall with surface forces: linearisation vs static equilibrium ---------------
@pytest.mark.parametrize("wall", [ae.ElasticHalfSpace(1e5, NU), ae.ElasticLayer(1e5, NU, L_PAPER)],
                         ids=["half-space", "layer"])
def test_low_frequency_storage_is_static_stiffness(wall):
    """At low frequency G' -> -dF_static/dD of the deformed static state (repulsive EDL on a
    soft wall), by central differences of the static_force column at D (1 +- 1e-4)."""
    edl = ae.DoubleLayer(0.1, concentration=1e-3)
    D, eps = 10e-9, 1e-4
    df = linear_response(PROBE, FLUID, wall, [D * (1 - eps), D, D * (1 + eps)], [1e-3], (edl,))
    F = df.static_force.to_numpy()
    fd = -(F[2] - F[0]) / (2 * eps * D)
    assert df.G_storage[1] == pytest.approx(fd, rel=1e-6)
    # the wall really deforms: the stiffness is far below the rigid-wall value and the wall is pushed away
    rigid = 2 * math.pi * R * edl.contact_pressure * math.exp(-D / edl.debye_length)
    assert fd < 0.5 * rigid
    assert df.static_deflection[1] > D


# -- 6. snap-in ----------------------------------------------------------------------
def test_snap_in_raise_and_drop():
    wall = ae.ElasticHalfSpace(1e4, NU)
    vdw = ae.VanDerWaals(1e-19)
    gaps = [100e-9, 57e-9, 33e-9, 19e-9]  # stable at the two larger gaps, snap-in below
    with pytest.raises(SnapInError) as info:
        linear_response(PROBE, FLUID, wall, gaps, [1e3], (vdw,))
    err = info.value
    assert err.gap == pytest.approx(33e-9, rel=1e-12)
    assert isinstance(err.partial, pd.DataFrame)
    assert sorted(err.partial.gap) == pytest.approx([57e-9, 100e-9], rel=1e-12)
    df = linear_response(PROBE, FLUID, wall, gaps, [1e3], (vdw,), on_snap_in="drop")
    assert df.attrs["snap_in_gaps"] == pytest.approx([33e-9, 19e-9], rel=1e-12)
    assert sorted(df.gap) == pytest.approx([57e-9, 100e-9], rel=1e-12)
    assert np.all(np.isfinite(df.select_dtypes("number").to_numpy()))
    pd.testing.assert_frame_equal(df, err.partial)
    # attraction pulls the wall towards the sphere
    assert np.all(df.static_deflection < 0) and np.all(df.static_force < 0)


# -- 7. linearity / batching -----------------------------------------------------------
@pytest.mark.parametrize("wall", [HALF, ae.ElasticLayer(E, NU, L_PAPER)], ids=["half-space", "layer"])
def test_batching_does_not_change_values(wall):
    """Superposition: G* of a (gap, frequency) point does not depend on how the table is batched.

    Same grid -> same numbers to round-off: in the table below 8 nm is a group of its own (gaps
    within a factor 4 share a grid), so it must equal the one-gap call with the same frequencies.
    Different grid -> agreement to the discretisation error: a call's outer radius r_max grows
    with D_c at the call's *highest* frequency, so a lone 10 Hz point has a smaller r_max than
    the same point in a table that reaches 10 kHz; the truncated far field (~ (c / r_max)^3) then
    shifts G* by ~1e-6 relative at tolerance 1e-5, which is allowed here (1e-5 of |G*|).
    """
    gaps = np.array([8e-9, 30e-9, 120e-9])
    freqs = np.array([10.0, 1e3, 1e4])
    table = linear_response(PROBE, FLUID, wall, gaps[::-1], freqs[::-1], (EDL,), tolerance=1e-5)
    assert list(table.gap) == sorted(table.gap) and len(table) == 9
    assert len(table.attrs["grid_nodes"]) == 2
    cols = ["G_storage", "G_loss", "deflection_amplitude", "static_force", "static_deflection"]
    alone = linear_response(PROBE, FLUID, wall, [8e-9], freqs, (EDL,), tolerance=1e-5)
    np.testing.assert_allclose(table[table.gap == 8e-9][cols].to_numpy(), alone[cols].to_numpy(), rtol=1e-10)
    for D in gaps[1:]:
        for f in freqs:
            one = linear_response(PROBE, FLUID, wall, D, f, (EDL,), tolerance=1e-5)
            t = table[(table.gap == D) & (table.frequency == f)]
            assert len(one) == 1 and len(t) == 1
            scale = math.hypot(t.G_storage.iloc[0], t.G_loss.iloc[0])
            for col in ("G_storage", "G_loss"):
                assert abs(one[col].iloc[0] - t[col].iloc[0]) <= 1e-5 * scale
            assert one.static_force.iloc[0] == pytest.approx(t.static_force.iloc[0], rel=1e-9)


# -- 8. helpers ----------------------------------------------------------------------
# the default bracket (and the refused one) scan gaps up to R: the lubrication model's validity is not the point
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.ModelValidityWarning")
def test_characteristic_distance_halfspace(halfspace_dc):
    d_c = halfspace_dc
    row = linear_response(PROBE, FLUID, HALF, [d_c], [F_HI])
    assert row.G_storage.iloc[0] / row.G_loss.iloc[0] == pytest.approx(1.0, abs=1e-6)
    # close to, but not equal to, the weak-coupling estimate
    assert 0.5 < d_c / weak_coupling_distance(PROBE, FLUID, HALF, F_HI) < 1.0
    with pytest.raises(ValueError, match="bracket"):
        characteristic_distance(PROBE, FLUID, HALF, F_HI, bracket=(1e-6, 1e-5))


def test_master_curves():
    df = linear_response(PROBE, FLUID, HALF, [20e-9, 200e-9], [100.0, 1e3])
    before = df.copy()
    out = master_curves(df, characteristic=1e-7)
    pd.testing.assert_frame_equal(df, before)
    assert "storage_ratio" not in df.columns
    np.testing.assert_allclose(out.storage_ratio, df.G_storage / df.G_loss_rigid, rtol=1e-15)
    np.testing.assert_allclose(out.loss_ratio, df.G_loss / df.G_loss_rigid, rtol=1e-15)
    np.testing.assert_allclose(out.gap_over_Dc, df.gap / 1e-7, rtol=1e-15)
    assert "gap_over_Dc" not in master_curves(df).columns


def test_attrs():
    df = linear_response(PROBE, FLUID, HALF, [5e-9, 10e-9, 100e-9], [10.0, 1e3])
    a = df.attrs
    assert len(a["grid_nodes"]) == len(a["deflection_method"]) == 2  # 100 nm is its own group
    assert a["deflection_method"] == ["halfspace", "halfspace"]
    assert 0 < a["setup_seconds"] <= a["total_seconds"] and a["snap_in_gaps"] == []
    assert list(df.columns) == ["gap", "frequency", "G_storage", "G_loss", "G_loss_rigid", "deflection_amplitude",
                                "deflection_phase", "static_force", "static_deflection"]


# -- 9. bad input --------------------------------------------------------------------
def _call(**kw):
    args = dict(probe=PROBE, fluid=FLUID, wall=HALF, gaps=[10e-9], frequencies=[1e3])
    args.update(kw)
    return linear_response(**args)


@pytest.mark.parametrize("kw, exc, name", [
    (dict(gaps=[]), ValueError, "gaps"),
    (dict(gaps=[10e-9, -1e-9]), ValueError, "gaps"),
    (dict(gaps=0.0), ValueError, "gaps"),
    (dict(gaps=[float("nan")]), ValueError, "gaps"),
    (dict(gaps=[[10e-9, 20e-9]]), ValueError, "gaps"),
    (dict(gaps="ten nm"), TypeError, "gaps"),
    (dict(frequencies=0.0), ValueError, "frequencies"),
    (dict(frequencies=[1e3, float("inf")]), ValueError, "frequencies"),
    (dict(probe=10e-6), TypeError, "probe"),
    (dict(fluid=0.1), TypeError, "fluid"),
    (dict(wall="rigid"), TypeError, "wall"),
    (dict(probe=FLUID), TypeError, "probe"),
    (dict(resolution="ultra"), ValueError, "resolution"),
    (dict(on_snap_in="ignore"), ValueError, "on_snap_in"),
])
def test_bad_input(kw, exc, name):
    with pytest.raises(exc, match=name):
        _call(**kw)


@pytest.mark.parametrize("nu, L", [(0.3, 1e-9), (0.5, 5e-6), (0.49, 1e-4), (0.45, 1e-2)])
def test_weak_coupling_storage_fixed_rule_against_adaptive_quadrature(nu, L):
    """The fixed log-Gauss rule of weak_coupling_storage against adaptive quad, told where C(k) steps.

    The layer's compliance changes from the layer to the half-space form at x = k c ~ c / L, far
    below x ~ 1 for a thick layer at a small gap: an adaptive rule not told about it misses it
    (plain quad on [0, 80] was 1e-3 off there), so the reference splits the range at c / L.
    """
    from scipy import integrate, special

    wall = ae.ElasticLayer(1e6, nu, L)
    R, mu = PROBE.radius, FLUID.viscosity
    for D in (1e-11, 1e-9, 1e-7, 1e-5):
        c = math.sqrt(2.0 * R * D)
        f = lambda x: float(wall.compliance(x / c)) * x**3 * special.k1(x) ** 2  # noqa: E731
        edges = sorted({0.0, *(p for p in (0.1 * c / L, c / L, 10 * c / L) if p < 80.0), 80.0})
        val = sum(integrate.quad(f, a, b, epsabs=0, epsrel=1e-12, limit=400)[0] for a, b in zip(edges, edges[1:]))
        ref = (2 * math.pi) ** 2 * 2 * math.pi * (6 * mu * R**3 / c) ** 2 * val / c**4
        assert weak_coupling_storage(PROBE, FLUID, wall, D, 1.0) == pytest.approx(ref, rel=1e-9)
