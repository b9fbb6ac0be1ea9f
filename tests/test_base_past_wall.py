"""A cantilever whose base passes the wall: the Scene accepts it, and a force-trigger curve over a repulsive
double layer is simulated (issue 25)."""
import math
import warnings

import pytest
from scipy import optimize

import afm_ehd as ae
from afm_ehd.scene.scene import CONTACT_GAP_FRACTION

R, MU, K = 5e-6, 1e-3, 0.01


def _dl_force(dl, z):
    """Derjaguin force of the weak-overlap double layer, 2 pi R p(0) lambda exp(-z / lambda) (closed form)."""
    lam = dl.debye_length
    return 2 * math.pi * R * dl.contact_pressure * lam * math.exp(-z / lam)


def _scene(wall, speed=1e-6, offset=-16e-9, laws=None):
    dl = ae.DoubleLayer(0.1, concentration=1e-3)
    return ae.Scene(ae.Sphere(R), ae.Fluid(MU), wall, ae.Approach(start_gap=216e-9, end_gap=10e-9, speed=speed),
                    surface_forces=[dl] if laws is None else laws, cantilever=ae.Cantilever(K, offset=offset)), dl


def test_base_past_the_wall_is_accepted_and_held_off_by_the_double_layer():
    sc, dl = _scene(ae.RigidWall())
    assert sc.unloaded_min_height == pytest.approx(-6e-9, rel=1e-12)
    z = optimize.brentq(lambda z: _dl_force(dl, z) - K * (z + 6e-9), 1e-9, 200e-9, xtol=1e-20, rtol=1e-14)
    assert sc.rest_min_gap == pytest.approx(z, rel=1e-9)
    assert 35e-9 < z < 45e-9


def test_force_trigger_curve_over_a_double_layer_ends_at_the_spring_force_balance():
    """Slow approach (drag 1e-5 of the force at the end) on a rigid wall: the last apex height solves
    k (Z - Z_rest) = F_DL(Z) with the closed-form Derjaguin force."""
    sc, dl = _scene(ae.RigidWall(), speed=1e-8)
    r = ae.simulate(sc, samples=40)
    z_end = float(r.apex_height[-1])
    assert z_end == pytest.approx(sc.rest_min_gap, rel=1e-4)
    assert float(r.force[-1]) == pytest.approx(_dl_force(dl, z_end), rel=1e-4)
    assert float(r.base_height[-1]) + sc.cantilever.offset < 0 < float(r.gap.min())


def test_what_is_still_refused():
    with pytest.raises(ValueError, match=r"smallest apex height is -1e-09 m; it must be > 0.*with a Cantilever"):
        ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.RigidWall(), ae.MeasuredMotion([0, 1, 2, 3], [2e-8, 1e-8, -1e-9, 2e-8]))
    with pytest.raises(ValueError, match=r"largest base height plus the cantilever offset is -1\.0\d*e-08 m"):
        _scene(ae.RigidWall(), offset=-226e-9)


def test_nothing_holds_the_sphere_off_gives_the_contact_gap_scale():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc, _ = _scene(ae.ElasticHalfSpace(1e6, 0.5), laws=())
    assert sc.rest_min_gap == pytest.approx(CONTACT_GAP_FRACTION * sc.rest_max_gap, rel=1e-12)


@pytest.mark.slow
def test_a_prescribed_apex_may_indent_an_elastic_wall_and_simulate_points_to_simulate_contact():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = ae.Scene(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(1e6, 0.5),
                      ae.MeasuredMotion([0, 1, 2, 3], [100e-9, 20e-9, -20e-9, 50e-9]))
        assert sc.rest_min_gap == pytest.approx(CONTACT_GAP_FRACTION * 100e-9, rel=1e-12)
        with pytest.raises(ae.GapClosedError, match="simulate_contact runs through it") as info:
            ae.simulate(sc, preset="fast")
    assert 1.0 < info.value.time < 2.0 and info.value.partial.time[-1] < info.value.time
