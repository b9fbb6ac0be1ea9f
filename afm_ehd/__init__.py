"""afm_ehd: elastohydrodynamics of a sphere near a soft coating.

A forward model for colloidal-probe AFM and dynamic SFA -- a rigid sphere
moving through a liquid near a soft elastic wall, with lubrication pressure,
van der Waals and double-layer forces -- and tools to analyse measurements
with it. SI units throughout.
"""
from ._version import __version__
from .physics.surface_forces import DoubleLayer, DoubleLayerSmallGap, VanDerWaals, debye_length
from .scene import (Approach, ElasticHalfSpace, ElasticLayer, Fluid, ModelValidityWarning, Oscillation,
                    Recession, RigidWall, Scene, SceneDescription, Sphere)

__all__ = [
    "__version__",
    "Sphere", "Fluid", "RigidWall", "ElasticHalfSpace", "ElasticLayer",
    "VanDerWaals", "DoubleLayer", "DoubleLayerSmallGap", "debye_length",
    "Oscillation", "Approach", "Recession", "Scene", "SceneDescription", "ModelValidityWarning",
]
