"""A surface's boundary-condition line in the phase plane and the points on it at a level ``P``.

Part of :mod:`._pb_first_integral`: the line ``(y, s) = (Y + a t, S - b t)``, ``P`` along it without
cancellation, and the inversion ``P -> t`` (closed form for constant potential and constant charge; for a
regulating surface a bracketed root on one of at most four pieces along which ``P`` is monotone).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ._pb_gap import _YMAX, _reachable

_TAB_XI = np.arange(-40.0, 17.0 + 0.1, 0.2)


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
        ``start``: ``(y, s)`` of the other surface's point A (surface 1 of :func:`._pb_gap._gap`): a regulating
        surface's point is then not refined where it cannot end a path of positive length from A (ok False
        there), see :func:`._pb_gap._reachable`.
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
