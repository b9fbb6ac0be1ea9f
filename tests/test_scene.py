"""Scene model: construction, validation, warnings, description and serialisation."""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.scene.motion import motion_from_dict
from afm_ehd.scene.walls import wall_from_dict


def paper_scene(E=17.5e6, wall=None, forces=True):
    wall = wall or ae.ElasticLayer(E, 0.45, 5e-6)
    sf = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.1, concentration=1e-3)) if forces else ()
    return ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), wall, ae.Oscillation(50e-9, 45e-9, 1.0), sf)


# -- valid construction ------------------------------------------------------------
def test_poisson_ratio_half_is_exact_and_allowed():
    assert ae.ElasticHalfSpace(1e6, 0.5).poisson_ratio == 0.5
    assert ae.ElasticLayer(1e6, 0.5, 1e-6).winkler_compliance == 0.0


def test_paper_parameterisations():
    osc = ae.Oscillation.from_paper(D=50e-9, h0=45e-9, omega=2 * math.pi)
    assert osc.frequency == pytest.approx(1.0, rel=1e-15)
    assert osc.apex_height(0.0) == pytest.approx(95e-9)
    assert osc.apex_velocity(0.0) == 0.0  # starts from rest
    app = ae.Approach.from_paper(D=50e-9, h0=45e-9, omega=2 * math.pi)
    assert (app.start_gap, app.end_gap) == pytest.approx((95e-9, 5e-9))
    assert app.speed == pytest.approx(2 * math.pi * 45e-9)
    assert app.duration == pytest.approx(2 / (2 * math.pi))  # the paper's t_max = 2
    rec = ae.Recession.from_paper(D=50e-9, h0=45e-9, omega=2 * math.pi)
    assert rec.apex_height(rec.duration) == pytest.approx(95e-9)
    assert np.all(rec.apex_velocity(np.array([0.0, 1.0])) > 0)


def test_round_trip_through_dict():
    s = paper_scene()
    again = ae.Scene.from_dict(s.to_dict())
    assert again == s
    for motion in (ae.Oscillation(1e-8, 5e-9, 3.0, cycles=2.5), ae.Approach(2e-8, 1e-9, 1e-6), ae.Recession(1e-9, 3e-8, 2e-6)):
        assert motion_from_dict(motion.to_dict()) == motion
    for wall in (ae.RigidWall(), ae.ElasticHalfSpace(1e6, 0.3), ae.ElasticLayer(1e6, 0.3, 1e-6)):
        assert wall_from_dict(wall.to_dict()) == wall


# -- validation --------------------------------------------------------------------
@pytest.mark.parametrize("factory, word, value", [
    (lambda: ae.Sphere(0.0), "radius", "0.0"),
    (lambda: ae.Sphere(-1e-6), "radius", "-1e-06"),
    (lambda: ae.Sphere(np.nan), "radius", "nan"),
    (lambda: ae.Fluid(0.0), "viscosity", "0.0"),
    (lambda: ae.Fluid(1e-3, density=-1.0), "density", "-1.0"),
    (lambda: ae.ElasticHalfSpace(0.0, 0.3), "youngs_modulus", "0.0"),
    (lambda: ae.ElasticHalfSpace(np.inf, 0.3), "youngs_modulus", "inf"),
    (lambda: ae.ElasticHalfSpace(1e6, 0.5000001), "poisson_ratio", "0.5000001"),
    (lambda: ae.ElasticHalfSpace(1e6, -1.0), "poisson_ratio", "-1.0"),
    (lambda: ae.ElasticLayer(1e6, 0.3, 0.0), "thickness", "0.0"),
    (lambda: ae.ElasticLayer(1e6, 0.3, -1e-6), "thickness", "-1e-06"),
    (lambda: ae.Oscillation(50e-9, 50e-9, 1.0), "amplitude", "5e-08"),
    (lambda: ae.Oscillation(50e-9, 60e-9, 1.0), "amplitude", "6e-08"),
    (lambda: ae.Oscillation(50e-9, 0.0, 1.0), "amplitude", "0.0"),
    (lambda: ae.Oscillation(50e-9, 10e-9, 0.0), "frequency", "0.0"),
    (lambda: ae.Oscillation(50e-9, 10e-9, 1.0, cycles=0), "cycles", "0"),
    (lambda: ae.Approach(50e-9, 0.0, 1e-6), "end_gap", "0.0"),
    (lambda: ae.Approach(50e-9, -1e-9, 1e-6), "end_gap", "-1e-09"),
    (lambda: ae.Approach(50e-9, 60e-9, 1e-6), "end_gap", "6e-08"),
    (lambda: ae.Recession(50e-9, 40e-9, 1e-6), "end_gap", "4e-08"),
    (lambda: ae.Approach(50e-9, 10e-9, 0.0), "speed", "0.0"),
])
def test_invalid_values_name_parameter_and_value(factory, word, value):
    with pytest.raises(ValueError) as info:
        factory()
    msg = str(info.value)
    assert word in msg and value in msg


@pytest.mark.parametrize("factory, word", [
    (lambda: ae.Sphere("1e-3"), "radius"),
    (lambda: ae.Sphere(None), "radius"),
    (lambda: ae.Fluid([1e-3]), "viscosity"),
    (lambda: ae.ElasticHalfSpace(1e6, True), "poisson_ratio"),
    (lambda: ae.Scene(ae.Fluid(1e-3), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(1e-8, 1e-9, 1.0)), "probe"),
    (lambda: ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), "rigid", ae.Oscillation(1e-8, 1e-9, 1.0)), "wall"),
    (lambda: ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.RigidWall(), 1.0), "motion"),
    (lambda: ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(1e-8, 1e-9, 1.0), (1e-20,)),
     "surface_forces"),
])
def test_wrong_types_raise_type_error(factory, word):
    with pytest.raises(TypeError, match=word):
        factory()


def test_doubtful_but_legal_scenes_warn():
    with pytest.warns(ae.ModelValidityWarning, match="lubrication"):
        ae.Scene(ae.Sphere(1e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(500e-9, 100e-9, 1.0))
    with pytest.warns(ae.ModelValidityWarning, match="Womersley"):
        ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(5e-6, 1e-6, 1e5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paper_scene()


# -- description --------------------------------------------------------------------
def test_describe_groups_and_regimes():
    d = paper_scene().describe()
    assert d.groups["epsilon = D/R"][0] == pytest.approx(5e-5)
    assert d.groups["alpha = h0/D"][0] == pytest.approx(0.9)
    assert d.groups["script-L = L/sqrt(RD)"][0] == pytest.approx(5e-6 / math.sqrt(1e-3 * 50e-9))
    assert d.groups["Womersley"][0] == pytest.approx(1000 * 2 * math.pi * 50e-9**2 / 1e-3)
    assert d.coupling == "two-way"
    assert any("van der waals" in e for e in d.effects) and any("double layer" in e for e in d.effects)
    text = str(d)
    assert "elastic coupling: two-way" in text and "script-L" in text
    assert paper_scene(E=1e12).describe().coupling == "one-way"  # diamond-stiff (17.5 TPa was a UnitWarning)
    rigid = paper_scene(wall=ae.RigidWall(), forces=False).describe()
    assert rigid.coupling == "rigid" and "no surface forces" in rigid.effects
    assert "w/D_min" not in rigid.groups


def test_describe_of_an_indentation_gives_the_contact_groups():
    """An IndentationModulation holds the apex at -depth: describe() gave epsilon = D/R = -0.05 and
    alpha = h0/D = -0.02 from that negative 'gap' and a one-way coupling of 1.6e8 from a 10 pm gap scale. In
    contact the groups are the depth over the radius, the amplitude over the depth, the layer thickness over the
    Hertz contact radius and the frequency against the relaxation times, and describe() says the others do not
    apply."""
    from afm_ehd.physics.viscoelasticity import KelvinVoigt, PowerLaw, Prony, Zener
    from afm_ehd.scene import IndentationModulation

    R, depth, amp, f, nu = 5e-6, 250e-9, 5e-9, 10.0, 0.5
    m = IndentationModulation(depth, amp, f)
    omega, a = 2 * math.pi * f, math.sqrt(R * depth)

    def describe(wall, **kw):
        return ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, m, **kw).describe()

    d = describe(ae.ElasticHalfSpace(5e3, nu))
    assert d.groups["delta/R"][0] == pytest.approx(0.05) and d.groups["A/delta"][0] == pytest.approx(0.02)
    assert d.groups["Z_start/R"][0] == pytest.approx(10e-9 / R)
    assert d.groups["paraboloid gap error"][0] == pytest.approx(-depth / (4 * R), rel=0.02)  # -a^2 / 4R^2
    for out_of_contact in ("epsilon = D/R", "alpha = h0/D", "w/D_min", "w/h0"):
        assert out_of_contact not in d.groups
    assert "3 mu R V / D_min^2" not in d.scales and "D" not in d.scales
    assert d.scales["a = sqrt(R delta)"][0] == pytest.approx(a)
    assert d.scales["k_contact"][0] == pytest.approx(2 * a * 5e3 / (1 - nu**2))
    assert d.scales["F_Hertz"][0] == pytest.approx(4 / 3 * 5e3 / (1 - nu**2) * math.sqrt(R) * depth**1.5)
    assert all(v > 0 for k, (v, _) in d.groups.items() if k != "paraboloid gap error")
    assert any("do not apply" in n for n in d.notes) and "epsilon" not in str(d)
    assert d.coupling == "two-way" and d.effects[0].startswith("contact (simulate_contact)")

    zener = Zener(1e3, 8e3, 0.016)
    d = describe(ae.ViscoelasticLayer(zener, nu, 2e-6))
    assert d.groups["omega tau"][0] == pytest.approx(omega * 0.016)
    assert d.groups["tan delta"][0] == pytest.approx(float(zener.loss_tangent(omega)))
    assert d.groups["L/a"][0] == pytest.approx(2e-6 / a) and d.groups["delta/L"][0] == pytest.approx(depth / 2e-6)
    assert d.scales["|E*(omega)|"][0] == pytest.approx(abs(complex(zener.complex_modulus(omega))))
    assert d.scales["k_contact"][0] == pytest.approx(2 * a * d.scales["|E*(omega)|"][0] / (1 - nu**2))
    assert describe(ae.ViscoelasticHalfSpace(KelvinVoigt(1e3, 10.0), nu)).groups["omega tau"][0] == \
        pytest.approx(omega * 10.0 / 1e3)
    prony = describe(ae.ViscoelasticHalfSpace(Prony(1e3, (2e3, 3e3), (1e-3, 1.0)), nu)).groups
    assert prony["omega tau_min"][0] == pytest.approx(omega * 1e-3) and prony["omega tau_max"][0] == pytest.approx(omega)
    # a power law is scale-free: its Prony form's times are the fit's, not the material's
    assert not any(k.startswith("omega tau") for k in describe(ae.ViscoelasticHalfSpace(PowerLaw(2e3, 0.2, 1.0), nu)).groups)
    # with a cantilever the depth is the base's; the contact stiffness against the spring says how much of it is felt
    d = describe(ae.ElasticHalfSpace(5e3, nu), cantilever=ae.Cantilever(0.1))
    assert d.groups["k_contact/k"][0] == pytest.approx(2 * a * 5e3 / (1 - nu**2) / 0.1)
    assert "F_visc / k" not in d.scales and "base's" in d.groups["delta/R"][1]


def test_coupling_estimate_matches_halfspace_closed_form():
    # one-way axis deflection of a half-space under 3 mu R V / (h + r^2/2R)^2:
    # w(0) = (2/E*) int_0^inf p dr = (3 pi / 2) mu R V sqrt(2R) / (E* h^{3/2})
    E, nu = 1e6, 0.3
    s = paper_scene(wall=ae.ElasticHalfSpace(E, nu), forces=False)
    m = s.motion
    V, h, R = m.max_speed, m.min_gap, 1e-3
    exact = 1.5 * math.pi * 1e-3 * R * V * math.sqrt(2 * R) / (E / (1 - nu**2) * h**1.5)
    assert s.one_way_axis_deflection()["hydrodynamic"] == pytest.approx(exact, rel=1e-5)
    assert s.describe().groups["w/D_min"][0] == pytest.approx(exact / h, rel=1e-5)
