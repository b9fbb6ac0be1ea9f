"""Small-amplitude response of a viscoelastic wall: the elastic linearisation with ``K -> K E_ref / E*(omega)``.

The perturbation equations are those of :mod:`afm_ehd.solvers.linear_response`
with the wall operator, built once at the wall's reference modulus
``E_ref``, rescaled at each frequency (correspondence principle: at constant
Poisson ratio the compliance is exactly proportional to ``1 / E``). The static
state about which the sphere oscillates is the relaxed one, under the operator
at the rubbery modulus.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from ..physics import slip as slip_law
from .linear_far_field import far_field_terms
from .static import static_states, surface_pressure_derivative

__all__ = ["solve_group_viscoelastic"]


def solve_group_viscoelastic(disc, probe, fluid, wall, group, freqs, forces, rows, snap, on_snap_in, prev, partial,
                             slip=None):
    """``linear_response``'s per-group solve for a viscoelastic wall, rows appended to ``rows``.

    The operator ``K`` (built at ``E_ref``) becomes ``K E_ref / E*(omega)`` at each frequency
    (correspondence principle); the static state about which the motion is linearised is the
    relaxed one (``K E_ref / E_inf``). Raises ValueError with surface forces on a modulus
    without a relaxed value (no static state exists). ``slip`` (an active
    :class:`~afm_ehd.scene.slip.Slip` or None) enters the outer pressure and
    the far drag as in the elastic solve.
    """
    g, K, W, R, mu = disc.grid, disc.K, disc.area_weights, probe.radius, fluid.viscosity
    N = g.size
    ones = np.ones(N)
    M = disc.reynolds.mass
    omegas = 2.0 * math.pi * freqs
    E_ref = wall.youngs_modulus
    factors = E_ref / np.asarray(wall.modulus.complex_modulus(omegas), dtype=complex)
    E_relaxed = wall.modulus.rubbery_modulus
    if forces and not E_relaxed > 0:
        raise ValueError(f"linear_response: the wall's modulus ({wall.modulus.describe()}) has no relaxed "
                         "(rubbery) modulus, so it creeps without bound under the static surface forces: no static "
                         "state to oscillate about; drop the surface forces or use a modulus with E_inf > 0")
    K_static = K * (E_ref / E_relaxed) if forces else K
    MK = M @ K
    m_ones = M @ ones
    prev_w = None
    for D, eq in static_states(disc, K_static, group, forces, prev, on_snap_in, snap, partial):
        prev_w = eq.deflection
        h = eq.gap
        A = disc.reynolds.stiffness(h)
        S = surface_pressure_derivative(forces, h) if forces else np.zeros(N)
        static_force, tail_sf, dp_bs, tail_viscs = far_field_terms(disc, R, mu, forces, h, omegas, slip)
        Aff, Afb = A[:-1, :-1], A[:-1, -1]
        g_rigid = 6.0 * math.pi * mu * R**2 * omegas / D
        if slip is not None:  # as rigid_loss_stiffness: Taylor's G'' times Vinogradova's factor
            g_rigid = g_rigid * float(slip_law.drag_factor(float(D), *slip.lengths))
        for j, (omega, c) in enumerate(zip(omegas, factors)):
            iw = 1j * omega
            if forces:
                T = np.linalg.inv(np.eye(N) - c * K * S[None, :])
                TK, T1 = c * (T @ K), T @ ones
                B, m1 = M @ TK, M @ T1
            else:
                TK, T1, B, m1 = c * K, ones, c * MK, m_ones
            lhs = iw * B[:-1, :-1] + Aff
            dp_b = dp_bs[j]
            rhs = -iw * m1[:-1] - (iw * B[:-1, -1] + Afb) * dp_b
            d = 1.0 / np.sqrt(np.abs(np.diagonal(lhs)))
            sol = linalg.solve(lhs * d[:, None] * d[None, :], rhs * d, check_finite=False)
            dp = np.empty(N, dtype=complex)
            dp[:-1] = sol * d
            dp[-1] = dp_b
            dh = T1 + TK @ dp
            dF = (dp + S * dh) @ W + tail_viscs[j] + tail_sf
            dw0 = dh[0] - 1.0
            rows.append((float(D), float(freqs[j]), -dF.real, -dF.imag, float(g_rigid[j]), abs(dw0),
                         float(np.angle(dw0)) if dw0 != 0 else 0.0, static_force, float(eq.deflection[0])))
    return (g, prev_w) if prev_w is not None else prev
