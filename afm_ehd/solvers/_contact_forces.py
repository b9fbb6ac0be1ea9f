"""Surface forces acting around (and on) a contact: the nonlinear part of the static contact solve.

A surface-force law ``q(h)`` (double layer, hydration, ...) acts at every
gap: on the contact disc at ``h = 0`` (a uniform ``q(0)``) and outside it at
the local gap ``h(r) > 0``. Outside, the pressure is carried on Gauss panels
from the contact edge to where the laws have decayed (graded towards the
edge, where the gap opens like ``(r - a)^(3/2)``), and the deflection it
causes comes from the solvers' panel operator
(:func:`~afm_ehd.numerics.deflection.build_deflection_operator`), exact for
every wall. The coupled system -- zero gap at the collocation points, the
edge condition, ``p = q(h)`` at the outer nodes -- is solved by Newton's
method from the solution without the outer pressure.

Only laws with a finite pressure at contact are accepted: van der Waals
(``-A / 6 pi h^3``) and the small-gap double layer (``~ 1/h``) diverge there,
and a polymer brush's repulsion grows without bound; attraction at contact is
what the adhesion laws model.
"""
from __future__ import annotations

import math

import numpy as np

from ..numerics.contact_basis import edge_values
from ..numerics.deflection import build_deflection_operator
from ..numerics.grid import RadialGrid
from ..physics import _checks
from .errors import ConvergenceError
from .static import surface_pressure, surface_pressure_derivative

__all__ = ["OuterForces"]

#: Gap [m] standing for "in contact" when a law is evaluated at h = 0.
CONTACT_GAP = 1e-15
#: Outer panels and Gauss points per panel.
OUTER_PANELS = 32
OUTER_ORDER = 8
NEWTON_MAX = 30
NEWTON_RTOL = 1e-12


class OuterForces:
    """The surface-force laws of a contact problem, with their gap reach.

    Raises
    ------
    ValueError
        A law whose pressure diverges as the gap closes (naming it).
    """

    def __init__(self, laws):
        self.laws = tuple(laws)
        for law in self.laws:
            p1, p2 = float(law.pressure(1e-12)), float(law.pressure(1e-13))
            if not (math.isfinite(p1) and math.isfinite(p2)) or abs(p2) > 1.5 * abs(p1) + 1e-300:
                raise ValueError(f"surface force {law.name} ({_checks.shown(law)}) diverges as the gap closes "
                                 f"(p(1e-12 m) = {p1:.3g} Pa, p(1e-13 m) = {p2:.3g} Pa), so it cannot act on a "
                                 "contact; model attraction at contact with an adhesion law (MaugisDugdale, "
                                 "JKRAdhesion) and keep finite laws (double layer, hydration) as surface forces")
        g = np.array([CONTACT_GAP])
        self.dq0 = float(surface_pressure_derivative(self.laws, g)[0])
        self.q0 = float(surface_pressure(self.laws, g)[0])
        h = np.geomspace(1e-12, 1e-3, 400)
        p = np.abs(self.pressure(h))
        live = np.nonzero(p > 1e-10 * max(float(p.max()), 1e-300))[0]
        self.reach = float(h[live[-1]]) if live.size else 1e-12

    def pressure(self, h):
        """``q(h)`` [Pa]; continued linearly below ``CONTACT_GAP`` (trial iterates that penetrate)."""
        h = np.asarray(h, dtype=float)
        q = surface_pressure(self.laws, np.maximum(h, CONTACT_GAP))
        return np.where(h < CONTACT_GAP, q + self.dq0 * (h - CONTACT_GAP), q)

    def derivative(self, h):
        h = np.asarray(h, dtype=float)
        return np.where(h > CONTACT_GAP, surface_pressure_derivative(self.laws, np.maximum(h, CONTACT_GAP)), self.dq0)

    def outer_grid(self, probe, a: float) -> RadialGrid:
        """Gauss panels on [0, r_out]: the contact disc as one panel (no outer pressure), then [a, r_out]."""
        fa = float(probe.height(a))
        target = 2.5 * fa + 3.0 * self.reach
        r_out = max(probe.lubrication_radius(target), 1.5 * a)
        r_out = min(r_out, 0.999 * probe.domain_radius)
        t = np.linspace(0.0, 1.0, OUTER_PANELS + 1)[1:]
        edges = np.concatenate([[0.0, a], a + (r_out - a) * t**2])
        return RadialGrid(edges, order=OUTER_ORDER, kind="gauss", length_scale=a)

    def solve(self, problem, a, modes, edge_target):
        """Coefficients, apex height and the outer state at contact radius ``a``.

        Returns ``(basis, coef, apex, outer)`` with ``outer = (grid, outer node index, p_o, force part)``.
        """
        basis, r_col, _, shape = problem._setup(a, modes)
        estar = problem.estar
        grid = self.outer_grid(problem.probe, a)
        idx = np.setdiff1d(np.arange(grid.size), grid.panel_dofs[0])
        r_o = grid.nodes[idx]
        op = build_deflection_operator(grid, problem.response, np.concatenate([r_col, r_o]))
        K = op.matrix[:, idx]
        K_co, K_oo = K[:modes], K[modes:]
        kc_col = basis.matrix(r_col)
        kc_o = basis.matrix(r_o)
        f_o = np.asarray(problem.probe.height(r_o), dtype=float)
        d_col, d_o = basis.disc(r_col, a), basis.disc(r_o, a)
        m, n = modes, r_o.size
        size = m + 1 + n
        # unknowns: c / E*, Z / a, p_o / E*
        base = np.zeros((size, size))
        base[:m, :m] = kc_col * estar
        base[:m, m] = a
        base[:m, m + 1:] = K_co * estar
        base[m, :m] = edge_values(modes)
        rhs = np.zeros(size)
        rhs[:m] = -shape - self.q0 * d_col
        rhs[m] = edge_target / estar
        def residual(x):
            c, p_o = x[:m] * estar, x[m + 1:] * estar
            h_o = x[m] * a + f_o + kc_o @ c + K_oo @ p_o + self.q0 * d_o
            res = np.concatenate([base[:m + 1] @ x - rhs[:m + 1], (p_o - self.pressure(h_o)) / estar])
            return res, h_o

        x = np.zeros(size)
        res, h_o = residual(x)
        for it in range(1, NEWTON_MAX + 1):
            dq = self.derivative(h_o)
            J = base.copy()
            J[m + 1:, :m] = -dq[:, None] * kc_o
            J[m + 1:, m] = -dq * a / estar
            J[m + 1:, m + 1:] = np.eye(n) - dq[:, None] * K_oo
            step = np.linalg.solve(J, -res)
            problem.solves += 1
            # full Newton steps (the residual can grow by orders of magnitude on the way, where the law's
            # stiffness changes across the edge region), halved only to keep the iterate finite
            t = 1.0
            for _ in range(30):
                trial, h_t = residual(x + t * step)
                if np.all(np.isfinite(trial)):
                    break
                t *= 0.5
            x, res, h_o = x + t * step, trial, h_t
            p_o = x[m + 1:] * estar
            scale = abs(self.q0) + float(np.abs(p_o).max()) + 1e-300
            if t == 1.0 and float(np.abs(step[m + 1:]).max()) * estar <= NEWTON_RTOL * scale and \
                    abs(step[m]) <= NEWTON_RTOL * max(abs(x[m]), 1e-300):
                break
        else:
            raise ConvergenceError(f"the surface forces around a contact of radius {a:.4g} m did not converge in "
                                   f"{NEWTON_MAX} Newton iterations")
        coef = x[:m] * estar
        apex = x[m] * a
        force = self.q0 * math.pi * a * a + float(grid.area_weights()[idx] @ p_o)
        return basis, coef, apex, (grid, idx, p_o, force)

    def deflection(self, problem, basis, outer, a, r):
        """Deflection [m] at radii ``r`` from ``q(0)`` on the disc and the outer pressure."""
        grid, idx, p_o, _ = outer
        op = build_deflection_operator(grid, problem.response, r)
        return self.q0 * basis.disc(r, a) + op.matrix[:, idx] @ p_o
