"""The probe and the liquid."""
from __future__ import annotations

from dataclasses import dataclass

from ..physics import _checks
from ..physics.units import warn_if_implausible

__all__ = ["Sphere", "Fluid"]


@dataclass(frozen=True)
class Sphere:
    """Rigid spherical probe (colloidal probe or SFA surface).

    Parameters
    ----------
    radius : float
        Sphere radius R [m], > 0. Only the parabolic apex ``r^2 / 2R`` enters
        the lubrication model.
    """

    radius: float

    def __post_init__(self):
        object.__setattr__(self, "radius", _checks.positive("radius", self.radius, "m"))
        warn_if_implausible("Sphere", "radius", self.radius)

    def to_dict(self) -> dict:
        return {"radius": self.radius}


@dataclass(frozen=True)
class Fluid:
    """Incompressible Newtonian liquid.

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity mu [Pa s], > 0.
    density : float
        Mass density rho [kg/m^3], > 0; only used for the Womersley number.
    """

    viscosity: float
    density: float = 1000.0

    def __post_init__(self):
        object.__setattr__(self, "viscosity", _checks.positive("viscosity", self.viscosity, "Pa s"))
        object.__setattr__(self, "density", _checks.positive("density", self.density, "kg/m^3"))
        warn_if_implausible("Fluid", "viscosity", self.viscosity)
        warn_if_implausible("Fluid", "density", self.density)

    def to_dict(self) -> dict:
        return {"viscosity": self.viscosity, "density": self.density}
