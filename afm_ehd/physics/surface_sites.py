"""Surface-site (1-pK, 2-pK amphoteric) charge regulation and its linearisation, the regulation parameter.

A surface carries ionisable sites of density ``Gamma`` [1/m^2]. The protons at
the surface are in Boltzmann equilibrium with the bulk: their activity there is
``[H+]_s = 10^-pH exp(-e psi / k_B T)`` at the surface potential ``psi``.

* ``"acid"`` (1-pK, AH = A- + H+, constant ``K = 10^-pK``): ``sigma = -e Gamma / (1 + [H+]_s / K)``;
* ``"base"`` (1-pK, BH+ = B + H+): ``sigma = +e Gamma / (1 + K / [H+]_s)``;
* ``"amphoteric"`` (2-pK, AH2+ = AH + H+ with ``pK[0]``, AH = A- + H+ with ``pK[1]``):
  ``sigma = e Gamma ([H+]_s / K1 - K2 / [H+]_s) / (1 + [H+]_s / K1 + K2 / [H+]_s)``.

The isolated surface's potential is where this charge equals the diffuse
layer's (Grahame's relation of the electrolyte). Linearised about that state,
``sigma ~ sigma_inf - C_in (psi - psi_inf)`` with the inner capacitance
``C_in = -d sigma / d psi``, and the regulation parameter of Trefalt, Behrens
and Borkovec (Langmuir 32, 380, 2016) is ``p = C_dl / (C_dl + C_in)``,
``C_dl = d sigma_dl / d psi`` -- the ``regulation`` of
:class:`~afm_ehd.physics.poisson_boltzmann_electrolyte.PoissonBoltzmannElectrolyte`
and :class:`~afm_ehd.physics.poisson_boltzmann.PoissonBoltzmann` (the constant
regulation approximation; the full nonlinear site boundary condition is not
solved here).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

from . import _checks
from .constants import BOLTZMANN, ELEMENTARY_CHARGE, ROOM_TEMPERATURE

__all__ = ["SurfaceSites"]

_KINDS = ("acid", "base", "amphoteric")


@dataclass(frozen=True)
class SurfaceSites:
    """Ionisable surface sites: density, pK (one, or two for the amphoteric 2-pK model) and the solution's pH.

    Parameters
    ----------
    density : float
        Site density [1/m^2], > 0 (silica: ~5e18; carboxyl latex: ~1e17).
    pK : float or (float, float)
        pK of the sites (``"acid"``, ``"base"``), or ``(pK1, pK2)`` with ``pK1 < pK2`` (``"amphoteric"``).
    pH : float
        Of the bulk solution.
    kind : {"acid", "base", "amphoteric"}
        The site model (see the module docstring).
    """

    density: float
    pK: float | tuple
    pH: float
    kind: str = "acid"

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"kind must be one of {_KINDS}, got {_checks.shown(self.kind)}")
        object.__setattr__(self, "density", _checks.positive("density", self.density, "1/m^2"))
        object.__setattr__(self, "pH", _checks.real_number("pH", self.pH))
        if not -2.0 <= self.pH <= 16.0:  # beyond, the ideal mass action of this model has no meaning
            raise ValueError(f"pH must lie in [-2, 16] (an aqueous solution), got {_checks.shown(self.pH)}")
        if self.kind == "amphoteric":
            try:
                pk = tuple(_checks.real_number(f"pK[{i}]", v) for i, v in enumerate(self.pK))
            except TypeError:
                raise ValueError(f"pK of amphoteric sites must be a (pK1, pK2) pair, got {_checks.shown(self.pK)}") from None
            if len(pk) != 2 or not pk[0] < pk[1]:
                raise ValueError(f"pK of amphoteric sites must be a (pK1, pK2) pair with pK1 < pK2, got "
                                 f"{_checks.shown(self.pK)}")
        else:
            pk = _checks.real_number("pK", self.pK)
        object.__setattr__(self, "pK", pk)

    def _terms(self, y):
        """``ln([H+]_s / K)`` (1-pK) or the two for 2-pK, at reduced potential ``y = e psi / k_B T``."""
        ln10 = math.log(10.0)
        if self.kind == "amphoteric":
            return ((self.pK[0] - self.pH) * ln10 - y, (self.pH - self.pK[1]) * ln10 + y)
        return (self.pK - self.pH) * ln10 - y

    def reduced_charge(self, y):
        """``sigma / (e Gamma)`` at reduced surface potential ``y`` (float)."""
        if self.kind == "acid":
            return -_logistic(-self._terms(y))     # -1 / (1 + [H]/K)
        if self.kind == "base":
            return _logistic(self._terms(y))        # 1 / (1 + K/[H])
        a, b = self._terms(y)                       # ln(h/K1), ln(K2/h)
        m = max(a, b, 0.0)
        ea, eb, e0 = math.exp(a - m), math.exp(b - m), math.exp(-m)
        return (ea - eb) / (e0 + ea + eb)

    def charge(self, psi, temperature=ROOM_TEMPERATURE):
        """Site charge density [C/m^2] at surface potential ``psi`` [V]."""
        y = ELEMENTARY_CHARGE * float(psi) / (BOLTZMANN * temperature)
        return ELEMENTARY_CHARGE * self.density * self.reduced_charge(y)

    def inner_capacitance(self, psi, temperature=ROOM_TEMPERATURE):
        """``C_in = -d sigma / d psi`` [F/m^2] (>= 0) at surface potential ``psi`` [V]: analytic derivative."""
        kT = BOLTZMANN * temperature
        y = ELEMENTARY_CHARGE * float(psi) / kT
        scale = ELEMENTARY_CHARGE ** 2 * self.density / kT
        if self.kind in ("acid", "base"):
            t = self._terms(y)
            f = _logistic(t)
            return scale * f * (1.0 - f)            # both 1-pK forms: d/dy of their charge is -f (1 - f)
        a, b = self._terms(y)
        m = max(a, b, 0.0)
        ea, eb, e0 = math.exp(a - m), math.exp(b - m), math.exp(-m)
        D = e0 + ea + eb
        # sigma = (ea - eb) / D, d ea/dy = -ea, d eb/dy = +eb
        num, dnum = ea - eb, -ea - eb
        dD = -ea + eb
        return -scale * (dnum * D - num * dD) / (D * D)

    def isolated_state(self, diffuse_charge, temperature=ROOM_TEMPERATURE, bound=1.0):
        """(potential [V], charge [C/m^2]) where the sites' charge equals the diffuse layer's.

        ``diffuse_charge(psi)`` is the isolated diffuse layer's charge [C/m^2] at potential ``psi`` [V]
        (Grahame's relation; increasing). The sites' charge decreases with psi: one root, in ``|psi| < bound``.
        """
        def f(psi):
            return self.charge(psi, temperature) - diffuse_charge(psi)
        lo, hi = -float(bound), float(bound)
        if not f(lo) > 0.0 > f(hi):
            raise ValueError(f"SurfaceSites {self}: no isolated surface potential within +-{bound} V")
        psi = brentq(f, lo, hi, xtol=1e-18, rtol=1e-15, maxiter=300)
        return psi, self.charge(psi, temperature)


def _logistic(t):
    """``1 / (1 + exp(-t))`` without overflow."""
    if t >= 0:
        return 1.0 / (1.0 + math.exp(-t))
    e = math.exp(t)
    return e / (1.0 + e)
