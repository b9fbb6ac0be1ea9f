"""Least-squares fits of registered models to one or several data sets (global fits)."""
from __future__ import annotations

import copy
import math
import time
import warnings
from dataclasses import dataclass

import lmfit
import numpy as np

from ...solvers.errors import OutsideModelError
from .errors import FitModelError, IdentifiabilityWarning
from .cache import serial_section
from .scaling import Scaling
from .identifiability import analyse
from .jacobian import fit_dfun, jacobian_at
from .models import get_model
from .parameters import check_parameters, make_parameters

__all__ = ["Dataset", "fit", "guess_parameters", "ON_MODEL_ERROR", "recorded_gaps", "SIGN_SYMMETRIC",
           "fold_sign_symmetric"]

#: Parameters the models see only through an even function: one double-layer potential for both
#: surfaces enters as tanh(e psi / 4 kT)^2, so psi and -psi give the same residual.
SIGN_SYMMETRIC = ("psi",)

#: An offset whose standard error exceeds this fraction of the smallest recorded gap is undetermined.
OFFSET_RESOLUTION = 0.5
#: What a fit does when the model fails at a trial parameter set.
ON_MODEL_ERROR = ("raise", "penalise")


@dataclass(frozen=True, eq=False)
class Dataset:
    """One data set of a (global) fit.

    Parameters
    ----------
    data
        The data (e.g. :class:`~afm_ehd.analysis.fitting.GStarData`).
    model : FitModel or str
        The model (or a registered name, built with default options).
    name : str
        Suffix of this set's own parameters (``offset_<name>``); "" for a
        single set. Names must be distinct identifiers in a global fit.
    local : tuple of str, optional
        Base names that belong to this set alone (default: the model's
        nuisance parameters, i.e. the offset). Add e.g. ``"viscosity"`` for
        sets measured in different liquids; everything else is shared.
    """

    data: object
    model: object
    name: str = ""
    local: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "model", get_model(self.model))
        if not isinstance(self.name, str) or (self.name and not self.name.isidentifier()):
            raise ValueError(f"data set name must be an identifier string (or ''), got {self.name!r}")
        local = self.model.nuisance if self.local is None else tuple(self.local)
        unknown = [b for b in local if b not in self.model.parameter_names()]
        if unknown:
            raise ValueError(f"local parameters {unknown} are not read by model {self.model!r}")
        object.__setattr__(self, "local", local)
        object.__setattr__(self, "data", self.model.check_data(self.data))

    def global_name(self, base: str) -> str:
        """Name of base parameter ``base`` in the fit's Parameters."""
        return f"{base}_{self.name}" if (base in self.local and self.name) else base

    def mapping(self) -> dict:
        """Base name -> global name for every parameter the model reads."""
        return {b: self.global_name(b) for b in self.model.parameter_names()}


def recorded_gaps(data):
    """The recorded gaps [m] of a data set (``gap``, ``separation`` or a curve's heights), or None."""
    for attr in ("gap", "separation"):
        g = getattr(data, attr, None)
        if g is not None:
            return np.asarray(g, dtype=float)
    return None


def _datasets(datasets, model) -> list:
    if isinstance(datasets, Dataset):
        out = [datasets]
    elif isinstance(datasets, (list, tuple)) and datasets and all(isinstance(d, Dataset) for d in datasets):
        out = list(datasets)
        if model is not None:
            raise TypeError("model= is for a single data set; give each Dataset its own model")
    else:
        if model is None:
            raise TypeError("fit needs a Dataset, a list of Datasets, or data with model= "
                            f"(got {type(datasets).__name__} and no model)")
        out = [Dataset(datasets, model)]
    names = [d.name for d in out]
    if len(out) > 1 and (len(set(names)) != len(names) or "" in names):
        raise ValueError(f"data sets of a global fit need distinct, non-empty names, got {names}")
    return out


def guess_parameters(datasets, *, model=None, vary=("E", "offset"), values=None) -> lmfit.Parameters:
    """Parameters with starting values derived from the data.

    Parameters
    ----------
    datasets
        As for :func:`fit`.
    model : FitModel or str, optional
        With a single data set given as raw data.
    vary : sequence of str
        Base names to leave free (``"offset"`` frees every set's offset);
        all others are fixed.
    values : dict, optional
        Known values (or ``dict(value=..., vary=..., min=..., max=...)``
        specs) by global name; they take precedence over guesses.

    Returns
    -------
    lmfit.Parameters
        Every parameter the models read, with default bounds (see
        :data:`~afm_ehd.analysis.fitting.parameters.PARAMETERS`); offsets
        bounded to keep the true gaps positive.
    """
    sets = _datasets(datasets, model)
    values = dict(values or {})
    specs = {}
    for ds in sets:
        mapping = ds.mapping()
        known = {b: (values[g]["value"] if isinstance(values[g], dict) else values[g])
                 for b, g in mapping.items() if g in values and
                 (not isinstance(values[g], dict) or "value" in values[g])}
        guesses = ds.model.guess(ds.data, known)
        data_bounds = ds.model.bounds(ds.data)
        for b, g in mapping.items():
            spec = dict(values[g]) if isinstance(values.get(g), dict) else (
                {"value": values[g]} if g in values else {})
            if "value" not in spec and "expr" not in spec:
                if g in specs:
                    continue
                if b not in guesses:
                    raise ValueError(f"parameter {g!r} needs a value (no guess from the data); pass values={{{g!r}: ...}}")
                spec["value"] = guesses[b]
            spec.setdefault("vary", b in vary)
            gaps = recorded_gaps(ds.data)
            if b == "offset" and gaps is not None and float(np.min(gaps)) > 0:
                dmin, dmax = float(np.min(gaps)), float(np.max(gaps))
                spec.setdefault("min", -0.9 * dmin)
                spec.setdefault("max", dmax)
            if b in data_bounds:
                spec.setdefault("min", data_bounds[b][0])
                spec.setdefault("max", data_bounds[b][1])
            specs.setdefault(g, spec)
    return make_parameters(specs)


def fit(datasets, params: lmfit.Parameters, *, model=None, method: str = "leastsq",
        on_model_error: str = "raise", penalty: float = 1e3, identifiability: bool = True,
        progress: bool = False, **minimize_kws):
    """Fit one or several data sets, sharing parameters, by weighted least squares.

    Parameters
    ----------
    datasets : Dataset, list of Dataset, or data
        What to fit. Raw data (e.g. a GStarData) needs ``model``.
    params : lmfit.Parameters
        Every parameter the models read (global names: ``offset_<set>`` for
        per-set ones); free, fixed, bounded or tied (``expr``) as usual in
        lmfit. :func:`guess_parameters` builds one from the data.
    model : FitModel or str, optional
        Model of a single raw data set (``"gstar"`` needs options, so pass
        an instance, e.g. ``GStarModel(radius=10e-6, wall="layer")``).
    method : str
        lmfit minimiser (``"leastsq"`` Levenberg-Marquardt by default).
    on_model_error : {"raise", "penalise"}
        When the model leaves its range at a trial parameter set (snap-in,
        closed gap -- an :class:`~afm_ehd.OutsideModelError` -- or a
        parameter value the scene rejects): raise :class:`FitModelError`
        naming the values, or return a residual of ``penalty`` standard
        errors -- or 10 times the largest residual seen so far, if that is
        larger -- at every point of that set, which steers the minimiser
        back. The best fit itself must evaluate: otherwise FitModelError.
    penalty : float
        Residual per point of a failed evaluation (> 0).
    identifiability : bool
        Analyse the Jacobian at the solution (see
        :mod:`~afm_ehd.analysis.fitting.identifiability`) and warn.
    progress : bool
        Show a tqdm counter of model evaluations.
    **minimize_kws
        Passed to :class:`lmfit.Minimizer` (and on to the method), e.g.
        ``scale_covar``: True (lmfit's default) scales the covariance -- the
        standard errors and the identifiability analysis -- by the reduced
        chi-square, i.e. the data's errors are taken as known only up to a
        common factor; False takes them as absolute (use it when the errors
        are trusted, e.g. measured; then a reduced chi-square far from 1 says
        the model or the errors are wrong). ``FitResult.scale_covar`` records
        the choice. With ``method="leastsq"`` and models that all provide a
        ``jacobian`` hook (see :mod:`~afm_ehd.analysis.fitting.jacobian`;
        ``GStarModel`` without surface forces), Levenberg-Marquardt uses those
        exact derivatives instead of forward differences (``epsfcn`` then
        plays no part) and the identifiability analysis reuses them;
        ``FitResult.jacobian`` says which was used. A ``Dfun`` passed here wins.

    Returns
    -------
    FitResult
        A free one-potential ``psi`` comes back with the sign of its
        starting value (the data determine only ``|psi|``; see
        :func:`fold_sign_symmetric`).

    Raises
    ------
    ValueError
        No free parameter, missing or unknown parameters, bad options.
    FitModelError
        The model failed (see ``on_model_error``) or returned non-finite values.

    Warns
    -----
    IdentifiabilityWarning
        A free parameter the data do not determine.
    """
    from .result import FitResult

    sets = _datasets(datasets, model)
    check_parameters(params)
    if on_model_error not in ON_MODEL_ERROR:
        raise ValueError(f"on_model_error must be one of {ON_MODEL_ERROR}, got {on_model_error!r}")
    penalty = float(penalty)
    if not (penalty > 0 and math.isfinite(penalty)):
        raise ValueError(f"penalty must be a finite number > 0 (standard errors), got {penalty!r}")
    needed = {g for ds in sets for g in ds.mapping().values()}
    missing = sorted(needed - set(params))
    if missing:
        raise ValueError(f"params lacks {missing} (needed by the models); guess_parameters() fills them from the data")
    unused = sorted(n for n, p in params.items() if n not in needed and p.vary and p.expr is None)
    if unused:
        raise ValueError(f"free parameters {unused} are read by no model; fix or remove them "
                         f"(models read {sorted(needed)})")
    sizes, worst = {}, [0.0]
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(desc="model evaluations", unit="eval")

    def set_residual(ds, k, values, penalise):
        local = {b: float(values[g]) for b, g in ds.mapping().items()}
        try:
            r = ds.model.residual(local, ds.data)
        except (OutsideModelError, ValueError) as exc:
            if penalise and k in sizes:
                # worse than anything seen, so the minimiser never prefers a failed region
                return np.full(sizes[k], max(penalty, 10.0 * worst[0]))
            shown = ", ".join(f"{g} = {values[g]:.6g}" for g in ds.mapping().values())
            where = f" of data set {ds.name!r}" if ds.name else ""
            raise FitModelError(f"the model{where} failed at {shown}: {type(exc).__name__}: {exc}",
                                values={g: values[g] for g in ds.mapping().values()}, dataset=ds.name) from exc
        r = np.asarray(r, dtype=float)
        if not np.all(np.isfinite(r)):
            raise FitModelError(f"the model of data set {ds.name!r} returned non-finite values at "
                                f"{ {g: values[g] for g in ds.mapping().values()} }",
                                values=dict(values), dataset=ds.name)
        sizes.setdefault(k, r.size)
        worst[0] = max(worst[0], float(np.max(np.abs(r))) if r.size else 0.0)
        return r

    def residual_values(values, penalise=False):
        return np.concatenate([set_residual(ds, k, values, penalise) for k, ds in enumerate(sets)])

    scaling = Scaling(params)

    def residual(p):
        if bar is not None:
            bar.update(1)
        return residual_values(scaling.to_si(p.valuesdict()), on_model_error == "penalise")

    t0 = time.perf_counter()
    ident = None
    # One serial section for the minimisation and the identifiability analysis: entering one scans the
    # process's loaded libraries (threadpoolctl), about 2.5 ms of CPU, as long as the whole minimisation
    # of a cheap model (a static force law: 26 evaluations).
    with serial_section():
        residual_values(params.valuesdict())  # the start must evaluate; it also fixes the residual sizes
        # the models' exact Jacobians when all provide them (see .jacobian); otherwise lmfit's differences
        dfun, _ = fit_dfun(sets, scaling, sizes, method, minimize_kws, on_model_error == "penalise")
        scale_covar = bool(minimize_kws.get("scale_covar", True))
        minimizer = lmfit.Minimizer(residual, scaling.internal,
                                    **(minimize_kws if dfun is None else {**minimize_kws, "Dfun": dfun}))
        try:
            internal = minimizer.minimize(method=method)
        finally:
            if bar is not None:
                bar.close()
        fold_sign_symmetric(internal, params)
        # si_result rebinds the attributes it converts and writes into none of them, so a shallow copy
        # keeps `internal` (the scaled result emcee and conf_interval restart from) as it is, without
        # deep-copying its Parameters, covariance and residual.
        result = scaling.si_result(copy.copy(internal))
        best = result.params.valuesdict()
        final = residual_values(best)  # raises FitModelError if the best fit itself fails
        if on_model_error == "penalise" and not np.allclose(final, result.residual, rtol=1e-6, atol=1e-9):
            raise FitModelError("the minimiser ended on a penalised residual (the model fails at the best fit)",
                                values=best)
        seconds = time.perf_counter() - t0
        free = [n for n, p in result.params.items() if p.vary and p.expr is None]
        if identifiability and free:
            scales = {}
            for ds in sets:
                gaps = recorded_gaps(ds.data)
                if gaps is not None and "offset" in ds.mapping() and float(np.min(np.abs(gaps))) > 0:
                    scales[ds.global_name("offset")] = OFFSET_RESOLUTION * float(np.min(np.abs(gaps)))
            bounds = {n: (result.params[n].min, result.params[n].max) for n in free}
            jac = jacobian_at(sets, scaling, best, free, sizes) if dfun is not None else None
            ident = analyse(lambda v: residual_values(v), dict(best), free,
                            max(result.redchi, 1e-300) if scale_covar else 1.0, scales, bounds, jacobian=jac,
                            residual0=final, profile=True)
    if ident is not None:
        _warn(ident, result)
    if not result.errorbars:
        warnings.warn(IdentifiabilityWarning(
            "lmfit could not estimate standard errors (singular covariance): some free parameters are not "
            "determined by the data" + (f" ({', '.join(ident.undetermined)})" if ident and ident.undetermined
                                        else "")), stacklevel=2)
    out = FitResult(minimizer, result, sets, ident, seconds, internal=internal, scaling=scaling)
    out.jacobian, out.scale_covar = ("model" if dfun is not None else "finite differences"), scale_covar
    return out


def fold_sign_symmetric(result, start) -> list:
    """Put each free sign-symmetric parameter (:data:`SIGN_SYMMETRIC`) back on the side it started on.

    The data determine only ``|psi|`` when one potential serves both
    surfaces; a Levenberg-Marquardt step through 0 lands on ``-psi``, an
    equally good minimum, and a reported ``-psi +/- SE`` would miss a
    positive truth by ``2 |psi|``. The model is exactly even in psi, so
    flipping the sign of its value and of its covariances with the other
    parameters is the same solution, expressed in the user's convention (the
    sign of the starting value; 0 counts as positive). A psi that another
    parameter's ``expr`` reads is left alone (the flip would change that
    parameter). Modifies the lmfit ``result`` in place.

    Returns
    -------
    list of str
        The names flipped.
    """
    p = result.params
    tied = " ".join(q.expr for q in p.values() if q.expr)
    flipped = []
    for name in SIGN_SYMMETRIC:
        if name not in p or not p[name].vary or p[name].expr is not None or name in tied:
            continue
        sign = -1.0 if start[name].value < 0 else 1.0
        if p[name].value * sign >= 0 or -p[name].value < p[name].min or -p[name].value > p[name].max:
            continue
        p[name].value = -p[name].value
        if p[name].correl:
            p[name].correl = {k: -c for k, c in p[name].correl.items()}
        for other in p.values():
            if other.name != name and other.correl and name in other.correl:
                other.correl[name] = -other.correl[name]
        names = list(result.var_names)
        if getattr(result, "covar", None) is not None and name in names:
            i = names.index(name)
            result.covar[i, :] *= -1.0
            result.covar[:, i] *= -1.0
        flipped.append(name)
    return flipped


def _warn(ident, result):
    for n in ident.undetermined:
        msg = (f"free parameter {n!r} is not determined by these data (standard error {ident.stderr[n]:.3g} > "
               f"resolution {ident.scales[ident.names.index(n)]:.3g})")
        if n in ident.unreliable:
            ratio = ident.profile["ratio"]
            msg = (f"free parameter {n!r} is not determined by these data as its standard error "
                   f"{ident.stderr[n]:.3g} claims: at nu +/- 2 SE the chi-square "
                   + (f"rises only {ratio:.2g} of the quadratic rise (E and nu lie in a curved valley)" if ratio >= 0
                      else "is lower than at the fit (the minimiser stopped in a valley of E and nu)"))
        if ident.determined and n in ("E", "nu"):
            v, se = ident.combinations[ident.determined]
            msg += (f"; the data determine {ident.determined} = {v:.4g} +/- {se:.2g} Pa -- report "
                    f"result.combination({ident.determined!r}) or fix nu")
        else:
            msg += "; fix it or add data that constrain it"
        warnings.warn(IdentifiabilityWarning(msg), stacklevel=3)
