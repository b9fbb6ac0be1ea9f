"""Physics laws: pure functions of the local state, no dependency on the rest of the package."""
from .elasticity import halfspace_compliance, layer_compliance, plane_strain_modulus, shear_modulus
from .poisson_boltzmann import PoissonBoltzmann
from .poisson_boltzmann_electrolyte import PoissonBoltzmannElectrolyte
from .short_range import Hydration, PolymerBrush, Solvation
from .surface_sites import SurfaceSites
from .surface_forces import DoubleLayer, DoubleLayerSmallGap, VanDerWaals, debye_length
from .van_der_waals import RetardedVanDerWaals, lifshitz_hamaker
from .viscoelasticity import KelvinVoigt, PowerLaw, Prony, Zener

__all__ = ["VanDerWaals", "DoubleLayer", "DoubleLayerSmallGap", "debye_length", "Hydration", "Solvation",
           "PolymerBrush", "PoissonBoltzmann", "PoissonBoltzmannElectrolyte", "SurfaceSites", "RetardedVanDerWaals", "lifshitz_hamaker", "layer_compliance", "halfspace_compliance", "plane_strain_modulus", "shear_modulus",
           "KelvinVoigt", "Zener", "Prony", "PowerLaw"]
