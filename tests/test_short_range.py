"""Short-range laws (hydration, oscillatory solvation, Alexander-de Gennes brush): values, derivatives,
Derjaguin forces against independent mpmath quadrature, limits, input checks, files and describe()."""
import math
import warnings

import mpmath as mp
import numpy as np
import pytest
from scipy import integrate

import afm_ehd as ae
from afm_ehd.io.scene_toml import SceneFileError, read_scene, scene_from_toml, scene_to_toml, write_scene
from afm_ehd.physics.surface_forces import SURFACE_FORCES, surface_force_from_dict

KT = 1.380649e-23 * 298.15
H = np.linspace(0.15e-9, 6e-9, 301)


def laws():
    return [ae.Hydration(3e7, 0.25e-9), ae.Solvation(3e7, 0.4e-9, 0.5e-9), ae.Solvation(-1e6, 0.8e-9, 1.2e-9),
            ae.PolymerBrush(2e-9, 3e-9), ae.PolymerBrush(4e-9, 5e-9, temperature=310.0, brushes=1)]


# -- independent high-precision pressures (written from the equations, not from the package) -------------------
def mp_pressure(law, h):
    h = mp.mpf(h)
    if law.name == "hydration":
        return mp.mpf(law.contact_pressure) * mp.exp(-h / law.decay_length)
    if law.name == "solvation":
        return (mp.mpf(law.contact_pressure) * mp.cos(2 * mp.pi * h / law.molecular_diameter)
                * mp.exp(-h / law.decay_length))
    onset = mp.mpf(law.thickness) * law.brushes
    if h >= onset:
        return mp.mpf(0)
    s = mp.mpf(law.grafting_spacing)
    return mp.mpf(1.380649e-23) * law.temperature / s**3 * ((onset / h) ** mp.mpf(2.25) - (h / onset) ** mp.mpf(0.75))


def mp_derjaguin(law, gaps, radius):
    """2 pi R int_gap^inf p dh for each gap by mpmath quadrature (panels of one period, or up to the brush onset)."""
    mp.mp.dps = 20
    gaps = sorted(mp.mpf(g) for g in gaps)
    if law.name == "polymer_brush":
        end = mp.mpf(law.thickness) * law.brushes
        tail = []
    else:
        # beyond 36 decay lengths past the largest gap the tail is below 1e-15 of the value there
        step = mp.mpf(law.molecular_diameter) if law.name == "solvation" else 2 * mp.mpf(law.decay_length)
        end = gaps[-1] + 36 * mp.mpf(law.decay_length)
        tail = [gaps[-1] + i * step for i in range(1, int(36 * law.decay_length / float(step)) + 1)]
    points = [g for g in gaps if g < end] + [t for t in tail if t < end] + [end]
    W = {}
    acc = mp.mpf(0)
    for a, b in reversed(list(zip(points[:-1], points[1:]))):  # accumulate from the far end inwards
        acc += mp.quad(lambda h: mp_pressure(law, h), [a, b], method="gauss-legendre")
        W[a] = acc
    return [float(2 * mp.pi * radius * W.get(g, 0)) for g in gaps]


def test_registered_by_name_and_exported():
    assert SURFACE_FORCES["hydration"] is ae.Hydration
    assert SURFACE_FORCES["solvation"] is ae.Solvation
    assert SURFACE_FORCES["polymer_brush"] is ae.PolymerBrush


@pytest.mark.parametrize("law", laws(), ids=lambda f: f"{f.name}-{f.to_dict()}")
def test_pressure_matches_the_equation(law):
    mp.mp.dps = 30
    for h in (0.2e-9, 0.77e-9, 2.9e-9, 5.5e-9, 12e-9):
        # near a node of the cosine only the phase's rounding (~1e-16 of 2 pi h / sigma) is left
        node = 0.0
        if law.name == "solvation":
            node = 1e-14 * float(law.envelope(h)) * (1 + 2 * math.pi * h / law.molecular_diameter)
        assert float(law.pressure(h)) == pytest.approx(float(mp_pressure(law, h)), rel=1e-13, abs=max(node, 1e-300))


@pytest.mark.parametrize("law", laws(), ids=lambda f: f"{f.name}-{f.to_dict()}")
def test_derjaguin_force_against_mpmath_quadrature(law):
    radius = 7e-6
    gaps = [0.2e-9, 0.5e-9, 1.1e-9, 2.3e-9, 6.5e-9]
    exact = mp_derjaguin(law, gaps, radius)
    got = law.derjaguin_force(np.array(gaps), radius)
    np.testing.assert_allclose(got, exact, rtol=1e-12, atol=1e-13 * abs(exact[0]))
    tripled = float(law.derjaguin_force(1.1e-9, 3 * radius))
    assert tripled == pytest.approx(3 * float(law.derjaguin_force(1.1e-9, radius)), rel=1e-14)


def test_derjaguin_force_is_the_paraboloid_integral():
    """Over the paraboloid gap D + r^2/2R the radial integral of the pressure is the Derjaguin force (scipy)."""
    R, D = 5e-6, 0.6e-9
    for law in laws():
        f = lambda r: 2 * math.pi * r * float(law.pressure(D + r * r / (2 * R)))  # noqa: E731
        c = math.sqrt(2 * R * D)
        edges = np.sqrt(2 * R * np.arange(0.0, 40e-9, 0.2e-9))  # one panel per 0.2 nm of gap
        num = sum(integrate.quad(f, a, b, epsabs=0, epsrel=1e-12)[0] for a, b in zip(edges[:-1], edges[1:]))
        num += integrate.quad(f, edges[-1], np.inf, epsabs=1e-30)[0]
        assert c > 0 and float(law.derjaguin_force(D, R)) == pytest.approx(num, rel=1e-9)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f"{f.name}-{f.to_dict()}")
def test_derivative_matches_finite_differences(law):
    h = H
    if law.name == "polymer_brush":  # away from the kink at the onset gap
        h = h[np.abs(h - law.onset_gap) > 0.05e-9]
    step = 1e-6 * h
    fd = (law.pressure(h + step) - law.pressure(h - step)) / (2 * step)
    scale = np.abs(law.dpressure_dgap(h)).max()
    assert np.allclose(law.dpressure_dgap(h), fd, rtol=1e-7, atol=1e-9 * scale)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f"{f.name}-{f.to_dict()}")
def test_force_gradient_is_minus_2_pi_R_pressure(law):
    """d F / d gap = -2 pi R p(gap): the force's finite difference, including the brush's kinked onset."""
    R = 3e-6
    step = 1e-7 * H
    fd = (law.derjaguin_force(H + step, R) - law.derjaguin_force(H - step, R)) / (2 * step)
    scale = 2 * math.pi * R * np.abs(law.pressure(H)).max()
    assert np.allclose(fd, -2 * math.pi * R * law.pressure(H), rtol=1e-6, atol=1e-7 * scale)


def test_hydration_closed_form_and_energy():
    law = ae.Hydration(2e8, 0.2e-9)
    assert float(law.pressure(0.5e-9)) == pytest.approx(2e8 * math.exp(-2.5), rel=1e-15)
    assert float(law.derjaguin_force(0.5e-9, 1e-6)) == pytest.approx(2 * math.pi * 1e-6 * 0.2e-9 * 2e8 * math.exp(-2.5),
                                                                      rel=1e-15)


def test_solvation_limits():
    sigma, lam, P0, R = 0.45e-9, 0.6e-9, 5e7, 2e-6
    law = ae.Solvation(P0, sigma, lam)
    # the force has its extrema where the pressure crosses zero (dF/dD = -2 pi R p)
    for n in range(1, 6):
        D = (n + 0.5) * sigma / 2
        assert abs(float(law.pressure(D))) < 1e-12 * P0
    # pressure nodes and antinodes: p = +-envelope at multiples of sigma / 2
    for n in range(1, 6):
        D = n * sigma / 2
        assert float(law.pressure(D)) == pytest.approx((-1) ** n * P0 * math.exp(-D / lam), rel=1e-12)
        assert float(law.envelope(D)) == pytest.approx(P0 * math.exp(-D / lam), rel=1e-15)
    # a period much longer than the range: hydration
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.UnitWarning)
        long = ae.Solvation(P0, 1e-3, lam)
        fine = ae.Solvation(P0, 1e-12, lam)
    hyd = ae.Hydration(P0, lam)
    assert float(long.derjaguin_force(1e-9, R)) == pytest.approx(float(hyd.derjaguin_force(1e-9, R)), rel=1e-10)
    # a period much shorter than the range: the force averages out to O(sigma / lambda) of the pressure scale
    assert abs(float(fine.derjaguin_force(1e-9, R))) <= 2 * math.pi * R * P0 * 1e-12 / (2 * math.pi) * 1.0001
    # the energy's closed form at D: (a cos kD - k sin kD) / (a^2 + k^2) P0 e^{-aD}
    a, k, D = 1 / lam, 2 * math.pi / sigma, 0.9e-9
    W = P0 * math.exp(-a * D) * (a * math.cos(k * D) - k * math.sin(k * D)) / (a * a + k * k)
    assert float(law.energy_per_area(D)) == pytest.approx(W, rel=1e-13)


def test_brush_continuity_onset_and_limits():
    s, L0, R = 2e-9, 4e-9, 1e-6
    law = ae.PolymerBrush(s, L0)
    H_on = 2 * L0
    assert law.onset_gap == H_on and ae.PolymerBrush(s, L0, brushes=1).onset_gap == L0
    P = KT / s**3
    assert law.pressure_scale == pytest.approx(P, rel=1e-15)
    # continuous at the onset: p, W and F all vanish there, from below and above
    for eps in (1e-6, 1e-9):
        below, above = H_on * (1 - eps), H_on * (1 + eps)
        assert float(law.pressure(below)) == pytest.approx(3 * P * eps, rel=1e-4)  # slope -3 kT / (s^3 H)
        assert float(law.pressure(above)) == 0.0
        assert float(law.energy_per_area(below)) == pytest.approx(1.5 * P * H_on * eps**2, rel=1e-3)
        assert float(law.derjaguin_force(above, R)) == 0.0
    assert float(law.pressure(H_on)) == 0.0 and float(law.derjaguin_force(H_on, R)) == 0.0
    assert float(law.dpressure_dgap(H_on * (1 - 1e-9))) == pytest.approx(-3 * P / H_on, rel=1e-6)
    assert float(law.dpressure_dgap(H_on * 1.01)) == 0.0
    # strong compression: the osmotic term dominates, p -> P (H/h)^(9/4), W -> (4/5) P H (H/h)^(5/4)
    h = 1e-4 * H_on
    assert float(law.pressure(h)) == pytest.approx(P * 1e-4**-2.25, rel=1e-6)
    assert float(law.energy_per_area(h)) == pytest.approx(0.8 * P * H_on * 1e-4**-1.25, rel=1e-3)
    # one brush of thickness L against a bare wall = two brushes of thickness L / 2 each
    one = ae.PolymerBrush(s, L0, brushes=1)
    half = ae.PolymerBrush(s, L0 / 2)
    assert np.allclose(one.pressure(H), half.pressure(H), rtol=1e-14, atol=0)
    assert np.allclose(one.derjaguin_force(H, R), half.derjaguin_force(H, R), rtol=1e-14, atol=0)
    # kT scaling with temperature
    assert float(ae.PolymerBrush(s, L0, temperature=596.3).pressure(3e-9)) == pytest.approx(
        2 * float(law.pressure(3e-9)), rel=1e-12)


@pytest.mark.parametrize("law", laws(), ids=lambda f: f"{f.name}-{f.to_dict()}")
def test_round_trip_through_dict(law):
    again = surface_force_from_dict(law.to_dict())
    assert again == law and type(again.to_dict()["law"]) is str


@pytest.mark.parametrize("make, param, says", [
    (lambda: ae.Hydration(-1e7, 0.2e-9), "contact_pressure", "> 0 Pa, got -10000000.0"),
    (lambda: ae.Hydration(0.0, 0.2e-9), "contact_pressure", "> 0 Pa, got 0.0"),
    (lambda: ae.Hydration(1e7, 0.0), "decay_length", "> 0 m, got 0.0"),
    (lambda: ae.Hydration(1e7, math.nan), "decay_length", "finite, got nan"),
    (lambda: ae.Hydration(1e7, math.inf), "decay_length", "finite, got inf"),
    (lambda: ae.Solvation(math.inf, 0.4e-9, 0.4e-9), "contact_pressure", "finite, got inf"),
    (lambda: ae.Solvation(1e7, -0.4e-9, 0.4e-9), "molecular_diameter", "> 0 m, got -4e-10"),
    (lambda: ae.Solvation(1e7, 0.4e-9, -1.0), "decay_length", "> 0 m, got -1.0"),
    (lambda: ae.PolymerBrush(0.0, 5e-9), "grafting_spacing", "> 0 m, got 0.0"),
    (lambda: ae.PolymerBrush(2e-9, -5e-9), "thickness", "> 0 m, got -5e-09"),
    (lambda: ae.PolymerBrush(2e-9, 5e-9, temperature=-3.0), "temperature", "> 0 K, got -3.0"),
    (lambda: ae.PolymerBrush(2e-9, 5e-9, brushes=3), "brushes", "1 (a brush on one surface) or 2 (one on each), got 3"),
    (lambda: ae.PolymerBrush(2e-9, 5e-9, brushes=1.5), "brushes", "got 1.5"),
    (lambda: ae.PolymerBrush(2e-9, 5e-9, brushes=True), "brushes", "got True"),
    (lambda: ae.Hydration(1e300, 1e-300), "contact_pressure", "outside double precision"),
    (lambda: ae.PolymerBrush(1e-110, 5e-9), "grafting_spacing", "outside double precision"),
])
def test_bad_parameters_name_value_and_range(make, param, says):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ae.UnitWarning)
        with pytest.raises(ValueError) as err:
            make()
    assert param in str(err.value) and says in str(err.value)


@pytest.mark.parametrize("make", [lambda: ae.Hydration("1e7", 0.2e-9), lambda: ae.Solvation(1e7, None, 0.4e-9),
                                  lambda: ae.PolymerBrush(2e-9, [5e-9])])
def test_non_numbers_raise_type_error(make):
    with pytest.raises(TypeError, match="must be a real number"):
        make()


@pytest.mark.parametrize("law", laws(), ids=lambda f: f.name)
@pytest.mark.parametrize("h", [0.0, -1e-9, np.nan, np.inf])
def test_gap_must_be_positive_and_finite(law, h):
    with pytest.raises(ValueError, match="gap h must be finite and > 0"):
        law.pressure(np.array([1e-9, h]))
    with pytest.raises(ValueError, match="radius must be > 0 m"):
        law.derjaguin_force(1e-9, -1e-6)


def test_lengths_typed_in_nanometres_warn():
    with pytest.warns(ae.UnitWarning, match="decay_length = 0.3 m .* 0.3 nm"):
        ae.Hydration(1e7, 0.3)
    with pytest.warns(ae.UnitWarning, match="thickness"):
        ae.PolymerBrush(2e-9, 10.0)


# -- scene components: describe(), scene files, result files ---------------------------------------------------
def _scene(laws_, wall=None, cantilever=None):
    return ae.Scene(ae.Sphere(1e-6), ae.Fluid(1e-3), wall or ae.RigidWall(),
                    ae.Approach(start_gap=2.0e-9, end_gap=0.6e-9, speed=1e-9), tuple(laws_), cantilever)


def test_describe_names_each_law_and_its_length():
    d = _scene(laws()[:2] + laws()[3:4]).describe()
    text = str(d)
    for name, label in (("hydration", "lambda_hyd"), ("solvation", "sigma"), ("polymer_brush", "H")):
        assert f"{name}/viscous" in d.groups and f"D_min/{label}" in d.groups
        assert name.replace("_", " ") in d.effects
    assert d.groups["D_min/sigma"][0] == pytest.approx(0.6e-9 / 0.4e-9)
    assert d.groups["D_min/H"][0] == pytest.approx(0.6e-9 / 6e-9)
    assert d.groups["solvation/viscous"][0] > 0  # the envelope, not a node of the cosine
    assert "solvation pressure envelope" in text and "polymer brush pressure" in text
    assert d.to_dict()["groups"]["D_min/lambda_hyd"] == pytest.approx(0.6e-9 / 0.25e-9)


def test_scene_without_short_range_laws_describes_as_before():
    d = _scene((ae.VanDerWaals(1e-20),)).describe()
    assert not any(k.startswith("D_min/") for k in d.groups)


def test_scene_toml_round_trip(tmp_path):
    scene = _scene(laws()[:2] + laws()[4:], ae.ElasticHalfSpace(1e9, 0.3), ae.Cantilever(50.0))
    text = scene_to_toml(scene)
    assert 'law              = "polymer_brush"' in text and "# Pa" in text
    assert scene_from_toml(text) == scene
    path = tmp_path / "s.toml"
    write_scene(scene, path)
    assert read_scene(path) == scene


def test_scene_toml_errors_name_the_key():
    text = scene_to_toml(_scene(laws()[:2]))
    with pytest.raises(SceneFileError, match=r"surface_forces\[1\]\.molecular_diameter.*4 A|"
                                                   r"surface_forces\[1\]\.molecular_diameter"):
        scene_from_toml(text.replace("molecular_diameter = 4e-10", 'molecular_diameter = "0.4 nm"'))
    with pytest.raises(SceneFileError, match=r"surface_forces\[0\].*decay_length must be > 0 m, got -1.0"):
        scene_from_toml(text.replace("decay_length     = 2.5e-10", "decay_length = -1.0"))


def test_result_file_round_trip(tmp_path):
    scene = _scene(laws()[:2] + laws()[3:4], cantilever=ae.Cantilever(100.0))
    res = ae.simulate(scene, preset="fast", samples=16)
    assert set(res.component_names) == {"hydrodynamic", "hydration", "solvation", "polymer_brush"}
    path = tmp_path / "r.h5"
    ae.write_result(res, path)
    back = ae.read_result(path)
    assert back.scene == scene
    np.testing.assert_array_equal(back.force, res.force)
