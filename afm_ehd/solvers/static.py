"""Static equilibrium of the wall under the surface forces alone (sphere at rest).

At rest the liquid carries no pressure, and the wall deflection ``w``
balances the surface pressures at the deformed gap:

    w = K p_sf(h0 + w),   h0 = Z + r^2 / 2R.

Solved by damped Newton iteration, ``J = I - K diag(p_sf'(h))``. A solution
is accepted only if it is stable (all eigenvalues of ``J`` have positive real
part, i.e. the elastic stiffness beats the surface-force stiffness);
otherwise, or when no solution is found, :class:`SnapInError` is raised.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.surface_forces import unchecked

from .errors import SnapInError

__all__ = ["StaticEquilibrium", "static_equilibrium", "static_states", "surface_pressure", "surface_pressure_derivative"]


def _sum_laws(forces, h, method):
    # one check of the gaps for all laws, then their unchecked fast paths; a bad gap goes
    # through the checked methods, which raise the laws' own errors
    checked = not (isinstance(h, np.ndarray) and h.dtype == np.float64 and h.size
                   and float(h.min()) > 0.0 and float(h.max()) < math.inf)
    out = None
    for f in forces:
        value = (getattr(f, method) if checked else unchecked(f, method))(h)
        out = value if out is None else out + value  # 0 + value is value: the sums are unchanged
    return np.zeros_like(h) if out is None else np.asarray(out, dtype=float)


def surface_pressure(forces, h) -> np.ndarray:
    """Sum of the surface pressures [Pa] at gaps ``h``."""
    return _sum_laws(forces, h, "pressure")


def surface_pressure_derivative(forces, h) -> np.ndarray:
    """Sum of the surface-pressure gap derivatives [Pa/m] at gaps ``h``."""
    return _sum_laws(forces, h, "dpressure_dgap")


@dataclass(frozen=True)
class StaticEquilibrium:
    """Converged static state.

    Attributes
    ----------
    deflection : ndarray
        Nodal deflection w [m].
    gap : ndarray
        Nodal gap h [m].
    iterations : int
        Newton iterations used.
    stability_margin : float
        Smallest real part of the eigenvalues of ``I - K S`` (1 for no
        surface forces; <= 0 would mean unstable).
    """

    deflection: np.ndarray
    gap: np.ndarray
    iterations: int
    stability_margin: float


def static_equilibrium(K: np.ndarray, base_gap: np.ndarray, forces, *, initial=None, rtol: float = 1e-12,
                       max_iter: int = 60, check_stability: bool = True) -> StaticEquilibrium:
    """Solve ``w = K p_sf(base_gap + w)`` for the nodal deflection.

    Parameters
    ----------
    K : ndarray
        Deflection operator matrix on the grid nodes [m/Pa].
    base_gap : ndarray
        Undeformed gap ``Z + r^2 / 2R`` at the nodes [m].
    forces : sequence of surface-force laws
    initial : ndarray, optional
        Starting deflection (e.g. the solution at a neighbouring gap).
    rtol : float
        Convergence when the Newton step is below ``rtol * min(base_gap)``.
    max_iter : int
        Iteration limit.

    Raises
    ------
    SnapInError
        No stable equilibrium: the gap closes during the iteration, the
        iteration does not converge, or the solution is unstable.
    ValueError, TypeError
        Mismatched shapes, a non-positive or non-finite base gap, or an
        invalid ``rtol`` / ``max_iter``.
    """
    from ..physics import _checks

    base_gap = _checks.finite_array("base_gap", base_gap, positive_values=True)
    K = np.asarray(K, dtype=float)
    n = base_gap.size
    if base_gap.ndim != 1 or K.shape != (n, n):
        raise ValueError(f"K must be square with one row per node of base_gap ({n}), got K {K.shape} and "
                         f"base_gap {base_gap.shape}")
    rtol = _checks.positive("rtol", rtol)
    max_iter = _checks.positive_int("max_iter", max_iter)
    if initial is not None:
        initial = _checks.finite_array("initial", initial)
        if initial.shape != (n,):
            raise ValueError(f"initial must have shape ({n},) like base_gap, got {initial.shape}")
    h_min0 = float(base_gap.min())
    if not forces or not np.any(K):
        return StaticEquilibrium(np.zeros(n), base_gap.copy(), 0, 1.0)
    w = np.zeros(n) if initial is None else np.array(initial, dtype=float)
    if np.any(base_gap + w <= 0):
        w = np.zeros(n)
    eye = np.eye(n)
    scale = rtol * h_min0
    for it in range(1, max_iter + 1):
        h = base_gap + w
        res = w - K @ surface_pressure(forces, h)
        J = eye - K * surface_pressure_derivative(forces, h)[None, :]
        step = np.linalg.solve(J, -res)
        # damp so that no gap shrinks by more than half in one step
        shrink = np.where(step < 0, -step / (0.5 * h), 0.0).max()
        lam = 1.0 if shrink <= 1.0 else 1.0 / shrink
        w = w + lam * step
        if not np.all(np.isfinite(w)):
            break
        if lam == 1.0 and np.abs(step).max() <= scale:
            h = base_gap + w
            margin = 1.0
            if check_stability:
                J = eye - K * surface_pressure_derivative(forces, h)[None, :]
                margin = float(np.linalg.eigvals(J).real.min())
            if margin <= 0.0:
                raise SnapInError(
                    f"static equilibrium at apex gap {h_min0:.4g} m is unstable (stability margin {margin:.3g} <= 0): "
                    "attraction outgrows the wall's elastic stiffness (snap-in)", gap=h_min0)
            return StaticEquilibrium(w, h, it, margin)
    raise SnapInError(
        f"no static equilibrium at apex gap {h_min0:.4g} m within {max_iter} Newton iterations "
        f"(smallest gap reached {float((base_gap + w).min()) if np.all(np.isfinite(w)) else float('nan'):.3g} m): "
        "the surface attraction cannot be balanced by the wall (snap-in)", gap=h_min0)


def static_states(disc, K, gaps, forces, prev, on_snap_in, snapped, partial):
    """The static equilibrium at each gap of a group, warm-started from the previous gap.

    Shared by the elastic and viscoelastic linear-response solves: both
    linearise about the static state, descending from the largest gap so each
    Newton solve starts from its neighbour's deflection (and the first from
    ``prev = (grid, deflection)`` of the previous group, interpolated onto
    this grid).

    Parameters
    ----------
    disc : Discretisation
        Grid and base gap of the group.
    K : ndarray
        Static deflection operator [m/Pa] (relaxed one for a viscoelastic wall).
    gaps : sequence of float
        Apex gaps [m], largest first.
    forces : sequence of surface-force laws
    prev : tuple (Grid, ndarray) or None
        Grid and deflection [m] of the previous group's last gap.
    on_snap_in : {"raise", "skip"}
        A gap without a stable equilibrium raises (with ``partial()`` attached)
        or is appended to ``snapped`` and skipped.
    snapped : list
        Receives the skipped gaps [m].
    partial : callable
        Returns the rows computed so far (for the raised error).

    Yields
    ------
    (float, StaticEquilibrium)
        The gap [m] and its equilibrium.
    """
    g = disc.grid
    prev_w = None
    if prev is not None and forces:
        old_grid, old_w = prev
        inside = g.nodes <= old_grid.r_max
        prev_w = np.zeros(g.size)
        prev_w[inside] = old_grid.interpolate(old_w, g.nodes[inside])
    for D in gaps:
        try:
            eq = static_equilibrium(K, disc.base_gap(D), forces, initial=prev_w)
        except SnapInError as exc:
            if on_snap_in == "raise":
                exc.partial = partial()
                raise
            snapped.append(float(D))
            continue
        prev_w = eq.deflection
        yield D, eq
