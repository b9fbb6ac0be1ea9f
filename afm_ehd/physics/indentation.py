"""Closed-form indentation laws: the force on a rigid probe pressed into an elastic sample.

Each law is a frozen dataclass (geometry and material as fields, SI units)
registered by name in :data:`INDENTATION_LAWS`, with

* ``force(indentation)`` -- the load F [N] (repulsive positive) at
  indentation delta [m] (> 0 into the sample);
* ``dforce_dindentation(indentation)`` [N/m] -- which is also the
  derivative with respect to the contact point of a force curve, since
  ``delta = (Z_contact - base_height) - deflection`` (sign conventions of
  :mod:`afm_ehd.measurements.curve`) gives ``d delta / d Z_contact = 1``;
* ``dforce_dmodulus(indentation)`` [N/Pa] -- with respect to Young's
  modulus E at fixed Poisson ratio;
* ``dforce_dwork(indentation)`` [N m^2/J] -- adhesive laws (JKR, DMT) only,
  with respect to the work of adhesion W;
* ``contact_radius(indentation)`` [m] -- where the law defines one (not the
  pyramid).

Each also has ``*_unchecked`` twins of these methods without the input
checks, for fits' inner loops (float arrays of valid indentations).

Laws (``E* = E / (1 - nu^2)``):

=================  ==================================================  ===========================
name               force                                               reference
=================  ==================================================  ===========================
hertz              ``4/3 E* sqrt(R) delta^(3/2)``                      Hertz 1882 (paraboloid)
sneddon_sphere     ``E*/2 [(a^2+R^2) ln((R+a)/(R-a)) - 2aR]``,         Sneddon 1965, exact sphere
                   ``delta = a/2 ln((R+a)/(R-a))``
cone               ``2/pi E* tan(alpha) delta^2``                      Sneddon 1965
pyramid            ``0.7453 E* tan(alpha) delta^2``                    Bilodeau 1992 (four-sided)
jkr                ``4 E* a^3 / 3R - 2 sqrt(2 pi W E* a^3)``,           Johnson, Kendall, Roberts
                   ``delta = a^2/R - sqrt(2 pi W a / E*)``              1971
dmt                ``4/3 E* sqrt(R) delta^(3/2) - 2 pi W R``           Derjaguin, Muller, Toporov
                                                                       1975
dimitriadis        Hertz x ``(1 + sum_k c_k chi^k)``,                  Dimitriadis et al. 2002
                   ``chi = sqrt(R delta) / h``, bonded or not          (finite thickness h)
=================  ==================================================  ===========================

JKR and DMT live in :mod:`.indentation_adhesive`, the power-law-rheology
(viscoelastic, Ting) law in :mod:`.indentation_viscoelastic`, the shared checks in
:mod:`._indentation_base`. Every law is a pure function of its fields;
nothing here knows the rest of the package.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _checks
from ._indentation_base import _half_angle, _Law, _material, _radius
from .indentation_adhesive import DMT, JKR
from .indentation_viscoelastic import PowerLawRheology
from .units import warn_if_implausible

__all__ = ["HertzParaboloid", "SneddonSphere", "Cone", "Pyramid", "JKR", "DMT", "Dimitriadis", "PowerLawRheology",
           "INDENTATION_LAWS", "indentation_law", "dimitriadis_coefficients", "BILODEAU_PYRAMID"]

#: Bilodeau's (1992) prefactor of the four-sided pyramid, ``F = 0.7453 E* tan(alpha) delta^2``.
BILODEAU_PYRAMID = 0.7453


@dataclass(frozen=True)
class HertzParaboloid(_Law):
    """Hertz: a rigid paraboloid of apex radius R on an elastic half-space.

    ``F = 4/3 E* sqrt(R) delta^(3/2)``, ``a = sqrt(R delta)``; the small-
    indentation limit of a sphere (:class:`SneddonSphere`; its force is
    above the exact sphere's by
    delta / 10 R, 1 % at delta = 0.1 R: see the tests).

    Parameters
    ----------
    radius : float
        Apex radius of curvature R [m], > 0.
    youngs_modulus : float
        Sample Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Sample Poisson ratio in (-1, 0.5]; default 0.5 (incompressible).
    """

    radius: float
    youngs_modulus: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "hertz"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)

    def force_unchecked(self, d):
        return (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * d * np.sqrt(d)

    def dforce_dindentation_unchecked(self, d):
        return 2.0 * self.reduced_modulus * np.sqrt(self.radius * d)

    def contact_radius_unchecked(self, d):
        return np.sqrt(self.radius * d)


@dataclass(frozen=True)
class SneddonSphere(_Law):
    """Sneddon's exact rigid sphere of radius R on an elastic half-space.

    ``delta = a/2 ln((R+a)/(R-a))``,
    ``F = E*/2 [(a^2 + R^2) ln((R+a)/(R-a)) - 2 a R]``, so
    ``dF/d delta = 2 E* a``. Defined for contact radii a < R, which this
    class limits to indentations delta < R (a = 0.83 R there).

    Parameters
    ----------
    radius : float
        Sphere radius R [m], > 0.
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    """

    radius: float
    youngs_modulus: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "sneddon_sphere"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)

    def _d(self, indentation):
        d = super()._d(indentation)
        if np.any(d >= self.radius):
            bad = float(d[d >= self.radius].ravel()[0])
            raise ValueError(f"indentation must be < radius = {self.radius!r} m for the exact sphere (the contact "
                             f"radius reaches the sphere's equator), got {bad!r}")
        return d

    def contact_radius_unchecked(self, d):
        # x artanh(x) = delta / R for x = a / R: convex and increasing on [0, 1), and x >= x artanh x >= x^2,
        # so Newton from x0 = sqrt(delta / R) approaches the root from above without overshooting
        d = np.asarray(d, dtype=float)
        t = np.atleast_1d(d / self.radius)
        x = np.sqrt(t)
        for _ in range(60):
            at = np.arctanh(x)
            g = x * at - t
            step = np.divide(g, at + x / (1.0 - x * x), out=np.zeros_like(x), where=x > 0)
            x = x - step
            if np.all(np.abs(step) <= 4e-16 * x):
                break
        return (x * self.radius).reshape(d.shape)

    def force_unchecked(self, d):
        a = self.contact_radius_unchecked(d)
        R = self.radius
        x = a / R
        # (1 + x^2) artanh(x) - x, by its series for small x where the difference cancels
        with np.errstate(invalid="ignore", divide="ignore"):
            direct = (1.0 + x * x) * np.arctanh(x) - x
        x2 = x * x
        # x^(2k+1) 4k / (4k^2 - 1): the difference's leading terms, to 1e-14 relative below x = 0.05
        series = x * x2 * (4.0 / 3.0 + x2 * (8.0 / 15.0 + x2 * (12.0 / 35.0 + x2 * (16.0 / 63.0 + x2 * 20.0 / 99.0))))
        h = np.where(x < 0.05, series, direct)
        return self.reduced_modulus * R * R * h

    def dforce_dindentation_unchecked(self, d):
        return 2.0 * self.reduced_modulus * self.contact_radius_unchecked(d)


@dataclass(frozen=True)
class _SharpTip(_Law):
    """A sharp tip of half-angle alpha: ``F = prefactor E* tan(alpha) delta^2`` (the cone and the pyramid)."""

    half_angle: float
    youngs_modulus: float
    poisson_ratio: float = 0.5
    prefactor: ClassVar[float] = math.nan

    def __post_init__(self):
        object.__setattr__(self, "half_angle", _half_angle(self.half_angle))
        _material(type(self).__name__, self)

    def force_unchecked(self, d):
        return self.prefactor * self.reduced_modulus * math.tan(self.half_angle) * d * d

    def dforce_dindentation_unchecked(self, d):
        return 2.0 * self.prefactor * self.reduced_modulus * math.tan(self.half_angle) * d


@dataclass(frozen=True)
class Cone(_SharpTip):
    """Sneddon's rigid cone of half-opening angle alpha on an elastic half-space.

    ``F = 2/pi E* tan(alpha) delta^2``, ``a = 2 delta tan(alpha) / pi``.

    Parameters
    ----------
    half_angle : float
        Half-opening angle alpha [rad], in (0, pi/2).
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    """

    name: ClassVar[str] = "cone"
    prefactor: ClassVar[float] = 2.0 / math.pi

    def contact_radius_unchecked(self, d):
        return 2.0 * math.tan(self.half_angle) / math.pi * d


@dataclass(frozen=True)
class Pyramid(_SharpTip):
    """Four-sided pyramid (Bilodeau 1992): ``F = 0.7453 E* tan(alpha) delta^2``.

    No contact radius (the contact is not circular).

    Parameters
    ----------
    half_angle : float
        Face half-angle alpha [rad] (between the axis and a face), in (0, pi/2).
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    """

    name: ClassVar[str] = "pyramid"
    prefactor: ClassVar[float] = BILODEAU_PYRAMID

    def contact_radius(self, indentation):
        """Always raises ValueError: a pyramid's contact is not circular."""
        raise ValueError("a four-sided pyramid has no contact radius (the contact is a square-like patch)")


def dimitriadis_coefficients(poisson_ratio: float, bonded: bool) -> tuple:
    """``(c1, c2, c3, c4)`` of the finite-thickness series of Dimitriadis et al. (2002).

    ``F = F_Hertz (1 + c1 chi + c2 chi^2 + c3 chi^3 + c4 chi^4)``, ``chi = sqrt(R delta) / h`` with::

        c1 = -2 a0 / pi,   c2 = 4 a0^2 / pi^2,
        c3 = -8 / pi^3 (a0^3 + 4 pi^2 b0 / 15),   c4 = 16 a0 / pi^4 (a0^3 + 3 pi^2 b0 / 5)

    bonded (layer glued to a rigid substrate):
    ``a0 = -(1.2876 - 1.4678 nu + 1.3442 nu^2) / (1 - nu)``,
    ``b0 = (0.6387 - 1.0277 nu + 1.5164 nu^2) / (1 - nu)``;
    non-bonded (free to slide): ``a0 = -0.347 (3 - 2 nu) / (1 - nu)``,
    ``b0 = 0.056 (5 - 2 nu) / (1 - nu)``. At nu = 0.5 these give the paper's
    non-bonded 0.884, 0.781, 0.386, 0.0048 and bonded 1.133, 1.283, 0.769,
    -0.0975. The paper prints the last bonded figure as +0.0975 (its
    eq. 12; PyFMRheo uses that); the general formula, which also reproduces
    every non-bonded figure with its sign, gives -0.0975. We follow the
    general formula; the two differ by 0.195 chi^4, 4.5 % of the force at
    chi = 1 and 0.05 % at chi = 0.3 (docs/indentation.md).
    """
    nu = _checks.poisson_ratio("poisson_ratio", poisson_ratio)
    if bonded:
        a0 = -(1.2876 - 1.4678 * nu + 1.3442 * nu * nu) / (1.0 - nu)
        b0 = (0.6387 - 1.0277 * nu + 1.5164 * nu * nu) / (1.0 - nu)
    else:
        a0 = -0.347 * (3.0 - 2.0 * nu) / (1.0 - nu)
        b0 = 0.056 * (5.0 - 2.0 * nu) / (1.0 - nu)
    pi = math.pi
    return (-2.0 * a0 / pi, 4.0 * a0 * a0 / pi ** 2, -8.0 / pi ** 3 * (a0 ** 3 + 4.0 * pi ** 2 * b0 / 15.0),
            16.0 * a0 / pi ** 4 * (a0 ** 3 + 3.0 * pi ** 2 * b0 / 5.0))


@dataclass(frozen=True)
class Dimitriadis(_Law):
    """Paraboloid on an elastic layer of thickness h: Hertz with the Dimitriadis et al. (2002) correction.

    ``F = 4/3 E* sqrt(R) delta^(3/2) (1 + c1 chi + c2 chi^2 + c3 chi^3 + c4 chi^4)``,
    ``chi = sqrt(R delta) / h`` (:func:`dimitriadis_coefficients`). An
    asymptotic series for chi small; the authors quote it accurate within
    about 1 % for chi up to 1 (contact radius up to the thickness). Beyond
    that it is an extrapolation (no error raised: compare with the exact layer
    model of the forward solver). ``contact_radius`` is Hertz's sqrt(R delta).

    Parameters
    ----------
    radius : float
        Probe radius R [m], > 0.
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    thickness : float
        Layer thickness h [m], > 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    bonded : bool
        Layer bonded to the substrate (default) or free to slide on it.
    """

    radius: float
    youngs_modulus: float
    thickness: float
    poisson_ratio: float = 0.5
    bonded: bool = True
    name: ClassVar[str] = "dimitriadis"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)
        h = _checks.positive("thickness", self.thickness, "m")
        warn_if_implausible(type(self).__name__, "thickness", h)
        object.__setattr__(self, "thickness", h)
        if not isinstance(self.bonded, (bool, np.bool_)):
            raise TypeError(f"bonded must be True or False, got {type(self.bonded).__name__} {self.bonded!r}")
        object.__setattr__(self, "bonded", bool(self.bonded))
        object.__setattr__(self, "_coef", dimitriadis_coefficients(self.poisson_ratio, self.bonded))

    def correction(self, indentation):
        """The factor ``1 + sum c_k chi^k`` [-] at indentation [m]."""
        return self._poly(np.sqrt(self.radius * self._d(indentation)) / self.thickness)[0]

    def _poly(self, chi):
        c1, c2, c3, c4 = self._coef
        p = 1.0 + chi * (c1 + chi * (c2 + chi * (c3 + chi * c4)))
        dp = c1 + chi * (2.0 * c2 + chi * (3.0 * c3 + chi * 4.0 * c4))
        return p, dp

    def force_unchecked(self, d):
        chi = np.sqrt(self.radius * d) / self.thickness
        return (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * d * np.sqrt(d) * self._poly(chi)[0]

    def dforce_dindentation_unchecked(self, d):
        # F = C d^(3/2) P(chi), d chi / d delta = chi / (2 delta)
        chi = np.sqrt(self.radius * d) / self.thickness
        p, dp = self._poly(chi)
        return (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * np.sqrt(d) * (1.5 * p + 0.5 * chi * dp)

    def contact_radius_unchecked(self, d):
        return np.sqrt(self.radius * d)

    def to_dict(self) -> dict:
        return {"law": self.name, "radius": self.radius, "youngs_modulus": self.youngs_modulus,
                "thickness": self.thickness, "poisson_ratio": self.poisson_ratio, "bonded": self.bonded}


#: Every indentation law by its ``name``.
INDENTATION_LAWS: dict[str, type] = {cls.name: cls for cls in (HertzParaboloid, SneddonSphere, Cone, Pyramid,
                                                                 JKR, DMT, Dimitriadis, PowerLawRheology)}


def indentation_law(data: dict):
    """Rebuild an indentation law from :meth:`to_dict` output (``{"law": name, field: value, ...}``)."""
    return _checks.from_registry(INDENTATION_LAWS, "law", data, "indentation law")
