"""Bad input to every public constructor and function (issue 6): a clear TypeError or ValueError.

Each row is (callable, expected exception, fragments the message must contain):
the fragments name the parameter, repeat the bad value and, where it helps,
state what is allowed. Files: missing, foreign, truncated and damaged result
files, and writers that refuse input without leaving anything half-written.

Cases already covered elsewhere (tests/test_scene.py, test_surface_forces.py,
test_result_io.py, test_modulus.py, test_linear_response.py,
test_time_domain.py, test_deflection.py, test_bad_input_and_events.py) are not
repeated here.
"""
import contextlib
import json
import math
import os
import shutil

import h5py
import numpy as np
import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.analysis import (complex_modulus, demodulate, detect_transient, estimate_frequency, fit_harmonics,
                              modulus_table, plot_ellipse, plot_modulus)
from afm_ehd.io import ResultWriter, read_result, write_result
from afm_ehd.numerics import RadialGrid, WallResponse, build_deflection_operator
from afm_ehd.numerics.reynolds import ReynoldsDiscretisation
from afm_ehd.physics import halfspace_compliance, layer_compliance, plane_strain_modulus, shear_modulus
from afm_ehd.physics.surface_forces import surface_force_from_dict
from afm_ehd.results import Result, SolverStats
from afm_ehd.scene.motion import motion_from_dict
from afm_ehd.scene.walls import wall_from_dict
from afm_ehd.cli.main import main
from afm_ehd.solvers import approach_force_first_order, weak_coupling_distance, weak_coupling_storage
from afm_ehd.solvers.static import static_equilibrium

NAN, INF = math.nan, math.inf
P, F = ae.Sphere(10e-6), ae.Fluid(0.1)
HS = ae.ElasticHalfSpace(1e6, 0.45)
LAYER = ae.ElasticLayer(1e6, 0.45, 1e-6)
OSC = ae.Oscillation(1e-8, 1e-9, 1e3)
GRID = RadialGrid.stretched(1e-6, 1e-5, order=4)


def scene(**kw):
    return ae.Scene(**{**dict(probe=P, fluid=F, wall=HS, motion=OSC), **kw})


def stats():
    return SolverStats(1, 0, 1, 1, 0.1, "two-way", 1e-3, "completed")


def result(**kw):
    t = np.linspace(0.0, 1e-3, 5)
    base = dict(scene=scene(), time=t, apex_height=t + 1e-8, gap=t + 1e-8, deflection=0 * t, force=t,
                force_components={"hydrodynamic": t}, pressure_components={"hydrodynamic": t}, regime="two-way",
                profiles=None, stats=stats())
    base.update(kw)
    return Result(**base)


def profiles(**kw):
    base = {"time": [0.0, 1e-3], "r": [0.0, 1e-6], "pressure": np.zeros((2, 2)), "deflection": np.zeros((2, 2)),
            "gap": np.ones((2, 2))}
    base.update(kw)
    return base


def recording(n_cycles=5, spc=40, f=10.0):
    t = np.arange(n_cycles * spc) / (spc * f)
    h = 1e-8 + 1e-9 * np.cos(2 * np.pi * f * t)
    force = 1e-3 * np.sin(2 * np.pi * f * t)  # viscous: F = -c dh/dt
    return t, h, force


T, H, FORCE = recording()
TABLE = pd.DataFrame({"mean_gap": [1e-8], "G_storage": [1.0], "G_loss": [2.0], "G_storage_se": [0.1],
                      "G_loss_se": [0.1], "method": ["lockin"]})

# (id, callable, exception, fragments of the message)
CASES = [
    # -- probe, liquid, walls ------------------------------------------------------------------------
    ("Sphere-radius-inf", lambda: ae.Sphere(INF), ValueError, ["radius", "inf", "finite"]),
    ("Sphere-radius-complex", lambda: ae.Sphere(1e-3 + 0j), TypeError, ["radius", "real number", "complex"]),
    ("Sphere-radius-bool", lambda: ae.Sphere(np.True_), TypeError, ["radius", "real number"]),
    ("Sphere-radius-list", lambda: ae.Sphere([1e-3]), TypeError, ["radius", "list"]),
    ("Sphere-radius-1d-array", lambda: ae.Sphere(np.array([1e-3])), TypeError, ["radius", "ndarray"]),
    ("Fluid-viscosity-None", lambda: ae.Fluid(None), TypeError, ["viscosity", "None"]),
    ("Fluid-viscosity-neg-inf", lambda: ae.Fluid(-INF), ValueError, ["viscosity", "-inf"]),
    ("Fluid-density-nan", lambda: ae.Fluid(1e-3, NAN), ValueError, ["density", "nan"]),
    ("Fluid-density-zero", lambda: ae.Fluid(1e-3, 0.0), ValueError, ["density", "> 0", "0.0"]),
    ("HalfSpace-E-str", lambda: ae.ElasticHalfSpace("1e6", 0.3), TypeError, ["youngs_modulus", "'1e6'"]),
    ("HalfSpace-E-negative", lambda: ae.ElasticHalfSpace(-1e6, 0.3), ValueError, ["youngs_modulus", "> 0", "-1000000.0"]),
    ("HalfSpace-nu-nan", lambda: ae.ElasticHalfSpace(1e6, NAN), ValueError, ["poisson_ratio", "nan"]),
    ("HalfSpace-nu-None", lambda: ae.ElasticHalfSpace(1e6, None), TypeError, ["poisson_ratio", "None"]),
    ("HalfSpace-nu-0.6", lambda: ae.ElasticHalfSpace(1e6, 0.6), ValueError, ["poisson_ratio", "(-1, 0.5]", "0.6"]),
    ("HalfSpace-nu--1.5", lambda: ae.ElasticHalfSpace(1e6, -1.5), ValueError, ["poisson_ratio", "(-1, 0.5]", "-1.5"]),
    ("Layer-nu-1", lambda: ae.ElasticLayer(1e6, 1.0, 1e-6), ValueError, ["poisson_ratio", "(-1, 0.5]", "1.0"]),
    ("Layer-thickness-nan", lambda: ae.ElasticLayer(1e6, 0.3, NAN), ValueError, ["thickness", "nan"]),
    ("Layer-thickness-inf", lambda: ae.ElasticLayer(1e6, 0.3, INF), ValueError, ["thickness", "inf"]),
    ("Layer-thickness-str", lambda: ae.ElasticLayer(1e6, 0.3, "1e-6"), TypeError, ["thickness", "'1e-6'"]),
    ("Layer-E-zero", lambda: ae.ElasticLayer(0.0, 0.3, 1e-6), ValueError, ["youngs_modulus", "> 0", "0.0"]),
    # -- motions ---------------------------------------------------------------------------------------
    ("Oscillation-mean_gap-nan", lambda: ae.Oscillation(NAN, 1e-9, 1.0), ValueError, ["mean_gap", "nan"]),
    ("Oscillation-amplitude-nan", lambda: ae.Oscillation(1e-8, NAN, 1.0), ValueError, ["amplitude", "nan"]),
    ("Oscillation-amplitude-negative", lambda: ae.Oscillation(1e-8, -1e-9, 1.0), ValueError,
     ["amplitude", "> 0", "-1e-09"]),
    ("Oscillation-frequency-inf", lambda: ae.Oscillation(1e-8, 1e-9, INF), ValueError, ["frequency", "inf"]),
    ("Oscillation-frequency-negative", lambda: ae.Oscillation(1e-8, 1e-9, -1.0), ValueError,
     ["frequency", "> 0 Hz", "-1.0"]),
    ("Oscillation-frequency-None", lambda: ae.Oscillation(1e-8, 1e-9, None), TypeError, ["frequency", "None"]),
    ("Oscillation-cycles-inf", lambda: ae.Oscillation(1e-8, 1e-9, 1.0, cycles=INF), ValueError, ["cycles", "inf"]),
    ("Oscillation-cycles-negative", lambda: ae.Oscillation(1e-8, 1e-9, 1.0, cycles=-1), ValueError,
     ["cycles", "> 0", "-1"]),
    ("Oscillation-cycles-str", lambda: ae.Oscillation(1e-8, 1e-9, 1.0, cycles="2"), TypeError, ["cycles", "'2'"]),
    ("Oscillation.from_paper-omega-zero", lambda: ae.Oscillation.from_paper(1e-8, 1e-9, 0.0), ValueError,
     ["omega", "> 0 rad/s", "0.0"]),
    ("Oscillation.from_paper-omega-str", lambda: ae.Oscillation.from_paper(1e-8, 1e-9, "1"), TypeError,
     ["omega", "'1'"]),
    ("Oscillation.from_paper-h0-reaches-wall", lambda: ae.Oscillation.from_paper(1e-8, 1e-8, 1.0), ValueError,
     ["amplitude", "mean_gap", "touch the wall"]),
    ("Approach-start-nan", lambda: ae.Approach(NAN, 1e-9, 1e-6), ValueError, ["start_gap", "nan"]),
    ("Approach-speed-negative", lambda: ae.Approach(1e-8, 1e-9, -1e-6), ValueError, ["speed", "> 0", "-1e-06"]),
    ("Approach-speed-inf", lambda: ae.Approach(1e-8, 1e-9, INF), ValueError, ["speed", "inf"]),
    ("Approach-equal-gaps", lambda: ae.Approach(1e-8, 1e-8, 1e-6), ValueError, ["end_gap", "< start_gap", "1e-08"]),
    ("Recession-equal-gaps", lambda: ae.Recession(1e-8, 1e-8, 1e-6), ValueError, ["end_gap", "> start_gap"]),
    ("Recession-start-zero", lambda: ae.Recession(0.0, 1e-8, 1e-6), ValueError, ["start_gap", "> 0", "0.0"]),
    ("Approach.from_paper-h0-reaches-wall", lambda: ae.Approach.from_paper(1e-8, 2e-8, 1.0), ValueError,
     ["h0", "< D", "2e-08", "touch the wall"]),
    ("Approach.from_paper-D-nan", lambda: ae.Approach.from_paper(NAN, 1e-9, 1.0), ValueError, ["D", "nan"]),
    ("Recession.from_paper-omega-negative", lambda: ae.Recession.from_paper(1e-8, 1e-9, -1.0), ValueError,
     ["omega", "-1.0"]),
    ("apex_height-t-str", lambda: OSC.apex_height("a"), TypeError, ["t", "'a'"]),
    ("apex_height-t-nan", lambda: OSC.apex_height([0.0, NAN]), ValueError, ["t", "finite", "nan"]),
    ("apex_velocity-t-inf", lambda: ae.Approach(2e-8, 1e-8, 1e-6).apex_velocity(INF), ValueError, ["t", "inf"]),
    ("motion_from_dict-None", lambda: motion_from_dict(None), TypeError, ["motion", "mapping", "None"]),
    ("motion_from_dict-unknown", lambda: motion_from_dict({"motion": "spin"}), ValueError,
     ["unknown motion", "'spin'", "oscillation"]),
    ("motion_from_dict-missing-key", lambda: motion_from_dict({"motion": "approach", "start_gap": 1e-8}), ValueError,
     ["approach", "missing", "end_gap", "speed"]),
    ("wall_from_dict-None", lambda: wall_from_dict(None), TypeError, ["wall", "mapping", "None"]),
    ("wall_from_dict-extra-key", lambda: wall_from_dict({"wall": "rigid", "colour": 1}), ValueError,
     ["rigid", "unexpected", "colour"]),
    # -- surface forces ----------------------------------------------------------------------------------
    ("VanDerWaals.pressure-h-str", lambda: ae.VanDerWaals(1e-20).pressure("a"), TypeError, ["gap h", "'a'"]),
    ("VanDerWaals.pressure-h-None", lambda: ae.VanDerWaals(1e-20).pressure(None), TypeError, ["gap h", "None"]),
    ("VanDerWaals.pressure-h-inf", lambda: ae.VanDerWaals(1e-20).pressure(INF), ValueError,
     ["gap h", "finite", "> 0", "inf"]),
    ("VanDerWaals.dpressure_dgap-h-zero", lambda: ae.VanDerWaals(1e-20).dpressure_dgap(0.0), ValueError,
     ["gap h", "> 0", "0.0"]),
    ("VanDerWaals.derjaguin-radius-negative", lambda: ae.VanDerWaals(1e-20).derjaguin_force(1e-9, -1e-6),
     ValueError, ["radius", "> 0", "-1e-06"]),
    ("VanDerWaals.derjaguin-radius-nan", lambda: ae.VanDerWaals(1e-20).derjaguin_force(1e-9, NAN), ValueError,
     ["radius", "nan"]),
    ("VanDerWaals.derjaguin-radius-str", lambda: ae.VanDerWaals(1e-20).derjaguin_force(1e-9, "1"), TypeError,
     ["radius", "'1'"]),
    ("DoubleLayer.derjaguin-gap-negative",
     lambda: ae.DoubleLayer(0.1, concentration=1e-3).derjaguin_force(-1e-9, 1e-6), ValueError,
     ["gap h", "-1e-09"]),
    ("DoubleLayer.derjaguin-radius-zero", lambda: ae.DoubleLayer(0.1, concentration=1e-3).derjaguin_force(1e-9, 0.0),
     ValueError, ["radius", "0.0"]),
    ("DoubleLayer-potential-inf", lambda: ae.DoubleLayer(INF, concentration=1e-3), ValueError, ["potential", "inf"]),
    ("DoubleLayer-potential-pair-nan", lambda: ae.DoubleLayer((0.1, NAN), concentration=1e-3), ValueError,
     ["potential[1] (wall)", "nan"]),
    ("DoubleLayer-potential-None", lambda: ae.DoubleLayer(None, concentration=1e-3), TypeError, ["potential", "None"]),
    ("DoubleLayer-concentration-str", lambda: ae.DoubleLayer(0.1, concentration="1e-3"), TypeError,
     ["concentration", "'1e-3'"]),
    ("DoubleLayer-concentration-overflows", lambda: ae.DoubleLayer(0.1, concentration=1e300), ValueError,
     ["concentration = 1e+300", "contact pressure", "double precision"]),
    ("DoubleLayer-debye_length-zero", lambda: ae.DoubleLayer(0.1, debye_length=0.0), ValueError,
     ["debye_length", "> 0", "0.0"]),
    ("DoubleLayerSmallGap-zero", lambda: ae.DoubleLayerSmallGap(0.0), ValueError, ["surface_charge", "> 0", "0.0"]),
    ("DoubleLayerSmallGap-nan", lambda: ae.DoubleLayerSmallGap(NAN), ValueError, ["surface_charge", "nan"]),
    ("DoubleLayerSmallGap-str", lambda: ae.DoubleLayerSmallGap("a"), TypeError, ["surface_charge", "'a'"]),
    ("DoubleLayerSmallGap-temperature-zero", lambda: ae.DoubleLayerSmallGap(0.01, 0.0), ValueError,
     ["temperature", "> 0 K", "0.0"]),
    ("DoubleLayerSmallGap.derjaguin", lambda: ae.DoubleLayerSmallGap(0.01).derjaguin_force(1e-9, 1e-6), ValueError,
     ["1/h", "no finite Derjaguin"]),
    ("debye_length-zero", lambda: ae.debye_length(0.0), ValueError, ["concentration", "> 0", "0.0"]),
    ("debye_length-nan", lambda: ae.debye_length(NAN), ValueError, ["concentration", "nan"]),
    ("debye_length-list", lambda: ae.debye_length([1e-3]), TypeError, ["concentration", "list"]),
    ("debye_length-temperature-negative", lambda: ae.debye_length(1e-3, -1.0), ValueError,
     ["temperature", "> 0 K", "-1.0"]),
    ("debye_length-permittivity-zero", lambda: ae.debye_length(1e-3, 298.15, 0.0), ValueError,
     ["relative_permittivity", "0.0"]),
    ("surface_force_from_dict-unknown", lambda: surface_force_from_dict({"law": "casimir"}), ValueError,
     ["unknown surface force law", "'casimir'", "van_der_waals"]),
    ("surface_force_from_dict-extra", lambda: surface_force_from_dict({"law": "van_der_waals", "hamaker": 1e-20,
                                                                        "retarded": True}),
     ValueError, ["van_der_waals", "unexpected", "retarded"]),
    # -- elasticity functions ------------------------------------------------------------------------------
    ("halfspace_compliance-E-negative", lambda: halfspace_compliance(1.0, -1.0, 0.3), ValueError,
     ["youngs_modulus", "-1.0"]),
    ("halfspace_compliance-nu-1", lambda: halfspace_compliance(1.0, 1e6, 1.0), ValueError,
     ["poisson_ratio", "(-1, 0.5]", "1.0"]),
    ("halfspace_compliance-k-nan", lambda: halfspace_compliance(NAN, 1e6, 0.3), ValueError, ["k", "finite", "nan"]),
    ("halfspace_compliance-k-str", lambda: halfspace_compliance("a", 1e6, 0.3), TypeError, ["k", "'a'"]),
    ("layer_compliance-E-zero", lambda: layer_compliance(1.0, 0.0, 0.3, 1e-6), ValueError, ["youngs_modulus", "0.0"]),
    ("layer_compliance-nu-0.7", lambda: layer_compliance(1.0, 1e6, 0.7, 1e-6), ValueError, ["poisson_ratio", "0.7"]),
    ("layer_compliance-thickness-negative", lambda: layer_compliance(1.0, 1e6, 0.3, -1e-6), ValueError,
     ["thickness", "-1e-06"]),
    ("layer_compliance-k-inf", lambda: layer_compliance([0.0, INF], 1e6, 0.3, 1e-6), ValueError, ["k", "inf"]),
    ("plane_strain_modulus-nu-1", lambda: plane_strain_modulus(1e6, 1.0), ValueError, ["poisson_ratio", "1.0"]),
    ("plane_strain_modulus-E-str", lambda: plane_strain_modulus("a", 0.3), TypeError, ["youngs_modulus", "'a'"]),
    ("shear_modulus-nu--1", lambda: shear_modulus(1e6, -1.0), ValueError, ["poisson_ratio", "-1.0"]),
    ("shear_modulus-E-negative", lambda: shear_modulus(-1.0, 0.3), ValueError, ["youngs_modulus", "-1.0"]),
    ("wall.compliance-k-nan", lambda: LAYER.compliance([1.0, NAN]), ValueError, ["k", "nan"]),
    # -- scene: surface-force sequences, extreme magnitudes, dicts ------------------------------------------------
    ("Scene-surface_forces-str", lambda: scene(surface_forces="vdw"), TypeError, ["surface_forces", "'vdw'"]),
    ("Scene-surface_forces-dict", lambda: scene(surface_forces={"hamaker": 1e-20}), TypeError,
     ["surface_forces", "dict"]),
    ("Scene-radius-1e308", lambda: scene(probe=ae.Sphere(1e308)), ValueError,
     ["radius = 1e+308", "double precision"]),
    ("Scene-radius-1e308-rigid", lambda: scene(probe=ae.Sphere(1e308), wall=ae.RigidWall()), ValueError,
     ["radius = 1e+308", "double precision"]),
    ("Scene-radius-1e-300", lambda: scene(probe=ae.Sphere(1e-300)), ValueError, ["radius = 1e-300"]),
    ("Scene-E-1e-300", lambda: scene(wall=ae.ElasticHalfSpace(1e-300, 0.3)), ValueError,
     ["youngs_modulus = 1e-300", "too compliant", "machine epsilon"]),
    ("Scene-E-1e-300-layer", lambda: scene(wall=ae.ElasticLayer(1e-300, 0.3, 1e-6)), ValueError,
     ["youngs_modulus = 1e-300", "thickness = 1e-06", "too compliant"]),
    ("Scene-viscosity-1e300", lambda: scene(fluid=ae.Fluid(1e300)), ValueError, ["viscosity = 1e+300"]),
    ("Scene-gap-1e-300", lambda: scene(motion=ae.Oscillation(1e-300, 1e-301, 1.0)), ValueError,
     ["min gap = 9e-301", "double precision"]),
    ("Scene-frequency-1e300", lambda: scene(motion=ae.Oscillation(1e-8, 1e-9, 1e300)), ValueError,
     ["peak speed", "too compliant"]),
    ("Scene-frequency-1e-320", lambda: scene(motion=ae.Oscillation(1e-8, 1e-9, 1e-320)), ValueError,
     ["duration", "double precision"]),
    ("Scene-hamaker-1e300", lambda: scene(surface_forces=(ae.VanDerWaals(1e300),)), ValueError,
     ["hamaker=1e+300", "pressure", "minimum gap"]),
    ("Scene.from_dict-None", lambda: ae.Scene.from_dict(None), TypeError, ["scene data", "mapping", "NoneType"]),
    ("Scene.from_dict-empty", lambda: ae.Scene.from_dict({}), ValueError, ["scene data", "missing", "probe", "motion"]),
    ("Scene.from_dict-unknown-key", lambda: ae.Scene.from_dict({**scene().to_dict(), "colour": "red"}), ValueError,
     ["unexpected", "colour"]),
    ("Scene.from_dict-probe-extra", lambda: ae.Scene.from_dict({**scene().to_dict(), "probe": {"radius": 1e-5, "x": 1}}),
     ValueError, ["probe", "radius", "unexpected", "'x'"]),
    ("Scene.from_dict-wall-int", lambda: ae.Scene.from_dict({**scene().to_dict(), "wall": 3}), TypeError,
     ["wall", "mapping", "int"]),
    ("Scene.from_dict-laws-int", lambda: ae.Scene.from_dict({**scene().to_dict(), "surface_forces": 5}), TypeError,
     ["surface_forces", "int"]),
    # -- numerics ---------------------------------------------------------------------------------------------------
    ("RadialGrid-edges-str", lambda: RadialGrid("a"), TypeError, ["edges", "'a'"]),
    ("RadialGrid-edges-not-increasing", lambda: RadialGrid([0.0, 2.0, 1.0]), ValueError,
     ["edges", "strictly increasing"]),
    ("RadialGrid-edges-duplicated", lambda: RadialGrid([0.0, 1.0, 1.0]), ValueError, ["edges", "strictly increasing"]),
    ("RadialGrid-edges-empty", lambda: RadialGrid([]), ValueError, ["edges"]),
    ("RadialGrid-kind", lambda: RadialGrid([0.0, 1.0], kind="chebyshev"), ValueError,
     ["kind", "'lobatto' or 'gauss'", "'chebyshev'"]),
    ("RadialGrid-length_scale-str", lambda: RadialGrid([0.0, 1.0], length_scale="a"), TypeError,
     ["length_scale", "'a'"]),
    ("RadialGrid-length_scale-negative", lambda: RadialGrid([0.0, 1.0], length_scale=-1.0), ValueError,
     ["length_scale", "> 0", "-1.0"]),
    ("RadialGrid.stretched-breakpoints-str", lambda: RadialGrid.stretched(1.0, 10.0, breakpoints="a"), TypeError,
     ["breakpoints[0]", "'a'"]),
    ("RadialGrid.stretched-breakpoints-nan", lambda: RadialGrid.stretched(1.0, 10.0, breakpoints=[NAN]), ValueError,
     ["breakpoints[0]", "nan"]),
    ("RadialGrid.stretched-breakpoint-outside", lambda: RadialGrid.stretched(1.0, 10.0, breakpoints=[20.0]),
     ValueError, ["breakpoints", "(0, r_max=10.0)", "20.0"]),
    ("RadialGrid.interpolate-values-length", lambda: GRID.interpolate(np.ones(3), [0.0]), ValueError,
     ["values", "one value per grid node", "(3,)"]),
    ("RadialGrid.interpolate-r-outside", lambda: GRID.interpolate(np.ones(GRID.size), [1.0]), ValueError,
     ["r", "[0, r_max=", "1.0"]),
    ("RadialGrid.interpolate-r-str", lambda: GRID.interpolate(np.ones(GRID.size), "a"), TypeError, ["r", "'a'"]),
    ("RadialGrid.basis_at-panel-negative", lambda: GRID.basis_at(-1, [0.0]), ValueError, ["panel", "-1"]),
    ("RadialGrid.stiffness_matrix-coefficient-shape", lambda: GRID.stiffness_matrix(np.ones(3)), ValueError,
     ["coefficient", "quadrature shape", "(3,)"]),
    ("Reynolds-grid-None", lambda: ReynoldsDiscretisation(None, 1.0), TypeError, ["grid", "RadialGrid", "NoneType"]),
    ("Reynolds-viscosity-negative", lambda: ReynoldsDiscretisation(GRID, -1.0), ValueError,
     ["viscosity", "> 0", "-1.0"]),
    ("Reynolds-gauss-grid", lambda: ReynoldsDiscretisation(RadialGrid([0.0, 1.0], kind="gauss"), 1.0), ValueError,
     ["lobatto"]),
    ("Reynolds.stiffness-gap-length", lambda: ReynoldsDiscretisation(GRID, 1.0).stiffness(np.ones(3)), ValueError,
     ["one per grid node", "(3,)"]),
    ("build_deflection_operator-grid-None", lambda: build_deflection_operator(None, HS.response), TypeError,
     ["grid", "RadialGrid", "NoneType"]),
    ("build_deflection_operator-wall-object", lambda: build_deflection_operator(GRID, HS), TypeError,
     ["WallResponse", "wall.response", "ElasticHalfSpace"]),
    ("build_deflection_operator-targets-empty", lambda: build_deflection_operator(GRID, HS.response, []), ValueError,
     ["targets", "at least one"]),
    ("build_deflection_operator-targets-negative", lambda: build_deflection_operator(GRID, HS.response, [-1.0]),
     ValueError, ["r", ">= 0", "-1.0"]),
    ("build_deflection_operator-targets-str", lambda: build_deflection_operator(GRID, HS.response, "a"), TypeError,
     ["targets", "'a'"]),
    ("WallResponse-compliance-None", lambda: WallResponse(None, 1e6, None), TypeError, ["compliance", "callable"]),
    ("WallResponse-modulus-nan", lambda: WallResponse(HS.compliance, NAN, None), ValueError,
     ["plane_strain_modulus", "nan"]),
    ("WallResponse-thickness-negative", lambda: WallResponse(HS.compliance, 1e6, -1.0), ValueError,
     ["thickness", "-1.0"]),
    ("WallResponse-nu-0.7", lambda: WallResponse(HS.compliance, 1e6, 1e-6, 1e6, 0.7), ValueError,
     ["poisson_ratio", "0.7"]),
    ("DeflectionOperator-call-shape", lambda: HS.deflection_operator(GRID)(np.ones(3)), ValueError,
     ["pressure", f"({GRID.size})", "(3,)"]),
    ("DeflectionOperator.scaled-nan", lambda: HS.deflection_operator(GRID).scaled(NAN), ValueError, ["factor", "nan"]),
    ("DeflectionOperator.scaled-str", lambda: HS.deflection_operator(GRID).scaled("2"), TypeError, ["factor", "'2'"]),
    # -- solvers -----------------------------------------------------------------------------------------------------
    ("approach_force_first_order-gap-zero", lambda: approach_force_first_order(P, F, HS, 0.0, 1e-6), ValueError,
     ["gap", "> 0", "0.0"]),
    ("approach_force_first_order-gap-str", lambda: approach_force_first_order(P, F, HS, "a", 1e-6), TypeError,
     ["gap", "'a'"]),
    ("approach_force_first_order-speed-zero", lambda: approach_force_first_order(P, F, HS, 1e-8, 0.0), ValueError,
     ["speed", "non-zero", "0.0"]),
    ("approach_force_first_order-speed-nan", lambda: approach_force_first_order(P, F, HS, 1e-8, NAN), ValueError,
     ["speed", "nan"]),
    ("approach_force_first_order-probe", lambda: approach_force_first_order(1e-5, F, HS, 1e-8, 1e-6), TypeError,
     ["probe", "Sphere", "float"]),
    ("approach_force_first_order-wall", lambda: approach_force_first_order(P, F, "soft", 1e-8, 1e-6), TypeError,
     ["wall", "str"]),
    ("static_equilibrium-K-shape", lambda: static_equilibrium(np.eye(3), np.ones(4), ()), ValueError,
     ["K", "square", "(3, 3)", "(4,)"]),
    ("static_equilibrium-base_gap-negative", lambda: static_equilibrium(np.eye(2), np.array([1.0, -1.0]), ()),
     ValueError, ["base_gap", "> 0", "-1.0"]),
    ("static_equilibrium-max_iter", lambda: static_equilibrium(np.eye(2), np.ones(2), (), max_iter=0), ValueError,
     ["max_iter", ">= 1", "0"]),
    ("linear_response-gaps-bool", lambda: ae.linear_response(P, F, HS, [True], [1e3]), TypeError, ["gaps", "bool"]),
    ("linear_response-gaps-None", lambda: ae.linear_response(P, F, HS, None, [1e3]), TypeError, ["gaps", "None"]),
    ("linear_response-frequencies-str", lambda: ae.linear_response(P, F, HS, [1e-8], "1kHz"), TypeError,
     ["frequencies", "'1kHz'"]),
    ("linear_response-surface_forces-str", lambda: ae.linear_response(P, F, HS, [1e-8], [1e3], "vdw"), TypeError,
     ["surface_forces", "'vdw'"]),
    # -- results ----------------------------------------------------------------------------------------------------
    ("Result-time-nan", lambda: result(time=[0.0, NAN, 2e-4, 3e-4, 4e-4]), ValueError, ["time[1]", "nan", "finite"]),
    ("Result-time-not-increasing", lambda: result(time=[0.0, 2e-4, 1e-4, 3e-4, 4e-4]), ValueError,
     ["time", "strictly increasing", "time[1] = 0.0002", "time[2] = 0.0001"]),
    ("Result-time-duplicated", lambda: result(time=[0.0, 1e-4, 1e-4, 3e-4, 4e-4]), ValueError,
     ["time", "strictly increasing", "time[2] = 0.0001"]),
    ("Result-time-str", lambda: result(time="abc"), TypeError, ["time", "'abc'"]),
    ("Result-time-None", lambda: result(time=None), TypeError, ["time", "None"]),
    ("Result-gap-inf", lambda: result(gap=[1e-8, INF, 1e-8, 1e-8, 1e-8]), ValueError, ["gap[1]", "inf"]),
    ("Result-force-component-nan", lambda: result(force_components={"hydrodynamic": [0, 0, NAN, 0, 0]}), ValueError,
     ["force_components['hydrodynamic']", "nan"]),
    ("Result-profiles-time-not-increasing", lambda: result(profiles=profiles(time=[1e-3, 0.0])), ValueError,
     ["profiles['time']", "strictly increasing"]),
    ("Result-profiles-r-negative", lambda: result(profiles=profiles(r=[-1e-6, 1e-6])), ValueError,
     ["profiles['r']", ">= 0", "-1e-06"]),
    ("Result-profiles-pressure-nan", lambda: result(profiles=profiles(pressure=[[0.0, NAN], [0.0, 0.0]])), ValueError,
     ["profiles['pressure']", "nan"]),
    ("SolverStats-steps-float", lambda: SolverStats(1.5, 0, 0, 0, 0.1, "rigid", 1e-3), TypeError, ["steps", "1.5"]),
    ("SolverStats-wall_time-str", lambda: SolverStats(1, 0, 0, 0, "a", "rigid", 1e-3), TypeError,
     ["wall_time", "'a'"]),
    ("SolverStats-wall_time-inf", lambda: SolverStats(1, 0, 0, 0, INF, "rigid", 1e-3), ValueError,
     ["wall_time", "inf"]),
    ("SolverStats-regime-list", lambda: SolverStats(1, 0, 0, 0, 0.1, ["rigid"], 1e-3), ValueError,
     ["regime", "['rigid']", "'one-way'"]),
    ("SolverStats-message-int", lambda: SolverStats(1, 0, 0, 0, 0.1, "rigid", 1e-3, 3), TypeError, ["message", "3"]),
    ("SolverStats.from_dict-None", lambda: SolverStats.from_dict(None), TypeError, ["SolverStats", "mapping"]),
    ("SolverStats.from_dict-missing", lambda: SolverStats.from_dict({"steps": 1}), ValueError,
     ["SolverStats", "missing", "rejected_steps"]),
    # -- analysis ---------------------------------------------------------------------------------------------------
    ("complex_modulus-time-bool", lambda: complex_modulus(T > 0.1, H, FORCE, 10.0), TypeError, ["time", "bool"]),
    ("complex_modulus-drift_order-huge", lambda: complex_modulus(T, H, FORCE, 10.0, drift_order=10**6), ValueError,
     ["drift_order = 1000000", f"{T.size} samples"]),
    ("complex_modulus-drive-overflow", lambda: complex_modulus(T, H * 1e300, FORCE, 10.0), ValueError,
     ["drive", "largest magnitude", "rescale"]),
    ("complex_modulus-force-underflow", lambda: complex_modulus(T, H, FORCE * 1e-300, 10.0), ValueError,
     ["force", "largest magnitude", "1e-150"]),
    ("complex_modulus-frequency-bool", lambda: complex_modulus(T, H, FORCE, np.True_), TypeError, ["frequency"]),
    ("fit_harmonics-drift_order-too-high", lambda: fit_harmonics(T, H, 10.0, drift_order=T.size), ValueError,
     ["drift_order", "samples"]),
    ("demodulate-signal-bool", lambda: demodulate(T, H > 1e-8, 10.0), TypeError, ["signal", "bool"]),
    ("estimate_frequency-drift_order-huge", lambda: estimate_frequency(T, H, drift_order=10**6), ValueError,
     ["drift_order = 1000000"]),
    ("detect_transient-drift_order-huge", lambda: detect_transient(T, H, FORCE, 10.0, drift_order=10**6), ValueError,
     ["drift_order = 1000000"]),
    ("modulus_table-key_name-collides", lambda: modulus_table([(T, H, FORCE)], key_name="G_loss", frequency=10.0),
     ValueError, ["key_name = 'G_loss'", "overwrite"]),
    ("plot_modulus-x-not-numeric", lambda: plot_modulus(TABLE, x="method"), TypeError, ["method", "numeric"]),
    ("plot_modulus-ax", lambda: plot_modulus(TABLE, ax="axes"), TypeError, ["ax", "Axes", "str"]),
    ("plot_ellipse-show_fit", lambda: plot_ellipse(T, H, FORCE, frequency=10.0, show_fit="no"), TypeError,
     ["show_fit", "'no'"]),
    ("plot_ellipse-ax", lambda: plot_ellipse(T, H, FORCE, frequency=10.0, ax=3), TypeError, ["ax", "Axes", "int"]),
    # -- files: arguments -------------------------------------------------------------------------------------------
    ("read_result-path-None", lambda: read_result(None), TypeError, ["path", "None"]),
    ("read_result-path-int", lambda: read_result(3), TypeError, ["path", "int"]),
    ("write_result-result-None", lambda: write_result(None, "x.h5"), TypeError, ["result", "Result", "NoneType"]),
    ("write_result-path-None", lambda: write_result(result(), None), TypeError, ["path", "None"]),
    ("ResultWriter-component_names-None", lambda: ResultWriter("x.h5", scene(), None), TypeError,
     ["component_names", "None"]),
    ("ResultWriter-profile_radii-nan", lambda: ResultWriter("x.h5", scene(), ["h"], profile_radii=[NAN]), ValueError,
     ["profile_radii[0]", "nan"]),
    ("ResultWriter-profile_radii-negative", lambda: ResultWriter("x.h5", scene(), ["h"], profile_radii=[-1.0]),
     ValueError, ["profile_radii", ">= 0", "-1.0"]),
    ("ResultWriter-profile_radii-not-increasing",
     lambda: ResultWriter("x.h5", scene(), ["h"], profile_radii=[1.0, 0.0]), ValueError,
     ["profile_radii", "strictly increasing"]),
]


#: rows whose bad value is also a unit slip: the UnitWarnings (each matching this) come first, then the error
UNIT_SLIPS = {
    "DoubleLayer-concentration-overflows": r"concentration = 1e\+300 mol/L",
    "Scene-radius-1e308": r"radius = 1e\+308 m", "Scene-radius-1e308-rigid": r"radius = 1e\+308 m",
    "Scene-radius-1e-300": r"radius = 1e-300 m", "Scene-E-1e-300": r"youngs_modulus = 1e-300 Pa",
    "Scene-E-1e-300-layer": r"youngs_modulus = 1e-300 Pa", "Scene-viscosity-1e300": r"viscosity = 1e\+300 Pa s",
    "Scene-gap-1e-300": r"(mean_gap = 1e-300|amplitude = 1e-301) m", "Scene-frequency-1e300": r"frequency = 1e\+300 Hz",
    "Scene-frequency-1e-320": r"frequency = 9.99989e-321 Hz", "Scene-hamaker-1e300": r"hamaker = 1e\+300 J",
    "linear_response-radius-1e308": r"radius = 1e\+308 m", "linear_response-rigid-radius-1e308": r"radius = 1e\+308 m",
    "linear_response-hamaker-1e300": r"hamaker = 1e\+300 J", "linear_response-radius-1e-300": r"radius = 1e-300 m",
}


def unit_slip(row_id):
    """``pytest.warns(UnitWarning)`` for a row of UNIT_SLIPS, else nothing expected."""
    match = UNIT_SLIPS.get(row_id)
    return contextlib.nullcontext() if match is None else pytest.warns(ae.UnitWarning, match=match)


@pytest.mark.parametrize("row_id, call, exc, fragments", [pytest.param(i, c, e, f, id=i) for i, c, e, f in CASES])
def test_bad_input_raises_a_clear_error(row_id, call, exc, fragments, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the writer rows name relative files: none may appear
    with pytest.raises(exc) as info, unit_slip(row_id):
        call()
    msg = str(info.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"
    assert os.listdir(tmp_path) == []


def test_ids_are_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    assert set(UNIT_SLIPS) <= set(ids) | {c[0] for c in PENDING}


def test_legal_edge_values_are_still_accepted():
    # numpy scalars and 0-d arrays are numbers; nu = 0.5 and nu -> -1 are legal; extreme but representable
    # stiffness reduces to rigid
    assert ae.Sphere(np.array(1e-3)).radius == 1e-3
    assert ae.Sphere(np.float32(2.0 ** -10)).radius == 2.0 ** -10  # ~1 mm, exact in float32
    assert ae.ElasticHalfSpace(np.int64(10**6), -0.999).poisson_ratio == -0.999
    with pytest.warns(ae.UnitWarning, match=r"youngs_modulus = 1e\+300 Pa"):
        assert scene(wall=ae.ElasticHalfSpace(1e300, 0.3)).describe().coupling == "one-way"
    with pytest.warns(ae.UnitWarning, match="thickness = 1e-300 m"):
        assert scene(wall=ae.ElasticLayer(1e6, 0.5, 1e-300)).describe().coupling == "one-way"
    # a layer far thicker than any wavelength is a half-space, also where k L overflows
    np.testing.assert_allclose(layer_compliance([1e6, 1e10], 1e6, 0.3, 1e300),
                               halfspace_compliance([1e6, 1e10], 1e6, 0.3), rtol=1e-14)
    assert np.isfinite(ae.debye_length(1e-320)) and ae.debye_length(1e300) > 0  # no under/overflow inside
    assert complex_modulus(T, H, FORCE, np.array(10.0)).G_loss > 0


# -- files -------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def good_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("files") / "good.h5"
    write_result(result(profiles=profiles()), path)
    return path


def _copy(good, tmp_path, edit):
    path = tmp_path / "damaged.h5"
    shutil.copy(good, path)
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def _truncated(good, tmp_path, fraction):
    path = tmp_path / "truncated.h5"
    data = good.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return path


def _del(key):
    return lambda f: f.__delitem__(key)


def _del_attr(key):
    return lambda f: f.attrs.__delitem__(key)


def _set_attr(key, value):
    return lambda f: f.attrs.__setitem__(key, value)


def _replace(key, data):
    def edit(f):
        del f[key]
        if data is None:
            f.create_group(key)
        else:
            f.create_dataset(key, data=data)
    return edit


FILE_CASES = [
    # (id, make(good, tmp_path) -> path, kwargs, exception, fragments)
    ("missing-file", lambda g, d: d / "nope.h5", {}, FileNotFoundError, ["nope.h5", "does not exist"]),
    ("directory", lambda g, d: d, {}, IsADirectoryError, ["is a directory"]),
    ("empty-file", lambda g, d: (d / "empty.h5").write_bytes(b"") or d / "empty.h5", {}, ValueError,
     ["empty.h5", "not a readable HDF5 file"]),
    ("truncated-half", lambda g, d: _truncated(g, d, 0.5), {}, ValueError, ["truncated.h5", "truncated"]),
    ("truncated-tail", lambda g, d: _truncated(g, d, 0.99), {}, ValueError, ["truncated"]),
    ("missing-dataset", lambda g, d: _copy(g, d, _del("time")), {}, ValueError, ["damaged", "/time is missing"]),
    ("missing-regime", lambda g, d: _copy(g, d, _del("regime")), {}, ValueError, ["damaged", "/regime"]),
    ("missing-group", lambda g, d: _copy(g, d, _del("force_components")), {}, ValueError,
     ["damaged", "force_components"]),
    ("missing-component", lambda g, d: _copy(g, d, _del("pressure_components/hydrodynamic")), {}, ValueError,
     ["damaged", "/pressure_components/hydrodynamic is missing"]),
    ("missing-profile-dataset", lambda g, d: _copy(g, d, _del("profiles/gap")), {}, ValueError,
     ["damaged", "/profiles/gap"]),
    ("dataset-is-group", lambda g, d: _copy(g, d, _replace("time", None)), {}, ValueError,
     ["damaged", "/time is a Group"]),
    ("dataset-2d", lambda g, d: _copy(g, d, _replace("gap", np.zeros((5, 2)))), {}, ValueError,
     ["damaged", "/gap must be 1-D"]),
    ("dataset-strings", lambda g, d: _copy(g, d, _replace("force", np.array([b"a"] * 5))), {}, ValueError,
     ["damaged", "force"]),
    ("missing-scene", lambda g, d: _copy(g, d, _del_attr("scene")), {}, ValueError, ["damaged", "scene"]),
    ("scene-not-json", lambda g, d: _copy(g, d, _set_attr("scene", "{")), {}, ValueError,
     ["damaged", "JSONDecodeError"]),
    ("scene-invalid", lambda g, d: _copy(g, d, _set_attr("scene", json.dumps({**scene().to_dict(),
                                                                              "probe": {"radius": -1.0}}))),
     {}, ValueError, ["damaged", "radius must be > 0 m, got -1.0"]),
    ("version-missing", lambda g, d: _copy(g, d, _del_attr("format_version")), {}, ValueError,
     ["damaged", "format_version"]),
    ("version-str", lambda g, d: _copy(g, d, _set_attr("format_version", "x")), {}, ValueError,
     ["damaged", "format_version = 'x'"]),
    ("version-newer", lambda g, d: _copy(g, d, _set_attr("format_version", 99)), {}, ValueError,
     ["format version 99", "upgrade afm_ehd"]),
    ("complete-missing", lambda g, d: _copy(g, d, _del_attr("complete")), {}, ValueError, ["damaged", "complete"]),
    ("stats-missing", lambda g, d: _copy(g, d, _del_attr("stats")), {}, ValueError, ["damaged", "stats"]),
    ("stats-invalid", lambda g, d: _copy(g, d, _set_attr("stats", json.dumps({"steps": -1}))), {}, ValueError,
     ["damaged", "SolverStats", "missing"]),
    ("n_samples-too-large", lambda g, d: _copy(g, d, _set_attr("n_samples", 99)), {}, ValueError,
     ["damaged", "n_samples = 99", "5 samples stored"]),
    ("n_samples-negative", lambda g, d: _copy(g, d, _set_attr("n_samples", -1)), {}, ValueError,
     ["damaged", "n_samples = -1"]),
    ("n_profiles-too-large", lambda g, d: _copy(g, d, lambda f: f["profiles"].attrs.__setitem__("n_profiles", 7)),
     {}, ValueError, ["damaged", "n_profiles = 7"]),
    ("component_names-not-names", lambda g, d: _copy(g, d, _set_attr("component_names", "[1]")), {}, ValueError,
     ["damaged", "component_names"]),
    ("regime-unknown", lambda g, d: _copy(g, d, lambda f: f["regime"].__setitem__(0, "bent")), {}, ValueError,
     ["damaged", "regime", "'bent'"]),
    ("time-not-increasing", lambda g, d: _copy(g, d, lambda f: f["time"].__setitem__(slice(None), np.zeros(5))),
     {}, ValueError, ["damaged", "time", "strictly increasing"]),
    ("allow_incomplete-str", lambda g, d: g, {"allow_incomplete": "yes"}, TypeError, ["allow_incomplete", "'yes'"]),
]


@pytest.mark.parametrize("make, kwargs, exc, fragments",
                         [pytest.param(m, k, e, f, id=i) for i, m, k, e, f in FILE_CASES])
def test_bad_result_files_raise_a_clear_error(make, kwargs, exc, fragments, good_file, tmp_path):
    path = make(good_file, tmp_path)
    with pytest.raises(exc) as info:
        read_result(path, **kwargs)
    msg = str(info.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"


def test_good_file_reads(good_file):
    assert read_result(good_file).n_samples == 5


# -- writers refuse without leaving anything half-written -------------------------------------------------------------
@pytest.mark.parametrize("write, exc, fragments", [
    pytest.param(lambda d: write_result(result(), d / "missing" / "r.h5"), FileNotFoundError,
                 ["directory", "does not exist"], id="write_result-missing-directory"),
    pytest.param(lambda d: write_result(result(), d / "r.h5", overwrite="yes"), TypeError,
                 ["overwrite", "'yes'"], id="write_result-overwrite-str"),
    pytest.param(lambda d: ResultWriter(d / "missing" / "r.h5", scene(), ["h"]), FileNotFoundError,
                 ["does not exist"], id="ResultWriter-missing-directory"),
    pytest.param(lambda d: ResultWriter(d / "r.h5", scene(), ["h"], overwrite=1), TypeError, ["overwrite"],
                 id="ResultWriter-overwrite-int"),
    pytest.param(lambda d: ae.simulate(scene(wall=ae.RigidWall()), output=d / "r.h5", samples=3), ValueError,
                 ["samples"], id="simulate-refused-before-writing"),
    pytest.param(lambda d: ae.simulate(scene(wall=ae.RigidWall()), output=d / "missing" / "r.h5"),
                 FileNotFoundError, ["does not exist"], id="simulate-output-missing-directory"),
    pytest.param(lambda d: ae.simulate(scene(wall=ae.RigidWall()), output=d / "r.h5", overwrite="no"), TypeError,
                 ["overwrite", "'no'"], id="simulate-overwrite-str"),
])
def test_refusing_writers_create_no_file(write, exc, fragments, tmp_path):
    with pytest.raises(exc) as info:
        write(tmp_path)
    for fragment in fragments:
        assert fragment in str(info.value)
    assert list(tmp_path.rglob("*")) == []


def test_failed_overwrite_keeps_the_old_file(tmp_path):
    path = tmp_path / "r.h5"
    old = result()
    write_result(old, path)
    bad = result(force=np.arange(5.0))
    object.__setattr__(bad, "stats", "not stats")  # sabotage after validation: the write fails at close
    with pytest.raises(TypeError, match="stats"):
        write_result(bad, path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]  # no temporary left over
    np.testing.assert_array_equal(read_result(path).force, old.force)


def test_refused_appends_leave_the_written_samples_intact(tmp_path):
    path = tmp_path / "r.h5"
    t = np.arange(3.0)
    ok = dict(apex_height=t + 1, gap=t + 1, deflection=0 * t, force=t, force_components={"h": t},
              pressure_components={"h": t}, regime="one-way")
    with ResultWriter(path, scene(), ["h"], profile_radii=[0.0, 1e-6]) as w:
        w.append(t, **ok)
        w.append_profile(0.5, np.zeros(2), np.zeros(2), np.ones(2))
        with pytest.raises(ValueError, match=r"time must continue after the last value already written \(2.0\)"):
            w.append(t, **ok)  # the same times again
        with pytest.raises(ValueError, match=r"force\[1\] = nan"):
            w.append(t + 3, **{**ok, "force": [0.0, NAN, 0.0]})
        with pytest.raises(ValueError, match="time must be strictly increasing"):
            w.append(np.array([5.0, 4.0, 6.0]), **ok)
        with pytest.raises(ValueError, match=r"time must continue after the last value already written \(0.5\)"):
            w.append_profile(0.25, np.zeros(2), np.zeros(2), np.ones(2))
        assert (w.n_samples, w.n_profiles) == (3, 1)
        w.close(stats())
    back = read_result(path)
    np.testing.assert_array_equal(back.time, t)
    assert back.profiles["time"].tolist() == [0.5]


# -- solver-level rows (solvers/linear_response.py, solvers/time_domain.py, cli/main.py) --
PENDING = [
    ("linear_response-radius-1e308", lambda: ae.linear_response(ae.Sphere(1e308), F, HS, [1e-8], [1e3]), ValueError,
     ["radius = 1e+308"]),
    ("linear_response-rigid-radius-1e308",
     lambda: ae.linear_response(ae.Sphere(1e308), F, ae.RigidWall(), [1e-8], [1e3]), ValueError, ["radius = 1e+308"]),
    ("linear_response-gaps-1e300", lambda: ae.linear_response(P, F, HS, [1e300], [1e3]), ValueError,
     ["max gap = 1e+300"]),
    ("linear_response-hamaker-1e300",
     lambda: ae.linear_response(P, F, ae.RigidWall(), [1e-8], [1e3], [ae.VanDerWaals(1e300)]), ValueError,
     ["hamaker=1e+300"]),
    ("linear_response-radius-1e-300", lambda: ae.linear_response(ae.Sphere(1e-300), F, HS, [1e-8], [1e3]),
     ValueError, ["radius = 1e-300"]),
    ("characteristic_distance-bracket-short", lambda: ae.characteristic_distance(P, F, HS, 1e3, bracket=(1e-9,)),
     ValueError, ["bracket", "(1e-09,)"]),
    ("characteristic_distance-bracket-None", lambda: ae.characteristic_distance(P, F, HS, 1e3, bracket=None),
     TypeError, ["bracket", "None"]),
    ("characteristic_distance-rtol-zero", lambda: ae.characteristic_distance(P, F, HS, 1e3, rtol=0.0), ValueError,
     ["rtol", "0.0"]),
    ("master_curves-None", lambda: ae.master_curves(None), TypeError, ["DataFrame", "NoneType"]),
    ("master_curves-missing-columns", lambda: ae.master_curves(pd.DataFrame({"gap": [1e-8]})), ValueError,
     ["G_storage", "G_loss_rigid"]),
    ("weak_coupling_storage-probe", lambda: weak_coupling_storage(1e-5, F, HS, 1e-8, 1e3), TypeError,
     ["probe", "Sphere", "float"]),
    ("weak_coupling_storage-gap-negative", lambda: weak_coupling_storage(P, F, HS, -1e-8, 1e3), ValueError,
     ["gap", "-1e-08"]),
    ("weak_coupling_distance-frequency-zero", lambda: weak_coupling_distance(P, F, HS, 0.0), ValueError,
     ["frequency", "0.0"]),
    # time_domain.py / cli/main.py (also being edited elsewhere)
    ("simulate-progress-str", lambda: ae.simulate(scene(wall=ae.RigidWall()), progress="yes", max_steps=1),
     TypeError, ["progress", "'yes'"]),
]


@pytest.mark.filterwarnings("ignore::afm_ehd.ModelValidityWarning")
@pytest.mark.parametrize("row_id, call, exc, fragments", [pytest.param(i, c, e, f, id=i) for i, c, e, f in PENDING])
def test_solver_level_bad_input(row_id, call, exc, fragments):
    with pytest.raises(exc) as info, unit_slip(row_id):
        call()
    for fragment in fragments:
        assert fragment in str(info.value)


def test_linear_response_rejects_repeated_gaps():
    with pytest.raises(ValueError, match="gaps must not repeat values, got 1e-08"):
        ae.linear_response(P, F, HS, [1e-8, 1e-8], [1e3])


def test_simulate_caps_output_samples():
    with pytest.raises(ValueError, match="more than 1e\\+07"):
        ae.simulate(scene(wall=ae.RigidWall()), samples=10**9)


def test_cli_checks_output_path_before_running(tmp_path, capsys):
    # main() returns the exit status (2 = bad input) and prints one line; tests/test_cli.py covers the rest
    assert main(["--output", str(tmp_path / "missing" / "run.h5")]) == 2
    assert main(["--png", str(tmp_path / "missing" / "panels.png")]) == 2
    assert main(["--cycles", "inf"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and "does not exist" in err[0] and "does not exist" in err[1] and "--cycles" in err[2]


def test_wall_deflection_names_a_bad_pressure():
    with pytest.raises(TypeError, match="pressure must be a callable"):
        HS.deflection(None)
