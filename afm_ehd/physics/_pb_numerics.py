"""Numerics of the nonlinear Poisson-Boltzmann plate problem, in reduced units.

Everything here is dimensionless: the potential ``y = z e psi / k_B T``, the
position and the gap ``d`` in Debye lengths, the surface charge
``s = z e lambda_D sigma / (eps k_B T)`` and the pressure
``P = Pi / (2 c0 k_B T)``. Between the plates ``y'' = sinh y``; its first
integral ``cosh y - y'^2 / 2 = C`` is the same everywhere and ``P = C - 1``.

A surface is described by the potential ``yinf`` it has alone in the
electrolyte (its isolated charge is the Gouy-Chapman ``sinf = 2 sinh(yinf/2)``)
and a regulation parameter ``p`` in [0, 1]: its charge follows the linear
regulation law ``s = sinf - c (y_s - yinf)`` with ``c = cosh(yinf/2) (1-p)/p``
(``p = 0``: constant potential, ``p = 1``: constant charge). Written without
division: ``p (s - sinf) + (1 - p) cosh(yinf/2) (y_s - yinf) = 0``.

Four solvers:

* :func:`symmetric_pressure` -- two identical surfaces. The half-gap is an
  incomplete elliptic integral of the first kind of the midplane and surface
  potentials; one bracketed scalar root per gap (vectorised over gaps).
* :class:`DifferentSurfaces` -- two different surfaces: the first integral in the phase plane
  (:mod:`._pb_first_integral`, closed-form quadratures, one bracketed scalar root per gap), with
  :func:`collocation_pressure` for the gaps it does not bracket.
* :func:`collocation_pressure` -- any two surfaces: Chebyshev collocation of
  ``y'' = sinh y`` on the gap with damped Newton, vectorised over gaps. The
  spread of the first integral over the nodes is its error estimate.
* :class:`PressureTable` -- the pressure and the plate energy
  ``W(d) = int_d^inf P dd'`` as piecewise Chebyshev series in ``ln d``, built
  from one of the solvers at the panel nodes; panels are split until the
  trailing Chebyshev coefficients are below the tolerance. Evaluation at a
  few hundred gaps takes tens of microseconds.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import ellipkinc, expit

from ._pb_first_integral import FirstIntegral

__all__ = ["symmetric_pressure", "collocation_pressure", "DifferentSurfaces", "different_pressure", "PressureTable",
           "half_gap", "lsa_pressure"]


def half_gap(ym, eta):
    """Half the gap ``int_ym^ys dy / sqrt(2 (cosh y - cosh ym))`` with ``ys = ym + eta`` (``ym >= 0``, ``eta >= 0``).

    ``2 exp(-ym/2) [K(k) - F(phi, k)]``, ``k = exp(-ym)``, ``sin phi = exp(-eta/2)``
    (the classical Verwey-Overbeek form), written as the single integral
    ``2 exp(-ym/2) F(chi, k)`` with ``tan chi = 1 / (k' tan phi)`` (Legendre's
    addition theorem), which has no cancellation at small gaps.
    """
    ym = np.asarray(ym, dtype=float)
    eta = np.asarray(eta, dtype=float)
    kprime = np.sqrt(-np.expm1(-2.0 * ym))
    chi = np.arctan2(np.sqrt(-np.expm1(-eta)), kprime * np.exp(-0.5 * eta))
    with np.errstate(divide="ignore", invalid="ignore"):
        return 2.0 * np.exp(-0.5 * ym) * ellipkinc(chi, np.exp(-2.0 * ym))


def _sigmoid(x):
    return expit(x)


def _sigmoid_c(x):  # 1 - sigmoid(x) without cancellation
    return expit(-x)


def _symmetric_state(xi, yinf, p):
    """(ym, eta, P) of identical surfaces as a function of the root variable ``xi`` (increasing xi: smaller gap)."""
    g = math.cosh(0.5 * yinf)
    sinf = 2.0 * math.sinh(0.5 * yinf)
    if p == 0.0:  # constant potential: ym = yinf sigma(xi), eta = yinf sigma(-xi)
        ym = yinf * _sigmoid(xi)
        eta = yinf * _sigmoid_c(xi)
        return ym, eta, 2.0 * np.sinh(0.5 * ym) ** 2
    if p == 1.0:  # constant charge: eta = yinf sigma(-xi), ym explicit
        eta = yinf * _sigmoid_c(xi)
        eps = yinf * _sigmoid(xi)             # yinf - eta, without cancellation
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            a = np.arcsinh(sinf * sinf / (4.0 * np.sinh(0.5 * eta)))   # = ym + eta/2
            # ym = a - eta/2 loses digits at large gaps (ym -> 0); the same difference written as a product:
            # sinh(ym/2) = sinh((yinf + eta)/2) sinh(eps/2) / (2 sinh(eta/2) cosh((a + eta/2)/2))
            ym = 2.0 * np.arcsinh(np.sinh(0.5 * (yinf + eta)) * np.sinh(0.5 * eps)
                                  / (2.0 * np.sinh(0.5 * eta) * np.cosh(0.5 * (a + 0.5 * eta))))
            ym = np.where(np.isfinite(ym), ym, a - 0.5 * eta)  # tiny eta (gaps below ~1e-30): the plain form
        return ym, eta, 2.0 * np.sinh(0.5 * ym) ** 2
    c = g * (1.0 - p) / p
    dmax = sinf / c
    delta = dmax * _sigmoid(xi)              # ys - yinf
    s = sinf * _sigmoid_c(xi)                # the charge, >= 0
    ys = yinf + delta
    first = 4.0 * np.cosh(0.25 * (ys + yinf)) * np.sinh(0.25 * delta) + c * delta  # 2 sinh(ys/2) - s
    P = 0.5 * first * (2.0 * np.sinh(0.5 * ys) + s)
    ym = 2.0 * np.arcsinh(np.sqrt(0.5 * P))
    eta = 2.0 * np.arcsinh(s * s / (4.0 * np.sinh(0.5 * (ys + ym))))
    return ym, eta, P


def _illinois(f, lo, hi, flo, fhi, maxit=100, ftol=1e-14, xtol=1e-14):
    """Vectorised Illinois (modified regula falsi) root of ``f`` with ``f(lo)``, ``f(hi)`` of opposite signs.

    A point is done once ``|f| <= ftol`` or its bracket is narrower than ``xtol (1 + |x|)``.
    """
    lo, hi, flo, fhi = (np.array(a, dtype=float) for a in (lo, hi, flo, fhi))
    side = np.zeros(lo.shape, dtype=int)
    x = np.where(np.abs(flo) < np.abs(fhi), lo, hi)
    done = (np.abs(flo) <= ftol) | (np.abs(fhi) <= ftol)
    for _ in range(maxit):
        if np.all(done):
            break
        denom = fhi - flo
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = hi - fhi * (hi - lo) / denom
        bad = ~np.isfinite(xn) | (xn < np.minimum(lo, hi)) | (xn > np.maximum(lo, hi))
        xn = np.where(bad, 0.5 * (lo + hi), xn)
        x = np.where(done, x, xn)
        fx = f(x)
        same_lo = np.sign(fx) == np.sign(flo)
        # replace the end with the same sign; halve the other end's value if it was kept twice (Illinois)
        fhi = np.where(same_lo & (side == -1), 0.5 * fhi, fhi)
        flo = np.where(~same_lo & (side == 1), 0.5 * flo, flo)
        lo, flo = np.where(same_lo, x, lo), np.where(same_lo, fx, flo)
        hi, fhi = np.where(same_lo, hi, x), np.where(same_lo, fhi, fx)
        side = np.where(same_lo, -1, 1)
        done |= (np.abs(fx) <= ftol) | (np.abs(hi - lo) <= xtol * (1.0 + np.abs(x)))
    return x


_XI_GRID = np.arange(-60.0, 80.0 + 0.25, 0.5)


def symmetric_pressure(d, yinf, p):
    """Reduced pressure ``P`` between identical surfaces at reduced gaps ``d`` (> 0).

    Parameters
    ----------
    d : array of float
        Gaps in Debye lengths, > 0.
    yinf : float
        Reduced isolated-surface potential (its sign does not matter).
    p : float
        Regulation parameter in [0, 1].

    Returns
    -------
    (P, ym, ys) : arrays
        Pressure, midplane and surface potentials (``|yinf|`` taken positive).
    """
    d = np.asarray(d, dtype=float)
    yinf = abs(float(yinf))
    if yinf == 0.0:
        z = np.zeros_like(d)
        return z, z, z
    target = np.log(d)

    def lngap(xi):
        ym, eta, _ = _symmetric_state(xi, yinf, p)
        with np.errstate(divide="ignore"):
            return np.log(2.0 * half_gap(ym, eta))

    # ln(gap) decreases with xi: sample it on a grid, bracket every target between two samples, then refine
    grid = _XI_GRID
    F = lngap(grid)
    F = np.where(np.isfinite(F), F, np.where(grid < 0, np.inf, -np.inf))
    k = np.clip(np.searchsorted(-F, -target) - 1, 0, grid.size - 2)
    lo, hi = grid[k], grid[k + 1]
    flo, fhi = F[k] - target, F[k + 1] - target
    # outside the sampled range (gaps beyond ~1e-30 or ~100 Debye lengths): clipped, the caller never asks there
    flo = np.where(np.isfinite(flo) & (flo > 0), flo, 1.0)
    fhi = np.where(np.isfinite(fhi) & (fhi < 0), fhi, -1.0)
    xi = _illinois(lambda x: lngap(x) - target, lo, hi, flo, fhi)
    ym, eta, P = _symmetric_state(xi, yinf, p)
    return P, ym, ym + eta


# -- collocation for two different surfaces ----------------------------------------------------------------

def _cheb_matrices(n):
    """Chebyshev-Gauss-Lobatto points on [0, 1] (x_0 = 0, x_n = 1) and first and second derivative matrices."""
    k = np.arange(n + 1)
    t = np.cos(np.pi * k / n)  # 1 .. -1
    c = np.where((k == 0) | (k == n), 2.0, 1.0) * (-1.0) ** k
    X = t[:, None] - t[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    # map t in [1, -1] to x = (1 - t) / 2 in [0, 1]: d/dx = -2 d/dt
    D = -2.0 * D
    D2 = D @ D
    D2 -= np.diag(D2.sum(axis=1))  # rows sum to zero: constants are differentiated to exactly zero
    return 0.5 * (1.0 - t), D, D2


_CHEB = {}
#: Collocation error (estimate) accepted before a finer grid is tried, relative to |P| ...
_COLLOCATION_RTOL = 1e-6
#: ... or absolute (reduced pressure): below this no pressure matters (1e-18 x 2 c0 kT).
_ABS_FLOOR = 1e-18


def _cheb(n):
    if n not in _CHEB:
        _CHEB[n] = _cheb_matrices(n)
    return _CHEB[n]


def _bc_coefficients(yinf, p):
    g = math.cosh(0.5 * yinf)
    return p, (1.0 - p) * g, p * 2.0 * math.sinh(0.5 * yinf) + (1.0 - p) * g * yinf  # a s + b y = r


def collocation_pressure(d, surface1, surface2, n=None, maxit=100):
    """Reduced pressure between two surfaces by Chebyshev collocation, with an error estimate.

    Parameters
    ----------
    d : array of float
        Gaps in Debye lengths, > 0.
    surface1, surface2 : (float, float)
        ``(yinf, p)`` of each surface.
    n : int, optional
        Chebyshev degree; default chosen from the gap (24 below 0.5, 48 below 6, 80 beyond).

    Returns
    -------
    (P, error) : arrays
        Pressure and the spread of the first integral over the nodes (an estimate of P's absolute error).
    """
    def collocate(dg, s1, s2, deg, w0=None):
        return _collocate(dg, s1, s2, deg, maxit, w0=w0)
    return collocated_pressure(d, surface1, surface2, collocate, n)


def collocated_pressure(d, surface1, surface2, collocate, n=None):
    """:func:`collocation_pressure` with the one-grid solve ``collocate(d, surface1, surface2, n, w0=None) ->
    (P, error, w, converged)`` of an electrolyte (this z:z one's or :mod:`._pb_asymmetric`'s).

    Gaps are grouped by size, each group on its Chebyshev degree (``n`` for all if given); gaps where Newton
    fails are continued in the potentials; with ``n`` None, gaps left badly unresolved are redone on a finer
    grid once. Raises ArithmeticError where no solution is found.
    """
    d = np.atleast_1d(np.asarray(d, dtype=float))
    P = np.empty_like(d)
    err = np.empty_like(d)
    if n is None:
        groups = [(d < 0.05, 16), ((d >= 0.05) & (d < 1.0), 24), ((d >= 1.0) & (d < 8.0), 40), (d >= 8.0, 56)]
    else:
        groups = [(np.ones(d.shape, bool), n)]
    for mask, deg in groups:
        if np.any(mask):
            P[mask], err[mask] = _solve_group(d[mask], surface1, surface2, deg, collocate)
    if n is None:
        # steep profiles (high potentials of opposite sign at small gaps): redo badly unresolved gaps once on a
        # finer grid (the estimate is pessimistic by orders of magnitude, so only gross failures are redone)
        redo = err > _COLLOCATION_RTOL * np.abs(P) + _ABS_FLOOR
        if np.any(redo):
            P[redo], err[redo] = _solve_group(d[redo], surface1, surface2, 96, collocate)
    if not np.all(np.isfinite(err)):
        bad = d[~np.isfinite(err)]
        raise ArithmeticError(
            f"Poisson-Boltzmann collocation did not converge for surfaces (y, p) = {tuple(surface1)}, "
            f"{tuple(surface2)} at reduced gaps {bad[:3]} (Debye lengths), even by continuation in the potentials")
    return P, err


#: Continuation in the surface potentials (fraction of their values) for gaps where Newton from superposition
#: fails: first fraction, first step, and the smallest step tried before the gap is given up.
_HOMOTOPY_START, _HOMOTOPY_STEP, _HOMOTOPY_MIN_STEP = 0.1, 0.1, 1e-3


def _solve_group(d, surface1, surface2, n, collocate):
    """``collocate`` from the superposition guess; gaps where Newton fails are continued in the potentials.

    Newton from the superposition of the isolated profiles fails (|w| driven to 1) for high potentials of
    opposite sign at gaps of ~0.01-0.1 Debye lengths. There, gap by gap, the potentials are raised from 10 % of
    their values to their values, each Newton solve starting from the previous profile; the step grows by 1.5
    after a success and is halved after a failure. A gap still failing gets an infinite error estimate.
    """
    P, err, _, ok = collocate(d, surface1, surface2, n)
    for g in np.flatnonzero(~ok):
        dg = d[g:g + 1]

        def at(lam, w0=None):
            return collocate(dg, (lam * surface1[0], surface1[1]), (lam * surface2[0], surface2[1]), n, w0=w0)
        lam, step = _HOMOTOPY_START, _HOMOTOPY_STEP
        Pg, eg, w, okg = at(lam)
        while okg[0] and lam < 1.0:
            trial = min(1.0, lam + step)
            Pt, et, wt, okt = at(trial, w)
            if okt[0]:
                lam, Pg, eg, w = trial, Pt, et, wt
                step *= 1.5
            else:
                step *= 0.5
                if step < _HOMOTOPY_MIN_STEP:
                    break
        converged = okg[0] and lam == 1.0
        P[g], err[g] = Pg[0], (eg[0] if converged else np.inf)  # still failing: redone finer or refused
    return P, err


def newton_profile(d, n, gammas, lines, equation, maxit, w0=None):
    """Newton solve of the collocated profile ``w = tanh(Y / 4)`` per gap on an ``n``-degree grid.

    ``gammas``: ``tanh(Y_inf / 4)`` of the two surfaces (the initial guess is the superposition of the isolated
    profiles, unless ``w0``); ``lines``: ``(a, b, r)`` of each surface's condition ``a s + b Y = r`` (``s`` the
    charge in the units of ``Y``); ``equation(w, w1, w2, om)``: the interior residual and the diagonal of its
    Jacobian (``om = 1 - w^2``). Returns ``(w, w', om, last Newton step per gap)``.
    """
    x01, D1, D2 = _cheb(n)
    G = d.size
    x = d[:, None] * x01[None, :]
    g1, g2 = gammas
    if w0 is None:
        w = np.tanh(np.arctanh(g1 * np.exp(-x)) + np.arctanh(g2 * np.exp(-(d[:, None] - x))))  # superposition in y
    else:
        w = np.array(w0, dtype=float)
    inv = 1.0 / d[:, None, None]
    D1g = D1[None] * inv
    D2g = D2[None] * inv * inv
    idx = np.arange(n + 1)
    J = np.empty((G, n + 1, n + 1))
    res = np.empty((G, n + 1))
    final = False
    last = np.full(G, np.inf)
    (a1, b1, r1), (a2, b2, r2) = lines
    # a failing gap (|w| driven to 1) divides by zero; it is flagged below (ok), so its warnings are noise
    with np.errstate(all="ignore"):
        for _ in range(maxit):
            # derivatives of w - w(0): at small gaps w is nearly constant, and differentiating the constant would
            # leave roundoff of order eps |D2| |w|, larger than the physics there (~ d^2)
            wc = w - w[:, :1]
            w1 = np.einsum("gij,gj->gi", D1g, wc)
            w2 = np.einsum("gij,gj->gi", D2g, wc)
            om = 1.0 - w * w
            res[:], diagonal = equation(w, w1, w2, om)
            J[:] = om[:, :, None] * D2g + (4.0 * w * w1)[:, :, None] * D1g
            J[:, idx, idx] += diagonal
            # surfaces: a s + b y = r with y = 4 atanh w; s1 = -y'(0) = -4 w'(0) / (1 - w0^2), s2 = +y'(d)
            for row, a, b, r, sign in ((0, a1, b1, r1, -1.0), (n, a2, b2, r2, 1.0)):
                wr, w1r, omr = w[:, row], w1[:, row], om[:, row]
                res[:, row] = sign * a * 4.0 * w1r / omr + b * 4.0 * np.arctanh(wr) - r
                J[:, row, :] = (sign * a * 4.0 / omr)[:, None] * D1g[:, row, :]
                J[:, row, row] += sign * a * 8.0 * w1r * wr / omr**2 + 4.0 * b / omr
            step = _batched_solve(J, -res)
            # damp so that |w| stays below 1 (at most 90 % of the way to the bound the step heads for, +1 or -1:
            # a step may cross zero, so the bound is set by the step's sign, not w's) and no step exceeds 0.5
            room = (1.0 - np.sign(step) * w) / np.maximum(np.abs(step), 1e-300)
            factor = np.minimum(1.0, np.minimum(0.9 * np.min(room, axis=1), 0.5 / np.maximum(np.max(np.abs(step), axis=1),
                                                                                               1e-300)))
            w = w + factor[:, None] * step
            last = np.max(np.abs(step), axis=1)
            # a gap that failed (NaN) is left for the caller; it must not keep the others iterating
            failed = ~np.isfinite(last)
            if np.all(failed):
                break
            biggest = float(np.max(last[~failed]))
            if final:
                break
            # Newton converges quadratically: after a step below 1e-7 one more leaves an error near roundoff (~1e-13)
            final = biggest < 1e-7
    w1 = np.einsum("gij,gj->gi", D1g, w - w[:, :1])
    om = 1.0 - w * w
    return w, w1, om, last


def _chebyshev_tail(w, n):
    """Largest of the last Chebyshev coefficients of each profile ``w`` (its truncation error)."""
    coef = np.abs(np.fft.rfft(np.concatenate([w, w[:, -2:0:-1]], axis=1), axis=1).real[:, -3:]) / n
    return np.max(coef, axis=1)


def _zz_equation(w, w1, w2, om):
    """Interior residual and Jacobian diagonal of ``y'' = sinh y`` in ``w``: ``w''(1 - w^2) + 2 w w'^2 = w (1 + w^2)``."""
    return w2 * om + 2.0 * w * w1 * w1 - w * (1.0 + w * w), -2.0 * w * w2 + 2.0 * w1 * w1 - 1.0 - 3.0 * w * w


def _collocate(d, surface1, surface2, n, maxit, w0=None):
    """Newton solve on an ``n``-degree grid per gap: (P, error estimate, profile w, converged mask)."""
    # unknown w = tanh(y/4): the isolated Gouy-Chapman profile is w = gamma e^-x, so w is smooth where y has
    # boundary layers (high potentials); y'' = sinh y becomes w''(1 - w^2) + 2 w w'^2 = w (1 + w^2)
    G = d.size
    (y1, p1), (y2, p2) = surface1, surface2
    w, w1, om, last = newton_profile(d, n, (math.tanh(0.25 * y1), math.tanh(0.25 * y2)),
                                     (_bc_coefficients(y1, p1), _bc_coefficients(y2, p2)), _zz_equation, maxit, w0)
    with np.errstate(all="ignore"):  # failed gaps (|w| = 1 or NaN) are flagged in ok below
        Pn = 8.0 * (w - w1) * (w + w1) / (om * om)  # C - 1 = 2 sinh^2(y/2) - y'^2/2 at every node
        size = (w * w + w1 * w1) / (om * om)
    k = np.argmin(size, axis=1)
    rows = np.arange(G)
    # error estimate: the last two Chebyshev coefficients of w (its truncation error) propagated into P
    tail = _chebyshev_tail(w, n)
    wk, w1k, omk = w[rows, k], w1[rows, k], om[rows, k]
    with np.errstate(all="ignore"):
        err = 16.0 * tail * (np.abs(wk) + np.abs(w1k) + tail) / omk**2 * (1.0 + n * n)
    ok = np.isfinite(last) & (last < 1e-7) & np.isfinite(Pn[rows, k]) & np.isfinite(err)
    return Pn[rows, k], err, w, ok


class DifferentSurfaces:
    """Reduced pressure between two given surfaces: the first integral in closed form, collocation where it
    finds no solution.

    :class:`~._pb_first_integral.FirstIntegral` solves most gaps in closed form (Carlson's ``R_F``) to ~1e-13;
    the gaps it does not bracket (between two pieces of a regulating surface's line, or beyond its grid) go to
    :func:`collocation_pressure`. One object per pair of surfaces: its samples serve every call. ``start``: the
    DifferentSurfaces of a nearby problem, whose solutions start this one's (see
    :class:`~._pb_first_integral.FirstIntegral`).
    """

    def __init__(self, surface1, surface2, start=None):
        self.surfaces = (tuple(surface1), tuple(surface2))
        self._first = FirstIntegral(surface1, surface2, start=None if start is None else start._first)

    def __call__(self, d):
        """(P, error) at gaps ``d`` (array, > 0, Debye lengths): pressure and an estimate of its absolute error."""
        d = np.atleast_1d(np.asarray(d, dtype=float))
        P, err, solved = self._first(d)
        err = err + 1e-13 * np.abs(P)   # and the quadrature's rounding
        if not np.all(solved):
            rest = ~solved
            P[rest], err[rest] = collocation_pressure(d[rest], *self.surfaces)
        return P, err


def different_pressure(d, surface1, surface2):
    """Reduced pressure and error estimate between two surfaces at gaps ``d`` (see :class:`DifferentSurfaces`)."""
    return DifferentSurfaces(surface1, surface2)(d)


def _batched_solve(J, b):
    """``J x = b`` for a stack of systems; a singular or non-finite system gives a NaN row, not an exception."""
    try:
        return np.linalg.solve(J, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full(b.shape, np.nan)
        for g in range(b.shape[0]):
            try:
                out[g] = np.linalg.solve(J[g], b[g])
            except np.linalg.LinAlgError:
                pass
        return out


def lsa_pressure(d, yinf1, yinf2):
    """Weak-overlap (linear superposition) pressure ``32 tanh(y1/4) tanh(y2/4) exp(-d)``."""
    return 32.0 * math.tanh(0.25 * yinf1) * math.tanh(0.25 * yinf2) * np.exp(-np.asarray(d, dtype=float))


# -- the table --------------------------------------------------------------------------------------------

_NODES = 16
#: Initial panels (PressureTable): width in ln d of the four below d = 1, and how many from d = 1 to d_hi.
_PANEL_BELOW, _PANELS_ABOVE = 0.8, 6
_T = np.cos(np.pi * (np.arange(_NODES) + 0.5) / _NODES)           # Chebyshev points of the first kind
_VANDER = np.polynomial.chebyshev.chebvander(_T, _NODES - 1)
_TO_COEF = np.linalg.inv(_VANDER)

#: Gauss-Legendre points of each plate-energy integral (PressureTable._assemble).
_W_POINTS = 24


def _energy_quadrature():
    """Gauss-Legendre rules for ``int_{t_k}^1 f dt`` at every node ``t_k`` and (last row) for ``int_{-1}^1 f dt``.

    Returns the points ``(_NODES + 1, _W_POINTS)``, the weights (same shape) and the Chebyshev values at the
    points ``(_NODES + 1) * _W_POINTS x _NODES`` (a panel's series times it: its values there).
    """
    x, w = np.polynomial.legendre.leggauss(_W_POINTS)
    starts = np.concatenate([_T, [-1.0]])
    half = 0.5 * (1.0 - starts)
    points = starts[:, None] + half[:, None] * (x + 1.0)[None, :]
    return points, half[:, None] * w[None, :], np.polynomial.chebyshev.chebvander(points.ravel(), _NODES - 1)


_W_T, _W_WEIGHTS, _W_VANDER = _energy_quadrature()
#: Chebyshev coefficients of a panel's series to those of its derivative (chebder, as one matrix product)
_DERIV = np.array([np.concatenate([np.polynomial.chebyshev.chebder(np.eye(_NODES)[j]), [0.0]])
                   for j in range(_NODES)]).T


def _clenshaw(coef, t):
    b1 = np.zeros_like(t)
    b2 = np.zeros_like(t)
    for k in range(coef.shape[1] - 1, 0, -1):
        b1, b2 = 2.0 * t * b1 - b2 + coef[:, k], b1
    return t * b1 - b2 + coef[:, 0]


class PressureTable:
    """Reduced pressure ``P(d)``, its derivative and the plate energy ``W(d)`` on ``d_lo <= d``.

    Piecewise Chebyshev series (16 nodes a panel) in ``u = ln d`` of
    ``P e^d`` and ``W e^d`` on ``[d_lo, d_hi]``; beyond ``d_hi`` the
    weak-overlap form, whose relative error there is below ``tol``. A panel is
    halved while its last two coefficients exceed ``tol`` times the largest
    ``|P e^d|`` on it (at most ``max_panels`` panels); ``error`` is the
    largest such estimate left (relative), ``solver_error`` the largest error
    estimate of the solver at the nodes (absolute, reduced).

    Parameters
    ----------
    solve : callable
        ``solve(d) -> (P, error)`` at an array of gaps.
    yinf1, yinf2 : float
        Isolated reduced potentials (for the weak-overlap tail).
    d_lo : float
        Smallest tabulated gap; below it the caller solves directly.
    tol : float
        Relative accuracy asked of the interpolation.
    d_need : float, optional
        Smallest gap needed now: the initial panels entirely below it are solved only when a smaller gap is
        asked for (``error`` solves them too).
    far : (float, float), optional
        ``(amplitude, ratio)`` of the weak-overlap tail ``amplitude exp(-d)`` and of its relative error
        ``~ ratio exp(-d)``, in place of the z:z salt's ``32 tanh(y1/4) tanh(y2/4)`` (other electrolytes).
    """

    def __init__(self, solve, yinf1, yinf2, *, d_lo=1e-4, tol=1e-10, max_panels=48, d_need=None, far=None):
        g1, g2 = math.tanh(0.25 * yinf1), math.tanh(0.25 * yinf2)
        self.amplitude = 32.0 * g1 * g2
        # the weak-overlap error is ~ (y1/y2 + y2/y1) e^-d relative: start the tail where that is below tol
        ratio = 2.0 if g1 == 0.0 or g2 == 0.0 else abs(g1 / g2) + abs(g2 / g1)
        if far is not None:  # another electrolyte's weak-overlap amplitude and error ratio (_pb_asymmetric)
            self.amplitude, ratio = far
        self.d_hi = float(min(36.0, max(20.0, math.log(4.0 * ratio / tol))))
        self.d_lo = float(d_lo)
        self._solve, self._tol, self._max_panels = solve, tol, max_panels
        # the initial layout: four panels 0.8 wide in ln d below one Debye length (to d = 0.04), then panels 2
        # wide (the budget of panels is for the refinements near contact), and six from 1 to d_hi. Before: panels 2 wide counted up from d_lo and eight above (estimates ~1e-16 there), and CC
        # against CP, whose pressure changes sign near d = 1, split the panels 1.2 and 2 wide below 1: a second
        # pass of 64 nodes after the first 160 (the passes, not the nodes, cost). Now 160 nodes in one pass for
        # 62 of 65 laws tried (53 before); five panels above left the far-out plate energy 4e-10 off at 17 Debye
        # lengths (test_pb_reuse, 1e-10), six 4e-12
        ul = math.log(self.d_lo)
        below = [e for e in np.concatenate([-_PANEL_BELOW * np.arange(4, 0, -1), np.arange(-3.2 - 2.0, ul, -2.0)])
                 if e > ul + 0.3]
        below.sort()
        edges = [ul] + below + [0.0] + list(np.linspace(0.0, math.log(self.d_hi), _PANELS_ABOVE + 1)[1:])
        panels = [(a, b) for a, b in zip(edges[:-1], edges[1:])]
        # the panels entirely below the smallest gap asked for (d_need) wait until a smaller gap is asked for:
        # a fit's data rarely come within 0.05 Debye lengths, and those panels are a quarter of the table
        cut = -math.inf if d_need is None else math.log(max(float(d_need), self.d_lo))
        self._pending = [(a, b) for a, b in panels if b <= cut]
        self._done = []
        self.solver_error = 0.0
        self._refine([(a, b) for a, b in panels if b > cut], reserve=len(self._pending))
        self._assemble()

    def _refine(self, panels, reserve=0):
        """Solve and halve ``panels`` until their estimates meet the tolerance (or the panel budget is spent)."""
        tol, done = self._tol, self._done
        while panels:
            us = np.concatenate([0.5 * (a + b) + 0.5 * (b - a) * _T for a, b in panels])
            dd = np.exp(us)
            P, err = self._solve(dd)
            self.solver_error = max(self.solver_error, float(np.max(err)) if np.size(err) else 0.0)
            q = (P * np.exp(dd)).reshape(len(panels), _NODES)
            coef = q @ _TO_COEF.T
            again = []
            for (a, b), qq, cc in zip(panels, q, coef):
                # the estimate is relative to the largest |P e^d| on the panel, with the absolute floor below
                # which no pressure matters (image attractions far out, where the weak-overlap amplitude is 0)
                scale = max(float(np.max(np.abs(qq))), _ABS_FLOOR * math.exp(math.exp(a)) / tol, 1e-300)
                est = float(np.max(np.abs(cc[-2:]))) / scale
                if est > tol and len(done) + len(again) + 2 * len(panels) + reserve < self._max_panels:
                    m = 0.5 * (a + b)
                    again += [(a, m), (m, b)]
                else:
                    done.append((a, b, qq, cc, est))
            panels = again

    def _assemble(self):
        """The series of the solved panels, and the plate energy integrated from the tail inwards."""
        done = sorted(self._done, key=lambda r: r[0])
        self.edges = np.array([r[0] for r in done] + [done[-1][1]])
        self._error = max(r[4] for r in done)
        self._cP = np.array([r[3] for r in done])
        self._cdP = self._cP @ _DERIV.T
        # the plate energy: integrate P dd = q e^-d e^u du panel by panel from the tail inwards. q (the series) is
        # smooth, e^-d is not: across the last panels it falls by up to e^-8, and the polynomial through the
        # integrand's 16 nodes that was integrated before left W 5e-8 (17 Debye lengths) to 4e-5 (22) off in
        # relative terms (100 mV constant potential against an uncharged constant-charge surface; a quadrature of
        # direct solves the reference). So each integral (node to the panel's right end, and the whole panel) is
        # Gauss-Legendre on the series times the exact e^-d e^u: 1e-12 at 17 and 5e-10 at 22 Debye lengths (where W
        # is 1e-19 of its value at contact).
        widths = np.diff(self.edges)
        centres = 0.5 * (self.edges[:-1] + self.edges[1:])
        u_nodes = centres[:, None] + 0.5 * widths[:, None] * _T[None, :]
        d_nodes = np.exp(u_nodes)
        uq = centres[:, None, None] + 0.5 * widths[:, None, None] * _W_T[None]
        dq = np.exp(uq)
        q_at = (self._cP @ _W_VANDER.T).reshape(uq.shape)
        integrals = 0.5 * widths[:, None] * np.sum(q_at * np.exp(-dq) * dq * _W_WEIGHTS[None], axis=2)
        W_right = self.amplitude * math.exp(-self.d_hi)         # the weak-overlap tail beyond d_hi
        totals = integrals[:, -1]                               # int over each panel
        beyond = W_right + np.concatenate([np.cumsum(totals[::-1])[::-1][1:], [0.0]])  # W at each panel's right end
        W_nodes = beyond[:, None] + integrals[:, :-1]
        qW = W_nodes * np.exp(d_nodes)
        self._cW = qW @ _TO_COEF.T

    def _ensure(self, d):
        """Solve the waiting panels if a gap in ``d`` lies below the solved ones."""
        if self._pending and d.size and float(np.min(d)) < math.exp(self.edges[0]):
            pending, self._pending = self._pending, []
            self._refine(pending)
            self._assemble()

    @property
    def error(self):
        """Largest relative estimate left over the whole table (solves the waiting panels)."""
        self._ensure(np.array([self.d_lo]))
        return self._error

    def _locate(self, d):
        u = np.log(d)
        i = np.clip(np.searchsorted(self.edges, u, side="right") - 1, 0, len(self.edges) - 2)
        a, b = self.edges[i], self.edges[i + 1]
        return i, (2.0 * u - a - b) / (b - a), b - a

    def pressure(self, d):
        """P at gaps ``d_lo <= d`` (array)."""
        self._ensure(d)
        out = np.empty_like(d)
        far = d >= self.d_hi
        out[far] = self.amplitude * np.exp(-d[far])
        near = ~far
        i, t, _ = self._locate(d[near])
        out[near] = _clenshaw(self._cP[i], t) * np.exp(-d[near])
        return out

    def dpressure(self, d):
        """dP/dd at gaps ``d_lo <= d``."""
        self._ensure(d)
        out = np.empty_like(d)
        far = d >= self.d_hi
        out[far] = -self.amplitude * np.exp(-d[far])
        near = ~far
        dn = d[near]
        i, t, w = self._locate(dn)
        q = _clenshaw(self._cP[i], t)
        dq_du = _clenshaw(self._cdP[i], t) * 2.0 / w
        out[near] = (dq_du / dn - q) * np.exp(-dn)
        return out

    def energy(self, d):
        """W = int_d^inf P dd' at gaps ``d_lo <= d``."""
        self._ensure(d)
        out = np.empty_like(d)
        far = d >= self.d_hi
        out[far] = self.amplitude * np.exp(-d[far])
        near = ~far
        i, t, _ = self._locate(d[near])
        out[near] = _clenshaw(self._cW[i], t) * np.exp(-d[near])
        return out
