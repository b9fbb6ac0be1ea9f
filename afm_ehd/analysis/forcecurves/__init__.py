"""From measured force curves to static force laws.

Preprocessing (:mod:`.preprocess`), noise (:mod:`.noise`), model-based drag
removal (:mod:`.drag`), static laws and Derjaguin energy (:mod:`.laws`),
velocity series (:mod:`.velocity`), slip length from the drag (:mod:`.slipfit`), DLVO fit (:mod:`.dlvo`), a
generic fit of any surface-force law's parameters (:mod:`.lawfit`) -- the three fits are thin wrappers over
:func:`afm_ehd.analysis.fitting.fit` and return its ``FitResult`` --, plots
(:mod:`.plots`). Sign conventions: :mod:`afm_ehd.measurements.curve`.
"""
from .dlvo import dlvo_force, fit_dlvo
from .drag import DragModel, remove_drag, rigid_drag, static_law, tip_velocity
from .errors import ContactPointError, HysteresisWarning, UnconstrainedParameterWarning
from .lawfit import fit_force_law, fitted_laws, force_law_force
from ...measurements.force_law import StaticForceLaw, derjaguin_energy
from ...measurements.noise import NoiseEstimate, estimate_noise
from .laws import Hysteresis, compare_segments
from .plots import plot_force_separation, plot_static_law
from .preprocess import (baseline_noise, estimate_speed, preprocess, subtract_baseline, to_deflection,
                         zero_separation)
from .slipfit import fit_slip, slip_drag
from .velocity import VelocitySeries, velocity_series

__all__ = ["to_deflection", "subtract_baseline", "zero_separation", "estimate_speed", "preprocess", "baseline_noise",
           "NoiseEstimate", "estimate_noise", "DragModel", "rigid_drag", "remove_drag", "static_law", "tip_velocity",
           "StaticForceLaw", "Hysteresis", "compare_segments", "derjaguin_energy", "fit_dlvo",
           "dlvo_force", "fit_force_law", "fitted_laws", "force_law_force", "VelocitySeries", "velocity_series",
           "fit_slip", "slip_drag", "plot_force_separation", "plot_static_law",
           "ContactPointError", "HysteresisWarning", "UnconstrainedParameterWarning"]
