"""Built-in default scenes: the paper's representative cases, ready to run."""
from __future__ import annotations

from ..physics.surface_forces import DoubleLayer, VanDerWaals
from .scene import Scene
from .bodies import Fluid, Sphere
from .motion import Oscillation
from .walls import ElasticLayer

__all__ = ["representative_scene", "high_frequency_scene"]


def representative_scene(cycles: float = 1.0) -> Scene:
    """The paper's representative low-frequency oscillatory case.

    R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz; layer L = 5 um, E = 17.5 MPa,
    nu = 0.45; water-like mu = 1 mPa s; A = 1e-20 J, psi = 100 mV, 1 mM salt.
    """
    return Scene(Sphere(1e-3), Fluid(1e-3), ElasticLayer(17.5e6, 0.45, 5e-6),
                 Oscillation(50e-9, 45e-9, 1.0, cycles=cycles),
                 (VanDerWaals(1e-20), DoubleLayer(0.1, concentration=1e-3)))


def high_frequency_scene(cycles: float = 20.0) -> Scene:
    """The paper's high-frequency case: R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz,
    L = 1 um, E = 1 MPa, nu = 0.45, mu = 0.1 Pa s, no surface forces."""
    return Scene(Sphere(10e-6), Fluid(0.1), ElasticLayer(1e6, 0.45, 1e-6),
                 Oscillation(10e-9, 1e-9, 1e3, cycles=cycles))
