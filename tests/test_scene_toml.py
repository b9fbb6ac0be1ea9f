"""Scene and fit-parameter TOML files: exact round trips, the result files' layout, located errors."""
import json
import math
import tomllib
import warnings
from pathlib import Path

import h5py
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import afm_ehd as ae
from afm_ehd.io.parameter_toml import (FitParameter, ParameterFileError, from_lmfit, parameters_from_toml,
                                       parameters_to_toml, read_parameters, to_lmfit, write_parameters)
from afm_ehd.io.scene_toml import (SceneFileError, read_scene, scene_from_mapping, scene_from_toml, scene_to_toml,
                                   write_scene)

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "example_data" / "scenes").glob("*.toml"))


def logs(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0 ** x)


walls = st.one_of(
    st.just(ae.RigidWall()),
    st.builds(ae.ElasticHalfSpace, logs(1e3, 1e11), st.floats(-0.9, 0.5)),
    st.builds(ae.ElasticLayer, logs(1e3, 1e11), st.floats(-0.9, 0.5), logs(1e-8, 1e-3)),
)


@st.composite
def motions(draw):
    kind = draw(st.sampled_from(["oscillation", "approach", "recession"]))
    gap = draw(logs(1e-9, 1e-6))
    if kind == "oscillation":
        return ae.Oscillation(gap, gap * draw(st.floats(0.01, 0.95)), draw(logs(1e-2, 1e4)),
                              cycles=draw(st.sampled_from([1.0, 2.5, 20.0])))
    other = gap * draw(st.floats(1.5, 20.0))
    speed = draw(logs(1e-9, 1e-3))
    return ae.Approach(other, gap, speed) if kind == "approach" else ae.Recession(gap, other, speed)


@st.composite
def force_laws(draw):
    laws = []
    if draw(st.booleans()):
        with warnings.catch_warnings():  # any legal float round-trips, a subnormal Hamaker constant too (UnitWarning)
            warnings.simplefilter("ignore", ae.UnitWarning)
            laws.append(ae.VanDerWaals(draw(st.floats(-1e-19, 1e-19).filter(lambda a: a != 0))))
    choice = draw(st.sampled_from(["none", "concentration", "debye", "small_gap"]))
    pot = draw(st.one_of(st.floats(-0.3, 0.3), st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))))
    if choice == "concentration":
        laws.append(ae.DoubleLayer(pot, concentration=draw(logs(1e-5, 1.0)), temperature=draw(st.floats(270, 370))))
    elif choice == "debye":
        laws.append(ae.DoubleLayer(pot, debye_length=draw(logs(1e-9, 1e-7)),
                                   relative_permittivity=draw(st.floats(2, 100))))
    elif choice == "small_gap":
        laws.append(ae.DoubleLayerSmallGap(draw(logs(1e-4, 1.0))))
    return tuple(laws)


@st.composite
def scenes(draw):
    parts = (ae.Sphere(draw(logs(1e-6, 1e-2))), ae.Fluid(draw(logs(1e-4, 1.0)), draw(st.floats(500, 2000))),
             draw(walls), draw(motions()), draw(force_laws()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return ae.Scene(*parts)
        except ValueError:  # magnitudes the scene refuses (outside double precision): not a valid scene
            assume(False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_scene_toml_scene_is_equal(scene):
    text = scene_to_toml(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = scene_from_toml(text)
    assert back == scene
    assert back.to_dict() == scene.to_dict()
    assert scene_to_toml(back) == text  # and the text is stable


def test_toml_layout_is_the_result_files_layout(tmp_path):
    """A result file's stored scene and the TOML file are the same mapping (one schema)."""
    scene = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 10e-9, 10.0),
                     (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=10e-9)))
    ae.simulate(scene, samples=20, output=tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        stored = json.loads(f.attrs["scene"])
    parsed = tomllib.loads(scene_to_toml(scene))
    assert parsed.pop("schema") == "afm_ehd.scene" and parsed.pop("version") == 1
    assert parsed == stored
    assert scene_from_mapping(stored) == scene == ae.read_result(tmp_path / "run.h5").scene


def test_write_and_read_file(tmp_path):
    scene = read_scene(SCENES[0])
    write_scene(scene, tmp_path / "s.toml", comment="a test\nof two lines")
    assert read_scene(tmp_path / "s.toml") == scene
    assert (tmp_path / "s.toml").read_text().startswith("# a test\n# of two lines\n")
    with pytest.raises(FileExistsError):
        write_scene(scene, tmp_path / "s.toml")
    write_scene(scene, tmp_path / "s.toml", overwrite=True)
    with pytest.raises(FileNotFoundError, match="nothere"):
        read_scene(tmp_path / "nothere.toml")
    with pytest.raises(IsADirectoryError):
        read_scene(tmp_path)
    assert not list(tmp_path.glob("*.partial*"))


def test_cantilever_and_measured_motion_round_trip(tmp_path):
    import numpy as np
    t = np.linspace(0.0, 1.0, 40)
    scene = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.ElasticHalfSpace(1e6, 0.45),
                     ae.MeasuredMotion(t, 50e-9 - 30e-9 * np.sin(np.pi * t)), (ae.VanDerWaals(1e-20),),
                     cantilever=ae.Cantilever(0.1, offset=1e-9))
    write_scene(scene, tmp_path / "c.toml")
    text = (tmp_path / "c.toml").read_text()
    assert "[cantilever]" in text and "spring_constant = 0.1" in text.replace("  ", " ")
    assert read_scene(tmp_path / "c.toml") == scene
    bad = text.replace('cantilever      = "linear"', 'cantilever = "nonlinear"').replace(
        'cantilever = "linear"', 'cantilever = "nonlinear"')
    with pytest.raises(SceneFileError) as info:
        scene_from_toml(bad, "c.toml")
    assert info.value.key == "cantilever.cantilever" and "one of ['linear']" in str(info.value)
    with pytest.raises(SceneFileError) as info:
        scene_from_toml(text.replace("spring_constant", "spring"), "c.toml")
    assert info.value.key.startswith("cantilever.spring")


REPRESENTATIVE = (ROOT / "example_data" / "scenes" / "representative.toml").read_text()


@pytest.mark.parametrize("old, new, key, says", [
    ("mean_gap  = 5e-08", 'mean_gap = "50 nm"', "motion.mean_gap", "write mean_gap = 5e-08"),
    ("concentration         = 0.001", 'concentration = "1 mM"', "surface_forces[1].concentration",
     "write concentration = 0.001"),
    ("potential             = [0.1, 0.1]", 'potential = ["100 mV", 0.1]', "surface_forces[1].potential", "in V"),
    ("radius = 0.001", "radius = -0.001", "probe.radius", "must be > 0 m"),
    ("poisson_ratio  = 0.45", "poisson_ratio = 0.7", "wall.poisson_ratio", "(-1, 0.5]"),
    ("amplitude = 4.5e-08", "amplitude = 6e-08", "motion.amplitude", "must be < mean_gap"),
    ("radius = 0.001", "radius = 0.001\nradiuss = 2", "probe.radiuss", "unknown key; probe takes ['radius', 'profile']"),
    ('wall           = "elastic_layer"', 'wall = "soft"', "wall.wall", "one of ['elastic_bilayer', 'elastic_half_space'"),
    ("thickness      = 5e-06", "", "wall.thickness", "missing"),
    ('law     = "van_der_waals"', 'law = "vdw"', "surface_forces[0].law", "one of"),
    ("[fluid]", "[fluids]", "fluids", "unknown section"),
    ("version = 1", "version = 7", "version", "version 1"),
    ("hamaker = 1e-20", "hamaker = true", "surface_forces[0].hamaker", "a number in J"),
])
def test_error_names_file_key_and_range(old, new, key, says):
    assert old in REPRESENTATIVE
    with pytest.raises(SceneFileError) as info:
        scene_from_toml(REPRESENTATIVE.replace(old, new, 1), "scene.toml")
    err = info.value
    assert err.path == "scene.toml" and err.key == key, str(err)
    assert str(err).startswith(f"scene.toml: {key}: ") and says in str(err), str(err)
    assert isinstance(err, ValueError)


def test_bad_toml_syntax_names_line():
    line = REPRESENTATIVE.splitlines().index("[probe]") + 1
    with pytest.raises(SceneFileError, match=rf"scene.toml: not valid TOML: .*line {line},"):
        scene_from_toml(REPRESENTATIVE.replace("[probe]", "[probe"), "scene.toml")


def test_missing_section():
    with pytest.raises(SceneFileError, match="motion: missing"):
        scene_from_toml(REPRESENTATIVE.split("[motion]")[0], "s.toml")


def test_validity_warning_names_the_file():
    text = REPRESENTATIVE.replace("radius = 0.001", "radius = 1e-7")
    with pytest.warns(ae.ModelValidityWarning, match=r"^s.toml: max_gap / radius"):
        scene_from_toml(text, "s.toml")


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_shipped_scene_loads_and_describes(path):
    scene = read_scene(path)
    text = str(scene.describe())
    assert text.startswith("Scene: sphere R =") and "elastic coupling:" in text
    assert scene_to_toml(scene) in path.read_text()  # the file is what the writer writes (after its comment)


def test_shipped_scenes_are_the_papers():
    names = {p.stem for p in SCENES}
    assert {"representative", "high_frequency", "approach_strong_coupling", "recession_strong_coupling",
            "approach_strong_dlvo", "one_way_limit"} <= names
    from afm_ehd.defaults import high_frequency_scene, representative_scene

    assert read_scene(ROOT / "example_data/scenes/representative.toml") == representative_scene()
    assert read_scene(ROOT / "example_data/scenes/high_frequency.toml") == high_frequency_scene()
    # its coupling number (6.6e-3) is << 1 (the paper's one-way criterion) but above the default preset's limit 1e-4:
    # simulate integrates it two-way, and describe says so (issue 32, one coupling threshold)
    assert read_scene(ROOT / "example_data/scenes/one_way_limit.toml").describe().coupling == "two-way"


# -- fit parameters ------------------------------------------------------------------------------------------
PARAMS = """
[parameters.youngs_modulus]
value = 1e6
min = 1e3
max = 1e9

[parameters.poisson_ratio]
value = 0.45
vary = false

[parameters.shear_modulus]
expr = "youngs_modulus / (2 * (1 + poisson_ratio))"
"""


def test_parameters_round_trip_and_lmfit(tmp_path):
    params = parameters_from_toml(PARAMS)
    assert params["youngs_modulus"] == FitParameter("youngs_modulus", 1e6, True, 1e3, 1e9)
    assert params["poisson_ratio"].vary is False and params["shear_modulus"].vary is False
    assert parameters_from_toml(parameters_to_toml(params)) == params
    write_parameters(params, tmp_path / "p.toml")
    assert read_parameters(tmp_path / "p.toml") == params
    lm = to_lmfit(params)
    assert lm["shear_modulus"].value == pytest.approx(1e6 / 2.9, rel=1e-12)
    assert lm["youngs_modulus"].min == 1e3 and not lm["poisson_ratio"].vary
    assert from_lmfit(lm) == {k: (p if p.expr is None else FitParameter(k, None, False, p.min, p.max, p.expr))
                              for k, p in params.items()}


@settings(max_examples=60, deadline=None)
@given(st.floats(-1e30, 1e30), st.floats(0, 1e30), st.booleans())
def test_parameter_round_trip_property(value, width, vary):
    p = FitParameter("x", value, vary, value - width, value + width)
    assert parameters_from_toml(parameters_to_toml([p]))["x"] == p


@pytest.mark.parametrize("old, new, key, says", [
    ("max = 1e9", "max = 1e2", "parameters.youngs_modulus.min", "min must be <= max"),
    ("value = 1e6", "value = 1e10", "parameters.youngs_modulus.value", "must lie in [min, max]"),
    ("value = 1e6", 'value = "1 MPa"', "parameters.youngs_modulus.value", "the string '1 MPa'"),
    ("vary = false", "vary = 0", "parameters.poisson_ratio.vary", "true or false"),
    ("min = 1e3", "minimum = 1e3", "parameters.youngs_modulus.minimum", "allowed: ['value', 'vary'"),
    ("[parameters.poisson_ratio]\nvalue = 0.45", "[parameters.poisson_ratio]", "parameters.poisson_ratio.value",
     "unless the parameter has an expr"),
])
def test_parameter_errors(old, new, key, says):
    assert old in PARAMS
    with pytest.raises(ParameterFileError) as info:
        parameters_from_toml(PARAMS.replace(old, new), "p.toml")
    assert info.value.key == key and says in str(info.value), str(info.value)
    assert str(info.value).startswith(f"p.toml: {key}: ")
