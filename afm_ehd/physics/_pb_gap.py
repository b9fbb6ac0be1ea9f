"""The first integral's travel time along a level of ``H``, and one sample's evaluation and acceptance.

Part of :mod:`._pb_first_integral` (see its docstring for the phase-plane picture): :func:`_gap` is the
gap of a path from A on surface 1's line to B on surface 2's along the level ``P`` (Carlson's ``R_F``, or
Gauss-Legendre where A and B are close), :func:`_reachable` the sign conditions alone (the regulating-surface
inversion of :mod:`._pb_line` skips the brackets no path can end in), :func:`_evaluate` one sample of the
solutions at surface 1's position, and ``_ACCEPT`` the test every solution passes (cold or warm).
"""
from __future__ import annotations

import numpy as np
from scipy.special import elliprf

#: Largest |potential| of a state considered (reduced): beyond, cosh overflows long before a gap of 1e-30.
_YMAX = 100.0
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
#: Largest relative error of P accepted (the gap's residual times dP/d ln d). The root is refined until P is
#: settled to 2e-14 or rounding stops it: the gap's floor is ~1e-16 |y| / |y_B - y_A| at the smallest gaps
#: (the two ends' positions differ by little there), where P hardly changes with the gap.
_ACCEPT = 1e-10


def _gap(P, yA, sA, yB, sB):
    """Travel time from A (surface 1, v = -sA) to B (surface 2, v = +sB) along the level P; NaN if B is not on
    A's level curve's branch through A, or lies behind A.

    On a monotone path the time is signed: negative when B lies behind A (the continuation past zero gap).
    No caller uses a negative time (the solvers take its logarithm), so where the sign of ``v_A (y_B - y_A)``
    says so beyond rounding, the quadratures are skipped and the time is NaN; within rounding of
    ``y_B = y_A`` it is computed (a small time of either sign).
    """
    vA, vB = -sA, sB
    P = np.where(P == 0.0, -1e-300, P)   # exactly zero only at isolated points: the neighbouring level
    rho, rhoB = np.sign(yA), np.sign(yB)
    sv = np.sign(vA)
    monotone = (sv == np.sign(vB)) & (sv != 0.0)
    same = rho == rhoB
    # through the turning point; an end at it (v = 0: a fold sample, see _grid) counts as on either side
    turning = (P > 0.0) & same & (vA * rho <= 0.0) & (vB * rho >= 0.0) & ((vA != 0.0) | (vB != 0.0))
    monotone &= (P < 0.0) | same
    # the quadratures only where B is on A's branch ahead of A (a grid: ~1/5): behind it (a negative time, by
    # the sign of v_A (y_B - y_A), trusted beyond rounding) no caller uses the time (its log is NaN)
    dy = yB - yA
    valid = (monotone & ((sv * dy > 0.0) | (np.abs(dy) <= 1e-9 * (1.0 + np.abs(yA) + np.abs(yB))))) | turning
    whole = bool(valid.all())    # a refinement's iterates: no subset to take
    if not whole:
        out = np.full(P.shape, np.nan)
        on = np.flatnonzero(valid)
        if on.size == 0:
            return out
        P, yA, yB, vA, vB, rho, sv, monotone, turning = (a[on] for a in (P, yA, yB, vA, vB, rho, sv, monotone,
                                                                         turning))
    q = -0.5 * P
    n = P.size
    neg = P < 0.0
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        # P < 0: F(sigma) = int_0^sigma = sigma R_F(q, q (1 + sigma^2), sigma^2 + q)
        # P > 0: G(sigma) = int_mu^|sigma| = sqrt(sigma^2 - mu^2) R_F(mu^2 (1 + mu^2), mu^2 (1 + sigma^2), (1 + mu^2) sigma^2)
        # with sigma^2 + q = v^2 / 4 at the ends, from the fields (exact); both ends in one call
        g = np.sinh(0.5 * np.concatenate([yA, yB]))
        w = 0.25 * np.concatenate([vA * vA, vB * vB])
        u = np.concatenate([np.abs(q), np.abs(q)])
        g2 = g * g
        # one sign of P throughout (a refinement's iterates, mostly): only that branch's forms (the same values)
        kind = 1 if neg.all() else -1 if not neg.any() else 0
        if kind == 1:
            f = g * elliprf(u, u * (1.0 + g2), w)
        elif kind == -1:
            f = np.sqrt(w) * elliprf(u * (1.0 + u), u * (1.0 + g2), (1.0 + u) * g2)
        else:
            ng = np.concatenate([neg, neg])
            f = np.where(ng, g, np.sqrt(w)) * elliprf(np.where(ng, u, u * (1.0 + u)), u * (1.0 + g2),
                                                      np.where(ng, w, (1.0 + u) * g2))
        fA, fB = f[:n], f[n:]
        gA, gB = g[:n], g[n:]
        m2 = u[:n]
        dF = fB - fA
        I = dF if kind == 1 else rho * dF if kind == -1 else np.where(neg, dF, rho * dF)
        # int_{sigma_A}^{sigma_B} of the positive integrand. Close ends of a monotone path: the difference
        # cancels; Gauss-Legendre in sigma converges fast there
        # (nearest singularities of 1/sqrt((1 + sigma^2)(sigma^2 + q)): +-i, +-sqrt(-q))
        c, h = 0.5 * (gA + gB), 0.5 * (gB - gA)
        cc = c * c
        if kind == 1:
            near = np.sqrt(cc + q)
        elif kind == -1:
            near = np.abs(np.abs(c) - np.sqrt(m2))
        else:
            near = np.where(neg, np.sqrt(cc + q), np.abs(np.abs(c) - np.sqrt(m2)))
        dist = np.minimum(np.sqrt(cc + 1.0), near)
        short = monotone & (np.abs(h) < 0.25 * dist)
        if short.any():
            cs, hs, qs = c[short], h[short], q[short]
            sg = cs[:, None] + hs[:, None] * _GL_X[None, :]
            I[short] = hs * np.sum(_GL_W / np.sqrt((1.0 + sg * sg) * (sg * sg + qs[:, None])), axis=1)
    T = np.where(turning, fA + fB, sv * I) if turning.any() else sv * I
    if whole:
        return T
    out[on] = T
    return out


def _reachable(P, yA, sA, yB, sB):
    """Where B may end a path of positive length from A along the level P (False: certainly not).

    :func:`_gap`'s conditions on signs, and the sign of its result: along a monotone path the travel time has the
    sign of ``v_A (y_B - y_A)`` (the integrand is positive); through the turning point it is positive. The sign
    of ``y_B - y_A`` is trusted only beyond rounding (1e-9 of the potentials); a bracket of B is unreachable only
    if these signs agree at both its ends (each is a linear function of B's position).
    """
    vA, vB = -sA, sB
    rho, rhoB = np.sign(yA), np.sign(yB)
    sv = np.sign(vA)
    monotone = (sv == np.sign(vB)) & (sv != 0.0) & ((P < 0.0) | (rho == rhoB))
    turning = (P > 0.0) & (rho == rhoB) & (vA * rho <= 0.0) & (vB * rho >= 0.0) & ((vA != 0.0) | (vB != 0.0))
    dy = yB - yA
    forward = (sv * dy > 0.0) | (np.abs(dy) <= 1e-9 * (1.0 + np.abs(yA) + np.abs(yB)))
    return turning | (monotone & forward) | (P == 0.0)


def _evaluate(line1, line2, t, k, guess=None):
    """(gap, P, t_B, dt_B/dP) of the solution with surface 1 at ``t`` and surface 2 on piece ``k`` (NaN where none;
    ``guess`` as in :meth:`._pb_line._Line.points`)."""
    P = line1.excess(t)
    yA, sA = line1.state(t)
    # a first solve (no guess: the grid) refines only the points that can end a path from A
    yB, sB, ok, tB, rB = line2.points(P, k, guess, None if guess is not None else (yA, sA), slopes=True)
    ok &= (np.abs(yA) <= _YMAX) & (np.abs(yB) <= _YMAX) & np.isfinite(P)
    T = np.full(P.shape, np.nan)
    if ok.any():
        T[ok] = _gap(P[ok], yA[ok], sA[ok], yB[ok], sB[ok])
    return T, P, tB, rB


def _contact(line1, line2):
    """Surface 1's ``t`` where the two lines meet in the phase plane (the state both tend to at zero gap), or
    None (two constant potentials or two constant charges: the fields or the potentials diverge there)."""
    det = line1.a * line2.b + line2.a * line1.b
    if det < 1e-12:
        return None
    return ((line2.Y - line1.Y) * line2.b + line2.a * (line1.S + line2.S)) / det
