"""Linear-elastic response of the wall to an axisymmetric normal pressure.

The wall surface deflection ``w`` (positive away from the sphere) and the
pressure ``p`` are related in zeroth-order Hankel space,
``f~(k) = int_0^inf f(r) J0(k r) r dr``, by ``w~(k) = C(k) p~(k)`` where
``C(k)`` [m/Pa per unit Hankel wavenumber... i.e. m^3/N] is the compliance:

* rigid wall: ``C = 0``;
* elastic half-space: ``C = 2 (1 - nu^2) / (E k) = 2 / (E* k)``;
* elastic layer of thickness ``L`` bonded to a rigid base, shear-free top
  surface (``s = k L``, ``G = E / 2(1 + nu)``)::

      C = (1 - nu) / (G k) [(3 - 4 nu) sinh 2s - 2 s] / [(3 - 4 nu) cosh 2s + 2 s^2 + 5 - 12 nu + 8 nu^2]

The layer formula is evaluated without overflow or cancellation: the
numerator is rewritten exactly as ``4 (1 - 2 nu) s + (3 - 4 nu)(sinh 2s - 2s)``
(both terms non-negative for nu <= 1/2, ``sinh x - x`` by its Taylor series
for small ``x``), and numerator and denominator are multiplied by ``2 exp(-2s)``.
This keeps about 15 significant digits for every ``k L`` including ``k = 0``
and ``nu = 1/2`` exactly, where the direct formula loses all digits below
``s ~ 1e-5``.

Functions here are pure and depend on nothing else in the package.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import special

from . import _checks

__all__ = [
    "shear_modulus",
    "plane_strain_modulus",
    "p_wave_modulus",
    "halfspace_compliance",
    "layer_compliance",
    "layer_compliance_at_zero",
    "layer_compliance_series",
    "halfspace_ring_kernel",
    "bilayer_compliance",
]

# Taylor series of sinh(x) - x = sum_{n>=1} x^(2n+1) / (2n+1)!, used for x < _SHM_SWITCH.
_SHM_SWITCH = 2.0
_SHM_TERMS = 16


def _material(youngs_modulus, poisson_ratio) -> tuple[float, float]:
    return (_checks.positive("youngs_modulus", youngs_modulus, "Pa"),
            _checks.poisson_ratio("poisson_ratio", poisson_ratio))


def _wavenumbers(k) -> np.ndarray:
    if type(k) is float and math.isfinite(k):  # fast path: quadrature calls this per point
        return np.asarray(k)
    try:
        k = np.asarray(k, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"k must be a real wavenumber or array of wavenumbers [1/m], got {type(k).__name__} "
                        f"{_checks.shown(k)}") from None
    if not np.all(np.isfinite(k)):
        raise ValueError(f"k must be finite [1/m], found {float(k[~np.isfinite(k)].ravel()[0])!r}")
    return k


def shear_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """``G = E / (2 (1 + nu))`` [Pa]; E > 0 [Pa], nu in (-1, 0.5]."""
    E, nu = _material(youngs_modulus, poisson_ratio)
    return E / (2.0 * (1.0 + nu))


def plane_strain_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """``E* = E / (1 - nu^2)`` [Pa]; E > 0 [Pa], nu in (-1, 0.5]."""
    E, nu = _material(youngs_modulus, poisson_ratio)
    return E / (1.0 - nu**2)


def p_wave_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """``lambda + 2 G = E (1 - nu) / ((1 + nu)(1 - 2 nu))`` [Pa]; infinite at nu = 1/2."""
    youngs_modulus, poisson_ratio = _material(youngs_modulus, poisson_ratio)
    if poisson_ratio == 0.5:
        return math.inf
    return youngs_modulus * (1.0 - poisson_ratio) / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio))


def _sinh_minus_x_over_x(x: np.ndarray) -> np.ndarray:
    """``(sinh x - x) / x`` by its Taylor series; accurate to rounding for 0 <= x < 2."""
    x2 = x * x
    term = x2 / 6.0
    acc = term.copy()
    for n in range(2, _SHM_TERMS):
        term = term * x2 / ((2 * n) * (2 * n + 1))
        acc += term
    return acc


def _scaled_parts(s: np.ndarray, nu: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(num / s, den)`` of the layer bracket, both multiplied by 2 exp(-2 s)."""
    a = 3.0 - 4.0 * nu
    b = 4.0 * (1.0 - 2.0 * nu)
    c = 2.0 * (5.0 - 12.0 * nu + 8.0 * nu * nu)
    x = 2.0 * s
    e2 = np.exp(-x)  # exp(-2s)
    num_over_s = np.empty_like(s)
    small = x < _SHM_SWITCH
    # small s: 2 e^{-2s} [b + a (sinh 2s - 2s)/s]
    num_over_s[small] = 2.0 * e2[small] * (b + 2.0 * a * _sinh_minus_x_over_x(x[small]))
    # large s: 2 e^{-2s} (sinh 2s - 2s) = 1 - e^{-4s} - 4 s e^{-2s}, no overflow
    sl = s[~small]
    el = e2[~small]
    num_over_s[~small] = (2.0 * el * b * sl + a * (-np.expm1(-2.0 * x[~small]) - 4.0 * sl * el)) / sl
    # beyond s = 400, exp(-2s) underflows to 0; capping s keeps s^2 * 0 from being inf * 0
    sc = np.minimum(s, 400.0)
    den = a * (1.0 + e2 * e2) + (c + 4.0 * sc * sc) * e2
    return num_over_s, den


def layer_compliance(k, youngs_modulus: float, poisson_ratio: float, thickness: float) -> np.ndarray:
    """Hankel-space compliance ``C(k)`` of a bonded elastic layer [m^3/N].

    Parameters
    ----------
    k : array_like
        Hankel wavenumber [1/m], finite (``C`` is even in ``k``). ``k = 0``
        gives the Winkler value ``L / (lambda + 2 G)`` (zero for nu = 1/2).
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio nu in (-1, 0.5].
    thickness : float
        Layer thickness L [m], > 0.

    Returns
    -------
    numpy.ndarray
        ``C(k)`` with the shape of ``k``; ``w~ = C p~``.

    Raises
    ------
    TypeError, ValueError
        For a non-numeric or non-finite ``k`` or an invalid material
        parameter (naming it).
    """
    k = _wavenumbers(k)
    youngs_modulus, poisson_ratio = _material(youngs_modulus, poisson_ratio)
    thickness = _checks.positive("thickness", thickness, "m")
    with np.errstate(over="ignore"):
        s = np.abs(k) * thickness
    flat = np.atleast_1d(s).ravel()
    huge = flat > 1e300  # 2 k L would overflow: the layer is a half-space there (exactly so beyond k L ~ 400)
    if np.any(huge):
        flat = np.where(huge, 1.0, flat)
    num_over_s, den = _scaled_parts(flat, poisson_ratio)
    G = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    out = (1.0 - poisson_ratio) * thickness / G * num_over_s / den
    if np.any(huge):
        out[huge] = (1.0 - poisson_ratio) / (G * np.abs(np.atleast_1d(k).ravel()[huge]))
    return out.reshape(k.shape) if k.shape else out[0]


def layer_compliance_series(youngs_modulus: float, poisson_ratio: float, thickness: float, terms: int = 6) -> np.ndarray:
    """Taylor coefficients ``c_n`` [m^(3+2n)/N] of ``C(k) = sum_n c_n k^(2n)`` for a bonded layer.

    ``C`` is even and analytic in ``k`` with radius of convergence set by the
    complex zeros of the denominator (``|kL| ~ 0.74`` at nu = 1/2, larger for
    compressible layers); the thin-layer operator uses the series far inside it,
    where ``k^2 <-> -laplacian`` turns it into a local differential operator.
    """
    youngs_modulus, nu = _material(youngs_modulus, poisson_ratio)
    L = _checks.positive("thickness", thickness, "m")
    terms = _checks.positive_int("terms", terms)
    a = np.empty(terms)
    b = np.empty(terms)
    a[0] = 4.0 * (1.0 - 2.0 * nu)
    b[0] = 8.0 * (1.0 - nu) ** 2
    for n in range(1, terms):
        a[n] = (3.0 - 4.0 * nu) * 2.0 ** (2 * n + 1) / math.factorial(2 * n + 1)
        b[n] = (3.0 - 4.0 * nu) * 4.0**n / math.factorial(2 * n) + (2.0 if n == 1 else 0.0)
    q = np.empty(terms)
    for n in range(terms):
        q[n] = (a[n] - np.dot(b[1:n + 1], q[n - 1::-1][:n])) / b[0]
    G = youngs_modulus / (2.0 * (1.0 + nu))
    return (1.0 - nu) * L / G * q * L ** (2 * np.arange(terms))


def layer_compliance_at_zero(youngs_modulus: float, poisson_ratio: float, thickness: float) -> float:
    """Winkler limit ``C(0) = L / (lambda + 2 G)`` [m^3/N]; 0 for nu = 1/2."""
    youngs_modulus, poisson_ratio = _material(youngs_modulus, poisson_ratio)
    thickness = _checks.positive("thickness", thickness, "m")
    return thickness * (1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio) / (youngs_modulus * (1.0 - poisson_ratio))


def halfspace_compliance(k, youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Half-space compliance ``2 (1 - nu^2) / (E k)`` [m^3/N]; infinite at k = 0.

    ``k`` [1/m] must be finite (the compliance is even in ``k``), E > 0 [Pa]
    and nu in (-1, 0.5]; TypeError or ValueError otherwise.
    """
    k = _wavenumbers(k)
    youngs_modulus, poisson_ratio = _material(youngs_modulus, poisson_ratio)
    estar = youngs_modulus / (1.0 - poisson_ratio**2)
    with np.errstate(divide="ignore"):
        return 2.0 / (estar * np.abs(k))


def halfspace_ring_kernel(r, s, d=None) -> np.ndarray:
    """Deflection of a unit-modulus half-space under a ring load, per unit ``E*``.

    Returns ``g(r, s) = (4 / pi) s K(m) / (r + s)`` with ``m = 4 r s / (r + s)^2``
    and ``K`` the complete elliptic integral of the first kind, so that the
    Boussinesq deflection is ``w(r) = (1 / E*) int_0^inf g(r, s) p(s) ds``.
    The kernel has a logarithmic singularity at ``s = r``; pass ``d = s - r``
    computed without cancellation to keep full precision next to it.
    """
    r = np.asarray(r, dtype=float)
    s = np.asarray(s, dtype=float)
    d = s - r if d is None else np.asarray(d, dtype=float)
    tot = r + s
    with np.errstate(divide="ignore", invalid="ignore"):
        p = (d / tot) ** 2  # 1 - m, exact from the difference
        kval = special.ellipkm1(p)
        out = (4.0 / math.pi) * s * kval / tot
    return np.where(tot > 0, out, 0.0)


#: Below this ``k (L1 + L2)`` the four exponentials of each layer nearly coincide and the
#: bilayer system loses digits like ``(k L)^-2`` (all of them near ``k = 0`` for nu = 1/2, where
#: ``C ~ k^2``); ``C`` is even and analytic in ``k``, so there it is the quadratic in ``k^2``
#: through its values at ``k L = 1, 2, 3`` times this / 3 (interpolation error ~ (k L)^6).
BILAYER_SMALL_KL = 0.03


def _layer_rows(kh, zeta_over_h, nu, g_ratio):
    """State ``(U, W, T / (G1 k), S / (G1 k))`` of one layer per unit coefficient, shape ``(n, 4, 4)``.

    Papkovich-Neuber form with harmonic ``phi = (A e1 + B e2) / k``, ``psi = C e1 + D e2``,
    ``e1 = exp(-k zeta)``, ``e2 = exp(-k (h - zeta))`` (``zeta`` the depth below the layer's top,
    ``h`` its thickness): every exponential is at most 1, so no ``k h`` overflows.
    """
    kz = kh * zeta_over_h
    e1, e2 = np.exp(-kz), np.exp(-(kh - kz))
    a = 3.0 - 4.0 * nu
    b = 1.0 - 2.0 * nu
    c = 2.0 * (1.0 - nu)
    # columns: A, B, C, D
    U = np.stack([-e1, -e2, -kz * e1, -kz * e2], axis=-1)
    W = np.stack([-e1, e2, (-kz - a) * e1, (kz - a) * e2], axis=-1)
    T = -2.0 * g_ratio * np.stack([-e1, e2, (-kz - b) * e1, (kz - b) * e2], axis=-1)
    S = 2.0 * g_ratio * np.stack([e1, e2, (kz + c) * e1, (kz - c) * e2], axis=-1)
    return np.stack([U, W, T, S], axis=-2)


def bilayer_compliance(k, youngs_modulus: float, poisson_ratio: float, thickness: float,
                       base_youngs_modulus: float, base_poisson_ratio: float, base_thickness: float) -> np.ndarray:
    """Hankel-space compliance ``C(k)`` [m^3/N] of two bonded layers on a rigid base.

    A top layer (E1, nu1, L1), perfectly bonded to a second layer (E2, nu2,
    L2), perfectly bonded to a rigid base; shear-free top surface under the
    normal pressure. In each layer the displacement is the Papkovich-Neuber
    solution with four coefficients; the eight follow from the eight
    conditions (top: no shear stress, normal stress ``-p~``; interface:
    displacements and tractions continuous; base: no displacement), solved
    per wavenumber with exponentials scaled to at most 1 (a stable
    transfer-matrix assembly). Equal layers give :func:`layer_compliance`
    of thickness ``L1 + L2``; thick layers the half-space of the top layer.

    Parameters
    ----------
    k : array_like
        Hankel wavenumber [1/m], finite (``C`` is even in ``k``).
    youngs_modulus, poisson_ratio, thickness : float
        Top layer: E1 [Pa] > 0, nu1 in (-1, 0.5], L1 [m] > 0.
    base_youngs_modulus, base_poisson_ratio, base_thickness : float
        Second layer, on the rigid base: E2 [Pa] > 0, nu2 in (-1, 0.5], L2 [m] > 0.

    Returns
    -------
    numpy.ndarray
        ``C(k)`` with the shape of ``k``.
    """
    k = _wavenumbers(k)
    E1, nu1 = _material(youngs_modulus, poisson_ratio)
    L1 = _checks.positive("thickness", thickness, "m")
    E2, nu2 = (_checks.positive("base_youngs_modulus", base_youngs_modulus, "Pa"),
               _checks.poisson_ratio("base_poisson_ratio", base_poisson_ratio))
    L2 = _checks.positive("base_thickness", base_thickness, "m")
    G1, G2 = E1 / (2.0 * (1.0 + nu1)), E2 / (2.0 * (1.0 + nu2))
    kk = np.abs(np.atleast_1d(k).ravel())
    small = kk * (L1 + L2) < BILAYER_SMALL_KL
    if np.any(small):
        kk = kk.copy()
        nodes = np.array([1.0, 2.0, 3.0]) * BILAYER_SMALL_KL / (3.0 * (L1 + L2))
        kk[small] = nodes[0]  # placeholder, replaced by the interpolant below
        kk = np.concatenate([kk, nodes])
    # beyond k L1 ~ 40 the top layer is a half-space to rounding (the base's influence is ~ exp(-2 k L1))
    deep = kk * L1 > 40.0
    kh1, kh2 = np.minimum(kk * L1, 40.0), kk * L2
    n = kk.size
    top = _layer_rows(kh1, 0.0, nu1, 1.0)
    bottom1 = _layer_rows(kh1, 1.0, nu1, 1.0)
    top2 = _layer_rows(kh2, 0.0, nu2, G2 / G1)
    bottom2 = _layer_rows(kh2, 1.0, nu2, G2 / G1)
    M = np.zeros((n, 8, 8))
    M[:, 0:2, 0:4] = top[:, 2:4]               # T = 0, S / (G1 k) = -1 at the surface
    M[:, 2:6, 0:4] = bottom1                   # continuity at the interface
    M[:, 2:6, 4:8] = -top2
    M[:, 6:8, 4:8] = bottom2[:, 0:2]           # U = W = 0 on the rigid base
    rhs = np.zeros((n, 8))
    rhs[:, 1] = -1.0
    coef = np.linalg.solve(M, rhs[..., None])[..., 0]
    w_top = np.einsum("nj,nj->n", top[:, 1], coef[:, 0:4])  # per unit p~ / (G1 k)
    out = w_top / (G1 * kk)
    if np.any(deep):
        out[deep] = (1.0 - nu1) / (G1 * kk[deep])
    if np.any(small):
        c_nodes, out = out[-3:], out[:-3]
        u_nodes = nodes**2
        u = np.abs(np.atleast_1d(k).ravel()[small]) ** 2
        interp = np.zeros_like(u)
        for i in range(3):
            others = [j for j in range(3) if j != i]
            weight = np.prod([(u - u_nodes[j]) / (u_nodes[i] - u_nodes[j]) for j in others], axis=0)
            interp += weight * c_nodes[i]
        out[small] = interp
    return out.reshape(k.shape) if k.shape else out[0]
