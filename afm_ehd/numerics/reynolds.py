"""Galerkin (spectral-element) discretisation of the axisymmetric Reynolds equation.

The Reynolds equation in conservative form,

    dh/dt = (1 / (12 mu r)) d/dr ( r h^3 dp/dr ),

is multiplied by each basis function ``phi_i`` of a Lobatto
:class:`~afm_ehd.numerics.grid.RadialGrid` and by ``r``, and integrated by
parts (the flux ``r h^3 p'`` vanishes on the axis):

    sum_j M_ij dh_j/dt + sum_j A_ij(h) p_j = 0,
    M_ij = int phi_i phi_j r dr,   A_ij(h) = (1 / 12 mu) int phi_i' phi_j' r h^3 dr.

The last node (``r = r_max``) carries a Dirichlet value, the rigid outer
solution ``p = -3 mu R dZ/dt / h^2``, so its row is not an equation. Both
matrices are assembled with Gauss-Legendre rules of ``order + 3`` points per
panel (exact for ``M``, and for ``A`` while ``h^3`` is a polynomial of degree
<= 6); they are symmetric, ``M`` positive definite and ``A`` positive
semi-definite.

With Navier slip (lengths ``b1``, ``b2`` on probe and wall) the mobility
``h^3 / 12 mu`` becomes ``h^3 f(h) / 12 mu`` (:mod:`afm_ehd.physics.slip`);
``A`` stays symmetric and positive semi-definite, and its gap derivative uses
``d(h^3 f)/dh`` in place of ``3 h^2``. Without slip the code path is the
plain ``h^3`` one.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..physics import slip as slip_law
from .grid import RadialGrid

__all__ = ["ReynoldsDiscretisation"]


@dataclass(frozen=True, eq=False)
class ReynoldsDiscretisation:
    """Mass and stiffness matrices of the Reynolds equation on a Lobatto grid.

    Parameters
    ----------
    grid : RadialGrid
        A ``kind="lobatto"`` grid (continuous pressure).
    viscosity : float
        Liquid viscosity mu [Pa s].
    slip : (float, float) or None
        Navier slip lengths ``(b_probe, b_wall)`` [m], each >= 0; None
        (default) or both zero: no slip.
    """

    grid: RadialGrid
    viscosity: float
    slip: tuple | None = None
    mass: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        from ..physics import _checks

        if not isinstance(self.grid, RadialGrid):
            raise TypeError(f"grid must be a RadialGrid, got {type(self.grid).__name__}")
        object.__setattr__(self, "viscosity", _checks.positive("viscosity", self.viscosity, "Pa s"))
        if self.grid.kind != "lobatto":
            raise ValueError("the Reynolds discretisation needs a continuous (kind='lobatto') grid")
        object.__setattr__(self, "mass", self.grid.mass_matrix())
        if self.slip is not None:
            if len(self.slip) != 2:
                raise ValueError(f"slip must be (b_probe, b_wall) [m], got {self.slip!r}")
            b = tuple(_checks.non_negative(name, v, "m") for name, v in zip(("slip[0]", "slip[1]"), self.slip))
            object.__setattr__(self, "slip", b if any(b) else None)

    def at_quadrature(self, nodal: np.ndarray) -> np.ndarray:
        """Interpolate nodal values to the quadrature points, shape (P, q)."""
        q = self.grid.quadrature
        nodal = np.asarray(nodal, dtype=float)
        if nodal.shape != (self.grid.size,):
            raise ValueError(f"nodal values must have shape ({self.grid.size},) (one per grid node), "
                             f"got {nodal.shape}")
        return np.einsum("pqn,pn->pq", q.basis, nodal[self.grid.panel_dofs])

    @cached_property
    def _at_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dense maps from nodal values to values and radial derivatives at the quadrature points,
        (P q, N) each, and the weights ``r dr / 12 mu`` there."""
        g, q = self.grid, self.grid.quadrature
        P, nq, n = q.basis.shape
        rows = np.arange(P * nq).reshape(P, nq)
        interp, deriv = np.zeros((P * nq, g.size)), np.zeros((P * nq, g.size))
        for p in range(P):
            interp[np.ix_(rows[p], g.panel_dofs[p])] = q.basis[p]
            deriv[np.ix_(rows[p], g.panel_dofs[p])] = q.dbasis[p]
        return interp, deriv, q.weights_r.ravel()

    def mobility(self, gap_at_points):
        """Flow mobility ``h^3 f / 12 mu`` [m^3/(Pa s)] at the quadrature points (``f`` the slip flux
        factor of :mod:`afm_ehd.physics.slip`, 1 without slip): the one place it is written, shared by
        :meth:`stiffness` and :meth:`stiffness_times`; :meth:`stiffness_gap_derivative` has its
        derivative."""
        if self.slip is None:
            # h * h * h, not h ** 3: numpy's float power is a pow() call per element, 2.5x the two products
            # (the residual's hot path: one call per Newton iteration); the same value to 1 ulp
            return gap_at_points * gap_at_points * gap_at_points / (12.0 * self.viscosity)
        return slip_law.mobility(gap_at_points, self.viscosity, *self.slip)

    def stiffness_times(self, gap: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """``A(h) p`` [m^3/s] without forming ``A`` (the residual's need; same sums up to round-off).

        ``gap`` and ``pressure`` are nodal float arrays (not checked: the solvers' inner loop).
        """
        interp, deriv, wr = self._at_points
        return deriv.T @ (wr * self.mobility(interp @ gap) * (deriv @ pressure))

    @cached_property
    def _free_rows(self):
        """(interp, deriv, the free rows of ``deriv.T`` contiguous, ``r dr / 12 mu``) for
        :meth:`stiffness_times_free`."""
        interp, deriv, wr = self._at_points
        return interp, deriv, np.ascontiguousarray(deriv.T[:-1]), wr / (12.0 * self.viscosity)

    def stiffness_times_free(self, gap: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """The free rows of :meth:`stiffness_times`, ``(A(h) p)[:-1]`` [m^3/s] (the Reynolds residual's rows).

        The same sums as ``stiffness_times(gap, pressure)[:-1]`` up to round-off (the viscosity folded into
        the weights), without computing the Dirichlet row. Not checked: the solvers' inner loop.
        """
        interp, deriv, dt_free, wr_mu = self._free_rows
        hq = interp @ gap
        if self.slip is None:
            return dt_free @ (hq * hq * hq * wr_mu * (deriv @ pressure))
        return dt_free @ (self._at_points[2] * self.mobility(hq) * (deriv @ pressure))

    def linearised_times(self, gap: np.ndarray, pressure: np.ndarray, dpressure: np.ndarray,
                         dgap: np.ndarray) -> np.ndarray:
        """``A(h) dp + (d(A(h) p)/dh) dh`` [m^3/s] for columns ``dp``, ``dh`` (N x m) without forming a matrix:
        the Reynolds rows' Jacobian times directions (the forward sensitivities' need)."""
        return self.linearised_apply(self.linearisation(gap, pressure), dpressure, dgap)

    @cached_property
    def _sparse_maps(self):
        """:attr:`_at_points`' maps as CSR matrices (a row holds one panel's nodes: 1/18 of the dense
        entries on a default grid), and the derivative map's transpose."""
        from scipy import sparse

        interp, deriv, _ = self._at_points
        return sparse.csr_matrix(interp), sparse.csr_matrix(deriv), sparse.csr_matrix(deriv.T)

    def linearisation(self, gap: np.ndarray, pressure: np.ndarray) -> tuple:
        """What :meth:`linearised_apply` needs of the state (gap and pressure, nodal): the weighted mobility
        and its gap derivative times the pressure slope at the quadrature points, computed once per state."""
        interp, deriv, _ = self._sparse_maps
        wr = self._at_points[2]
        hq = interp @ gap
        dp_q = deriv @ pressure
        if self.slip is None:
            dmob = 3.0 * hq * hq / (12.0 * self.viscosity)
        else:
            dmob = slip_law.mobility_gap_derivative(hq, self.viscosity, *self.slip)
        return (wr * self.mobility(hq))[:, None], (wr * dmob * dp_q)[:, None]

    def linearised_apply(self, lin: tuple, dpressure: np.ndarray, dgap: np.ndarray) -> np.ndarray:
        """``A(h) dp + (d(A(h) p)/dh) dh`` (N x m) at the state of ``lin`` (:meth:`linearisation`)."""
        interp, deriv, deriv_t = self._sparse_maps
        return deriv_t @ (lin[0] * (deriv @ dpressure) + lin[1] * (interp @ dgap))

    @cached_property
    def _panel_products(self):
        """Per-panel basis products at the quadrature points, ``(P, q, n*n)``: ``phi_i' phi_j'`` (the
        stiffness) and ``phi_i' phi_j`` (its gap derivative), so that each panel's local matrix is one
        row-times-matrix product (the three-operand einsum spent 8x the time on its own bookkeeping)."""
        q = self.grid.quadrature
        P, nq, n = q.basis.shape
        dd = (q.dbasis[:, :, :, None] * q.dbasis[:, :, None, :]).reshape(P, nq, n * n)
        db = (q.dbasis[:, :, :, None] * q.basis[:, :, None, :]).reshape(P, nq, n * n)
        return dd, db

    def stiffness_pair(self, gap: np.ndarray, pressure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`stiffness`, :meth:`stiffness_gap_derivative`) at nodal gaps and pressures [m^3/(Pa s)],
        [m^2/s]: the Newton matrix's Reynolds rows in one pass (the same sums up to round-off).

        ``gap`` and ``pressure`` are nodal float arrays (not checked: the solvers' Jacobian).
        """
        g = self.grid
        P, nq, n = g.quadrature.basis.shape
        interp, deriv, wr = self._at_points
        hq = interp @ gap
        dpq = deriv @ pressure
        if self.slip is None:
            mu12 = 12.0 * self.viscosity
            mob = hq * hq * hq / mu12
            dmob = 3.0 * hq * hq / mu12
        else:
            mob = self.mobility(hq)
            dmob = slip_law.mobility_gap_derivative(hq, self.viscosity, *self.slip)
        dd, db = self._panel_products
        a_loc = np.matmul((wr * mob).reshape(P, 1, nq), dd)
        ja_loc = np.matmul((wr * dmob * dpq).reshape(P, 1, nq), db)
        return g.assemble(a_loc), g.assemble(ja_loc)

    def stiffness(self, gap: np.ndarray) -> np.ndarray:
        """``A(h)`` [m^3/(Pa s)] for nodal gaps ``h`` [m]."""
        return self.grid.stiffness_matrix(self.mobility(self.at_quadrature(gap)))

    def stiffness_gap_derivative(self, gap: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """Jacobian ``d(A(h) p)_i / d h_j`` [m^2/s] at nodal gaps ``h`` and pressures ``p``."""
        g, q = self.grid, self.grid.quadrature
        hq = self.at_quadrature(gap)
        pressure = np.asarray(pressure, dtype=float)
        if pressure.shape != (g.size,):
            raise ValueError(f"pressure must have shape ({g.size},) (one per grid node), got {pressure.shape}")
        dpq = np.einsum("pqn,pn->pq", q.dbasis, pressure[g.panel_dofs])
        if self.slip is None:
            coef = q.weights_r * 3.0 * hq**2 * dpq / (12.0 * self.viscosity)  # d mobility / dh
        else:
            coef = q.weights_r * slip_law.mobility_gap_derivative(hq, self.viscosity, *self.slip) * dpq
        return g.assemble(np.einsum("pq,pqi,pqj->pij", coef, q.dbasis, q.basis))
