"""Shared checks and the base class of the indentation laws (:mod:`.indentation`, :mod:`.indentation_adhesive`)."""
from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

from . import _checks
from .units import warn_if_implausible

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
