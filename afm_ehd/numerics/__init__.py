"""Numerics: radial grids, quadrature rules and the pressure-to-deflection operator."""
from .deflection import DeflectionOperator, WallResponse, build_deflection_operator
from .grid import RadialGrid

__all__ = ["RadialGrid", "DeflectionOperator", "WallResponse", "build_deflection_operator"]
