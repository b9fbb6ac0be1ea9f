"""E from the non-contact EHD part and from the indentation of one sample: separate fits, z, the joint fit."""
import warnings

import numpy as np
import pytest

from afm_ehd.analysis.fitting import ForceCurveModel
from afm_ehd.analysis.indentation import modulus_cross_check
from afm_ehd.physics import indentation as laws

from test_fitting_curves import MU, R, TRUTH, curve
from test_indentation_analysis import synthetic
from forward_curves import whole_curve

E = 0.3e6


def _ehd():
    model = ForceCurveModel(R, "half_space", (), cantilever=False, preset="fast")
    data = curve(model, dict(TRUTH, E=E), noise=0.05e-9, seed=7, samples=30, bottom=10e-9)
    return model, data


def _contact(E_contact):
    return synthetic(laws.HertzParaboloid(R, E_contact, 0.45), noise=2e-10, depth=0.3e-6, n_far=300, n_contact=300)


@pytest.mark.slow
def test_same_modulus_passes_and_a_stiffer_contact_fails():
    # a 0.3 MPa half-space: the drag of a 30-sample approach down to 10 nm gives E to +-30 %, the indentation to
    # 0.4 %; a contact part twice as stiff (a stiffer support under the layer, say) is 3 SE off
    model, data = _ehd()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ok = modulus_cross_check(data, model, _contact(E), values={"viscosity": MU, "nu": 0.45})
        bad = modulus_cross_check(data, model, _contact(4 * E), values={"viscosity": MU, "nu": 0.45})
    assert ok.consistent and abs(ok.E_ehd - E) < 2 * ok.E_ehd_se
    assert ok.joint.values["E"] == pytest.approx(E, rel=0.01) and "offset_ehd" in ok.joint.values
    assert {"contact_point_contact", "baseline_contact"} <= set(ok.joint.values)
    assert not bad.consistent and bad.z < -3
    assert "INCONSISTENT" in bad.summary()


def test_drag_resolution_first_order_is_the_closed_form_and_scales_as_documented():
    # half-space: F1 = -8.894 * 6 pi mu^2 V^2 R^3.5 / (E* h^3.5), so the error 1 / sqrt(sum (F1 / sigma)^2) scales as
    # E* h^3.5 / (mu^2 V^2) at a fixed number of samples placed in proportion to h
    from afm_ehd.analysis.fitting import CurveData
    from afm_ehd.analysis.indentation import drag_modulus_resolution

    model = ForceCurveModel(R, "half_space", (), cantilever=False)
    sigma, nu = 1e-11, 0.45

    def res(h0=10e-9, V=5e-6, E_=E, mu=MU):
        h = h0 * (1.0 + 0.05 * np.arange(6))[::-1]  # an approach: heights falling
        t = (h[0] - h) / V
        d = CurveData(t, h, np.zeros(h.size), sigma)
        return drag_modulus_resolution(d, model, {"viscosity": mu, "E": E_, "nu": nu}, first_order=True), h

    r0, h = res()
    Es = E / (1 - nu**2)
    F1 = 8.894 * 6 * np.pi * MU**2 * 5e-6**2 * R**3.5 / (Es * h**3.5)
    assert r0 == pytest.approx(1.0 / np.sqrt(np.sum((F1 / sigma) ** 2)), rel=1e-3)
    assert res(h0=20e-9)[0] / r0 == pytest.approx(2**3.5, rel=1e-6)
    assert res(V=10e-6)[0] / r0 == pytest.approx(0.25, rel=1e-6)
    assert res(mu=2 * MU)[0] / r0 == pytest.approx(0.25, rel=1e-6)
    assert res(E_=2 * E)[0] / r0 == pytest.approx(2.0, rel=1e-6)
    rigid = ForceCurveModel(R, "rigid", (), cantilever=False)
    rigid_data = CurveData((h[0] - h) / 5e-6, h, np.zeros(h.size), sigma)
    assert drag_modulus_resolution(rigid_data, rigid, {"viscosity": MU}) == np.inf  # a rigid wall: no E to resolve


def test_bad_input():
    model = ForceCurveModel(R, "rigid", (), cantilever=False, preset="fast")
    with pytest.raises(ValueError, match="vary must include 'E'"):
        modulus_cross_check(None, model, None, vary=("offset",))
    with pytest.raises(ValueError, match="reads no E"):
        modulus_cross_check(None, model, None)
    from afm_ehd.analysis.indentation import one_curve_cross_check

    v = {"viscosity": MU}
    with pytest.raises(ValueError, match=r"min_separation must be a finite separation > 0 m, got -1e-08"):
        one_curve_cross_check(None, model, values=v, min_separation=-10e-9)
    with pytest.raises(ValueError, match=r"margin must be a finite number >= 0 .*got -1"):
        one_curve_cross_check(None, model, values=v, margin=-1)
    with pytest.raises(ValueError, match=r"retract_start must be a finite factor >= 1, got 0.5"):
        one_curve_cross_check(None, model, values=v, retract_start=0.5)


def _timed(curve):
    from afm_ehd.measurements import ForceCurve

    cols = {k: np.asarray(curve[k]) for k in curve.columns}
    cols["time"] = np.arange(cols["base_height"].size) * 1e-4
    return ForceCurve(cols, curve.metadata)


def _with_drag(curve, drag):
    """``curve`` with ``+drag(x)`` on the approach and ``-drag(x)`` on the retract at unchanged tip positions x."""
    from afm_ehd.analysis.indentation import tip_position
    from afm_ehd.measurements import ForceCurve
    from test_indentation_analysis import K

    x, F = tip_position(curve)
    sign = np.where(np.asarray(curve["segment"]) == 0, 1.0, -1.0)
    F = F + sign * drag(x)
    cols = {k: np.asarray(curve[k]) for k in curve.columns}
    cols.update(force=F, base_height=x - F / K)
    return ForceCurve(cols, curve.metadata)


def test_split_at_contact_cuts_one_curve_into_disjoint_parts():
    from afm_ehd.analysis.indentation import (contact_data, fit_indentation, indentation_data, split_at_contact,
                                              tip_position)
    from test_indentation_analysis import K
    from test_indentation_analysis import R as R_IND

    c = _timed(synthetic(noise=2e-11))
    res = fit_indentation(c, radius=R_IND)
    xc, F0 = res.values["contact_point"], res.values["baseline"]
    x, F = tip_position(c)
    seg = np.asarray(c["segment"])
    # approach only: every approach sample in exactly one part
    ehd, contact = split_at_contact(c, res, min_separation=20e-9, segments=("approach",))
    sl = c.segment_slices()["approach"]
    far = x[sl] - xc > 20e-9
    assert ehd.time.size + contact.size == indentation_data(c).size and ehd.pieces == ((0, int(far.sum())),)
    assert np.array_equal(ehd.height, (x[sl] - xc)[far]) and np.all(ehd.height > 20e-9)
    assert np.array_equal(ehd.signal, F[sl][far] - F0) and ehd.spring_constant is None
    assert abs(ehd.signal.mean()) < 4 * 2e-11 / np.sqrt(far.sum())  # the far part is baseline: its offset is off
    assert np.all(contact.indentation(xc) >= -20e-9)
    # the contact part alone gives the whole fit's E and contact point
    part = fit_indentation(c, radius=R_IND, data=contact)
    assert abs(part.values["E"] - res.values["E"]) < res.stderr["E"]
    assert abs(part.values["contact_point"] - xc) < res.stderr["contact_point"]
    # approach and retract (the default): one piece each, the retract's window may start higher; the contact part
    # is the approach-retract mean outside the approach's window
    ehd2, contact2 = split_at_contact(c, res, min_separation=20e-9, max_separation=5e-6,
                                      retract_min_separation=40e-9)
    h = x - xc
    in_a = (seg == 0) & (h > 20e-9) & (h <= 5e-6)
    in_r = (seg == 2) & (h > 40e-9) & (h <= 5e-6)
    assert ehd2.pieces == ((0, int(in_a.sum())), (int(in_a.sum()), int(in_a.sum() + in_r.sum())))
    np.testing.assert_array_equal(ehd2.time, np.asarray(c["time"])[in_a | in_r])
    assert set(np.unique(ehd2.segment)) == {0, 2}
    mean = contact_data(c)
    assert contact2.segment == "approach+retract" and contact2.size + int(in_a.sum()) == mean.size
    assert np.all((contact2.tip_position - xc <= 20e-9) | (contact2.tip_position - xc > 5e-6))
    # with a cantilever: base height above contact and deflection, which add up to the tip height
    ehd_k, _ = split_at_contact(c, res, min_separation=20e-9, max_separation=5e-6, cantilever=True,
                                segments=("approach",))
    keep = far & (x[sl] - xc <= 5e-6)
    assert ehd_k.spring_constant == K and ehd_k.error[0] == pytest.approx(indentation_data(c).force_se / K)
    np.testing.assert_allclose(ehd_k.height + ehd_k.signal, (x[sl] - xc)[keep], rtol=1e-12)
    with pytest.raises(ValueError, match=r"min_separation must be a finite separation > 0 m, got 0"):
        split_at_contact(c, res, min_separation=0)
    with pytest.raises(ValueError, match=r"max_separation = 1e-08 m must exceed min_separation = 2e-08 m"):
        split_at_contact(c, res, min_separation=20e-9, max_separation=1e-8)
    with pytest.raises(ValueError, match=r"retract_min_separation must be a finite separation >= min_separation"):
        split_at_contact(c, res, min_separation=20e-9, retract_min_separation=1e-8)
    with pytest.raises(ValueError, match=r"0 samples lie more than min_separation = 0.001 m above the contact point"):
        split_at_contact(c, res, min_separation=1e-3)
    with pytest.raises(ValueError, match="segments must be a sequence of 'approach' and/or 'retract'"):
        split_at_contact(c, res, min_separation=20e-9, segments="approach")
    with pytest.raises(ValueError, match="no time column"):
        split_at_contact(synthetic(), res, min_separation=20e-9)


def test_the_approach_retract_mean_cancels_the_drag_a_hertz_fit_of_the_approach_takes_as_contact():
    # a drag of the forward model's shape (6 pi mu R^2 V / h out of contact, here a 10 nm film cutoff: with a 1 nm
    # one the noise of the tip positions, 0.4 nm, moves the interpolated retract's steep drag; 1 nN in contact) on a
    # 5 kPa Hertz sample: on the approach the fit takes it for contact (the contact point moves by many SE), on the
    # approach-retract mean it cancels and E and the contact point are within 2 SE of the truth
    from afm_ehd.analysis.indentation import contact_data, fit_indentation, indentation_data
    from test_indentation_analysis import E as E_IND
    from test_indentation_analysis import R as R_IND
    from test_indentation_analysis import ZC

    def drag(x):
        return np.where(x > ZC, 6 * np.pi * 1e-3 * R_IND**2 * 5e-6 / np.maximum(x - ZC, 10e-9), 1e-9)

    plain = synthetic(noise=2e-11, baseline=0.0)
    c = _with_drag(plain, drag)
    app = fit_indentation(c, radius=R_IND, identifiability=False)
    assert abs(app.values["contact_point"] - ZC) > 10 * app.stderr["contact_point"]
    mean = contact_data(c)
    assert mean.segment == "approach+retract" and mean.force_se == pytest.approx(2e-11 / np.sqrt(2), rel=0.15)
    res = fit_indentation(c, radius=R_IND, data=mean, identifiability=False)
    assert abs(res.values["E"] - E_IND) < 2 * res.stderr["E"]
    assert abs(res.values["contact_point"] - ZC) < 2 * res.stderr["contact_point"]
    # the mean is drag-free: its residuals are those of the same curve without drag (where the force noise enters
    # the tip position too, the reduced chi-square of a mean is above 1 with or without drag)
    ref = fit_indentation(plain, radius=R_IND, data=contact_data(plain), identifiability=False)
    assert res.result.redchi < 1.05 * ref.result.redchi and app.result.redchi > 10 * ref.result.redchi
    with pytest.raises(ValueError, match="segments must be"):
        contact_data(c, ("retract", "approach"))
    one = contact_data(c, ("approach",))
    assert one.segment == "approach" and np.array_equal(one.force, indentation_data(c).force)


@pytest.mark.slow
def test_one_recorded_curve_cross_checks_drag_and_indentation():
    # one forward-model curve, 0.3 MPa both in the drag and in contact: the EHD E (from 10 nm on the approach, 20 nm
    # on the retract) and the indentation E agree and each covers the truth; a contact 4x stiffer is flagged
    from afm_ehd.analysis.indentation import drag_modulus_resolution, one_curve_cross_check, split_at_contact

    model = ForceCurveModel(R, "half_space", (), cantilever=False, preset="fast")
    out = {}
    for E_contact in (E, 4 * E):
        out[E_contact] = one_curve_cross_check(whole_curve(E, E_contact), model,
                                               values={"viscosity": MU, "nu": 0.45})
    ok, bad = out[E], out[4 * E]
    assert ok.consistent and abs(ok.z) < 3
    assert abs(ok.E_ehd - E) < 2 * ok.E_ehd_se and ok.E_ehd_se < 0.25 * E  # the drag carries information
    assert abs(ok.E_indentation - E) < 2 * ok.E_indentation_se
    assert ok.joint.values["E"] == pytest.approx(E, rel=1e-3)
    assert ok.min_separation == pytest.approx(10e-9, rel=0.01)
    # the expected error is the fit's before the covariance is scaled by the reduced chi-square
    unscaled = ok.E_ehd_se / np.sqrt(ok.ehd.result.redchi) / ok.E_ehd
    assert 0.7 < ok.drag_resolution / unscaled < 1.4
    assert not bad.consistent and bad.z < -3
    assert abs(bad.E_ehd - E) < 2 * bad.E_ehd_se and abs(bad.E_indentation - 4 * E) < 2 * bad.E_indentation_se
    # on the approach alone the heights' offset and E are nearly degenerate: the retract makes E identifiable
    res = ok.indentation
    c = whole_curve(E, E)
    v = {"viscosity": MU, "nu": 0.45, "E": E, "offset": 0.0}
    both, _ = split_at_contact(c, res, min_separation=10.1e-9, max_separation=200e-9, retract_min_separation=20.2e-9)
    alone, _ = split_at_contact(c, res, min_separation=10.1e-9, max_separation=200e-9, segments=("approach",))
    assert drag_modulus_resolution(alone, model, v) > 2.5 * drag_modulus_resolution(both, model, v)
