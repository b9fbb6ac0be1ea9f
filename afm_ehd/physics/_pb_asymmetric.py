"""Numerics of the nonlinear Poisson-Boltzmann plate problem for any electrolyte, in reduced units.

A mixture of ions of valences ``z_i`` and bulk number densities ``n_i``
(electroneutral: ``sum z_i n_i = 0``). Reduced units: the potential
``y = e psi / k_B T`` (no valence in it), lengths in Debye lengths of the
ionic strength, ``kappa^2 = e^2 sum z_i^2 n_i / (eps k_B T)``, the charge
``s = e sigma / (eps k_B T kappa)`` and the pressure ``P = Pi / (k_B T sum z_i^2 n_i)``.
With the weights ``w_i = n_i / sum z_j^2 n_j`` (``sum w_i z_i^2 = 1``)

    y'' = G'(y),    G(y) = sum_i w_i (exp(-z_i y) - 1) >= 0,

and the first integral ``G(y) - y'^2 / 2 = P`` is the same at every point of
the gap (for a z:z salt ``G = (cosh z y - 1) / z^2``: the z:z law's units
``z y`` and ``z^2 P``). Electroneutrality makes ``G(y) = sum w_i phi(z_i y)``
with ``phi(x) = exp(-x) - 1 + x >= 0``: a sum of positive terms, evaluated
without cancellation at small potentials. An isolated surface has
``s = sign(y) sqrt(2 G(y))`` (Grahame's relation) and far out the
Debye-Hueckel tail ``y ~ Y_eff exp(-x)``.

Two solvers, both vectorised over gaps:

* :class:`IdenticalPlates` -- identical surfaces. The midplane (``y' = 0``) fixes
  ``P = G(y_m)``; the half-gap is ``int_{y_m}^{y_s} dy / sqrt(2 (G(y) - G(y_m)))``,
  computed by composite Gauss-Legendre in ``u`` with ``y = y_m cosh u`` (which
  removes the end singularity and is uniform as ``y_m -> 0``), to ~1e-14
  (against mpmath). The midplane potential is the parameter; one bracketed
  scalar root per gap.
* :func:`collocation_pressure` -- two different surfaces: Chebyshev collocation
  of ``y'' = G'(y)`` in ``w = tanh(q y / 4)`` (``q`` the largest valence) with
  damped Newton and continuation in the potentials where Newton fails; the error
  estimate is that of :mod:`._pb_numerics`' collocation.

The pressure tables are :class:`._pb_numerics.PressureTable`, with the far-field
amplitude ``2 Y_eff,1 Y_eff,2`` of this electrolyte.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.special import expit

from ._pb_numerics import _chebyshev_tail, collocated_pressure, newton_profile

__all__ = ["Electrolyte", "IdenticalPlates", "collocation_pressure", "DifferentPlates"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL40_X, _GL40_W = np.polynomial.legendre.leggauss(40)
_GL20_X, _GL20_W = np.polynomial.legendre.leggauss(20)
#: Widest panel in u of the half-gap quadrature (16 nodes each: ~1e-15 relative, tested against mpmath).
_PANEL = 4.0


def _phi_series(x):
    return x * x * (0.5 + x * (-1 / 6 + x * (1 / 24 + x * (-1 / 120 + x * (1 / 720 + x * (
        -1 / 5040 + x * (1 / 40320 + x * (-1 / 362880 + x / 3628800))))))))


def _phi(x):
    """``exp(-x) - 1 + x`` (>= 0), by its series where the plain form cancels."""
    return _phi_expm1(x)[0]


def _phi_expm1(x):
    """(``phi(x)``, ``expm1(-x)``): the plain form everywhere, the series patched in where it cancels
    (``|x| < 0.1``; evaluated there only -- the series over the whole array was a third of a solve)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(over="ignore"):
        em1 = np.expm1(-x)
    out = np.array(em1 + x, dtype=float)   # an array also for a 0-d x (em1 + x is then a numpy scalar)
    small = np.abs(x) < 0.1
    if np.any(small):
        out[small] = _phi_series(x[small])
    return out, em1


def _psi(x):
    """``phi(x) - x^2 / 2 = exp(-x) - 1 + x - x^2 / 2``, by its series (to x^17) where the plain form cancels."""
    x = np.asarray(x, dtype=float)
    series = np.zeros_like(x)
    for k in range(17, 2, -1):
        series = (series + (-1.0) ** k / math.factorial(k)) * x
    series = series * x * x
    with np.errstate(over="ignore"):
        return np.where(np.abs(x) < 0.5, series, np.expm1(-x) + x - 0.5 * x * x)


class Electrolyte:
    """``G(y)`` of a mixture of ions and its derivatives (reduced units, see the module docstring).

    Parameters
    ----------
    valences : sequence of int
        ``z_i`` (nonzero).
    densities : sequence of float
        Bulk number densities ``n_i`` (> 0, any unit: only their ratios enter); electroneutral.
    """

    def __init__(self, valences, densities):
        z = np.asarray(valences, dtype=float)
        n = np.asarray(densities, dtype=float)
        self.z = z
        self.w = n / float(np.sum(z * z * n))
        self.zmax = float(np.max(np.abs(z)))

    def mirrored(self):
        """The electrolyte with every valence reversed (``G(-y)``): a negative surface as a positive one."""
        m = Electrolyte.__new__(Electrolyte)
        m.z, m.w, m.zmax = -self.z, self.w, self.zmax
        return m

    def G(self, y):
        y = np.asarray(y, dtype=float)
        return np.sum(self.w * _phi(y[..., None] * self.z), axis=-1)

    def dG(self, y):
        """``G'(y) = -sum w z expm1(-z y)``: terms of one sign (that of y)."""
        y = np.asarray(y, dtype=float)
        with np.errstate(over="ignore"):
            return np.sum(-self.w * self.z * np.expm1(-y[..., None] * self.z), axis=-1)

    def d2G(self, y):
        y = np.asarray(y, dtype=float)
        with np.errstate(over="ignore"):
            return np.sum(self.w * self.z * self.z * np.exp(-y[..., None] * self.z), axis=-1)

    def increment(self, y0, D):
        """``G(y0 + D) - G(y0)`` without cancellation: ``sum w e^{-z y0} phi(z D) + D G'(y0)``."""
        y0 = np.asarray(y0, dtype=float)
        D = np.asarray(D, dtype=float)
        with np.errstate(over="ignore"):
            curv = np.sum(self.w * np.exp(-y0[..., None] * self.z) * _phi(D[..., None] * self.z), axis=-1)
        return curv + D * self.dG(y0)

    def charge(self, y):
        """Isolated-surface reduced charge ``sign(y) sqrt(2 G(y))`` (Grahame)."""
        y = np.asarray(y, dtype=float)
        return np.sign(y) * np.sqrt(2.0 * self.G(y))

    def potential(self, s):
        """Isolated-surface reduced potential of the reduced charge ``s`` (float): the inverse of :meth:`charge`."""
        s = float(s)
        if s == 0.0:
            return 0.0
        e = self if s > 0 else self.mirrored()
        return math.copysign(float(e.inverse(np.array([0.5 * s * s]))[0]), s)

    def capacitance(self, y):
        """Isolated diffuse-layer capacitance ``ds/dy = G'(y) / sqrt(2 G(y))`` (float; 1 at y = 0)."""
        y = float(y)
        if abs(y) < 1e-8:
            return 1.0 - y * float(np.sum(self.w * self.z ** 3)) / 3.0  # s = y (1 - m3 y / 6 + ...)
        return float(self.dG(y) / math.copysign(math.sqrt(2.0 * float(self.G(y))), y))

    def effective_potential(self, y):
        """``Y_eff`` of the far-field tail ``y ~ Y_eff exp(-x)`` of an isolated surface at potential ``y`` (float).

        ``Y_eff = y exp(-int_0^y (1/sqrt(2 G) - 1/t) dt)`` (for a z:z salt ``(4/z) tanh(z y / 4)``).
        """
        y = float(y)
        if y == 0.0:
            return 0.0
        e = self if y > 0 else self.mirrored()
        a = abs(y)

        def f(t):  # 1/sqrt(2G) - 1/t = (t^2 - 2G) / (t r (t + r)), r = sqrt(2G), t^2 - 2G = -2 sum w psi(z t)
            r = np.sqrt(2.0 * e.G(t))
            return -2.0 * np.sum(e.w * _psi(t[:, None] * e.z), axis=1) / (t * r * (t + r))
        cut = min(a, 2.0)
        I = 0.5 * cut * float(f(0.5 * cut * (1.0 + _GL40_X)) @ _GL40_W)   # smooth on [0, 2]: to rounding
        if a > cut:  # 1/sqrt(2G) decays like exp(-|z| t / 2): panels of width 1, 20 nodes each
            edges = np.linspace(cut, a, int(math.ceil(a - cut)) + 1)
            t = (0.5 * (edges[:-1] + edges[1:])[:, None] + 0.5 * np.diff(edges)[:, None] * _GL20_X[None, :]).ravel()
            vals = (1.0 / np.sqrt(2.0 * e.G(t))).reshape(-1, _GL20_X.size)
            I += float(np.sum(0.5 * np.diff(edges) * (vals @ _GL20_W))) - math.log(a / cut)
        return math.copysign(a * math.exp(I), y)

    def inverse(self, P):
        """The positive root ``y`` of ``G(y) = P`` (array, >= 0): Newton on ``ln G``, bracketed."""
        P = np.asarray(P, dtype=float)
        out = np.zeros_like(P)
        pos = P > 0.0
        if not np.any(pos):
            return out
        Pp = P[pos]
        neg = self.z < 0  # counterions of a positive surface: G >= w_k phi(z_k y) >= w_k z_k^2 y^2 / 2
        k = np.flatnonzero(neg)
        wk, zk = self.w[k], np.abs(self.z[k])
        hi = np.min(np.sqrt(2.0 * Pp[:, None] / (wk * zk * zk)), axis=1)
        L = np.log(2.0 * Pp[:, None] / wk)  # phi(-x) >= e^x / 2 for x >= 2
        hi = np.minimum(hi, np.min(np.where(L >= 2.0, L / zk, np.inf), axis=1))
        # Newton in (ln y, ln G): nearly linear (slope 2 in the Debye-Hueckel range, ~|z| y beyond), from the
        # Debye-Hueckel guess sqrt(2P), safeguarded by the bracket (0, hi]
        lhi = np.log(hi)
        llo = np.full_like(lhi, -np.inf)
        xi = np.minimum(0.5 * np.log(2.0 * Pp), lhi)
        lnP = np.log(Pp)
        act = np.arange(xi.size)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for _ in range(100):
                xa, la, ha = xi[act], llo[act], lhi[act]
                ya = np.exp(xa)
                g = self.G(ya)
                f = np.log(g) - lnP[act]
                ha = np.where(f > 0, xa, ha)
                la = np.where(f <= 0, xa, la)
                xn = xa - f * g / (ya * self.dG(ya))
                bad = ~np.isfinite(xn) | (xn < la) | (xn > ha)
                mid = np.where(np.isfinite(la), 0.5 * (la + ha), ha - 1.0)
                xn = np.where(bad, mid, xn)
                xi[act], llo[act], lhi[act] = np.where(f == 0.0, xa, xn), la, ha
                # ln G is known to its rounding (~1e-16): the step below 1e-15 is converged
                act = act[(np.abs(xn - xa) > 1e-15 * np.maximum(1.0, np.abs(xa))) & (np.abs(f) > 1e-15)]
                if act.size == 0:
                    break
        y = np.exp(xi)
        out[pos] = y
        return out


def half_gap(e, ym, eta):
    """``int_{ym}^{ym + eta} dy / sqrt(2 (G(y) - G(ym)))`` (``ym > 0``, ``eta >= 0``; arrays).

    With ``y = ym cosh u``: ``int_0^U ym sinh u du / sqrt(2 (G(y) - G(ym)))``, ``U = 2 asinh(sqrt(eta / 2 ym))``;
    the integrand is smooth and bounded (-> 1 where the potential is small). Composite Gauss-Legendre, 16
    nodes on each of ``ceil(U / 4)`` equal panels (all panels of all points evaluated together).
    """
    ym = np.asarray(ym, dtype=float)
    eta = np.asarray(eta, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        U = 2.0 * np.arcsinh(np.sqrt(0.5 * eta / ym))
    ok = np.isfinite(U) & (eta > 0.0)
    out = np.where(eta == 0.0, 0.0, np.inf)
    m = np.where(ok, np.maximum(1, np.ceil(U / _PANEL)), 0).astype(int)
    sel = np.flatnonzero(ok)
    if sel.size == 0:
        return out
    # all panels of all points in one pass (ragged: panel -> its point), summed back per point; grouping the
    # points by their panel count took ~7 small passes per call
    mm = m[sel]
    h = U[sel] / mm
    owner = np.repeat(np.arange(sel.size), mm)
    j = np.arange(owner.size) - np.repeat(np.cumsum(mm) - mm, mm)
    u = h[owner][:, None] * (j[:, None] + 0.5 * (1.0 + _GL_X[None, :]))        # (panels, nodes)
    ys = ym[sel]
    # G(ym + D) - G(ym) = sum w e^{-z ym} phi(z D) + D G'(ym): e^{-z ym} and G'(ym) once per point, not per node
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        E0 = (e.w * np.exp(-ys[:, None] * e.z))[owner]                          # (panels, ions)
        yo = ys[owner][:, None]
        sh = np.sinh(0.5 * u)
        D = 2.0 * yo * sh * sh
        inc = np.einsum("pkl,pl->pk", _phi(D[..., None] * e.z), E0) + D * e.dG(ys)[owner][:, None]
        R = yo * (2.0 * sh * np.cosh(0.5 * u)) / np.sqrt(2.0 * inc)
    out[sel] = np.bincount(owner, 0.5 * h[owner] * (R @ _GL_W), minlength=sel.size)
    return out


def _sig(x):
    return expit(x)


class IdenticalPlates:
    """Reduced pressure between two identical surfaces ``(yinf, p)`` in electrolyte ``e``, at any gaps.

    The state is parametrised by the midplane potential ``ym`` (xi -> -inf: the isolated surface, infinite
    gap; xi -> +inf: contact), so ``P = G(ym)`` is explicit: constant potential ``ym = yinf sigma(xi)``;
    regulation ``ym = y_c sigma(xi)`` with ``y_c = yinf + sinf / c`` the uncharged surface state both plates
    tend to at contact; constant charge ``ym = exp(xi)``. The surface's rise over the midplane, ``eta = ys - ym``,
    is the one root of ``2 (G(ym + eta) - G(ym)) = s(ys)^2`` with ``s`` on the boundary-condition line
    (written as an increment, without cancellation; safeguarded Newton). Negative surfaces are solved as
    positive ones in the mirrored electrolyte.
    """

    _GRID = np.arange(-36.0, 48.0 + 0.25, 0.5)

    def __init__(self, e, yinf, p):
        if yinf < 0:
            e, yinf = e.mirrored(), -yinf
        self.e, self.yinf, self.p = e, float(yinf), float(p)
        self.sinf = float(e.charge(self.yinf))
        self.g = e.capacitance(self.yinf)
        self.c = self.g * (1.0 - p) / p if 0.0 < p < 1.0 else None
        # close to constant charge (c -> 0) the regulated states' ym = y_c sigma(xi), y_c = yinf + sinf / c,
        # is huge: the grid's far end (xi = -36, ym ~ y_c e^-36) then missed the large gaps (p = 1 - 1e-13:
        # every root ran its 30 iterations, 0.4 s a law, 0.5 % off constant charge); shifted down by
        # ln(y_c / yinf) it reaches the states the constant-charge grid does (the ordinary grid, as before,
        # while y_c < 50 yinf)
        top = self.yinf + self.sinf / self.c if self.c is not None and self.yinf > 0 else None
        shift = math.log(top / self.yinf) if top is not None and top > 50.0 * self.yinf else 0.0
        self._grid = self._GRID - shift
        self._shift = shift
        self._samples = None
        self._etas = None

    def midplane(self, xi):
        """The midplane potential ``ym`` at the parameter values ``xi`` (array): all the pressure needs."""
        Y, S, p = self.yinf, self.sinf, self.p
        xi = np.asarray(xi, dtype=float)
        if p == 0.0:
            return Y * _sig(xi)
        if p == 1.0:
            return np.exp(np.minimum(xi, 4.0))
        return (Y + S / self.c) * _sig(xi)

    def state(self, xi, start=None, pressure=True):
        """(ym, eta, P) at the parameter values ``xi`` (array); ``start``: a guess of ``eta`` there (a nearby
        state's, e.g. the last iterate of a root in ``xi``), or None for the closed-form start; with
        ``pressure=False`` P is None (the roots in xi need only the gap)."""
        e, Y, S, p = self.e, self.yinf, self.sinf, self.p
        G = e.G if pressure else (lambda y: None)
        xi = np.asarray(xi, dtype=float)
        if p == 0.0:
            ym = Y * _sig(xi)
            return ym, Y * _sig(-xi), G(ym)
        if p == 1.0:
            ym = np.exp(np.minimum(xi, 4.0))   # beyond (ym ~ 55) G overflows: gaps far below 1e-30
            # f(eta) = 2 (G(ym + eta) - G(ym)) - S^2: convex increasing, root <= min(Y, S^2 / 2 G'(ym)) (G is
            # superadditive and lies above its tangent): Newton from there descends monotonically to it
            with np.errstate(divide="ignore", over="ignore"):
                eta = np.minimum(Y, S * S / (2.0 * e.dG(ym)))
            eta = _warm(eta, start, Y)
            return ym, self._newton(ym, eta, np.zeros_like(ym), np.full_like(ym, Y), lambda i, et: S), G(ym)
        c = self.c
        top = Y + S / c
        ym = top * _sig(xi)
        emax = top * _sig(-xi)                    # top - ym without cancellation: where the charge is zero
        s0 = S - c * (ym - Y)
        with np.errstate(divide="ignore", invalid="ignore"):
            first = np.clip(s0 * s0 / (2.0 * e.dG(ym) + 2.0 * c * s0), 0.0, emax)
        guess = _warm(np.where(ym < Y, np.clip(Y - ym, 0.0, emax), first), start, emax)
        eta = self._newton(ym, guess, np.zeros_like(ym), emax, lambda i, et: S - c * (ym[i] + et - Y))
        return ym, eta, G(ym)

    def _newton(self, ym, eta, lo, hi, charge):
        """Root ``eta`` in [lo, hi] of ``2 (G(ym + eta) - G(ym)) - s^2``, ``s = charge(i, eta)`` at the points ``i``."""
        e = self.e
        eta, lo, hi = np.array(eta, dtype=float), np.array(lo, dtype=float), np.array(hi, dtype=float)
        ds = 0.0 if self.p == 1.0 else -self.c
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # per point once: w e^{-z ym}, expm1(-z ym), G(ym), G'(ym); per iteration one phi(z eta) gives the
            # increment G(ym + eta) - G(ym), G'(ym + eta) = -sum w z (e^{-z ym} expm1(-z eta) + expm1(-z ym))
            # and G(ym + eta) (three passes over the ions before)
            wz = e.w * e.z
            m1 = np.expm1(-ym[:, None] * e.z)
            X0 = m1 + 1.0
            E0 = e.w * X0
            G0 = e.G(ym)
            dG0 = -(m1 @ wz)
            # on the whole arrays, converged points frozen by the mask: at these sizes (a few hundred points)
            # the cost is numpy's per-call overhead, which the subsets' indexing doubled
            act = np.ones(ym.shape, dtype=bool)
            every = slice(None)
            for _ in range(60):
                s = charge(every, eta)
                ph, em1 = _phi_expm1(eta[:, None] * e.z)
                inc = np.einsum("pk,pk->p", E0, ph) + eta * dG0
                f = 2.0 * inc - s * s
                fp = -2.0 * ((X0 * em1 + m1) @ wz) - 2.0 * s * ds
                lo = np.where(act & (f < 0), eta, lo)
                hi = np.where(act & (f > 0), eta, hi)
                en = eta - f / fp
                bad = ~np.isfinite(en) | (en < lo) | (en > hi)
                en = np.where(bad, 0.5 * (lo + hi), en)
                size = 2.0 * (G0 + inc) + s * s
                step = np.abs(en - eta)
                # a Newton step (not a bisection) below 1e-9 of eta leaves an error ~ its square: the step's
                # result is taken without evaluating it (the loop ran one more pass to see a 4e-16 step)
                keep = (act & (step > 4e-16 * np.abs(en)) & (np.abs(f) > 4e-16 * size) & (f != 0.0)
                        & (bad | (step > 1e-9 * np.abs(en))))
                eta = np.where(act & (f != 0.0), en, eta)
                act = keep
                if not act.any():
                    break
        return eta

    def lngap(self, xi):
        ym, eta, _ = self.state(xi, pressure=False)
        with np.errstate(divide="ignore"):
            return np.log(2.0 * half_gap(self.e, ym, eta))

    def __call__(self, d):
        """(P, error) at reduced gaps ``d`` (array, > 0); the error estimate is the quadrature's rounding."""
        d = np.atleast_1d(np.asarray(d, dtype=float))
        if self.yinf == 0.0:
            return np.zeros_like(d), np.zeros_like(d)
        if self._samples is None:
            ym, eta, _ = self.state(self._grid, pressure=False)
            with np.errstate(divide="ignore"):
                F = np.log(2.0 * half_gap(self.e, ym, eta))
            self._etas = eta
            # an undefined sample (nan) is taken as the end of the grid it lies at; an infinite one keeps its
            # sign: ln(2 half gap) = -inf where eta underflows to 0 near constant charge (p -> 1, whose
            # zero-charge state is far out) -- made +inf, it broke the monotone samples the roots bracket on
            F = np.where(np.isnan(F), np.where(self._grid < -self._shift, np.inf, -np.inf), F)
            self._samples = F
        grid, F = self._grid, self._samples
        target = np.log(d)
        k = np.clip(np.searchsorted(-F, -target) - 1, 0, grid.size - 2)
        # each root's states start their inner Newton from the last iterate's eta (xi moves less every step:
        # 2-3 inner iterations instead of ~10 from the closed-form start)
        # the first from the samples' eta, interpolated linearly in ln d between the two that bracket the root
        # (where both are finite; else the closed-form start)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (target - F[k]) / (F[k + 1] - F[k])
            last = self._etas[k] + t * (self._etas[k + 1] - self._etas[k])
        last = np.where(np.isfinite(last) & (t >= 0) & (t <= 1), last, np.nan)

        def lngap(x, idx):
            ym, eta, _ = self.state(x, start=last[idx], pressure=False)
            last[idx] = eta
            with np.errstate(divide="ignore"):
                return np.log(2.0 * half_gap(self.e, ym, eta))
        xi = _invert(lngap, grid, F, k, target)
        P = self.e.G(self.midplane(xi))
        return P, 1e-14 * np.abs(P)


def _warm(guess, start, upper):
    """``guess``, or ``start`` (clipped to [0, upper]) where that is given and finite."""
    if start is None:
        return guess
    return np.where(np.isfinite(start), np.clip(start, 0.0, upper), guess)


def _invert(fun, grid, F, k, target, maxit=30):
    """``x`` with ``fun(x) = target`` (arrays), ``fun`` decreasing (called as ``fun(x[idx], idx)``: the points'
    indices let it warm-start), sampled as ``F`` on ``grid``; the target
    bracketed by samples ``k``, ``k + 1``. Start: cubic Lagrange interpolation of x(F) on the samples
    ``k - 1 .. k + 2`` (a Newton step with its slope second), then secant steps, bisection when one leaves the
    bracket; only the points not yet done are evaluated."""
    n = grid.size
    lo, hi = grid[k].copy(), grid[k + 1].copy()
    flo, fhi = F[k] - target, F[k + 1] - target
    idx = np.clip(k[:, None] + np.arange(-1, 3)[None, :], 0, n - 1)
    Fs, xs = F[idx], grid[idx]
    x0 = np.zeros(k.shape)
    dx = np.zeros(k.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        for i in range(4):
            wgt = np.ones(k.shape)
            dw = np.zeros(k.shape)
            for m in range(4):
                if m != i:
                    wgt = wgt * (target - Fs[:, m]) / (Fs[:, i] - Fs[:, m])
                    dw = dw + 1.0 / (target - Fs[:, m])
            x0 = x0 + wgt * xs[:, i]
            dx = dx + wgt * dw * xs[:, i]
    good = np.isfinite(x0) & (x0 > lo) & (x0 < hi) & np.isfinite(flo) & np.isfinite(fhi)
    x = np.where(good, x0, 0.5 * (lo + hi))
    slope = np.where(good & np.isfinite(dx), dx, (hi - lo) / np.where(fhi != flo, fhi - flo, -1.0))
    xp = np.full(k.shape, np.nan)
    fp = np.full(k.shape, np.nan)
    act = np.arange(k.size)
    for it in range(maxit):
        xa = x[act]
        fa = fun(xa, act) - target[act]
        l, h = lo[act], hi[act]
        # the bracket (fun decreasing: f > 0 left of the root)
        left = fa > 0
        l = np.where(left, xa, l)
        h = np.where(left, h, xa)
        lo[act], hi[act] = l, h
        with np.errstate(invalid="ignore", divide="ignore"):
            sec = xa - fa * (xa - xp[act]) / (fa - fp[act])
            newton = xa - fa * slope[act]
        xn = np.where(np.isfinite(sec), sec, newton)
        bad = ~np.isfinite(xn) | (xn <= np.minimum(l, h)) | (xn >= np.maximum(l, h))
        xn = np.where(bad, 0.5 * (l + h), xn)
        xp[act], fp[act] = xa, fa
        # done: ln d matched to 1e-13 (P to ~1e-13 d), whose secant step (taken, not evaluated) is then at rounding
        done = (fa == 0.0) | (np.abs(xn - xa) <= 1e-14 * (1.0 + np.abs(xa))) | (np.abs(fa) <= 1e-13)
        x[act] = np.where((fa == 0.0) | (done & bad), xa, xn)  # a converged point keeps its last good iterate
        act = act[~done]
        if act.size == 0:
            break
    return x


# -- two different surfaces: collocation --------------------------------------------------------------------

def _line(e, yinf, p):
    """``a s + b y = r`` of a surface ``(yinf, p)``."""
    g = e.capacitance(yinf)
    sinf = float(e.charge(yinf))
    return p, (1.0 - p) * g, p * sinf + (1.0 - p) * g * yinf


def collocation_pressure(e, d, surface1, surface2):
    """Reduced pressure and error estimate between surfaces ``(yinf, p)`` at gaps ``d`` (Chebyshev collocation)."""
    return collocated_pressure(d, surface1, surface2, functools.partial(_collocate, e))


def _collocate(e, d, surface1, surface2, n, maxit=100, w0=None):
    """Newton on an ``n``-degree grid per gap, unknown ``w = tanh(q y / 4)``: (P, error, w, converged)."""
    # in Y = q y the equation is Y'' = q G'(Y / q) =: F(Y) (sinh Y for a z:z salt with q = z); with
    # Y = 4 atanh w: w'' (1 - w^2) + 2 w w'^2 = (1 - w^2)^2 F / 4
    q = e.zmax
    G = d.size
    (y1, p1), (y2, p2) = surface1, surface2
    lines = []
    for y, p in ((y1, p1), (y2, p2)):
        a, b, r = _line(e, y, p)
        lines.append((a, b, q * r))   # a s_Y + b Y = q r with s_Y = q s

    def equation(w, w1, w2, om):
        Y = 4.0 * np.arctanh(w)
        F = q * e.dG(Y / q)
        Fp = e.d2G(Y / q)
        # d/dw of -(1 - w^2)^2 F(Y) / 4 with dY/dw = 4 / (1 - w^2)
        return (w2 * om + 2.0 * w * w1 * w1 - 0.25 * om * om * F,
                -2.0 * w * w2 + 2.0 * w1 * w1 - om * Fp + w * om * F)
    w, w1, om, last = newton_profile(d, n, (math.tanh(0.25 * q * y1), math.tanh(0.25 * q * y2)), lines, equation,
                                     maxit, w0)
    with np.errstate(all="ignore"):
        y = 4.0 * np.arctanh(w) / q
        v = 4.0 * w1 / om / q               # y'
        Gy = e.G(y)
        size = Gy + 0.5 * v * v
        Pn = Gy - 0.5 * v * v
    k = np.argmin(np.where(np.isfinite(size), size, np.inf), axis=1)
    rows = np.arange(G)
    tail = _chebyshev_tail(w, n)
    wk, w1k, omk = w[rows, k], w1[rows, k], om[rows, k]
    with np.errstate(all="ignore"):
        # the z:z estimate (reduced by 2 c0 kT, potentials q y) in these units: / q^2, and the growth of G
        # beyond the sinh of a z:z salt at the node (its ratio of second derivatives)
        grow = np.maximum(1.0, e.d2G(y[rows, k]) / np.cosh(q * y[rows, k]))
        err = 16.0 * tail * (np.abs(wk) + np.abs(w1k) + tail) / omk ** 2 * (1.0 + n * n) / (q * q) * grow
    ok = np.isfinite(last) & (last < 1e-7) & np.isfinite(Pn[rows, k]) & np.isfinite(err)
    return Pn[rows, k], err, w, ok


class DifferentPlates:
    """Reduced pressure between two different surfaces in electrolyte ``e`` (collocation), as ``(P, error)``."""

    def __init__(self, e, surface1, surface2):
        self.e = e
        self.surfaces = (tuple(surface1), tuple(surface2))

    def __call__(self, d):
        return collocation_pressure(self.e, d, *self.surfaces)
