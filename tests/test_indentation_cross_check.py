"""E from the non-contact EHD part and from the indentation of one sample: separate fits, z, the joint fit."""
import warnings

import pytest

from afm_ehd.analysis.fitting import ForceCurveModel
from afm_ehd.analysis.indentation import modulus_cross_check
from afm_ehd.physics import indentation as laws

from test_fitting_curves import MU, R, TRUTH, curve
from test_indentation_analysis import synthetic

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


def test_bad_input():
    model = ForceCurveModel(R, "rigid", (), cantilever=False, preset="fast")
    with pytest.raises(ValueError, match="vary must include 'E'"):
        modulus_cross_check(None, model, None, vary=("offset",))
    with pytest.raises(ValueError, match="reads no E"):
        modulus_cross_check(None, model, None)
