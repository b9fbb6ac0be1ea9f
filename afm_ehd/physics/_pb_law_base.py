"""What the two Poisson-Boltzmann laws share: the tabulated-law protocol on top of a reduced solve.

:class:`TabulatedPBLaw` is the private base of
:class:`~afm_ehd.physics.poisson_boltzmann.PoissonBoltzmann` (z:z salt) and
:class:`~afm_ehd.physics.poisson_boltzmann_electrolyte.PoissonBoltzmannElectrolyte`
(any ions). A law provides its reduced solve ``_solve(d) -> (P, error)`` at
reduced gaps ``d = h / lambda_D``, its ``debye_length`` [m], its pressure scale
``_scale`` [Pa per reduced unit], its isolated reduced potentials ``_y`` and,
optionally, the weak-overlap tail of its table (:meth:`TabulatedPBLaw._table_far`);
the base tabulates the reduced pressure and energy once per law
(:class:`._pb_numerics.PressureTable`), solves gaps below ``_D_LO`` directly
(the energy there by Gauss-Legendre quadrature in ``ln d`` down from ``_D_LO``)
and answers the law protocol in SI units.
"""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from . import _checks
from . import _pb_numerics as _pb
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible

#: Relative accuracy asked of the tabulated pressure and energy.
TABLE_TOLERANCE = 1e-10
#: Smallest tabulated gap [Debye lengths]; below it each gap is solved directly.
_D_LO = 1e-4


def _pair(name, value, check):
    """``value`` as a (probe, wall) pair of checked floats; a single value means both."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, (tuple, list, np.ndarray)):
        if len(value) != 2:
            raise ValueError(f"{name} must be one value or a (probe, wall) pair, got {_checks.shown(value)}")
        return (check(f"{name}[0] (probe)", value[0]), check(f"{name}[1] (wall)", value[1]))
    v = check(name, value)
    return (v, v)


def _regulation(name, value):
    v = _checks.real_number(name, value)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1] (0 = constant potential, 1 = constant charge), got "
                         f"{_checks.shown(v)}")
    return v


class TabulatedPBLaw(SurfaceForceLaw):
    """Private base of the Poisson-Boltzmann laws: table, small-gap solves and the law protocol.

    Holds no dataclass fields (the laws' constructors, equality and file layout are their own).
    """

    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap", "energy_per_area",
                                                        "derjaguin_force"})

    # -- construction -------------------------------------------------------------------------------------
    def _check_surroundings(self, law):
        """Temperature, permittivity and regulation checked and stored; exactly one of potential or surface_charge.

        ``law``: the class name the messages give. Returns ``(T, eps_r)``.
        """
        T = _checks.positive("temperature", self.temperature, "K")
        warn_if_implausible(law, "temperature", T)
        eps = _checks.positive("relative_permittivity", self.relative_permittivity)
        object.__setattr__(self, "temperature", T)
        object.__setattr__(self, "relative_permittivity", eps)
        object.__setattr__(self, "regulation", _pair("regulation", self.regulation, _regulation))
        if (self.potential is None) == (self.surface_charge is None):
            raise ValueError(f"{law} needs exactly one of potential [V] or surface_charge [C/m^2], got "
                             f"potential={_checks.shown(self.potential)}, "
                             f"surface_charge={_checks.shown(self.surface_charge)}")
        return T, eps

    def _isolated_surfaces(self, law, charge, kT, charge_unit, reduced_of_charge):
        """The surfaces' isolated states from whichever of potential or surface_charge was given.

        ``charge``: the elementary charge times the valence the reduced potentials count (``y = charge psi /
        kT``); ``reduced_of_charge(s)``: ``y`` of a reduced charge ``s = sigma / charge_unit``. A given charge is
        stored checked. Returns ``(potentials [V], y, which was given)``.
        """
        if self.potential is not None:
            pot = _pair("potential", self.potential, _checks.real_number)
            for v in sorted(set(pot), key=pot.index):
                warn_if_implausible(law, "potential", v)
            return pot, tuple(charge * v / kT for v in pot), "potential"
        sig = _pair("surface_charge", self.surface_charge, _checks.real_number)
        for v in sorted(set(sig), key=sig.index):
            warn_if_implausible(law, "surface_charge", v)
        y = tuple(reduced_of_charge(v / charge_unit) for v in sig)
        object.__setattr__(self, "surface_charge", sig)
        return tuple(v * kT / charge for v in y), y, "surface_charge"

    # -- what a law provides ------------------------------------------------------------------------------
    def _solve(self, d):  # pragma: no cover - every law defines it
        """Reduced pressure and its error estimate at reduced gaps ``d`` (array): ``(P, err)``."""
        raise NotImplementedError

    def _table_far(self):
        """``(amplitude, error ratio)`` of the table's weak-overlap tail, or None for the z:z one."""
        return None

    # -- the table ---------------------------------------------------------------------------------------
    @property
    def accuracy(self) -> float:
        """Estimated relative error of the tabulated pressure (largest panel estimate)."""
        return self._get_table().error

    def _get_table(self, d=None):
        table = self._table
        if table is None:  # panels wholly below the smallest gap asked for now wait until one is asked for
            need = float(np.min(d)) if d is not None and np.size(d) else None
            table = _pb.PressureTable(self._solve, self._y[0], self._y[1], d_lo=_D_LO, tol=TABLE_TOLERANCE,
                                      d_need=need, far=self._table_far())
            object.__setattr__(self, "_table", table)
        return table

    # -- reduced pressure, derivative and energy -----------------------------------------------------------
    def reduced_pressure(self, d):
        """Reduced pressure ``Pi / pressure_scale`` at reduced gaps ``d = h / lambda_D`` (array, > 0)."""
        d = np.asarray(d, dtype=float)
        out = np.empty_like(d)
        small = d < _D_LO
        if np.any(small):
            out[small] = self._solve(d[small])[0]
        if not np.all(small):
            out[~small] = self._get_table(d[~small]).pressure(d[~small])
        return out

    def _reduced_dpressure(self, d):
        out = np.empty_like(d)
        small = d < _D_LO
        if np.any(small):  # direct solves: central difference, relative step 1e-4 (error ~1e-8)
            ds = d[small]
            out[small] = (self._solve(ds * (1 + 1e-4))[0] - self._solve(ds * (1 - 1e-4))[0]) / (2e-4 * ds)
        if not np.all(small):
            out[~small] = self._get_table(d[~small]).dpressure(d[~small])
        return out

    def _reduced_energy(self, d):
        out = np.empty_like(d)
        small = d < _D_LO
        table = self._get_table(d)
        if np.any(small):  # W(d) = W(d_lo) + int_d^d_lo P: Gauss-Legendre in ln d on direct solves
            ds = d[small]
            x, wts = np.polynomial.legendre.leggauss(40)
            a, b = np.log(ds), math.log(_D_LO)
            u = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * x[None, :]
            P = self._solve(np.exp(u).ravel())[0].reshape(u.shape)
            out[small] = table.energy(np.array([_D_LO]))[0] + 0.5 * (b - a) * np.sum(wts * P * np.exp(u), axis=1)
        if not np.all(small):
            out[~small] = table.energy(d[~small])
        return out

    # -- the law protocol ----------------------------------------------------------------------------------
    def pressure(self, h):
        """Disjoining pressure [Pa] at gap ``h`` [m] (> 0), positive repulsive."""
        return self.pressure_unchecked(_checks.gap(h))

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]."""
        return self.dpressure_dgap_unchecked(_checks.gap(h))

    def energy_per_area(self, h):
        """Plate-plate interaction free energy per area ``W(h) = int_h^inf Pi dh'`` [J/m^2]."""
        return self.energy_per_area_unchecked(_checks.gap(h))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0) at apex gap ``gap`` [m]: ``2 pi R W(gap)``."""
        return self.derjaguin_force_unchecked(_checks.gap(gap), _checks.positive("radius", radius, "m"))

    def pressure_unchecked(self, h):
        h = np.asarray(h, dtype=float)
        lam = self.debye_length
        return self._scale * self.reduced_pressure(h / lam)

    def dpressure_dgap_unchecked(self, h):
        h = np.asarray(h, dtype=float)
        lam = self.debye_length
        return self._scale / lam * self._reduced_dpressure(h / lam)

    def energy_per_area_unchecked(self, h):
        h = np.asarray(h, dtype=float)
        lam = self.debye_length
        return self._scale * lam * self._reduced_energy(h / lam)

    def derjaguin_force_unchecked(self, gap, radius):
        return 2.0 * math.pi * radius * self.energy_per_area_unchecked(gap)
