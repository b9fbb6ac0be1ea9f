"""Adhesive indentation laws: JKR and DMT (registered with the others in :data:`afm_ehd.physics.indentation.INDENTATION_LAWS`).

Same interface as :mod:`afm_ehd.physics.indentation`, plus ``dforce_dwork`` (with respect to
the work of adhesion W [J/m^2]) and ``pull_off_force``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _checks
from ._indentation_base import _Law, _material, _radius

__all__ = ["JKR", "DMT"]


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
