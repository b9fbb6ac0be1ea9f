"""Fit the parameters of any surface-force law(s) to a static force law (Derjaguin, sphere on a plane).

The model is the sum of the laws' closed-form Derjaguin forces at the gap
``D + offset``,

    F(D) = sum_i law_i.derjaguin_force(D + offset, R),

so every law registered in :data:`afm_ehd.physics.surface_forces.SURFACE_FORCES`
(van der Waals, double layer, hydration, solvation, polymer brush) can be
fitted, alone or combined, without a model of its own. The laws are given
as a template (their current values are the starting values and hold the
parameters that are not varied); the names in ``vary`` select what is
fitted. :func:`~afm_ehd.analysis.forcecurves.fit_dlvo` stays the richer,
DLVO-specific fit (it knows which DLVO parameters trade off); this one is
generic. Standard errors are computed as in :func:`fit_dlvo`: lmfit's
covariance times the residual correlation length, plus the systematic
errors the static law carries.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...physics._checks import shown as _shown
from ...physics.surface_forces import surface_force_from_dict, validate_surface_forces
from .dlvo import _covariance
from .errors import UnconstrainedParameterWarning
from .laws import StaticForceLaw
from ...measurements.noise import estimate_noise

__all__ = ["ForceLawFit", "fit_force_law", "force_law_force"]

_OFFSET_SCALE = 1e-9  # m: lmfit's steps on the offset in nm


def force_law_force(laws, separation, radius, offset=0.0):
    """Sum of the laws' Derjaguin forces [N] at separations [m] (gap ``D + offset`` must be > 0)."""
    gap = np.asarray(separation, dtype=float) + offset
    return sum(np.asarray(f.derjaguin_force(gap, radius), dtype=float) for f in validate_surface_forces(laws, "laws"))


@dataclass(frozen=True)
class ForceLawFit:
    """Result of :func:`fit_force_law`.

    Attributes
    ----------
    laws : tuple
        The fitted surface-force laws (the template with the fitted values).
    values, stderr : dict
        Varied parameter (``"law.parameter"`` or ``"offset"``) -> value /
        standard error [SI units of the parameter]; stderr is None when the
        covariance is singular.
    correlations : dict
        ``(p, q)`` -> correlation coefficient of the varied parameters.
    offset : float
        Zero shift of the separation [m] (fitted or as given).
    chi2, redchi : float
        Weighted chi-square and reduced chi-square.
    correlation_length : float
        Residual correlation length [samples] used to inflate the errors.
    warnings : tuple of str
        Messages of the :class:`UnconstrainedParameterWarning` issued.
    radius : float
        Probe radius [m].
    """

    laws: tuple
    values: dict
    stderr: dict
    correlations: dict
    offset: float
    chi2: float
    redchi: float
    correlation_length: float
    warnings: tuple
    radius: float
    lmfit_result: object = field(default=None, repr=False, compare=False)

    def predict(self, separation):
        """Fitted force [N] at separations [m]."""
        return force_law_force(self.laws, separation, self.radius, self.offset)

    def law(self, name: str):
        """The fitted law registered as ``name`` (e.g. ``"hydration"``)."""
        for f in self.laws:
            if f.name == name:
                return f
        raise KeyError(f"no {name!r} law in this fit; it holds {[f.name for f in self.laws]}")


def _targets(laws, vary):
    """``"law.param"`` -> (law index, param, start value) for every varied name; ValueError listing the choices."""
    if isinstance(vary, str):
        vary = (vary,)
    choices = {}
    for i, f in enumerate(laws):
        for k, v in f.to_dict().items():
            if k != "law" and isinstance(v, (int, float)) and not isinstance(v, bool) and k != "brushes":
                choices[f"{f.name}.{k}"] = (i, k, float(v))
                if len(laws) == 1:
                    choices[k] = (i, k, float(v))
    out = {}
    for name in vary:
        if name == "offset":
            continue
        if not isinstance(name, str) or name not in choices:
            raise ValueError(f"vary holds {_shown(name)}, not a parameter of these laws; allowed: "
                             f"{sorted(set(choices) | {'offset'})}")
        i, k, v = choices[name]
        out[f"{laws[i].name}.{k}"] = (i, k, v)
    return out


def _accepts(law, key, value) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            surface_force_from_dict({**law.to_dict(), key: value})
        return True
    except (TypeError, ValueError):
        return False


def fit_force_law(template, law: StaticForceLaw, vary, *, offset: float = 0.0, separation_range=None,
                  warn: bool = True) -> ForceLawFit:
    """Fit chosen parameters of surface-force law(s) to a static force law.

    Parameters
    ----------
    template : surface-force law or sequence of laws
        E.g. ``Hydration(1e7, 0.3e-9)`` or ``(VanDerWaals(1e-20),
        Solvation(1e7, 0.4e-9, 0.5e-9))``; their values are the starting
        values and hold every parameter not varied.
    law : StaticForceLaw
        The measured static force law (:func:`static_law`, binned, ...).
    vary : str or iterable of str
        Parameters to fit: ``"law.parameter"`` (``"hydration.decay_length"``)
        or, with a single law, the bare parameter name (``"decay_length"``);
        ``"offset"`` fits the zero of separation. A law whose zero was left
        free must vary ``"offset"`` (ValueError otherwise).
    offset : float
        Starting (or fixed) zero shift [m]: the gap is ``D + offset``.
    separation_range : (float, float), optional
        Fit only D in this range [m].
    warn : bool
        Issue :class:`UnconstrainedParameterWarning` for parameters whose
        standard error exceeds half their value (offset: half the smallest
        fitted separation) or that correlate beyond 0.995.

    Returns
    -------
    ForceLawFit

    Raises
    ------
    TypeError
        ``law`` is not a StaticForceLaw, or the template holds no surface-force laws.
    ValueError
        An unknown parameter in ``vary`` (listing the allowed ones), nothing
        to vary, fewer than 8 points, or a non-positive ``force_se``.
    """
    import lmfit

    if not isinstance(law, StaticForceLaw):
        raise TypeError(f"law must be a StaticForceLaw, got {type(law).__name__}")
    laws = validate_surface_forces(template, "template")
    if not laws:
        raise ValueError("template must hold at least one surface-force law")
    targets = _targets(laws, vary)
    vary_offset = "offset" in ((vary,) if isinstance(vary, str) else tuple(vary))
    if not targets and not vary_offset:
        raise ValueError("vary is empty: name at least one parameter to fit")
    if law.zero.startswith("free") and not vary_offset:
        raise ValueError(f"curve {law.curve}: its zero of separation was left free, so the offset must be fitted; "
                         "add 'offset' to vary")
    from ...physics import _checks

    offset = _checks.real_number("offset", offset)
    D, F, S, G = law.separation, law.force, law.force_se, law.systematic
    if separation_range is not None:
        m = (D >= separation_range[0]) & (D <= separation_range[1])
        D, F, S = D[m], F[m], S[m]
        G = None if G is None else G[m]
    if D.size < 8:
        raise ValueError(f"only {D.size} points to fit in separation_range {_shown(separation_range)}; need >= 8")
    if np.any(S <= 0):
        raise ValueError("force_se must be > 0 everywhere to weight the fit")
    if not np.all(D + offset > 0):
        raise ValueError(f"offset = {_shown(offset)} m makes the gap D + offset <= 0 at D = {float(D.min()):.3g} m")
    # positive-only parameters are fitted as logarithms (scale-free steps, never a rejected value); the
    # others (a Hamaker constant, a solvation amplitude) linearly in units of their starting value
    params = lmfit.Parameters()
    keys, form = {}, {}
    for j, (name, (i, k, v)) in enumerate(targets.items()):
        key = f"p{j}"
        keys[key] = name
        if v > 0 and not _accepts(laws[i], k, -v):
            form[key] = ("log", v)
            params.add(key, 0.0)
        else:
            scale = abs(v) if v != 0 else 1.0
            form[key] = ("lin", scale)
            params.add(key, v / scale)
    if vary_offset:
        params.add("offset", offset / _OFFSET_SCALE, min=(-float(D.min()) + 1e-12) / _OFFSET_SCALE)

    def physical(p):
        out = {}
        for key, name in keys.items():
            kind, s = form[key]
            out[name] = s * math.exp(p[key]) if kind == "log" else s * p[key]
        return out

    def build(p):
        vals = physical(p)
        new = [dict(f.to_dict()) for f in laws]
        for name, val in vals.items():
            i, k, _ = targets[name]
            new[i][k] = val
        return tuple(surface_force_from_dict(d) for d in new)

    def model(p):
        off = p["offset"] * _OFFSET_SCALE if vary_offset else offset
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trial values far off the unit table are not the user's input
            return force_law_force(build(p), D, law.radius, off)

    def residual(p):
        try:
            r = (model(p) - F) / S
        except ValueError:  # a trial value the law rejects (e.g. an overflowing pressure): far off
            return np.full(F.size, 1e150)
        return np.where(np.isfinite(r), r, 1e150)

    res = lmfit.minimize(residual, params, method="least_squares")
    resid = res.residual
    tau = max(estimate_noise(resid).correlation_length if resid.size >= 16 else 1.0, law.correlation_length)
    names = [k for k, p in res.params.items() if p.vary]
    cov = _covariance(res, names, model, S, G, tau)
    final = physical(res.params)
    values = dict(final)
    off = res.params["offset"].value * _OFFSET_SCALE if vary_offset else offset
    if vary_offset:
        values["offset"] = off
    stderr = {n: None for n in values}
    corr = {}
    if cov is not None:
        sd = np.sqrt(np.diag(cov))
        label = {**keys, "offset": "offset"}
        for a, ka in enumerate(names):
            na = label[ka]
            if ka == "offset":
                stderr[na] = float(sd[a]) * _OFFSET_SCALE
            elif form[ka][0] == "log":
                stderr[na] = float(sd[a]) * final[na]
            else:
                stderr[na] = float(sd[a]) * form[ka][1]
            for b, kb in enumerate(names):
                if a < b:
                    corr[(na, label[kb])] = float(cov[a, b] / (sd[a] * sd[b]))
    msgs = []
    for n, v in values.items():
        se = stderr[n]
        ref = 0.5 * float(D.min()) if n == "offset" else 0.5 * abs(v)
        if se is None:
            msgs.append((n, "no standard error (singular covariance): the data do not constrain it"))
        elif not se < ref:
            msgs.append((n, f"standard error {se:.3g} exceeds {ref:.3g}: the fitted range or the noise leaves it "
                            f"unconstrained (data span D = {float(D.min()):.3g} to {float(D.max()):.3g} m)"))
    for (a, b), c in corr.items():
        if abs(c) > 0.995:
            msgs.append((f"{a}/{b}", f"correlation {c:.4f}: the data constrain only a combination of the two"))
    if warn:
        for p, m_ in msgs:
            warnings.warn(UnconstrainedParameterWarning(p, m_), stacklevel=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fitted = build(res.params)
    return ForceLawFit(fitted, values, stderr, corr, float(off), float(res.chisqr), float(res.redchi), float(tau),
                       tuple(f"{p}: {m_}" for p, m_ in msgs), law.radius, res)

