"""Exact (nonlinear) Poisson-Boltzmann double-layer pressure between two plates in any electrolyte.

:class:`PoissonBoltzmannElectrolyte` is the law of
:class:`~afm_ehd.physics.poisson_boltzmann.PoissonBoltzmann` for an
asymmetric salt (2:1, 1:2, 3:1, ...) or a mixture of ions given as
(valence, concentration) pairs: the same boundary conditions (constant
potential, constant charge, Trefalt-Behrens-Borkovec charge regulation;
identical or different surfaces), the same outputs

* ``pressure(h)`` -- ``Pi = k_B T sum_i (n_i(x) - n_i) - eps E^2 / 2`` [Pa], positive repulsive;
* ``dpressure_dgap(h)`` [Pa/m];
* ``energy_per_area(h)`` -- ``W(h) = int_h^inf Pi dh'`` [J/m^2], and ``derjaguin_force(gap, radius) = 2 pi R W(gap)`` [N].

Numerics (``afm_ehd/physics/_pb_asymmetric.py``): identical surfaces by the
first integral ``G(y) - y'^2/2 = P`` and composite Gauss-Legendre quadrature
of the half-gap (one scalar root per gap, ~1e-15); different surfaces by
Chebyshev collocation. Both are tabulated as in the z:z law (piecewise
Chebyshev series in ``ln h``, tolerance ``1e-10``) with the weak-overlap tail
``2 eps kappa^2 (k_B T / e)^2 Y1 Y2 exp(-kappa h)`` (``Y`` the surfaces'
effective potentials). See ``docs/poisson_boltzmann.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from . import _checks
from . import _pb_asymmetric as _pba
from . import _pb_numerics as _pb
from .constants import (AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, ROOM_TEMPERATURE, VACUUM_PERMITTIVITY,
                        WATER_PERMITTIVITY)
from ._pb_law_base import TabulatedPBLaw
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible

__all__ = ["PoissonBoltzmannElectrolyte"]

#: Electroneutrality asked of the ions: |sum z c| <= this times sum |z| c.
_NEUTRAL = 1e-9


def _ions(value):
    """``value`` as a tuple of (int valence, float concentration [mol/L]) pairs, checked."""
    try:
        pairs = [tuple(p) for p in value]
    except TypeError:
        raise ValueError(f"ions must be a sequence of (valence, concentration [mol/L]) pairs, got "
                         f"{_checks.shown(value)}") from None
    if not pairs:
        raise ValueError("ions must hold at least one cation and one anion, got none")
    out = []
    for i, p in enumerate(pairs):
        if len(p) != 2:
            raise ValueError(f"ions[{i}] must be a (valence, concentration [mol/L]) pair, got {_checks.shown(p)}")
        z, c = p
        if isinstance(z, (bool, np.bool_)) or not isinstance(z, (int, np.integer)) or not 1 <= abs(int(z)) <= 4:
            raise ValueError(f"ions[{i}] valence must be a nonzero integer from -4 to 4, got {_checks.shown(z)}")
        c = _checks.positive(f"ions[{i}] concentration", c, "mol/L")
        warn_if_implausible("PoissonBoltzmannElectrolyte", "concentration", c)
        out.append((int(z), c))
    if not any(z > 0 for z, _ in out) or not any(z < 0 for z, _ in out):
        raise ValueError(f"ions must hold at least one cation and one anion, got valences {[z for z, _ in out]}")
    net = sum(z * c for z, c in out)
    if abs(net) > _NEUTRAL * sum(abs(z) * c for z, c in out):
        raise ValueError(f"ions = {_checks.shown(tuple(out))} are not electroneutral: sum of valence x concentration "
                         f"= {net:.6g} mol/L, must be 0 (to 1e-9 relative)")
    return tuple(out)


class _ZZ:
    """Different surfaces in a z:z salt: :class:`._pb_numerics.DifferentSurfaces` in its units (``z y``, ``z^2 P``)."""

    def __init__(self, z, surface1, surface2):
        self.z = z
        self._solver = _pb.DifferentSurfaces((z * surface1[0], surface1[1]), (z * surface2[0], surface2[1]))

    def __call__(self, d):
        P, err = self._solver(d)
        return P / self.z ** 2, err / self.z ** 2


@dataclass(frozen=True)
class PoissonBoltzmannElectrolyte(TabulatedPBLaw, SurfaceForceLaw):
    """Nonlinear Poisson-Boltzmann double-layer pressure of two plates in any electrolyte (mixture of ions).

    As :class:`~afm_ehd.physics.poisson_boltzmann.PoissonBoltzmann`, for ions
    of any valences: each surface is given by its isolated diffuse-layer
    potential or charge (tied by Grahame's relation
    ``sigma^2 = 2 eps k_B T sum_i n_i (exp(-z_i e psi / k_B T) - 1)``) and a
    regulation parameter ``p`` in [0, 1] (0: constant potential, 1: constant
    charge): on approach ``sigma = sigma_inf - C_in (psi - psi_inf)``,
    ``C_in = C_dl (1 - p) / p`` with ``C_dl = d sigma_inf / d psi_inf`` the
    isolated diffuse-layer capacitance. The sign of the potential matters
    (a 2:1 salt screens a negative surface by its divalent cations).

    Parameters
    ----------
    ions : sequence of (int, float)
        ``(valence, concentration [mol/L])`` of every ion species, electroneutral
        (``sum z_i c_i = 0``); valences -4 to 4. E.g. 1 mM CaCl2: ``((2, 1e-3), (-1, 2e-3))``;
        see :meth:`salt`.
    potential : float or (float, float), optional
        Isolated-surface (diffuse-layer) potentials [V] of probe and wall; one value: both.
    surface_charge : float or (float, float), optional
        Isolated-surface charge densities [C/m^2] instead of ``potential`` (exactly one of the two).
    regulation : float or (float, float)
        Regulation parameter(s) ``p`` in [0, 1]; default 0 (constant potential).
    temperature : float
        Absolute temperature [K], default 298.15.
    relative_permittivity : float
        Of the liquid [-], default 78.5.

    Notes
    -----
    ``lambda_D = sqrt(eps_r eps_0 k_B T / (e^2 sum_i z_i^2 n_i))`` (``n_i = 1000 N_A c_i``: the
    ionic strength's Debye length); the pressure scale is ``k_B T sum_i z_i^2 n_i``.
    At large gaps the law tends to ``2 eps kappa^2 (k_B T/e)^2 Y1 Y2 exp(-h / lambda_D)``
    with the effective potentials ``Y`` of the isolated surfaces' far fields
    (:attr:`effective_potentials`).
    """

    ions: tuple | None = None
    potential: float | tuple | None = None
    surface_charge: float | tuple | None = None
    regulation: float | tuple = 0.0
    temperature: float = ROOM_TEMPERATURE
    relative_permittivity: float = WATER_PERMITTIVITY
    name: ClassVar[str] = "poisson_boltzmann_electrolyte"
    _given: str = field(init=False, repr=False, compare=False, default="potential")

    @classmethod
    def salt(cls, valences, concentration, **kwargs):
        """The law for a single salt ``z+:z-`` at ``concentration`` [mol/L] (of the salt's formula unit).

        ``valences = (2, 1)`` is a 2:1 salt (CaCl2: Ca2+ at c, Cl- at 2c), ``(1, 2)`` a 1:2 salt (Na2SO4).
        """
        try:
            zp, zm = (int(v) for v in valences)
        except (TypeError, ValueError):
            raise ValueError(f"valences must be a (cation, anion) pair of positive integers such as (2, 1), got "
                             f"{_checks.shown(valences)}") from None
        if not (1 <= zp <= 4 and 1 <= abs(zm) <= 4):
            raise ValueError(f"valences must be a (cation, anion) pair of integers 1 to 4, got {_checks.shown(valences)}")
        zm = abs(zm)
        c = _checks.positive("concentration", concentration, "mol/L")
        k = math.gcd(zp, zm)
        return cls(ions=((zp, c * zm / k), (-zm, c * zp / k)), **kwargs)

    @classmethod
    def from_sites(cls, sites, ions, temperature=ROOM_TEMPERATURE, relative_permittivity=WATER_PERMITTIVITY):
        """The law of surfaces with ionisable sites, linearised about their isolated states.

        ``sites``: a :class:`~afm_ehd.physics.surface_sites.SurfaceSites` for both surfaces or a (probe, wall)
        pair. Each isolated potential is where the sites' charge equals the diffuse layer's; the regulation
        parameter is Trefalt, Behrens and Borkovec's ``p = C_dl / (C_dl + C_in)`` with ``C_in = -d sigma /
        d psi`` of the sites there (the constant regulation approximation of the site model).
        """
        pair = tuple(sites) if isinstance(sites, (tuple, list)) else (sites, sites)
        if len(pair) != 2:
            raise ValueError(f"sites must be one SurfaceSites or a (probe, wall) pair, got {_checks.shown(sites)}")
        probe = cls(ions=ions, potential=0.0, temperature=temperature, relative_permittivity=relative_permittivity)
        kT = BOLTZMANN * probe.temperature
        charge_unit = probe.relative_permittivity * VACUUM_PERMITTIVITY * kT / (ELEMENTARY_CHARGE * probe._lam)
        e = probe._e

        def diffuse(psi):
            return charge_unit * float(e.charge(ELEMENTARY_CHARGE * psi / kT))
        # beyond |z_max e psi / kT| = 40 the law refuses the state anyway
        bound = 40.0 * kT / (ELEMENTARY_CHARGE * e.zmax)
        pots, regs = [], []
        for site in pair:
            psi, _ = site.isolated_state(diffuse, probe.temperature, bound)
            c_dl = charge_unit * e.capacitance(ELEMENTARY_CHARGE * psi / kT) * ELEMENTARY_CHARGE / kT
            c_in = site.inner_capacitance(psi, probe.temperature)
            pots.append(psi)
            regs.append(c_dl / (c_dl + c_in))
        return cls(ions=ions, potential=tuple(pots), regulation=tuple(regs), temperature=probe.temperature,
                   relative_permittivity=probe.relative_permittivity)

    def __post_init__(self):
        if self.ions is None:
            raise ValueError("PoissonBoltzmannElectrolyte needs ions: (valence, concentration [mol/L]) pairs")
        ions = _ions(self.ions)
        object.__setattr__(self, "ions", ions)
        T, eps = self._check_surroundings("PoissonBoltzmannElectrolyte")
        kT = BOLTZMANN * T
        e0 = ELEMENTARY_CHARGE
        z = np.array([zi for zi, _ in ions], dtype=float)
        n = np.array([1000.0 * AVOGADRO * c for _, c in ions])
        strength = float(np.sum(z * z * n))          # sum z_i^2 n_i = 2 I [1/m^3]
        lam = math.sqrt(eps * VACUUM_PERMITTIVITY * kT / (e0 * e0 * strength))
        if not (math.isfinite(lam) and 1e-12 < lam < 1e-2):
            raise ValueError(f"ions = {_checks.shown(ions)} give a Debye length of {_checks.shown(lam)} m, outside "
                             "what the law can represent (1e-12 to 1e-2 m)")
        electrolyte = _pba.Electrolyte(z, n)
        charge_unit = eps * VACUUM_PERMITTIVITY * kT / (e0 * lam)  # sigma for s = 1 [C/m^2]
        pot, y, given = self._isolated_surfaces("PoissonBoltzmannElectrolyte", e0, kT, charge_unit,
                                                electrolyte.potential)
        zmax = electrolyte.zmax
        worst = max(abs(v) for v in y) * zmax
        if worst > 40.0:
            raise ValueError(f"{given} = {_checks.shown(getattr(self, given) if given == 'surface_charge' else pot)} "
                             f"gives a reduced potential z_max e psi / k_B T of {worst:.4g}, beyond 40 "
                             f"(|psi| < {40 * kT / (zmax * e0):.3g} V): outside the Poisson-Boltzmann model "
                             "(ion sizes matter)")
        object.__setattr__(self, "potential", pot)
        if given == "potential":
            object.__setattr__(self, "surface_charge",
                               tuple(charge_unit * float(electrolyte.charge(v)) for v in y))
        object.__setattr__(self, "_given", given)
        object.__setattr__(self, "_y", y)
        object.__setattr__(self, "_e", electrolyte)
        object.__setattr__(self, "_lam", lam)
        object.__setattr__(self, "_strength", strength)
        object.__setattr__(self, "_scale", kT * strength)   # Pa per reduced pressure unit
        object.__setattr__(self, "_Y", tuple(electrolyte.effective_potential(v) for v in y))
        object.__setattr__(self, "_table", None)
        object.__setattr__(self, "_solver", None)

    # -- derived quantities -------------------------------------------------------------------------------
    @property
    def debye_length(self) -> float:
        """``sqrt(eps k_B T / (e^2 sum z_i^2 n_i))`` [m], the ionic strength's Debye length."""
        return self._lam

    @property
    def ionic_strength(self) -> float:
        """``I = (1/2) sum z_i^2 c_i`` [mol/L]."""
        return 0.5 * sum(z * z * c for z, c in self.ions)

    @property
    def pressure_scale(self) -> float:
        """``k_B T sum z_i^2 n_i`` [Pa] (for a z:z salt ``2 z^2 c0 k_B T``)."""
        return self._scale

    @property
    def reduced_potentials(self) -> tuple:
        """``e psi / k_B T`` of probe and wall (isolated) [-]."""
        return self._y

    @property
    def effective_potentials(self) -> tuple:
        """Far-field potentials [V] of the isolated surfaces: ``psi(x) ~ Y exp(-x / lambda_D)`` far out.

        For a z:z salt ``(4 k_B T / z e) tanh(z e psi / 4 k_B T)``.
        """
        kT_e = BOLTZMANN * self.temperature / ELEMENTARY_CHARGE
        return tuple(v * kT_e for v in self._Y)

    @property
    def symmetric(self) -> bool:
        """Identical surfaces (same potential and regulation): solved by quadrature of the first integral."""
        return self._y[0] == self._y[1] and self.regulation[0] == self.regulation[1]

    @property
    def contact_pressure(self) -> float:
        """Weak-overlap prefactor ``2 k_B T sum z_i^2 n_i Y1 Y2`` (reduced Y) [Pa] (the far-field amplitude)."""
        return self._scale * 2.0 * self._Y[0] * self._Y[1]

    @property
    def reduced_problem(self) -> tuple:
        """What the reduced pressure and energy depend on: the ions' weights ``n_i / sum z_j^2 n_j`` with their
        valences, the reduced potentials and the regulation parameters (not the concentrations' common scale,
        the temperature or the permittivity, which enter only through the Debye length and pressure scale).
        The weights to 12 digits: scaled concentrations give them to rounding only (a change of the reduced
        pressure ~1e-16)."""
        return (tuple(self._e.z), tuple(float(f"{v:.12g}") for v in self._e.w), self._y, self.regulation)

    def reusing(self, previous: "PoissonBoltzmannElectrolyte") -> "PoissonBoltzmannElectrolyte":
        """This law, sharing the table and solver of ``previous`` if the two pose the same
        :attr:`reduced_problem`; returns ``self``.

        A fit model passes the law of a previous evaluation: a change of ``A``, of the offset or, with
        potentials given, of the Debye length (the concentrations scaled together) then solves nothing.
        If this law has solved anything already, or the problems differ, nothing changes.
        """
        if not isinstance(previous, PoissonBoltzmannElectrolyte):
            raise TypeError(f"previous must be a PoissonBoltzmannElectrolyte law, got {type(previous).__name__}")
        if previous is self or self._table is not None or self._solver is not None:
            return self
        if previous.reduced_problem == self.reduced_problem:
            object.__setattr__(self, "_table", previous._table)
            object.__setattr__(self, "_solver", previous._solver)
        return self

    # -- the reduced solvers -------------------------------------------------------------------------------
    def _solve(self, d):
        d = np.asarray(d, dtype=float)
        if self._y == (0.0, 0.0):
            return np.zeros_like(d), np.zeros_like(d)
        solver = self._solver
        if solver is None:
            if self.symmetric:
                solver = _pba.IdenticalPlates(self._e, self._y[0], self.regulation[0])
            elif len({abs(z) for z, _ in self.ions}) == 1:  # a z:z salt: the z:z law's first integral, its units
                solver = _ZZ(int(self._e.zmax), (self._y[0], self.regulation[0]), (self._y[1], self.regulation[1]))
            else:
                solver = _pba.DifferentPlates(self._e, (self._y[0], self.regulation[0]),
                                              (self._y[1], self.regulation[1]))
            object.__setattr__(self, "_solver", solver)
        try:
            return solver(d)
        except ArithmeticError as exc:
            raise ValueError(
                f"PoissonBoltzmannElectrolyte with potential = {_checks.shown(self.potential)} V (e psi / k_B T = "
                f"{self._y[0]:.4g}, {self._y[1]:.4g}) and regulation = {_checks.shown(self.regulation)}: the "
                f"boundary-value problem between the two different surfaces could not be solved ({exc})") from exc

    def _table_far(self):
        Y1, Y2 = self._Y
        ratio = 2.0 if Y1 == 0.0 or Y2 == 0.0 else abs(Y1 / Y2) + abs(Y2 / Y1)
        # an asymmetric salt's next far-field term is resonant, ~ m3 Y d e^-d relative (m3 = sum w z^3):
        # taken at d ~ 30, where the tail starts
        ratio += 30.0 * abs(float(np.sum(self._e.w * self._e.z ** 3))) * (abs(Y1) + abs(Y2))
        return (2.0 * Y1 * Y2, ratio)

    def to_dict(self) -> dict:
        charge = self._given
        return {"law": self.name, "ions": [list(p) for p in self.ions], charge: list(getattr(self, charge)),
                "regulation": list(self.regulation), "temperature": self.temperature,
                "relative_permittivity": self.relative_permittivity}
