"""The room-temperature water values live in physics/constants.py only (issue 32): no numeric literal elsewhere."""
import ast
import inspect
import os

import afm_ehd as ae
from afm_ehd.physics import constants
from afm_ehd.physics.surface_forces import DoubleLayer, debye_length
from package_sources import syntax_tree

PKG = os.path.dirname(ae.__file__)


def _numeric_literals(values):
    """``value -> [(file, line)]`` of every numeric literal equal to one of ``values`` in the package's code
    (docstrings are strings); one pass over the package's syntax trees for all the values."""
    found = {value: [] for value in values}
    for folder, _, files in os.walk(PKG):
        for name in files:
            if not name.endswith(".py"):
                continue
            path = os.path.join(folder, name)
            for node in ast.walk(syntax_tree(path)):
                if isinstance(node, ast.Constant) and type(node.value) is float and node.value in found:
                    found[node.value].append((os.path.relpath(path, PKG), node.lineno))
    return found


def test_the_values_are_written_once():
    found = _numeric_literals((298.15, 78.5))
    for value in (298.15, 78.5):
        assert found[value] == [("physics/constants.py", _line_of(value))], value


def _line_of(value):
    with open(constants.__file__, encoding="utf-8") as fh:
        return next(i for i, line in enumerate(fh, 1) if line.split("=")[-1].strip() == repr(value))


def test_defaults_are_the_constants():
    assert (constants.ROOM_TEMPERATURE, constants.WATER_PERMITTIVITY, constants.WATER_DENSITY) == (298.15, 78.5, 1000.0)
    sig = inspect.signature(debye_length).parameters
    assert sig["temperature"].default == 298.15 and sig["relative_permittivity"].default == 78.5
    law = DoubleLayer(potential=0.05, concentration=1e-3)
    assert (law.temperature, law.relative_permittivity) == (298.15, 78.5)
    assert ae.Fluid(viscosity=1e-3).density == 1000.0
    # the documented figure: 1 mM of a 1:1 salt at 25 C screens over 9.6 nm
    assert abs(debye_length(1e-3) - 9.6e-9) < 0.05e-9
