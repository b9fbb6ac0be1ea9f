"""Weak-coupling (first order in the wall compliance) closed forms for the solvers' tests and users.

Approach at constant speed ``V`` (``Z' = -V``) towards a compliant wall. With
``h0 = Z + r^2 / 2R``, the rigid pressure ``p0 = 3 mu R V / h0^2``, the one-way
deflection ``w = K p0`` and its rate ``w' = K p0'``, ``p0' = 6 mu R V^2 / h0^3``,
the reciprocal theorem (test pressure ``p_u = -3 mu R / h0^2``, the rigid
solution per unit apex velocity) gives the first-order force correction

    F1 = -(2 pi / V) <p0, K p0'> - 18 pi mu V <K p0, r^2 / h0^4>,   <f, g> = int f g r dr,

the first term from the wall's motion feeding the Reynolds equation, the
second from the widened gap. Both are evaluated in Hankel space,
``<f, K g> = int C(k) f~ g~ k dk``, with the closed-form transforms of
``(r^2 + c^2)^-n``, ``c^2 = 2 R Z``:  ``(k / 2c)^(n-1) K_(n-1)(k c) / Gamma(n)``.
F1 is even in V: elasticity lowers the repulsion on approach and raises the
suction on recession by the same amount, to this order. For a half-space
``F1 / F0`` scales as ``mu V R^1.5 / (E* Z^2.5)``; for thin compressible and
incompressible layers as ``mu V R C0 / Z^3`` and ``mu V L^3 / (G Z^4)``.
"""
from __future__ import annotations

import math
import warnings

from scipy import integrate, special

from ..physics import _checks
from ..scene.bodies import Fluid, Sphere
from ..scene.walls import WALLS, RigidWall

__all__ = ["approach_force_first_order"]


def approach_force_first_order(probe, fluid, wall, gap, speed):
    """Rigid force and first-order elastic correction [N] for an approach at ``speed`` [m/s].

    Parameters
    ----------
    probe, fluid, wall
        Scene components.
    gap : float
        Apex height Z above the undeformed wall [m].
    speed : float
        Signed approach speed V [m/s] (negative for a recession).

    Returns
    -------
    (float, float)
        ``F0 = 6 pi mu R^2 V / Z`` and ``F1`` (see module docstring).

    Raises
    ------
    TypeError
        A component of the wrong type, or a non-numeric gap or speed.
    ValueError
        A gap that is not finite and > 0, a speed that is zero or not finite.
    """
    if not isinstance(probe, Sphere):
        raise TypeError(f"probe must be a Sphere, got {type(probe).__name__}")
    if not probe.is_paraboloid:
        raise ValueError(f"approach_force_first_order is a closed form for the paraboloid sphere; got {probe!r}")
    if not isinstance(fluid, Fluid):
        raise TypeError(f"fluid must be a Fluid, got {type(fluid).__name__}")
    if not isinstance(wall, tuple(WALLS.values())):
        raise TypeError("wall must be a RigidWall, ElasticHalfSpace, ElasticLayer or ElasticBilayer, "
                        f"got {type(wall).__name__}")
    if wall.is_viscoelastic:
        # the closed form is for an instantaneous (elastic) response; a viscoelastic wall's
        # deflection depends on the load history of the ramp
        raise ValueError(f"approach_force_first_order needs an elastic wall, got {type(wall).__name__}; for a "
                         "viscoelastic wall use simulate, or weak_coupling_stiffness for a small oscillation")
    Z = _checks.positive("gap", gap, "m")
    V = _checks.real_number("speed", speed)
    if V == 0.0:
        raise ValueError("speed must be non-zero [m/s] (negative for a recession), got 0.0")
    mu, R = fluid.viscosity, probe.radius
    F0 = 6.0 * math.pi * mu * R**2 * V / Z
    if isinstance(wall, RigidWall):
        return F0, 0.0
    c = math.sqrt(2.0 * R * Z)

    def p0(k):
        return 12.0 * mu * R**3 * V * (k / (2 * c)) * special.k1(k * c)

    def p0dot(k):
        return 6.0 * mu * R**4 * V**2 * k**2 * special.kn(2, k * c) / c**2

    def q(k):
        return 16.0 * R**4 * ((k / (2 * c)) ** 2 * special.kn(2, k * c) / 2.0
                              - c**2 * (k / (2 * c)) ** 3 * special.kn(3, k * c) / 6.0)

    def kc(k):
        return float(wall.compliance(k)) * k

    def integral(f):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            val, _ = integrate.quad(lambda x: kc(x / c) * f(x / c) / c, 1e-12, 80.0, epsabs=0, epsrel=1e-11, limit=400)
        return val

    term_a = integral(lambda k: p0(k) * p0dot(k))
    term_b = integral(lambda k: p0(k) * q(k))
    F1 = -(2.0 * math.pi / V) * term_a - 18.0 * math.pi * mu * V * term_b
    return F0, F1
