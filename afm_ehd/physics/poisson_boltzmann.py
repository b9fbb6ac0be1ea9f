"""Exact (nonlinear) Poisson-Boltzmann double-layer pressure between two plates, z:z electrolyte.

The weak-overlap law (:class:`~afm_ehd.physics.surface_forces.DoubleLayer`)
is exact only for gaps of many Debye lengths. :class:`PoissonBoltzmann` solves
the one-dimensional Poisson-Boltzmann equation between the two surfaces at
every gap, with constant-potential, constant-charge or charge-regulating
surfaces, identical or not, and gives

* ``pressure(h)`` -- the disjoining pressure ``Pi = k_B T (n+ + n- - 2 c0) - eps E^2 / 2``
  (the same anywhere in the gap) [Pa], positive repulsive;
* ``dpressure_dgap(h)`` [Pa/m];
* ``energy_per_area(h)`` -- the plate-plate free energy ``W(h) = int_h^inf Pi dh'``
  [J/m^2], and from it ``derjaguin_force(gap, radius) = 2 pi R W(gap)`` [N].

Accuracy: the reduced pressure and energy are tabulated once per law object
as piecewise Chebyshev series in ``ln h`` (``afm_ehd/physics/_pb_numerics.py``),
from an elliptic-integral solution for identical surfaces or, for different
ones, the first integral in the phase plane (Carlson's ``R_F``; Chebyshev
collocation of the boundary-value problem where that finds no solution); panels are
refined until the series' trailing coefficients are below ``1e-10`` of the
function. Beyond 20-36 Debye lengths (where its relative error is below
1e-10) the weak-overlap form is used; below ``1e-4`` Debye lengths each gap is
solved directly. See ``docs/poisson_boltzmann.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import _checks
from . import _pb_numerics as _pb
from ._pb_law_base import TABLE_TOLERANCE, TabulatedPBLaw
from .constants import (AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, ROOM_TEMPERATURE, VACUUM_PERMITTIVITY,
                        WATER_PERMITTIVITY)
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible

__all__ = ["PoissonBoltzmann", "TABLE_TOLERANCE"]


@dataclass(frozen=True)
class PoissonBoltzmann(TabulatedPBLaw, SurfaceForceLaw):
    """Nonlinear Poisson-Boltzmann double-layer pressure of two plates in a z:z electrolyte.

    Each surface is given by the potential it has alone in the electrolyte
    (its diffuse-layer potential at infinite separation) or by its charge
    density there (the two are tied by Gouy-Chapman,
    ``sigma = sqrt(8 c0 eps k_B T) sinh(z e psi / 2 k_B T)``), and by a
    regulation parameter ``p`` in [0, 1] (Trefalt, Behrens and Borkovec's
    linearised charge regulation): on approach the charge follows
    ``sigma = sigma_inf - C_in (psi - psi_inf)`` with the inner capacitance
    ``C_in = C_dl (1 - p) / p``, ``C_dl = eps kappa cosh(z e psi_inf / 2 k_B T)``
    the diffuse-layer capacitance. ``p = 0`` is constant potential (CP),
    ``p = 1`` constant charge (CC); between them the surfaces regulate (CR).
    At a given gap, CC >= CR >= CP for identical surfaces.

    Parameters
    ----------
    potential : float or (float, float), optional
        Isolated-surface (diffuse-layer) potentials [V] of probe and wall; one value: both.
    surface_charge : float or (float, float), optional
        Isolated-surface charge densities [C/m^2] instead of ``potential`` (exactly one of the two).
    regulation : float or (float, float)
        Regulation parameter(s) ``p`` in [0, 1]; default 0 (constant potential).
    concentration : float, optional
        Concentration of the z:z salt [mol/L], > 0 (each ion's number density ``c0 = 1000 N_A c``).
    debye_length : float, optional
        Debye length [m], > 0, instead of ``concentration`` (exactly one of the two).
    valence : int
        ``z`` of the symmetric z:z electrolyte, 1 to 4 (default 1).
    temperature : float
        Absolute temperature [K], default 298.15.
    relative_permittivity : float
        Of the liquid [-], default 78.5.

    Notes
    -----
    ``lambda_D = sqrt(eps_r eps_0 k_B T / (2 z^2 e^2 c0))``. The pressure
    scale is ``2 c0 k_B T``; at large gaps the law tends to the weak-overlap
    ``64 c0 k_B T tanh(z e psi1 / 4 k_B T) tanh(z e psi2 / 4 k_B T) exp(-h / lambda_D)``.
    """

    potential: float | tuple | None = None
    surface_charge: float | tuple | None = None
    regulation: float | tuple = 0.0
    concentration: float | None = None
    debye_length: float | None = None
    valence: int = 1
    temperature: float = ROOM_TEMPERATURE
    relative_permittivity: float = WATER_PERMITTIVITY
    name: ClassVar[str] = "poisson_boltzmann"
    _given: tuple = field(init=False, repr=False, compare=False, default=("potential", "concentration"))

    def __post_init__(self):
        z = self.valence
        if isinstance(z, (bool, np.bool_)) or not isinstance(z, (int, np.integer)) or not 1 <= int(z) <= 4:
            raise ValueError(f"valence must be an integer 1 to 4 (the z of a z:z electrolyte), got {_checks.shown(z)}")
        object.__setattr__(self, "valence", int(z))
        T, eps = self._check_surroundings("PoissonBoltzmann")
        if (self.concentration is None) == (self.debye_length is None):
            raise ValueError("PoissonBoltzmann needs exactly one of concentration [mol/L] or debye_length [m], got "
                             f"concentration={_checks.shown(self.concentration)}, "
                             f"debye_length={_checks.shown(self.debye_length)}")
        kT = BOLTZMANN * T
        ze = z * ELEMENTARY_CHARGE
        if self.concentration is not None:
            c = _checks.positive("concentration", self.concentration, "mol/L")
            warn_if_implausible("PoissonBoltzmann", "concentration", c)
            n0 = 1000.0 * AVOGADRO * c
            lam = math.sqrt(eps * VACUUM_PERMITTIVITY * kT / (2.0 * ze * ze * n0))
            object.__setattr__(self, "concentration", c)
            object.__setattr__(self, "debye_length", lam)
            screening = "concentration"
        else:
            lam = _checks.positive("debye_length", self.debye_length, "m")
            warn_if_implausible("PoissonBoltzmann", "debye_length", lam)
            n0 = eps * VACUUM_PERMITTIVITY * kT / (2.0 * ze * ze * lam * lam)
            object.__setattr__(self, "debye_length", lam)
            object.__setattr__(self, "concentration", n0 / (1000.0 * AVOGADRO))
            screening = "debye_length"
        if not (math.isfinite(n0) and n0 > 0.0 and 1e-12 < lam < 1e-2):
            raise ValueError(f"concentration = {_checks.shown(self.concentration)} mol/L (Debye length "
                             f"{_checks.shown(lam)} m) is outside what the law can represent; use Debye lengths "
                             "between 1e-12 and 1e-2 m")
        # reduced units: y = z e psi / kT, s = z e lambda sigma / (eps kT)
        charge_unit = eps * VACUUM_PERMITTIVITY * kT / (ze * lam)  # sigma for s = 1 [C/m^2]
        pot, y, given = self._isolated_surfaces("PoissonBoltzmann", ze, kT, charge_unit,
                                                lambda s: 2.0 * math.asinh(0.5 * s))
        if max(abs(v) for v in y) > 40.0:
            raise ValueError(f"{given} = {_checks.shown(getattr(self, given) if given == 'surface_charge' else pot)} "
                             f"gives a reduced potential z e psi / k_B T of {max(abs(v) for v in y):.4g}, beyond 40 "
                             f"(|psi| < {40 * kT / ze:.3g} V): outside the Poisson-Boltzmann model (ion sizes matter)")
        object.__setattr__(self, "potential", pot)
        if given == "potential":
            object.__setattr__(self, "surface_charge",
                               tuple(charge_unit * 2.0 * math.sinh(0.5 * v) for v in y))
        object.__setattr__(self, "_given", (given, screening))
        object.__setattr__(self, "_y", y)
        object.__setattr__(self, "_scale", 2.0 * n0 * kT)   # Pa per reduced pressure unit
        object.__setattr__(self, "_table", None)
        object.__setattr__(self, "_different", None)

    # -- derived quantities -------------------------------------------------------------------------------
    @property
    def number_density(self) -> float:
        """Bulk number density of each ion species [1/m^3]."""
        return 1000.0 * AVOGADRO * self.concentration

    @property
    def pressure_scale(self) -> float:
        """``2 c0 k_B T`` [Pa], the osmotic pressure of the bulk electrolyte."""
        return self._scale

    @property
    def reduced_potentials(self) -> tuple:
        """``z e psi / k_B T`` of probe and wall (isolated) [-]."""
        return self._y

    @property
    def symmetric(self) -> bool:
        """Identical surfaces (same potential and regulation): solved by elliptic integrals."""
        return self._y[0] == self._y[1] and self.regulation[0] == self.regulation[1]

    @property
    def contact_pressure(self) -> float:
        """Weak-overlap prefactor ``64 c0 k_B T tanh tanh`` [Pa] (the far-field amplitude)."""
        return self._scale * 32.0 * math.tanh(0.25 * self._y[0]) * math.tanh(0.25 * self._y[1])

    def reusing(self, previous: "PoissonBoltzmann") -> "PoissonBoltzmann":
        """This law, sharing what ``previous`` solved if the two pose the same reduced problem; returns ``self``.

        The reduced pressure and energy depend only on the reduced potentials and the regulation parameters:
        two laws that share them (whatever their Debye lengths, temperatures or valences) share the table
        and the solver, so this law solves nothing that ``previous`` has solved (the table is extended below
        its smallest gap as either law asks). Two different surfaces otherwise: each gap's solve starts from
        ``previous``'s solution at the nearest gap it solved (a few secant steps instead of the sampled
        brackets; gaps this does not solve are solved the cold way, and every solution passes the same test).
        If this law has solved anything already, nothing changes. Results are those this law would give alone,
        to the table's accuracy. A fit model passes the law of a previous evaluation: a change of ``A``, of
        the offset or, with potentials given, of the Debye length then solves nothing, and a small change of
        the potentials or regulation parameters little.
        """
        if not isinstance(previous, PoissonBoltzmann):
            raise TypeError(f"previous must be a PoissonBoltzmann law, got {type(previous).__name__}")
        if previous is self or self._table is not None or self._different is not None:
            return self
        if previous._y == self._y and previous.regulation == self.regulation:
            object.__setattr__(self, "_table", previous._table)
            object.__setattr__(self, "_different", previous._different)
        elif not self.symmetric and previous._different is not None and self._y != (0.0, 0.0):
            # a nearby problem: each gap's solve starts from previous's solution there (a warm start)
            object.__setattr__(self, "_different", _pb.DifferentSurfaces(
                (self._y[0], self.regulation[0]), (self._y[1], self.regulation[1]), start=previous._different))
        return self

    # -- the reduced solvers -------------------------------------------------------------------------------
    def _solve(self, d):
        d = np.asarray(d, dtype=float)
        if self._y == (0.0, 0.0):  # two uncharged surfaces at zero potential: no double layer at all
            return np.zeros_like(d), np.zeros_like(d)
        if self.symmetric:
            P = _pb.symmetric_pressure(d, self._y[0], self.regulation[0])[0]
            return P, np.zeros_like(P)
        try:
            solver = self._different
            if solver is None:  # one per law: its samples serve the table's build and every direct solve
                solver = _pb.DifferentSurfaces((self._y[0], self.regulation[0]), (self._y[1], self.regulation[1]))
                object.__setattr__(self, "_different", solver)
            return solver(d)
        except ArithmeticError as exc:
            # a ValueError, as for parameters refused on construction (a fit penalises the region and moves on)
            raise ValueError(
                f"PoissonBoltzmann with potential = {_checks.shown(self.potential)} V (z e psi / k_B T = "
                f"{self._y[0]:.4g}, {self._y[1]:.4g}) and regulation = {_checks.shown(self.regulation)}: the "
                f"boundary-value problem between the two different surfaces could not be solved ({exc}); it is "
                "resolved for reduced potentials up to ~12 of opposite sign at gaps above 1e-4 Debye lengths") from exc

    def to_dict(self) -> dict:
        charge, screening = self._given
        return {"law": self.name, charge: list(getattr(self, charge)), "regulation": list(self.regulation),
                screening: getattr(self, screening), "valence": self.valence, "temperature": self.temperature,
                "relative_permittivity": self.relative_permittivity}
