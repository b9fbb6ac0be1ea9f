"""The state at the first output sample, and the cantilever's mechanical stability.

Two initial states are offered (``simulate(..., initial=...)``):

``"rest"``
    No flow and the wall deformed by the surface forces alone (the static
    equilibrium ``w = K p_sf(h)``; with a cantilever, also ``k d = F_sf``):
    the motion starts impulsively. The default for an oscillation, which
    starts at rest at its highest point as in the paper, so its first
    cycles carry the start-up transient.
``"steady"``
    The quasi-steady two-way state of the motion at its start: the state the
    equations reach once the motion has been going on for long, so that
    every unknown moves with the motion. It solves the full two-way
    equations ``R(t0, x, x') = 0`` with the state's rate ``x'`` itself taken
    from the family of such states, ``x' = -(dR/dx)^-1 dR/dt`` (fixed-point
    iteration; the rate of change of ``x'`` is neglected, an error of the
    order of the coupling number squared). The default for approach,
    recession and measured motions: a ramp starts at full speed, and a start
    from rest would put an elastic boundary layer of width ~ (deflection /
    speed) at t = 0 that no experiment has. Where the iteration does not
    converge (a wall so soft that no quasi-steady state exists) the run
    starts from rest with an AccuracyWarning.

Stability of a sphere on a cantilever: the static balance ``k d = F_sf(Z)``
(wall relaxed statically) is unstable when ``dF_sf/dZ > k``; the sphere then
jumps -- towards the wall (jump-to-contact, :class:`SnapInError`) or away from
it (snap-off, :class:`SnapOffError`).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import linalg

from ..scene.validity import AccuracyWarning
from .errors import SnapInError, SnapOffError
from .static import static_equilibrium, surface_pressure, surface_pressure_derivative
from .state import System

__all__ = ["INITIAL_STATES", "initial_state", "instability", "solve_state", "stability_margin"]

INITIAL_STATES = ("steady", "rest")
_MAX_NEWTON = 60
_MAX_RATE_ITERATIONS = 40


def initial_state(system: System, t: float, kind: str, cfg):
    """``(x, x')`` at time ``t``: the ``"rest"`` or ``"steady"`` state (module docstring).

    Raises SnapInError when the static state at rest is unstable or does not exist, with its ``time`` set to
    ``t`` (every run that starts here reports the start).
    """
    try:
        return _initial_state(system, t, kind, cfg)
    except SnapInError as exc:
        exc.time = t
        raise


def _initial_state(system, t, kind, cfg):
    pb = system.pb
    x = _rest_guess(system, t)
    zero = np.zeros(system.size)
    if pb.cantilever is not None:
        x = solve_state(system, t, x, zero)
        ev = system.evaluate(t, x, zero)
        event = instability(system, ev)
        if event is not None:
            raise event
    if kind == "rest":
        return x, zero
    steady = _steady(system, t, x, cfg)
    return (x, zero) if steady is None else steady


def _rest_guess(system, t):
    """Wall in static equilibrium under the surface forces at the unloaded apex height, no flow."""
    pb = system.pb
    Z0 = pb.apex(t) if pb.cantilever is None else pb.cantilever.rest_height(pb.apex(t))
    parts = {"pressure": np.zeros(pb.N - 1)}
    if not pb.rigid:
        base0 = pb.gap(t, np.zeros(pb.N)) if pb.cantilever is None else pb.gap_at(Z0, np.zeros(pb.N))
        parts["deflection"] = static_equilibrium(pb.K, base0, pb.forces).deflection
    if pb.cantilever is not None:
        parts["apex"] = Z0
    return system.join(**parts)


def _steady(system, t, x, cfg):
    """The quasi-steady two-way state at ``t``: ``R(t, x, v) = 0`` with ``v = -(dR/dx)^-1 dR/dt``."""
    pb = system.pb
    tau = pb.motion.time_scale
    scale = system.scale
    sl = system.slices
    v = np.zeros(system.size)
    if "apex" in sl:
        v[sl["apex"]] = pb.apex_velocity(t)
    if pb.rigid and pb.cantilever is None:
        return solve_state(system, t, x, v), v
    dt = 1e-4 * tau
    tol = max(1e-3 * cfg.rtol, 1e-10) if math.isfinite(cfg.rtol) else 1e-10
    try:
        for _ in range(_MAX_RATE_ITERATIONS):
            x = solve_state(system, t, x, v)
            ev = system.evaluate(t, x, v)
            R_t = (system.residual(system.evaluate(t + dt, x, v))
                   - system.residual(system.evaluate(t - dt, x, v))) / (2.0 * dt)
            J = system.jacobian(ev, 0.0) * scale[None, :]
            rows = 1.0 / np.abs(J).max(axis=1)
            v_new = -linalg.solve(J * rows[:, None], R_t * rows, check_finite=False) * scale
            if not np.all(np.isfinite(v_new)):
                break
            change = system.increment((v_new - v) * tau)
            v = v_new
            if change <= tol:
                return solve_state(system, t, x, v), v
    except (SnapInError, linalg.LinAlgError, ValueError):
        pass
    warnings.warn(f"no quasi-steady state of the motion at t = {t:.6g} s (the wall is too soft for one): the run "
                  "starts from rest (initial='rest')", AccuracyWarning, stacklevel=6)
    return None


def solve_state(system: System, t: float, x, xdot, *, tol: float = 1e-12):
    """Newton solve of ``R(t, x, xdot) = 0`` for ``x`` at fixed ``xdot`` (damped: no gap shrinks by half).

    Raises SnapInError when the iteration closes the gap or does not converge.
    """
    pb = system.pb
    x = np.array(x, dtype=float)
    scale = system.scale
    sl = system.slices
    for _ in range(_MAX_NEWTON):
        ev = system.evaluate(t, x, xdot)
        if not float(ev.h.min()) > 0:
            break
        res = system.residual(ev)
        J = system.jacobian(ev, 0.0) * scale[None, :]
        rows = 1.0 / np.abs(J).max(axis=1)
        try:
            dx = -linalg.solve(J * rows[:, None], res * rows, check_finite=False) * scale
        except (linalg.LinAlgError, ValueError):
            break
        if not np.all(np.isfinite(dx)):
            break
        dh = np.zeros(pb.N)
        if "deflection" in sl:
            dh = dh + dx[sl["deflection"]]
        if "apex" in sl:
            dh = dh + dx[sl["apex"]][0]
        shrink = float(np.where(dh < 0, -dh / (0.5 * ev.h), 0.0).max())
        lam = 1.0 if shrink <= 1.0 else 1.0 / shrink
        x = x + lam * dx
        if lam == 1.0 and system.increment(dx) <= tol:
            return x
    h = system.evaluate(t, x, xdot).h if np.all(np.isfinite(x)) else np.array([math.nan])
    raise SnapInError(f"no equilibrium of the sphere, wall and cantilever at t = {t:.6g} s (smallest gap reached "
                      f"{float(np.nanmin(h)):.3g} m): the attraction cannot be balanced (snap-in)",
                      time=float(t), gap=float(np.nanmin(h)))


def stability_margin(system: System, ev, shift: float = 0.0) -> float:
    """``k - dF_sf/dZ`` [N/m] with the wall relaxed statically (inf without cantilever or surface forces).

    ``shift`` [m] evaluates it with every gap moved by that much (for the jump direction).
    """
    pb = system.pb
    if pb.cantilever is None or not pb.forces:
        return math.inf
    h = ev.h + shift
    S = surface_pressure_derivative(pb.forces, h)
    hb = float(h[-1])
    if pb.far is None:
        far = -2.0 * math.pi * pb.R * float(surface_pressure(pb.forces, np.array([hb]))[0])
    else:
        far = pb.far.surface_stiffness(pb.forces, hb)
    k = pb.cantilever.spring_constant
    dF_rigid = float(pb.W @ S) + far
    # the wall's static relaxation amplifies the gradient by about 1 / (the wall's own stability margin);
    # it is solved for only where the rigid-wall gradient is within a factor 10 of k (every time step
    # runs this test, and the solve is N^3)
    if pb.rigid or dF_rigid < 0.1 * k:
        return k - dF_rigid
    try:
        dw = linalg.solve(np.eye(pb.N) - pb.K * S[None, :], pb.K @ S, check_finite=False)
    except (linalg.LinAlgError, ValueError):
        return -math.inf
    dF_dZ = float(pb.W @ (S * (1.0 + dw))) + far * (1.0 + float(dw[-1]))
    return k - dF_dZ


def instability(system: System, ev):
    """The SnapInError / SnapOffError to raise if the cantilever balance is unstable at ``ev``, else None.

    Past the fold of ``g(Z) = k (Z - Z_rest) - F_sf(Z)`` the sphere moves towards the wall where ``g`` is
    convex (``g'' = d(margin)/dZ > 0``, e.g. van der Waals) and away from it where ``g`` is concave.
    """
    margin = stability_margin(system, ev)
    if margin > 0:
        return None
    pb = system.pb
    k = pb.cantilever.spring_constant
    t, hmin = float(ev.t), float(ev.h.min())
    dz = 1e-3 * hmin
    away = stability_margin(system, ev, dz) < stability_margin(system, ev, -dz)
    what = "snap-off: the sphere jumps away from the wall" if away else "jump-to-contact: the sphere jumps to the wall"
    cls = SnapOffError if away else SnapInError
    return cls(f"the surface-force gradient dF/dZ = {k - margin:.4g} N/m exceeds the cantilever's spring constant "
               f"k = {k:.4g} N/m at t = {t:.6g} s, smallest gap {hmin:.3g} m ({what})", time=t, gap=hmin)
