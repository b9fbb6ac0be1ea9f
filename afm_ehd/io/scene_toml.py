"""Scene files: a :class:`~afm_ehd.scene.Scene` as TOML, and back.

Schema (``schema = "afm_ehd.scene"``, ``version = 1``): the layout of
:meth:`Scene.to_dict`, which is also what result files store, so a scene
read from a result and one read from a TOML file are the same mapping.
Every number is in SI units except the salt ``concentration`` (mol/L)::

    schema = "afm_ehd.scene"
    version = 1

    [probe]                        # a sphere; profile = "exact" (optional) for the exact sphere gap,
    radius = 0.001                 # m   or probe = "blunted_cone" with tip_radius (m),
                                   #     half_angle (rad) and outer_radius (m)

    [fluid]
    viscosity = 0.001              # Pa s
    density = 1000.0               # kg/m^3 (optional; only for the Womersley number)

    [wall]                         # wall = "rigid" | "elastic_half_space" | "elastic_layer" | "elastic_bilayer"
    wall = "elastic_layer"         #   | "viscoelastic_half_space" | "viscoelastic_layer"
    youngs_modulus = 17500000.0    # Pa
    poisson_ratio = 0.45           # (-1, 0.5]
    thickness = 5e-06              # m

    # a viscoelastic wall takes an inline modulus table instead of youngs_modulus:
    # modulus = {model = "zener", rubbery_modulus = 3e5, glassy_modulus = 3e6, relaxation_time = 1e-3}
    # (models "kelvin_voigt", "zener", "prony", "power_law"; moduli Pa, times s, viscosity Pa s)

    [motion]                       # motion = "oscillation" | "approach" | "recession"
    motion = "oscillation"
    mean_gap = 5e-08               # m
    amplitude = 4.5e-08            # m
    frequency = 1.0                # Hz
    cycles = 1.0

    [[surface_forces]]             # optional, one table per law
    law = "van_der_waals"
    hamaker = 1e-20                # J

    [[surface_forces]]
    law = "double_layer"
    potential = [0.1, 0.1]         # V (probe, wall)
    concentration = 0.001          # mol/L (or debye_length in m)
    temperature = 298.15           # K
    relative_permittivity = 78.5

    [slip]                         # optional: Navier slip lengths
    probe = 1e-08                  # m
    wall = 0.0                     # m

    [[surface_forces]]             # short-range laws: "hydration", "solvation", "polymer_brush"
    law = "solvation"
    contact_pressure = 30000000.0  # Pa
    molecular_diameter = 4e-10     # m
    decay_length = 4e-10           # m

The ``schema`` and ``version`` lines are optional when reading. Each section
is built by its entry in :data:`SECTIONS`; a section added to the scene model
(the cantilever, a measured motion) gets a builder there and needs nothing
else, since the writer writes whatever :meth:`Scene.to_dict` holds.

Errors: :class:`SceneFileError` (a ``ValueError``) names the file, the key
path and the allowed values, e.g. ``scene.toml: motion.mean_gap: a number in
m is needed, got the string '50 nm' (write mean_gap = 5e-08)``.
"""
from __future__ import annotations

import inspect
import re
import warnings
from collections.abc import Mapping

from ..physics.surface_forces import SURFACE_FORCES, surface_force_from_dict
from ..scene import Fluid, Scene, Sphere
from ..scene.bodies import PROBES, probe_from_dict
from ..scene.cantilever import CANTILEVERS, cantilever_from_dict
from ..scene.motion import MOTIONS, motion_from_dict
from ..scene.slip import Slip, slip_from_dict
from ..scene.walls import WALLS, wall_from_dict
from ..physics import _checks
from ._toml import TomlFileError, load_toml, read_text, toml_key, toml_value, write_text

__all__ = ["SCHEMA", "SCHEMA_VERSION", "SceneFileError", "SECTIONS", "UNITS", "read_scene", "write_scene",
           "scene_from_toml", "scene_to_toml", "scene_from_mapping"]

SCHEMA = "afm_ehd.scene"
SCHEMA_VERSION = 1


class SceneFileError(TomlFileError):
    """A scene file with a wrong key, a unit-less string, an out-of-range value or bad TOML.

    Carries ``path``, ``key`` (key path such as ``"wall.poisson_ratio"``) and
    ``reason``; see :class:`~afm_ehd.io._toml.TomlFileError`.
    """


#: Unit of every parameter a scene file can hold (written as comments, quoted in errors).
UNITS = {
    "radius": "m", "tip_radius": "m", "half_angle": "rad", "outer_radius": "m", "viscosity": "Pa s", "density": "kg/m^3",
    "youngs_modulus": "Pa", "poisson_ratio": "", "thickness": "m",
    "base_youngs_modulus": "Pa", "base_poisson_ratio": "", "base_thickness": "m",
    "mean_gap": "m", "amplitude": "m", "frequency": "Hz", "cycles": "",
    "start_gap": "m", "end_gap": "m", "speed": "m/s",
    "depth": "m", "start_height": "m", "approach_time": "s", "hold_time": "s",
    "hamaker": "J", "potential": "V", "concentration": "mol/L", "debye_length": "m", "temperature": "K",
    "relative_permittivity": "", "surface_charge": "C/m^2",
    "contact_pressure": "Pa", "decay_length": "m", "molecular_diameter": "m", "grafting_spacing": "m", "brushes": "",
    "spring_constant": "N/m", "offset": "m", "time": "s", "height": "m",
}

#: Units that depend on the section (``[slip]`` names its lengths after the surfaces, and ``wall``
#: elsewhere is the wall's kind, a string).
SECTION_UNITS = {"slip": {"probe": "m", "wall": "m"}}


def _unit(where: str, key: str):
    return SECTION_UNITS.get(where, {}).get(key, UNITS.get(key))


_PREFIX = {"f": 1e-15, "p": 1e-12, "n": 1e-9, "u": 1e-6, "\u00b5": 1e-6, "\u03bc": 1e-6, "m": 1e-3, "c": 1e-2,
           "": 1.0, "k": 1e3, "M": 1e6, "G": 1e9}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*$")


def _si_hint(text: str, unit: str) -> str | None:
    """'50 nm' with unit 'm' -> '5e-08'; None if the string is not a number with a prefix of ``unit``."""
    m = _QUANTITY.match(text)
    if not m:
        return None
    number, written = float(m.group(1)), (m.group(2) or "").replace(" ", "")
    base = unit.replace(" ", "")
    if unit == "mol/L":  # laboratories write mM, M, mol/L
        table = {"M": 1.0, "mM": 1e-3, "uM": 1e-6, "\u00b5M": 1e-6, "nM": 1e-9, "mol/L": 1.0, "mmol/L": 1e-3}
        return _short(number * table[written]) if written in table else None
    if not base or not written.endswith(base):
        return _short(number) if not written else None
    prefix = written[: len(written) - len(base)]
    return _short(number * _PREFIX[prefix]) if prefix in _PREFIX else None


def _short(x: float) -> str:
    return f"{x:.12g}" if "e" in f"{x:.12g}" or "." in f"{x:.12g}" else f"{x:.12g}.0"


def _check_values(source: str, where: str, table: Mapping) -> None:
    """Strings where numbers belong: a clear error, with the SI number when the string says it."""
    for key, value in table.items():
        unit = _unit(where, key)
        if unit is None:
            continue
        items = value if isinstance(value, list) else [value]
        for v in items:
            if isinstance(v, str):
                hint = _si_hint(v, unit)
                shown = f"{key} = {hint}" if hint and not isinstance(value, list) else None
                raise SceneFileError(
                    source, f"{where}.{key}",
                    f"a number{' in ' + unit if unit else ''} is needed, got the string {v!r}"
                    + (f" (write {shown})" if shown else f" (numbers carry no units here; SI{', ' + unit if unit else ''})"))
            if isinstance(v, bool):
                raise SceneFileError(source, f"{where}.{key}", f"a number{' in ' + unit if unit else ''} is needed, "
                                                               f"got {toml_value(v)}")


def _check_keys(source: str, where: str, table: Mapping, cls, skip: str | None = None) -> None:
    params = inspect.signature(cls).parameters
    accepted = [p for p in params if not p.startswith("_")]
    required = [p for p, v in params.items() if v.default is inspect.Parameter.empty]
    given = [k for k in table if k != skip]
    what = f"{where} ({table[skip]})" if skip else where
    for key in given:
        if key not in accepted:
            raise SceneFileError(source, f"{where}.{key}", f"unknown key; {what} takes {accepted}")
    for key in required:
        if key not in table:
            raise SceneFileError(source, f"{where}.{key}", f"missing; {what} needs {required}")


def _located(source: str, where: str, table: Mapping, build, cls=None, skip=None):
    """Run ``build(table)``; a TypeError/ValueError becomes a SceneFileError at the key its message names."""
    if not isinstance(table, Mapping):
        raise SceneFileError(source, where, f"must be a table of parameters, got {toml_value_safe(table)}")
    if cls is not None:
        _check_keys(source, where, table, cls, skip)
    _check_values(source, where, table)
    try:
        return build(table)
    except (TypeError, ValueError) as exc:
        msg = str(exc)
        # constructors name their parameter first ("mean_gap must be > 0 m, got -1.0")
        key = next((k for k in sorted(table, key=len, reverse=True) if msg.startswith(f"{k} ")), None)
        raise SceneFileError(source, f"{where}.{key}" if key else where, msg) from None


def toml_value_safe(value) -> str:
    try:
        return toml_value(value)
    except TypeError:
        return repr(value)


def _probe(source, data):
    if isinstance(data, Mapping) and "probe" in data:  # a probe other than the sphere names its kind
        _kind(source, "probe", data, "probe", PROBES)
        return _located(source, "probe", data, probe_from_dict, PROBES[data["probe"]], "probe")
    return _located(source, "probe", data, lambda t: _checks.from_mapping(Sphere, t, "probe"), Sphere)


def _fluid(source, data):
    return _located(source, "fluid", data, lambda t: _checks.from_mapping(Fluid, t, "fluid"), Fluid)


def _kind(source, where, data, key, registry):
    if not isinstance(data, Mapping):
        raise SceneFileError(source, where, f"must be a table of parameters, got {toml_value_safe(data)}")
    if key not in data:
        raise SceneFileError(source, f"{where}.{key}", f"missing; one of {sorted(registry)}")
    if not isinstance(data[key], str) or data[key] not in registry:
        raise SceneFileError(source, f"{where}.{key}", f"unknown {key} {data[key]!r}; one of {sorted(registry)}")


def _wall(source, data):
    _kind(source, "wall", data, "wall", WALLS)
    return _located(source, "wall", data, wall_from_dict, WALLS[data["wall"]], "wall")


def _motion(source, data):
    _kind(source, "motion", data, "motion", MOTIONS)
    return _located(source, "motion", data, motion_from_dict, MOTIONS[data["motion"]], "motion")


def _surface_forces(source, data):
    if isinstance(data, Mapping) or not isinstance(data, list):
        raise SceneFileError(source, "surface_forces", "must be an array of tables ([[surface_forces]] blocks), "
                                                       f"got {toml_value_safe(data)}")
    laws = []
    for i, law in enumerate(data):
        where = f"surface_forces[{i}]"
        _kind(source, where, law, "law", SURFACE_FORCES)
        laws.append(_located(source, where, law, surface_force_from_dict, SURFACE_FORCES[law["law"]], "law"))
    return tuple(laws)


def _cantilever(source, data):
    _kind(source, "cantilever", data, "cantilever", CANTILEVERS)
    return _located(source, "cantilever", data, cantilever_from_dict, CANTILEVERS[data["cantilever"]], "cantilever")


def _slip(source, data):
    return _located(source, "slip", data, slip_from_dict, Slip)


#: Scene sections: name -> (builder(source, data) -> component, required). The components are passed to
#: ``Scene`` by name. A new scene component (e.g. ``"cantilever"``) is added here with its builder.
SECTIONS = {
    "probe": (_probe, True),
    "fluid": (_fluid, True),
    "wall": (_wall, True),
    "motion": (_motion, True),
    "surface_forces": (_surface_forces, False),
    "cantilever": (_cantilever, False),
    "slip": (_slip, False),
}
_HEADER = ("schema", "version")


def scene_from_mapping(data: Mapping, source: str = "<mapping>") -> Scene:
    """Build a :class:`Scene` from the schema's mapping (parsed TOML or :meth:`Scene.to_dict` output).

    Raises :class:`SceneFileError` naming ``source`` and the key path. Model
    validity warnings (:class:`~afm_ehd.ModelValidityWarning`) are issued as
    for a scene built in Python.
    """
    if not isinstance(data, Mapping):
        raise SceneFileError(source, "", f"a scene must be a table, got {type(data).__name__}")
    unknown = sorted(set(data) - set(SECTIONS) - set(_HEADER))
    if unknown:
        raise SceneFileError(source, unknown[0], f"unknown section or key; a scene holds {list(SECTIONS)} "
                                                 f"(and the header keys {list(_HEADER)})")
    if "schema" in data and data["schema"] != SCHEMA:
        raise SceneFileError(source, "schema", f"must be {SCHEMA!r}, got {toml_value_safe(data['schema'])}")
    if "version" in data and (isinstance(data["version"], bool) or data["version"] != SCHEMA_VERSION):
        raise SceneFileError(source, "version", f"this afm_ehd reads scene schema version {SCHEMA_VERSION}, got "
                                                f"{toml_value_safe(data['version'])}")
    parts = {}
    for name, (build, required) in SECTIONS.items():
        if name not in data:
            if required:
                raise SceneFileError(source, name, f"missing; a scene needs the sections "
                                                   f"{[k for k, (_, r) in SECTIONS.items() if r]}")
            continue
        parts[name] = build(source, data[name])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")  # let them through, but keep the scene file's name on them
            with warnings.catch_warnings(record=True) as caught:
                scene = Scene(**parts)
    except (TypeError, ValueError) as exc:
        raise SceneFileError(source, "", str(exc)) from None
    for w in caught:
        warnings.warn_explicit(f"{source}: {w.message}", w.category, source, 0)
    return scene


def scene_from_toml(text: str, source: str = "<string>") -> Scene:
    """Parse scene TOML text (see the module docstring for the schema)."""
    return scene_from_mapping(load_toml(text, source, SceneFileError), source)


def read_scene(path) -> Scene:
    """Read a scene file.

    Parameters
    ----------
    path : str or path-like
        A TOML file in the schema of this module.

    Raises
    ------
    FileNotFoundError, IsADirectoryError
        No such file.
    SceneFileError
        Bad TOML, an unknown or missing key, a string where a number belongs,
        or a value outside its range; the message names the file, the key
        path and what is allowed.
    """
    text, name = read_text(path, SceneFileError)
    return scene_from_toml(text, name)


def _table_lines(header: str, table: Mapping, section: str = "") -> list[str]:
    lines = [header] if header else []
    width = max((len(toml_key(k)) for k in table), default=0)
    for key, value in table.items():
        if value is None:
            continue
        entry = f"{toml_key(key):<{width}} = {toml_value(value)}"
        unit = _unit(section, key)
        lines.append(f"{entry:<40} # {unit}" if unit else entry)
    return lines


def scene_to_toml(scene: Scene, comment: str | None = None) -> str:
    """The scene as TOML text in this module's schema; :func:`scene_from_toml` gives back an equal scene."""
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    out = []
    if comment:
        out += [f"# {line}".rstrip() for line in comment.splitlines()]
    out += ["# afm_ehd scene file. SI units (m, Pa, Pa s, Hz, m/s, J, V, K); salt concentration in mol/L.",
            f'schema = "{SCHEMA}"', f"version = {SCHEMA_VERSION}"]
    for name, value in scene.to_dict().items():
        if isinstance(value, Mapping):
            out += [""] + _table_lines(f"[{toml_key(name)}]", value, name)
        elif isinstance(value, list) and all(isinstance(v, Mapping) for v in value):
            for item in value:
                out += [""] + _table_lines(f"[[{toml_key(name)}]]", item)
        else:
            out += [""] + _table_lines("", {name: value})
    return "\n".join(out) + "\n"


def write_scene(scene: Scene, path, *, overwrite: bool = False, comment: str | None = None) -> None:
    """Write ``scene`` to a TOML file (atomically; FileExistsError unless ``overwrite``)."""
    write_text(path, scene_to_toml(scene, comment), overwrite)
