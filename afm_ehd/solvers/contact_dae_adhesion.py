"""The adhesion of the contact DAE's laws, and their static force-distance curve on the DAE's grid.

:func:`law_adhesion`: the work of adhesion, rest spacing and Tabor parameter of
the law pair :func:`~.contact_dae.simulate_contact_dae` runs with (the scene's
surface forces plus the regularised contact at the gap floor), with DMT's and
JKR's pull-off forces for them. :func:`static_force_curve`: the static (no
film) force against apex height of the same laws on the same grid, with its
fixed-grips stiffness, whose crossing of a cantilever's ``k`` is where the
cantilever jumps (:meth:`StaticForceCurve.cantilever_jump`). docs/contact.md
("Adhesion of the law pair") states what they are checked against.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics import _checks
from ._setup import serial_blas
from .accuracy import controls
from .contact_dae import (CORE_PANELS, DEFAULT_GAP_FLOOR, ContactProblem, _check, _core_radius, _modulus,
                          _output_times, contact_law, contact_level, contact_radius)

__all__ = ["LawAdhesion", "law_adhesion", "StaticForceCurve", "static_force_curve"]


@dataclass(frozen=True)
class LawAdhesion:
    """Adhesion of the DAE's law pair: the scene's surface forces plus the regularised contact at the floor.

    Attributes
    ----------
    work : float
        Work of adhesion ``W = -int_{z0}^inf (p_sf + p_c) dh`` [J/m^2] (0 without attraction at ``z0``).
    equilibrium_gap : float
        ``z0`` [m]: the gap where the net pressure ``p_sf + p_c`` vanishes (the surfaces' rest spacing).
    tabor : float
        Tabor's parameter ``mu = (R W^2 / (E*^2 z0^3))^(1/3)``.
    dmt_pull_off, jkr_pull_off : float
        ``2 pi R W`` and ``1.5 pi R W`` [N] (magnitudes).
    """

    work: float
    equilibrium_gap: float
    tabor: float
    dmt_pull_off: float
    jkr_pull_off: float


def law_adhesion(scene, gap_floor: float = DEFAULT_GAP_FLOOR) -> LawAdhesion:
    """Work of adhesion, rest spacing and Tabor parameter of the laws the DAE runs ``scene`` with.

    The net pressure ``q(h) = p_sf(h) + p_c(h)`` is ``E*`` at the floor (by the
    choice of ``P``) and, with an attractive law, turns negative at the rest
    spacing ``z0`` (the first root above the floor); ``W = -int_{z0}^inf q dh``
    by the laws' Derjaguin forces (``F(D) = 2 pi R int_D^inf q``), exact for
    each law. For van der Waals alone ``q = -A / 6 pi h^3 + P (h_c / h)^9``,
    ``z0 = h_c (6 pi h_c^3 P / A)^(1/6)`` and ``W = (3/4) A / (12 pi z0^2)``.
    """
    law = contact_law(scene, gap_floor)
    hc, R = law.floor, scene.probe.radius
    laws = tuple(scene.surface_forces) + (law,)

    def net(h):
        return float(sum(np.asarray(f.pressure(np.array([h])), dtype=float)[0] for f in laws))

    grid = hc * np.geomspace(1.0, 1e3, 601)
    values = np.array([net(h) for h in grid])
    neg = np.nonzero(values < 0.0)[0]
    if not neg.size:
        return LawAdhesion(0.0, math.inf, 0.0, 0.0, 0.0)
    from scipy.optimize import brentq

    i = int(neg[0])
    z0 = float(brentq(net, grid[i - 1], grid[i], xtol=1e-16 * hc, rtol=1e-14))
    work = -sum(float(f.derjaguin_force(z0, R)) for f in laws) / (2.0 * math.pi * R)
    estar = _modulus(scene.wall)
    tabor = (R * work**2 / (estar**2 * z0**3)) ** (1.0 / 3.0) if work > 0 else 0.0
    return LawAdhesion(work, z0, tabor, 2.0 * math.pi * R * work, 1.5 * math.pi * R * work)


@dataclass(frozen=True)
class StaticForceCurve:
    """The static (no film) force-distance curve of the DAE's laws on the DAE's grid.

    Attributes
    ----------
    apex_height : ndarray
        Apex heights ``Z`` [m] solved (those up to where the static solution is lost, see ``complete``).
    force : ndarray
        Static force [N] (surface forces plus contact; positive pushes the sphere away).
    stiffness : ndarray
        ``dF/dZ`` [N/m] at fixed grips (implicit differentiation of the equilibrium).
    contact_radius : ndarray
        Where the gap crosses the contact level (:func:`contact_level`) [m].
    complete : bool
        False if the continuation lost the solution before the last height (a fixed-grips jump).
    """

    apex_height: np.ndarray
    force: np.ndarray
    stiffness: np.ndarray
    contact_radius: np.ndarray
    complete: bool

    def cantilever_jump(self, spring_constant: float):
        """First point along the curve where ``dF/dZ`` reaches ``spring_constant`` [N/m] (from below): where a
        cantilever of that stiffness, moving along the curve's order, jumps. Returns ``(Z, F)`` or None."""
        k = _checks.positive("spring_constant", spring_constant, "N/m")
        hit = np.nonzero(self.stiffness >= k)[0]
        if not hit.size:
            return None
        i = int(hit[0])
        if i == 0:
            return float(self.apex_height[0]), float(self.force[0])
        s = (k - self.stiffness[i - 1]) / (self.stiffness[i] - self.stiffness[i - 1])
        Z = self.apex_height[i - 1] + s * (self.apex_height[i] - self.apex_height[i - 1])
        F = self.force[i - 1] + s * (self.force[i] - self.force[i - 1])
        return float(Z), float(F)


def static_force_curve(scene, apex_heights, *, preset: str = "default", gap_floor: float = DEFAULT_GAP_FLOOR,
                       core_radius: float | None = None) -> StaticForceCurve:
    """Static force [N] against apex height on the grid and with the laws :func:`simulate_contact_dae` uses.

    At rest the film carries nothing and ``w = K (p_sf(h) + p_c(h))``, ``h = Z + r^2 / 2R + w``: solved by
    Newton's method at each apex height in the given order, continued from the previous one (so a list
    running up from inside the contact follows the retract's branch). The wall is the relaxed one of a
    viscoelastic wall. The continuation ends (``complete=False``) where Newton loses the branch.

    Parameters
    ----------
    scene : Scene
        As for :func:`simulate_contact_dae` (its motion only sizes the grid).
    apex_heights : array_like
        ``Z`` [m], in the order to follow (small steps: the continuation's start).
    preset, gap_floor
        As for :func:`simulate_contact_dae`.
    core_radius : float, optional
        Radius [m] of the grid's uniform core (default: the DAE's for this scene).
    """
    hc, _, _ = _check(scene, preset, None, "jump", gap_floor, 1)
    Zs = _checks.finite_array("apex_heights", apex_heights)
    with serial_blas():
        return _static_curve(scene, Zs, preset, hc, core_radius)


def _static_curve(scene, Zs, preset, hc, core_radius):
    cfg = controls(preset)
    law = contact_law(scene, hc)
    level = contact_level(scene, hc)
    cant = scene.cantilever
    rest = np.asarray(scene.motion.apex_height(_output_times(scene.motion, None)), dtype=float) + (
        cant.offset if cant is not None else 0.0)
    r_core = _core_radius(scene, hc, rest) if core_radius is None else _checks.positive("core_radius", core_radius, "m")
    pb = ContactProblem(scene, cfg.resolution, cfg.domain, law, r_core, CORE_PANELS[preset])
    K, Wt, laws, R = pb.K, pb.W, pb.forces, pb.R
    eye = np.eye(pb.N)
    w = np.zeros(pb.N)
    out = []
    complete = True
    for Z in Zs:
        h = pb.gap_at(float(Z), w)
        if np.any(h <= 0.0):
            w = np.maximum(w, hc - float(Z) - pb.r2)  # lift the start above the floor
        ok = False
        for _ in range(400 if not out else 40):  # (the first point from w = 0: damped steps to the contact)
            h = pb.gap_at(float(Z), w)
            p = sum(np.asarray((f.fast_path("pressure") or f.pressure)(h)) for f in laws)
            S = sum(np.asarray(f.dpressure_dgap(h)) for f in laws)
            J = eye - K * S[None, :]
            step = np.linalg.solve(J, -(w - K @ p))
            shrink = float(np.max(np.where(step < 0, -step / (0.5 * h), 0.0)))
            w = w + (step if shrink <= 1.0 else step / shrink)
            if shrink <= 1.0 and np.max(np.abs(step)) <= 1e-8 * hc:
                ok = True
                break
        if not ok or not np.all(np.isfinite(w)):
            complete = False
            break
        h = pb.gap_at(float(Z), w)
        S = sum(np.asarray(f.dpressure_dgap(h)) for f in laws)
        J = eye - K * S[None, :]
        dh = np.linalg.solve(J, np.ones(pb.N))  # dh/dZ at fixed grips
        F = sum(float(Wt @ f.pressure(h)) + float(f.derjaguin_force(h[-1], R)) for f in laws)
        dF = float(Wt @ (S * dh)) - 2.0 * math.pi * R * float(sum(f.pressure(h[-1:])[0] for f in laws)) * dh[-1]
        out.append((float(Z), F, dF, contact_radius(pb.r, h, level)))
    cols = [np.array([row[j] for row in out]) for j in range(4)]
    return StaticForceCurve(cols[0], cols[1], cols[2], cols[3], complete and len(out) == Zs.size)

