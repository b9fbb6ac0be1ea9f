r"""Exact indentation stiffness of a paraboloid on an elastic layer bonded to a rigid base.

The surface deflection and the contact pressure are related in Hankel space
by the layer's compliance, :math:`\tilde w = C(k)\tilde p`
(:func:`afm_ehd.physics.elasticity.layer_compliance`: frictionless top,
bonded base). The pressure on the contact :math:`r < a` is expanded in
:math:`p_n = (1 - r^2/a^2)^{n - 1/2}`, :math:`n = 0..N-1` (the flat-punch
singularity and smooth corrections), whose transforms are
:math:`\tilde p_n = a^2 2^{\nu}\Gamma(\nu + 1) J_{\nu+1}(ka)/(ka)^{\nu+1}`,
:math:`\nu = n - 1/2`. The Galerkin equations
:math:`\sum_n A_{mn} c_n = \int_0^a p_m w\, r\,dr` with
:math:`A_{mn} = \int_0^\infty k\,C\,\tilde p_m\tilde p_n\,dk` are solved for

* the **flat punch** (:math:`w = \delta` on the contact): stiffness
  :math:`S(a) = F/\delta`;
* the **paraboloid** (:math:`w = \delta - r^2/2R`): the indentation
  :math:`\delta(a)` at which the singular coefficient :math:`c_0` vanishes
  (the pressure goes to zero at the edge of a smooth contact).

The half-space part :math:`2(1-\nu^2)/(Ek)` of :math:`C` is integrated in
closed form (Weber-Schafheitlin), the rest, which decays like
:math:`e^{-2kL}`, by Gauss-Legendre quadrature up to :math:`kL = 40`.

Oscillating about :math:`\delta_0`, the contact's incremental stiffness is
the flat-punch stiffness of the current contact radius
:math:`a_0(\delta_0)` (the pressure vanishes at the edge, so the growth of
the contact adds nothing to first order). Since :math:`C \propto 1/E` at
fixed :math:`\nu`, :math:`a_0` does not depend on :math:`E` and
:math:`S = E\,s(a_0)`: by the correspondence principle
:math:`E^*(\omega) = k^*(\omega)/s(a_0)`. This is the ``"layer"``
bottom-effect model of :func:`~.contact.stiffness_to_modulus`; with
:math:`L \to \infty` it is Hertz, :math:`a_0 = \sqrt{R\delta_0}`,
:math:`S = 2Ea_0/(1-\nu^2)`.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special

from ...physics import _checks
from ...physics.elasticity import layer_compliance

__all__ = ["layer_punch", "layer_contact", "LAYER_TERMS"]

#: Basis functions of the pressure (n = 0..LAYER_TERMS-1).
LAYER_TERMS = 8
_KL_MAX = 40.0


def _weber(mu, nu):
    """int_0^inf J_mu(t) J_nu(t) t^-(mu+nu) dt (Weber-Schafheitlin, lambda = mu + nu)."""
    lam = mu + nu
    return math.exp(special.gammaln(lam) + special.gammaln(0.5) - lam * math.log(2.0) - special.gammaln(nu + 0.5)
                    - special.gammaln(lam + 0.5) - special.gammaln(mu + 0.5))


def _transforms(k, a, n_terms):
    """p~_n(k) for n = 0..n_terms-1, shape (n_terms, k.size)."""
    x = np.maximum(k * a, 1e-300)
    out = np.empty((n_terms, k.size))
    for n in range(n_terms):
        v = n - 0.5
        g = 2.0 ** v * math.gamma(v + 1.0)
        out[n] = a * a * g * special.jv(v + 1.0, x) / x ** (v + 1.0)
    return out


def _system(a, poisson_ratio, thickness, n_terms):
    """Galerkin matrix A (for E = 1 Pa), and the load vectors P_m = int p_m r dr, Q_m = int p_m r^3 dr."""
    nu = float(poisson_ratio)
    estar = 1.0 / (1.0 - nu * nu)
    g = np.array([2.0 ** (n - 0.5) * math.gamma(n + 0.5) for n in range(n_terms)])
    A = np.empty((n_terms, n_terms))
    for m in range(n_terms):
        for n in range(n_terms):
            A[m, n] = 2.0 / estar * a ** 3 * g[m] * g[n] * _weber(m + 0.5, n + 0.5)
    # the rest of C, which decays like exp(-2 k L): Gauss-Legendre on panels of at most a quarter period
    kmax = _KL_MAX / thickness
    panels = int(max(40, math.ceil(kmax * a / (0.5 * math.pi)) + 40))
    edges = np.concatenate([[0.0], np.geomspace(1e-3 / thickness, kmax, panels)])
    xg, wg = np.polynomial.legendre.leggauss(12)
    lo, hi = edges[:-1, None], edges[1:, None]
    k = (0.5 * (hi - lo) * xg + 0.5 * (hi + lo)).ravel()
    w = (0.5 * (hi - lo) * wg).ravel()
    diff = layer_compliance(k, 1.0, nu, thickness) - 2.0 / (estar * k)
    T = _transforms(k, a, n_terms)
    A += (T * (w * k * diff)) @ T.T
    v = np.arange(n_terms) - 0.5
    P = a * a / (2.0 * (v + 1.0))
    Q = a ** 4 / (2.0 * (v + 1.0) * (v + 2.0))
    return A, P, Q


def layer_punch(contact_radius: float, youngs_modulus: float, poisson_ratio: float, thickness: float,
                n_terms: int = LAYER_TERMS) -> float:
    """Stiffness F/delta [N/m] of a rigid flat punch of radius a [m] on a bonded layer (module notes)."""
    a = _checks.positive("contact_radius", contact_radius, "m")
    E = _checks.positive("youngs_modulus", youngs_modulus, "Pa")
    L = _checks.positive("thickness", thickness, "m")
    A, P, _ = _system(a, poisson_ratio, L, n_terms)
    return E * 2.0 * math.pi * float(P @ np.linalg.solve(A, P))


def _indentation_of(a, R, nu, L, n_terms):
    A, P, Q = _system(a, nu, L, n_terms)
    u = np.linalg.solve(A, P)
    v = np.linalg.solve(A, Q)
    return v[0] / (2.0 * R * u[0]), 2.0 * math.pi * float(P @ u)


def layer_contact(indentation: float, radius: float, poisson_ratio: float, thickness: float,
                  n_terms: int = LAYER_TERMS) -> tuple[float, float]:
    """Contact radius a_0 [m] of a paraboloid (radius R) pressed delta_0 into a bonded layer, and s(a_0):
    the incremental stiffness per unit Young's modulus [m] (``dF/d delta = E s``).

    Raises
    ------
    ValueError
        Non-positive inputs, ``poisson_ratio`` outside [0, 0.5].
    """
    d = _checks.positive("indentation", indentation, "m")
    R = _checks.positive("radius", radius, "m")
    L = _checks.positive("thickness", thickness, "m")
    nu = _checks.real_number("poisson_ratio", poisson_ratio)
    if not 0.0 <= nu <= 0.5:
        raise ValueError(f"poisson_ratio must lie in [0, 0.5], got {_checks.shown(nu)}")
    a_h = math.sqrt(R * d)  # Hertz; on a layer the contact is wider (less sink-in), sqrt(2 R d) with none

    def g(log_a):
        return math.log(_indentation_of(math.exp(log_a), R, nu, L, n_terms)[0] / d)

    lo, hi = math.log(a_h) - 0.05, math.log(a_h) + 0.4
    for _ in range(40):
        if g(lo) < 0:
            break
        lo -= 0.2
    for _ in range(40):
        if g(hi) > 0:
            break
        hi += 0.2
    log_a = optimize.brentq(g, lo, hi, xtol=1e-12)
    a0 = math.exp(log_a)
    return a0, _indentation_of(a0, R, nu, L, n_terms)[1]
