"""Independent reference for a sphere on a massless cantilever near a rigid wall.

A single ODE for the apex height Z(t), written from scratch (no afm_ehd solver
code): the rigid-wall Reynolds force on a paraboloid ``F_hd = -6 pi mu R^2
Z' / Z``, the closed-form Derjaguin force of the surface-force laws
``F_sf(Z) = law.derjaguin_force(Z, R)`` (exact for the paraboloid gap
``Z + r^2 / 2R``), and the spring balance ``k (Z - Z_base(t) - offset) =
F_hd + F_sf``, i.e.

    Z' = -Z / (6 pi mu R^2) * (k (Z - Z_base - offset) - F_sf(Z)),

integrated by scipy's Radau at rtol 1e-11 from the rest state
``k (Z0 - Z_base(0) - offset) = F_sf(Z0)``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


def surface_force(laws, Z, R):
    return sum(float(law.derjaguin_force(Z, R)) for law in laws)


def rest_height(k, base0, offset, laws, R):
    """Stable static apex height at rest: the root of k (Z - rest) - F_sf(Z) nearest to the rest height."""
    rest = base0 + offset
    g = lambda Z: k * (Z - rest) - surface_force(laws, Z, R)  # noqa: E731
    if not laws:
        return rest
    lo, hi = 0.5 * rest, 1.5 * rest
    return brentq(g, lo, hi, xtol=1e-22, rtol=1e-15)


def cantilever_reference(*, radius, viscosity, k, base, base_velocity, t_eval, offset=0.0, laws=()):
    """Force [N] and apex height [m] at ``t_eval`` for base height ``base(t)``.

    Returns a dict with ``time``, ``apex_height``, ``force`` (= k d) and ``deflection``.
    """
    R, mu = radius, viscosity
    c = 6.0 * math.pi * mu * R * R

    def rhs(t, y):
        Z = y[0]
        return [-Z / c * (k * (Z - base(t) - offset) - surface_force(laws, Z, R))]

    def jac(t, y):
        Z = y[0]
        eps = 1e-6 * Z
        return [[(rhs(t, [Z + eps])[0] - rhs(t, [Z - eps])[0]) / (2 * eps)]]

    t_eval = np.asarray(t_eval, dtype=float)
    Z0 = rest_height(k, base(t_eval[0]), offset, laws, R)
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), [Z0], method="Radau", t_eval=t_eval, rtol=1e-11,
                    atol=1e-12 * Z0, jac=jac)
    assert sol.success, sol.message
    Z = sol.y[0]
    b = np.array([base(t) for t in t_eval])
    d = Z - b - offset
    return {"time": sol.t, "apex_height": Z, "deflection": d, "force": k * d}
