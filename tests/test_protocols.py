"""Walls and motions answer the questions the solvers ask (issue 32: properties instead of name checks).

Each wall says ``is_rigid``, ``is_viscoelastic``, ``thickness`` and ``poisson_ratio``; each motion
``start_time``, ``period``, ``cycle_count``, ``characteristic_frequency``, ``default_output_times`` and
``describe_line()``, with the values the removed ``hasattr`` / ``getattr`` / ``name ==`` checks gave."""
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.physics.viscoelasticity import Zener
from afm_ehd.scene.motion import MOTIONS
from afm_ehd.scene.walls import WALLS

PACKAGE = Path(__file__).resolve().parents[1] / "afm_ehd"

_ZENER = Zener(1e6, 3e6, 1e-3)
WALL_CASES = {
    "rigid": (ae.RigidWall(), False, False, None, None),
    "elastic_half_space": (ae.ElasticHalfSpace(1e6, 0.4), False, False, None, 0.4),
    "elastic_layer": (ae.ElasticLayer(1e6, 0.4, 2e-6), False, False, 2e-6, 0.4),
    "elastic_bilayer": (ae.ElasticBilayer(1e6, 0.4, 2e-6, 1e5, 0.3, 1e-5), False, False, 2e-6, 0.4),
    "viscoelastic_half_space": (ae.ViscoelasticHalfSpace(_ZENER, 0.45), False, True, None, 0.45),
    "viscoelastic_layer": (ae.ViscoelasticLayer(_ZENER, 0.45, 3e-6), False, True, 3e-6, 0.45),
}


def test_every_wall_has_a_case():
    assert set(WALL_CASES) == set(WALLS)


@pytest.mark.parametrize("name", sorted(WALL_CASES))
def test_wall_properties(name):
    wall, _, viscoelastic, thickness, nu = WALL_CASES[name]
    assert wall.is_rigid is (name == "rigid")
    assert wall.is_viscoelastic is viscoelastic
    assert wall.is_viscoelastic is hasattr(wall, "modulus")  # the check it replaces
    assert wall.thickness == thickness and wall.poisson_ratio == nu
    # class-level answers are not dataclass fields: the constructor and the file layout are unchanged
    assert ae.scene.walls.wall_from_dict(wall.to_dict()) == wall
    assert "thickness" in wall.to_dict() if thickness is not None else "thickness" not in wall.to_dict()


def _measured():
    t = np.linspace(0.5, 1.5, 41)
    return ae.MeasuredMotion(t, 60e-9 - 20e-9 * np.sin(math.pi * (t - 0.5)))


MOTION_CASES = {
    "oscillation": ae.Oscillation(50e-9, 30e-9, 200.0, cycles=3),
    "approach": ae.Approach(80e-9, 20e-9, 1e-6),
    "recession": ae.Recession(20e-9, 80e-9, 1e-6),
    "measured": _measured(),
    "indentation_modulation": ae.scene.IndentationModulation(250e-9, 5e-9, 10.0, cycles=4),
}


def test_every_motion_has_a_case():
    assert set(MOTION_CASES) == set(MOTIONS)


@pytest.mark.parametrize("name", sorted(MOTION_CASES))
def test_motion_properties(name):
    m = MOTION_CASES[name]
    oscillating = name == "oscillation"
    # the values of the expressions the properties replace, bit for bit
    assert m.start_time == float(getattr(m, "_t", [0.0])[0])
    assert m.period == (1.0 / m.frequency if oscillating else None)
    assert m.cycle_count == (m.cycles if oscillating else 1.0)
    assert m.characteristic_frequency == (m.frequency if oscillating else 1.0 / (2.0 * math.pi * m.time_scale))
    assert ae.scene.scene.motion_frequency(m) == m.characteristic_frequency
    if name == "measured":
        np.testing.assert_array_equal(m.default_output_times, m.time)
        assert m.describe_line() == (f"41 samples over {m.duration:.4g} s, height {m.min_gap:.4g} .. "
                                     f"{m.max_gap:.4g} m, peak speed {m.max_speed:.4g} m/s")
    else:
        assert m.default_output_times is None
    if oscillating:
        assert m.describe_line() == "D = 5e-08 m, h0 = 3e-08 m, f = 200 Hz, 3 cycles"
    elif name == "approach":
        assert m.describe_line() == "8e-08 m -> 2e-08 m at 1e-06 m/s"


def test_output_times_follow_the_motion():
    from afm_ehd.solvers.time_domain import DEFAULT_SAMPLES, _output_times

    osc = MOTION_CASES["oscillation"]
    assert _output_times(osc, None).size == 3 * DEFAULT_SAMPLES + 1 and _output_times(osc, 8).size == 25
    assert _output_times(MOTION_CASES["approach"], 8)[-1] == MOTION_CASES["approach"].duration
    meas = MOTION_CASES["measured"]
    t = _output_times(meas, None)
    np.testing.assert_array_equal(t, meas.time)
    assert t is not meas.time  # a copy: the motion's samples are never handed out to be written
    assert _output_times(meas, 8)[0] == 0.5


# Name and attribute checks the properties replaced (the walls answer is_rigid, is_viscoelastic, thickness and
# total_thickness; a Scene is recognised by its type, not by its attributes).
_CHECKS = re.compile(r'hasattr\([\w.]*wall\w*, "modulus"\)|getattr\([\w.]*wall\w*, "(thickness|total_thickness|'
                     r'poisson_ratio|is_rigid)"|getattr\([\w.]*response\w*, "plane_strain_modulus"'
                     r'|hasattr\(target, "(probe|wall)"\)|getattr\(target, "surface_forces"'
                     r'|getattr\(\w+, "start_time"|motion\.name [!=]= "|\bm\.name [!=]= "')
_NOT_YET = set()


def test_no_name_or_attribute_checks_left():
    found = [f"{p.relative_to(PACKAGE)}:{i}: {line.strip()}"
             for p in sorted(PACKAGE.rglob("*.py")) if str(p.relative_to(PACKAGE)) not in _NOT_YET
             for i, line in enumerate(p.read_text().splitlines(), 1) if _CHECKS.search(line)]
    assert not found, "\n".join(found)


# -- surface-force laws --------------------------------------------------------------------------------------------
from afm_ehd.physics.surface_forces import SURFACE_FORCES, unchecked  # noqa: E402
from afm_ehd.physics.surface_law import SurfaceForceLaw  # noqa: E402

LAW_CASES = {
    "van_der_waals": ae.VanDerWaals(1e-20),
    "retarded_van_der_waals": ae.RetardedVanDerWaals(1e-20),
    "double_layer": ae.DoubleLayer(-0.03, 1e-3),
    "double_layer_small_gap": ae.DoubleLayerSmallGap(0.01),
    "poisson_boltzmann": ae.PoissonBoltzmann(potential=-0.03, concentration=1e-3),
    "poisson_boltzmann_electrolyte": ae.PoissonBoltzmannElectrolyte.salt((2, 1), 1e-3, potential=-0.03),
    "hydration": ae.Hydration(1e6, 0.3e-9),
    "solvation": ae.Solvation(1e6, 0.3e-9, 0.5e-9),
    "polymer_brush": ae.PolymerBrush(5e-9, 20e-9),
}
_SHORT_RANGE = {"hydration", "solvation", "polymer_brush"}
_FAST = ("pressure", "dpressure_dgap", "energy_per_area", "derjaguin_force")


def test_every_law_has_a_case():
    assert set(LAW_CASES) == set(SURFACE_FORCES)


@pytest.mark.parametrize("name", sorted(LAW_CASES))
def test_law_properties(name):
    law = LAW_CASES[name]
    assert isinstance(law, SurfaceForceLaw) and law.name == name
    short = name in _SHORT_RANGE
    # the answers of the removed checks: gap scales and a characteristic length only on the short-range laws,
    # an envelope of its own only on the oscillating one, the paper's groups on the laws with a Hamaker
    # constant (script-H) and on the linear double layer (script-R, the old `f.name == "double_layer"`)
    assert bool(law.gap_scales) is short
    if short:
        step, reach = law.gap_scales
        assert 0 < step < reach and isinstance(law.characteristic_length, float)
        assert len(law.characteristic_label) == 2
    else:
        assert law.gap_scales == () and law.characteristic_length is None and law.characteristic_label is None
    assert law.is_oscillating is (name == "solvation")
    group = {"van_der_waals": "script-H", "retarded_van_der_waals": "script-H", "double_layer": "script-R"}.get(name)
    assert (law.pressure_group or (None,))[0] == group
    assert (group == "script-H") is ("hamaker" in law.to_dict())
    h = np.array([0.7e-9, 1.3e-9, 4e-9])
    if not law.is_oscillating:  # the default envelope is |p| bitwise (the value the solvers used)
        np.testing.assert_array_equal(law.envelope(h), np.abs(law.pressure(h)))
    else:
        assert np.all(law.envelope(h) >= np.abs(law.pressure(h)))
    # the declared fast paths are exactly the `<method>_unchecked` methods the class defines
    defined = {m for m in _FAST if callable(getattr(type(law), m + "_unchecked", None))}
    assert law.unchecked_methods == defined
    for m in _FAST:
        fast = law.fast_path(m)
        assert fast == (getattr(law, m + "_unchecked") if m in defined else None)
        if hasattr(law, m):  # what unchecked() returned before: the fast path or the checked method
            assert unchecked(law, m) == (getattr(law, m + "_unchecked", None) or getattr(law, m))
    # class-level answers are not dataclass fields: constructor, equality and file layout unchanged
    assert ae.physics.surface_forces.surface_force_from_dict(law.to_dict()) == law
    fields = {f.name for f in dataclasses.fields(law)}
    assert not {"gap_scales", "is_oscillating", "pressure_group", "unchecked_methods", "name"} & fields


# attribute-existence checks on surface-force laws the properties replaced
_LAW_CHECKS = re.compile(r'hasattr\([\w.]+, "(gap_scales|envelope|hamaker|characteristic_length|characteristic_label'
                         r'|is_oscillating|pressure_group|\w+_unchecked)"\)'
                         r'|getattr\([\w.]+, [^)]*_unchecked", None\)|\bf\.name [!=]= "')
def test_no_attribute_checks_on_laws_left():
    found = [f"{p.relative_to(PACKAGE)}:{i}: {line.strip()}"
             for p in sorted(PACKAGE.rglob("*.py"))
             for i, line in enumerate(p.read_text().splitlines(), 1) if _LAW_CHECKS.search(line)]
    assert not found, "\n".join(found)
