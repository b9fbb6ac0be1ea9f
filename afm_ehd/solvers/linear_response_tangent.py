"""Exact parameter derivatives of the complex stiffness G*(D, omega) on a fixed discretisation.

Without surface forces the static state is the undeformed gap
``h = D + f(r)`` and the linear response of
:mod:`afm_ehd.solvers.linear_response` is, on the free nodes::

    i omega M (1 + K dp) + A(h) dp = 0,    dp = [x, dp_b],
    dF = W . dp + F_tail,                  G' + i G'' = -dF

with the edge pressure ``dp_b = -3 mu R i omega / h_b^2`` and the far drag
``F_tail = -6 pi mu R^2 i omega / h_b`` (``h_b`` the gap at ``r_max``). A
parameter ``theta`` enters through the deflection operator K (E, nu, L:
the wall's compliance enters linearly, so ``K_theta`` is the operator of
``dC / d theta``), the Reynolds stiffness ``A`` (``A ~ h^3 / 12 mu``: the
viscosity and the gap) and the closed-form edge terms. Differentiating::

    (i omega M_ff K_ff + A_ff) x_theta = -i omega M_f K_theta dp - A_theta,f dp
                                         - (i omega M_f K_fb + A_fb) dp_b,theta,
    dF_theta = W_f . x_theta + W_b dp_b,theta + F_tail,theta,

one more solve with the same matrix for all parameters at once -- the
tangent of the discrete model itself, not an approximation of it.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from .errors import OutsideModelError

__all__ = ["linear_response_tangent_on", "TANGENT_PARAMETERS"]

#: What :func:`linear_response_tangent_on` differentiates besides the operator derivatives it is given.
TANGENT_PARAMETERS = ("viscosity", "offset")


def linear_response_tangent_on(disc, probe, fluid, gaps, frequencies, operator_derivatives=None, *,
                               viscosity: bool = False, offset: bool = False, systems=None):
    """G', G'' [N/m] and their derivatives at ``gaps`` x ``frequencies`` on ``disc`` (no surface forces, no slip).

    Parameters
    ----------
    disc : afm_ehd.solvers._setup.Discretisation
        As for :func:`~afm_ehd.solvers.linear_response.linear_response_on`
        (paraboloid probe: ``disc.far is None``).
    probe, fluid
        The probe (a Sphere of ``disc.radius``) and the liquid (the viscosity of ``disc``).
    gaps, frequencies : array_like
        Distinct apex gaps D [m] and frequencies [Hz], > 0.
    operator_derivatives : dict, optional
        ``name -> dK/dtheta`` [m/(Pa unit)], matrices of the shape of
        ``disc.K`` (e.g. ``-K / E`` for the modulus).
    viscosity, offset : bool
        Also differentiate with respect to the viscosity [Pa s] and a
        uniform shift of the gap [m] (the fit's offset).
    systems : sequence of GapSystem, optional
        What ``linear_response_on(disc, ..., keep=systems)`` kept at the same
        gaps and frequencies on the same ``disc`` (the factorised complex
        systems and their solutions): each gap then costs triangular solves
        with the kept factors instead of a factorisation and two solves --
        the same matrices, so the same derivatives to rounding.

    Returns
    -------
    G_storage, G_loss : numpy.ndarray
        [N/m], rows gap-major, both ascending (as ``linear_response_on(..., frame=False)``).
    derivatives : dict
        ``name -> (dG'/dtheta, dG''/dtheta)``, the same row order.

    Raises
    ------
    ValueError
        For a non-paraboloid discretisation or a viscosity that is not the discretisation's.
    OutsideModelError
        For a gap that is closed (<= 0).
    """
    mu = _checked_viscosity(disc, probe, fluid)
    gaps = np.sort(np.atleast_1d(np.asarray(gaps, dtype=float)))
    freqs = np.sort(np.atleast_1d(np.asarray(frequencies, dtype=float)))
    if np.any(gaps <= 0):
        raise OutsideModelError(f"gap {float(gaps.min()):.4g} m is closed")
    ops = dict(operator_derivatives or {})
    names = list(ops) + (["viscosity"] if viscosity else []) + (["offset"] if offset else [])
    g, K, W, R = disc.grid, disc.K, disc.area_weights, disc.radius
    N = g.size
    M = disc.reynolds.mass
    MK = M @ K
    m1 = M @ np.ones(N)
    MKt = {n: M @ dK for n, dK in ops.items()}
    omegas = 2.0 * math.pi * freqs
    iw = 1j * omegas
    out_s = np.empty((gaps.size, freqs.size))
    out_l = np.empty((gaps.size, freqs.size))
    der = {n: (np.empty((gaps.size, freqs.size)), np.empty((gaps.size, freqs.size))) for n in names}
    kept = _kept_by_gap(systems, gaps, freqs)
    for i, D in enumerate(gaps):
        gs = kept[i] if kept is not None else None
        h = disc.base_gap(float(D)) if gs is None else gs.h
        h_b = float(h[-1])
        A = disc.reynolds.stiffness(h) if gs is None else gs.A
        dp_b = -3.0 * mu * R * iw / h_b**2
        tail = -6.0 * math.pi * mu * R**2 * iw / h_b
        Aff, Afb = A[:-1, :-1], A[:-1, -1]
        Bfb = MK[:-1, -1]
        edge = iw[:, None] * Bfb[None] + Afb[None]  # (n_omega, N-1): the edge column of the matrix
        if gs is None:
            lhs = iw[:, None, None] * MK[:-1, :-1][None] + Aff[None]
            rhs = -iw[:, None] * m1[None, :-1] - edge * dp_b[:, None]
            d = 1.0 / np.sqrt(np.abs(np.diagonal(lhs, axis1=1, axis2=2)))
            scaled = lhs * d[:, :, None] * d[:, None, :]
            sol = np.linalg.solve(scaled, (rhs * d)[..., None])[..., 0] * d
            dp = np.empty((omegas.size, N), dtype=complex)
            dp[:, :-1] = sol
            dp[:, -1] = dp_b
        else:
            d, dp = gs.d, gs.dp
        dF = dp @ W + tail
        out_s[i], out_l[i] = -dF.real, -dF.imag
        if not names:
            continue
        cols, edge_terms = _derivative_columns(disc, MKt, mu, iw, h, A, dp, edge, dp_b, tail, viscosity, offset)
        q = np.stack(cols, axis=-1)  # (n_omega, N-1, n_params)
        # numpy's batched solve: scipy's takes ~10x longer for several right-hand sides
        if gs is None:
            x = np.linalg.solve(scaled, q * d[:, :, None]) * d[:, :, None]
        else:  # the kept factors: getrs on the matrix predict factorised (gesv's second half)
            x = np.array([lapack.zgetrs(f, p, b)[0] for (f, p), b in zip(gs.lu, q * d[:, :, None])]) * d[:, :, None]
        dFt = np.einsum("wnp,n->wp", x, W[:-1]) + np.stack(edge_terms, axis=-1)
        for j, n in enumerate(names):
            der[n][0][i], der[n][1][i] = -dFt[:, j].real, -dFt[:, j].imag
    return out_s.ravel(), out_l.ravel(), {n: (a.ravel(), b.ravel()) for n, (a, b) in der.items()}


def _checked_viscosity(disc, probe, fluid):
    """The viscosity [Pa s] of ``fluid``, after the checks that ``disc`` suits the tangent (ValueError)."""
    if disc.far is not None:
        raise ValueError("linear_response_tangent_on needs the paraboloid discretisation (disc.far is None), "
                         f"got a profile far field for probe {probe!r}")
    mu = float(fluid.viscosity)
    if disc.reynolds.viscosity != mu:
        raise ValueError(f"discretisation was built for viscosity {disc.reynolds.viscosity!r} Pa s, fluid has {mu!r}")
    if disc.reynolds.slip is not None:
        raise ValueError(f"linear_response_tangent_on has no slip, the discretisation was built for slip lengths "
                         f"{disc.reynolds.slip!r} m")
    return mu


def _derivative_columns(disc, MKt, mu, iw, h, A, dp, edge, dp_b, tail, viscosity, offset):
    """One gap's right-hand sides of the tangent systems (free nodes, one per parameter: the operator
    derivatives ``MKt``, then the viscosity and the offset if asked) and each one's edge term of dF."""
    W = disc.area_weights
    h_b = float(h[-1])
    cols, edge_terms = [], []
    for n in MKt:
        cols.append(-iw[:, None] * (dp @ MKt[n].T)[:, :-1])
        edge_terms.append(np.zeros(iw.size, dtype=complex))
    if viscosity:
        # A ~ 1/mu, dp_b and the far drag ~ mu
        Adp = dp @ A.T
        cols.append(Adp[:, :-1] / mu - edge * (dp_b / mu)[:, None])
        edge_terms.append(W[-1] * dp_b / mu + tail / mu)
    if offset:
        # a uniform shift of h: A(h + e) = stiffness of the mobility (h + e)^3 / 12 mu, so dA/de is the
        # stiffness matrix of 3 h^2 / 12 mu (the quadrature interpolates a constant shift exactly)
        A_h = disc.grid.stiffness_matrix(3.0 * disc.reynolds.at_quadrature(h) ** 2 / (12.0 * mu))
        Ah = dp @ A_h.T
        dpb = -2.0 * dp_b / h_b
        cols.append(-Ah[:, :-1] - edge * dpb[:, None])
        edge_terms.append(W[-1] * dpb - tail / h_b)
    return cols, edge_terms


def _kept_by_gap(systems, gaps, freqs):
    """The kept GapSystem of each of ``gaps`` (ascending), or None without ``systems``; ValueError if one is missing."""
    if systems is None:
        return None
    by_gap = {s.gap: s for s in systems}
    out = []
    for D in gaps:
        s = by_gap.get(float(D))
        if s is None or not np.array_equal(s.frequencies, freqs):
            raise ValueError(f"systems holds no kept system at gap {float(D)!r} m and these frequencies: pass what "
                             "linear_response_on(..., keep=) kept for the same gaps and frequencies")
        out.append(s)
    return out
