"""DLVO fit of a static force law with lmfit: Hamaker constant, surface potential(s), Debye length, offset.

Model (Derjaguin, sphere of radius R on a plane, weak-overlap double layer,
the package's own laws :class:`~afm_ehd.VanDerWaals` and
:class:`~afm_ehd.DoubleLayer`):

    F(D) = -A R / (6 (D + delta)^2)
           + 2 pi R lambda 64 c0 kT tanh(e psi1 / 4kT) tanh(e psi2 / 4kT) exp(-(D + delta) / lambda)

with ``c0`` tied to ``lambda`` (1:1 electrolyte, given temperature and
permittivity). What the data can and cannot tell:

* only the product ``tanh(e psi1/4kT) tanh(e psi2/4kT)`` enters, so the sign
  of a symmetric potential is not determined (|psi| is reported), and
  asymmetric potentials need one of them given (``probe_potential=``);
* ``delta`` shifts ``exp(-D/lambda)`` exactly like a change of the
  potential factor, so with a free zero (soft coatings) potential and
  offset are constrained only through the van der Waals part; a strong
  correlation is reported as :class:`UnconstrainedParameterWarning`;
* the Hamaker constant needs data where van der Waals matters, i.e. within a
  few Debye lengths of contact.

Standard errors: lmfit's covariance (scaled by the reduced chi-square)
times the noise correlation length (the larger
of the fit residual's and the baseline residual's integrated
autocorrelation time, :mod:`.noise`), because neighbouring samples of a
force curve are not independent; plus the propagated systematic errors the
law carries (baseline coefficients, viscosity, radius, zero, drag model),
which do not average out over points.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...physics._checks import shown as _shown
from ...physics.surface_forces import DoubleLayer, VanDerWaals
from .errors import UnconstrainedParameterWarning
from .laws import StaticForceLaw
from ...measurements.noise import estimate_noise

__all__ = ["DLVOFit", "fit_dlvo", "dlvo_force"]

# internal units keep lmfit's finite-difference steps sensible: zJ, mV, nm
_SCALE = {"hamaker": 1e-21, "potential": 1e-3, "probe_potential": 1e-3, "debye_length": 1e-9, "offset": 1e-9}
_UNITS = {"hamaker": "J", "potential": "V", "probe_potential": "V", "debye_length": "m", "offset": "m"}


def dlvo_force(separation, radius, hamaker, potential, debye_length, offset=0.0, *, probe_potential=None,
               temperature=298.15, relative_permittivity=78.5):
    """DLVO force [N] of the model above at separations [m] (gap ``D + offset`` must be > 0)."""
    gap = np.asarray(separation, dtype=float) + offset
    psi = potential if probe_potential is None else (probe_potential, potential)
    edl = DoubleLayer(psi, debye_length=debye_length, temperature=temperature,
                      relative_permittivity=relative_permittivity)
    return VanDerWaals(hamaker).derjaguin_force(gap, radius) + edl.derjaguin_force(gap, radius)


@dataclass(frozen=True)
class DLVOFit:
    """Result of :func:`fit_dlvo`.

    Attributes
    ----------
    values, stderr : dict
        Parameter -> value / standard error in SI units (J, V, m); stderr is
        None for fixed parameters or when the covariance is singular.
    correlations : dict
        ``(p, q)`` -> correlation coefficient of the varied parameters.
    concentration, concentration_se : float
        Salt concentration [mol/L] implied by the Debye length, and its SE.
    chi2, redchi : float
        Weighted chi-square and reduced chi-square.
    correlation_length : float
        Residual correlation length [samples] used to inflate the errors.
    warnings : tuple of str
        Messages of the :class:`UnconstrainedParameterWarning` issued.
    radius : float
        Probe radius [m].
    settings : dict
        Fixed inputs (temperature, permittivity, probe potential, ...).
    """

    values: dict
    stderr: dict
    correlations: dict
    concentration: float
    concentration_se: float | None
    chi2: float
    redchi: float
    correlation_length: float
    warnings: tuple
    radius: float
    settings: dict
    lmfit_result: object = field(default=None, repr=False, compare=False)

    def predict(self, separation):
        """Fitted force [N] at separations [m]."""
        v = self.values
        return dlvo_force(separation, self.radius, v["hamaker"], v["potential"], v["debye_length"], v["offset"],
                          probe_potential=self.settings.get("probe_potential"),
                          temperature=self.settings["temperature"],
                          relative_permittivity=self.settings["relative_permittivity"])

    def table(self):
        """Parameters as a DataFrame: ``value, stderr, unit, varied``."""
        import pandas as pd

        rows = [{"parameter": k, "value": v, "stderr": self.stderr.get(k), "unit": _UNITS[k],
                 "varied": self.stderr.get(k) is not None or k in self.settings.get("varied", ())}
                for k, v in self.values.items()]
        rows.append({"parameter": "concentration", "value": self.concentration, "stderr": self.concentration_se,
                     "unit": "mol/L", "varied": False})
        return pd.DataFrame(rows).set_index("parameter")


def fit_dlvo(law: StaticForceLaw, *, hamaker: float = 1e-20, potential: float = 0.05, debye_length: float = 10e-9,
             offset: float = 0.0, concentration: float | None = None, probe_potential: float | None = None,
             fix=(), separation_range=None, temperature: float = 298.15, relative_permittivity: float = 78.5,
             warn: bool = True) -> DLVOFit:
    """Fit the DLVO model to a static force law.

    Parameters
    ----------
    law : StaticForceLaw
        From :func:`static_law` (or binned / a velocity series).
    hamaker, potential, debye_length, offset : float
        Starting values [J, V, m, m]. ``potential`` is the wall's (and, if
        symmetric, the probe's) surface potential.
    concentration : float, optional
        Salt concentration [mol/L]: fixes the Debye length from it.
    probe_potential : float, optional
        Asymmetric case: the probe's potential [V], held fixed (the data
        constrain only the product of the two tanh factors).
    fix : iterable of str
        Parameters held at their starting values (``"hamaker"``,
        ``"potential"``, ``"debye_length"``, ``"offset"``). A law whose zero
        was left free must not fix ``offset`` (ValueError).
    separation_range : (float, float), optional
        Fit only D in this range [m].
    temperature, relative_permittivity : float
        Of the liquid [K, -].
    warn : bool
        Issue :class:`UnconstrainedParameterWarning` (they are also stored).
    """
    import lmfit

    if not isinstance(law, StaticForceLaw):
        raise TypeError(f"law must be a StaticForceLaw, got {type(law).__name__}")
    fix = set(fix)
    unknown = fix - set(_SCALE) - {"probe_potential"}
    if unknown:
        raise ValueError(f"fix holds unknown parameters {sorted(unknown)}; allowed: hamaker, potential, "
                         "debye_length, offset")
    if law.zero.startswith("free") and "offset" in fix:
        raise ValueError(f"curve {law.curve}: its zero of separation was left free, so the offset must be fitted; "
                         "remove 'offset' from fix")
    if concentration is not None:
        debye_length = DoubleLayer(0.0, concentration=concentration, temperature=temperature,
                                   relative_permittivity=relative_permittivity).debye_length
        fix.add("debye_length")
    D, F, S = law.separation, law.force, law.force_se
    G = law.systematic
    if separation_range is not None:
        m = (D >= separation_range[0]) & (D <= separation_range[1])
        D, F, S = D[m], F[m], S[m]
        G = None if G is None else G[m]
    if D.size < 8:
        raise ValueError(f"only {D.size} points to fit in separation_range {_shown(separation_range)}; need >= 8")
    if np.any(S <= 0):
        raise ValueError("force_se must be > 0 everywhere to weight the fit")
    params = lmfit.Parameters()
    params.add("hamaker", hamaker / _SCALE["hamaker"], vary="hamaker" not in fix)
    params.add("potential", abs(potential) / _SCALE["potential"], min=0.0, vary="potential" not in fix)
    params.add("debye_length", debye_length / _SCALE["debye_length"], min=1e-3, vary="debye_length" not in fix)
    # the gap D + offset must stay > 0 at every fitted point
    params.add("offset", offset / _SCALE["offset"], min=(-D.min() + 1e-12) / _SCALE["offset"],
               vary="offset" not in fix)
    settings = {"temperature": temperature, "relative_permittivity": relative_permittivity,
                "probe_potential": probe_potential, "separation_range": separation_range}

    def model(p):
        return dlvo_force(D, law.radius, p["hamaker"] * _SCALE["hamaker"], p["potential"] * _SCALE["potential"],
                          p["debye_length"] * _SCALE["debye_length"], p["offset"] * _SCALE["offset"],
                          probe_potential=probe_potential, temperature=temperature,
                          relative_permittivity=relative_permittivity)

    res = lmfit.minimize(lambda p: (model(p) - F) / S, params, method="least_squares")
    resid = res.residual
    # a fit absorbs the slow part of coloured noise, so its residual under-states the correlation:
    # take the larger of the residual's and the law's own (baseline) estimate
    tau = max(estimate_noise(resid).correlation_length if resid.size >= 16 else 1.0, law.correlation_length)
    names = [k for k, p in res.params.items() if p.vary]
    cov = _covariance(res, names, model, S, G, tau)
    values, stderr = {}, {}
    for k, p in res.params.items():
        values[k] = p.value * _SCALE[k]
        stderr[k] = None
    corr = {}
    if cov is not None:
        sd = np.sqrt(np.diag(cov))
        for i, a in enumerate(names):
            stderr[a] = float(sd[i]) * _SCALE[a]
            for j, b in enumerate(names):
                if a < b:
                    corr[(a, b)] = float(cov[i, j] / (sd[i] * sd[j]))
    lam, lam_se = values["debye_length"], stderr["debye_length"]
    conc = DoubleLayer(0.0, debye_length=lam, temperature=temperature,
                       relative_permittivity=relative_permittivity).concentration
    conc_se = None if lam_se is None else 2.0 * conc * lam_se / lam
    msgs = _constraint_warnings(values, stderr, corr, names, D, lam)
    if warn:
        for p, m in msgs:
            warnings.warn(UnconstrainedParameterWarning(p, m), stacklevel=2)
    settings["varied"] = tuple(names)
    return DLVOFit(values, stderr, corr, conc, conc_se, float(res.chisqr), float(res.redchi), float(tau),
                   tuple(f"{p}: {m}" for p, m in msgs), law.radius, settings, res)


def _covariance(res, names, model, S, G, tau):
    """Parameter covariance (internal units): lmfit's, scaled by the correlation length, plus the systematic part.

    The systematic errors ``G`` (one column per shared error source) move
    every point together; their effect on the parameters is propagated
    linearly, ``J+ G G^T J+^T`` with ``J+`` the weighted least-squares
    pseudo-inverse of the model Jacobian (central differences).
    """
    if res.covar is None or len(names) == 0:
        return None
    order = [res.var_names.index(n) for n in names]
    cov = np.asarray(res.covar)[np.ix_(order, order)] * tau
    if G is None or G.size == 0:
        return cov
    p0 = res.params.copy()
    J = np.empty((S.size, len(names)))
    for j, n in enumerate(names):
        h = 1e-4 * max(abs(p0[n].value), 1e-3)
        up, dn = p0.copy(), p0.copy()
        up[n].value = p0[n].value + h
        dn[n].value = p0[n].value - h
        J[:, j] = (model(up) - model(dn)) / (2 * h)
    Jw = J / S[:, None]
    try:
        pinv = np.linalg.solve(Jw.T @ Jw, Jw.T)
    except np.linalg.LinAlgError:
        return None
    T = pinv @ (G / S[:, None])
    return cov + T @ T.T


def _constraint_warnings(values, stderr, corr, varied, D, lam):
    out = []
    span = f"the data span D = {D.min():.3g} to {D.max():.3g} m, i.e. {D.min() / lam:.2g} to {D.max() / lam:.2g} Debye lengths"
    for p in varied:
        se, v = stderr[p], values[p]
        if se is None:
            out.append((p, f"no standard error (singular covariance): the data do not constrain it; {span}"))
            continue
        scale = lam if p == "offset" else abs(v)
        if not se < 0.5 * scale:
            why = {"hamaker": "van der Waals is below the noise over the fitted range (it matters only within a few "
                              "Debye lengths of contact)",
                   "debye_length": "the fitted range is too short or too noisy to see the exponential decay",
                   "potential": "the double-layer force is below the noise over the fitted range",
                   "offset": "the zero of separation is not pinned by the data"}[p]
            ref = f"a Debye length ({lam:.3g} m)" if p == "offset" else f"half its value ({v:.3g} {_UNITS[p]})"
            out.append((p, f"standard error {se:.3g} {_UNITS[p]} exceeds {ref}: {why}; {span}"))
    for (a, b), c in corr.items():
        if abs(c) > 0.995:
            hint = (" (offset and potential trade off exactly in the double-layer term)"
                    if {a, b} == {"offset", "potential"} else "")
            out.append((f"{a}/{b}", f"correlation {c:.4f}: the data constrain only a combination of the two{hint}"))
    return out
