"""Physics laws: pure functions of the local state, no dependency on the rest of the package."""
from .elasticity import halfspace_compliance, layer_compliance, plane_strain_modulus, shear_modulus
from .short_range import Hydration, PolymerBrush, Solvation
from .surface_forces import DoubleLayer, DoubleLayerSmallGap, VanDerWaals, debye_length
from .viscoelasticity import KelvinVoigt, PowerLaw, Prony, Zener

__all__ = ["VanDerWaals", "DoubleLayer", "DoubleLayerSmallGap", "debye_length", "Hydration", "Solvation",
           "PolymerBrush", "layer_compliance", "halfspace_compliance", "plane_strain_modulus", "shear_modulus",
           "KelvinVoigt", "Zener", "Prony", "PowerLaw"]
