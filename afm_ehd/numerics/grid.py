"""Radial grids of polynomial panels.

A :class:`RadialGrid` splits ``[0, r_max]`` into panels and represents a
radial function by its values at ``order`` nodes per panel, interpolated by
a polynomial on each panel. Two node families are offered:

* ``"lobatto"`` (Gauss-Lobatto-Legendre): neighbouring panels share their end
  nodes, so the interpolant is continuous and ``r = 0`` is a node -- the form
  the solvers use;
* ``"gauss"`` (Gauss-Legendre): nodes strictly inside panels, so the
  interpolant may jump at panel edges -- the form used for user-supplied
  pressures with discontinuities placed at panel edges (``breakpoints``).

Spectral accuracy on each panel is what buys accuracy per unit cost: a
smooth pressure is reproduced to ~1e-10 with 8 nodes per panel, so the
deflection operator's error is set by its quadrature, not by the
interpolation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import quadrature as quad
from ..physics import _checks

__all__ = ["RadialGrid", "PanelQuadrature", "stretched_edges", "refine_for_gap"]


@dataclass(frozen=True, eq=False)
class PanelQuadrature:
    """Quadrature points of every panel, shape ``(P, q)``, with the local basis there.

    Attributes
    ----------
    basis, dbasis : ndarray
        ``(P, q, order)`` basis values and radial derivatives [1/m].
    weights_r : ndarray
        Quadrature weights times ``r`` [m^2].
    r : ndarray
        Radii of the points [m].
    """

    basis: np.ndarray
    dbasis: np.ndarray
    weights_r: np.ndarray
    r: np.ndarray


#: Most panels a grid may have (guards against a typo'd core_panel exhausting memory).
MAX_PANELS = 20_000


def stretched_edges(
    length_scale: float,
    r_max: float,
    *,
    core: float = 4.0,
    core_panel: float = 0.5,
    growth: float = 1.5,
    breakpoints=(),
    grading_levels: int = 12,
) -> np.ndarray:
    """Panel edges: uniform core, geometric growth beyond, graded at breakpoints.

    Parameters
    ----------
    length_scale : float
        Radius over which the pressure varies [m] (``sqrt(2 R D)`` for a
        sphere at gap ``D``).
    r_max : float
        Outer radius of the grid [m].
    core : float
        Extent of the uniform core in units of ``length_scale``.
    core_panel : float
        Panel width in the core in units of ``length_scale``.
    growth : float
        Ratio of successive panel widths beyond the core (> 1).
    breakpoints : sequence of float
        Radii [m] where the represented function may be discontinuous or
        singular (edge of a loaded disc, of a Hertz contact). Each becomes a
        panel edge with panels halving in width towards it
        ``grading_levels`` times on both sides, which restores exponential
        convergence for square-root and jump singularities.
    """
    from ..physics import _checks

    ell = _checks.positive("length_scale", length_scale, "m")
    r_max = _checks.positive("r_max", r_max, "m")
    core = _checks.positive("core", core)
    core_panel = _checks.positive("core_panel", core_panel)
    growth = _checks.real_number("growth", growth)
    if not growth > 1.0:
        raise ValueError(f"growth must be > 1 (ratio of successive panel widths), got {_checks.shown(growth)}")
    if isinstance(grading_levels, bool) or int(grading_levels) != grading_levels or not 0 <= grading_levels <= 60:
        raise ValueError(f"grading_levels must be an integer in [0, 60], got {_checks.shown(grading_levels)}")
    if min(core, r_max / ell) / core_panel > MAX_PANELS:
        raise ValueError(f"core / core_panel = {core / core_panel:.3g} would need more than {MAX_PANELS} panels")
    core_edge = min(core * ell, r_max)
    n_core = max(1, int(np.ceil(core_edge / (core_panel * ell) - 1e-9)))
    edges = list(np.linspace(0.0, core_edge, n_core + 1))
    width = core_edge / n_core
    r = core_edge
    while r < r_max * (1 - 1e-12):
        width *= growth
        r_next = r + width
        if r_next > r_max or (r_max - r_next) < 0.5 * width * growth:
            r_next = r_max
        edges.append(r_next)
        r = r_next
    edges = np.array(edges)
    if np.ndim(breakpoints) == 0:
        breakpoints = (breakpoints,)
    for i, b in enumerate(breakpoints):
        b = _checks.real_number(f"breakpoints[{i}]", b)
        if not (0.0 < b < r_max):
            raise ValueError(f"breakpoints must lie in (0, r_max={_checks.shown(r_max)}) m, got {_checks.shown(b)}")
        left = edges[edges < b * (1 - 1e-12)].max()
        right_candidates = edges[edges > b * (1 + 1e-12)]
        right = right_candidates.min()
        new = [b]
        for j in range(1, grading_levels + 1):
            new.append(b - (b - left) * 0.5**j)
            new.append(b + (right - b) * 0.5**j)
        edges = np.union1d(edges, new)
    return edges


@dataclass(frozen=True, eq=False)
class RadialGrid:  # noqa: PLR0904
    """Piecewise-polynomial representation of radial functions on ``[0, r_max]``.

    Parameters
    ----------
    edges : array_like
        Increasing panel edges [m], starting at 0.
    order : int
        Nodes per panel (polynomial degree ``order - 1``), >= 2.
    kind : {"lobatto", "gauss"}
        Node family (see module docstring).
    length_scale : float, optional
        The length scale the grid was built for [m]; kept for reference.
    """

    edges: np.ndarray
    order: int = 8
    kind: str = "lobatto"
    length_scale: float | None = None
    nodes: np.ndarray = field(init=False, repr=False)
    panel_nodes: np.ndarray = field(init=False, repr=False)
    panel_dofs: np.ndarray = field(init=False, repr=False)
    reference_nodes: np.ndarray = field(init=False, repr=False)
    reference_weights: np.ndarray = field(init=False, repr=False)
    barycentric: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        from ..physics import _checks

        try:
            edges = np.asarray(self.edges, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"edges must be an array of radii [m], got {type(self.edges).__name__} "
                            f"{_checks.shown(self.edges)}") from None
        if (edges.ndim != 1 or edges.size < 2 or edges[0] != 0.0 or not np.all(np.isfinite(edges))
                or not np.all(np.diff(edges) > 0)):
            raise ValueError("edges must be a finite, strictly increasing 1-D array starting at 0 m")
        if edges.size - 1 > MAX_PANELS:
            raise ValueError(f"a grid may have at most {MAX_PANELS} panels, got {edges.size - 1}")
        if self.kind not in ("lobatto", "gauss"):
            raise ValueError(f"kind must be 'lobatto' or 'gauss', got {_checks.shown(self.kind)}")
        if isinstance(self.order, bool) or not isinstance(self.order, (int, np.integer)) or not 2 <= self.order <= 40:
            raise ValueError(f"order (nodes per panel) must be an integer in [2, 40], got {_checks.shown(self.order)}")
        n = int(self.order)
        if self.length_scale is not None:
            object.__setattr__(self, "length_scale", _checks.positive("length_scale", self.length_scale, "m"))
        if self.kind == "lobatto":
            xr, wr = quad.gauss_lobatto_reference(n)
        else:
            xr, wr = quad.gauss_reference(n)
        a, b = edges[:-1], edges[1:]
        pn = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * xr[None, :]
        n_panels = a.size
        if self.kind == "lobatto":
            pn[:, 0] = a
            pn[:, -1] = b
            dofs = np.arange(n_panels)[:, None] * (n - 1) + np.arange(n)[None, :]
            nodes = np.concatenate([pn[:, :-1].ravel(), [b[-1]]])
        else:
            dofs = np.arange(n_panels * n).reshape(n_panels, n)
            nodes = pn.ravel()
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "order", n)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "panel_nodes", pn)
        object.__setattr__(self, "panel_dofs", dofs)
        object.__setattr__(self, "reference_nodes", xr)
        object.__setattr__(self, "reference_weights", wr)
        object.__setattr__(self, "barycentric", quad.barycentric_weights(xr))

    # -- construction ------------------------------------------------------
    @classmethod
    def stretched(cls, length_scale: float, r_max: float, *, order: int = 8, kind: str = "lobatto", **edge_options):
        """Grid with a uniform core and geometrically growing panels; see :func:`stretched_edges`."""
        edges = stretched_edges(length_scale, r_max, **edge_options)
        return cls(edges, order=order, kind=kind, length_scale=float(length_scale))

    # -- sizes -------------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of unknowns (nodal values)."""
        return self.nodes.size

    @property
    def n_panels(self) -> int:
        return self.edges.size - 1

    @property
    def r_max(self) -> float:
        return float(self.edges[-1])

    @property
    def panel_lengths(self) -> np.ndarray:
        return np.diff(self.edges)

    @property
    def band_limit(self) -> float:
        """Largest wavenumber [1/m] the finest panels resolve, ``pi (order - 1) / min panel``."""
        return np.pi * (self.order - 1) / float(self.panel_lengths.min())

    # -- operations ----------------------------------------------------------
    def basis_at(self, panel: int, r) -> np.ndarray:
        """Values of panel ``panel``'s local Lagrange basis at radii ``r``: shape ``r.shape + (order,)``.

        ``panel`` is an integer in ``[0, n_panels)``; ``r`` may lie outside
        the panel (the polynomial is extrapolated).
        """
        if isinstance(panel, (bool, np.bool_)) or not isinstance(panel, (int, np.integer)) \
                or not 0 <= panel < self.n_panels:
            raise ValueError(f"panel must be an integer in [0, {self.n_panels}), got {_checks.shown(panel)}")
        a, b = self.edges[panel], self.edges[panel + 1]
        x = (2.0 * np.asarray(r, dtype=float) - (a + b)) / (b - a)
        return quad.lagrange_basis(self.reference_nodes, self.barycentric, x)

    def interpolation_matrix(self, r) -> np.ndarray:
        """Matrix ``M`` with ``f(r) = M @ f_nodes`` for radii ``0 <= r <= r_max``."""
        try:
            r = np.atleast_1d(np.asarray(r, dtype=float))
        except (TypeError, ValueError):
            raise TypeError(f"r must be an array of radii [m], got {type(r).__name__} {_checks.shown(r)}") from None
        if not np.all(np.isfinite(r)) or np.any(r < 0) or np.any(r > self.r_max * (1 + 1e-12)):
            bad = r[~(np.isfinite(r) & (r >= 0) & (r <= self.r_max * (1 + 1e-12)))].ravel()[0]
            raise ValueError(f"r must be finite and lie in [0, r_max={_checks.shown(self.r_max)}] m, found {float(bad)!r}")
        panel = np.clip(np.searchsorted(self.edges, r, side="right") - 1, 0, self.n_panels - 1)
        out = np.zeros((r.size, self.size))
        for p in np.unique(panel):
            sel = panel == p
            out[np.ix_(sel, self.panel_dofs[p])] += self.basis_at(p, r[sel])
        return out

    def interpolate(self, values, r) -> np.ndarray:
        """Evaluate the interpolant of nodal ``values`` (one per node on the first axis) at radii ``r``."""
        try:
            values = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"values must be an array of nodal values, got {type(values).__name__}") from None
        if values.ndim == 0 or values.shape[0] != self.size:
            raise ValueError(f"values must hold one value per grid node ({self.size}), got shape {values.shape}")
        return self.interpolation_matrix(r) @ values

    def derivative_matrix(self) -> np.ndarray:
        """Matrix ``D`` with ``f'(r_i) ~ (D @ f_nodes)_i`` (panel-wise exact for the interpolant).

        At a node shared by two panels (Lobatto grids) the two one-sided
        derivatives are averaged.
        """
        dref = _differentiation_matrix(self.reference_nodes)
        out = np.zeros((self.size, self.size))
        count = np.zeros(self.size)
        for p in range(self.n_panels):
            dofs = self.panel_dofs[p]
            out[np.ix_(dofs, dofs)] += dref * (2.0 / self.panel_lengths[p])
            count[dofs] += 1.0
        return out / count[:, None]

    # -- Galerkin (weak-form) building blocks ------------------------------------
    @cached_property
    def quadrature(self) -> "PanelQuadrature":
        """Gauss-Legendre points per panel with the basis and its derivative there (order + 3 points)."""
        n = self.order
        u, _, w = quad.gauss_legendre_unit(n + 3)
        xq = 2.0 * u - 1.0
        basis = quad.lagrange_basis(self.reference_nodes, self.barycentric, xq)
        dref = quad.lagrange_derivative(self.reference_nodes, self.barycentric, xq)
        a, ell = self.edges[:-1], self.panel_lengths
        r_q = a[:, None] + ell[:, None] * u[None, :]
        wr_q = ell[:, None] * w[None, :] * r_q
        dbasis = dref[None, :, :] * (2.0 / ell)[:, None, None]
        return PanelQuadrature(np.broadcast_to(basis, (self.n_panels,) + basis.shape), dbasis, wr_q, r_q)

    @cached_property
    def _assembly_index(self) -> np.ndarray:
        dofs = self.panel_dofs
        return (dofs[:, :, None] * self.size + dofs[:, None, :]).ravel()

    def assemble(self, local: np.ndarray) -> np.ndarray:
        """Sum per-panel ``(P, order, order)`` matrices into the global ``(N, N)`` matrix."""
        # bincount adds in the same order as np.add.at did (bitwise the same sums), 10x faster
        flat = np.bincount(self._assembly_index, weights=np.ravel(local), minlength=self.size * self.size)
        return flat.reshape(self.size, self.size)

    def mass_matrix(self) -> np.ndarray:
        """``M_ij = int phi_i phi_j r dr`` [m^2], exact."""
        q = self.quadrature
        return self.assemble(np.einsum("pq,pqi,pqj->pij", q.weights_r, q.basis, q.basis))

    def stiffness_matrix(self, coefficient=None) -> np.ndarray:
        """``A_ij = int a(r) phi_i' phi_j' r dr``; ``coefficient`` gives ``a`` at the quadrature points (P, q)."""
        q = self.quadrature
        if coefficient is not None and np.ndim(coefficient) and np.shape(coefficient) != q.weights_r.shape:
            raise ValueError(f"coefficient must have the quadrature shape {q.weights_r.shape} (panels x points), "
                             f"got {np.shape(coefficient)}")
        coef = q.weights_r if coefficient is None else q.weights_r * coefficient
        return self.assemble(np.einsum("pq,pqi,pqj->pij", coef, q.dbasis, q.dbasis))

    def laplacian_matrix(self) -> np.ndarray:
        """Matrix of the axisymmetric Laplacian ``f'' + f'/r`` at the nodes.

        Lobatto grids use the Galerkin form ``M^-1 (-A + boundary flux at
        r_max)``. It is kept pure on purpose: ``M @ laplacian`` is then
        symmetric, so energies such as ``<p, K p>`` -- which set the storage
        modulus -- are reproduced to the quadrature's accuracy; replacing the
        axis rows by a more accurate collocation formula broke that symmetry
        and cost two digits in G'. Gauss grids (discontinuous) use
        collocation within each panel, with the first panel re-interpolated
        in ``u = r^2`` (radial functions are even in ``r``).
        """
        if self.kind == "lobatto":
            # weak form: int phi_i lap(f) r dr = -int phi_i' f' r dr + [phi_i r f']_{r_max}
            weak = -self.stiffness_matrix()
            weak[-1] += self.r_max * self.derivative_matrix()[-1]
            return np.linalg.solve(self.mass_matrix(), weak)
        d = self.derivative_matrix()
        lap = d @ d + d / self.nodes[:, None]
        dofs = self.panel_dofs[0]
        u = self.panel_nodes[0] ** 2
        du = _differentiation_matrix(u)
        lap[dofs] = 0.0
        lap[np.ix_(dofs, dofs)] = 4.0 * (u[:, None] * (du @ du) + du)
        return lap

    def area_weights(self) -> np.ndarray:
        """Weights ``W`` with ``2 pi int_0^r_max f(r) r dr = W @ f_nodes``.

        Exact for the interpolant (degree ``order - 1`` times ``r``) whenever
        the panel rule is exact to degree ``order``: true for ``order >= 3``
        (Lobatto) and every ``order`` (Gauss).
        """
        w = np.zeros(self.size)
        half = 0.5 * self.panel_lengths[:, None]
        contrib = 2.0 * np.pi * half * self.reference_weights[None, :] * self.panel_nodes
        np.add.at(w, self.panel_dofs.ravel(), contrib.ravel())
        return w


def _differentiation_matrix(x: np.ndarray) -> np.ndarray:
    """Collocation differentiation matrix of the Lagrange interpolant on distinct nodes ``x``."""
    bary = quad.barycentric_weights(x)
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    d = (bary[None, :] / bary[:, None]) / diff
    np.fill_diagonal(d, 0.0)
    np.fill_diagonal(d, -d.sum(axis=1))
    return d


def refine_for_gap(edges, radius: float, step: float, extent: float) -> np.ndarray:
    """Panel edges refined so that no panel spans more than ``step`` of gap, out to ``extent`` of gap.

    Near a paraboloid the gap grows as ``u = r^2 / 2R`` beyond the apex, so a
    pressure that varies over a gap length ``step`` (a solvation period, a
    hydration decay length) varies over a radial length ``R step / r``: the
    grid's uniform core under-resolves it wherever ``r`` is large. Up to the
    radius where ``u = extent`` each panel is as wide as the narrower of the
    given panel there and the radial length over which ``u`` grows by
    ``step``; beyond, the given edges are kept.

    Parameters
    ----------
    edges : array_like
        Increasing panel edges [m], starting at 0.
    radius : float
        Paraboloid (sphere) radius R [m].
    step : float
        Largest gap increment per panel [m].
    extent : float
        Gap increment from the apex up to which the refinement reaches [m].
    """
    from ..physics import _checks

    edges = np.asarray(edges, dtype=float)
    R = _checks.positive("radius", radius, "m")
    step = _checks.positive("step", step, "m")
    extent = _checks.positive("extent", extent, "m")
    r_end = min(math.sqrt(2.0 * R * extent), float(edges[-1]))
    if extent / step > MAX_PANELS:
        raise ValueError(f"extent / step = {extent / step:.3g} would need more than {MAX_PANELS} panels")
    two_r_step = 2.0 * R * step
    out, r = [0.0], 0.0
    while True:
        i = min(int(np.searchsorted(edges, r, side="right")) - 1, edges.size - 2)
        # sqrt(r^2 + 2 R step) - r: the radius increment over which r^2 / 2R grows by exactly step
        r += min(float(edges[i + 1] - edges[i]), two_r_step / (math.sqrt(r * r + two_r_step) + r))
        if r >= r_end:
            break
        out.append(r)
    last = out[-1] - out[-2] if len(out) > 1 else out[-1]
    # a given edge closer than half a refined panel to the last refined edge would leave a sliver
    rest = edges[edges > out[-1] + 0.5 * last]
    return np.concatenate([out, rest])
