"""Rigid-wall far field of a general probe profile between the grid's edge and the domain's edge.

The solvers' grids end at ``r_b``; beyond it the wall is rigid-like and the
gap is ``h(s) = h_b + f(s) - f(r_b)`` (the edge gap ``h_b`` carries the
apex height and the edge deflection). For the paraboloid the Reynolds
pressure and force of that region have closed forms (the solvers use them
directly). For any other profile ``f`` whose lubrication domain ends at
``a`` (``p(a) = 0``), the same quantities are integrals over ``[r_b, a]``,
evaluated here on one fixed Gauss-Legendre rule built once per grid:

    p_b   = -mu Z' P(h_b),   P(h_b) = 6 int_{r_b}^a s / h(s)^3 ds
    F_far = -mu Z' Q(h_b),   Q(h_b) = 6 pi int_{r_b}^a s^3 / h^3 ds - pi r_b^2 P(h_b)
    F_sf  = 2 pi int_{r_b}^a p_sf(h(s)) s ds

(``Q`` is ``2 pi int p r dr`` integrated by parts with ``p(a) = 0``). With
Navier slip (lengths ``b1``, ``b2``) the flux carries the factor ``f(h)`` of
:mod:`afm_ehd.physics.slip`, and every ``1 / h^3`` above becomes
``1 / (h^3 f(h))`` (the surface force does not depend on the flow). The rule
is graded geometrically towards both ends and towards the profile's
breakpoints (where its curvature jumps), so a square-root singularity of
``f`` at ``a`` (the exact sphere's equator) costs no accuracy.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics import slip as slip_law

__all__ = ["ProfileFarField", "graded_rule"]


def graded_rule(lo: float, hi: float, breakpoints=(), *, points: int = 16, levels: int = 40):
    """Composite Gauss-Legendre nodes and weights on ``[lo, hi]``, panels halving towards ends and breakpoints."""
    cuts = sorted({lo, hi, *(b for b in breakpoints if lo < b < hi)})
    edges = set(cuts)
    for a, b in zip(cuts[:-1], cuts[1:]):
        for j in range(1, levels + 1):
            edges.add(a + (b - a) * 0.5 ** j)
            edges.add(b - (b - a) * 0.5 ** j)
    edges = np.array(sorted(edges))
    edges = edges[np.concatenate([[True], np.diff(edges) > 0])]
    g, gw = np.polynomial.legendre.leggauss(points)
    a, b = edges[:-1, None], edges[1:, None]
    return (0.5 * (b - a) * g + 0.5 * (a + b)).ravel(), (0.5 * (b - a) * gw).ravel()


class ProfileFarField:
    """Far-field integrals of a profile ``height`` on ``[r_b, a]`` (see module docstring).

    Parameters
    ----------
    height : callable
        Profile ``f(s)`` [m] for ``r_b <= s <= a``.
    r_b : float
        Grid edge [m].
    a : float
        Edge of the lubrication domain [m] (``p(a) = 0``), ``a > r_b``.
    breakpoints : sequence of float
        Radii [m] where ``f`` is not smooth.
    slip : (float, float) or None
        Navier slip lengths ``(b_probe, b_wall)`` [m]; None (default) or both
        zero: no slip (the plain ``1 / h^3`` integrands).
    """

    def __init__(self, height, r_b: float, a: float, breakpoints=(), slip=None):
        if not 0.0 <= r_b < a:
            raise ValueError(f"far field needs 0 <= r_b < a, got r_b = {r_b!r} m, a = {a!r} m")
        if slip is not None:
            b1, b2 = (float(v) for v in slip)
            if not (math.isfinite(b1) and math.isfinite(b2) and b1 >= 0.0 and b2 >= 0.0):
                raise ValueError(f"slip lengths must be finite and >= 0 m, got {slip!r}")
            slip = (b1, b2) if (b1 > 0.0 or b2 > 0.0) else None
        s, ws = graded_rule(r_b, a, breakpoints)
        self.r_b, self.a = float(r_b), float(a)
        self.slip = slip
        self._df = np.asarray(height(s), dtype=float) - float(np.asarray(height(np.array([r_b])))[0])
        self._w1 = ws * s          # s ds
        self._w3 = ws * s**3       # s^3 ds

    def _moments(self, h_b, power):
        inv = 1.0 / (h_b + self._df) ** power
        return float(self._w1 @ inv), float(self._w3 @ inv)

    def _slip_kernels(self, h_b):
        """``(1 / (h^3 f), d/dh_b of it)`` at the rule's nodes (slip only)."""
        h = h_b + self._df
        m = h**3 * slip_law.mobility_factor(h, *self.slip)       # h^3 f(h)
        dm = 12.0 * slip_law.mobility_gap_derivative(h, 1.0, *self.slip)  # d(h^3 f)/dh
        inv = 1.0 / m
        return inv, -dm * inv * inv

    def pressure(self, h_b) -> float:
        """``P(h_b)`` [1/m]: edge pressure per unit ``-mu Z'``."""
        if self.slip is not None:
            return 6.0 * float(self._w1 @ self._slip_kernels(h_b)[0])
        return 6.0 * float(self._w1 @ (1.0 / (h_b + self._df) ** 3))

    def pressure_slope(self, h_b) -> float:
        """``dP/dh_b`` [1/m^2]."""
        if self.slip is not None:
            return 6.0 * float(self._w1 @ self._slip_kernels(h_b)[1])
        return -18.0 * float(self._w1 @ (1.0 / (h_b + self._df) ** 4))

    def force(self, h_b) -> float:
        """``Q(h_b)`` [m]: far-field viscous force per unit ``-mu Z'``."""
        if self.slip is not None:
            k = self._slip_kernels(h_b)[0]
            return 6.0 * math.pi * float(self._w3 @ k) - math.pi * self.r_b**2 * 6.0 * float(self._w1 @ k)
        m1, m3 = self._moments(h_b, 3)
        return 6.0 * math.pi * m3 - math.pi * self.r_b**2 * 6.0 * m1

    def force_slope(self, h_b) -> float:
        """``dQ/dh_b`` [1]."""
        if self.slip is not None:
            dk = self._slip_kernels(h_b)[1]
            return 6.0 * math.pi * float(self._w3 @ dk) - math.pi * self.r_b**2 * 6.0 * float(self._w1 @ dk)
        m1, m3 = self._moments(h_b, 4)
        return -18.0 * math.pi * m3 + math.pi * self.r_b**2 * 18.0 * m1

    def surface_force(self, laws, h_b) -> float:
        """``2 pi int p_sf(h(s)) s ds`` [N] summed over ``laws``."""
        h = h_b + self._df
        return 2.0 * math.pi * sum(float(self._w1 @ np.asarray(f.pressure(h), dtype=float)) for f in laws)

    def surface_stiffness(self, laws, h_b) -> float:
        """d/dh_b of :meth:`surface_force` [N/m]."""
        h = h_b + self._df
        return 2.0 * math.pi * sum(float(self._w1 @ np.asarray(f.dpressure_dgap(h), dtype=float)) for f in laws)
