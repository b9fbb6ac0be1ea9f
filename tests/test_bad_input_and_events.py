"""Regression tests from a review: silent wrong answers, hangs and unclear errors."""
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.numerics import RadialGrid

P, F = ae.Sphere(10e-6), ae.Fluid(0.1)


def osc_scene(wall, forces=()):
    return ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), wall, ae.Oscillation(5e-8, 4.5e-8, 1.0), forces)


def test_two_laws_of_one_type_are_rejected():
    vdw = ae.VanDerWaals(1e-20)
    with pytest.raises(ValueError, match="surface_forces holds two van_der_waals"):
        osc_scene(ae.RigidWall(), (vdw, vdw))
    with pytest.raises(ValueError, match="surface_forces holds two"):
        ae.linear_response(P, F, ae.RigidWall(), [1e-8], [100.0], surface_forces=[vdw, vdw])


@pytest.mark.parametrize("forces, exc", [(None, TypeError), ([1.0], TypeError), ("vdw", TypeError)])
def test_linear_response_checks_surface_forces(forces, exc):
    with pytest.raises(exc, match="surface_forces"):
        ae.linear_response(P, F, ae.RigidWall(), [1e-8], [100.0], surface_forces=forces)


def test_single_law_is_accepted_like_a_scene_does():
    df = ae.linear_response(P, F, ae.RigidWall(), [1e-8], [100.0], surface_forces=ae.VanDerWaals(1e-20))
    assert df.G_storage.iloc[0] < 0


def test_forced_one_way_coupling_cannot_return_a_closed_gap():
    with pytest.raises(ae.GapClosedError) as info:
        ae.simulate(osc_scene(ae.ElasticHalfSpace(1e4, 0.45)), coupling="one-way", preset="fast")
    assert info.value.time > 0 and info.value.partial is not None


def test_small_gap_double_layer_has_no_sphere_force():
    law = ae.DoubleLayerSmallGap(0.01)
    with pytest.raises(ValueError, match="no finite force"):
        ae.linear_response(P, F, ae.RigidWall(), [1e-8], [100.0], surface_forces=[law])
    with pytest.raises(ValueError, match="no finite force"):
        ae.simulate(osc_scene(ae.RigidWall(), (law,)))


@pytest.mark.parametrize("E", [1e7, 1e6])
def test_recession_on_a_soft_wall_starts(E):
    sc = ae.Scene(ae.Sphere(1e-3), ae.Fluid(1e-3), ae.ElasticHalfSpace(E, 0.45), ae.Recession(1e-8, 1e-7, 1e-6))
    # the wall is too soft for a quasi-steady start: the run starts from rest and says so
    with warnings.catch_warnings(), pytest.warns(ae.AccuracyWarning, match="no quasi-steady state .* from rest"):
        warnings.simplefilter("ignore", ae.ModelValidityWarning)
        res = ae.simulate(sc, preset="fast", samples=20)
    assert res.stats.message == "completed" and np.all(res.gap > 0) and res.force[1:].max() < 0


def test_non_finite_magnitudes_end_with_an_exception_not_nan():
    # caught where the scene is built (its Reynolds coefficient h^3 / 12 mu underflows), naming the input,
    # instead of as non-finite values inside simulate
    sc = osc_scene(ae.RigidWall())
    with pytest.warns(ae.UnitWarning, match="viscosity = 1e\\+300"):
        fluid = ae.Fluid(1e300)
    with pytest.raises(ValueError, match="viscosity = 1e\\+300"):
        ae.Scene(sc.probe, fluid, sc.wall, sc.motion)


def test_step_limit_applies_to_rigid_runs_too():
    with pytest.raises(ae.ConvergenceError, match="max_steps"):
        ae.simulate(osc_scene(ae.RigidWall()), max_steps=3)


@pytest.mark.parametrize("kwargs, word", [
    (dict(growth=0.5), "growth"), (dict(growth=-1.0), "growth"), (dict(core=0.0), "core"),
    (dict(core_panel=1e-9), "panels"), (dict(core_panel=-1.0), "core_panel"), (dict(grading_levels=-1), "grading"),
])
def test_stretched_grid_options_are_checked(kwargs, word):
    with pytest.raises(ValueError, match=word):
        RadialGrid.stretched(1.0, 10.0, **kwargs)


@pytest.mark.parametrize("edges, order", [([0, np.nan], 8), ([0, np.inf], 8), ([0, 1], 2.7), ([0, 1], "5"), ([0, 1], 1)])
def test_grid_rejects_non_finite_edges_and_bad_order(edges, order):
    with pytest.raises(ValueError, match="edges|order"):
        RadialGrid(edges, order=order)


def test_scalar_profile_time_and_breakpoint_are_accepted():
    res = ae.simulate(osc_scene(ae.ElasticHalfSpace(1e9, 0.45)), profile_times=0.5, samples=20)
    assert res.profiles["time"].tolist() == [0.5]
    w = ae.ElasticHalfSpace(1e6, 0.3).deflection(lambda r: np.where(r < 1e-6, 1.0, 0.0), [0.0], breakpoints=1e-6)
    assert w[0] > 0


def test_characteristic_distance_of_a_rigid_wall_is_explained():
    with pytest.raises(ValueError, match="rigid"):
        ae.characteristic_distance(P, F, ae.RigidWall(), 1e3)


def test_master_curves_checks_the_characteristic_distance():
    df = ae.linear_response(P, F, ae.RigidWall(), [1e-8], [100.0])
    with pytest.raises(ValueError, match="characteristic"):
        ae.master_curves(df, 0.0)


def test_linear_response_warns_outside_lubrication():
    with pytest.warns(ae.ModelValidityWarning, match="lubrication") as rec:
        ae.linear_response(P, F, ae.RigidWall(), [5e-6], [100.0])
    assert rec[0].filename == __file__  # points at the caller's line, not at afm_ehd (it named linear_response's)


def test_off_axis_pressure_estimate_warns():
    hs = ae.ElasticHalfSpace(1e6, 0.45)
    with pytest.warns(ae.ModelValidityWarning, match="off the axis"):
        hs.deflection(lambda r: 1e4 * np.exp(-((r - 10e-6) / 0.5e-6) ** 2), [0.0])


def test_extreme_debye_length_is_rejected():
    with pytest.raises(ValueError, match="debye_length"), pytest.warns(ae.UnitWarning, match="debye_length"):
        ae.DoubleLayer(0.1, debye_length=1e-300)


def test_read_result_on_foreign_files(tmp_path):
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5")
    with pytest.raises(ValueError, match="not a readable HDF5"):
        ae.read_result(text)
    with pytest.raises(FileNotFoundError):
        ae.read_result(tmp_path / "missing.h5")


def test_layer_deflection_far_from_the_load_fails_clearly_not_by_exhausting_memory():
    p = lambda r: 1e4 / (1 + (r / 3e-6) ** 2) ** 2
    with pytest.raises(ValueError, match="wavenumber points"):
        ae.ElasticLayer(1e6, 0.45, 1e-6).deflection(p, [1e3])
