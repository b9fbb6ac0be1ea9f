"""Small-amplitude oscillation in the frequency domain: the complex stiffness G*(D, omega).

For ``Z(t) = D + Re(dZ e^{i omega t})`` with ``|dZ| << D`` the problem is
linear about the static state (the wall deformed by the surface forces at
rest, no flow). With ``S = diag(p_sf'(h_s))`` and the deflection operator
``K``, the perturbations obey

    i omega M dh + A(h_s) dp_hd = 0                 (Reynolds, Galerkin form)
    dh = dZ 1 + dw,   dw = K (dp_hd + S dh)          (wall)

so ``dh = T (dZ 1 + K dp_hd)`` with ``T = (I - K S)^-1`` and one complex
linear solve per (gap, frequency) gives ``dp_hd``. The force is
``dF = sum W (dp_hd + S dh)`` plus the closed-form rigid far field beyond
``r_max`` (``-6 pi mu R^2 i omega dZ / h(r_max)``), and

    F = -(G' + i G'') dZ e^{i omega t}

so a rigid wall gives ``G' = 0`` and ``G'' = 6 pi mu R^2 omega / D``;
repulsive surface forces add to ``G'``, attractive ones subtract.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
from scipy import linalg, optimize

from ..physics import _checks
from ..scene.bodies import Fluid, Sphere
from ..scene.walls import WALLS, RigidWall
from ._setup import discretise
from .errors import SnapInError
from .static import static_equilibrium, surface_pressure, surface_pressure_derivative

__all__ = ["linear_response", "rigid_loss_stiffness", "characteristic_distance", "master_curves",
           "weak_coupling_storage"]


def rigid_loss_stiffness(probe, fluid, gap, frequency):
    """``G''_rigid = 6 pi mu R^2 omega / D`` [N/m] (Reynolds' damping of a sphere at a rigid wall)."""
    return 6.0 * math.pi * fluid.viscosity * probe.radius**2 * 2.0 * math.pi * np.asarray(frequency) / np.asarray(gap)


def weak_coupling_storage(probe, fluid, wall, gap, frequency):
    """First-order (in compliance) storage stiffness G' [N/m], no surface forces.

    From the reciprocal theorem, ``G'_1 = 2 pi omega^2 int C(k) p~_u(k)^2 k dk`` with
    ``p_u = -3 mu R / h^2`` the rigid pressure per unit apex velocity. Closed forms:

    * half-space: ``G' = (27 pi^3 / 2^(7/2)) omega^2 mu^2 R^(7/2) / (E* D^(5/2))``
    * thin compressible layer (Winkler, ``C0 = L / (lambda + 2G)``): ``G' = 6 pi C0 omega^2 mu^2 R^3 / D^3``
    * thin incompressible layer: ``G' = 2.4 pi omega^2 mu^2 R^2 L^3 / (G D^4)``

    For a general layer the Hankel integral is evaluated numerically.
    """
    mu, R = fluid.viscosity, probe.radius
    omega = 2.0 * math.pi * np.asarray(frequency, dtype=float)
    D = np.asarray(gap, dtype=float)
    if isinstance(wall, RigidWall):
        return np.zeros(np.broadcast(D, omega).shape)
    if getattr(wall, "thickness", None) is None:
        return 27.0 * math.pi**3 / 2.0**3.5 * omega**2 * mu**2 * R**3.5 / (wall.plane_strain_modulus * D**2.5)
    from scipy import integrate, special

    def one(d):
        c = math.sqrt(2.0 * R * d)
        f = lambda x: float(wall.compliance(x / c)) * x**3 * special.k1(x) ** 2
        val, _ = integrate.quad(f, 0.0, 80.0, epsabs=0, epsrel=1e-12, limit=400)
        return 2.0 * math.pi * (6.0 * mu * R**3 / c) ** 2 * val / c**4

    vals = np.vectorize(one)(D)
    return omega**2 * vals


def _validated_axis(name, values, unit):
    arr = _checks.finite_array(name, values, positive_values=True)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or 1-D array [{unit}], got shape {arr.shape}")
    return np.atleast_1d(arr)


def linear_response(probe: Sphere, fluid: Fluid, wall, gaps, frequencies, surface_forces=(), *,
                    resolution: str = "default", on_snap_in: str = "raise") -> pd.DataFrame:
    """Complex stiffness of a small-amplitude oscillation, one row per (gap, frequency).

    Parameters
    ----------
    probe, fluid, wall
        Scene components (see :class:`afm_ehd.Scene`).
    gaps : array_like
        Mean apex heights D [m], > 0.
    frequencies : array_like
        Oscillation frequencies f [Hz], > 0.
    surface_forces : sequence of surface-force laws
        DLVO laws; the wall is first deformed statically by them.
    resolution : {"fast", "default", "accurate"}
        Grid preset.
    on_snap_in : {"raise", "drop"}
        What to do at gaps with no stable static equilibrium: raise
        :class:`SnapInError` (carrying the rows computed so far as
        ``partial``) or drop those gaps (listed in ``df.attrs["snap_in_gaps"]``).

    Returns
    -------
    pandas.DataFrame
        Columns ``gap`` [m], ``frequency`` [Hz], ``G_storage``, ``G_loss``
        [N/m], ``G_loss_rigid`` [N/m], ``deflection_amplitude`` [-] and
        ``deflection_phase`` [rad] (axis deflection per unit oscillation
        amplitude, ``dw(0) / dZ``), ``static_force`` [N] and
        ``static_deflection`` [m] (axis). ``df.attrs`` records the solver's
        grid size, deflection method, set-up and solve times.
        Convention: ``F = -(G' + i G'') dZ e^{i omega t}``.
    """
    if not isinstance(probe, Sphere):
        raise TypeError(f"probe must be a Sphere, got {type(probe).__name__}")
    if not isinstance(fluid, Fluid):
        raise TypeError(f"fluid must be a Fluid, got {type(fluid).__name__}")
    if not isinstance(wall, tuple(WALLS.values())):
        raise TypeError(f"wall must be a RigidWall, ElasticHalfSpace or ElasticLayer, got {type(wall).__name__}")
    if on_snap_in not in ("raise", "drop"):
        raise ValueError(f"on_snap_in must be 'raise' or 'drop', got {on_snap_in!r}")
    gaps = _validated_axis("gaps", gaps, "m")
    freqs = _validated_axis("frequencies", frequencies, "Hz")
    forces = tuple(surface_forces)
    t0 = time.perf_counter()
    disc = discretise(probe, fluid, wall, float(gaps.min()), float(gaps.max()), resolution)
    t_setup = time.perf_counter() - t0
    g, K, W, R, mu = disc.grid, disc.K, disc.area_weights, probe.radius, fluid.viscosity
    N = g.size
    f_idx = slice(0, N - 1)
    ones = np.ones(N)
    M = disc.reynolds.mass
    rigid = isinstance(wall, RigidWall)
    rows, snap = [], []
    prev_w = None
    # descend from the largest gap so each static solve starts from its neighbour's
    for D in sorted(gaps, reverse=True):
        base = disc.base_gap(D)
        try:
            eq = static_equilibrium(K, base, forces, initial=prev_w)
        except SnapInError as exc:
            if on_snap_in == "raise":
                exc.partial = _frame(rows, g, wall, t_setup, t0, snap)
                raise
            snap.append(D)
            continue
        prev_w = eq.deflection
        h = eq.gap
        S = surface_pressure_derivative(forces, h) if forces else np.zeros(N)
        A = disc.reynolds.stiffness(h)
        if rigid:
            T = np.eye(N)
        else:
            T = np.linalg.inv(np.eye(N) - K * S[None, :]) if forces else np.eye(N)
        TK = T @ K
        T1 = T @ ones
        B = M @ TK
        m1 = M @ T1
        h_b = h[-1]
        p_static = surface_pressure(forces, h) if forces else np.zeros(N)
        static_force = float(W @ p_static) + sum(_tail_force(f, h_b, R) for f in forces)
        # surface-force stiffness of the far field beyond r_max (rigid there): d/dZ of 2 pi R int_h^inf p dh
        tail_sf = -2.0 * math.pi * R * float(surface_pressure(forces, np.array([h_b]))[0]) if forces else 0.0
        for f in freqs:
            iw = 2j * math.pi * f
            dp_b = -3.0 * mu * R * iw / h_b**2  # rigid outer solution per unit dZ
            lhs = iw * B[f_idx, f_idx] + A[f_idx, f_idx]
            rhs = -iw * m1[f_idx] - (iw * B[f_idx, -1] + A[f_idx, -1]) * dp_b
            # symmetric diagonal equilibration: rows span many decades of r h^3
            d = 1.0 / np.sqrt(np.abs(np.diag(lhs)))
            dp = np.empty(N, dtype=complex)
            dp[:-1] = d * linalg.solve(lhs * d[:, None] * d[None, :], rhs * d, check_finite=False)
            dp[-1] = dp_b
            dh = T1 + TK @ dp
            dF = W @ (dp + S * dh) - 6.0 * math.pi * mu * R**2 * iw / h_b + tail_sf
            Gstar = -dF
            dw0 = dh[0] - 1.0
            rows.append((D, f, Gstar.real, Gstar.imag, float(rigid_loss_stiffness(probe, fluid, D, f)),
                         abs(dw0), float(np.angle(dw0)) if abs(dw0) > 0 else 0.0, static_force,
                         float(eq.deflection[0])))
    return _frame(rows, g, wall, t_setup, t0, snap, disc)


def _tail_force(force, h_b, R):
    """Surface force beyond r_max on a rigid paraboloid: 2 pi R int_{h_b}^inf p dh."""
    try:
        return float(force.derjaguin_force(h_b, R))
    except ValueError:
        return 0.0


_COLUMNS = ["gap", "frequency", "G_storage", "G_loss", "G_loss_rigid", "deflection_amplitude",
            "deflection_phase", "static_force", "static_deflection"]


def _frame(rows, grid, wall, t_setup, t0, snap, disc=None):
    df = pd.DataFrame(rows, columns=_COLUMNS).sort_values(["gap", "frequency"], ignore_index=True)
    df.attrs.update({
        "solver": "linear_response",
        "grid_nodes": int(grid.size),
        "r_max": float(grid.r_max),
        "deflection_method": disc.deflection.method if disc is not None else "",
        "setup_seconds": float(t_setup),
        "total_seconds": float(time.perf_counter() - t0),
        "points": int(len(df)),
        "snap_in_gaps": [float(x) for x in snap],
    })
    return df


def master_curves(df: pd.DataFrame, characteristic=None) -> pd.DataFrame:
    """Add ``G_storage/G_loss_rigid``, ``G_loss/G_loss_rigid`` and, if given, ``gap/D_c`` columns.

    Returns a new DataFrame; ``df`` is not modified.
    """
    out = df.copy()
    out["storage_ratio"] = out["G_storage"] / out["G_loss_rigid"]
    out["loss_ratio"] = out["G_loss"] / out["G_loss_rigid"]
    if characteristic is not None:
        out["gap_over_Dc"] = out["gap"] / float(characteristic)
    return out


def characteristic_distance(probe, fluid, wall, frequency, surface_forces=(), *, bracket=(1e-10, 1e-5),
                            resolution: str = "default", rtol: float = 1e-6) -> float:
    """Gap D_c [m] where ``G' = G''`` at ``frequency`` [Hz] (no surface forces by default).

    Found by Brent's method on ``log(G'/G'')`` over ``bracket`` [m]; raises
    ValueError if ``G' - G''`` does not change sign there.
    """
    f = _checks.positive("frequency", frequency, "Hz")
    lo, hi = (_checks.positive("bracket[0]", bracket[0], "m"), _checks.positive("bracket[1]", bracket[1], "m"))
    if not lo < hi:
        raise ValueError(f"bracket must be increasing, got {bracket!r}")

    def g(logd):
        row = linear_response(probe, fluid, wall, [math.exp(logd)], [f], surface_forces, resolution=resolution)
        return math.log(abs(row.G_storage.iloc[0]) / row.G_loss.iloc[0])

    a, b = math.log(lo), math.log(hi)
    ga, gb = g(a), g(b)
    if ga * gb > 0:
        raise ValueError(f"G' - G'' has the same sign at both ends of bracket {bracket!r} m; widen it")
    return math.exp(optimize.brentq(g, a, b, xtol=rtol, rtol=rtol))
