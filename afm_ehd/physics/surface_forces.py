"""Surface (DLVO) pressures between the probe and the wall.

Each law is a frozen dataclass with

* ``pressure(h)`` -- the disjoining pressure [Pa] at local gap ``h`` [m],
  positive when it pushes the surfaces apart (repulsive);
* ``dpressure_dgap(h)`` -- its derivative with respect to the gap [Pa/m],
  which Newton iterations and linearisations need;
* ``derjaguin_force(gap, radius)`` -- the force [N] on a rigid paraboloid of
  radius ``radius`` at apex gap ``gap`` above a rigid plane,
  ``F = 2 pi R int_gap^inf p(h) dh``. For the parabolic gap
  ``h = gap + r^2 / 2R`` this is exact, which makes it a closed form the
  solvers can be checked against.

Most laws also have ``pressure_unchecked``, ``dpressure_dgap_unchecked`` and
(if they have a Derjaguin force) ``derjaguin_force_unchecked``: the same
formulas without the input checks, for the solvers' inner loops, where the
checks cost a fifth of a run. They take float arrays (or numpy floats) of
finite gaps > 0 and a radius > 0 and do not check them; the public methods
check and then call them, so both give bitwise the same values. Each law
lists its fast paths in ``unchecked_methods``; a law without one is used
through its checked methods (:func:`unchecked`).

Every law derives from :class:`~.surface_law.SurfaceForceLaw`, which gives the
answers the solvers and :meth:`Scene.describe` ask for (``gap_scales``,
``is_oscillating``, ``envelope``, ``characteristic_length``,
``pressure_group``, ``unchecked_methods``) with documented defaults, so no
caller tests whether a law has an attribute.

The laws are pure functions of the local gap and know nothing of the rest of
the package. Short-range laws (hydration, oscillatory solvation, polymer
brushes) live in :mod:`.short_range`, the exact Poisson-Boltzmann double layer in
:mod:`.poisson_boltzmann`, retarded van der Waals in :mod:`.van_der_waals`. Laws are registered by name in :data:`SURFACE_FORCES` so scenes
can be written to and read from files.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import _checks
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible
from .constants import (AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, ROOM_TEMPERATURE, VACUUM_PERMITTIVITY,
                        WATER_PERMITTIVITY)
from .short_range import SHORT_RANGE_FORCES
from .poisson_boltzmann import PoissonBoltzmann
from .poisson_boltzmann_electrolyte import PoissonBoltzmannElectrolyte
from .van_der_waals import RetardedVanDerWaals

__all__ = [
    "VanDerWaals",
    "DoubleLayer",
    "DoubleLayerSmallGap",
    "SURFACE_FORCES",
    "PoissonBoltzmann",
    "PoissonBoltzmannElectrolyte",
    "RetardedVanDerWaals",
    "debye_length",
    "surface_force_from_dict",
    "unchecked",
]


_gap = _checks.gap  # shared with the short-range laws (.short_range)


def _radius(radius) -> float:
    return _checks.positive("radius", radius, "m")


#: ``eps_0 k_B / (2 e^2 * 1000 N_A)`` [F K / (m mol/L)... ]: lambda_D^2 = this * eps_r T / c.
_DEBYE_COEFFICIENT = VACUUM_PERMITTIVITY * BOLTZMANN / (2.0 * ELEMENTARY_CHARGE**2 * 1000.0 * AVOGADRO)


def debye_length(concentration, temperature=ROOM_TEMPERATURE, relative_permittivity=WATER_PERMITTIVITY) -> float:
    """Debye screening length of a symmetric 1:1 electrolyte [m].

    ``lambda_D = sqrt(eps_r eps_0 k_B T / (2 e^2 c0))`` with the ion number
    density ``c0 = 1000 N_A c`` [1/m^3] for a molar concentration ``c``
    [mol/L]. At 298.15 K and eps_r = 78.5, 1 mM gives 9.6 nm.

    Parameters
    ----------
    concentration : float
        Salt concentration [mol/L], > 0.
    temperature : float
        Absolute temperature [K], > 0.
    relative_permittivity : float
        Relative permittivity of the liquid [-], > 0.
    """
    c = _checks.positive("concentration", concentration, "mol/L")
    T = _checks.positive("temperature", temperature, "K")
    eps = _checks.positive("relative_permittivity", relative_permittivity)
    # each factor under its own square root: no intermediate over- or underflows
    lam = math.sqrt(_DEBYE_COEFFICIENT) * math.sqrt(eps) * math.sqrt(T) / math.sqrt(c)
    if not (0.0 < lam < math.inf):
        raise ValueError(f"concentration = {_checks.shown(c)} mol/L, temperature = {_checks.shown(T)} K and relative_permittivity = {_checks.shown(eps)} "
                         f"give a Debye length of {_checks.shown(lam)} m, outside double precision; use physical values "
                         "(Debye lengths between about 1e-10 and 1e-3 m)")
    return lam


@dataclass(frozen=True)
class VanDerWaals(SurfaceForceLaw):
    """Non-retarded van der Waals pressure ``p = -A / (6 pi h^3)``.

    Parameters
    ----------
    hamaker : float
        Hamaker constant of the sphere-fluid-wall system [J]. Positive means
        attraction (the usual case); a negative value (repulsive van der
        Waals across an asymmetric medium) is allowed.
    """

    hamaker: float
    name: ClassVar[str] = "van_der_waals"
    pressure_group: ClassVar[tuple] = ("script-H", "|vdW pressure|")
    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap", "derjaguin_force"})

    def __post_init__(self):
        object.__setattr__(self, "hamaker", _checks.real_number("hamaker", self.hamaker))
        warn_if_implausible("VanDerWaals", "hamaker", self.hamaker)

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0)."""
        return self.pressure_unchecked(_gap(h))

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]."""
        return self.dpressure_dgap_unchecked(_gap(h))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``-A R / (6 gap^2)``."""
        return self.derjaguin_force_unchecked(_gap(gap), _radius(radius))

    # the solvers' inner loops: the same formulas without the input checks (module docstring)
    def pressure_unchecked(self, h):
        return -self.hamaker / (6.0 * math.pi * h**3)

    def dpressure_dgap_unchecked(self, h):
        return self.hamaker / (2.0 * math.pi * h**4)

    def derjaguin_force_unchecked(self, gap, radius):
        return -self.hamaker * radius / (6.0 * gap**2)

    def to_dict(self) -> dict:
        return {"law": self.name, "hamaker": self.hamaker}


@dataclass(frozen=True)
class DoubleLayer(SurfaceForceLaw):
    """Electric double-layer pressure, weak-overlap form (1:1 electrolyte).

    ``p = 64 c0 k_B T tanh(e psi1 / 4 k_B T) tanh(e psi2 / 4 k_B T) exp(-h / lambda_D)``

    with ``c0`` the ion number density [1/m^3] and ``lambda_D`` the Debye
    length. Give either the salt ``concentration`` [mol/L] or the
    ``debye_length`` [m]; the other follows from
    ``lambda_D = sqrt(eps_r eps_0 k_B T / (2 e^2 c0))``, ``c0 = 1000 N_A c``
    (see :func:`debye_length`). The weak-overlap form is used at every gap,
    as in the paper; at gaps below the Debye length it is an extrapolation.
    Potentials beyond about 4 k_B T / e = 0.1 V saturate ``tanh``
    (Gouy-Chapman), so the pressure is no longer linear in the potential.

    Parameters
    ----------
    potential : float or (float, float)
        Surface potentials [V] of the probe and of the wall. A single value
        means both are equal. Opposite signs give attraction.
    concentration : float, optional
        Salt concentration [mol/L], > 0.
    debye_length : float, optional
        Debye length [m], > 0.
    temperature : float
        Absolute temperature [K], default 298.15.
    relative_permittivity : float
        Relative permittivity of the liquid [-], default 78.5 (water, 25 C).
    """

    potential: float | tuple[float, float]
    concentration: float | None = None
    debye_length: float | None = None
    temperature: float = ROOM_TEMPERATURE
    relative_permittivity: float = WATER_PERMITTIVITY
    name: ClassVar[str] = "double_layer"
    pressure_group: ClassVar[tuple] = ("script-R", "|EDL pressure|")
    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap", "derjaguin_force"})
    # which of concentration / debye_length the user gave, so files round-trip exactly
    _given: str = field(init=False, repr=False, compare=False, default="concentration")

    def __post_init__(self):
        pot = self.potential
        if isinstance(pot, np.ndarray) and pot.ndim == 0:
            pot = pot.item()
        if isinstance(pot, (tuple, list, np.ndarray)):
            if len(pot) != 2:
                raise ValueError(f"potential must be one value or a (probe, wall) pair in V, got {_checks.shown(pot)}")
            pot = (_checks.real_number("potential[0] (probe)", pot[0]), _checks.real_number("potential[1] (wall)", pot[1]))
        else:
            v = _checks.real_number("potential", pot)
            pot = (v, v)
        object.__setattr__(self, "potential", pot)
        for v in sorted(set(pot), key=pot.index):
            warn_if_implausible("DoubleLayer", "potential", v)
        T = _checks.positive("temperature", self.temperature, "K")
        warn_if_implausible("DoubleLayer", "temperature", T)
        eps = _checks.positive("relative_permittivity", self.relative_permittivity)
        object.__setattr__(self, "temperature", T)
        object.__setattr__(self, "relative_permittivity", eps)
        if (self.concentration is None) == (self.debye_length is None):
            raise ValueError(
                "DoubleLayer needs exactly one of concentration [mol/L] or debye_length [m], got "
                f"concentration={_checks.shown(self.concentration)}, debye_length={_checks.shown(self.debye_length)}"
            )
        object.__setattr__(self, "_given", "concentration" if self.concentration is not None else "debye_length")
        if self.concentration is not None:
            c = _checks.positive("concentration", self.concentration, "mol/L")
            warn_if_implausible("DoubleLayer", "concentration", c)
            object.__setattr__(self, "concentration", c)
            object.__setattr__(self, "debye_length", debye_length(c, T, eps))
        else:
            lam = _checks.positive("debye_length", self.debye_length, "m")
            warn_if_implausible("DoubleLayer", "debye_length", lam)
            object.__setattr__(self, "debye_length", lam)
            c = (eps * VACUUM_PERMITTIVITY * BOLTZMANN * T / (2.0 * ELEMENTARY_CHARGE**2 * 1000.0 * AVOGADRO)
                 / lam / lam) if lam > 1e-150 else math.inf
            if not (math.isfinite(c) and c > 0):
                raise ValueError(f"debye_length = {_checks.shown(lam)} m implies a salt concentration of {_checks.shown(c)} mol/L; "
                                 "give a Debye length between about 1e-10 and 1e-3 m")
            object.__setattr__(self, "concentration", c)
        p0 = self.contact_pressure
        # kept for the unchecked fast paths (called every Newton iteration); not a field
        object.__setattr__(self, "_p0", p0)
        if not math.isfinite(p0) or not math.isfinite(p0 / self.debye_length):
            raise ValueError(f"concentration = {_checks.shown(self.concentration)} mol/L (Debye length {_checks.shown(self.debye_length)} m) "
                             f"and temperature = {_checks.shown(T)} K give a contact pressure of {_checks.shown(p0)} Pa, beyond double "
                             "precision; use physical values (salt concentrations up to a few mol/L)")

    @property
    def number_density(self) -> float:
        """Ion number density of each species in the bulk [1/m^3]."""
        return 1000.0 * AVOGADRO * self.concentration

    @property
    def contact_pressure(self) -> float:
        """Prefactor ``64 c0 k_B T tanh tanh`` [Pa]: the pressure extrapolated to h = 0."""
        kT = BOLTZMANN * self.temperature
        t1 = math.tanh(ELEMENTARY_CHARGE * self.potential[0] / (4.0 * kT))
        t2 = math.tanh(ELEMENTARY_CHARGE * self.potential[1] / (4.0 * kT))
        return 64.0 * self.number_density * kT * t1 * t2

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0)."""
        return self.pressure_unchecked(_gap(h))

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]."""
        return self.dpressure_dgap_unchecked(_gap(h))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``2 pi R lambda_D p(gap)``."""
        return self.derjaguin_force_unchecked(_gap(gap), _radius(radius))

    def pressure_unchecked(self, h):
        return self._p0 * np.exp(-h / self.debye_length)

    def dpressure_dgap_unchecked(self, h):
        return -self._p0 / self.debye_length * np.exp(-h / self.debye_length)

    def derjaguin_force_unchecked(self, gap, radius):
        return 2.0 * math.pi * radius * self.debye_length * self.pressure_unchecked(gap)

    def to_dict(self) -> dict:
        return {
            "law": self.name,
            "potential": list(self.potential),
            self._given: getattr(self, self._given),
            "temperature": self.temperature,
            "relative_permittivity": self.relative_permittivity,
        }


@dataclass(frozen=True)
class DoubleLayerSmallGap(SurfaceForceLaw):
    """Small-separation (counterion-only) double-layer pressure ``p = 2 sigma k_B T / (e h)``.

    The paper's alternative form (its eq. ``ap_piDL_c``), valid only where the
    gap is much smaller than the Debye length. Not a default anywhere.

    Parameters
    ----------
    surface_charge : float
        Magnitude of the surface charge density [C/m^2], > 0.
    temperature : float
        Absolute temperature [K], default 298.15.
    """

    surface_charge: float
    temperature: float = ROOM_TEMPERATURE
    name: ClassVar[str] = "double_layer_small_gap"
    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap"})  # no Derjaguin force

    def __post_init__(self):
        object.__setattr__(self, "surface_charge", _checks.positive("surface_charge", self.surface_charge, "C/m^2"))
        object.__setattr__(self, "temperature", _checks.positive("temperature", self.temperature, "K"))
        warn_if_implausible("DoubleLayerSmallGap", "surface_charge", self.surface_charge)
        warn_if_implausible("DoubleLayerSmallGap", "temperature", self.temperature)

    @property
    def _coefficient(self) -> float:
        return 2.0 * self.surface_charge * BOLTZMANN * self.temperature / ELEMENTARY_CHARGE

    def pressure(self, h):
        return self.pressure_unchecked(_gap(h))

    def dpressure_dgap(self, h):
        return self.dpressure_dgap_unchecked(_gap(h))

    def pressure_unchecked(self, h):
        return self._coefficient / h

    def dpressure_dgap_unchecked(self, h):
        return -self._coefficient / h**2

    def derjaguin_force(self, gap, radius):
        """Always raises ValueError: the pressure ~ 1/h has no finite Derjaguin integral."""
        raise ValueError("the small-gap double-layer pressure ~ 1/h has no finite Derjaguin integral")

    def to_dict(self) -> dict:
        return {"law": self.name, "surface_charge": self.surface_charge, "temperature": self.temperature}


def unchecked(law, method: str):
    """``law``'s unchecked fast path for ``method`` ("pressure", "dpressure_dgap", "derjaguin_force"),
    or the checked method itself for laws that have none (``law.unchecked_methods`` says which)."""
    return law.fast_path(method) or getattr(law, method)


#: Every surface-force law by its ``name``: the DLVO laws above and the short-range ones of :mod:`.short_range`.
SURFACE_FORCES: dict[str, type] = {
    cls.name: cls for cls in (VanDerWaals, DoubleLayer, DoubleLayerSmallGap) + SHORT_RANGE_FORCES
    + (PoissonBoltzmann, PoissonBoltzmannElectrolyte, RetardedVanDerWaals)
}


def validate_surface_forces(forces, name: str = "surface_forces") -> tuple:
    """Return ``forces`` as a tuple of surface-force laws, one per law type.

    Accepts a single law, a list or a tuple (a generator is consumed).
    Raises TypeError for anything that is not a law, and ValueError for two
    laws of the same type (their components would share one name): combine
    them into one law instead (e.g. add the Hamaker constants).
    """
    if forces is None:
        raise TypeError(f"{name} must be a sequence of surface-force laws (use () for none), got None")
    if isinstance(forces, (str, bytes, dict)):
        raise TypeError(f"{name} must be a sequence of surface-force laws (use () for none), got "
                        f"{type(forces).__name__} {_checks.shown(forces)}")
    if isinstance(forces, tuple(SURFACE_FORCES.values())):
        forces = (forces,)
    try:
        forces = tuple(forces)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of surface-force laws, got {type(forces).__name__} {_checks.shown(forces)}") from None
    seen = set()
    for i, f in enumerate(forces):
        if not isinstance(f, tuple(SURFACE_FORCES.values())):
            raise TypeError(f"{name}[{i}] must be a surface-force law ({', '.join(sorted(SURFACE_FORCES))}), "
                            f"got {type(f).__name__} {_checks.shown(f)}")
        if f.name in seen:
            raise ValueError(f"{name} holds two {f.name} laws ({name}[{i}] = {_checks.shown(f)}); combine them into one")
        seen.add(f.name)
    return forces


def surface_force_from_dict(data: dict):
    """Rebuild a surface-force law from :meth:`to_dict` output."""
    data = dict(data)
    for key in ("potential", "surface_charge", "regulation", "ions"):
        if isinstance(data.get(key), list):
            data[key] = tuple(data[key])
    return _checks.from_registry(SURFACE_FORCES, "law", data, "surface force law")
