"""Quadrature rules on the unit interval.

Nodes are returned together with their distance to both ends, computed
without cancellation, because the kernels integrated with them have
logarithmic singularities at an end point and need ``s - r`` to full
relative precision there.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre
from scipy import special


def _read_only(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    # The rules below are cached, so every caller shares one set of arrays (and a grid hands its
    # reference rule out as an attribute): a write into one would change every later result.
    for a in arrays:
        a.setflags(write=False)
    return arrays


#: Rules with more points than this come from scipy's O(n) algorithm (rules up to it are bitwise unchanged).
LARGE_RULE = 400


@lru_cache(maxsize=None)
def gauss_legendre_unit(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n-point Gauss-Legendre rule on [0, 1]: ``(u, 1 - u, weights)``, read-only (cached).

    Cached because the Hankel-space operator asks for one rule per panel, of
    orders up to about a thousand for thin layers, where ``leggauss`` costs
    0.2 s (the twelve rules of a thin bilayer's first ``describe()``, orders 16
    to 1072, took 0.3 s of its 1.1 s). Beyond ``LARGE_RULE`` points scipy's
    ``roots_legendre`` (asymptotic nodes, Newton-polished: O(n)) replaces
    ``leggauss`` (a dense eigenvalue problem, O(n^3): 5.1 s at n = 2000
    against 0.1 s, which made wide contacts on thin layers cost ~(a/L)^3);
    both integrate polynomials and cos(50 x) to 1e-12 at n = 4000.
    """
    if n > LARGE_RULE:
        x, w = special.roots_legendre(n)
    else:
        x, w = legendre.leggauss(n)
    u = 0.5 * (1.0 + x)
    v = 0.5 * (1.0 - x)
    return _read_only(u, v, 0.5 * w)


@lru_cache(maxsize=None)
def tanh_sinh_unit(step: float = 1.0 / 12.0, t_max: float = 3.2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tanh-sinh (double-exponential) rule on [0, 1]: ``(u, 1 - u, weights)``, read-only (cached).

    ``u = 1 / (1 + exp(-pi sinh t))``; both ``u`` and ``1 - u`` are formed
    directly so nodes next to either end keep full relative precision. The
    rule converges exponentially for integrands with integrable end-point
    singularities such as ``log u``, which is why it is used for the panel
    that contains (or touches) a target point.
    """
    m = int(round(t_max / step))
    t = step * np.arange(-m, m + 1)
    z = np.pi * np.sinh(t)
    u = 1.0 / (1.0 + np.exp(-z))
    v = 1.0 / (1.0 + np.exp(z))
    w = step * np.pi * np.cosh(t) * u * v
    return _read_only(u, v, w)


@lru_cache(maxsize=None)
def gauss_lobatto_reference(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss-Lobatto-Legendre nodes and weights on [-1, 1] (n >= 2), read-only (cached)."""
    if n < 2:
        raise ValueError(f"order must be >= 2 for Lobatto nodes, got {n}")
    if n == 2:
        return _read_only(np.array([-1.0, 1.0]), np.array([1.0, 1.0]))
    # interior nodes are the roots of P'_{n-1}
    c = np.zeros(n)
    c[-1] = 1.0
    interior = np.sort(legendre.legroots(legendre.legder(c)))
    # polish with Newton on P'_{n-1}
    d1 = legendre.legder(c)
    d2 = legendre.legder(c, 2)
    for _ in range(3):
        interior = interior - legendre.legval(interior, d1) / legendre.legval(interior, d2)
    x = np.concatenate(([-1.0], interior, [1.0]))
    pn = legendre.legval(x, c)
    w = 2.0 / (n * (n - 1) * pn**2)
    return _read_only(x, w)


@lru_cache(maxsize=None)
def gauss_reference(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss-Legendre nodes and weights on [-1, 1], read-only (cached)."""
    return _read_only(*legendre.leggauss(n))


def barycentric_weights(x: np.ndarray) -> np.ndarray:
    """Barycentric weights of Lagrange interpolation on nodes ``x``."""
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    w = 1.0 / np.prod(diff, axis=1)
    return w / np.max(np.abs(w))


def lagrange_basis(nodes: np.ndarray, bary: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Values of the Lagrange basis on ``nodes`` at points ``x``: shape ``x.shape + (n,)``."""
    x = np.asarray(x, dtype=float)
    diff = x[..., None] - nodes
    exact = diff == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = bary / diff
        out = terms / np.sum(terms, axis=-1, keepdims=True)
    hit = np.any(exact, axis=-1)
    if np.any(hit):
        out[hit] = exact[hit].astype(float)
    return out


def lagrange_derivative(nodes: np.ndarray, bary: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Derivatives of the Lagrange basis on ``nodes`` at points ``x`` (not at nodes): shape ``(x.size, n)``."""
    diff = np.asarray(x, dtype=float)[:, None] - nodes[None, :]
    terms = bary[None, :] / diff
    s = terms.sum(axis=1, keepdims=True)
    basis = terms / s
    # l_j'(x) = l_j(x) (sum_k w_k / (x - x_k)^2 / s - 1 / (x - x_j))
    s2 = (terms / diff).sum(axis=1, keepdims=True)
    return basis * (s2 / s - 1.0 / diff)
