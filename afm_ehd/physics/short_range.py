"""Short-range (non-DLVO) surface pressures: hydration, oscillatory solvation, polymer brushes.

Below about 5 nm, structured water, layered liquid molecules or grafted
polymer chains often dominate over van der Waals and double-layer forces.
Each law here follows the protocol of :mod:`.surface_forces` (``pressure``,
``dpressure_dgap``, ``derjaguin_force``, ``to_dict``) and is registered in
:data:`~afm_ehd.physics.surface_forces.SURFACE_FORCES` under its ``name``.
``energy_per_area(h)`` is the interaction energy per unit area of two flat
plates, ``W(h) = int_h^inf p dh'`` [J/m^2], so that the Derjaguin force on a
paraboloid of radius R is ``2 pi R W(gap)``; all three have it in closed form.
``gap_scales`` tells the solvers' grids what gap length each law varies over
and how far beyond the apex it reaches (the DLVO laws, smooth on the
hydrodynamic scale, answer ``()``: :class:`~.surface_law.SurfaceForceLaw`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _checks
from .constants import BOLTZMANN, ROOM_TEMPERATURE
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible

__all__ = ["Hydration", "Solvation", "PolymerBrush", "SHORT_RANGE_FORCES"]


#: Gap, in decay lengths, beyond which an exponential law has fallen below exp(-14) = 8e-7 of its value.
_NEGLIGIBLE = 14.0


def _length(where: str, name: str, value, kind: str) -> float:
    value = _checks.positive(name, value, "m")
    warn_if_implausible(where, name, value, kind)
    return value


def _finite_result(where: str, what: str, value: float, inputs: str) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{where}: {inputs} give {what} = {_checks.shown(value)}, outside double precision; "
                         "use physical values")


@dataclass(frozen=True)
class Hydration(SurfaceForceLaw):
    """Hydration repulsion ``p = P0 exp(-h / lambda)``.

    The monotonic repulsion between hydrophilic surfaces (structured water,
    hydrated ions), usually with ``lambda`` = 0.1-0.3 nm and ``P0`` of order
    1e6-1e10 Pa.

    Parameters
    ----------
    contact_pressure : float
        ``P0``, the pressure extrapolated to contact [Pa], > 0 (repulsive).
    decay_length : float
        ``lambda``, the decay length [m], > 0.
    """

    contact_pressure: float
    decay_length: float
    name: ClassVar[str] = "hydration"
    characteristic_label: ClassVar[tuple] = ("lambda_hyd", "the hydration decay length")

    def __post_init__(self):
        object.__setattr__(self, "contact_pressure",
                           _checks.positive("contact_pressure", self.contact_pressure, "Pa"))
        object.__setattr__(self, "decay_length", _length("Hydration", "decay_length", self.decay_length,
                                                         "debye_length"))
        _finite_result("Hydration", "a contact pressure gradient P0 / lambda",
                       self.contact_pressure / self.decay_length,
                       f"contact_pressure = {_checks.shown(self.contact_pressure)} Pa and decay_length = "
                       f"{_checks.shown(self.decay_length)} m")

    @property
    def characteristic_length(self) -> float:
        """The decay length [m] (quoted by :meth:`Scene.describe`)."""
        return self.decay_length

    @property
    def gap_scales(self) -> tuple:
        """(gap over which the pressure changes, gap beyond which it is below 1e-6 of its value) [m].

        What a grid must resolve: one decay length, out to 14 of them.
        """
        return self.decay_length, _NEGLIGIBLE * self.decay_length

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0)."""
        h = _checks.gap(h)
        return self.contact_pressure * np.exp(-h / self.decay_length)

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]: ``-p / lambda``."""
        return -self.pressure(h) / self.decay_length

    def energy_per_area(self, h):
        """Plate-plate interaction energy per area [J/m^2]: ``lambda p(h)``."""
        return self.decay_length * self.pressure(h)

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``2 pi R lambda p(gap)``."""
        return 2.0 * math.pi * _checks.positive("radius", radius, "m") * self.energy_per_area(gap)

    def to_dict(self) -> dict:
        return {"law": self.name, "contact_pressure": self.contact_pressure, "decay_length": self.decay_length}


@dataclass(frozen=True)
class Solvation(SurfaceForceLaw):
    """Oscillatory solvation (structural) pressure ``p = P0 cos(2 pi h / sigma) exp(-h / lambda)``.

    Liquid molecules confined between smooth surfaces order in layers; the
    pressure oscillates with the molecular diameter ``sigma`` as period and
    decays over a few diameters (``lambda`` ~ sigma to 2 sigma). The
    oscillations make the static force-distance curve non-monotonic: on a
    soft cantilever the sphere jumps between layers (see ``docs/errors.md``,
    SnapInError).

    Parameters
    ----------
    contact_pressure : float
        ``P0`` [Pa]: the amplitude extrapolated to contact. Any finite sign
        (a negative value shifts the oscillation by half a period).
    molecular_diameter : float
        ``sigma``, the period of the oscillation [m], > 0.
    decay_length : float
        ``lambda``, the decay length of the envelope [m], > 0.
    """

    contact_pressure: float
    molecular_diameter: float
    decay_length: float
    name: ClassVar[str] = "solvation"
    is_oscillating: ClassVar[bool] = True
    characteristic_label: ClassVar[tuple] = ("sigma", "the molecular diameter (layers at closest approach)")

    def __post_init__(self):
        object.__setattr__(self, "contact_pressure", _checks.real_number("contact_pressure", self.contact_pressure))
        object.__setattr__(self, "molecular_diameter", _length("Solvation", "molecular_diameter",
                                                               self.molecular_diameter, "debye_length"))
        object.__setattr__(self, "decay_length", _length("Solvation", "decay_length", self.decay_length,
                                                         "debye_length"))
        _finite_result("Solvation", "a contact pressure gradient P0 (2 pi / sigma + 1 / lambda)",
                       abs(self.contact_pressure) * self._rate_norm,
                       f"contact_pressure = {_checks.shown(self.contact_pressure)} Pa, molecular_diameter = "
                       f"{_checks.shown(self.molecular_diameter)} m and decay_length = "
                       f"{_checks.shown(self.decay_length)} m")

    @property
    def wavenumber(self) -> float:
        """``k = 2 pi / sigma`` [1/m]."""
        return 2.0 * math.pi / self.molecular_diameter

    @property
    def characteristic_length(self) -> float:
        """The molecular diameter [m] (quoted by :meth:`Scene.describe`)."""
        return self.molecular_diameter

    @property
    def gap_scales(self) -> tuple:
        """(gap over which the pressure changes, gap beyond which its envelope is below 1e-6) [m].

        What a grid must resolve: half a period, out to 14 decay lengths.
        """
        return 0.5 * self.molecular_diameter, _NEGLIGIBLE * self.decay_length

    @property
    def _rate_norm(self) -> float:
        return self.wavenumber + 1.0 / self.decay_length

    def _phase_envelope(self, h):
        h = _checks.gap(h)
        return self.wavenumber * h, self.contact_pressure * np.exp(-h / self.decay_length)

    def envelope(self, h):
        """``|P0| exp(-h / lambda)`` [Pa]: the amplitude of the oscillation at gap ``h`` [m]."""
        return np.abs(self._phase_envelope(h)[1])

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0)."""
        phase, env = self._phase_envelope(h)
        return env * np.cos(phase)

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]."""
        phase, env = self._phase_envelope(h)
        return -env * (np.cos(phase) / self.decay_length + self.wavenumber * np.sin(phase))

    def energy_per_area(self, h):
        """Plate-plate interaction energy per area [J/m^2].

        ``W(h) = P0 exp(-h/lambda) (a cos kh - k sin kh) / (a^2 + k^2)`` with
        ``a = 1/lambda``, ``k = 2 pi / sigma``: the integral of the pressure
        from ``h`` to infinity.
        """
        phase, env = self._phase_envelope(h)
        a, k = 1.0 / self.decay_length, self.wavenumber
        # a^2 + k^2 written as a product of scaled factors: no overflow for tiny lengths
        scale = max(a, k)
        denom = scale * ((a / scale) ** 2 + (k / scale) ** 2)
        return env * ((a / scale) * np.cos(phase) - (k / scale) * np.sin(phase)) / denom

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``2 pi R W(gap)``."""
        return 2.0 * math.pi * _checks.positive("radius", radius, "m") * self.energy_per_area(gap)

    def to_dict(self) -> dict:
        return {"law": self.name, "contact_pressure": self.contact_pressure,
                "molecular_diameter": self.molecular_diameter, "decay_length": self.decay_length}


@dataclass(frozen=True)
class PolymerBrush(SurfaceForceLaw):
    """Alexander-de Gennes steric pressure of grafted polymer brushes.

    With ``H`` the gap at which the brushes first touch,

        p(h) = (k_B T / s^3) [ (H / h)^(9/4) - (h / H)^(3/4) ]    for h < H,
        p(h) = 0                                                   for h >= H.

    Two brushes (``brushes=2``, default), each of thickness ``L0``, one on
    each surface: ``H = 2 L0``. One brush (``brushes=1``) of thickness
    ``L0`` against a bare surface: ``H = L0`` (the same form with the
    brush compressed alone). The first term is the osmotic repulsion of the
    compressed chains, the second their elastic energy. The pressure
    vanishes at ``h = H`` with a finite slope ``-3 k_B T / (s^3 H)`` (a kink:
    the brush edge is sharp in this scaling model). Valid in the brush regime
    (grafting spacing well below the brush thickness, ``s << L0``) and for
    moderate compression.

    Parameters
    ----------
    grafting_spacing : float
        ``s``, the mean distance between grafting points [m], > 0.
    thickness : float
        ``L0``, the uncompressed thickness of one brush [m], > 0.
    temperature : float
        Absolute temperature [K], > 0; default 298.15.
    brushes : int
        1 or 2: brushes on one surface or on both (default 2).
    """

    grafting_spacing: float
    thickness: float
    temperature: float = ROOM_TEMPERATURE
    brushes: int = 2
    name: ClassVar[str] = "polymer_brush"
    characteristic_label: ClassVar[tuple] = ("H", "the brush onset gap (< 1: brushes compressed)")

    def __post_init__(self):
        object.__setattr__(self, "grafting_spacing", _length("PolymerBrush", "grafting_spacing",
                                                             self.grafting_spacing, "debye_length"))
        object.__setattr__(self, "thickness", _length("PolymerBrush", "thickness", self.thickness, "thickness"))
        T = _checks.positive("temperature", self.temperature, "K")
        warn_if_implausible("PolymerBrush", "temperature", T)
        object.__setattr__(self, "temperature", T)
        n = self.brushes
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or int(n) not in (1, 2):
            raise ValueError(f"brushes must be 1 (a brush on one surface) or 2 (one on each), got {_checks.shown(n)}")
        object.__setattr__(self, "brushes", int(n))
        _finite_result("PolymerBrush", "a pressure scale k_B T / s^3", self.pressure_scale,
                       f"grafting_spacing = {_checks.shown(self.grafting_spacing)} m and temperature = "
                       f"{_checks.shown(T)} K")

    @property
    def onset_gap(self) -> float:
        """``H`` [m]: the gap at which the brushes touch (``2 L0`` for two brushes, ``L0`` for one)."""
        return self.brushes * self.thickness

    @property
    def characteristic_length(self) -> float:
        """The onset gap ``H`` [m] (quoted by :meth:`Scene.describe`)."""
        return self.onset_gap

    @property
    def gap_scales(self) -> tuple:
        """(gap over which the pressure changes, gap beyond which it vanishes) [m]: ``(H / 20, H)``.

        A twentieth of the onset gap per panel keeps the quadrature error of the
        kink at ``h = H`` (which moves with the sphere, so no panel edge can sit
        on it) near 1e-5 of the force on the default grids.
        """
        return self.onset_gap / 20.0, self.onset_gap

    @property
    def pressure_scale(self) -> float:
        """``k_B T / s^3`` [Pa]."""
        s = self.grafting_spacing
        return BOLTZMANN * self.temperature / s / s / s

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0); zero for ``h >= H``."""
        x = np.minimum(_checks.gap(h) / self.onset_gap, 1.0)
        return self.pressure_scale * (x**-2.25 - x**0.75)

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]; the one from below at ``h = H``, 0 beyond."""
        h = _checks.gap(h)
        H = self.onset_gap
        x = h / H
        inside = x < 1.0
        xi = np.where(inside, x, 1.0)
        return np.where(inside, -self.pressure_scale / H * (2.25 * xi**-3.25 + 0.75 * xi**-0.25), 0.0)

    def energy_per_area(self, h):
        """Plate-plate interaction energy per area [J/m^2], zero for ``h >= H``.

        ``W(h) = (k_B T H / s^3) [ (4/5) ((H/h)^(5/4) - 1) + (4/7) ((h/H)^(7/4) - 1) ]``.
        """
        x = np.minimum(_checks.gap(h) / self.onset_gap, 1.0)
        return self.pressure_scale * self.onset_gap * (0.8 * (x**-1.25 - 1.0) + (4.0 / 7.0) * (x**1.75 - 1.0))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``2 pi R W(gap)``."""
        return 2.0 * math.pi * _checks.positive("radius", radius, "m") * self.energy_per_area(gap)

    def to_dict(self) -> dict:
        return {"law": self.name, "grafting_spacing": self.grafting_spacing, "thickness": self.thickness,
                "temperature": self.temperature, "brushes": self.brushes}


#: The short-range laws, registered with the DLVO laws in :data:`.surface_forces.SURFACE_FORCES`.
SHORT_RANGE_FORCES = (Hydration, Solvation, PolymerBrush)
