"""Deflection of the wall under a contact pressure, in a basis that carries the contact edge.

Inside a contact of radius ``a`` the pressure is expanded as

    p(r) = sum_n c_n phi_n(r / a),   phi_n(x) = (1 - x^2)^(-1/2) P_n^(0,-1/2)(1 - 2 x^2),   x < 1,

and is zero beyond ``a`` (``P_n^(0,-1/2)`` the Jacobi polynomials). The
factor ``(1 - x^2)^(-1/2)`` is the edge behaviour of every linear-elastic
frictionless contact (locally a half-space), so the smooth remainder is
resolved by a few polynomials, and the strength of the edge singularity is
one linear form in the coefficients,

    p ~ sqrt(a / 2) (sum_n c_n P_n(-1)) / sqrt(a - r),   P_n(-1) = (-1)^n binom(n - 1/2, n),

which the contact solver sets to zero (a finite-stress edge: no adhesion,
Maugis-Dugdale) or to the Griffith value (JKR). The basis is exact in both
spaces:

* Hankel transform (Tranter's integral):
  ``int_0^1 x phi_n(x) J0(k x) dx = g_n j_2n(k)``, ``g_n = |P_n(-1)|``
  (``j`` the spherical Bessel function); so the force is ``2 pi a^2 c_0``.
* Half-space deflection (``C = 2 / (E* k)``, a Weber-Schafheitlin integral):
  inside the contact ``phi_n`` is an eigenfunction,
  ``w = (2 a / E*) lambda_n P_n(1 - 2 rho^2)`` with
  ``lambda_n = Gamma(n + 1/2)^2 / (2 n!^2)``, ``rho = r / a``; outside it is
  a Gauss hypergeometric series in ``1 / rho^2``.
* Any other wall (bonded layer, bilayer) adds the remainder
  ``C(k) - 2 / (E* k)``, which decays like ``exp(-2 k L)`` in the top
  layer's thickness ``L``, integrated in Hankel space up to ``k L = 18``
  (the deflection operator's rule, :mod:`.deflection`).

A uniform disc load (the Dugdale zone of the Maugis-Dugdale law) has the
same two parts: the half-space's elliptic-integral closed form and the
Hankel-space remainder of ``c^2 J1(k c) / (k c)``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import special

from ..physics.elasticity import halfspace_ring_kernel
from . import quadrature as quad
from .deflection import MAX_WAVENUMBERS, REMAINDER_KL_MAX, S_POINTS_PER_RADIAN

__all__ = ["EdgeBasis", "edge_values", "halfspace_disc_deflection"]

#: Fewest wavenumber panels of the remainder rule. The remainder ``k C(k) - 2/E*`` is smooth on the
#: scale 1/L, so six 16-point panels over k L < 18 integrate it (with a contact a thickness wide)
#: to the deflection operator's 1e-9 (tests/test_contact.py compares the two); the panel operator's
#: sixteen serve its wider range of sources and targets.
MIN_K_PANELS_EDGE = 6
#: Gauss points per wavenumber panel and periods of the fastest oscillation per panel (16 points integrate 3 periods
#: to ~1e-14; the deflection operator's longer panels, 32 points over 8 periods, would double the six-panel minimum).
K_PANEL_POINTS = 16
K_PANEL_PERIODS = 3.0
#: The basis' Hankel transforms come from Tranter's closed form a^2 g_n j_2n(k a) (spherical Bessel functions, ~8x
#: the cost of a J0 each) once the quadrature would need more than this many points per mode (a contact wider
#: than about 30 layer thicknesses); below, from the quadrature in x = sin(theta).
CLOSED_FORM_RATIO = 10
#: Outside the contact the half-space part uses the hypergeometric series beyond this rho = r / a
#: (1/rho^2 < 0.8, where it costs microseconds) and a graded ring-kernel quadrature inside it.
FAR_RHO = 1.12


def _log_gamma_ratio(n: np.ndarray) -> np.ndarray:
    """``log(Gamma(n + 1/2) / n!)``."""
    return special.gammaln(n + 0.5) - special.gammaln(n + 1.0)


def edge_values(modes: int) -> np.ndarray:
    """``P_n^(0,-1/2)(-1) = (-1)^n Gamma(n + 1/2) / (n! sqrt(pi))`` for n < modes."""
    n = np.arange(modes)
    return (-1.0) ** n * np.exp(_log_gamma_ratio(n)) / math.sqrt(math.pi)


def halfspace_disc_deflection(r, c: float, plane_strain_modulus: float) -> np.ndarray:
    """Deflection [m/Pa] of a half-space (E*) at radii ``r`` under a unit pressure on ``r < c``.

    ``(4 c / (pi E*)) E(r^2/c^2)`` inside, ``(4 r / (pi E*)) [E(c^2/r^2) - (1 - c^2/r^2) K(c^2/r^2)]``
    outside (``K``, ``E`` complete elliptic integrals of parameter m).
    """
    r = np.asarray(r, dtype=float)
    out = np.empty_like(r)
    inside = r <= c
    m = (r[inside] / c) ** 2
    out[inside] = 4.0 * c / math.pi * special.ellipe(m)
    ro = r[~inside]
    m = (c / ro) ** 2
    out[~inside] = 4.0 * ro / math.pi * (special.ellipe(m) - (1.0 - m) * special.ellipk(m))
    return out / plane_strain_modulus


class EdgeBasis:
    """The edge basis of one contact radius on one wall.

    Parameters
    ----------
    response : WallResponse
        The wall (``wall.response``); rigid walls are not accepted.
    radius : float
        Contact radius a [m], > 0.
    modes : int
        Number of basis functions (polynomial degrees 0 .. modes - 1).
    span : float
        Largest radius [m] at which deflections will be asked (sets the
        wavenumber rule of the remainder); larger radii rebuild the rule.
    """

    def __init__(self, response, radius: float, modes: int, span: float, weights: dict | None = None):
        self.response = response
        # compliance weights by wavenumber rule, shared by the bases of one wall (the rule is often the same)
        self._weights = {} if weights is None else weights
        self.a = float(radius)
        self.modes = int(modes)
        self.estar = float(response.plane_strain_modulus)
        n = np.arange(self.modes)
        self._n = n
        self._g = np.exp(_log_gamma_ratio(n)) / math.sqrt(math.pi)
        self._lam = np.exp(2.0 * special.gammaln(n + 0.5) - 2.0 * special.gammaln(n + 1.0)) / 2.0
        self._rules = {}
        self._quadrature_weights = {}  # span -> the wavenumber rule's own weights (before the compliance)
        self._span = max(float(span), self.a)

    # -- wavenumber rule of the remainder ------------------------------------------------
    def _rule(self, r_max: float):
        if self.response.thickness is None:
            return None
        span = self._span
        while span < r_max:
            span *= 2.0
        if span in self._rules:
            return self._rules[span]
        L = self.response.thickness
        k_max = REMAINDER_KL_MAX / L
        r_sum = self.a + span
        width = K_PANEL_PERIODS * 2.0 * math.pi / r_sum
        n_panels = max(MIN_K_PANELS_EDGE, int(math.ceil(k_max / width)))
        if n_panels * K_PANEL_POINTS > MAX_WAVENUMBERS:
            raise ValueError(f"a contact radius of {self.a:.4g} m (deflections out to {span:.4g} m) on a layer "
                             f"{L:.4g} m thick would need {n_panels * K_PANEL_POINTS} wavenumber points, more than "
                             f"{MAX_WAVENUMBERS}: contact radii beyond about 1000 thicknesses are outside this solver")
        u, _, w = quad.gauss_legendre_unit(K_PANEL_POINTS)
        width = k_max / n_panels
        k = ((width * np.arange(n_panels))[:, None] + width * u[None, :]).ravel()
        wk = np.tile(width * w, n_panels)
        key = (k_max, n_panels)
        if key not in self._weights:
            if len(self._weights) > 256:
                self._weights.clear()
            self._weights[key] = wk * (k * np.asarray(self.response.compliance(k), dtype=float) - 2.0 / self.estar)
        weight = self._weights[key]
        # the contact basis in Hankel space, per unit c_n: a^2 int_0^1 x phi_n(x) J0(k a x) dx, by Gauss-Legendre
        # in x = sin(theta), where the integrand is smooth (Tranter's closed form g_n j_2n(k a) needs spherical
        # Bessel functions of every order, 10x the cost of these J0)
        q = self.modes + 8 + int(math.ceil(S_POINTS_PER_RADIAN * k_max * self.a))
        if q > CLOSED_FORM_RATIO * self.modes:
            # a contact many thicknesses wide: the quadrature's (k points) x (q ~ k_max a) Bessel functions grow
            # as (a/L)^2, Tranter's closed form a^2 g_n j_2n(k a) only as (a/L)^1.5 (k points x modes)
            tk = self.a**2 * self._g[None, :] * special.spherical_jn(2 * self._n[None, :], (k * self.a)[:, None])
        else:
            t, _, wt = quad.gauss_legendre_unit(q)
            theta = 0.5 * math.pi * t
            x = np.sin(theta)
            wq = 0.5 * math.pi * wt * x * self.a**2
            basis = special.eval_jacobi(self._n[None, :], 0.0, -0.5, (1.0 - 2.0 * x * x)[:, None])
            tk = special.j0(np.outer(k, self.a * x)) @ (wq[:, None] * basis)
        self._rules[span] = (k, weight, tk)
        self._quadrature_weights[span] = wk
        return self._rules[span]

    # -- the half-space part outside the contact ----------------------------------------------
    def _outside_series(self, ro):
        """``H_n(rho)`` for rho > 1 by the Weber-Schafheitlin series (fast while 1/rho^2 is not near 1)."""
        ro = ro[:, None]
        n = self._n[None, :]
        # Gamma(n + 1/2)^2 / (2 n! Gamma(1/2 - n) Gamma(2n + 3/2)) rho^-(2n+1) 2F1(n+1/2, n+1/2; 2n+3/2; rho^-2)
        sign = np.where(self._n % 2 == 0, 1.0, -1.0)  # sign of Gamma(1/2 - n)
        logc = (2.0 * special.gammaln(n + 0.5) - special.gammaln(n + 1.0) - special.gammaln(0.5 - n)
                - special.gammaln(2.0 * n + 1.5) - (2.0 * n + 1.0) * np.log(ro))
        return 0.5 * sign[None, :] * np.exp(logc) * special.hyp2f1(n + 0.5, n + 0.5, 2.0 * n + 1.5, 1.0 / ro**2)

    def _outside_quadrature(self, rho: float):
        """``H_n(rho)`` for 1 < rho <= FAR_RHO from the ring kernel, on panels graded towards the edge.

        ``w(r) = (1/E*) int_0^a g(r, s) p(s) ds`` with ``s = a cos(tau)`` turns each basis function
        into the polynomial ``a P_n(-cos 2 tau)``; the kernel's logarithm sits at ``s = r``, a
        distance ``~ sqrt(2 (rho - 1))`` from ``tau = 0`` in the complex plane, so panels halve
        towards ``tau = 0`` down to that scale. (The hypergeometric series slows down without
        bound as rho -> 1: 70 ms per point at rho = 1.0005.)
        """
        eps = rho - 1.0
        t0 = max(0.25 * math.sqrt(2.0 * eps), 1e-9)
        edges = [0.0]
        t = t0
        while t < 0.5 * math.pi:
            edges.append(t)
            t *= 2.0
        edges.append(0.5 * math.pi)
        taus, weights = [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = 10 + int(math.ceil(2.0 * self.modes * (hi - lo) / math.pi))
            u, _, w = quad.gauss_legendre_unit(m)
            taus.append(lo + (hi - lo) * u)
            weights.append((hi - lo) * w)
        tau = np.concatenate(taus)
        wt = np.concatenate(weights)
        s_over_a = np.cos(tau)
        d_over_a = -eps - 2.0 * np.sin(0.5 * tau) ** 2  # (s - r) / a without cancellation
        kern = halfspace_ring_kernel(rho, s_over_a, d_over_a)  # unit E*, lengths in units of a
        basis = special.eval_jacobi(self._n[None, :], 0.0, -0.5, -np.cos(2.0 * tau)[:, None])
        # (1/E*) int g P_n a dtau, returned in the units of the 2 a / E* prefactor
        return 0.5 * (wt * kern) @ basis

    # -- deflections ---------------------------------------------------------------------------
    def matrix(self, r) -> np.ndarray:
        """Deflection [m/Pa] at radii ``r`` per unit coefficient: shape ``(r.size, modes)``."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        rho = r / self.a
        out = np.empty((r.size, self.modes))
        inside = rho <= 1.0
        if np.any(inside):
            u = 1.0 - 2.0 * rho[inside] ** 2
            out[inside] = self._lam[None, :] * special.eval_jacobi(self._n[None, :], 0.0, -0.5, u[:, None])
        if np.any(~inside):
            ro = rho[~inside]
            far = ro > FAR_RHO
            vals = np.empty((ro.size, self.modes))
            if np.any(far):
                vals[far] = self._outside_series(ro[far])
            for j in np.nonzero(~far)[0]:
                vals[j] = self._outside_quadrature(float(ro[j]))
            out[~inside] = vals
        out *= 2.0 * self.a / self.estar
        rule = self._rule(float(r.max()))
        if rule is not None:
            k, weight, tk = rule
            out += special.j0(np.outer(r, k)) @ (weight[:, None] * tk)
        return out

    def inside_parts(self, r):
        """The parts of :meth:`matrix` at radii ``r <= a`` that do not depend on the wall's compliance.

        ``matrix(r) = (H + J @ ((wk (k C(k) E* - 2))[:, None] * T)) / E*``, with ``C`` the wall's compliance
        [m/Pa] on the remainder's wavenumbers ``k`` [1/m] and ``E*`` its plane-strain modulus: a wall that
        differs only in its Poisson ratio (or modulus) reuses ``H``, ``J``, ``T``, ``k`` and ``wk``, so a
        family of contact solves costs one small product and solve each (:mod:`afm_ehd.solvers.layer_indentation`).

        Returns
        -------
        H : (r.size, modes) array
            The half-space part times E* [m].
        k, wk : (nk,) arrays
            The remainder's wavenumbers [1/m] and their quadrature weights [1/m] (None on a half-space).
        J : (r.size, nk) array
            ``J0(k r)`` (None on a half-space).
        T : (nk, modes) array
            The basis' Hankel transforms [m^2] (None on a half-space).
        """
        r = np.atleast_1d(np.asarray(r, dtype=float))
        rho = r / self.a
        if np.any(rho > 1.0):
            raise ValueError(f"inside_parts takes radii within the contact (<= {self.a:.6g} m), got {float(r.max())!r}")
        u = 1.0 - 2.0 * rho ** 2
        H = 2.0 * self.a * self._lam[None, :] * special.eval_jacobi(self._n[None, :], 0.0, -0.5, u[:, None])
        rule = self._rule(float(r.max()))
        if rule is None:
            return H, None, None, None, None
        k, _, tk = rule
        span = self._span
        while span < float(r.max()):
            span *= 2.0
        return H, k, self._quadrature_weights[span], special.j0(np.outer(r, k)), tk

    def disc(self, r, c: float) -> np.ndarray:
        """Deflection [m/Pa] at radii ``r`` under a unit pressure on the disc ``r < c``."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        out = halfspace_disc_deflection(r, c, self.estar)
        rule = self._rule(max(float(r.max()), c))
        if rule is not None:
            k, weight, _ = rule
            kc = k * c
            # c^2 J1(k c) / (k c), the disc's Hankel transform
            pk = c * c * np.where(kc > 0, special.j1(kc) / np.where(kc > 0, kc, 1.0), 0.5)
            out += special.j0(np.outer(r, k)) @ (weight * pk)
        return out

    def pressure(self, coefficients, r) -> np.ndarray:
        """The contact pressure [Pa] of ``coefficients`` at radii ``r < a`` (0 beyond)."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        x = r / self.a
        out = np.zeros(r.size)
        inside = x < 1.0
        u = 1.0 - 2.0 * x[inside] ** 2
        out[inside] = (special.eval_jacobi(self._n[None, :], 0.0, -0.5, u[:, None]) @ coefficients
                       / np.sqrt(1.0 - x[inside] ** 2))
        return out
