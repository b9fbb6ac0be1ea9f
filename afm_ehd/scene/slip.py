"""Navier slip lengths at the probe and the wall (a scene component; absent by default).

The liquid slides over a surface with a speed ``b`` times its shear rate
there (Navier's condition), ``b`` the slip length [m]. In the thin film this
multiplies the Reynolds mobility ``h^3 / 12 mu`` by the factor ``f(h)`` of
:mod:`afm_ehd.physics.slip`; the solvers use it wherever the mobility or the
closed-form rigid far field enters.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..physics import _checks
from ..physics import slip as _law
from ..physics.units import warn_if_implausible

__all__ = ["Slip", "slip_from_dict"]


@dataclass(frozen=True)
class Slip:
    """Navier slip lengths of the two surfaces bounding the liquid.

    Parameters
    ----------
    probe : float
        Slip length b_probe on the sphere [m], finite and >= 0 (default 0: no slip).
    wall : float
        Slip length b_wall on the wall [m], finite and >= 0 (default 0).

    Notes
    -----
    ``Slip()`` (both zero) is accepted and stored, but the solvers then take
    the no-slip code path: its results equal those of a scene without slip
    bit for bit.
    """

    probe: float = 0.0
    wall: float = 0.0

    def __post_init__(self):
        for name in ("probe", "wall"):
            try:
                value = _checks.non_negative(name, getattr(self, name), "m")
            except (TypeError, ValueError) as exc:
                # keep the parameter name first (scene files locate the key by it)
                raise type(exc)(f"{name} (slip length) {str(exc)[len(name) + 1:]}") from None
            object.__setattr__(self, name, value)
            warn_if_implausible("Slip", name, value, kind="slip_length")

    @property
    def active(self) -> bool:
        """True when a slip length is non-zero (the solvers then use the slip mobility)."""
        return self.probe > 0.0 or self.wall > 0.0

    @property
    def lengths(self) -> tuple:
        """``(b_probe, b_wall)`` [m]."""
        return self.probe, self.wall

    def mobility_factor(self, gap):
        """Flux factor ``f(h)`` [-] over the no-slip mobility at gaps ``h`` [m]."""
        return _law.mobility_factor(gap, self.probe, self.wall)

    def drag_factor(self, gap):
        """Vinogradova's ``f*(D)`` [-]: rigid-wall drag over ``6 pi mu R^2 V / D`` at gaps ``D`` [m]."""
        return _law.drag_factor(gap, self.probe, self.wall)

    def to_dict(self) -> dict:
        return {"probe": self.probe, "wall": self.wall}

    def describe_line(self) -> str:
        return f"Navier slip b_probe = {self.probe:.4g} m, b_wall = {self.wall:.4g} m"


def slip_from_dict(data):
    """Rebuild a :class:`Slip` (or None) from :meth:`Slip.to_dict` output."""
    if data is None:
        return None
    return _checks.from_mapping(Slip, data, "slip")


def active_slip(slip):
    """``slip`` if it is a Slip with a non-zero length, else None (the no-slip code path)."""
    return slip if slip is not None and slip.active else None
