"""Linear viscoelastic moduli for soft coatings: frequency-dependent Young's modulus.

Each model is a frozen dataclass with

* ``complex_modulus(omega)`` -- ``E*(omega) = E' + i E''`` [Pa] at angular
  frequency ``omega`` [rad/s] (convention: strain ``~ exp(i omega t)``, so a
  lossy material has ``E'' > 0``);
* ``relaxation(band=None)`` -- its time-domain form, a :class:`Relaxation`:
  relaxation modulus ``E(t) = E_inf + sum_i E_i exp(-t / tau_i)`` plus, for
  the Kelvin-Voigt solid, an instantaneous viscous term ``eta delta(t)``.
  Exact for Kelvin-Voigt, Zener and Prony; a least-squares Prony fit over a
  stated frequency band, with its measured largest relative error of ``E*``,
  for the power law (which has no finite glassy modulus and no exact finite
  Prony form);
* ``reference_modulus`` -- a finite modulus [Pa] at which the wall's elastic
  operator is built (the solvers rescale it, see below);
* ``rubbery_modulus`` and ``glassy_modulus`` -- the ``omega -> 0`` and
  ``omega -> inf`` limits of ``|E*|`` (0 or inf where the model has none).

The Poisson ratio is held constant, so a viscoelastic wall's compliance at
frequency ``omega`` is the elastic compliance with ``E`` replaced by
``E*(omega)`` (correspondence principle): the elastic operator scales exactly
like ``1 / E``. Models are registered by name in :data:`MODULI` for scene
files. Pure functions of their parameters; nothing else of the package is
imported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy import optimize

from . import _checks

__all__ = ["KelvinVoigt", "Zener", "Prony", "PowerLaw", "Relaxation", "MODULI", "modulus_from_dict",
           "POWER_LAW_TERMS_PER_DECADE", "POWER_LAW_RTOL"]

#: Prony terms per decade tried, in turn, for the power law's fitted series (errors: docs/model.md).
POWER_LAW_TERMS_PER_DECADE = (1, 1.5, 2, 3, 4, 6, 8)
#: Largest relative error of E* the power law's fitted series aims for over its band.
POWER_LAW_RTOL = 1e-2


def _omega(omega) -> np.ndarray:
    if omega is None or isinstance(omega, (str, bytes)):
        raise TypeError(f"omega must be a real number or array of real numbers [rad/s], got {_checks.shown(omega)}")
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"omega must be a real number or array of real numbers [rad/s], got {_checks.shown(omega)}") \
            from None
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        bad = w[~(np.isfinite(w) & (w >= 0))].ravel()[0]
        raise ValueError(f"omega must be finite and >= 0 rad/s, got {float(bad)!r}")
    return w


def _terms(name: str, values, unit: str) -> tuple:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise TypeError(f"{name} must be a sequence of numbers [{unit}], got {_checks.shown(values)}")
    out = tuple(_checks.positive(f"{name}[{i}]", v, unit) for i, v in enumerate(values))
    if not out:
        raise ValueError(f"{name} must hold at least one term")
    return out


@dataclass(frozen=True)
class Relaxation:
    """Time-domain form of a modulus: ``E(t) = E_inf + sum E_i exp(-t/tau_i) + eta delta(t)``.

    Parameters
    ----------
    equilibrium_modulus : float
        ``E_inf`` [Pa], >= 0 (0: the material creeps without bound under a
        steady load).
    moduli : tuple of float
        Maxwell-arm moduli ``E_i`` [Pa], > 0 (may be empty).
    relaxation_times : tuple of float
        Their relaxation times ``tau_i`` [s], > 0.
    viscosity : float
        Parallel dashpot ``eta`` [Pa s], >= 0 (Kelvin-Voigt).
    band : (float, float) or None
        Frequency band [Hz] of a fitted series, None when exact.
    max_relative_error : float
        Largest ``|E*_fit - E*| / |E*|`` over ``band`` (0 when exact).
    """

    equilibrium_modulus: float
    moduli: tuple = ()
    relaxation_times: tuple = ()
    viscosity: float = 0.0
    band: tuple | None = None
    max_relative_error: float = 0.0

    @property
    def instantaneous_modulus(self) -> float:
        """``E_g = E_inf + sum E_i`` [Pa]: the elastic part's response at ``t = 0+``."""
        return self.equilibrium_modulus + sum(self.moduli)

    def complex_modulus(self, omega) -> np.ndarray:
        """``E_inf + i omega eta + sum E_i i omega tau_i / (1 + i omega tau_i)`` [Pa]."""
        w = _omega(omega)
        out = self.equilibrium_modulus + 1j * w * self.viscosity
        for E_i, tau in zip(self.moduli, self.relaxation_times):
            out = out + E_i * (1j * w * tau) / (1.0 + 1j * w * tau)
        return out


class _Modulus:
    name: ClassVar[str]

    def to_dict(self) -> dict:
        from dataclasses import fields

        out = {"model": self.name}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def loss_tangent(self, omega) -> np.ndarray:
        """``E'' / E'`` at ``omega`` [rad/s]."""
        E = self.complex_modulus(omega)
        return E.imag / E.real


@dataclass(frozen=True)
class KelvinVoigt(_Modulus):
    """Spring and dashpot in parallel: ``E* = E + i omega eta``.

    Parameters
    ----------
    modulus : float
        Spring modulus E [Pa], > 0 (the static and rubbery modulus).
    viscosity : float
        Dashpot viscosity eta [Pa s], > 0; retardation time ``eta / E``
        (:meth:`from_retardation_time` takes that instead).

    There is no finite glassy modulus: a step of strain needs an infinite
    stress. In the time domain the dashpot is an instantaneous viscous term
    of the wall equation (:class:`Relaxation` with ``viscosity``), not a
    Prony term.
    """

    modulus: float
    viscosity: float
    name: ClassVar[str] = "kelvin_voigt"

    def __post_init__(self):
        object.__setattr__(self, "modulus", _checks.positive("modulus", self.modulus, "Pa"))
        object.__setattr__(self, "viscosity", _checks.positive("viscosity", self.viscosity, "Pa s"))

    @classmethod
    def from_retardation_time(cls, modulus: float, retardation_time: float) -> "KelvinVoigt":
        """Kelvin-Voigt solid of modulus E [Pa] and retardation time ``tau = eta / E`` [s]."""
        E = _checks.positive("modulus", modulus, "Pa")
        return cls(E, E * _checks.positive("retardation_time", retardation_time, "s"))

    @property
    def retardation_time(self) -> float:
        """``eta / E`` [s]."""
        return self.viscosity / self.modulus

    @property
    def reference_modulus(self) -> float:
        return self.modulus

    rubbery_modulus = reference_modulus
    glassy_modulus = math.inf

    def complex_modulus(self, omega) -> np.ndarray:
        """``E + i omega eta`` [Pa]."""
        return self.modulus + 1j * _omega(omega) * self.viscosity

    def relaxation(self, band=None) -> Relaxation:
        """Exact: ``E_inf = E`` and the dashpot ``eta`` (no Prony terms); ``band`` is ignored."""
        return Relaxation(self.modulus, (), (), self.viscosity)

    def describe(self) -> str:
        return f"Kelvin-Voigt E = {self.modulus:.4g} Pa, eta = {self.viscosity:.4g} Pa s (tau = {self.retardation_time:.4g} s)"


@dataclass(frozen=True)
class Zener(_Modulus):
    """Standard linear solid: ``E* = E_r + (E_g - E_r) i omega tau / (1 + i omega tau)``.

    Parameters
    ----------
    rubbery_modulus : float
        Relaxed (long-time, low-frequency) modulus ``E_r`` [Pa], > 0.
    glassy_modulus : float
        Instantaneous (high-frequency) modulus ``E_g`` [Pa], > ``E_r``.
    relaxation_time : float
        Relaxation time at constant strain ``tau`` [s], > 0; the loss
        modulus ``E''`` peaks at ``omega tau = 1``, the loss tangent at
        ``omega tau = sqrt(E_r / E_g)``.
    """

    rubbery_modulus: float
    glassy_modulus: float
    relaxation_time: float
    name: ClassVar[str] = "zener"

    def __post_init__(self):
        object.__setattr__(self, "rubbery_modulus", _checks.positive("rubbery_modulus", self.rubbery_modulus, "Pa"))
        object.__setattr__(self, "glassy_modulus", _checks.positive("glassy_modulus", self.glassy_modulus, "Pa"))
        object.__setattr__(self, "relaxation_time", _checks.positive("relaxation_time", self.relaxation_time, "s"))
        if not self.glassy_modulus > self.rubbery_modulus:
            raise ValueError(f"glassy_modulus must be > rubbery_modulus = {_checks.shown(self.rubbery_modulus)} Pa, "
                             f"got {_checks.shown(self.glassy_modulus)} (equal moduli: use an elastic wall)")

    @property
    def reference_modulus(self) -> float:
        return self.glassy_modulus

    def complex_modulus(self, omega) -> np.ndarray:
        return self.relaxation().complex_modulus(omega)

    def relaxation(self, band=None) -> Relaxation:
        """Exact: one Maxwell arm ``E_g - E_r`` with time ``tau``; ``band`` is ignored."""
        return Relaxation(self.rubbery_modulus, (self.glassy_modulus - self.rubbery_modulus,), (self.relaxation_time,))

    def describe(self) -> str:
        return (f"Zener E_rubbery = {self.rubbery_modulus:.4g} Pa, E_glassy = {self.glassy_modulus:.4g} Pa, "
                f"tau = {self.relaxation_time:.4g} s")


@dataclass(frozen=True)
class Prony(_Modulus):
    """Generalized Maxwell solid: ``E(t) = E_inf + sum_i E_i exp(-t / tau_i)``.

    Parameters
    ----------
    equilibrium_modulus : float
        ``E_inf`` [Pa], >= 0 (0 makes a viscoelastic liquid, which creeps
        without bound under a steady load).
    moduli : sequence of float
        ``E_i`` [Pa], > 0, at least one.
    relaxation_times : sequence of float
        ``tau_i`` [s], > 0, distinct, as many as ``moduli``.
    """

    equilibrium_modulus: float
    moduli: tuple
    relaxation_times: tuple
    name: ClassVar[str] = "prony"

    def __post_init__(self):
        object.__setattr__(self, "equilibrium_modulus",
                           _checks.non_negative("equilibrium_modulus", self.equilibrium_modulus, "Pa"))
        object.__setattr__(self, "moduli", _terms("moduli", self.moduli, "Pa"))
        object.__setattr__(self, "relaxation_times", _terms("relaxation_times", self.relaxation_times, "s"))
        if len(self.moduli) != len(self.relaxation_times):
            raise ValueError(f"moduli and relaxation_times must have the same length, got {len(self.moduli)} and "
                             f"{len(self.relaxation_times)}")
        if len(set(self.relaxation_times)) != len(self.relaxation_times):
            raise ValueError(f"relaxation_times must be distinct (merge equal terms), got "
                             f"{_checks.shown(self.relaxation_times)}")

    @property
    def reference_modulus(self) -> float:
        return self.equilibrium_modulus + sum(self.moduli)

    @property
    def rubbery_modulus(self) -> float:
        return self.equilibrium_modulus

    glassy_modulus = reference_modulus

    def complex_modulus(self, omega) -> np.ndarray:
        return self.relaxation().complex_modulus(omega)

    def relaxation(self, band=None) -> Relaxation:
        """Exact: the series itself; ``band`` is ignored."""
        return Relaxation(self.equilibrium_modulus, self.moduli, self.relaxation_times)

    def describe(self) -> str:
        return (f"Prony series E_inf = {self.equilibrium_modulus:.4g} Pa, {len(self.moduli)} terms "
                f"(tau {min(self.relaxation_times):.3g} .. {max(self.relaxation_times):.3g} s), "
                f"E_glassy = {self.glassy_modulus:.4g} Pa")


@dataclass(frozen=True)
class PowerLaw(_Modulus):
    """Springpot (fractional element): ``E* = E0 (i omega tau0)^alpha``.

    The structural-damping law of cell rheology: ``|E*|`` grows like
    ``omega^alpha`` and the loss tangent is ``tan(pi alpha / 2)`` at every
    frequency. It has neither a rubbery (``E* -> 0``) nor a glassy
    (``E* -> inf``) limit; relaxation modulus ``E0 (t / tau0)^-alpha / Gamma(1 - alpha)``.

    Parameters
    ----------
    modulus : float
        ``E0`` [Pa], > 0: ``|E*|`` at ``omega = 1 / tau0``.
    exponent : float
        ``alpha`` in (0, 1) (0 is elastic, 1 a dashpot).
    time_scale : float
        ``tau0`` [s], > 0 (default 1 s).
    """

    modulus: float
    exponent: float
    time_scale: float = 1.0
    name: ClassVar[str] = "power_law"

    def __post_init__(self):
        object.__setattr__(self, "modulus", _checks.positive("modulus", self.modulus, "Pa"))
        a = _checks.real_number("exponent", self.exponent)
        if not 0.0 < a < 1.0:
            raise ValueError(f"exponent must lie in (0, 1) (0 elastic, 1 viscous), got {_checks.shown(a)}")
        object.__setattr__(self, "exponent", a)
        object.__setattr__(self, "time_scale", _checks.positive("time_scale", self.time_scale, "s"))

    @property
    def reference_modulus(self) -> float:
        return self.modulus

    rubbery_modulus = 0.0
    glassy_modulus = math.inf

    def complex_modulus(self, omega) -> np.ndarray:
        w = _omega(omega)
        return self.modulus * (w * self.time_scale) ** self.exponent * np.exp(0.5j * math.pi * self.exponent)

    def relaxation(self, band=None, rtol: float = POWER_LAW_RTOL) -> Relaxation:
        """A Prony series fitted to ``E*`` over ``band`` = (f_low, f_high) [Hz] (required).

        Relaxation times are log-spaced over the band widened by a decade
        at each end, 2 per decade to start with; the moduli (and ``E_inf``) are
        the non-negative least-squares fit of ``E*`` in relative error at 20
        log-spaced frequencies per decade. The largest relative error of
        ``E*`` is measured on a 10x finer frequency grid over the band; while
        it exceeds ``rtol`` the density of terms is raised (3, 4, 6, 8 per
        decade). The returned series carries the band and that error (which
        may exceed ``rtol`` for exponents near 1, where 8 terms per decade are
        not enough: it is stated, never hidden).
        """
        if band is None:
            raise ValueError("a power-law modulus has no exact Prony form: pass band = (f_low, f_high) [Hz], the "
                             "frequencies the fitted series must reproduce")
        if isinstance(band, (str, bytes)) or not hasattr(band, "__len__") or len(band) != 2:
            raise TypeError(f"band must be a pair (f_low, f_high) of frequencies [Hz], got {_checks.shown(band)}")
        lo, hi = _checks.positive("band[0]", band[0], "Hz"), _checks.positive("band[1]", band[1], "Hz")
        if not hi > lo:
            raise ValueError(f"band must be increasing, got {_checks.shown(tuple(band))}")
        if hi / lo > 1e12:
            raise ValueError(f"band spans {math.log10(hi / lo):.3g} decades; at most 12 are fitted")
        rtol = _checks.positive("rtol", rtol)
        best = None
        for per_decade in POWER_LAW_TERMS_PER_DECADE:
            fit = self._fit(lo, hi, per_decade)
            if best is None or fit.max_relative_error < best.max_relative_error:
                best = fit
            if fit.max_relative_error <= rtol:
                break
        return best

    def _fit(self, lo, hi, per_decade) -> Relaxation:
        decades = math.log10(hi / lo)
        n = max(2, int(math.ceil((decades + 2.0) * per_decade)) + 1)
        w_lo, w_hi = 2.0 * math.pi * lo, 2.0 * math.pi * hi
        taus = np.geomspace(10 ** -1.0 / w_hi, 10 ** 1.0 / w_lo, n)
        w = np.geomspace(w_lo, w_hi, max(int(20 * decades), 2) + 1)
        target = self.complex_modulus(w)
        # columns: E_inf, then one Maxwell arm per tau; relative error rows (real and imaginary parts)
        cols = [np.ones_like(w, dtype=complex)] + [1j * w * t / (1.0 + 1j * w * t) for t in taus]
        A = np.array(cols).T / np.abs(target)[:, None]
        b = target / np.abs(target)
        coef, _ = optimize.nnls(np.vstack([A.real, A.imag]), np.concatenate([b.real, b.imag]), maxiter=50 * n)
        keep = coef[1:] > 0
        fit = Relaxation(float(coef[0]), tuple(float(c) for c in coef[1:][keep]), tuple(float(t) for t in taus[keep]))
        fine = np.geomspace(w_lo, w_hi, max(int(200 * decades), 2) + 1)
        exact = self.complex_modulus(fine)
        err = float(np.max(np.abs(fit.complex_modulus(fine) - exact) / np.abs(exact)))
        return Relaxation(fit.equilibrium_modulus, fit.moduli, fit.relaxation_times, 0.0, (lo, hi), err)

    def describe(self) -> str:
        return (f"power law E0 = {self.modulus:.4g} Pa (at 1/tau0), alpha = {self.exponent:g}, "
                f"tau0 = {self.time_scale:.4g} s")


MODULI: dict[str, type] = {cls.name: cls for cls in (KelvinVoigt, Zener, Prony, PowerLaw)}


def modulus_from_dict(data: dict):
    """Rebuild a modulus model from :meth:`to_dict` output (``{"model": name, ...}``)."""
    return _checks.from_registry(MODULI, "model", data, "viscoelastic modulus model")
