"""Retarded van der Waals pressure (Gregory 1981) and the Hamaker constant from Lifshitz theory.

The non-retarded law ``-A / (6 pi h^3)`` of
:class:`~afm_ehd.physics.surface_forces.VanDerWaals` overestimates the
attraction beyond a few nanometres: the dispersion interaction is retarded
once the gap approaches the wavelength of the dominant absorption
(~100 nm). Gregory's approximation (J. Gregory, J. Colloid Interface Sci.
83, 138-145, 1981) multiplies the plate-plate energy by
``1 / (1 + b h / lambda_c)``, ``b = 5.32``, ``lambda_c = 100 nm``:

    W(h) = -A / (12 pi h^2 (1 + b h / lambda_c))              (per area of two plates)
    F_sphere(D) = 2 pi R W(D) = -A R / (6 D^2 (1 + b D / lambda_c))   (Derjaguin)

which is Gregory's sphere-plate force; integrating it once more gives his
sphere-plate energy ``-A R / (6 D) [1 - (b D / lambda_c) ln(1 + lambda_c / (b D))]``.
It is an interpolation fitted to the retarded dispersion interaction, used
for gaps up to about ``lambda_c``; it reduces to the non-retarded law for
``D << lambda_c / b`` (19 nm). It does not screen the zero-frequency part
of ``A`` by the electrolyte: in salt solutions that part (at most ``3/4 k_B T``)
decays over half a Debye length, which matters only when it dominates ``A``.

:func:`lifshitz_hamaker` gives ``A`` from static dielectric constants and
optical refractive indices (the Tabor-Winterton approximation of Lifshitz
theory as written by Israelachvili, Intermolecular and Surface Forces,
eq. 13.16): a zero-frequency (entropic) part and a dispersion part with one
UV absorption frequency ``nu_e`` shared by all three media.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from . import _checks
from .constants import BOLTZMANN, ROOM_TEMPERATURE
from .surface_law import SurfaceForceLaw
from .units import warn_if_implausible

__all__ = ["RetardedVanDerWaals", "lifshitz_hamaker", "GREGORY_B", "GREGORY_WAVELENGTH", "PLANCK",
           "UV_ABSORPTION_FREQUENCY"]

#: Gregory's fitted constant b [-].
GREGORY_B = 5.32
#: Gregory's characteristic wavelength lambda_c [m].
GREGORY_WAVELENGTH = 100e-9
#: Planck constant [J s] (CODATA 2018, exact).
PLANCK = 6.62607015e-34
#: Typical main electronic absorption frequency in the UV [Hz] (Israelachvili: ~3e15 Hz for most media).
UV_ABSORPTION_FREQUENCY = 3.0e15


def lifshitz_hamaker(eps1, n1, eps2, n2, eps3, n3, *, temperature=ROOM_TEMPERATURE, absorption_frequency=UV_ABSORPTION_FREQUENCY):
    """Hamaker constant ``A_132`` [J] of media 1 and 2 across medium 3, Tabor-Winterton approximation.

    ``A = (3/4) k_B T (e1 - e3)(e2 - e3) / ((e1 + e3)(e2 + e3))
    + 3 h nu_e (n1^2 - n3^2)(n2^2 - n3^2) / (8 sqrt2 sqrt(n1^2 + n3^2) sqrt(n2^2 + n3^2) (sqrt(n1^2 + n3^2) + sqrt(n2^2 + n3^2)))``

    Positive: attraction. Two identical media across a third always
    attract; a negative ``A`` (repulsion) needs ``n3`` between ``n1`` and ``n2``.

    Parameters
    ----------
    eps1, eps2, eps3 : float
        Static relative permittivities of the probe, the wall and the liquid [-], > 0.
    n1, n2, n3 : float
        Refractive indices in the visible [-], >= 1.
    temperature : float
        Absolute temperature [K], > 0.
    absorption_frequency : float
        ``nu_e`` [Hz], > 0 (default 3e15 Hz).
    """
    e1, e2, e3 = (_checks.positive(nm, v) for nm, v in (("eps1", eps1), ("eps2", eps2), ("eps3", eps3)))
    ns = []
    for nm, v in (("n1", n1), ("n2", n2), ("n3", n3)):
        v = _checks.real_number(nm, v)
        if not 1.0 <= v <= 5.0:
            raise ValueError(f"{nm} must be a refractive index between 1 and 5, got {_checks.shown(v)}")
        ns.append(v)
    T = _checks.positive("temperature", temperature, "K")
    nu = _checks.positive("absorption_frequency", absorption_frequency, "Hz")
    a1, a2, a3 = (v * v for v in ns)
    static = 0.75 * BOLTZMANN * T * (e1 - e3) / (e1 + e3) * (e2 - e3) / (e2 + e3)
    r1, r2 = math.sqrt(a1 + a3), math.sqrt(a2 + a3)
    dispersion = 3.0 * PLANCK * nu * (a1 - a3) * (a2 - a3) / (8.0 * math.sqrt(2.0) * r1 * r2 * (r1 + r2))
    return static + dispersion


@dataclass(frozen=True)
class RetardedVanDerWaals(SurfaceForceLaw):
    """Retarded van der Waals pressure, Gregory's form (module notes).

    Plate energy ``W(h) = -A / (12 pi h^2 (1 + h / l))`` with
    ``l = wavelength / b``; pressure ``p = -dW/dh``

        p(h) = -A (2 + 3 h / l) / (12 pi h^3 (1 + h / l)^2),

    which is ``-A / (6 pi h^3)`` for ``h << l``.

    Parameters
    ----------
    hamaker : float
        Non-retarded Hamaker constant [J] (> 0 attractive; see :func:`lifshitz_hamaker`).
    wavelength : float
        Gregory's characteristic wavelength ``lambda_c`` [m], > 0 (default 100 nm).
    b : float
        Gregory's constant [-], > 0 (default 5.32).
    """

    hamaker: float
    wavelength: float = GREGORY_WAVELENGTH
    b: float = GREGORY_B
    name: ClassVar[str] = "retarded_van_der_waals"
    pressure_group: ClassVar[tuple] = ("script-H", "|vdW pressure|")
    unchecked_methods: ClassVar[frozenset] = frozenset({"pressure", "dpressure_dgap", "derjaguin_force"})

    def __post_init__(self):
        object.__setattr__(self, "hamaker", _checks.real_number("hamaker", self.hamaker))
        warn_if_implausible("RetardedVanDerWaals", "hamaker", self.hamaker)
        object.__setattr__(self, "wavelength", _checks.positive("wavelength", self.wavelength, "m"))
        warn_if_implausible("RetardedVanDerWaals", "wavelength", self.wavelength, "thickness")
        object.__setattr__(self, "b", _checks.positive("b", self.b))

    @classmethod
    def from_lifshitz(cls, eps1, n1, eps2, n2, eps3, n3, *, temperature=ROOM_TEMPERATURE,
                      absorption_frequency=UV_ABSORPTION_FREQUENCY, **kwargs):
        """The law with ``hamaker`` from :func:`lifshitz_hamaker` (same arguments; others passed on)."""
        return cls(lifshitz_hamaker(eps1, n1, eps2, n2, eps3, n3, temperature=temperature,
                                    absorption_frequency=absorption_frequency), **kwargs)

    @property
    def retardation_length(self) -> float:
        """``l = lambda_c / b`` [m]: the gap at which retardation halves the plate energy."""
        return self.wavelength / self.b

    def pressure(self, h):
        """Pressure [Pa] at gap ``h`` [m] (> 0)."""
        return self.pressure_unchecked(_checks.gap(h))

    def dpressure_dgap(self, h):
        """Derivative of the pressure with respect to the gap [Pa/m]."""
        return self.dpressure_dgap_unchecked(_checks.gap(h))

    def energy_per_area(self, h):
        """Plate-plate energy per area [J/m^2]: ``-A / (12 pi h^2 (1 + h/l))``."""
        h = _checks.gap(h)
        return -self.hamaker / (12.0 * math.pi * h * h * (1.0 + h / self.retardation_length))

    def derjaguin_force(self, gap, radius):
        """Force [N] on a rigid paraboloid of radius ``radius`` [m] (> 0): ``-A R / (6 D^2 (1 + D/l))``."""
        return self.derjaguin_force_unchecked(_checks.gap(gap), _checks.positive("radius", radius, "m"))

    def pressure_unchecked(self, h):
        x = h / self.retardation_length
        return -self.hamaker * (2.0 + 3.0 * x) / (12.0 * math.pi * h**3 * (1.0 + x) ** 2)

    def dpressure_dgap_unchecked(self, h):
        # p = -(A / 12 pi) f(h), f = (2 + 3x) / (h^3 (1+x)^2), x = h / l
        x = h / self.retardation_length
        # d/dh [(2 + 3x) h^-3 (1+x)^-2] = h^-4 (1+x)^-3 [3x(1+x) - 3(2+3x)(1+x) - 2x(2+3x)]
        num = 3.0 * x * (1.0 + x) - 3.0 * (2.0 + 3.0 * x) * (1.0 + x) - 2.0 * x * (2.0 + 3.0 * x)
        return -self.hamaker / (12.0 * math.pi) * num / (h**4 * (1.0 + x) ** 3)

    def derjaguin_force_unchecked(self, gap, radius):
        return -self.hamaker * radius / (6.0 * gap * gap * (1.0 + gap / self.retardation_length))

    def to_dict(self) -> dict:
        return {"law": self.name, "hamaker": self.hamaker, "wavelength": self.wavelength, "b": self.b}
