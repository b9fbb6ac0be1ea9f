"""The pressure-to-deflection operator on a :class:`~afm_ehd.numerics.grid.RadialGrid`.

Given nodal pressures ``p_j`` (piecewise-polynomial interpolant on the grid,
zero beyond ``r_max``) the operator returns the exact deflection of that
interpolant at any target radii, ``w(r_t) = sum_j K_tj p_j``, with

``w(r) = int_0^inf C(k) p~(k) J0(k r) k dk``.

How the matrix ``K`` is built, by wall type (``C`` the compliance, ``E*`` the
plane-strain modulus):

* **Half-space** (``C = 2 / (E* k)``): in real space with the exact ring-load
  kernel ``w(r) = (1/E*) int g(r, s) p(s) ds``, ``g = (4/pi) s K(m) / (r + s)``.
  Nothing is truncated in the wall, so the slow ``1/r`` far field of the
  deflection is exact, unlike a discrete Hankel transform that pins
  ``w(r_max) = 0``. The kernel's logarithmic singularity at ``s = r`` is
  integrated with a tanh-sinh rule on the two halves of the panel that holds
  the target; near panels also get tanh-sinh, far panels Gauss-Legendre.
* **Thick layer** (``L`` not small against the finest panel): the half-space
  part as above plus the finite-thickness remainder ``C - 2/(E* k)``, which
  decays like ``(kL)^2 exp(-2 k L)``; it is integrated in Hankel space up to
  ``k L = 18`` (remainder below 1e-13 of the half-space part there).
* **Very thin layer** (the 6-term Taylor series ``C = sum c_n k^(2n)``
  matches ``C`` to 1e-6 up to the grid's band limit, so it is exact to
  about that over every wavenumber the grid carries): ``k^2 -> -laplacian`` makes it a
  local differential operator ``w = sum c_n (-laplacian)^n p`` applied with
  the grid's spectral differentiation matrices -- no transform at all.
* **Thin layer** (in between): the full ``C(k)``, bounded at ``k = 0``, in
  Hankel space up to the band limit -- but only on the fine inner panels
  where the series fails, and only with sources within 60 thicknesses of
  each target (the thin-layer kernel decays like ``exp(-|r - s| / L)``);
  the coarse outer panels use the local series. Without that split the
  Hankel cost grows like ``(k_band r_max)^2`` (tens of seconds for a
  50 nm coating under a 1 mm sphere).
  Splitting off the half-space here would cancel catastrophically (the
  half-space part exceeds the answer by ``~ a / L``), which is why the
  method switches.
* **Rigid**: zero.

The Hankel-space integrals use composite Gauss-Legendre rules in ``k`` with
three oscillation periods of ``J0(k r_t) J0(k s)`` per 16-point panel, and
Gauss-Legendre in ``s`` per grid panel, sized to the phase ``k_max`` times
the panel length.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import special

from ..physics.elasticity import halfspace_ring_kernel, layer_compliance, layer_compliance_series
from . import quadrature as quad
from .grid import RadialGrid
from ..physics import _checks

__all__ = ["DeflectionOperator", "build_deflection_operator", "WallResponse", "fixed_series_panels"]

#: Remainder C - 2/(E* k) is integrated up to k L = this value.
REMAINDER_KL_MAX = 18.0
#: The local Taylor-series operator is used when the series matches C(k) to
#: this relative accuracy at the grid's band limit (its radius of convergence
#: is |kL| ~ 0.74 at nu = 1/2, so this means kL <~ 0.23 there, ~0.5 at nu = 0).
SERIES_RTOL = 1e-6
#: ... relaxed to this where C(0) >= C(k_band) / 2 (compressible, Winkler-dominated layers).
SERIES_RTOL_COMPRESSIBLE = 1e-3
SERIES_TERMS = 6
#: Poisson ratios over which :func:`fixed_series_panels` asks the series to hold.
SERIES_CHECK_NU = tuple(np.linspace(0.0, 0.5, 11))
#: Sources farther than this many thicknesses from a target are dropped from the
#: Hankel-space rows of the hybrid thin-layer operator (kernel ~ exp(-|r - s| / L)).
LOCAL_RANGE_L = 60.0
#: The half-space + remainder split is used only for k_band L above this: below it
#: the half-space part exceeds the answer by ~1 / (k_band L) and would cancel.
SPLIT_MIN_KL = 2.0
#: A panel closer to the target than this many panel lengths is "near".
NEAR_FACTOR = 1.0
#: Gauss points per far panel, in excess of the panel order.
FAR_EXTRA_POINTS = 8
#: Gauss points per k-panel and periods of the fastest oscillation per k-panel
#: (16 Gauss points integrate 3 periods of an oscillation to ~1e-14), and the
#: fewest k-panels (slowly oscillating rules still resolve the weight's shape).
K_PANEL_POINTS = 32
K_PANEL_PERIODS = 8.0
MIN_K_PANELS = 8
#: Gauss points per grid panel in the s-integrals ``int phi_j(s) J0(k s) s ds``:
#: this many per radian of the phase ``k_max * panel length``, plus the panel
#: order plus S_EXTRA_POINTS. Gauss-Legendre needs only ~1/2 point per radian
#: of an oscillation once it spans a few periods, so 0.6 is converged: against
#: a rule with 2.6 points per radian and 1 period per k-panel the operators of
#: the study's layers agree to 3e-11 of their largest entry, as with the
#: earlier 1.3 points per radian and 2 periods, at a third of the J0 evaluations
#: (tests/test_deflection.py checks the agreement).
S_POINTS_PER_RADIAN = 0.6
S_EXTRA_POINTS = 6
#: Blocks of wavenumbers with their own s-rules in the Hankel transforms of the basis (see _basis_hankel).
K_BLOCKS = 8


def _square(x: float) -> float:
    return x * x  # float ** 2 raises OverflowError; x * x gives inf


@dataclass(frozen=True)
class WallResponse:
    """What the operator builder needs to know about a wall (duck-typed by walls).

    Parameters
    ----------
    compliance : callable
        ``k -> C(k)`` [m^3/N], vectorised.
    plane_strain_modulus : float or None
        ``E*`` [Pa], > 0 (``inf`` allowed: rigid), of the half-space the wall
        tends to at short wavelength; None for a rigid wall.
    thickness : float or None
        Layer thickness [m], > 0; None for a half-space (or rigid wall).
    youngs_modulus, poisson_ratio : float or None
        E [Pa] (> 0) and nu (in (-1, 0.5]) of a layer, for its local series
        operator; None otherwise.

    Raises
    ------
    TypeError, ValueError
        For a non-callable compliance or an invalid value, naming it.
    """

    compliance: object
    plane_strain_modulus: float | None
    thickness: float | None
    youngs_modulus: float | None = None
    poisson_ratio: float | None = None

    def __post_init__(self):
        from ..physics import _checks

        if not callable(self.compliance):
            raise TypeError(f"compliance must be a callable k -> C(k), got {type(self.compliance).__name__}")
        estar = self.plane_strain_modulus
        if estar is not None:
            if isinstance(estar, (bool, np.bool_)) or not isinstance(estar, (int, float, np.integer, np.floating)):
                raise TypeError(f"plane_strain_modulus must be a real number [Pa] or None, got {_checks.shown(estar)}")
            if not estar > 0:  # also rejects nan; inf is a rigid limit
                raise ValueError(f"plane_strain_modulus must be > 0 Pa (inf allowed) or None, got {_checks.shown(estar)}")
        if self.thickness is not None:
            object.__setattr__(self, "thickness", _checks.positive("thickness", self.thickness, "m"))
        if self.youngs_modulus is not None:
            object.__setattr__(self, "youngs_modulus", _checks.positive("youngs_modulus", self.youngs_modulus, "Pa"))
        if self.poisson_ratio is not None:
            object.__setattr__(self, "poisson_ratio", _checks.poisson_ratio("poisson_ratio", self.poisson_ratio))


@dataclass(frozen=True, eq=False)
class DeflectionOperator:
    """Linear map from nodal pressures [Pa] to deflections [m] at target radii.

    Attributes
    ----------
    grid : RadialGrid
        Grid of the pressure unknowns.
    targets : numpy.ndarray
        Radii [m] where the deflection is returned.
    matrix : numpy.ndarray
        ``(targets.size, grid.size)`` influence coefficients [m/Pa].
    method : str
        ``"rigid"``, ``"halfspace"``, ``"halfspace+remainder"`` or ``"hankel"``.
    n_wavenumbers : int
        Wavenumber quadrature points used (0 if none).
    k_max : float
        Upper wavenumber of the Hankel-space part [1/m] (0 if none).
    build_seconds : float
        Wall time spent building the matrix [s].
    """

    grid: RadialGrid
    targets: np.ndarray
    matrix: np.ndarray = field(repr=False)
    method: str
    n_wavenumbers: int
    k_max: float
    build_seconds: float

    def __call__(self, pressure) -> np.ndarray:
        """Deflection [m] at the targets for nodal pressures [Pa] (last axis = nodes)."""
        try:
            p = np.asarray(pressure, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"pressure must be an array of nodal pressures [Pa], got {type(pressure).__name__}") from None
        if p.ndim == 0 or p.shape[-1] != self.grid.size:
            raise ValueError(f"pressure must hold one value per grid node ({self.grid.size}) on its last axis, "
                             f"got shape {p.shape}")
        return p @ self.matrix.T

    def scaled(self, factor: float) -> "DeflectionOperator":
        """The operator of a wall ``factor`` (> 0) times more compliant (e.g. ``E_old / E_new``)."""
        from ..physics import _checks

        factor = _checks.positive("factor", factor)
        return DeflectionOperator(self.grid, self.targets, self.matrix * factor, self.method,
                                  self.n_wavenumbers, self.k_max, 0.0)


# ---------------------------------------------------------------------------
# real-space half-space part
# ---------------------------------------------------------------------------

def _halfspace_matrix(grid: RadialGrid, targets: np.ndarray) -> np.ndarray:
    """``int g(r_t, s) phi_j(s) ds`` for the unit-E* half-space kernel."""
    n_t = targets.size
    out = np.zeros((n_t, grid.size))
    ug, vg, wg = quad.gauss_legendre_unit(grid.order + FAR_EXTRA_POINTS)
    ut, vt, wt = quad.tanh_sinh_unit()
    # the basis at the far and near rules' points, the same on every panel (the map to a panel is affine)
    basis_far = quad.lagrange_basis(grid.reference_nodes, grid.barycentric, 2.0 * ug - 1.0)  # (q, n)
    basis_near = quad.lagrange_basis(grid.reference_nodes, grid.barycentric, 2.0 * ut - 1.0)
    for p in range(grid.n_panels):
        a, b = grid.edges[p], grid.edges[p + 1]
        ell = b - a
        dofs = grid.panel_dofs[p]
        dist = np.maximum(a - targets, targets - b)  # <= 0 inside
        inside = dist <= 0.0
        near = (~inside) & (dist < NEAR_FACTOR * ell)
        far = ~(inside | near)
        contrib = np.zeros((n_t, grid.order))
        if np.any(far):
            r = targets[far][:, None]
            s = a + ell * ug[None, :]
            kern = halfspace_ring_kernel(r, s, s - r)
            contrib[far] = (kern * (ell * wg)) @ basis_far
        if np.any(near):
            r = targets[near][:, None]
            below = r < a  # target left of the panel
            s = a + ell * ut[None, :]
            d = np.where(below, (a - r) + ell * ut[None, :], -((r - b) + ell * vt[None, :]))
            kern = halfspace_ring_kernel(r, s, d)
            contrib[near] = (kern * (ell * wt)) @ basis_near
        if np.any(inside):
            idx = np.nonzero(inside)[0]
            r = targets[idx][:, None]
            acc = np.zeros((idx.size, grid.order))
            # split at the target; each piece has the singularity at one end
            for length, sign in ((r - a, -1.0), (b - r, 1.0)):
                live = length[:, 0] > 0.0
                if not np.any(live):
                    continue
                lg = length[live]
                d = sign * lg * ut[None, :]
                s = r[live] + d
                kern = halfspace_ring_kernel(r[live], s, d)
                basis = grid.basis_at(p, s)  # (nt, q, n)
                acc[live] += np.einsum("tq,tqn->tn", kern * (lg * wt[None, :]), basis)
            contrib[idx] = acc
        out[:, dofs] += contrib
    return out


# ---------------------------------------------------------------------------
# Hankel-space part
# ---------------------------------------------------------------------------

def _k_rule(k_max: float, r_sum: float) -> tuple[np.ndarray, np.ndarray]:
    u, _, w = quad.gauss_legendre_unit(K_PANEL_POINTS)
    width = K_PANEL_PERIODS * 2.0 * np.pi / max(r_sum, 1e-300)
    n_panels = max(MIN_K_PANELS, int(math.ceil(k_max / width)))
    width = k_max / n_panels
    starts = width * np.arange(n_panels)
    k = (starts[:, None] + width * u[None, :]).ravel()
    wk = np.tile(width * w, n_panels)
    return k, wk


def _basis_hankel(grid: RadialGrid, k: np.ndarray, chunk: int = 1 << 21) -> np.ndarray:
    """``Phi[q, j] = int phi_j(s) J0(k_q s) s ds`` for every basis function.

    Panel by panel: each panel's points touch only its own ``order`` basis
    functions, so the products are ``(n_k, m) @ (m, order)`` (a dense product
    over all the grid's columns spent 15x the work on zeros). The s-rule of a
    panel is sized by the phase ``k ell`` of the wavenumbers it serves: the
    wavenumbers are taken in :data:`K_BLOCKS` consecutive blocks, each with the
    rule its own largest ``k`` needs (the same criterion as one rule sized by
    ``k.max()``, which spent the points of the top block on every block: the
    J0 evaluations, most of the set-up of a run, drop by 30-45 %). The
    basis is evaluated once per rule on the reference panel (the map to a
    panel is affine). ``chunk`` bounds the J0 work array (elements).
    """
    k = np.asarray(k, dtype=float)
    phi = np.zeros((k.size, grid.size))
    n_blocks = max(1, min(K_BLOCKS, k.size // K_PANEL_POINTS))
    bounds = [k.size * i // n_blocks for i in range(n_blocks + 1)]
    tops = [float(k[lo:hi].max()) for lo, hi in zip(bounds[:-1], bounds[1:])]
    reference = {}
    for p in range(grid.n_panels):
        a, b = grid.edges[p], grid.edges[p + 1]
        ell = b - a
        dofs = grid.panel_dofs[p]
        # runs of blocks that share one rule on this panel (small panels: all of them)
        runs = []
        for i, top in enumerate(tops):
            m = grid.order + S_EXTRA_POINTS + int(math.ceil(S_POINTS_PER_RADIAN * top * ell))
            if runs and runs[-1][2] == m:
                runs[-1][1] = bounds[i + 1]
            else:
                runs.append([bounds[i], bounds[i + 1], m])
        for lo, hi, m in runs:
            u, _, w = quad.gauss_legendre_unit(m)
            if m not in reference:
                reference[m] = quad.lagrange_basis(grid.reference_nodes, grid.barycentric, 2.0 * u - 1.0)
            s = a + ell * u
            wb = (ell * w * s)[:, None] * reference[m]  # (m, order)
            rows = max(1, chunk // m)
            for start in range(lo, hi, rows):
                stop = min(start + rows, hi)
                phi[start:stop, dofs] += special.j0(np.outer(k[start:stop], s)) @ wb
    return phi


#: Largest wavenumber rule the Hankel-space parts may build (about 1 GB of work arrays).
MAX_WAVENUMBERS = 200_000


def _hankel_matrix(grid: RadialGrid, targets: np.ndarray, k_times_c, k_max: float, parts=None):
    r_sum = grid.r_max + float(targets.max())
    n_k = K_PANEL_POINTS * math.ceil(k_max * r_sum / (K_PANEL_PERIODS * 2.0 * np.pi))
    if n_k > MAX_WAVENUMBERS:
        raise ValueError(f"this layer operator would need {n_k} wavenumber points (k_max = {k_max:.3g} 1/m over "
                         f"r_max + max(r) = {r_sum:.3g} m); ask for deflections closer to the load or use a "
                         "coarser grid")
    # the wavenumber rule and both Bessel matrices depend on the grid, targets and k_max, not on the wall
    key = ("hankel", grid.size, float(grid.r_max), float(k_max), targets.size, float(targets.max()))
    if parts is not None and key in parts:
        k, wk, j0t, phi = parts[key]
    else:
        k, wk = _k_rule(k_max, r_sum)
        phi = _basis_hankel(grid, k)
        j0t = special.j0(np.outer(targets, k))
        if parts is not None:
            parts[key] = (k, wk, j0t, phi)
    weights = wk * k_times_c(k)
    mat = (j0t * weights[None, :]) @ phi
    return mat, k.size


def _cached_halfspace(grid, targets, parts):
    key = ("halfspace", grid.size, float(grid.r_max), targets.size, float(targets.max()))
    if parts is None:
        return _halfspace_matrix(grid, targets)
    if key not in parts:
        parts[key] = _halfspace_matrix(grid, targets)
    return parts[key]


# ---------------------------------------------------------------------------
# public builder
# ---------------------------------------------------------------------------

def _series_ok(coef, wall, k) -> bool:
    exact = float(wall.compliance(k))
    # where the Winkler term dominates, grid-scale content is weighted by C(0) and a
    # series error at the band edge costs little; near nu = 1/2 the series itself is the answer
    tol = SERIES_RTOL_COMPRESSIBLE if coef[0] >= 0.5 * exact else SERIES_RTOL
    return abs(np.polyval(coef[::-1], k * k) - exact) <= tol * abs(exact)


def fixed_series_panels(grid: RadialGrid, thickness: float, poisson_ratios=SERIES_CHECK_NU) -> np.ndarray:
    """Panels where a bonded layer's local series holds whatever its Poisson ratio: one mask for every nu.

    :func:`build_deflection_operator` judges the series panel by panel for
    the wall's own nu, with a tolerance that also depends on nu
    (:data:`SERIES_RTOL`, relaxed to :data:`SERIES_RTOL_COMPRESSIBLE`). A
    fit that varies nu then crosses the thresholds: a panel flips between the
    series and exact Hankel rows and the operator jumps (by up to 6e-3 of
    ``|G*|`` for a 100 nm layer at nu = 0.37, see docs/fitting_recovery.md),
    which breaks finite-difference Jacobians and stalls Levenberg-Marquardt.
    This mask keeps the series only where it matches ``C(k)`` to the strict
    :data:`SERIES_RTOL` at the panel's band limit for every nu in
    ``poisson_ratios`` (E scales out), so passing it as ``series_panels``
    gives an operator that is a smooth (analytic) function of E and nu on a
    fixed grid.

    Parameters
    ----------
    grid : RadialGrid
    thickness : float
        Layer thickness L [m], > 0.
    poisson_ratios : sequence of float
        Poisson ratios in (-1, 0.5] the series must hold for.

    Returns
    -------
    numpy.ndarray of bool
        One entry per panel.
    """
    L = _checks.positive("thickness", thickness, "m")
    k_panel = np.pi * (grid.order - 1) / grid.panel_lengths
    ok = np.ones(grid.n_panels, dtype=bool)
    for nu in poisson_ratios:
        coef = layer_compliance_series(1.0, float(nu), L, SERIES_TERMS)
        exact = layer_compliance(k_panel, 1.0, float(nu), L)
        ok &= np.abs(np.polyval(coef[::-1], k_panel * k_panel) - exact) <= SERIES_RTOL * np.abs(exact)
    return ok


def _series_matrix(grid: RadialGrid, coef) -> np.ndarray:
    neg_lap = -grid.laplacian_matrix()
    local = np.zeros((grid.size, grid.size))
    power = np.eye(grid.size)
    for c in coef:
        local += c * power
        power = neg_lap @ power
    return local


def build_deflection_operator(grid: RadialGrid, wall: WallResponse, targets=None, *,
                              parts: dict | None = None, series_panels=None) -> DeflectionOperator:
    """Influence matrix of ``wall`` for pressures on ``grid``.

    Parameters
    ----------
    grid : RadialGrid
        Grid carrying the pressure.
    wall : WallResponse
        Compliance description (walls provide it as ``wall.response``).
    targets : array_like, optional
        Radii [m] where the deflection is wanted; the grid nodes by default.
    parts : dict, optional
        A cache owned by the caller for the wall-independent pieces on this
        grid (the unit half-space matrix, the wavenumber rules and Bessel
        matrices of the Hankel-space parts). Pass the same dict to rebuild
        operators for other nu (or E) on the same grid: a layer's operator
        then costs one matrix product instead of the Bessel evaluations.
        Use one dict per grid.
    series_panels : array_like of bool, optional
        For a thin layer: which panels use the local series (one entry per
        panel), instead of judging each panel for this wall's nu. Pass
        :func:`fixed_series_panels` to make operators at different nu on the
        same grid one smooth family (fits).

    Returns
    -------
    DeflectionOperator
    """
    t0 = time.perf_counter()
    targets = _checked_targets(grid, wall, targets)
    estar = wall.plane_strain_modulus
    if estar is None:
        mat = np.zeros((targets.size, grid.size))
        return DeflectionOperator(grid, targets, mat, "rigid", 0, 0.0, time.perf_counter() - t0)
    L = wall.thickness
    if L is None:
        mat = _cached_halfspace(grid, targets, parts) / estar
        return DeflectionOperator(grid, targets, mat, "halfspace", 0, 0.0, time.perf_counter() - t0)
    k_rem = REMAINDER_KL_MAX / L
    same = targets.size == grid.size and np.array_equal(targets, grid.nodes)
    r_span = grid.r_max + float(targets.max())
    # the Hankel-space parts cost ~ (k_max * r_span)^2 J0 evaluations: the split
    # (half-space + remainder up to 18/L) beats the thin-layer routes when L is
    # only a little below the finest panel's scale
    cost_split = _square(k_rem * r_span)  # inf, not OverflowError, for absurdly thin layers
    if wall.youngs_modulus is not None and k_rem > grid.band_limit:
        thin = _thin_layer_operator(grid, wall, targets, parts, series_panels, L, same, cost_split, t0)
        if thin is not None:
            return thin
    if k_rem <= grid.band_limit or (cost_split < _square(grid.band_limit * r_span)
                                    and L * grid.band_limit > SPLIT_MIN_KL):
        def k_times_remainder(k):
            return k * wall.compliance(k) - 2.0 / estar
        hs = _cached_halfspace(grid, targets, parts) / estar
        rem, nk = _hankel_matrix(grid, targets, k_times_remainder, k_rem, parts)
        mat = hs + rem
        method, k_max = "halfspace+remainder", k_rem
    else:
        def k_times_c(k):
            return k * wall.compliance(k)
        k_max = grid.band_limit
        mat, nk = _hankel_matrix(grid, targets, k_times_c, k_max, parts)
        method = "hankel"
    return DeflectionOperator(grid, targets, mat, method, nk, k_max, time.perf_counter() - t0)

def _checked_targets(grid, wall, targets) -> np.ndarray:
    """The target radii [m] (a copy; the grid nodes for None), grid and wall types checked."""
    if not isinstance(grid, RadialGrid):
        raise TypeError(f"grid must be a RadialGrid, got {type(grid).__name__}")
    if not isinstance(wall, WallResponse):
        hint = " (pass wall.response)" if isinstance(getattr(wall, "response", None), WallResponse) else ""
        raise TypeError(f"wall must be a WallResponse{hint}, got {type(wall).__name__}")
    if targets is None:
        targets = grid.nodes.copy()
    else:
        try:
            targets = np.atleast_1d(np.asarray(targets, dtype=float)).ravel().copy()
        except (TypeError, ValueError):
            raise TypeError(f"targets must be an array of radii [m], got {type(targets).__name__} {_checks.shown(targets)}") from None
        if targets.size == 0:
            raise ValueError("targets must hold at least one radius [m] (or be None for the grid nodes)")
    if np.any(targets < 0) or not np.all(np.isfinite(targets)):
        bad = targets[~((targets >= 0) & np.isfinite(targets))][0]
        raise ValueError(f"target radii r must be finite and >= 0 m, found {float(bad)!r}")
    return targets


def _thin_layer_operator(grid, wall, targets, parts, series_panels, L, same, cost_split, t0):
    """The operator of a layer thinner than the grid resolves (the local series on every panel, or exact
    Hankel rows on the fine inner panels with the series outside), or None where the split of the
    half-space and a remainder costs less."""
    coef = layer_compliance_series(wall.youngs_modulus, wall.poisson_ratio, L, SERIES_TERMS)
    # the series is judged panel by panel, at each panel's own band limit
    k_panel = np.pi * (grid.order - 1) / grid.panel_lengths
    if series_panels is None:
        valid = np.array([_series_ok(coef, wall, k) for k in k_panel])
    else:
        valid = np.asarray(series_panels, dtype=bool).ravel()
        if valid.size != grid.n_panels:
            raise ValueError(f"series_panels must hold one flag per grid panel ({grid.n_panels}), "
                             f"got {valid.size}")
    if np.all(valid):
        mat = _series_matrix(grid, coef)
        mat = mat if same else grid.interpolation_matrix(targets) @ mat
        return DeflectionOperator(grid, targets, mat, "local-series", 0, 0.0, time.perf_counter() - t0)
    r_inner = float(grid.edges[1:][~valid].max()) if np.any(valid) else grid.r_max
    r_cut = max(r_inner + LOCAL_RANGE_L * L, 20.0 * (grid.length_scale or 0.0), 2.0 * r_inner)
    cost_thin = _square(grid.band_limit * (min(r_cut, grid.r_max) + min(r_inner, float(targets.max()))))
    if cost_split < cost_thin and L * grid.band_limit > SPLIT_MIN_KL:
        return None  # the split below is cheaper
    if np.any(valid):
        # fine inner panels: exact Hankel-space rows, with only the sources within
        # LOCAL_RANGE_L thicknesses (the thin-layer kernel decays like exp(-|r - s| / L));
        # coarse outer panels: the local series
        # (sources are cut where the pressure has decayed too, 20 length scales, so the
        # band-limited Hankel rows do not ring off a truncation jump)
        last = int(np.searchsorted(grid.edges, r_cut, side="left"))
        last = min(max(last, int(np.searchsorted(grid.edges, r_inner)) + 1), grid.n_panels)
        sub = RadialGrid(grid.edges[:last + 1], order=grid.order, kind=grid.kind)
        inner_rows = np.nonzero(grid.nodes <= r_inner)[0]
        mat = _series_matrix(grid, coef)
        hk, nk = _hankel_matrix(sub, grid.nodes[inner_rows], lambda k: k * wall.compliance(k), sub.band_limit,
                                parts)
        mat[inner_rows] = 0.0
        mat[np.ix_(inner_rows, np.arange(sub.size))] = hk
        mat = mat if same else grid.interpolation_matrix(targets) @ mat
        return DeflectionOperator(grid, targets, mat, "hankel+local-series", nk, sub.band_limit,
                                  time.perf_counter() - t0)
    return None

