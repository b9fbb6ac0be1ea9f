"""Warm starts of the first-integral solver: the record of solutions so far and the secant solve from it.

Part of :mod:`._pb_first_integral`: a solver's solutions (:func:`_record`) are the starting points of a
nearby problem's (:func:`_warm`: a few secant steps from the nearest solved gap, no samples).
"""
from __future__ import annotations

import math

import numpy as np

from ._pb_gap import _ACCEPT, _contact, _evaluate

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
    settled as in :func:`._pb_first_integral._illinois` and passes the cold path's acceptance
    (:func:`._pb_first_integral._shoot`: the gap's residual times dP/d ln d within ``_ACCEPT`` of P); any
    solution of the plate problem is the one (it is unique), so a root found from any start is. Gaps not
    solved within ``_WARM_ITERATIONS`` are left to the cold path.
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
