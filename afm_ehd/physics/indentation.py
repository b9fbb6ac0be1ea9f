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

Every law is a pure function of its fields; nothing here knows the rest of
the package.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _checks
from .units import warn_if_implausible

__all__ = ["HertzParaboloid", "SneddonSphere", "Cone", "Pyramid", "JKR", "DMT", "Dimitriadis",
           "INDENTATION_LAWS", "indentation_law", "dimitriadis_coefficients", "BILODEAU_PYRAMID"]

#: Bilodeau's (1992) prefactor of the four-sided pyramid, ``F = 0.7453 E* tan(alpha) delta^2``.
BILODEAU_PYRAMID = 0.7453


def _indentation(delta, minimum: float = 0.0, what: str = "") -> np.ndarray:
    """Indentations as a float array; TypeError for non-numbers, ValueError below ``minimum`` or non-finite."""
    try:
        if delta is None or isinstance(delta, (str, bytes)):
            raise TypeError
        d = np.asarray(delta, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"indentation must be a real number or array of real numbers [m], got "
                        f"{type(delta).__name__} {_checks.shown(delta)}") from None
    ok = (d >= minimum) & (d < math.inf)
    if not np.all(ok):
        bad = float(d[~ok].ravel()[0])
        raise ValueError(f"indentation must be finite and >= {minimum:.6g} m{what}, got {bad!r}")
    return d


def _radius(where, value) -> float:
    r = _checks.positive("radius", value, "m")
    warn_if_implausible(where, "radius", r)
    return r


def _material(where, obj) -> None:
    E = _checks.positive("youngs_modulus", obj.youngs_modulus, "Pa")
    warn_if_implausible(where, "youngs_modulus", E)
    nu = _checks.poisson_ratio("poisson_ratio", obj.poisson_ratio)
    object.__setattr__(obj, "youngs_modulus", E)
    object.__setattr__(obj, "poisson_ratio", nu)


def _half_angle(value) -> float:
    a = _checks.real_number("half_angle", value)
    if not 0.0 < a < math.pi / 2:
        hint = (f" (degrees? {a:g} deg = {math.radians(a):.6g} rad)" if 1.0 <= a < 90.0 else "")
        raise ValueError(f"half_angle must lie in (0, pi/2) rad, got {a!r}{hint}")
    return a


class _Law:
    """Shared checked wrappers: each law defines the ``*_unchecked`` formulas."""

    name: ClassVar[str] = ""
    #: smallest indentation [m] where the law is defined (0 except for JKR's adhesive neck)
    def min_indentation(self) -> float:
        return 0.0

    def _d(self, indentation):
        return _indentation(indentation, self.min_indentation(), getattr(self, "_range_note", ""))

    @property
    def reduced_modulus(self) -> float:
        """E* = E / (1 - nu^2) [Pa]."""
        return self.youngs_modulus / (1.0 - self.poisson_ratio ** 2)

    def force(self, indentation):
        """Force [N] at indentation [m]."""
        return self.force_unchecked(self._d(indentation))

    def dforce_dindentation(self, indentation):
        """dF/d delta [N/m] (= dF/dZ_contact of a force curve)."""
        return self.dforce_dindentation_unchecked(self._d(indentation))

    def dforce_dmodulus(self, indentation):
        """dF/dE [N/Pa] at fixed Poisson ratio and indentation."""
        return self.dforce_dmodulus_unchecked(self._d(indentation))

    def dforce_dmodulus_unchecked(self, d):
        # force proportional to E for every non-adhesive law
        return self.force_unchecked(d) / self.youngs_modulus

    def contact_radius(self, indentation):
        """Contact radius a [m] at indentation [m]."""
        return self.contact_radius_unchecked(self._d(indentation))

    def to_dict(self) -> dict:
        return {"law": self.name, **{f.name: getattr(self, f.name) for f in dataclasses.fields(self)}}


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
class Cone(_Law):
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

    half_angle: float
    youngs_modulus: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "cone"

    def __post_init__(self):
        object.__setattr__(self, "half_angle", _half_angle(self.half_angle))
        _material(type(self).__name__, self)

    def force_unchecked(self, d):
        return (2.0 / math.pi) * self.reduced_modulus * math.tan(self.half_angle) * d * d

    def dforce_dindentation_unchecked(self, d):
        return (4.0 / math.pi) * self.reduced_modulus * math.tan(self.half_angle) * d

    def contact_radius_unchecked(self, d):
        return 2.0 * math.tan(self.half_angle) / math.pi * d


@dataclass(frozen=True)
class Pyramid(_Law):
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

    half_angle: float
    youngs_modulus: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "pyramid"

    def __post_init__(self):
        object.__setattr__(self, "half_angle", _half_angle(self.half_angle))
        _material(type(self).__name__, self)

    def force_unchecked(self, d):
        return BILODEAU_PYRAMID * self.reduced_modulus * math.tan(self.half_angle) * d * d

    def dforce_dindentation_unchecked(self, d):
        return 2.0 * BILODEAU_PYRAMID * self.reduced_modulus * math.tan(self.half_angle) * d

    def contact_radius(self, indentation):
        """Always raises ValueError: a pyramid's contact is not circular."""
        raise ValueError("a four-sided pyramid has no contact radius (the contact is a square-like patch)")


def _adhesion(where, obj) -> None:
    object.__setattr__(obj, "work_of_adhesion", _checks.non_negative("work_of_adhesion", obj.work_of_adhesion,
                                                                     "J/m^2"))
    if obj.work_of_adhesion > 10.0:
        raise ValueError(f"{where}: work_of_adhesion = {obj.work_of_adhesion!r} J/m^2 is beyond any adhesion "
                         "(water's is 0.14 J/m^2; mJ/m^2 given as J/m^2? 1 mJ/m^2 = 1e-3 J/m^2)")


@dataclass(frozen=True)
class JKR(_Law):
    """Johnson-Kendall-Roberts adhesive sphere (paraboloid) on an elastic half-space.

    In terms of the contact radius a (``E* = E/(1-nu^2)``)::

        F(a)     = 4 E* a^3 / (3 R) - 2 sqrt(2 pi W E* a^3)
        delta(a) = a^2 / R - sqrt(2 pi W a / E*)

    The law follows the branch that is stable under displacement control:
    a >= a_min, where d delta / da = 0, i.e. delta >= delta_min < 0
    (:meth:`min_indentation`), the retract's pull-off point
    (F = -5/6 pi W R). Under load control pull-off is at the minimum force
    -3/2 pi W R. With W = 0 the law is Hertz's.

    Parameters
    ----------
    radius : float
        Probe radius R [m], > 0.
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    work_of_adhesion : float
        Work of adhesion W [J/m^2], >= 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    """

    radius: float
    youngs_modulus: float
    work_of_adhesion: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "jkr"
    _range_note: ClassVar[str] = " (the JKR pull-off point under displacement control)"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)
        _adhesion(type(self).__name__, self)

    @property
    def _c(self) -> float:
        return math.sqrt(2.0 * math.pi * self.work_of_adhesion / self.reduced_modulus)

    def min_indentation(self) -> float:
        """delta_min [m] (<= 0): the smallest indentation on the stable branch."""
        s = self._s_min()
        return s ** 4 / self.radius - self._c * s

    def _s_min(self) -> float:
        # s = sqrt(a): d delta / ds = 4 s^3 / R - c = 0
        return (self._c * self.radius / 4.0) ** (1.0 / 3.0)

    def contact_radius_unchecked(self, d):
        # s = sqrt(a) is the largest root of s^4 - c R s - R delta (convex in s > 0): Newton from
        # above, from s0 >= (2 c R)^(1/3) + (2 R |delta|)^(1/4) where the quartic is >= 0
        d = np.asarray(d, dtype=float)
        R, c = self.radius, self._c
        s = (2.0 * c * R) ** (1.0 / 3.0) + (2.0 * R * np.abs(d)) ** 0.25
        smin = self._s_min()
        for _ in range(100):
            f = s ** 4 - c * R * s - R * d
            fp = 4.0 * s ** 3 - c * R
            step = np.divide(f, fp, out=np.zeros_like(s), where=fp > 0)
            s_new = np.maximum(s - step, smin)
            done = np.all(np.abs(s_new - s) <= 1e-15 * np.maximum(s_new, 1e-300))
            s = s_new
            if done:
                break
        return s * s

    def force_unchecked(self, d):
        a = self.contact_radius_unchecked(d)
        Es = self.reduced_modulus
        return 4.0 * Es * a ** 3 / (3.0 * self.radius) - 2.0 * np.sqrt(2.0 * math.pi * self.work_of_adhesion * Es
                                                                       * a ** 3)

    def _partials(self, a):
        """(dF/da, d delta/da, dF/dE*|a, d delta/dE*|a, dF/dW|a, d delta/dW|a)."""
        R, Es, W = self.radius, self.reduced_modulus, self.work_of_adhesion
        a = np.asarray(a, dtype=float)
        root = np.sqrt(2.0 * math.pi * W * Es * a ** 3)
        Fa = 4.0 * Es * a * a / R - 3.0 * root / a
        da = 2.0 * a / R - 0.5 * np.sqrt(2.0 * math.pi * W / (Es * a))
        FE = 4.0 * a ** 3 / (3.0 * R) - root / Es
        dE = 0.5 * np.sqrt(2.0 * math.pi * W * a / Es) / Es
        FW = -root / W if W > 0 else np.full_like(a, -math.inf)
        dW = -0.5 * np.sqrt(2.0 * math.pi * a / (Es * W)) if W > 0 else np.full_like(a, -math.inf)
        return Fa, da, FE, dE, FW, dW

    def dforce_dindentation_unchecked(self, d):
        # dF/d delta = (dF/da) / (d delta/da); infinite at delta_min, where d delta/da = 0
        if self.work_of_adhesion == 0:
            return 2.0 * self.reduced_modulus * np.sqrt(self.radius * np.asarray(d, dtype=float))
        Fa, da, *_ = self._partials(self.contact_radius_unchecked(d))
        with np.errstate(divide="ignore"):
            return Fa / da

    def dforce_dmodulus_unchecked(self, d):
        if self.work_of_adhesion == 0:
            return self.force_unchecked(d) / self.youngs_modulus
        Fa, da, FE, dE, _, _ = self._partials(self.contact_radius_unchecked(d))
        with np.errstate(divide="ignore", invalid="ignore"):
            return (FE - Fa * dE / da) / (1.0 - self.poisson_ratio ** 2)

    def dforce_dwork(self, indentation):
        """dF/dW [N m^2/J] at fixed indentation (W > 0; infinite slope at W = 0)."""
        return self.dforce_dwork_unchecked(self._d(indentation))

    def dforce_dwork_unchecked(self, d):
        if self.work_of_adhesion == 0:
            raise ValueError("dF/dW of the JKR law is unbounded at work_of_adhesion = 0 (F ~ -sqrt(W)); "
                             "give W > 0")
        Fa, da, _, _, FW, dW = self._partials(self.contact_radius_unchecked(d))
        with np.errstate(divide="ignore", invalid="ignore"):
            return FW - Fa * dW / da

    def pull_off_force(self, control: str = "load") -> float:
        """Pull-off force [N] (negative): -3/2 pi W R under load control, -5/6 pi W R under displacement control."""
        if control not in ("load", "displacement"):
            raise ValueError(f"control must be 'load' or 'displacement', got {control!r}")
        f = 1.5 if control == "load" else 5.0 / 6.0
        return -f * math.pi * self.work_of_adhesion * self.radius


@dataclass(frozen=True)
class DMT(_Law):
    """Derjaguin-Muller-Toporov: Hertz's law offset by the pull-off force 2 pi W R.

    ``F = 4/3 E* sqrt(R) delta^(3/2) - 2 pi W R``, ``a = sqrt(R delta)``
    (stiff, weakly adhesive contacts; Tabor parameter << 1).

    Parameters
    ----------
    radius : float
        Probe radius R [m], > 0.
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    work_of_adhesion : float
        Work of adhesion W [J/m^2], >= 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.
    """

    radius: float
    youngs_modulus: float
    work_of_adhesion: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "dmt"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)
        _adhesion(type(self).__name__, self)

    def _hertz(self, d):
        return (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * d * np.sqrt(d)

    def force_unchecked(self, d):
        return self._hertz(d) - 2.0 * math.pi * self.work_of_adhesion * self.radius

    def dforce_dindentation_unchecked(self, d):
        return 2.0 * self.reduced_modulus * np.sqrt(self.radius * d)

    def dforce_dmodulus_unchecked(self, d):
        return self._hertz(d) / self.youngs_modulus

    def dforce_dwork(self, indentation):
        """dF/dW = -2 pi R [N m^2/J], the same at every indentation."""
        return self.dforce_dwork_unchecked(self._d(indentation))

    def dforce_dwork_unchecked(self, d):
        return np.full(np.shape(d), -2.0 * math.pi * self.radius)

    def contact_radius_unchecked(self, d):
        return np.sqrt(self.radius * d)

    def pull_off_force(self) -> float:
        """Pull-off force -2 pi W R [N]."""
        return -2.0 * math.pi * self.work_of_adhesion * self.radius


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
                                                                 JKR, DMT, Dimitriadis)}


def indentation_law(data: dict):
    """Rebuild an indentation law from :meth:`to_dict` output (``{"law": name, field: value, ...}``)."""
    return _checks.from_registry(INDENTATION_LAWS, "law", data, "indentation law")
