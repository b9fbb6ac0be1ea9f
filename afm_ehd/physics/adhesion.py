"""Adhesion laws for a probe in contact with the wall.

An adhesion law says what tension the two surfaces exert on each other at a
local gap ``h >= 0`` once they touch or nearly touch. The work of adhesion
``W`` [J/m^2] is the energy per unit area needed to separate them,
``W = -int_0^inf p(h) dh`` for a law ``p(h)`` (negative = attractive).

Two laws are offered, each a frozen dataclass registered by ``name`` in
:data:`ADHESION_LAWS` (as the surface-force laws are):

* :class:`MaugisDugdale` -- a constant tension ``sigma0`` acting wherever
  ``0 <= h < h0`` (the Dugdale cohesive zone), ``W = sigma0 h0``. Its range
  ``h0`` sets the Maugis parameter

      lambda = 2 sigma0 (R / (pi W K^2))^(1/3),   K = 4 E* / 3,

  which spans the DMT limit (``lambda -> 0``: stiff, small spheres, long
  range; pull-off force ``2 pi R W``) and the JKR limit (``lambda -> inf``:
  soft, large spheres, short range; pull-off force ``1.5 pi R W``).
  Tabor's parameter ``mu = (R W^2 / (E*^2 z0^3))^(1/3)`` of a
  Lennard-Jones law with equilibrium spacing ``z0`` corresponds to
  ``lambda ~ 1.16 mu`` when ``h0 = 0.97 z0`` (the two laws then have the
  same ``W`` and the same largest tension).
* :class:`JKRAdhesion` -- the zero-range limit: the tension acts only on
  the contact line, where it opens a crack-like edge whose energy release
  rate equals ``W`` (Griffith's condition of Johnson, Kendall and Roberts).

Functions here are pure and import nothing else of the package.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _checks

__all__ = ["MaugisDugdale", "JKRAdhesion", "ADHESION_LAWS", "adhesion_from_dict", "maugis_parameter"]


def _work(value) -> float:
    return _checks.positive("work", value, "J/m^2")


def maugis_parameter(tension: float, work: float, radius: float, plane_strain_modulus: float) -> float:
    """``lambda = 2 sigma0 (R / (pi W K^2))^(1/3)`` with ``K = 4 E* / 3`` [-].

    Parameters
    ----------
    tension : float
        Dugdale tension sigma0 [Pa], > 0.
    work : float
        Work of adhesion W [J/m^2], > 0.
    radius : float
        Probe (apex) radius R [m], > 0.
    plane_strain_modulus : float
        E* of the wall [Pa], > 0 (for a layer: that of its top material,
        the half-space it tends to at short range).
    """
    s = _checks.positive("tension", tension, "Pa")
    w = _work(work)
    R = _checks.positive("radius", radius, "m")
    K = 4.0 * _checks.positive("plane_strain_modulus", plane_strain_modulus, "Pa") / 3.0
    return 2.0 * s * (R / (math.pi * w * K * K)) ** (1.0 / 3.0)


@dataclass(frozen=True)
class MaugisDugdale:
    """Dugdale adhesion: tension ``sigma0 = W / h0`` wherever the gap is below ``h0``.

    ``p(h) = -W / h0`` for ``0 <= h < h0``, ``0`` for ``h >= h0``.

    Parameters
    ----------
    work : float
        Work of adhesion W [J/m^2], > 0 (``2 gamma`` for two like surfaces).
    range : float
        Range h0 [m] of the tension, > 0; a zero range is the JKR limit,
        :class:`JKRAdhesion`.
    """

    work: float
    range: float
    name: ClassVar[str] = "maugis_dugdale"

    def __post_init__(self):
        object.__setattr__(self, "work", _work(self.work))
        h0 = _checks.real_number("range", self.range)
        if not h0 > 0.0:
            raise ValueError(f"range must be > 0 m (the gap over which the adhesive tension acts; for the "
                             f"zero-range limit use JKRAdhesion(work)), got {_checks.shown(h0)}")
        object.__setattr__(self, "range", h0)
        if not math.isfinite(self.work / h0):
            raise ValueError(f"work = {_checks.shown(self.work)} J/m^2 over range = {_checks.shown(h0)} m gives "
                             "a tension outside double precision; use physical values")

    @property
    def tension(self) -> float:
        """Dugdale tension ``sigma0 = W / h0`` [Pa]."""
        return self.work / self.range

    def pressure(self, h):
        """Adhesive pressure [Pa] (negative: attractive) at gaps ``h >= 0`` [m]."""
        h = _gaps(h)
        return np.where(h < self.range, -self.tension, 0.0)

    def energy_per_area(self, h):
        """``int_h^inf p dh'`` [J/m^2]: ``-sigma0 (h0 - h)`` below the range, 0 beyond."""
        h = _gaps(h)
        return -self.tension * np.maximum(self.range - h, 0.0)

    def maugis_parameter(self, radius: float, plane_strain_modulus: float) -> float:
        """The Maugis parameter lambda [-] of this law against a sphere of radius R [m] on a wall of E* [Pa]."""
        return maugis_parameter(self.tension, self.work, radius, plane_strain_modulus)

    def to_dict(self) -> dict:
        return {"law": self.name, "work": self.work, "range": self.range}


@dataclass(frozen=True)
class JKRAdhesion:
    """Zero-range adhesion: the contact edge is a crack with energy release rate ``W``.

    The limit ``h0 -> 0`` of :class:`MaugisDugdale` at fixed ``W``. At the
    contact edge the pressure has the square-root singularity of a crack,
    ``p ~ -kappa / sqrt(a - r)``, with ``pi kappa^2 / E* = W`` (E* of the
    wall's top material); outside the contact there is no tension.

    Parameters
    ----------
    work : float
        Work of adhesion W [J/m^2], > 0.
    """

    work: float
    name: ClassVar[str] = "jkr"

    def __post_init__(self):
        object.__setattr__(self, "work", _work(self.work))

    def edge_intensity(self, plane_strain_modulus: float) -> float:
        """``kappa = sqrt(W E* / pi)`` [Pa m^(1/2)] of the edge singularity ``p ~ -kappa / sqrt(a - r)``."""
        estar = _checks.positive("plane_strain_modulus", plane_strain_modulus, "Pa")
        return math.sqrt(self.work * estar / math.pi)

    def to_dict(self) -> dict:
        return {"law": self.name, "work": self.work}


def _gaps(h) -> np.ndarray:
    try:
        if h is None or isinstance(h, (str, bytes)):
            raise TypeError
        h = np.asarray(h, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"gap h must be a real number or array [m], got {type(h).__name__} {_checks.shown(h)}") from None
    ok = (h >= 0) & (h < math.inf)
    if not np.all(ok):
        raise ValueError(f"gap h must be finite and >= 0 m (surfaces cannot interpenetrate), "
                         f"got {float(h[~ok].ravel()[0])!r}")
    return h


#: Every adhesion law by its ``name``.
ADHESION_LAWS: dict[str, type] = {cls.name: cls for cls in (MaugisDugdale, JKRAdhesion)}


def adhesion_from_dict(data: dict):
    """Rebuild an adhesion law from :meth:`to_dict` output."""
    return _checks.from_registry(ADHESION_LAWS, "law", data, "adhesion law")
