"""Result type, its DataFrame / plot / summary forms, and HDF5 I/O (whole-file and incremental)."""
import math
import os
import subprocess
import sys
import textwrap
from types import MappingProxyType

import h5py
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import afm_ehd
from afm_ehd.defaults import high_frequency_scene, representative_scene
from afm_ehd.io import ResultWriter, read_result, write_result
from afm_ehd.results import Result, SolverStats

COMPONENTS = ("hydrodynamic", "van_der_waals", "double_layer")


def make_stats(**kw):
    base = dict(steps=123, rejected_steps=4, newton_iterations=567, jacobian_evaluations=89,
                wall_time=1.234567890123, regime="two-way", tolerance=1e-6, message="completed")
    base.update(kw)
    return SolverStats(**base)


def make_arrays(n=50, components=COMPONENTS, seed=0):
    """Synthetic but plausible time series (random low bits so exactness is really tested)."""
    rng = np.random.default_rng(seed)
    scene = representative_scene()
    t = np.linspace(0.0, scene.motion.duration, n) + rng.normal(0, 1e-12, n)
    z = scene.motion.apex_height(t)
    w = -1e-9 * (1 + np.cos(2 * np.pi * t)) * (1 + 1e-3 * rng.random(n))
    gap = z - w
    fc = {k: rng.normal(0, 1e-6, n) * (i + 1) for i, k in enumerate(components)}
    pc = {k: rng.normal(0, 1e3, n) * (i + 1) for i, k in enumerate(components)}
    force = sum(fc.values())
    regime = np.where(np.arange(n) < n // 3, "one-way", "two-way")
    return dict(scene=scene, time=t, apex_height=z, gap=gap, deflection=w, force=force,
                force_components=fc, pressure_components=pc, regime=regime)


def make_profiles(m=4, nr=7, seed=1):
    rng = np.random.default_rng(seed)
    return {"time": np.linspace(0, 1, m), "r": np.linspace(0, 1e-5, nr),
            "pressure": rng.normal(size=(m, nr)), "deflection": rng.normal(size=(m, nr)) * 1e-9,
            "gap": rng.random((m, nr)) * 1e-7}


def make_result(n=50, profiles=None, components=COMPONENTS, stats=None, **over):
    kw = make_arrays(n, components)
    kw.update(over)
    return Result(**kw, profiles=profiles, stats=stats or make_stats())


def bits_equal(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_results_equal(a: Result, b: Result, stats=True):
    assert a.scene == b.scene
    for k in ("time", "apex_height", "gap", "deflection", "force"):
        assert bits_equal(getattr(a, k), getattr(b, k)), k
    for field in ("force_components", "pressure_components"):
        da, db = getattr(a, field), getattr(b, field)
        assert list(da) == list(db), field  # order too
        for k in da:
            assert bits_equal(da[k], db[k]), (field, k)
    assert a.regime.dtype == b.regime.dtype and a.regime.tolist() == b.regime.tolist()
    if a.profiles is None:
        assert b.profiles is None
    else:
        assert list(a.profiles) == list(b.profiles)
        for k in a.profiles:
            assert bits_equal(a.profiles[k], b.profiles[k]), ("profiles", k)
    if stats:
        assert a.stats.to_dict() == b.stats.to_dict()


# -- construction -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("field", ["apex_height", "gap", "deflection", "force"])
def test_shape_mismatch_names_the_field(field):
    kw = make_arrays(20)
    kw[field] = kw[field][:-1]
    with pytest.raises(ValueError, match=field):
        Result(**kw, profiles=None, stats=make_stats())


def test_time_must_be_1d_and_components_checked():
    kw = make_arrays(20)
    with pytest.raises(ValueError, match="time"):
        Result(**{**kw, "time": kw["time"].reshape(4, 5)}, profiles=None, stats=make_stats())
    bad = dict(kw["force_components"], van_der_waals=np.zeros(3))
    with pytest.raises(ValueError, match=r"force_components\['van_der_waals'\]"):
        Result(**{**kw, "force_components": bad}, profiles=None, stats=make_stats())
    missing = {k: v for k, v in kw["pressure_components"].items() if k != "double_layer"}
    with pytest.raises(ValueError, match="pressure_components.*double_layer"):
        Result(**{**kw, "pressure_components": missing}, profiles=None, stats=make_stats())
    with pytest.raises(ValueError, match="regime"):
        Result(**{**kw, "regime": kw["regime"][:5]}, profiles=None, stats=make_stats())
    with pytest.raises(ValueError, match="regime"):
        Result(**{**kw, "regime": ["sideways"] * 20}, profiles=None, stats=make_stats())


def test_profile_shapes_checked():
    p = make_profiles()
    p["gap"] = p["gap"][:, :-1]
    with pytest.raises(ValueError, match=r"profiles\['gap'\]"):
        make_result(profiles=p)
    p = make_profiles()
    del p["r"]
    with pytest.raises(ValueError, match="profiles"):
        make_result(profiles=p)


def test_solver_stats_validated():
    with pytest.raises(ValueError, match="regime"):
        make_stats(regime="three-way")
    with pytest.raises(ValueError, match="steps"):
        make_stats(steps=-1)
    with pytest.raises(ValueError, match="tolerance"):
        make_stats(tolerance=0.0)
    assert make_stats().to_dict()["message"] == "completed"


def test_arrays_are_read_only_copies():
    kw = make_arrays(30)
    r = Result(**kw, profiles=make_profiles(), stats=make_stats())
    kw["time"][0] = -99.0
    kw["force_components"]["hydrodynamic"][0] = -99.0
    assert r.time[0] != -99.0 and r.force_components["hydrodynamic"][0] != -99.0
    arrays = [r.time, r.apex_height, r.gap, r.deflection, r.force, r.regime, r.pressure,
              *r.force_components.values(), *r.pressure_components.values(), *r.profiles.values()]
    for a in arrays:
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0] = 0
    assert isinstance(r.force_components, MappingProxyType)
    with pytest.raises(TypeError):
        r.force_components["extra"] = np.zeros(30)
    with pytest.raises(AttributeError):
        r.time = np.zeros(30)


def test_pressure_is_sum_of_components_and_pressure_order_follows_force():
    kw = make_arrays(25)
    kw["pressure_components"] = dict(reversed(list(kw["pressure_components"].items())))
    r = Result(**kw, profiles=None, stats=make_stats())
    assert list(r.pressure_components) == list(COMPONENTS)
    np.testing.assert_allclose(r.pressure, sum(kw["pressure_components"].values()), rtol=1e-14)


# -- tabular / summary / plot -------------------------------------------------------------------------------------
def test_to_dataframe_columns_values_units_and_scene():
    r = make_result(40)
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == 40
    expected = (["time", "apex_height", "gap", "deflection", "force"] + [f"force_{k}" for k in COMPONENTS]
                + [f"pressure_{k}" for k in COMPONENTS] + ["pressure", "regime"])
    assert list(df.columns) == expected
    for k in ("time", "apex_height", "gap", "deflection", "force"):
        assert bits_equal(df[k].to_numpy(), getattr(r, k))
    for k in COMPONENTS:
        assert bits_equal(df[f"force_{k}"].to_numpy(), r.force_components[k])
        assert bits_equal(df[f"pressure_{k}"].to_numpy(), r.pressure_components[k])
    assert bits_equal(df["pressure"].to_numpy(), r.pressure)
    assert df["regime"].tolist() == r.regime.tolist()
    units = df.attrs["units"]
    assert set(units) == set(df.columns)
    assert units["time"] == "s" and units["gap"] == "m" and units["force_double_layer"] == "N"
    assert units["pressure_hydrodynamic"] == "Pa" and units["pressure"] == "Pa"
    assert afm_ehd.Scene.from_dict(df.attrs["scene"]) == r.scene
    df.loc[0, "time"] = -1.0  # the frame is the user's to modify
    assert r.time[0] != -1.0


def test_to_dataframe_hydrodynamic_only():
    r = make_result(15, components=("hydrodynamic",), scene=high_frequency_scene())
    df = r.to_dataframe()
    assert list(df.columns) == ["time", "apex_height", "gap", "deflection", "force", "force_hydrodynamic",
                                "pressure_hydrodynamic", "pressure", "regime"]
    assert bits_equal(df["pressure"].to_numpy(), df["pressure_hydrodynamic"].to_numpy())


def test_summary_and_str():
    kw = make_arrays(60)
    kw["force"] = np.linspace(-2e-6, 5e-6, 60)
    r = Result(**kw, profiles=None, stats=make_stats())
    s = r.summary()
    assert s["regime"] == "two-way" and s["regimes_used"] == ["one-way", "two-way"]
    assert s["peak_repulsive_force"] == 5e-6 and s["peak_attractive_force"] == -2e-6
    assert s["peak_abs_deflection"] == np.max(np.abs(kw["deflection"]))
    assert s["min_gap"] == np.min(kw["gap"]) and s["steps"] == 123 and s["wall_time"] == 1.234567890123
    text = str(r)
    assert len(text.splitlines()) >= 5
    for word in ("two-way", "repulsive", "attractive", "deflection", "min gap", "123", "wall time"):
        assert word in text
    assert "Result(" in repr(r) and len(repr(r)) < 300


def test_plot_returns_four_panel_figure_and_saves_png(tmp_path):
    r = make_result(80)
    path = tmp_path / "result.png"
    fig = r.plot(path)
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    a, b, c, d = fig.axes
    labels = [line.get_label() for line in a.lines]
    assert "total" in labels and all(k.replace("_", " ") in labels for k in COMPONENTS)
    total = a.lines[labels.index("total")].get_ydata()
    scale = total / r.pressure  # plotted in SI-prefixed units
    assert np.allclose(scale, scale[0])
    assert "omega" in a.get_xlabel() and "[" in a.get_ylabel() and "Pa" in a.get_ylabel()
    assert "gap" in c.get_xlabel() and "N]" in c.get_ylabel()
    assert "s]" in d.get_xlabel()
    assert isinstance(make_result(10, components=("hydrodynamic",)).plot(), Figure)


# -- HDF5 ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("profiles", [None, make_profiles()], ids=["no-profiles", "profiles"])
def test_hdf5_round_trip_is_exact(tmp_path, profiles):
    r = make_result(73, profiles=profiles)
    path = tmp_path / "r.h5"
    write_result(r, path)
    back = read_result(path)
    assert_results_equal(r, back)
    with h5py.File(path, "r") as f:
        assert f.attrs["afm_ehd_version"] == afm_ehd.__version__
        assert int(f.attrs["format_version"]) >= 1
        assert isinstance(f.attrs["scene"], str)
        # format 2: fixed-length ASCII regimes, so the chunk checksums cover them (a heap would not be)
        assert f["regime"].dtype == np.dtype("S7")
        assert all(f[k].fletcher32 for k in ("time", "force", "regime"))
    assert back.stats == r.stats  # equal after the round trip (issue 17 item 12)


def test_hdf5_round_trip_keeps_unusual_component_order_and_regimes(tmp_path):
    comps = ("zeta", "hydrodynamic", "alpha")
    r = make_result(9, components=comps, regime=["rigid", "one-way", "two-way"] * 3,
                    stats=make_stats(regime="rigid", message="stopped: gap closed", wall_time=float("nan")))
    write_result(r, tmp_path / "o.h5")
    back = read_result(tmp_path / "o.h5")
    assert list(back.force_components) == list(comps) == list(back.pressure_components)
    assert_results_equal(r, back, stats=False)
    assert back.stats.message == "stopped: gap closed" and math.isnan(back.stats.wall_time)


def test_hdf5_round_trip_empty_profiles_and_ramp_scene(tmp_path):
    scene = afm_ehd.Scene(afm_ehd.Sphere(1e-3), afm_ehd.Fluid(1e-3), afm_ehd.RigidWall(),
                          afm_ehd.Approach(100e-9, 5e-9, 1e-6))
    p = make_profiles(m=0, nr=5)
    r = make_result(12, scene=scene, components=("hydrodynamic",), regime="rigid", profiles=p,
                    stats=make_stats(regime="rigid"))
    write_result(r, tmp_path / "e.h5")
    assert_results_equal(r, read_result(tmp_path / "e.h5"))


def test_no_overwrite_without_permission(tmp_path):
    r = make_result(5)
    path = tmp_path / "x.h5"
    write_result(r, path)
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write_result(r, path)
    with pytest.raises(FileExistsError):
        ResultWriter(path, r.scene, COMPONENTS)
    assert path.read_bytes() == before
    r2 = make_result(7)
    write_result(r2, path, overwrite=True)
    assert_results_equal(r2, read_result(path))


def test_incremental_writer_three_chunks(tmp_path):
    full = make_result(90, profiles=make_profiles(m=3, nr=6))
    path = tmp_path / "inc.h5"
    with ResultWriter(path, full.scene, COMPONENTS, chunk=16, profile_radii=full.profiles["r"]) as w:
        for sl in (slice(0, 10), slice(10, 55), slice(55, 90)):
            w.append(full.time[sl], full.apex_height[sl], full.gap[sl], full.deflection[sl], full.force[sl],
                     {k: v[sl] for k, v in full.force_components.items()},
                     {k: v[sl] for k, v in reversed(full.pressure_components.items())},  # any key order
                     full.regime[sl])
            assert w.n_samples == sl.stop
        p = full.profiles
        w.append_profile(p["time"][0], p["pressure"][0], p["deflection"][0], p["gap"][0])
        w.append_profile(p["time"][1:], p["pressure"][1:], p["deflection"][1:], p["gap"][1:])
        w.close(full.stats)
    assert w.closed
    assert_results_equal(full, read_result(path))


def test_writer_rejects_bad_input_without_writing(tmp_path):
    scene = representative_scene()
    path = tmp_path / "bad.h5"
    with pytest.raises(ValueError, match="component_names"):
        ResultWriter(path, scene, ["hydrodynamic", "hydrodynamic"])
    with pytest.raises(ValueError, match="chunk"):
        ResultWriter(path, scene, ["hydrodynamic"], chunk=0)
    with pytest.raises(TypeError, match="scene"):
        ResultWriter(path, "not a scene", ["hydrodynamic"])
    assert not path.exists()
    bad = make_result(5, profiles=None)
    object.__setattr__(bad, "stats", "not stats")  # sabotage after validation: write must clean up
    with pytest.raises(TypeError):
        write_result(bad, path)
    assert not path.exists()

    w = ResultWriter(path, scene, ["hydrodynamic"])
    t = np.arange(4.0)
    ok = dict(time=t, apex_height=t, gap=t, deflection=t, force=t, force_components={"hydrodynamic": t},
              pressure_components={"hydrodynamic": t}, regime="one-way")
    w.append(**ok)
    for change, match in (({"gap": t[:3]}, "gap"), ({"force_components": {"vdw": t}}, "force_components"),
                          ({"regime": ["one-way"] * 3}, "regime"), ({"regime": "bent"}, "regime")):
        with pytest.raises(ValueError, match=match):
            w.append(**{**ok, **change})
    with pytest.raises(ValueError, match="profile"):
        w.append_profile(0.0, t, t, t)
    assert w.n_samples == 4
    w.close(make_stats())
    with pytest.raises(ValueError, match="closed"):
        w.append(**ok)
    back = read_result(path)
    assert bits_equal(back.time, t) and back.regime.tolist() == ["one-way"] * 4


def test_unclosed_writer_in_process(tmp_path):
    full = make_result(30)
    path = tmp_path / "open.h5"
    w = ResultWriter(path, full.scene, COMPONENTS, chunk=8)
    for sl in (slice(0, 12), slice(12, 20)):
        w.append(full.time[sl], full.apex_height[sl], full.gap[sl], full.deflection[sl], full.force[sl],
                 {k: v[sl] for k, v in full.force_components.items()},
                 {k: v[sl] for k, v in full.pressure_components.items()}, full.regime[sl])
    with pytest.raises(ValueError, match="incomplete") as info:
        read_result(path)
    assert "allow_incomplete=True" in str(info.value)
    part = read_result(path, allow_incomplete=True)
    assert bits_equal(part.time, full.time[:20]) and part.regime.tolist() == full.regime[:20].tolist()
    assert part.stats.message == "incomplete"
    w.__exit__(None, None, None)  # leaving a with-block without close(stats): still incomplete
    with pytest.raises(ValueError, match="incomplete"):
        read_result(path)


CRASHING_CHILD = textwrap.dedent("""
    import os, sys
    import numpy as np
    from afm_ehd.defaults import representative_scene
    from afm_ehd.io import ResultWriter
    w = ResultWriter(sys.argv[1], representative_scene(), ["hydrodynamic", "double_layer"], chunk=4,
                     profile_radii=np.linspace(0, 1e-5, 3))
    w.append_profile(1.0, np.ones(3), np.zeros(3), np.full(3, 2.0))
    for i in range(2):
        t = np.arange(5.0) + 5 * i
        w.append(t, t * 2, t * 3, -t, t * 4, {"hydrodynamic": t, "double_layer": -t},
                 {"hydrodynamic": t * 10, "double_layer": -t * 10}, "two-way")
    os._exit(3)  # die without closing anything
""")


def test_crashed_writer_leaves_readable_file(tmp_path):
    path = tmp_path / "crash.h5"
    proc = subprocess.run([sys.executable, "-c", CRASHING_CHILD, str(path)], capture_output=True, text=True,
                          timeout=120, cwd=os.path.dirname(os.path.dirname(afm_ehd.__file__)))
    assert proc.returncode == 3, proc.stderr
    with pytest.raises(ValueError, match="incomplete"):
        read_result(path)
    part = read_result(path, allow_incomplete=True)
    t = np.arange(10.0)
    assert bits_equal(part.time, t) and bits_equal(part.gap, 3 * t)
    assert bits_equal(part.pressure_components["double_layer"], -10 * t)
    assert list(part.force_components) == ["hydrodynamic", "double_layer"]
    assert part.regime.tolist() == ["two-way"] * 10
    assert part.profiles["time"].tolist() == [1.0] and part.profiles["gap"].tolist() == [[2.0] * 3]
    assert part.stats.message == "incomplete" and part.stats.regime == "two-way"
    assert part.scene == representative_scene()


def test_read_rejects_foreign_hdf5(tmp_path):
    path = tmp_path / "foreign.h5"
    with h5py.File(path, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(ValueError, match="not an afm_ehd result"):
        read_result(path)
