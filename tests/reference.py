"""Independent high-precision references for the wall-response tests.

The deflection under the rigid Reynolds pressure
``p(r) = 3 mu R V / (D + r^2 / 2R)^2 = 12 mu R^3 V / (r^2 + c^2)^2``, ``c^2 = 2 R D``,
has the closed-form Hankel transform ``p~(k) = 6 mu R^3 V k K1(k c) / c``, so
``w(r) = int_0^inf C(k) p~(k) J0(k r) k dk`` is a one-dimensional integral with
an exponentially decaying integrand. It is evaluated here with adaptive
Gauss-Kronrod quadrature (scipy.integrate.quad) on subintervals no longer than
a quarter period of ``J0(k r)``, and with ``C(k)`` from the textbook formula in
50-digit arithmetic (mpmath) -- no code shared with the package.
"""
from __future__ import annotations

import functools
import math

import mpmath as mp
import numpy as np
from scipy import integrate, special


@functools.lru_cache(maxsize=None)
def _layer_constants(E: float, nu: float, L: float) -> tuple:
    """The k-independent parts of :func:`compliance_mp` at 50 digits (formed once per layer)."""
    with mp.workdps(50):
        nu_m = mp.mpf(1) / 2 if nu == 0.5 else mp.mpf(nu)
        G = mp.mpf(E) / (2 * (1 + nu_m))
        return (3 - 4 * nu_m, 5 - 12 * nu_m + 8 * nu_m**2, (1 - nu_m) / G, mp.mpf(L),
                float(2 * (1 - nu_m) * (1 + nu_m) / E))


@functools.lru_cache(maxsize=None)
def compliance_mp(k: float, E: float, nu: float, L: float | None) -> float:
    """``k C(k)`` from the direct (sinh/cosh) formula at 50 digits; L=None: half-space.

    Cached: the quadratures of the deflection at several radii share many of their wavenumbers (the values are
    bitwise those of the uncached formula; with the constants formed once, a call costs half as much)."""
    if L is None:
        return 2.0 * (1.0 - nu**2) / E
    a, b, pre, L_m, far = _layer_constants(E, nu, L)
    with mp.workdps(50):
        s = mp.mpf(k) * L_m
        if s > 200:  # the bracket is 1 to 1e-170 here
            return far
        num = a * mp.sinh(2 * s) - 2 * s
        den = a * mp.cosh(2 * s) + 2 * s**2 + b
        return float(pre * num / den)


def reynolds_pressure(r, mu, R, V, D):
    """Rigid-wall Reynolds pressure [Pa] of a sphere approaching at speed V."""
    return 3.0 * mu * R * V / (D + np.asarray(r) ** 2 / (2.0 * R)) ** 2


def reynolds_deflection(r: float, E: float, nu: float, L: float | None, mu, R, V, D) -> float:
    """High-precision deflection [m] at radius r under the rigid Reynolds pressure."""
    c = math.sqrt(2.0 * R * D)
    pref = 6.0 * mu * R**3 * V / c

    def integrand(k):
        if k == 0.0:
            return compliance_mp(1e-300, E, nu, L) * pref / c
        return compliance_mp(k, E, nu, L) * pref * k * special.k1(k * c) * special.j0(k * r)

    k_end = 60.0 / c  # K1(60) ~ 1e-27
    step = min(0.5 * math.pi / max(r, 1e-300), 1.0 / c) if r > 0 else 1.0 / c
    edges = np.arange(0.0, k_end + step, step)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        val, _ = integrate.quad(integrand, lo, hi, epsabs=0.0, epsrel=1e-12, limit=200)
        total += val
    return total
