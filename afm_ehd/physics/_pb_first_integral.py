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

This module holds the cold path (samples, brackets, Illinois) and the solver; its pieces are
:mod:`._pb_line` (a surface's line and the inversion ``P -> t``), :mod:`._pb_gap` (the travel time, one
sample's evaluation and the acceptance test) and :mod:`._pb_warm` (the warm start from a nearby problem).
"""
from __future__ import annotations

import math

import numpy as np

from ._pb_gap import _ACCEPT, _YMAX, _evaluate, _contact
from ._pb_line import _Line
from ._pb_warm import _RECORD, _record, _warm

__all__ = ["FirstIntegral", "first_integral_pressure"]

#: log|t| of the grid on surface 1's line: t ~ e^-40 is a gap of ~40 Debye lengths, e^17 far below 1e-6.
_XI = np.arange(-40.0, 17.0 + 0.25, 0.5)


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

    ``record``: what a nearby problem starts from (:func:`._pb_warm._warm`), for the solved gaps."""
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
    from that solver's solution at the nearest gap (:func:`._pb_warm._warm`: a few secant steps, no samples); the gaps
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
        """The solutions so far of one orientation (0 or 1), as a warm start (see :func:`._pb_warm._record`)."""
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


def _next_point(it, l, h, fl, fh, xa, fa, xp, fp, guess, slope):
    """:func:`_illinois`'s next iterate at iteration ``it`` and where it is a secant step: the secant of the last two
    iterates ``(xp, fp)``, ``(xa, fa)`` inside the bracket ``[l, h]`` (values ``fl``, ``fh``), else its Illinois
    point; at ``it`` 0 and 1 the caller's ``guess`` and a Newton step with ``slope`` (None: no guess); the
    bracket's middle where none of these lies inside it."""
    lower, upper = np.minimum(l, h), np.maximum(l, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = h - fh * (h - l) / (fh - fl)
        xs = xa - fa * (xa - xp) / (fa - fp) if it > 0 else xi
    if it > 0:
        secant = np.isfinite(xs) & (xs > lower) & (xs < upper)
        xn = np.where(secant, xs, xi)
    else:
        secant = np.zeros(l.size, bool)
        xn = xi
    if it == 0 and guess is not None:  # the caller's better first guess, where it lies inside the bracket
        xn = np.where(np.isfinite(guess) & (guess > lower) & (guess < upper), guess, xn)
    elif it == 1 and guess is not None:  # then a Newton step with the interpolant's slope
        xg = xa - fa * slope
        ok = np.isfinite(xg) & (xg > lower) & (xg < upper) & (xa == guess)
        xn = np.where(ok, xg, xn)
        secant = secant & ~ok
    bad = ~np.isfinite(xn) | (xn <= lower) | (xn >= upper)
    xn = np.where(bad, 0.5 * (l + h), xn)
    secant &= ~bad
    return xn, secant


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
        xn, secant = _next_point(it, l, h, fl, fh, xa, fa, xp, fp, guess, slope)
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
