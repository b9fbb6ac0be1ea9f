"""Two different surfaces by the first integral of ``y'' = sinh y``: the pressure at given gaps, in closed form.

Reduced units as in :mod:`._pb_numerics`. In the phase plane ``(y, v = y')`` a solution runs along a level
curve of ``H = cosh y - v^2 / 2 = C = 1 + P`` from a point A on surface 1's boundary-condition line to a point
B on surface 2's, taking the "time" ``x`` = the gap. Each line is straight: with the charge ``s`` (``v = -s``
at surface 1, ``v = +s`` at surface 2) the linear regulation law ``p (s - sinf) + (1 - p) g (y - yinf) = 0``
is ``(y, s) = (yinf + a t, sinf - b t)`` with ``(a, b)`` proportional to ``(p, (1 - p) g)``.

So a solution is fixed by A's position ``t`` alone: ``P = H(A) - 1`` explicitly; B is where the level
``P`` meets line 2 (closed form for constant potential and constant charge; a monotone scalar root on one
of at most four pieces of line 2 along which ``H`` is monotone, for a regulating surface); the gap is the
travel time from A to B, an elliptic integral of the first kind written as Carlson's ``R_F`` (with
``sigma = sinh(y/2)`` and ``q = -P/2``: ``dx = d sigma / sqrt((1 + sigma^2)(sigma^2 + q))``), or
Gauss-Legendre where A and B are close (no cancellation at small gaps).

The gap is sampled on a grid of ``t`` (both signs, ``|t|`` log-spaced) for every piece of line 2; a target
gap is bracketed between two neighbouring valid samples of one piece and refined by Illinois. Each result
satisfies both boundary conditions (by construction) and the gap (to ~1e-14 in ``ln d``); the solution of
the plate problem being unique, any solution found is the one. Gaps that no sample brackets (between two
pieces, or beyond the grid) are reported as not solved: the caller solves them otherwise.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import elliprf

__all__ = ["FirstIntegral", "first_integral_pressure"]

#: Largest |potential| of a state considered (reduced): beyond, cosh overflows long before a gap of 1e-30.
_YMAX = 100.0
#: log|t| of the grid on surface 1's line: t ~ e^-40 is a gap of ~40 Debye lengths, e^17 far below 1e-6.
_XI = np.arange(-40.0, 17.0 + 0.25, 0.5)
_TAB_XI = np.arange(-40.0, 17.0 + 0.1, 0.2)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
#: Largest relative error of P accepted (the gap's residual times dP/d ln d). The root is refined until P is
#: settled to 2e-14 or rounding stops it: the gap's floor is ~1e-16 |y| / |y_B - y_A| at the smallest gaps
#: (the two ends' positions differ by little there), where P hardly changes with the gap.
_ACCEPT = 1e-10


def _sinh_minus(x, shx):
    """``sinh(x) - x`` (``shx = sinh(x)``), by its series where the difference would cancel."""
    x2 = x * x
    series = x * x2 / 6.0 * (1.0 + x2 / 20.0 * (1.0 + x2 / 42.0 * (1.0 + x2 / 72.0 * (1.0 + x2 / 110.0 * (
        1.0 + x2 / 156.0)))))
    return np.where(np.abs(x) < 0.5, series, shx - x)


class _Line:
    """A surface's boundary condition, ``(y, s) = (Y + a t, S - b t)``, and the points on it at a level P."""

    def __init__(self, yinf, p):
        g = math.cosh(0.5 * yinf)
        a, b = p, (1.0 - p) * g
        n = math.hypot(a, b)
        self.a, self.b = a / n, b / n
        self.Y, self.S = float(yinf), 2.0 * math.sinh(0.5 * yinf)
        self.kind = "cp" if p == 0.0 else "cc" if p == 1.0 else "cr"
        if self.kind == "cp":
            self.npieces = 2
            self.turns = np.array([0.5 * self.S * self.S])    # P where s = 0
        elif self.kind == "cc":
            self.npieces = 2
            self.turns = np.array([-0.5 * self.S * self.S])   # P where y = 0
        else:
            self._pieces()
            self.turns = self._ends[:-1, 1]                     # P where two pieces meet

    def position(self, y, s):
        """``t`` of the point ``(y, s)`` of the line."""
        return (y - self.Y) / self.a if self.a > 0.0 else (self.S - s) / self.b

    def state(self, t):
        return self.Y + self.a * t, self.S - self.b * t

    def _factors(self, t):
        """``(y, s, 2 sinh(y/2) - s, 2 sinh(y/2) + s)`` at ``t``, the two factors without cancellation.

        With ``x = a t / 4`` and ``c = (y + Y) / 4``: ``4 cosh(c) sinh(x) = a t + 8 sinh^2(c/2) sinh(x) +
        4 (sinh(x) - x)``, so the first factor is ``(a + b) t + ...`` (terms of one sign) and the second
        ``2 S + (a - b) t + ...``. Near an uncharged regulating surface's own state (S = 0, a ~ b) both vanish
        and P ~ t^4: the plain ``2 sinh(y/2) + s`` would lose ~1/t^2 of its digits there.
        """
        a, b = self.a, self.b
        y = self.Y + a * t
        s = self.S - b * t
        if abs(self.S) > 0.1:  # the second factor is ~2 S near t = 0: the plain forms are exact enough
            return (y, s, 4.0 * np.cosh(0.25 * (y + self.Y)) * np.sinh(0.25 * a * t) + b * t,
                    2.0 * np.sinh(0.5 * y) + s)
        x = 0.25 * a * t
        shx = np.sinh(x)
        rest = 8.0 * np.sinh(0.125 * (y + self.Y)) ** 2 * shx + 4.0 * _sinh_minus(x, shx)
        return y, s, (a + b) * t + rest, 2.0 * self.S + (a - b) * t + rest

    def excess(self, t):
        """``P = H - 1 = 2 sinh^2(y/2) - s^2/2`` at ``t``, as a product without cancellation near t = 0."""
        _, _, first, second = self._factors(t)
        return 0.5 * first * second

    def _slope(self, t):
        y, s = self.state(t)
        return self.a * np.sinh(y) + self.b * s

    def _excess_slope(self, t):
        """P, dP/dt, d2P/dt2 and the size of P's two terms (its rounding scale) at ``t`` (one pass)."""
        y, s, first, second = self._factors(t)
        sh = np.sinh(0.5 * y)
        sh2 = sh * sh
        return (0.5 * first * second, 2.0 * self.a * sh * np.sqrt(1.0 + sh2) + self.b * s,
                self.a * self.a * (1.0 + 2.0 * sh2) - self.b * self.b, 2.0 * sh2 + 0.5 * s * s)

    def _pieces(self):
        """Split the line (|y| <= _YMAX) where dP/dt = a sinh y + b s changes sign (at most three times)."""
        a, b, Y = self.a, self.b, self.Y
        lo, hi = (-_YMAX - Y) / a, (_YMAX - Y) / a
        cuts = [lo]
        if b > a:  # d2P/dt2 = a^2 cosh y - b^2 vanishes at cosh y = (b/a)^2: dP/dt is monotone between
            yc = math.acosh((b / a) ** 2)
            cuts += [c for c in sorted(((-yc - Y) / a, (yc - Y) / a)) if lo < c < hi]
        cuts.append(hi)
        zeros = []

        def slope(t):  # dP/dt for a float
            return a * math.sinh(Y + a * t) + b * (self.S - b * t)
        for u, w in zip(cuts[:-1], cuts[1:]):
            fu, fw = slope(u), slope(w)
            if fu == 0.0:
                zeros.append(u)
            elif fu * fw < 0.0:
                zeros.append(self._zero(slope, u, w, fu, 1e-15 * (1 + abs(u) + abs(w))))
        ends = [lo] + zeros + [hi]
        self.bounds = np.array(list(zip(ends[:-1], ends[1:])))
        self.npieces = len(self.bounds)
        self._ends = self.excess(self.bounds)
        self._tab = None

    def _zero(self, slope, u, w, fu, xtol):
        """The zero of dP/dt (``slope``, monotone on [u, w], of opposite signs at the ends): safeguarded Newton
        with d2P/dt2 = a^2 cosh y - b^2 (scalar: a few steps, where brentq took ~25 evaluations), to the
        bracket's width ``xtol`` or a step below it; brentq if that fails."""
        a, b, Y = self.a, self.b, self.Y
        # a bracket from y = 0 or the end nearer to it, widened by doubling steps (the zero lies at moderate |y|;
        # far out the slope grows like sinh y and Newton from there would creep by 1/a a step)
        t0 = -Y / a
        if not (min(u, w) < t0 < max(u, w)):
            t0 = u if abs(Y + a * u) < abs(Y + a * w) else w
        f0 = fu if t0 == u else slope(t0)
        if f0 == 0.0:
            return t0
        same = (f0 > 0.0) == (fu > 0.0)     # then the zero lies between t0 and w, else between u and t0
        end = w if same else u
        step = 0.125 / a
        lo, hi = t0, end
        while True:
            t1 = t0 + math.copysign(step, end - t0)
            if (t1 - end) * (t0 - end) <= 0.0:  # past the far end: the whole rest is the bracket
                break
            if ((slope(t1) > 0.0) == (f0 > 0.0)):
                lo = t1
                step *= 2.0
                continue
            hi = t1
            break
        if not same:
            lo, hi = hi, lo
        # here slope(lo) has fu's sign
        t = 0.5 * (lo + hi)
        for _ in range(100):
            f = slope(t)
            if f == 0.0:
                return t
            if (f > 0.0) == (fu > 0.0):
                lo = t
            else:
                hi = t
            d = a * a * math.cosh(Y + a * t) - b * b
            tn = t - f / d if d != 0.0 else math.nan
            if not (min(lo, hi) < tn < max(lo, hi)):
                tn = 0.5 * (lo + hi)
            if abs(tn - t) <= 0.25 * xtol or abs(hi - lo) <= xtol:
                return tn
            t = tn
        return brentq(slope, u, w, xtol=xtol, rtol=1e-15, maxiter=200)

    def _tabulate(self):
        """P on each piece (monotone there), tabulated: the starting point and bracket of an inversion."""
        self._tab = []
        grid = np.concatenate([-np.exp(_TAB_XI[::-1]), [0.0], np.exp(_TAB_XI)])
        with np.errstate(over="ignore", invalid="ignore"):
            Pgrid = self.excess(grid)
        for (u, w), (Pu, Pw) in zip(self.bounds, self._ends):   # P at the ends: computed with the pieces
            m = (grid > u) & (grid < w)
            ts = np.concatenate([[u], grid[m], [w]])
            Ps = np.concatenate([[Pu], Pgrid[m], [Pw]])
            if Ps[-1] < Ps[0]:    # monotone on the piece: ascending for searchsorted
                ts, Ps = ts[::-1], Ps[::-1]
            self._tab.append((Ps, ts))

    def points(self, P, k, guess=None, start=None, slopes=False):
        """``(y, s, ok, t)`` of the point on piece ``k`` (array) at level ``P`` (array); ok False where none.

        ``guess``: ``t`` near the point (a previous solution), for a regulating surface's inversion; or
        ``(t0, P0, r0)``: a point ``t0`` at the level ``P0`` and ``r0 = (dt/dP, d2t/dP2)`` there, from which the
        guess is ``t0 + (P - P0) (r0[0] + (P - P0) r0[1] / 2)`` (no evaluation: an iterate's solution starts the
        next one's; first order where the second term is the larger).
        ``slopes``: also return ``(dt/dP, d2t/dP2)`` at the points, shape (2, n) (NaN where unknown; None for CP
        and CC lines).
        ``start``: ``(y, s)`` of the other surface's point A (surface 1 of :func:`_gap`): a regulating surface's
        point is then not refined where it cannot end a path of positive length from A (ok False there), see
        :func:`_reachable`.
        """
        if self.kind == "cp":  # y = Y, s^2 = S^2 - 2P; piece 0: s < 0, piece 1: s > 0
            w = self.S * self.S - 2.0 * P
            ok = w >= -1e-14 * (self.S * self.S + np.abs(P))  # the turn (s = 0) itself, to rounding
            s = np.where(k == 1, 1.0, -1.0) * np.sqrt(np.where(ok, np.maximum(w, 0.0), 0.0))
            return (np.full_like(P, self.Y), s, ok, None) + ((None,) if slopes else ())
        if self.kind == "cc":  # s = S, 2 sinh^2(y/2) = P + S^2/2; piece 0: y < 0, piece 1: y > 0
            w = P + 0.5 * self.S * self.S
            ok = w >= -1e-14 * (self.S * self.S + np.abs(P))  # the turn (y = 0) itself, to rounding
            y = np.where(k == 1, 2.0, -2.0) * np.arcsinh(np.sqrt(0.5 * np.where(ok, np.maximum(w, 0.0), 0.0)))
            return (y, np.full_like(P, self.S), ok, None) + ((None,) if slopes else ())
        if isinstance(guess, tuple):
            t0, P0, r0 = guess
            with np.errstate(invalid="ignore"):
                dP = P - P0     # second order in P - P0 (r0: dt/dP and d2t/dP2), first where that term is large
                dq = dP * r0[1]
                step = t0 + dP * np.where(np.abs(dq) < np.abs(r0[0]), r0[0] + 0.5 * dq, r0[0])
            guess = np.where(np.isfinite(step), step, t0)
        if guess is not None:  # Newton from the guess, safeguarded by the piece's ends
            lo, hi = self.bounds[k, 0].copy(), self.bounds[k, 1].copy()
            Plo, Phi = self._ends[k, 0], self._ends[k, 1]
            ok = (P >= np.minimum(Plo, Phi)) & (P <= np.maximum(Plo, Phi))
            t = np.clip(np.where(ok, guess, 0.5 * (lo + hi)), lo, hi)
            out = self._newton(P, t, lo, hi, ok)
            return out if slopes else out[:4]
        if self._tab is None:
            self._tabulate()
        t = np.full_like(P, np.nan)
        lo = np.empty_like(P)
        hi = np.empty_like(P)
        ok = np.zeros(P.shape, bool)
        for j, (Ps, ts) in enumerate(self._tab):
            m = k == j
            if not m.any():
                continue
            Pm = P[m]
            inside = (Pm >= Ps[0]) & (Pm <= Ps[-1])
            i = np.clip(np.searchsorted(Ps, Pm) - 1, 0, Ps.size - 2)
            lo_m, hi_m = ts[i], ts[i + 1]
            with np.errstate(invalid="ignore", divide="ignore"):
                frac = (Pm - Ps[i]) / (Ps[i + 1] - Ps[i])
            t[m] = np.where(np.isfinite(frac), lo_m + np.clip(frac, 0, 1) * (hi_m - lo_m), lo_m)
            lo[m], hi[m] = np.minimum(lo_m, hi_m), np.maximum(lo_m, hi_m)
            ok[m] = inside
        if start is not None:  # B is linear in t: the signs deciding _gap's validity are those of the bracket's
            # ends unless one changes inside it; where both ends are invalid so is the whole bracket
            ok &= _reachable(P, *start, *self.state(lo)) | _reachable(P, *start, *self.state(hi))
        # safeguarded Newton inside the bracket of two tabulated neighbours
        t = np.where(ok, t, 0.0)
        lo, hi = np.where(ok, lo, 0.0), np.where(ok, hi, 0.0)
        out = self._newton(P, t, lo, hi, ok)
        return out if slopes else out[:4]

    def _newton(self, P, t, lo, hi, ok):
        """(y, s, ok, t, dt/dP and d2t/dP2 at the last evaluated iterate (2, n))."""
        if not ok.all():  # only where there is a point
            tt = np.zeros(P.shape)
            rr = np.full((2,) + P.shape, np.nan)
            where = np.flatnonzero(ok)
            ok = ok.copy()
            if where.size:
                _, _, ok[where], tt[where], rr[:, where] = self._newton(P[where], t[where], lo[where], hi[where],
                                                                     np.ones(where.size, bool))
            y, s = self.state(tt)
            return y, s, ok, tt, rr
        # converged where P matches to its rounding (near a piece's end, where dP/dt -> 0, t itself is then
        # uncertain like sqrt(rounding), harmlessly: the point is on the level), or the step is at rounding.
        # A point still off its level when it stops (or after the last iteration) is none: ok False (a start
        # far from the point, a warm start's, could leave Newton stalled on a piece 1e3 wide)
        t = np.array(t, dtype=float)
        act = np.arange(t.size)
        ok = np.zeros(t.size, bool)
        rs = np.full((2, t.size), np.nan)
        # the state of the points not yet converged, compacted as they finish
        ta, la, ha, Pa = t.copy(), np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), P
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            for _ in range(40):
                f, fp, fpp, size = self._excess_slope(ta)
                f = f - Pa
                up = f * fp > 0.0                      # the root lies below t
                ha = np.where(up, ta, ha)
                la = np.where(up, la, ta)
                r = 1.0 / fp
                dn = f * r                             # Newton's step; Halley's corrects it (cubic order)
                corr = 0.5 * dn * fpp * r
                tn = ta - np.where(np.abs(corr) < 0.5, dn / (1.0 - corr), dn)
                out = ~np.isfinite(tn) | (tn < la) | (tn > ha)
                tn = np.where(out, 0.5 * (la + ha), tn)
                # converged also where the step's remainder is already at P's rounding: no pass to verify it.
                # |P(tn)| <= M dt^2 with M = a^2 cosh y + b^2 >= |P''| (Newton's remainder plus Halley's
                # correction), taken twice: over a step this short (a |dt| < 1e-3) cosh y hardly changes
                dt = tn - ta
                settled = ~out & (self.a * np.abs(dt) < 1e-3) & (
                    2.0 * (fpp + 2.0 * self.b * self.b) * dt * dt <= 4e-16 * size)
                keep = (np.abs(f) > 4e-16 * size) & (np.abs(dt) > 1e-14 * (1.0 + np.abs(tn))) & ~settled
                if keep.all():
                    ta = tn
                    continue
                done = ~keep
                fin = act[done]
                t[fin], rs[0, fin], rs[1, fin] = tn[done], r[done], -fpp[done] * r[done] ** 3
                ok[fin] = (np.abs(f[done]) <= 1e-10 * size[done]) | settled[done]
                act = act[keep]
                if act.size == 0:
                    break
                ta, la, ha, Pa, r, fpp = tn[keep], la[keep], ha[keep], Pa[keep], r[keep], fpp[keep]
            if act.size:  # the last iteration's, not converged (ok False)
                t[act], rs[0, act], rs[1, act] = ta, r, -fpp * r ** 3
        y, s = self.state(t)
        return y, s, ok, t, rs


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
    ``guess`` as in :meth:`_Line.points`)."""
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


def _grid(line1, line2):
    """Samples of the solutions with surface 1's position ``t`` as the parameter.

    ``t`` is sampled as ``c +- exp(xi)``, around ``c = 0`` (the isolated surface: infinite gap) and around the
    contact state (zero gap), for every piece of surface 2's line; a branch is one (centre, side, piece).
    Returns ln T, P and surface 2's t and dt/dP (a pair, None for CP and CC) at the samples (branch x xi)
    and each branch's centre, side, piece.
    """
    K = line2.npieces
    fam = [(0.0, -1.0), (0.0, 1.0)]
    tc = _contact(line1, line2)
    if tc is not None and tc != 0.0 and math.isfinite(tc):
        fam += [(tc, -1.0), (tc, 1.0)]
    nb = len(fam) * K
    cen = np.repeat(np.array([c for c, _ in fam]), K)
    sgn = np.repeat(np.array([g for _, g in fam]), K)
    pc = np.tile(np.arange(K), len(fam))
    # where surface 2 passes from one piece of its line to the next, the family of solutions folds back in t
    # (two branches meet there): sample the fold itself, or the gaps between it and the nearest samples of
    # both branches are bracketed by neither
    Pt = np.repeat(line2.turns, line1.npieces)
    kA = np.tile(np.arange(line1.npieces), line2.turns.size)
    yA, sA, okA, tA = line1.points(Pt, kA)
    folds = (tA if tA is not None else line1.position(yA, sA))[okA]
    extra = [math.log(g * (tf - c)) for tf in folds for c, g in fam if g * (tf - c) > 0.0]
    xi = np.unique(np.concatenate([_XI, np.clip(extra, _XI[0], _XI[-1])])) if extra else _XI
    # beyond |y| = _YMAX nothing is solved: the samples stop there (a line with a > 0)
    if line1.a > 0.0:
        reach = max(abs(_YMAX - line1.Y), abs(_YMAX + line1.Y)) / line1.a
        xi = xi[xi <= math.log(reach) + 0.5]
    n = xi.size
    T, Pgrid, tBgrid, rBgrid = _evaluate(line1, line2, (cen[:, None] + sgn[:, None] * np.exp(xi)[None, :]).ravel(),
                                 np.repeat(pc, n))
    Pgrid = Pgrid.reshape(-1, n)
    # ln T: linear in xi at both ends of a family (T ~ -xi far out, T ~ e^xi near contact); T <= 0 (past
    # contact, on a family through it) is left out: the contact families bracket those gaps
    with np.errstate(invalid="ignore", divide="ignore"):
        T = np.log(np.where(T > 0.0, T, np.nan)).reshape(nb, n)
    return (T, Pgrid, None if tBgrid is None else (tBgrid.reshape(-1, n), rBgrid.reshape(2, -1, n)), cen, sgn, pc,
            xi)


def _shoot(d, line1, line2, grid, maxit):
    """Solutions at gaps ``d`` from the samples ``grid`` (of :func:`_grid`): (P, its error, solved, record).

    ``record``: what a nearby problem starts from (:func:`_warm`), for the solved gaps."""
    T, Pgrid, tBgrid, cen, sgn, pc, xi = grid
    n = xi.size
    Pgrid = Pgrid.reshape(T.shape)
    # brackets: every pair of neighbouring valid samples is an interval of ln T. Along a branch they do not
    # overlap (one solution per gap), but an interval may span a stretch where its branch has no solution (the
    # samples do not see it); so up to three intervals containing ln d are tried, by decreasing lower end.
    lnd = np.log(d)
    a, b = T[:, :-1].ravel(), T[:, 1:].ravel()
    pair = np.flatnonzero(np.isfinite(a) & np.isfinite(b))
    P = np.full(d.shape, np.nan)
    res = np.full(d.shape, np.inf)
    solved = np.zeros(d.shape, bool)
    parts = []
    if pair.size == 0:
        return P, res, solved, _record(parts)
    lo_p, hi_p = np.minimum(a[pair], b[pair]), np.maximum(a[pair], b[pair])
    order = np.argsort(lo_p, kind="stable")
    top = np.searchsorted(lo_p[order], lnd, side="right") - 1
    for back in range(3):  # the candidate with the largest lower end first; the next ones where it failed
        i = top - back
        o = order[np.maximum(i, 0)]
        tgt = np.flatnonzero(~solved & (i >= 0) & (hi_p[o] >= lnd))
        if tgt.size == 0:
            break
        cand = pair[o[tgt]]
        br, jj = np.divmod(cand, n - 1)
        lg = lnd[tgt]
        x, r, Px, tB = _refine(line1, line2, grid, br, jj, lg, maxit)
        # P's error: the gap's residual times dP/d(ln d), estimated over the bracket's samples; the residual
        # taken three times, for the gap's own rounding where it stops the refinement (the smallest gaps)
        dT = T[br, jj + 1] - T[br, jj]
        slope_P = (Pgrid[br, jj + 1] - Pgrid[br, jj]) / dT
        perr = 3.0 * np.abs(r) * np.abs(slope_P)
        good = np.isfinite(perr) & (np.abs(r) <= 1e-6) & (perr <= _ACCEPT * np.abs(Px))
        P[tgt[good]], res[tgt[good]], solved[tgt[good]] = Px[good], perr[good], True
        parts.append((lg[good], cen[br][good] != 0.0, sgn[br][good], pc[br][good], x[good],
                      ((xi[jj + 1] - xi[jj]) / dT)[good], slope_P[good],
                      np.full(int(good.sum()), np.nan) if tB is None else tB[good]))
    return P, res, solved, _record(parts)


_RECORD = ("lnd", "contact", "sgn", "piece", "xi", "slope_x", "slope_P", "tB")


def _record(parts):
    """Solutions as a warm start (:func:`_warm`): ln d, branch (contact family?, side, piece of surface 2's
    line), xi, d xi / d ln T, dP / d ln T, surface 2's position."""
    if not parts:
        return {k: np.empty(0, dtype=bool if k == "contact" else float) for k in _RECORD}
    return {k: np.concatenate([p[i] for p in parts]) for i, k in enumerate(_RECORD)}


#: Warm starts: previous solutions farther than this in ln d are not used; iterations before the gap is left
#: to the cold path (grid and brackets).
_WARM_REACH, _WARM_ITERATIONS = 0.25, 12


def _warm(d, line1, line2, record, ptol=2e-14):
    """Solutions at gaps ``d`` from a nearby problem's solutions ``record`` (same kinds of lines): (P, its
    error, solved, record).

    Each gap starts on the branch of the nearest previous solution (in ln d, within ``_WARM_REACH``), at its
    xi moved along its slope; a Newton step with that slope, then secant steps. A gap is solved when P is
    settled as in :func:`_illinois` and passes :func:`_shoot`'s acceptance (the gap's residual times dP/d ln d
    within ``_ACCEPT`` of P); any solution of the plate problem is the one (it is unique), so a root found
    from any start is. Gaps not solved within ``_WARM_ITERATIONS`` are left to the cold path.
    """
    n = d.size
    P = np.full(n, np.nan)
    res = np.full(n, np.inf)
    solved = np.zeros(n, bool)
    if record["lnd"].size == 0:
        return P, res, solved, _record([])
    lnd = np.log(d)
    order = np.argsort(record["lnd"], kind="stable")
    L = record["lnd"][order]
    i = np.clip(np.searchsorted(L, lnd), 0, L.size - 1)
    im = np.maximum(i - 1, 0)
    j = order[np.where(np.abs(L[im] - lnd) < np.abs(L[i] - lnd), im, i)]
    tc = _contact(line1, line2)
    contact = record["contact"][j]
    use = np.abs(record["lnd"][j] - lnd) <= _WARM_REACH
    if tc is None or not math.isfinite(tc) or tc == 0.0:
        use &= ~contact
        tc = 0.0
    act = np.flatnonzero(use)
    if act.size == 0:
        return P, res, solved, _record([])
    j = j[act]
    cg = np.where(contact[act], tc, 0.0)
    sg, kk, sx, sP = record["sgn"][j], record["piece"][j], record["slope_x"][j], record["slope_P"][j]
    tB = record["tB"][j].copy() if line2.kind == "cr" else None
    lg = lnd[act]
    x = record["xi"][j] + sx * (lg - record["lnd"][j])

    def fun(x, idx):
        T, Pv, t2, _ = _evaluate(line1, line2, cg[idx] + sg[idx] * np.exp(x), kk[idx],
                              None if tB is None else tB[idx])
        if t2 is not None:
            tB[idx] = np.where(np.isfinite(t2), t2, tB[idx])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.log(T) - lg[idx], Pv
    live = np.arange(act.size)
    f, Pv = fun(x, live)
    xa, fa, Pa = x.copy(), f.copy(), Pv.copy()
    xn = xa - fa * sx                       # Newton with the previous slope
    dP_prev = np.full(act.size, np.inf)
    new_sx, new_sP = sx.copy(), sP.copy()
    done_x, done_f, done_P = np.full(act.size, np.nan), np.full(act.size, np.nan), np.full(act.size, np.nan)
    live = np.flatnonzero(np.isfinite(fa) & np.isfinite(xn))
    exact = np.flatnonzero(fa == 0.0)
    done_x[exact], done_f[exact], done_P[exact] = xa[exact], 0.0, Pa[exact]
    live = np.setdiff1d(live, exact)
    for it in range(_WARM_ITERATIONS):
        if live.size == 0:
            break
        fn, Pn = fun(xn[live], live)
        ok = np.isfinite(fn) & np.isfinite(Pn)
        f0, P0, x0 = fa[live], Pa[live], xa[live]
        dPc = np.abs(Pn - P0)
        settled = ok & (np.abs(fn) <= np.abs(f0)) & (
            (dPc <= ptol * np.abs(Pn)) | (10.0 * dPc * dP_prev[live] <= ptol * Pn * Pn) | (fn == 0.0))
        if it == 0:  # the slopes of this problem, from the first two iterates (for the next one's start)
            with np.errstate(divide="ignore", invalid="ignore"):
                df = fn - f0
                good = ok & (np.abs(df) > 1e-9)
                new_sx[live] = np.where(good, (xn[live] - x0) / df, sx[live])
                new_sP[live] = np.where(good, (Pn - P0) / df, sP[live])
        fin = live[settled]
        done_x[fin], done_f[fin], done_P[fin] = xn[fin], fn[settled], Pn[settled]
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = xn[live] - fn * (xn[live] - x0) / (fn - f0)
        cont = ok & ~settled & np.isfinite(xs)
        keep = live[cont]
        xa[live], fa[live], Pa[live] = xn[live], fn, Pn
        dP_prev[live] = dPc
        xn[keep] = xs[cont]
        live = keep
    r = done_f
    perr = 3.0 * np.abs(r) * np.abs(new_sP)
    good = np.isfinite(perr) & np.isfinite(done_P) & (np.abs(r) <= 1e-6) & (perr <= _ACCEPT * np.abs(done_P))
    tgt = act[good]
    P[tgt], res[tgt], solved[tgt] = done_P[good], perr[good], True
    part = (lg[good], contact[act][good], sg[good], kk[good], done_x[good], new_sx[good], new_sP[good],
            np.full(int(good.sum()), np.nan) if tB is None else tB[good])
    return P, res, solved, _record([part])


def _refine(line1, line2, grid, br, jj, lg, maxit):
    """Refine the brackets ``jj`` of branches ``br`` (of ``grid``) to ln T = ``lg``: (xi, residual, P, surface 2's
    position or None)."""
    T, Pgrid, tBgrid, cen, sgn, pc, xi = grid
    cg, sg, kk = cen[br], sgn[br], pc[br]
    # surface 2's position, its level and dt/dP, d2t/dP2 there, carried from one iterate to the next (a regulating
    # surface's inversion: Halley, started from the second-order step off the last iterate's point)
    tB = None if tBgrid is None else tBgrid[0][br, jj]
    if tB is not None:
        PB, rB = Pgrid[br, jj], tBgrid[1][:, br, jj]

    def fun(x, idx):
        T, P, t2, r2 = _evaluate(line1, line2, cg[idx] + sg[idx] * np.exp(x), kk[idx],
                                 None if tB is None else (tB[idx], PB[idx], rB[:, idx]))
        if t2 is not None:
            fin = np.isfinite(t2)
            tB[idx] = np.where(fin, t2, tB[idx])
            PB[idx] = np.where(fin, P, PB[idx])
            rB[:, idx] = np.where(fin, r2, rB[:, idx])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.log(T) - lg[idx], P
    x, r, Px = _illinois(fun, xi[jj], xi[jj + 1], T[br, jj] - lg, T[br, jj + 1] - lg, Pgrid[br, jj],
                         Pgrid[br, jj + 1], maxit, x0=_inverse_cubic(T, xi, br, jj, lg))
    return x, r, Px, tB


class FirstIntegral:
    """The pressure between two given surfaces at any gaps, by the first integral.

    The samples of each orientation (surface 1 or surface 2 as the parameter, the problem mirrored
    ``x -> d - x`` for the second) are computed once, on first need, and serve every later call (a table's
    refinement asks again). A gap that falls between two pieces of one surface's line is bracketed from the
    other side.

    With ``start``, the solver of a nearby problem (a fit's previous parameters), each gap is first solved
    from that solver's solution at the nearest gap (:func:`_warm`: a few secant steps, no samples); the gaps
    this does not solve go the cold way. Either way a solution is accepted on the same test.

    Parameters
    ----------
    surface1, surface2 : (float, float)
        ``(yinf, p)`` of each surface.
    start : FirstIntegral, optional
        A solver whose solutions so far are the starting points (used where its lines are of the same kinds;
        only its solutions are kept, not the solver).
    """

    def __init__(self, surface1, surface2, start=None):
        with np.errstate(all="ignore"):
            line1, line2 = _Line(*surface1), _Line(*surface2)
        if line1.npieces < line2.npieces:  # the surface with the simpler line is the one solved for (cheaper)
            line1, line2 = line2, line1
        self._orientations = [(line1, line2), (line2, line1)]
        self._grids = [None, None]
        self._records = [[], []]     # solutions so far, per orientation: the start of a nearby problem
        self._warm = [None, None]
        if start is not None:
            if not isinstance(start, FirstIntegral):
                raise TypeError(f"start must be a FirstIntegral, got {type(start).__name__}")
            for i, ((a, b), (sa, sb)) in enumerate(zip(self._orientations, start._orientations)):
                same = (a.kind, a.npieces, b.kind, b.npieces) == (sa.kind, sa.npieces, sb.kind, sb.npieces)
                if same:
                    self._warm[i] = start.record(i)

    def record(self, orientation):
        """The solutions so far of one orientation (0 or 1), as a warm start (see :func:`_record`)."""
        parts = self._records[orientation]
        if len(parts) > 1:
            parts[:] = [{k: np.concatenate([p[k] for p in parts]) for k in _RECORD}]
        return parts[0] if parts else _record([])

    def __call__(self, d, maxit=40):
        """(P, error, solved) at gaps ``d`` (array, > 0, Debye lengths): pressure, an estimate of its absolute
        error (the gap's residual times dP/d ln d) and where a solution was found and verified (elsewhere P is
        NaN)."""
        d = np.atleast_1d(np.asarray(d, dtype=float))
        P = np.full(d.shape, np.nan)
        res = np.full(d.shape, np.inf)
        solved = np.zeros(d.shape, bool)
        # states beyond the grid's reach overflow (cosh of large potentials) and are flagged by the NaN checks
        with np.errstate(all="ignore"):
            for i, (la, lb) in enumerate(self._orientations):
                if self._warm[i] is not None and np.any(~solved):
                    rest = np.flatnonzero(~solved)
                    Pw, rw, sw, rec = _warm(d[rest], la, lb, self._warm[i])
                    P[rest], res[rest], solved[rest] = Pw, rw, sw
                    if rec["lnd"].size:
                        self._records[i].append(rec)
                rest = ~solved
                if not np.any(rest):
                    break
                if self._grids[i] is None:
                    self._grids[i] = _grid(la, lb)
                P[rest], res[rest], solved[rest], rec = _shoot(d[rest], la, lb, self._grids[i], maxit)
                if rec["lnd"].size:
                    self._records[i].append(rec)
        return P, res, solved


def first_integral_pressure(d, surface1, surface2, maxit=40):
    """Reduced pressure between two different surfaces at gaps ``d`` (array, > 0), and a solved mask.

    Parameters
    ----------
    d : array of float
        Gaps in Debye lengths.
    surface1, surface2 : (float, float)
        ``(yinf, p)`` of each surface.

    Returns
    -------
    (P, error, solved) : arrays
        Pressure, an estimate of its absolute error and where a solution was found and verified (elsewhere P
        is NaN).
    """
    return FirstIntegral(surface1, surface2)(d, maxit)


def _inverse_cubic(L, xi, br, j, target):
    """xi at ln T = target from the samples j-1 .. j+2 of branch ``br`` (Lagrange in ln T) and d xi / d ln T
    there; NaN where any of the four is missing (the caller then starts from regula falsi)."""
    n = L.shape[1]
    idx = np.clip(j[:, None] + np.arange(-1, 3)[None, :], 0, n - 1)
    Ls = L[br[:, None], idx]
    xs = xi[idx]
    x0 = np.zeros(j.shape)
    dx = np.zeros(j.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        for i in range(4):
            w = np.ones(j.shape)
            dw = np.zeros(j.shape)
            for m in range(4):
                if m != i:
                    w = w * (target - Ls[:, m]) / (Ls[:, i] - Ls[:, m])
                    dw = dw + 1.0 / (target - Ls[:, m])
            x0 = x0 + w * xs[:, i]
            dx = dx + w * dw * xs[:, i]
    edge = (j < 1) | (j > n - 3)
    return np.where(edge, np.nan, x0), np.where(edge, np.nan, dx)


def _illinois(f, lo, hi, flo, fhi, Plo, Phi, maxit, ptol=2e-14, xtol=5e-16, x0=None):
    """Vectorised safeguarded secant root of ``f(x, idx) -> (value, P)`` bracketed by ``lo``, ``hi`` (P there:
    Plo, Phi).

    Each step is the secant of the last two iterates where it falls inside the bracket, else the Illinois
    (modified regula falsi) point of the bracket; with ``x0 = (guess, slope)`` the first is the guess and the
    second a Newton step with that slope. A point is done when P at
    the two ends of its bracket agree to ``ptol`` (relative) or two successive secant iterates do (the secant
    converges superlinearly: the later one is far better; or their change times the one before, the
    secant's error estimate, is below ptol): P is what is wanted, and near an attraction
    minimum it changes 100 times faster than the gap. Only the points not yet done are evaluated. A NaN value
    (no solution there) is treated as a bisection step towards the end not moved last. Returns the last
    iterate, the value there and its P.
    """
    lo, hi, flo, fhi, Plo, Phi = (np.array(a, dtype=float) for a in (lo, hi, flo, fhi, Plo, Phi))
    first_lo = np.abs(flo) < np.abs(fhi)
    x, fx, Px = np.where(first_lo, lo, hi), np.where(first_lo, flo, fhi), np.where(first_lo, Plo, Phi)
    act = np.flatnonzero((fx != 0.0) & ~(np.abs(Phi - Plo) <= ptol * np.maximum(np.abs(Plo), np.abs(Phi))))
    # the state of the points not yet done, compacted as they finish (no gathers and scatters per iteration: at
    # a table's ~160 points numpy's per-call overhead, not the arithmetic, is the cost)
    l, h, fl, fh, pl, ph = lo[act], hi[act], flo[act], fhi[act], Plo[act], Phi[act]
    xa, fa, Pa = x[act], fx[act], Px[act]
    sd = np.zeros(act.size, dtype=int)
    guess, slope = (x0[0][act], x0[1][act]) if x0 is not None else (None, None)
    xp = fp = dP = None
    for it in range(maxit):
        if act.size == 0:
            break
        lower, upper = np.minimum(l, h), np.maximum(l, h)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = h - fh * (h - l) / (fh - fl)
            xs = xa - fa * (xa - xp) / (fa - fp) if it > 0 else xi
        if it > 0:
            secant = np.isfinite(xs) & (xs > lower) & (xs < upper)
            xn = np.where(secant, xs, xi)
        else:
            secant = np.zeros(act.size, bool)
            xn = xi
        if it == 0 and x0 is not None:  # the caller's better first guess, where it lies inside the bracket
            xn = np.where(np.isfinite(guess) & (guess > lower) & (guess < upper), guess, xn)
        elif it == 1 and x0 is not None:  # then a Newton step with the interpolant's slope
            xg = xa - fa * slope
            ok = np.isfinite(xg) & (xg > lower) & (xg < upper) & (xa == guess)
            xn = np.where(ok, xg, xn)
            secant = secant & ~ok
        bad = ~np.isfinite(xn) | (xn <= lower) | (xn >= upper)
        xn = np.where(bad, 0.5 * (l + h), xn)
        secant &= ~bad
        fn, Pn = f(xn, act)
        nan = ~np.isfinite(fn)
        if nan.any():
            same_lo = np.where(nan, sd != -1, np.sign(fn) == np.sign(fl))
            fv = np.where(nan, np.where(same_lo, fl, fh), fn)
            fh = np.where(same_lo & (sd == -1) & ~nan, 0.5 * fh, fh)
            fl = np.where(~same_lo & (sd == 1) & ~nan, 0.5 * fl, fl)
            Pv = np.where(nan, np.nan, Pn)
            if it == 0:
                xp, fp = xa, fa
            else:
                xp, fp = np.where(nan, xp, xa), np.where(nan, fp, fa)
            dP_prev = np.full(act.size, np.inf) if it == 0 else dP
            dP = np.where(nan, np.inf, np.abs(Pn - Pa))
            xa_n, fa_n, Pa_n = np.where(nan, xa, xn), np.where(nan, fa, fn), np.where(nan, Pa, Pn)
            moved = ~nan
        else:
            same_lo = np.sign(fn) == np.sign(fl)
            fv = fn
            fh = np.where(same_lo & (sd == -1), 0.5 * fh, fh)
            fl = np.where(~same_lo & (sd == 1), 0.5 * fl, fl)
            Pv = Pn
            xp, fp = xa, fa
            dP_prev = np.full(act.size, np.inf) if it == 0 else dP
            dP = np.abs(Pn - Pa)
            xa_n, fa_n, Pa_n = xn, fn, Pn
            moved = True
        l, fl = np.where(same_lo, xn, l), np.where(same_lo, fv, fl)
        h, fh = np.where(same_lo, h, xn), np.where(same_lo, fh, fv)
        pl, ph = np.where(same_lo, Pv, pl), np.where(same_lo, ph, Pv)
        sd = np.where(same_lo, -1, 1)
        bracketed = np.abs(ph - pl) <= ptol * np.maximum(np.abs(pl), np.abs(ph))
        # the secant's error e_n ~ C e_{n-1} e_{n-2}: the last two changes of P bound it (C taken as 10)
        settled = secant & moved & (np.abs(fn) <= np.abs(fa)) & (
            (np.abs(Pn - Pa) <= ptol * np.abs(Pn)) | (10.0 * np.abs(Pn - Pa) * dP_prev <= ptol * Pn * Pn))
        xa, fa, Pa = xa_n, fa_n, Pa_n
        keep = ((fn != 0.0) | nan) & ~bracketed & ~settled & (np.abs(h - l) > xtol * (1.0 + np.abs(xn)))
        if not keep.all():
            done = ~keep
            x[act[done]], fx[act[done]], Px[act[done]] = xa[done], fa[done], Pa[done]
            act = act[keep]
            l, h, fl, fh, pl, ph, sd, xa, fa, Pa, xp, fp, dP = (a[keep] for a in (l, h, fl, fh, pl, ph, sd, xa, fa, Pa,
                                                                                 xp, fp, dP))
            if x0 is not None:
                guess, slope = guess[keep], slope[keep]
    if act.size:
        x[act], fx[act], Px[act] = xa, fa, Pa
    return x, fx, Px
