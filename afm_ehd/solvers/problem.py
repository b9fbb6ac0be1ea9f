"""The discretised time-domain problem: grid, operators and the closed-form pieces.

Everything here is fixed for a run: the radial grid and its Reynolds and
deflection operators, the scales used for Newton and error control, the
force and axis-pressure read-outs (grid part plus the closed-form far field
beyond the outer node, where the wall is rigid-like) and the quasi-static
(wall at rest) pressure solve used by rigid and one-way runs.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from ..physics.surface_forces import unchecked
from ..scene.scene import Scene
from ..scene.walls import RigidWall
from ._setup import discretise
from .linear_response import weak_coupling_distance

__all__ = ["Problem", "derjaguin", "solve_scaled"]


class Problem:
    """Discretised scene: everything that does not change during the run."""

    def __init__(self, scene: Scene, resolution, domain: float = 1.0):
        m = scene.motion
        self.scene = scene
        self.motion = m
        self.cantilever = scene.cantilever
        self.t_start = float(getattr(m, "start_time", 0.0))
        self.R = scene.probe.radius
        self.mu = scene.fluid.viscosity
        self.forces = tuple(scene.surface_forces)
        self.rigid = isinstance(scene.wall, RigidWall)
        # the unloaded apex range (the motion itself without a cantilever)
        self.min_gap, self.max_gap = scene.rest_min_gap, scene.rest_max_gap
        # a soft wall spreads the pressure out to where the local gap reaches the
        # characteristic distance D_c of the motion's frequency (capped at the
        # radius, where lubrication has long ended): the grid must reach that far
        # (a cap at 0.1 R left a 1 kPa wall 2x outside its tolerance)
        freq = m.frequency if m.name == "oscillation" else 1.0 / (2.0 * math.pi * m.time_scale)
        d_c = min(weak_coupling_distance(scene.probe, scene.fluid, scene.wall, freq), self.R)
        self.disc = discretise(scene.probe, scene.fluid, scene.wall, self.min_gap, max(self.max_gap, d_c), resolution,
                               domain)
        g = self.disc.grid
        self.N = g.size
        self.r = g.nodes
        self.r2 = self.r**2 / (2.0 * self.R)
        self.K = self.disc.K
        self.M = self.disc.reynolds.mass
        self.W = self.disc.area_weights
        self.m1 = self.M @ np.ones(self.N)
        # the Reynolds matrix couples only nodes of one panel: banded, half-width order - 1
        # (lobatto grids share end nodes); the quasi-static solves use that band
        bw = int(g.order) - 1
        ii, jj = np.nonzero(np.abs(np.subtract.outer(np.arange(self.N - 1), np.arange(self.N - 1))) <= bw)
        self._band = (bw, ii, jj, 2 * bw + ii - jj)
        self.h_min_scale = self.min_gap
        self.p_scale = scene.viscous_pressure_scale() + sum(abs(float(f.pressure(self.min_gap))) for f in self.forces)
        self.f_scale = 6.0 * math.pi * self.mu * self.R**2 * m.max_speed / self.min_gap + sum(
            abs(derjaguin(f, self.min_gap, self.R)) for f in self.forces)
        self.names = ["hydrodynamic"] + [f.name for f in self.forces]

    # -- kinematics of the prescribed motion ------------------------------------------
    def apex(self, t) -> float:
        """Prescribed apex height [m] (the base height when there is a cantilever)."""
        return float(self.motion.apex_height(t))

    def apex_velocity(self, t) -> float:
        return float(self.motion.apex_velocity(t))

    # -- pieces of the residual ------------------------------------------------
    def gap(self, t, w):
        """Gap for the prescribed apex height at ``t`` (no cantilever)."""
        return self.motion.apex_height(t) + self.r2 + w

    def gap_at(self, Z, w):
        """Gap for apex height ``Z`` [m]."""
        return Z + self.r2 + w

    def outer_pressure(self, zdot, h_b):
        return -3.0 * self.mu * self.R * zdot / h_b**2

    def full_pressure(self, t, p_free, h, zdot=None):
        if zdot is None:
            zdot = float(self.motion.apex_velocity(t))
        return np.append(p_free, self.outer_pressure(zdot, h[-1]))

    def forces_at(self, t, p_hd, h, zdot=None):
        """Total force and components [N] (grid part plus closed-form far field)."""
        if zdot is None:
            zdot = float(self.motion.apex_velocity(t))
        comps = {"hydrodynamic": float(self.W @ p_hd) - 6.0 * math.pi * self.mu * self.R**2 * zdot / h[-1]}
        if self.forces and not float(h.min()) > 0.0:
            for f in self.forces:
                f.pressure(h)  # raises the law's own error for a closed gap
        for f in self.forces:
            comps[f.name] = float(self.W @ unchecked(f, "pressure")(h)) + derjaguin(f, h[-1], self.R, checked=False)
        return sum(comps.values()), comps

    def axis_pressures(self, p_hd, h):
        out = {"hydrodynamic": float(p_hd[0])}
        for f in self.forces:
            out[f.name] = float(f.pressure(h[:1])[0])
        return out

    # -- quasi-static solves (rigid and one-way) --------------------------------------
    def rigid_pressure(self, t, h):
        """Reynolds pressure for a gap that moves only with Z (dw/dt = 0)."""
        return self.quasi_static_pressure(float(self.motion.apex_velocity(t)), h)

    def coupling_estimate(self) -> float:
        """The coupling numbers of :meth:`Scene.describe`, on this problem's own grid and operator.

        One-way axis deflection under the rigid pressures at the minimum gap and
        peak speed (each component separately), over the minimum gap and over h0.
        """
        m = self.motion
        h = self.min_gap + self.r**2 / (2.0 * self.R)
        w = [abs(float((self.K @ self.quasi_static_pressure(-m.max_speed, h))[0]))]
        w += [abs(float((self.K @ f.pressure(h))[0])) for f in self.forces]
        return max(w) / min(self.min_gap, m.half_range)

    def quasi_static_pressure(self, zdot, h):
        """Reynolds pressure [Pa] for apex velocity ``zdot`` [m/s] and a wall at rest."""
        A = self.disc.reynolds.stiffness(h)
        p_b = self.outer_pressure(zdot, h[-1])
        rhs = -zdot * self.m1[:-1] - A[:-1, -1] * p_b
        p = np.empty(self.N)
        p[:-1] = self._solve_band(A, rhs)
        p[-1] = p_b
        return p

    def _solve_band(self, A, rhs):
        """``A[:-1, :-1]^-1 rhs`` by a banded LU (symmetrically scaled as :func:`solve_scaled`)."""
        bw, ii, jj, rows = self._band
        n = self.N - 1
        d = 1.0 / np.sqrt(np.abs(np.diagonal(A)[:n]))
        ab = np.zeros((3 * bw + 1, n))  # LAPACK gbsv layout: bw extra rows for the pivoting fill-in
        ab[rows, jj] = A[ii, jj] * d[ii] * d[jj]
        _, _, x, info = linalg.lapack.dgbsv(bw, bw, ab, rhs * d, overwrite_ab=True, overwrite_b=True)
        if info > 0:
            raise linalg.LinAlgError(f"singular Reynolds matrix (pivot {info})")
        return d * x


def derjaguin(force, gap, radius, checked=True):
    """Far-field force of a surface-force law beyond the grid (Derjaguin), 0 if it has none.

    ``checked=False`` (the step loop: ``gap`` a float > 0, ``radius`` > 0) uses the law's
    unchecked fast path when it has one.
    """
    fast = None if checked else getattr(force, "derjaguin_force_unchecked", None)
    if fast is not None:
        return float(fast(np.asarray(gap, dtype=float), radius))
    try:
        return float(force.derjaguin_force(gap, radius))
    except ValueError:
        return 0.0


def solve_scaled(mat, rhs):
    d = 1.0 / np.sqrt(np.abs(np.diag(mat)))
    return d * linalg.solve(mat * d[:, None] * d[None, :], rhs * d, check_finite=False)
