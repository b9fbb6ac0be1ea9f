"""afm_ehd: elastohydrodynamics of a sphere near a soft coating.

A forward model for colloidal-probe AFM and dynamic SFA -- a rigid sphere
moving through a liquid near a soft elastic wall, with lubrication pressure,
van der Waals and double-layer forces -- and tools to analyse measurements
with it. SI units throughout.

Main entry points: :func:`simulate` (time domain), :func:`linear_response`
(complex stiffness G*), :func:`contact_curve` (static contact and adhesion),
:func:`write_result` / :func:`read_result`, and :mod:`afm_ehd.analysis`.
"""
from ._version import __version__
from .io import FileInUseError, OutOfSpaceError, OutputFileError, OutputLostError, read_result, write_result
from .physics.adhesion import JKRAdhesion, MaugisDugdale
from .physics.poisson_boltzmann import PoissonBoltzmann
from .physics.poisson_boltzmann_electrolyte import PoissonBoltzmannElectrolyte
from .physics.short_range import Hydration, PolymerBrush, Solvation
from .physics.surface_forces import DoubleLayer, DoubleLayerSmallGap, VanDerWaals, debye_length
from .physics.surface_sites import SurfaceSites
from .physics.units import UnitWarning
from .physics.van_der_waals import RetardedVanDerWaals, lifshitz_hamaker
from .physics.viscoelasticity import KelvinVoigt, PowerLaw, Prony, Zener
from .results import Result, SolverStats
from .scene import (AccuracyWarning, Approach, BluntedCone, Cantilever, ElasticBilayer, ElasticHalfSpace, ElasticLayer,
                    Fluid, MeasuredMotion, ModelValidityWarning, Oscillation, Recession, RigidWall, Scene,
                    SceneDescription, Slip, Sphere, ViscoelasticHalfSpace, ViscoelasticLayer)
from .solvers import (ConvergenceError, GapClosedError, OutsideModelError, SnapInError, SnapOffError,
                      characteristic_distance, linear_response, master_curves)
from .solvers.contact import ContactCurve, ContactState, contact_curve, contact_state
from .solvers.contact_time import ContactRun, simulate_contact
from ._simulate import simulate  # the solver with an output file (the solvers write none)

__all__ = [
    "__version__",
    "Sphere", "BluntedCone", "Fluid", "RigidWall", "ElasticHalfSpace", "ElasticLayer", "ElasticBilayer",
    "ViscoelasticHalfSpace", "ViscoelasticLayer", "KelvinVoigt", "Zener", "Prony", "PowerLaw",
    "VanDerWaals", "DoubleLayer", "DoubleLayerSmallGap", "debye_length", "Hydration", "Solvation", "PolymerBrush",
    "PoissonBoltzmann", "PoissonBoltzmannElectrolyte", "SurfaceSites", "RetardedVanDerWaals", "lifshitz_hamaker",
    "Oscillation", "Approach", "Recession", "MeasuredMotion", "Cantilever", "Slip", "Scene", "SceneDescription",
    "ModelValidityWarning", "AccuracyWarning", "UnitWarning",
    "simulate", "Result", "SolverStats", "read_result", "write_result",
    "OutputFileError", "FileInUseError", "OutputLostError", "OutOfSpaceError",
    "linear_response", "characteristic_distance", "master_curves",
    "contact_curve", "contact_state", "ContactCurve", "ContactState", "MaugisDugdale", "JKRAdhesion",
    "simulate_contact", "ContactRun",
    "OutsideModelError", "SnapInError", "SnapOffError", "GapClosedError", "ConvergenceError",
]
