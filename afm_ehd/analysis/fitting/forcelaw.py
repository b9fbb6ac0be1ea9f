"""The ``"force_law"`` fit model: static force laws F_s(D) against the surface-force laws (Derjaguin).

The model force on a sphere of radius R (the law's ``radius``) at a true gap
``D + offset`` (D the law's separation) is the sum of the laws' closed-form
Derjaguin forces, ``F = 2 pi R int_{D+offset}^inf p(h) dh`` -- for DLVO

    F = -A R / (6 g^2) + 2 pi R lambda_D 64 c0 kT tanh(e psi1/4kT) tanh(e psi2/4kT) exp(-g / lambda_D),

``g = D + offset``. It evaluates in microseconds, so it can sit beside a G*
table or force curves of the same sample in a global fit, sharing what is
physically shared (A, psi, the Debye length; each set keeps its own offset,
since each zero of separation is set its own way).
"""
from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from ...physics import _checks
from ...physics.constants import (BOLTZMANN, ELEMENTARY_CHARGE, AVOGADRO, ROOM_TEMPERATURE, VACUUM_PERMITTIVITY,
                                  WATER_PERMITTIVITY)
from ...solvers.errors import GapClosedError
from ...measurements.force_law import StaticForceLaw
from .error_model import CorrelatedErrors
from .errors import ImplausibleUnitsWarning, UnconstrainedParameterWarning
from .laws import SurfaceTerms
from .models import FitModel, register_model
from .parameters import parameter_spec

__all__ = ["ForceLawModel", "RELATIVE_SE_LIMIT", "CORRELATION_LIMIT"]

#: A free parameter whose standard error exceeds this fraction of its value is not constrained.
RELATIVE_SE_LIMIT = 0.5
#: Two free parameters correlated beyond this are determined only as a combination.
CORRELATION_LIMIT = 0.995


@register_model("force_law")
class ForceLawModel(FitModel):
    """Static force law F_s(D) from the registered surface-force laws, Derjaguin approximation.

    Parameters
    ----------
    surface_forces : sequence of str
        Registered law names (see :mod:`afm_ehd.analysis.fitting.laws`):
        ``"van_der_waals"`` reads ``A`` [J], ``"double_layer"`` ``psi`` [V]
        (or ``psi_probe``, ``psi_wall``) and ``debye_length`` [m] (or
        ``concentration`` [mol/L]); other laws ``<law>_<field>``.
    screening, two_potentials, temperature, relative_permittivity, law_options, charge, two_regulations, valence
        As for :class:`~afm_ehd.analysis.fitting.laws.SurfaceTerms` (the last three: the
        ``"poisson_boltzmann"`` law's fit parameters and electrolyte).
    separation_range : (float, float), optional
        Fit only separations in this range [m].

    Notes
    -----
    Data: a :class:`~afm_ehd.measurements.StaticForceLaw` (from
    ``static_law``, binned or a velocity series); the residuals are
    ``(model - F_s) / force_se``. The model declares the law's error model
    (:meth:`errors`): its errors correlated over ``correlation_length``
    samples (or the fit residual's own correlation length, if larger) and
    its systematic columns, which :func:`~afm_ehd.analysis.fitting.fit`
    propagates into the standard errors with ``errors="model"`` (the
    default). The nuisance ``offset`` [m] shifts the separation (true gap =
    separation + offset). After the fit, a free parameter whose standard
    error exceeds half its value (the offset: half the smallest fitted
    separation) or two correlated beyond 0.995 give an
    :class:`~afm_ehd.analysis.fitting.UnconstrainedParameterWarning`.
    """

    nuisance = ("offset",)

    def __init__(self, surface_forces=("van_der_waals", "double_layer"), *, screening: str = "debye_length",
                 two_potentials: bool = False, temperature: float = ROOM_TEMPERATURE, relative_permittivity: float = WATER_PERMITTIVITY,
                 law_options=None, separation_range=None, charge: str = "potential", two_regulations: bool = False,
                 valence: int = 1):
        self.terms = SurfaceTerms(surface_forces, screening=screening, two_potentials=two_potentials,
                                  temperature=temperature, relative_permittivity=relative_permittivity,
                                  law_options=law_options, charge=charge, two_regulations=two_regulations,
                                  valence=valence)
        if not self.terms.names:
            raise ValueError("a force-law model needs at least one surface-force law")
        if separation_range is not None:
            lo, hi = (float(v) for v in separation_range)
            if not lo < hi:  # either end may be infinite (open); NaN fails the comparison
                raise ValueError(f"separation_range must be (min, max) in m with min < max, got {separation_range!r}")
            separation_range = (lo, hi)
        self.separation_range = separation_range

    @property
    def sign_symmetric(self) -> tuple:
        """As the laws say (:attr:`SurfaceTerms.sign_symmetric`): none with an asymmetric electrolyte."""
        return self.terms.sign_symmetric

    @property
    def surface_forces(self):
        return self.terms.names

    def __repr__(self):
        return f"ForceLawModel(surface_forces={self.terms.names!r}, separation_range={self.separation_range!r})"

    def parameter_names(self) -> tuple:
        return (*self.terms.parameter_names(), *self.nuisance)

    # -- data ------------------------------------------------------------------------
    def check_data(self, data):
        if not isinstance(data, StaticForceLaw):
            raise TypeError(f"the 'force_law' model fits a StaticForceLaw (analysis.forcecurves.static_law), got "
                            f"{type(data).__name__}")
        D, F, S = (np.asarray(a, dtype=float) for a in (data.separation, data.force, data.force_se))
        for name, arr in (("separation", D), ("force", F), ("force_se", S)):
            bad = ~np.isfinite(arr)
            if np.any(bad):
                i = int(np.nonzero(bad)[0][0])
                raise ValueError(f"force law {data.curve!r}: {name} holds a non-finite value ({arr[i]!r}) at point {i}")
        if np.any(S <= 0):
            i = int(np.nonzero(S <= 0)[0][0])
            raise ValueError(f"force law {data.curve!r}: force_se must be > 0 N, got {S[i]!r} at point {i}")
        _checks.positive("radius", data.radius, "m")
        if self.separation_range is not None:
            m = (D >= self.separation_range[0]) & (D <= self.separation_range[1])
            data = dataclasses.replace(
                data, separation=D[m], force=F[m], force_se=S[m],
                random_se=None if data.random_se is None else np.asarray(data.random_se)[m],
                systematic=None if data.systematic is None else np.asarray(data.systematic)[m])
            D = D[m]
        if D.size < 3:
            raise ValueError(f"force law {data.curve!r}: only {D.size} points to fit (separation_range "
                             f"{self.separation_range!r}); need >= 3")
        span = float(np.max(np.abs(D)))
        if span > 1e-4 or span < 1e-11:
            warnings.warn(ImplausibleUnitsWarning(
                f"separations reach {span:.3g}, outside the plausible 1e-11..1e-4 m for a surface-force "
                "measurement: are they in nm rather than m? (every quantity is SI)"), stacklevel=4)
        return data

    def errors(self, data: StaticForceLaw) -> CorrelatedErrors:
        """The law's correlation length and systematic columns (in units of each point's standard error)."""
        g = None
        if data.systematic is not None and np.size(data.systematic):
            g = np.asarray(data.systematic, dtype=float) / np.asarray(data.force_se, dtype=float)[:, None]
        return CorrelatedErrors(max(1.0, float(data.correlation_length)), g)

    def check_result(self, values, stderr, correlations, data) -> list:
        """UnconstrainedParameterWarnings: a large relative standard error, or a correlation near 1."""
        out = []
        D = np.asarray(data.separation, dtype=float)
        span = f"the data span D = {D.min():.3g} to {D.max():.3g} m"
        for name, se in stderr.items():
            if se is None:
                continue
            if not math.isfinite(se):
                out.append(UnconstrainedParameterWarning(
                    name, f"no standard error (singular covariance): the data do not constrain it; {span}"))
                continue
            ref, what = self._reference(name, values, data)
            if not se < ref:
                out.append(UnconstrainedParameterWarning(
                    name, f"standard error {se:.3g} {_unit(name)} exceeds {what}: {self._why(name)}; {span}"))
        seen = set()
        for (a, b), c in correlations.items():
            if (b, a) in seen or stderr.get(a) is None or stderr.get(b) is None:
                continue
            seen.add((a, b))
            if abs(c) > CORRELATION_LIMIT:
                out.append(UnconstrainedParameterWarning(
                    f"{a}/{b}", f"correlation {c:.4f}: the data constrain only a combination of the two"
                    + self._trade_off(a, b)))
        return out

    def _reference(self, name, values, data):
        """(largest acceptable standard error, its description) of a free parameter."""
        if name == "offset":
            ref = 0.5 * float(np.min(data.separation))
            return ref, f"half the smallest fitted separation ({ref:.3g} m)"
        v = abs(float(values[name]))
        return RELATIVE_SE_LIMIT * v, f"half its value ({v:.3g} {_unit(name)})"

    def _why(self, name) -> str:
        return "the fitted range or the noise leaves it unconstrained"

    def _trade_off(self, a, b) -> str:
        return ""

    # -- evaluation ------------------------------------------------------------------
    def predict(self, values: dict, data: StaticForceLaw, separation=None) -> np.ndarray:
        """Model force [N] at the law's separations (or at ``separation`` [m]).

        Raises
        ------
        GapClosedError
            If ``separation + offset`` is <= 0 somewhere.
        """
        D = np.asarray(data.separation if separation is None else separation, dtype=float)
        g = D + float(values.get("offset", 0.0))
        if not float(g.min()) > 0.0:
            raise GapClosedError(f"offset = {values.get('offset', 0.0):.4g} m closes the gap (smallest separation "
                                 f"{float(np.min(D)):.4g} m)", gap=float(g.min()))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # plausibility warnings of trial values would repeat at every step
            laws = self.terms.build(values)
        # the gap was checked above and the radius in check_data: the laws' unchecked forms, where they have one,
        # skip the per-call input checks (most of an evaluation's time)
        return sum((law.fast_path("derjaguin_force") or law.derjaguin_force)(g, data.radius) for law in laws)

    def residual(self, values: dict, data: StaticForceLaw) -> np.ndarray:
        return (self.predict(values, data) - data.force) / data.force_se

    # -- starting values -------------------------------------------------------------
    def guess(self, data: StaticForceLaw, known: dict) -> dict:
        """Starting values: offset 0; with a double layer, the Debye length from the slope of log F_s
        where the force is repulsive and above 3 SE, and the potential from its amplitude; the
        rest as :meth:`SurfaceTerms.defaults` (A 1e-20 J, 50 mV, 10 nm, 1 mM; generic laws 1).
        """
        out = {k: v for k, v in self.terms.defaults().items() if k not in known}
        if "offset" not in known:
            out["offset"] = 0.0
        # an asymmetric electrolyte's far field, 2 kT sum z^2 n Y_eff^2 exp(-h / lambda), is a 1:1 salt's at the
        # same Debye length with Y_eff = 4 tanh(y / 4): its potential guessed as that salt's (sign positive)
        pb = "poisson_boltzmann" in self.terms.names or "poisson_boltzmann_electrolyte" in self.terms.names
        if "double_layer" in self.terms.names or pb:
            z = self.terms.valence if "poisson_boltzmann" in self.terms.names else 1
            lam, psi = _edl_guess(data, known.get("offset", 0.0), self.terms, z)
            if lam is not None:
                if self.terms.screening == "debye_length" and "debye_length" not in known:
                    out["debye_length"] = lam
                elif self.terms.screening == "concentration" and "concentration" not in known:
                    out["concentration"] = _concentration(lam, self.terms) / (z * z)
                for name in ("psi", "psi_probe", "psi_wall"):
                    if name in out and psi is not None:
                        out[name] = psi
                if psi is not None and pb and self.terms.charge == "charge":
                    # Gouy-Chapman: sigma = (2 eps kT / (z e lambda)) sinh(z e psi / 2 kT)
                    kT = BOLTZMANN * self.terms.temperature
                    eps = self.terms.relative_permittivity * VACUUM_PERMITTIVITY
                    sigma = 2.0 * eps * kT / (z * ELEMENTARY_CHARGE * lam) * math.sinh(
                        z * ELEMENTARY_CHARGE * psi / (2.0 * kT))
                    for name in ("sigma", "sigma_probe", "sigma_wall"):
                        if name in out:
                            out[name] = float(sigma)
        return out

    # -- plotting --------------------------------------------------------------------
    def plot(self, axes, data, values, label=""):
        """F_s against separation (data with error bars, model line) and normalised residuals."""
        top, bottom = axes
        o = np.argsort(data.separation)
        D = np.asarray(data.separation)[o]
        F = np.asarray(data.force)[o]
        S = np.asarray(data.force_se)[o]
        model = self.predict(values, data)[o]
        top.errorbar(D, F, S, fmt="o", ms=2, color="C0", alpha=0.6, label="data")
        top.plot(D, model, "-", color="C3", lw=1.2, label="model")
        top.axhline(0.0, color="k", lw=0.5)
        top.set_ylabel("static force F_s [N]")
        top.set_title(label or "static force law")
        top.legend(fontsize=7)
        bottom.plot(D, (model - F) / S, "o", ms=2, color="C0")
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xlabel("separation D [m]")
        bottom.set_ylabel("(model - data) / error")


def _unit(name) -> str:
    spec = parameter_spec(name)
    return spec.unit if spec is not None else ""


def _concentration(lam, terms):
    c0 = terms.relative_permittivity * VACUUM_PERMITTIVITY * BOLTZMANN * terms.temperature / (
        2.0 * ELEMENTARY_CHARGE**2 * lam * lam)
    return float(c0 / (1000.0 * AVOGADRO))


def _edl_guess(data, offset, terms, valence=1):
    """(Debye length [m], potential [V]) from a straight line through log F_s, or (None, None).

    The weak-overlap form of a z:z double layer: its far field, which the exact law shares.
    """
    D = np.asarray(data.separation, dtype=float) + offset
    F = np.asarray(data.force, dtype=float)
    S = np.asarray(data.force_se, dtype=float)
    m = (F > 3.0 * S) & (D > 0)
    if m.sum() < 4:
        return None, None
    slope, intercept = np.polyfit(D[m], np.log(F[m]), 1, w=F[m] / S[m])
    if not slope < 0:
        return None, None
    lam = float(min(max(-1.0 / slope, 1e-10), 1e-5))
    # F = 2 pi R lambda p0 exp(-D / lambda), p0 = 64 c0 kT tanh^2(e psi / 4 kT)
    kT = BOLTZMANN * terms.temperature
    c0 = 1000.0 * AVOGADRO * _concentration(lam, terms) / (valence * valence)
    p0 = math.exp(intercept) / (2.0 * math.pi * data.radius * lam)
    t2 = p0 / (64.0 * c0 * kT)
    if not 0.0 < t2 < 1.0:
        return lam, None
    return lam, float(4.0 * kT / (valence * ELEMENTARY_CHARGE) * math.atanh(math.sqrt(t2)))
