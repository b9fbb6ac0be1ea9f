"""The far field of ``linear_response``: what lies beyond the grid's edge, for the elastic and viscoelastic solves.

Beyond ``r_max`` the wall is rigid-like, so the perturbation pressure at the
edge, the viscous force outside and the surface forces outside follow from
the gap at the edge alone: closed forms for the paraboloid (with the slip
factors of :mod:`afm_ehd.physics.slip`), the discretisation's far-field
quadrature for other probe profiles (built with its slip lengths).
"""
from __future__ import annotations

import math

import numpy as np

from ..physics import slip as slip_law
from .static import surface_pressure

__all__ = ["far_field_terms", "tail_force"]


def tail_force(force, h_b, R):
    """Surface force beyond r_max on a rigid paraboloid: 2 pi R int_{h_b}^inf p dh (0 without a finite one)."""
    try:
        return float(force.derjaguin_force(h_b, R))
    except ValueError:
        return 0.0


def far_field_terms(disc, R, mu, forces, h, omegas, slip):
    """(static force [N], surface-force stiffness beyond r_max [N/m], edge pressure [Pa] and viscous force [N]
    outside per unit apex displacement, one per angular frequency in ``omegas`` [rad/s]) at the static gap ``h``.

    ``slip`` is the active Slip or None; the paraboloid path (``disc.far is None``) is the closed form.
    """
    W, far, h_b = disc.area_weights, disc.far, h[-1]
    if far is None:
        static_force = (float(W @ surface_pressure(forces, h)) + sum(tail_force(f, h_b, R) for f in forces)
                        if forces else 0.0)
        # surface-force stiffness beyond r_max (rigid there): d/dZ of 2 pi R int_h^inf p dh
        tail_sf = -2.0 * math.pi * R * float(surface_pressure(forces, np.array([h_b]))[0]) if forces else 0.0
        dp_b = -3.0 * mu * R * (1j * omegas) / h_b**2  # rigid outer solution per unit dZ
        tail_visc = -6.0 * math.pi * mu * R**2 * 1j * omegas / h_b
        if slip is not None:  # the same outer solution and far drag with the slip mobility
            dp_b = dp_b * float(slip_law.outer_pressure_factor(h_b, *slip.lengths))
            tail_visc = tail_visc * float(slip_law.drag_factor(h_b, *slip.lengths))
    else:
        static_force = (float(W @ surface_pressure(forces, h)) + far.surface_force(forces, h_b)
                        if forces else 0.0)
        tail_sf = far.surface_stiffness(forces, h_b) if forces else 0.0
        dp_b = -mu * far.pressure(h_b) * (1j * omegas)
        tail_visc = -mu * far.force(h_b) * 1j * omegas
    return static_force, tail_sf, dp_b, tail_visc
