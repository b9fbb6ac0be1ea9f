r"""Navier slip at the probe and the wall: the thin-film mobility and its closed-form consequences.

Plane Poiseuille flow in a gap of height ``h`` under a pressure gradient
``dp/dx``, with the Navier condition ``u = b du/dn`` (slip length ``b``
[m], derivative along the normal into the liquid) on both surfaces --
``b1`` on the probe, ``b2`` on the wall -- has the velocity profile

    u(z) = g z (h - z) + c1 + c2 z,   g = -(dp/dx) / (2 mu),
    c2 = g h (b1 - b2) / (h + b1 + b2),   c1 = g h b2 (h + 2 b1) / (h + b1 + b2)

(``z = 0`` on the wall), and the flux ``q = int_0^h u dz`` is the no-slip
one times the mobility factor

    q = -(h^3 / 12 mu) f(h) dp/dx,
    f(h) = (h^2 + 4 h (b1 + b2) + 12 b1 b2) / (h (h + b1 + b2)).

``f = 1`` without slip, ``f = 1 + 6 b / h`` for equal slip ``b`` on both
surfaces and ``f = (h + 4 b) / (h + b)`` for slip on one surface only.

For the rigid paraboloid gap ``h = D + r^2 / 2R`` at apex speed ``Z'`` the
Reynolds equation integrates once to ``dp/dr = 6 mu Z' r / (h^3 f)``, and
with ``dh = r dr / R``:

    p(h) = -6 mu R Z' P(h),       P(h) = int_h^inf dh' / (h'^3 f(h')),
    F(D) = -12 pi mu R^2 Z' Q(D), Q(D) = int_D^inf P(h) dh.

Writing ``h^3 f = h^2 (h + a1)(h + a2) / (h + s)`` with ``s = b1 + b2``,
``a1 a2 = 12 b1 b2``, ``a1 + a2 = 4 s`` (both roots real and >= 0) splits
``1 / (h^3 f)`` into ``alpha1 / (h^2 (h + a1)) + alpha2 / (h^2 (h + a2))``
with ``alpha1 + alpha2 = 1``, ``alpha_i >= 0``, and each term integrates in
closed form:

    2 h^2 P(h) = 2 [alpha1 J1(a1 / h) + alpha2 J1(a2 / h)],   J1(x) = (x - ln(1 + x)) / x^2,
    2 D Q(D)   = 2 [alpha1 J2(a1 / D) + alpha2 J2(a2 / D)],   J2(x) = ((1 + x) ln(1 + x) - x) / x^2.

These are the factors over the no-slip outer pressure ``-3 mu R Z' / h^2``
(:func:`outer_pressure_factor`) and over the no-slip (Taylor) drag
``-6 pi mu R^2 Z' / D`` (:func:`drag_factor`, Vinogradova's ``f*``). For
equal slip, ``f* = 2 J2(6 b / D) = (D / 3b) [(1 + D / 6b) ln(1 + 6b / D) - 1]``;
for one slipping surface ``f* = 1/4 + (3/2) J2(4 b / D)
= (1/4) {1 + (3D / 2b) [(1 + D / 4b) ln(1 + 4b / D) - 1]}``.

Everything is a pure function of arrays; ``J1`` and ``J2`` switch to their
Taylor series at small ``x``, where the closed forms cancel.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["mobility_factor", "mobility", "mobility_gap_derivative", "outer_pressure_factor", "drag_factor",
           "drag_factor_derivative", "decay_roots"]

#: Below this x the series of J1, J2 are used (18 terms: truncation < 1e-17 relative).
_SERIES_X = 0.05
_SERIES_TERMS = 18


def decay_roots(b1: float, b2: float):
    """``(a1, a2, alpha1, alpha2)`` of the partial fractions (see the module docstring), all >= 0.

    Written without cancellations: ``a1 = 6 b1 b2 / (s + r)`` and
    ``alpha1 = 3 (b1 - b2)^2 / (4 r (2 r + s))``, ``r = sqrt(b1^2 - b1 b2 + b2^2)``.
    """
    b1, b2 = float(b1), float(b2)
    s = b1 + b2
    r = math.sqrt(b1 * b1 - b1 * b2 + b2 * b2)
    if r == 0.0:  # no slip: one double root at 0
        return 0.0, 0.0, 0.0, 1.0
    a1 = 6.0 * b1 * b2 / (s + r)
    a2 = 2.0 * (s + r)
    alpha1 = 3.0 * (b1 - b2) ** 2 / (4.0 * r * (2.0 * r + s))
    return a1, a2, alpha1, 1.0 - alpha1


def mobility_factor(gap, b1: float, b2: float):
    """Slip factor ``f(h)`` of the flux [-] for slip lengths ``b1``, ``b2`` [m] at gaps ``h`` [m]."""
    h = np.asarray(gap, dtype=float)
    s = b1 + b2
    return (h * (h + 4.0 * s) + 12.0 * b1 * b2) / (h * (h + s))


def mobility(gap, viscosity: float, b1: float, b2: float):
    """Thin-film mobility ``h^3 f(h) / (12 mu)`` [m^3/(Pa s)]."""
    h = np.asarray(gap, dtype=float)
    s = b1 + b2
    return h * h * (h * (h + 4.0 * s) + 12.0 * b1 * b2) / ((h + s) * (12.0 * viscosity))


def mobility_gap_derivative(gap, viscosity: float, b1: float, b2: float):
    """``d/dh [h^3 f(h) / (12 mu)]`` [m^2/(Pa s)]."""
    h = np.asarray(gap, dtype=float)
    s = b1 + b2
    n = h * (h + 4.0 * s) + 12.0 * b1 * b2
    hs = h + s
    # d/dh [h^2 n / hs] = (2 h n + h^2 (2 h + 4 s)) / hs - h^2 n / hs^2
    return (h * (2.0 * n + h * (2.0 * h + 4.0 * s)) * hs - h * h * n) / (hs * hs * (12.0 * viscosity))


def _series(x, coef):
    out = np.zeros_like(x)
    for c in coef[::-1]:
        out = out * x + c
    return out


_J1 = np.array([(-1.0) ** k / k for k in range(2, 2 + _SERIES_TERMS)])
_J2 = np.array([(-1.0) ** k / (k * (k - 1)) for k in range(2, 2 + _SERIES_TERMS)])


def _j(x, which):
    x = np.asarray(x, dtype=float)
    small = x < _SERIES_X
    out = np.empty_like(x)
    xs = x[small]
    out[small] = _series(xs, _J1 if which == 1 else _J2)
    xl = x[~small]
    lg = np.log1p(xl)
    out[~small] = ((xl - lg) if which == 1 else ((1.0 + xl) * lg - xl)) / (xl * xl)
    return out


def outer_pressure_factor(gap, b1: float, b2: float):
    """Rigid-gap pressure at local gap ``h`` over its no-slip value ``-3 mu R Z' / h^2`` [-]."""
    h = np.asarray(gap, dtype=float)
    a1, a2, al1, al2 = decay_roots(b1, b2)
    return 2.0 * (al1 * _j(a1 / h, 1) + al2 * _j(a2 / h, 1))


def drag_factor(gap, b1: float, b2: float):
    """Vinogradova's correction ``f*``: rigid-wall drag with slip over ``6 pi mu R^2 V / D`` [-].

    Also the far-field force beyond a radius where the gap is ``gap`` over its
    no-slip value. Falls from 1 (``b -> 0``) like ``1 - 2 b / D`` for equal slip
    and ``1 - b / D`` for one surface; for ``b >> D`` like ``(D / 6b) ln(6b / D)``
    (equal) and towards 1/4 (one surface).
    """
    h = np.asarray(gap, dtype=float)
    a1, a2, al1, al2 = decay_roots(b1, b2)
    return 2.0 * (al1 * _j(a1 / h, 2) + al2 * _j(a2 / h, 2))


def drag_factor_derivative(gap, b1: float, b2: float):
    """``d f* / dD`` [1/m]: from ``f* = 2 D Q(D)`` and ``Q' = -P``, ``(f* - P-factor) / D``."""
    h = np.asarray(gap, dtype=float)
    return (drag_factor(h, b1, b2) - outer_pressure_factor(h, b1, b2)) / h
