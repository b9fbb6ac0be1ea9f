"""Viscoelastic indentation: a paraboloid at constant indentation rate into a power-law-rheology sample (Ting).

For a relaxation modulus ``E(t) = E0 (t / t0)^(-beta)`` (power-law rheology:
beta = 0 an elastic solid, beta -> 1 a Newtonian liquid; cells typically
0.1-0.3) and an indentation that grows at a constant rate v from zero,
Ting's (1966) solution for a paraboloid of radius R gives

    ``F(t) = 4 sqrt(R) / (3 (1 - nu^2)) int_0^t E(t - s) d(delta^(3/2))/ds ds``
    ``     = F_Hertz(delta; E0) (3/2) B(3/2, 1 - beta) (v t0 / delta)^beta``,

with ``delta = v t`` and B Euler's beta function: a power law
``F ~ delta^(3/2 - beta)`` at fixed v, and a force that grows with the rate
as ``v^beta``. At beta = 0 it is Hertz. The approach (loading) segment only;
the retract of a viscoelastic contact needs the contact-radius history
(Ting's unloading solution) and is not modelled here. ``E0`` is the modulus at
the reference time ``t0`` (1 s by default): the apparent Hertz modulus at
indentation delta is ``E0 (3/2) B(3/2, 1 - beta) (v t0 / delta)^beta``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy import special

from . import _checks
from ._indentation_base import _Law, _material, _radius

__all__ = ["PowerLawRheology"]


@dataclass(frozen=True)
class PowerLawRheology(_Law):
    """Paraboloid indenting a power-law-rheology sample at constant rate (module notes).

    Parameters
    ----------
    radius : float
        Probe radius R [m], > 0.
    youngs_modulus : float
        E0 [Pa], the relaxation modulus at ``reference_time``, > 0.
    fluidity : float
        Power-law exponent beta in [0, 1) [-].
    speed : float
        Indentation rate v = d delta / dt [m/s], > 0.
    poisson_ratio : float
        In (-1, 0.5]; default 0.5.
    reference_time : float
        t0 [s], > 0; default 1 s.
    """

    radius: float
    youngs_modulus: float
    fluidity: float
    speed: float
    poisson_ratio: float = 0.5
    reference_time: float = 1.0
    name: ClassVar[str] = "power_law_rheology"

    def __post_init__(self):
        object.__setattr__(self, "radius", _radius(type(self).__name__, self.radius))
        _material(type(self).__name__, self)
        b = _checks.real_number("fluidity", self.fluidity)
        if not 0.0 <= b < 1.0:
            raise ValueError(f"fluidity (power-law exponent beta) must lie in [0, 1) (0: elastic solid, 1: liquid), "
                             f"got {b!r}")
        object.__setattr__(self, "fluidity", b)
        object.__setattr__(self, "speed", _checks.positive("speed", self.speed, "m/s"))
        object.__setattr__(self, "reference_time", _checks.positive("reference_time", self.reference_time, "s"))

    @property
    def prefactor(self) -> float:
        """(3/2) B(3/2, 1 - beta) [-]: 1 at beta = 0."""
        return 1.5 * math.exp(special.betaln(1.5, 1.0 - self.fluidity))

    def _rate_factor(self, d):
        # (v t0 / delta)^beta, with delta = 0 -> force 0 (the delta^(3/2) factor wins for beta < 1)
        b = self.fluidity
        if b == 0.0:
            return np.ones_like(d)
        with np.errstate(divide="ignore"):
            return np.where(d > 0, (self.speed * self.reference_time / np.where(d > 0, d, 1.0)) ** b, 0.0)

    def force_unchecked(self, d):
        hertz = (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * d * np.sqrt(d)
        return hertz * self.prefactor * self._rate_factor(d)

    def dforce_dindentation_unchecked(self, d):
        # F ~ delta^(3/2 - beta)
        c = (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * self.prefactor
        return c * (1.5 - self.fluidity) * np.sqrt(d) * self._rate_factor(d)

    def dforce_dfluidity(self, indentation):
        """dF/d beta [N] at fixed E0, v and indentation."""
        d = self._d(indentation)
        b = self.fluidity
        dlnB = special.digamma(2.5 - b) - special.digamma(1.0 - b)  # d/d beta of ln B(3/2, 1 - beta)
        with np.errstate(divide="ignore"):
            log_rate = np.log(self.speed * self.reference_time / np.where(d > 0, d, 1.0))
        return self.force_unchecked(d) * (dlnB + log_rate)

    def apparent_modulus(self, indentation):
        """The Hertz modulus [Pa] this force would mean at each indentation [m]: E0 (3/2) B (v t0 / delta)^beta."""
        d = self._d(indentation)
        with np.errstate(divide="ignore"):
            rate = np.where(d > 0, self._rate_factor(d), math.inf if self.fluidity > 0 else 1.0)
        return self.youngs_modulus * self.prefactor * rate

    def contact_radius_unchecked(self, d):
        return np.sqrt(self.radius * d)  # monotonic loading: Hertz's geometric radius (Ting)
