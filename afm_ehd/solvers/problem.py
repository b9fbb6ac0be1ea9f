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

from ..physics import slip as slip_law
from ..physics.surface_forces import unchecked
from ..scene.scene import Scene
from ..scene.slip import active_slip
from ..scene.walls import RigidWall
from ._setup import discretise, laws_to_resolve
from .linear_response import weak_coupling_distance

__all__ = ["Problem", "derjaguin", "solve_scaled", "TIME_DOMAIN_BAND_DECADES"]

#: A power-law wall's Prony series is fitted over this many decades either side of the
#: motion's frequency (its measured error is checked against the tolerance in simulate).
TIME_DOMAIN_BAND_DECADES = 2.0


class Problem:
    """Discretised scene: everything that does not change during the run."""

    def __init__(self, scene: Scene, resolution, domain: float = 1.0, operators=None):
        m = scene.motion
        self._operators = operators  # the caller's WallOperatorCache, or None
        self.scene = scene
        self.motion = m
        self.cantilever = scene.cantilever
        self.t_start = float(m.start_time)
        self.R = scene.probe.radius
        self.mu = scene.fluid.viscosity
        self.forces = tuple(scene.surface_forces)
        self.rigid = isinstance(scene.wall, RigidWall)
        # None without slip (or with zero lengths): every closed form below keeps its no-slip expression
        self.slip = active_slip(scene.slip)
        # the unloaded apex range (the motion itself without a cantilever)
        self.min_gap, self.max_gap = scene.rest_min_gap, scene.rest_max_gap
        # a soft wall spreads the pressure out to where the local gap reaches the
        # characteristic distance D_c of the motion's frequency (capped at the
        # radius, where lubrication has long ended): the grid must reach that far
        # (a cap at 0.1 R left a 1 kPa wall 2x outside its tolerance)
        freq = m.characteristic_frequency
        d_c = min(weak_coupling_distance(scene.probe, scene.fluid, scene.wall, freq), self.R)
        # the run's force scale without the short-range laws: the viscous force and the other laws' forces
        others = 6.0 * math.pi * self.mu * self.R**2 * m.max_speed / self.min_gap + sum(
            abs(derjaguin(f, self.min_gap, self.R)) for f in scene.surface_forces if not f.gap_scales)
        resolve = laws_to_resolve(scene.surface_forces, self.min_gap, self.R, others)
        self.disc = self._discretisation(scene, max(self.max_gap, d_c), resolution, domain, resolve)
        g = self.disc.grid
        self.N = g.size
        self.r = g.nodes
        # profile height at the nodes (r^2 / 2R for the paraboloid); far: the non-parabolic profile's
        # far-field quadrature, None for the paraboloid, whose far field stays in closed form
        self.r2 = self.disc.shape
        self.far = self.disc.far
        self.K = self.disc.K
        self.relaxation = None
        if scene.wall.is_viscoelastic:
            self._viscoelastic(scene.wall, freq)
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
        # (a scale only: the paraboloid's Taylor and Derjaguin forces at the apex radius serve every profile)
        self.f_scale = 6.0 * math.pi * self.mu * self.R**2 * m.max_speed / self.min_gap + sum(
            abs(derjaguin(f, self.min_gap, self.R)) for f in self.forces)
        self.names = ["hydrodynamic"] + [f.name for f in self.forces]
        # the laws' unchecked fast paths, looked up once for the step loop
        self._fast_pressures = tuple(unchecked(f, "pressure") for f in self.forces)
        self._fast_derjaguin = tuple(f.fast_path("derjaguin_force") for f in self.forces)

    def _discretisation(self, scene, max_gap, resolution, domain, resolve):
        """The run's grid and operators (a subclass may place its panels otherwise: the contact DAE's
        grid covers the contact radius, :mod:`.contact_dae`)."""
        return discretise(scene.probe, scene.fluid, scene.wall, self.min_gap, max_gap, resolution, domain, self.slip,
                          surface_forces=resolve, operators=self._operators)

    def _viscoelastic(self, wall, freq):
        """The wall's Prony form and its operators: ``K_instant`` at the instantaneous (glassy)
        modulus for the wall rows, and ``K`` (what the static solves use) at the relaxed one.

        The operator was built at ``E_ref``; since it scales exactly like ``1 / E`` at fixed
        ``nu`` and ``L``, both are rescaled copies. A power law is fitted over
        :data:`TIME_DOMAIN_BAND_DECADES` decades either side of the motion's frequency.
        """
        band = (freq / 10.0**TIME_DOMAIN_BAND_DECADES, freq * 10.0**TIME_DOMAIN_BAND_DECADES)
        self.relaxation = rel = wall.modulus.relaxation(band)
        E_ref = wall.youngs_modulus
        self.K_instant = self.disc.K * (E_ref / rel.instantaneous_modulus)
        # a material without relaxed modulus has no static state under load (guarded in simulate);
        # without surface forces the static solves only ever see zero load
        E_inf = rel.equilibrium_modulus
        self.K = self.disc.K * (E_ref / E_inf) if E_inf > 0 else self.K_instant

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
        """Rigid-wall Reynolds pressure [Pa] at the grid's edge (gap ``h_b``) for apex velocity ``zdot``.

        Paraboloid: the closed-form outer solution (with slip: times its slip
        factor); other profiles: the far-field quadrature (slip included there).
        """
        if self.far is None:
            if self.slip is None:
                return -3.0 * self.mu * self.R * zdot / h_b**2
            return (-3.0 * self.mu * self.R * zdot / h_b**2
                    * float(slip_law.outer_pressure_factor(h_b, *self.slip.lengths)))
        return -self.mu * zdot * self.far.pressure(h_b)

    def outer_pressure_derivatives(self, zdot, h_b):
        """(d p_b / d h_b, d p_b / d Z') of :meth:`outer_pressure`.

        Paraboloid: from ``p_b = -6 mu R Z' P(h_b)`` and ``P' = -1 / (h^3 f)``.
        """
        if self.far is None:
            if self.slip is None:
                return 6.0 * self.mu * self.R * zdot / h_b**3, -3.0 * self.mu * self.R / h_b**2
            b = self.slip.lengths
            return (6.0 * self.mu * self.R * zdot / (h_b**3 * float(slip_law.mobility_factor(h_b, *b))),
                    -3.0 * self.mu * self.R / h_b**2 * float(slip_law.outer_pressure_factor(h_b, *b)))
        return -self.mu * zdot * self.far.pressure_slope(h_b), -self.mu * self.far.pressure(h_b)

    def far_viscous_force(self, zdot, h_b):
        """Rigid-wall viscous force [N] beyond the grid's edge.

        Paraboloid: ``-6 pi mu R^2 Z' f*(h_b) / h_b`` (``f* = 1`` without slip).
        """
        if self.far is None:
            if self.slip is None:
                return -6.0 * math.pi * self.mu * self.R**2 * zdot / h_b
            return (-6.0 * math.pi * self.mu * self.R**2 * zdot / h_b
                    * float(slip_law.drag_factor(h_b, *self.slip.lengths)))
        return -self.mu * zdot * self.far.force(h_b)

    def far_viscous_force_derivatives(self, zdot, h_b):
        """(d/d h_b, d/d Z') of :meth:`far_viscous_force`."""
        if self.far is None:
            visc = 6.0 * math.pi * self.mu * self.R**2
            if self.slip is None:
                return visc * zdot / h_b**2, -visc / h_b
            # far drag -12 pi mu R^2 Z' Q(h_b), Q' = -P: d/dh_b = -2 pi R p_b, d/dZ' = far drag / Z'
            return -2.0 * math.pi * self.R * self.outer_pressure(zdot, h_b), self.far_viscous_force(1.0, h_b)
        return -self.mu * zdot * self.far.force_slope(h_b), -self.mu * self.far.force(h_b)

    def far_surface_force(self, force, h_b):
        """Force [N] of one surface-force law beyond the grid's edge (Derjaguin for the paraboloid)."""
        if self.far is None:
            return derjaguin(force, h_b, self.R, checked=False)
        return self.far.surface_force((force,), h_b)

    def far_surface_stiffness(self, h_b):
        """d/d h_b [N/m] of the far-field surface force of all laws."""
        if self.far is None:
            return -2.0 * math.pi * self.R * sum(float(f.pressure(np.array([h_b]))[0]) for f in self.forces)
        return self.far.surface_stiffness(self.forces, h_b)

    def full_pressure(self, t, p_free, h, zdot=None):
        if zdot is None:
            zdot = float(self.motion.apex_velocity(t))
        p = np.empty(self.N)
        p[:-1] = p_free
        p[-1] = self.outer_pressure(zdot, h[-1])
        return p

    def forces_at(self, t, p_hd, h, zdot=None, law_pressures=None):
        """Total force and components [N] (grid part plus closed-form far field).

        ``law_pressures`` (optional): each law's nodal pressure at ``h``, already computed
        (the step loop's :class:`~.state.Evaluation` shares them with the wall rows).
        """
        if zdot is None:
            zdot = float(self.motion.apex_velocity(t))
        comps = {"hydrodynamic": float(self.W @ p_hd) + self.far_viscous_force(zdot, h[-1])}
        if not self.forces:
            return sum(comps.values()), comps
        if law_pressures is None:  # (given, they were computed at open gaps)
            if not float(h.min()) > 0.0:
                for f in self.forces:
                    f.pressure(h)  # raises the law's own error for a closed gap
            law_pressures = [fast(h) for fast in self._fast_pressures]
        h_b = h[-1]
        if self.far is None:  # Derjaguin, as far_surface_force (its unchecked fast paths looked up once)
            R = self.R
            h_arr = np.asarray(h_b, dtype=float)
            for f, p_f, fast in zip(self.forces, law_pressures, self._fast_derjaguin):
                far = float(fast(h_arr, R)) if fast is not None else derjaguin(f, h_b, R, checked=False)
                comps[f.name] = float(self.W @ p_f) + far
        else:
            for f, p_f in zip(self.forces, law_pressures):
                comps[f.name] = float(self.W @ p_f) + self.far_surface_force(f, h_b)
        return sum(comps.values()), comps

    def axis_pressures(self, p_hd, h):
        out = {"hydrodynamic": float(p_hd[0])}
        h0 = h[:1]
        # the unchecked fast paths give the checked methods' values bitwise; a bad gap goes through the latter
        laws = self._fast_pressures if 0.0 < float(h0[0]) < math.inf else [f.pressure for f in self.forces]
        for f, law in zip(self.forces, laws):
            out[f.name] = float(law(h0)[0])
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
        h = self.min_gap + self.r2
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
    fast = None if checked else force.fast_path("derjaguin_force")
    if fast is not None:
        return float(fast(np.asarray(gap, dtype=float), radius))
    try:
        return float(force.derjaguin_force(gap, radius))
    except ValueError:
        return 0.0


def solve_scaled(mat, rhs):
    d = 1.0 / np.sqrt(np.abs(np.diag(mat)))
    return d * linalg.solve(mat * d[:, None] * d[None, :], rhs * d, check_finite=False)
