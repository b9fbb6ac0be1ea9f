"""indentation_checks: an elastic Hertz curve passes; a layer, a softer retract and viscous drag are each flagged."""
import numpy as np
import pytest

from afm_ehd.analysis.indentation import indentation_checks
from afm_ehd.measurements import ForceCurve
from afm_ehd.physics import indentation as laws
from afm_ehd.solvers import ExactLayerIndentation

from test_indentation_analysis import E, K, R, synthetic

KW = dict(noise=1e-12, n_far=400, n_contact=400)


def _joined(approach, retract):
    """Approach of one synthetic curve, retract of another."""
    a, r = approach.segment_slices()["approach"], retract.segment_slices()["retract"]
    cols = {k: np.concatenate([approach[k][a], retract[k][r]]) for k in ("base_height", "force")}
    cols["segment"] = ["approach"] * (a.stop - a.start) + ["retract"] * (r.stop - r.start)
    return ForceCurve(cols, {"spring_constant": K, "source_file": "synthetic"})


def test_an_elastic_hertz_curve_passes():
    chk = indentation_checks(synthetic(**KW), radius=R)
    assert chk.flags == ()
    assert chk.E_approach == pytest.approx(E, rel=1e-4)
    assert chk.retract_ratio == pytest.approx(1, abs=1e-4) and chk.depth_ratio == pytest.approx(1, abs=1e-4)
    assert abs(chk.drag) < 1e-13 and chk.max_indentation == pytest.approx(1.5e-6, rel=1e-3)


def test_a_thin_layer_read_with_hertz_is_depth_dependent_and_not_with_the_layer_law():
    curve = synthetic(ExactLayerIndentation(R, E, 1e-6, 0.5), depth=0.4e-6, **KW)
    hz = indentation_checks(curve, radius=R)
    assert "depth-dependent" in hz.flags and hz.depth_ratio < 0.8  # the layer stiffens with depth
    layer = indentation_checks(curve, "exact_layer", radius=R, thickness=1e-6)
    assert layer.flags == () and layer.depth_ratio == pytest.approx(1, abs=1e-3)


def test_a_softer_retract_is_hysteresis_and_a_reversing_baseline_is_drag():
    soft = synthetic(laws.HertzParaboloid(R, 0.6 * E, 0.5), **KW)
    chk = indentation_checks(_joined(synthetic(**KW), soft), radius=R)
    assert chk.flags == ("hysteresis",) and chk.retract_ratio == pytest.approx(0.6, rel=1e-3)
    # viscous drag: +f on approach, -f on retract (the force on the moving cantilever reverses); 10 % of F_max
    fmax = float(laws.HertzParaboloid(R, E, 0.5).force(1.5e-6))
    d = 0.1 * fmax
    up, down = synthetic(baseline=d, **KW), synthetic(baseline=-d, **KW)
    chk = indentation_checks(_joined(up, down), radius=R)
    assert chk.flags == ("drag",) and chk.drag == pytest.approx(-d, rel=1e-3)
    assert chk.drag_ratio == pytest.approx(0.1, rel=1e-2)


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="fit_range is set by indentation_checks"):
        indentation_checks(synthetic(**KW), radius=R, fit_range=(-1e-6, 1e-6))
    with pytest.raises(ValueError, match="tolerance must be a number > 0"):
        indentation_checks(synthetic(**KW), radius=R, tolerance=0)
