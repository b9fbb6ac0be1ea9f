"""The cantilever spring that carries the sphere in an AFM.

Sign conventions (used everywhere in the package)
-------------------------------------------------
* Heights are measured upwards from the undeformed wall; the force ``F`` on
  the sphere is positive when repulsive (it pushes the sphere away from the
  wall, upwards).
* The scene's motion prescribes the **base height** ``Z_base(t)`` (the piezo).
  With the cantilever unloaded the apex would sit at the **rest height**
  ``Z_rest = Z_base + offset``.
* The **cantilever deflection** is ``d = Z - Z_rest = Z - Z_base - offset``
  [m], positive when the cantilever is bent away from the wall.
* The massless cantilever balances the force at every instant:
  ``F = k d`` -- a repulsive force lifts the sphere above its rest height,
  an attractive one pulls it below. (Written with the spring force on the
  sphere, ``k (Z_rest - Z) + F = 0``.)

The balance is mechanically unstable where the static force rises with the
height faster than the spring does, ``dF/dZ > k``: the sphere then jumps
(towards the wall: jump-to-contact; away from it: snap-off).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..physics import _checks

__all__ = ["Cantilever", "cantilever_from_dict"]


@dataclass(frozen=True)
class Cantilever:
    """A massless linear spring between the driven base and the sphere.

    Parameters
    ----------
    spring_constant : float
        k [N/m], > 0 and finite. ``k -> inf`` is the prescribed-apex case.
    offset : float
        Apex height over the base height when the cantilever is unloaded [m]
        (default 0: the motion's height is the unloaded apex height). Any
        finite value; the scene requires ``min(Z_base) + offset > 0``.

    Notes
    -----
    Deflection ``d = Z - Z_base - offset`` [m], force ``F = k d`` [N],
    positive repulsive (see the module docstring).
    """

    spring_constant: float
    offset: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "spring_constant", _checks.positive("spring_constant", self.spring_constant, "N/m"))
        off = _checks.real_number("offset", self.offset)
        object.__setattr__(self, "offset", off)

    def rest_height(self, base_height):
        """Apex height of the unloaded cantilever, ``Z_base + offset`` [m]."""
        return base_height + self.offset

    def deflection(self, apex_height, base_height):
        """``d = Z - Z_base - offset`` [m]."""
        return apex_height - base_height - self.offset

    def force(self, apex_height, base_height):
        """Spring load ``k d`` [N] balancing the force on the sphere (positive repulsive)."""
        return self.spring_constant * self.deflection(apex_height, base_height)

    def to_dict(self) -> dict:
        return {"cantilever": "linear", "spring_constant": self.spring_constant, "offset": self.offset}

    def describe_line(self) -> str:
        return f"cantilever k = {self.spring_constant:.4g} N/m, offset {self.offset:.4g} m"


CANTILEVERS = {"linear": Cantilever}


def cantilever_from_dict(data):
    """Rebuild a cantilever (or None) from :meth:`Cantilever.to_dict` output."""
    if data is None:
        return None
    return _checks.from_registry(CANTILEVERS, "cantilever", data, "cantilever")
