"""Indentation law ``exact_layer`` (the contact solver's bonded layer, tabulated): against direct solves, Hertz for
thick layers, Dimitriadis where its series holds and where it does not, its derivatives; the fit recovers E."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.indentation import fit_indentation
from afm_ehd.physics import indentation as laws
from afm_ehd.solvers.layer_indentation import ExactLayerIndentation

from test_indentation_analysis import R, ZC, synthetic

E, L = 5e3, 1e-6


def _direct(radius, thickness, nu, a_over_l):
    c = ae.contact_curve(ae.Sphere(radius), ae.ElasticLayer(E, nu, thickness), contact_radii=np.asarray(a_over_l) *
                         thickness)
    return np.asarray(c.indentation), np.asarray(c.force), np.asarray(c.contact_radius)


@pytest.mark.parametrize("nu", [0.5, 0.3])
def test_table_reproduces_direct_solves_on_another_geometry(nu):
    # the table is computed once on R / L = 100; the law is universal in chi = sqrt(R delta) / L, so a solve on
    # R = 50 um, L = 1 um (R / L = 50) at contact radii between the table's nodes must agree to the spline's accuracy
    d, F, a = _direct(50e-6, 1e-6, nu, [0.013, 0.31, 1.0, 2.7, 6.1])
    law = ExactLayerIndentation(50e-6, E, 1e-6, nu)
    np.testing.assert_allclose(law.force(d), F, rtol=3e-7)
    np.testing.assert_allclose(law.contact_radius(d), a, rtol=3e-7)
    assert laws.INDENTATION_LAWS["exact_layer"] is ExactLayerIndentation


@pytest.mark.parametrize("nu", [0.5, 0.4999, 0.3, -0.9])
def test_table_for_a_new_nu_reuses_the_basis_and_matches_the_direct_curve(nu):
    # a fit that varies nu asks for a table per trial nu: it comes from the nu-independent parts of the same
    # bases (_Family, ~3 ms) instead of contact_curve (~0.12 s); the two are the same linear algebra, so they agree
    # to rounding (measured <= 1e-13), far inside the tables' 3e-7 against direct solves between nodes
    from afm_ehd.solvers import layer_indentation as li

    fast, direct = li._Table(nu), li._Table(nu, direct=True)
    assert fast.stats is None and direct.stats is not None  # (fast: no fallback to the direct curve)
    chi = np.linspace(0.0, direct.chi_max, 301)
    np.testing.assert_allclose(fast.g(chi), direct.g(chi), rtol=1e-9)
    np.testing.assert_allclose(fast.a_ratio(chi), direct.a_ratio(chi), rtol=1e-9)
    assert fast.chi_max == pytest.approx(direct.chi_max, rel=1e-12)


def test_table_falls_back_to_the_direct_curve_when_the_basis_check_fails(monkeypatch):
    from afm_ehd.solvers import contact, layer_indentation as li

    family = li._family()
    assert family.solve(0.4) is not None
    monkeypatch.setattr(contact, "MODES_RTOL", 0.0)  # every basis check fails
    assert family.solve(0.4) is None
    monkeypatch.undo()
    monkeypatch.setattr(family, "solve", lambda nu: None)
    table = li._Table(0.4)  # the direct curve, with its checks
    assert table.stats is not None and table.stats.modes_error <= contact.MODES_RTOL


def test_thick_layer_is_hertz_and_small_chi_is_dimitriadis():
    law = ExactLayerIndentation(R, E, 1e-2, 0.5)  # L = 2000 R: chi <= 2e-3 for delta up to 1 um
    d = np.linspace(1e-9, 1e-6, 7)
    hertz = laws.HertzParaboloid(R, E, 0.5).force(d)
    chi = np.sqrt(R * d) / 1e-2
    # first-order term: g = 1 + 1.127 chi (exact rigid-shift coefficient, docs/contact.md); Hertz within 2.6e-3
    np.testing.assert_allclose(law.force(d) / hertz, 1 + 1.127 * chi, atol=2e-5)
    assert np.max(np.abs(law.force(d) / hertz - 1)) < 2.6e-3
    # chi <= 0.1 (a / L ~ 0.1): Dimitriadis' bonded series within 0.2 %
    thin = ExactLayerIndentation(R, E, L, 0.5)
    dd = (np.linspace(0.01, 0.1, 5) * L) ** 2 / R
    ratio = thin.force(dd) / laws.Dimitriadis(R, E, L, 0.5, True).force(dd)
    assert np.all(np.abs(ratio - 1) < 2e-3), ratio


def test_dimitriadis_at_contact_radius_near_the_thickness():
    # a / L ~ 1: the series is below the exact layer by 12 % (chi = 0.574, a / L = 0.73) and 22 % (chi = 0.885,
    # a / L = 1.22) -- its quartic is fitted, its second coefficient is c1^2 (docs/contact.md); same as direct solves
    d, F, _ = _direct(R, L, 0.5, [0.73, 1.22])
    law = ExactLayerIndentation(R, E, L, 0.5)
    np.testing.assert_allclose(law.force(d), F, rtol=3e-7)
    ratio = F / laws.Dimitriadis(R, E, L, 0.5, True).force(d)
    np.testing.assert_allclose(ratio, [1.118, 1.222], atol=2e-3)


def test_derivatives_against_finite_differences_and_bad_input():
    law = ExactLayerIndentation(R, E, L, 0.45)
    d = np.array([2e-9, 5e-8, 2e-7])
    h = 1e-4 * d
    fd = (law.force(d + h) - law.force(d - h)) / (2 * h)
    np.testing.assert_allclose(law.dforce_dindentation(d), fd, rtol=1e-6)
    np.testing.assert_allclose(law.dforce_dmodulus(d), law.force(d) / E, rtol=1e-14)
    with pytest.raises(ValueError, match="indentation must be finite, >= 0 m and < "):
        law.force(L)  # through the layer
    with pytest.raises(ValueError, match="got -1e-09"):
        law.force(-1e-9)
    with pytest.raises(ValueError, match="thickness"):
        ExactLayerIndentation(R, E, -1e-6)


def test_fit_recovers_E_and_the_contact_point_on_a_thin_layer():
    law = ExactLayerIndentation(R, E, L, 0.5)
    curve = synthetic(law, noise=1e-12, depth=0.4e-6, baseline=0.0)  # chi up to 1.4
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = fit_indentation(curve, "exact_layer", radius=R, thickness=L)
    assert res.values["E"] == pytest.approx(E, rel=1e-4)
    assert res.values["contact_point"] == pytest.approx(ZC, abs=1e-10)
    # Hertz on the same curve reads the layer's stiffening as a far larger modulus
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hz = fit_indentation(curve, "hertz", radius=R, identifiability=False)
    assert hz.values["E"] > 2 * E and math.isfinite(hz.redchi)


@pytest.mark.slow
def test_nu_is_identifiable_on_a_thin_layer():
    # a thin layer separates E and nu (its stiffening depends on nu; a half-space gives only E / (1 - nu^2)):
    # nu = 0.3 recovered from a start at 0.45 (one correction table per trial nu: about 40 tables, ~3 ms each since
    # they reuse the contact bases; 2.6 s before)
    curve = synthetic(ExactLayerIndentation(R, E, L, 0.3), noise=1e-12, depth=0.4e-6, baseline=0.0, n_far=500,
                      n_contact=500)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_indentation(curve, "exact_layer", radius=R, thickness=L, vary_nu=True, nu=0.45)
    assert abs(res.values["nu"] - 0.3) < 3 * res.stderr["nu"] and res.stderr["nu"] < 2e-3
    assert abs(res.values["E"] - E) < 3 * res.stderr["E"]
