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
from .errors import FitModelError, IdentifiabilityWarning, ImplausibleResultWarning
from .cache import serial_section
from .error_model import ERROR_MODELS, sandwich_covariance
from .scaling import Scaling
from .identifiability import POOR_REDCHI, analyse, scaled_jacobian
from .jacobian import EvaluationLog, _as_lmfit_passes, first_step_factor, fit_dfun, jacobian_at
from .models import get_model
from .parameters import PARAMETERS, check_parameters, make_parameters

__all__ = ["Dataset", "fit", "guess_parameters", "ON_MODEL_ERROR", "recorded_gaps", "SIGN_SYMMETRIC",
           "fold_sign_symmetric"]

#: Parameters the models see only through an even function: one double-layer potential for both
#: surfaces enters as tanh(e psi / 4 kT)^2, so psi and -psi give the same residual.
SIGN_SYMMETRIC = ("psi", "sigma")  # sigma: one charge density for both surfaces of the Poisson-Boltzmann law

#: An offset whose standard error exceeds this fraction of the smallest recorded gap is undetermined.
OFFSET_RESOLUTION = 0.5
#: A forward-difference Jacobian recovered from the minimiser's evaluations (see ``EvaluationLog``) serves the
#: identifiability analysis only when its smallest singular value is above this fraction of the largest: the
#: differences' accuracy (MINPACK's step, sqrt(epsfcn) = 1e-5 of each value) with a margin; a nearly null
#: direction is left to the analysis' own central differences, which tell it from an exactly null one.
REUSED_RCOND = 1e-4
#: Memory the evaluation log may hold (residual arrays) [bytes].
LOG_BYTES = 64e6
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
        errors: str = "model", progress: bool = False, first_step: float | None = None, **minimize_kws):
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
        :mod:`~afm_ehd.analysis.fitting.identifiability`) and warn. Without
        model derivatives it takes central differences there (2 runs per free
        parameter) unless the minimiser's last forward-difference Jacobian was
        taken at exactly the solution (``method="least_squares"`` does;
        Levenberg-Marquardt's is one iterate earlier unless its last step was
        rejected): then that one serves, with no model run. A point the
        minimiser already ran (lmfit's re-evaluation of its best) is never run again.
    errors : {"model", "independent"}
        The error model of the standard errors: ``"model"`` (default) uses
        what each model declares for its data (``FitModel.errors``: noise
        correlated over several samples, systematic errors shared by all
        points; see :mod:`~afm_ehd.analysis.fitting.error_model`), which
        for models that declare nothing is lmfit's covariance;
        ``"independent"`` takes lmfit's covariance as it is.
    progress : bool
        Show a tqdm counter of model evaluations.
    first_step : float, optional
        With ``method="leastsq"`` and model Jacobians: bound
        Levenberg-Marquardt's first step to this fraction of the start's
        residual norm (MINPACK's scaled norm) when the Gauss-Newton step
        from the start leaves a bound, instead of MINPACK's ``factor``,
        which lmfit's bound transforms make meaningless (see
        :func:`~afm_ehd.analysis.fitting.jacobian.first_step_factor`;
        :data:`~afm_ehd.analysis.fitting.jacobian.FIRST_STEP` = 0.5 halves
        the time of a thin-layer G* fit whose first trial went 64 times
        below the start). Off by default: on layers where E and nu are not
        separately determined (L / D_c = 0.1, nu = 0.5) the bounded path can
        creep along the valley for hundreds of evaluations where MINPACK's
        jumps to a bound in a dozen. Ignored without model Jacobians; a
        ``factor`` passed in ``minimize_kws`` wins.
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
        ``GStarModel`` without surface forces, ``ForceCurveModel`` through the
        forward sensitivities of the time-domain run), Levenberg-Marquardt uses those
        exact derivatives instead of forward differences (``epsfcn`` then
        plays no part) and the identifiability analysis reuses them;
        ``FitResult.jacobian`` says which was used. A ``Dfun`` passed here wins.
        With them ``first_step`` can bound the first step.

    Returns
    -------
    FitResult
        A free one-potential ``psi`` comes back with the sign of its
        starting value (the data determine only ``|psi|``; see
        :func:`fold_sign_symmetric`).

    Raises
    ------
    ValueError
        No free parameter, missing or unknown parameters, bad options, or
        no degrees of freedom (no more points than free parameters; with
        ``scale_covar=False`` as many points as free parameters are allowed).
    FitModelError
        The model failed (see ``on_model_error``) or returned non-finite values.

    Warns
    -----
    IdentifiabilityWarning
        A free parameter the data do not determine.
    ImplausibleResultWarning
        A free parameter ends on one of its bounds; models add their own
        checks (``FitModel.check_result``, e.g. the ``"dlvo"`` model's sign of
        A and Debye length against the stated salt). All messages are kept
        in ``FitResult.warnings``.
    """
    from .result import FitResult

    sets = _datasets(datasets, model)
    penalty = _checked_arguments(sets, params, errors, on_model_error, penalty)
    if first_step is not None and not (isinstance(first_step, (int, float)) and not isinstance(first_step, bool)
                                       and 0.0 < first_step < math.inf):
        raise ValueError(f"first_step must be a finite number > 0 (a fraction of the start's residual norm) or "
                         f"None, got {first_step!r}")
    objective = _Objective(sets, params, penalty, on_model_error, progress)
    scaling, sizes, residual_values = objective.scaling, objective.sizes, objective.residual_values

    t0 = time.perf_counter()
    ident = None
    # One serial section for the minimisation and the identifiability analysis: entering one scans the
    # process's loaded libraries (threadpoolctl), about 2.5 ms of CPU, as long as the whole minimisation
    # of a cheap model (a static force law: 26 evaluations).
    with serial_section():
        minimizer, internal, dfun = _minimise(objective, sets, params, method, minimize_kws, first_step,
                                              on_model_error)
        scale_covar = bool(minimize_kws.get("scale_covar", True))
        fold_sign_symmetric(internal, params, names=tuple(
            n for n in SIGN_SYMMETRIC if all(n in ds.model.sign_symmetric for ds in sets)))
        # si_result rebinds the attributes it converts and writes into none of them, so a shallow copy
        # keeps `internal` (the scaled result emcee and conf_interval restart from) as it is, without
        # deep-copying its Parameters, covariance and residual.
        result = scaling.si_result(copy.copy(internal))
        best = result.params.valuesdict()
        final = objective.log.lookup(best)  # the minimiser's own run there (never a penalised one), else:
        if final is None:
            final = residual_values(best)  # raises FitModelError if the best fit itself fails
        free = [n for n, p in result.params.items() if p.vary and p.expr is None]
        # d r / d theta [SI] at the best fit without a model run: the models' own, or the minimiser's last
        # differences when they were taken there (else None: the analysis and the error model difference anew)
        jac = None
        if dfun is not None:
            if identifiability and free:
                jac = jacobian_at(sets, scaling, best, free, sizes, getattr(dfun, "memo", None))
        else:
            jac = _reused_jacobian(objective.log, best, free)
        if on_model_error == "penalise" and not np.allclose(final, result.residual, rtol=1e-6, atol=1e-9):
            raise FitModelError("the minimiser ended on a penalised residual (the model fails at the best fit)",
                                values=best)
        error_model = _apply_error_model(sets, errors, final, sizes, residual_values, best, result, internal,
                                         scaling, scale_covar, jac)
        seconds = time.perf_counter() - t0
        if identifiability and free:
            scales = _offset_scales(sets)
            bounds = {n: (result.params[n].min, result.params[n].max) for n in free}
            ident = analyse(lambda v: residual_values(v), dict(best), free,
                            max(result.redchi, 1e-300) if scale_covar else 1.0, scales, bounds, jacobian=jac,
                            residual0=final, profile=True)
    # the kept minimiser's residual holds the log: drop it, or every FitResult a force map keeps would
    # hold its last evaluations (36 residuals of an 8800-sample curve: 2.5 MB)
    objective.log = None
    if ident is not None:
        _warn(ident, result)  # (its stacklevel: fit's caller)
    found = _emit_warnings(ident, result, sets, scaling)
    out = FitResult(minimizer, result, sets, ident, seconds, internal=internal, scaling=scaling,
                    warnings=tuple(str(w) for w in found), error_model=error_model)
    out.jacobian, out.scale_covar = ("model" if dfun is not None else "finite differences"), scale_covar
    return out


def _minimise(objective, sets, params, method, minimize_kws, first_step, on_model_error):
    """:func:`fit`'s minimisation from the start (evaluated and logged first): (minimizer, its scaled result,
    the models' Jacobian or None)."""
    scaling, sizes, residual_values = objective.scaling, objective.sizes, objective.residual_values
    # the start as lmfit hands it to the residual and Dfun (through its bound transform and back: a bounded
    # value comes back an ulp or so off the user's), so that MINPACK's first evaluation is this one, from
    # the log, and the start's model Jacobian follows a prediction at exactly its point (the G* model keeps
    # its factorised systems by parameter vector)
    start = scaling.to_si(_as_lmfit_passes(scaling.internal))
    r0 = residual_values(start)  # the start must evaluate; it also fixes the residual sizes
    _check_degrees_of_freedom(sum(sizes.values()), params, minimize_kws.get("scale_covar", True))
    free0 = [n for n, p in params.items() if p.vary and p.expr is None]
    size = max(len(free0) + 2, min(4 * len(free0) + 20, int(LOG_BYTES // (8 * sum(sizes.values())))))
    log = objective.log = EvaluationLog(params, free0, size)
    log.add(start, r0)  # where lmfit starts (twice: its checks and MINPACK's)
    # the models' exact Jacobians when all provide them (see .jacobian); otherwise lmfit's differences
    dfun, _ = fit_dfun(sets, scaling, sizes, method, minimize_kws, on_model_error == "penalise")
    minimizer = lmfit.Minimizer(objective.residual, scaling.internal,
                                **(minimize_kws if dfun is None else {**minimize_kws, "Dfun": dfun}))
    # Levenberg-Marquardt's first step bounded by the start's residual (see first_step_factor), for this
    # minimisation only (conf_interval's refits keep MINPACK's default); a factor passed here wins
    bound = {}
    if first_step is not None and dfun is not None and "factor" not in minimize_kws:
        factor = first_step_factor(scaling, dfun.start, r0, float(first_step))
        bound = {} if factor is None else {"factor": factor}
    try:
        internal = minimizer.minimize(method=method, **bound)
    finally:
        if objective.bar is not None:
            objective.bar.close()
    return minimizer, internal, dfun


def _emit_warnings(ident, result, sets, scaling):
    """Warn of :func:`fit`'s findings after the identifiability analysis's (bounds, models, no standard errors);
    the bound and model warnings, for the result."""
    found = _bound_warnings(result, scaling) + _model_warnings(sets, result)
    for w in found:
        warnings.warn(w, stacklevel=3)
    if not result.errorbars:
        warnings.warn(IdentifiabilityWarning(
            "lmfit could not estimate standard errors (singular covariance): some free parameters are not "
            "determined by the data" + (f" ({', '.join(ident.undetermined)})" if ident and ident.undetermined
                                        else "")), stacklevel=3)
    return found


def _checked_arguments(sets, params, errors, on_model_error, penalty) -> float:
    """The options and parameters of :func:`fit` checked against the models; the penalty [SE]."""
    check_parameters(params)
    if errors not in ERROR_MODELS:
        raise ValueError(f"errors must be one of {ERROR_MODELS}, got {errors!r}")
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
    return penalty


class _Objective:
    """The weighted residual of every data set: checked, penalised where a model fails (``on_model_error``),
    looked up in the evaluation log before a model runs; the residual sizes and the progress bar."""

    def __init__(self, sets, params, penalty, on_model_error, progress):
        self.sets, self.penalty, self.penalise = sets, penalty, on_model_error == "penalise"
        self.sizes, self.worst, self.penalised = {}, 0.0, 0
        self.scaling = Scaling(params)
        self.log = None  # set once the start has evaluated; dropped after the fit (see fit)
        self.bar = None
        if progress:
            from afm_ehd._core.progress import tqdm
            self.bar = tqdm(desc="model evaluations", unit="eval")

    def set_residual(self, ds, k, values, penalise):
        local = {b: float(values[g]) for b, g in ds.mapping().items()}
        try:
            r = ds.model.residual(local, ds.data)
        except (OutsideModelError, ValueError) as exc:
            if penalise and k in self.sizes:
                self.penalised += 1
                # worse than anything seen, so the minimiser never prefers a failed region
                return np.full(self.sizes[k], max(self.penalty, 10.0 * self.worst))
            shown = ", ".join(f"{g} = {values[g]:.6g}" for g in ds.mapping().values())
            where = f" of data set {ds.name!r}" if ds.name else ""
            raise FitModelError(f"the model{where} failed at {shown}: {type(exc).__name__}: {exc}",
                                values={g: values[g] for g in ds.mapping().values()}, dataset=ds.name) from exc
        r = np.asarray(r, dtype=float)
        if not np.all(np.isfinite(r)):
            raise FitModelError(f"the model of data set {ds.name!r} returned non-finite values at "
                                f"{ {g: values[g] for g in ds.mapping().values()} }",
                                values=dict(values), dataset=ds.name)
        self.sizes.setdefault(k, r.size)
        self.worst = max(self.worst, float(np.max(np.abs(r))) if r.size else 0.0)
        return r

    def residual_values(self, values, penalise=False):
        return np.concatenate([self.set_residual(ds, k, values, penalise) for k, ds in enumerate(self.sets)])

    def residual(self, p):
        """The minimiser's objective: lmfit Parameters (scaled) -> residual."""
        values = self.scaling.to_si(p.valuesdict())
        hit = None if self.log is None else self.log.lookup(values)  # (no log after the fit: emcee, conf_interval)
        if hit is not None:
            return hit
        if self.bar is not None:
            self.bar.update(1)
        before = self.penalised
        r = self.residual_values(values, self.penalise)
        if self.penalised == before and self.log is not None:
            self.log.add(values, r)
        return r


def _offset_scales(sets) -> dict:
    """Resolution [m] of each data set's gap offset: a fraction of its smallest recorded gap."""
    scales = {}
    for ds in sets:
        gaps = recorded_gaps(ds.data)
        if gaps is not None and "offset" in ds.mapping() and float(np.min(np.abs(gaps))) > 0:
            scales[ds.global_name("offset")] = OFFSET_RESOLUTION * float(np.min(np.abs(gaps)))
    return scales


def _reused_jacobian(log, best, free):
    """The minimiser's last forward-difference Jacobian [SI], columns in the order of ``free``, when it was
    taken at exactly the best-fit values and is well conditioned (:data:`REUSED_RCOND`); else None.

    Levenberg-Marquardt (``leastsq``) takes it one iterate before the end unless its last trial step was
    rejected; ``least_squares`` takes it at the solution.
    """
    got = log.forward_jacobian()
    if got is None or list(log.free) != list(free):
        return None
    point, J = got
    if log.key(point) != log.key(best) or not np.all(np.isfinite(J)):
        return None
    s = np.linalg.svd(J / np.maximum(np.linalg.norm(J, axis=0), 1e-300), compute_uv=False)
    return J if s.size and s[-1] > REUSED_RCOND * s[0] else None


def _check_degrees_of_freedom(points: int, params, scale_covar) -> None:
    """ValueError when the data cannot determine the free parameters and their errors.

    With as many points as free parameters the model can pass through every
    point: the residual is zero, so a covariance scaled by the reduced
    chi-square (0 / 0 degrees of freedom) says nothing, and lmfit would report
    standard errors of round-off size. Fewer points leave directions free.
    """
    free = [n for n, p in params.items() if p.vary and p.expr is None]
    if points < len(free) or (scale_covar and points == len(free)):
        need = len(free) + (1 if scale_covar else 0)
        raise ValueError(
            f"{points} data point(s) for {len(free)} free parameter(s) ({', '.join(free)}): no degrees of freedom "
            f"left to estimate the errors; need at least {need} points, fewer free parameters"
            + (", or scale_covar=False with errors known absolutely" if scale_covar and points == len(free) else ""))


def _apply_error_model(sets, errors, residual, sizes, residual_values, best, result, internal, scaling,
                       scale_covar, jacobian=None) -> dict:
    """Replace lmfit's covariance by the models' error model (see :mod:`.error_model`); a summary dict."""
    declared = [ds.model.errors(ds.data) if errors == "model" else None for ds in sets]
    names = list(result.var_names)
    if all(d is None for d in declared) or not names or getattr(result, "covar", None) is None:
        return {"errors": "independent", "scale_covar": bool(scale_covar)}
    lengths, blocks, taus, start = [], [], {}, 0
    for k, (ds, d) in enumerate(zip(sets, declared)):
        r = residual[start:start + sizes[k]]
        tau = 1.0 if d is None else d.effective_length(r)
        taus[ds.name] = tau
        lengths.append(np.full(r.size, tau))
        g = None if d is None else d.systematic
        blocks.append((start, r.size, g))
        start += r.size
    m = sum(g.shape[1] for _, _, g in blocks if g is not None)
    G = None
    if m:
        G = np.zeros((residual.size, m))
        col = 0
        for s0, n, g in blocks:
            if g is not None:
                if g.shape[0] != n:
                    raise ValueError(f"a model's systematic errors have {g.shape[0]} rows for {n} residuals")
                G[s0:s0 + n, col:col + g.shape[1]] = g
                col += g.shape[1]
    summary = {"errors": "model", "scale_covar": bool(scale_covar), "correlation_length": taus,
               "systematic_sources": int(m)}
    same = len(set(taus.values())) == 1
    if G is None and same and next(iter(taus.values())) == 1.0:
        return summary  # the sandwich is lmfit's covariance: nothing to change
    scales = np.array([scaling.scale_of(n) for n in names])
    if G is None and same:
        # one correlation length for every point: the sandwich is lmfit's covariance times it, no Jacobian needed
        cov_u = np.asarray(internal.covar, dtype=float) * next(iter(taus.values()))
    else:
        bounds = {n: (result.params[n].min, result.params[n].max) for n in names}
        if jacobian is not None:  # d r / d theta [SI] at best, columns in the order of the free names
            J = np.asarray(jacobian, dtype=float) * scales[None, :]
        else:
            J = scaled_jacobian(residual_values, dict(best), names, scales, bounds)
        factor = float(result.redchi) if scale_covar else 1.0
        cov_u = sandwich_covariance(J, np.concatenate(lengths), G, factor)
    if cov_u is None:
        return {"errors": "independent", "scale_covar": bool(scale_covar),
                "note": "the error model's covariance is singular; lmfit's is kept"}
    # the scaled result first, then the SI one from it by the same arithmetic as Scaling.si_result, so that
    # converting the kept scaled result again gives the same floats
    sd = np.sqrt(np.diag(cov_u))
    internal.covar = cov_u
    for i, n in enumerate(names):
        p = internal.params[n]
        p.stderr = float(sd[i])
        p.correl = {o: float(cov_u[i, j] / (sd[i] * sd[j])) for j, o in enumerate(names)
                    if j != i and sd[i] > 0 and sd[j] > 0}
        q = result.params[n]
        q.stderr = p.stderr * scaling.scale_of(n)
        q.correl = dict(p.correl)
    result.covar = cov_u * np.outer(scales, scales)
    for res in (internal, result):
        for p in res.params.values():
            if p.expr is not None:
                p.stderr = None
        res.uvars = res.params.create_uvars(covar=res.covar)
    return summary


def _bound_warnings(result, scaling) -> list:
    """An ImplausibleResultWarning for each free parameter that ended on one of its bounds."""
    out = []
    for n, p in result.params.items():
        if not p.vary or p.expr is not None:
            continue
        for side, b in (("lower", p.min), ("upper", p.max)):
            # lmfit's bound transform reaches a bound only to within round-off of the internal variable
            if math.isfinite(b) and abs(p.value - b) <= 1e-7 * max(abs(b), scaling.scale_of(n)):
                out.append(ImplausibleResultWarning(
                    n, f"ended on its {side} bound {b:.6g}: the minimiser was stopped there, so the value is the "
                       "bound's and its standard error means nothing; widen the bound, fix the parameter, or "
                       "check the model against the data"))
    return out


def _model_warnings(sets, result) -> list:
    values, stderr, corr = result.params.valuesdict(), {}, {}
    for n, p in result.params.items():
        stderr[n] = p.stderr if (p.vary and p.expr is None) else None
        for o, c in (p.correl or {}).items():
            corr[(n, o)] = c
    out = []
    for ds in sets:
        back = {g: b for b, g in ds.mapping().items()}
        local_v = {b: float(values[g]) for b, g in ds.mapping().items()}
        local_se = {b: stderr.get(g) for b, g in ds.mapping().items()}
        local_c = {(back[a], back[b]): c for (a, b), c in corr.items() if a in back and b in back}
        out.extend(ds.model.check_result(local_v, local_se, local_c, ds.data))
    return out


def fold_sign_symmetric(result, start, names=SIGN_SYMMETRIC) -> list:
    """Put each free sign-symmetric parameter (:data:`SIGN_SYMMETRIC`) back on the side it started on.

    The data determine only ``|psi|`` when one potential serves both
    surfaces; a Levenberg-Marquardt step through 0 lands on ``-psi``, an
    equally good minimum, and a reported ``-psi +/- SE`` would miss a
    positive truth by ``2 |psi|``. The model is exactly even in psi, so
    flipping the sign of its value and of its covariances with the other
    parameters is the same solution, expressed in the user's convention (the
    sign of the starting value; 0 counts as positive). A psi that another
    parameter's ``expr`` reads is left alone (the flip would change that
    parameter). Only ``names`` are folded: :func:`fit` passes those every model declares even
    (``FitModel.sign_symmetric``; an asymmetric electrolyte's ``psi`` is not). Modifies the lmfit ``result``
    in place.

    Returns
    -------
    list of str
        The names flipped.
    """
    p = result.params
    tied = " ".join(q.expr for q in p.values() if q.expr)
    flipped = []
    for name in names:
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
        elif ident.on_bound and n in ("E", "nu") and "E" in ident.names and "nu" in ident.names:
            msg += _at_bound_note(ident, result)
        else:
            msg += "; fix it or add data that constrain it"
        warnings.warn(IdentifiabilityWarning(msg), stacklevel=3)




def _at_bound_note(ident, result) -> str:
    """What a fit of E and nu ended on a bound does say: which bound, what that means for the layer, and the
    other free parameters with the bounded ones held there -- never a combination (its error would be that of a
    point the data push beyond the bound; a combination infinite at the truth, M at nu = 1/2, was named so)."""
    parts = []
    for name, (side, b) in ident.on_bound.items():
        what = f"{name} = {result.params[name].value:.4g} ends on its {side} bound {b:.6g}"
        if name == "nu" and b == 0.5:
            what += " (the layer behaves as incompressible: M is infinite there, G = E/3)"
        parts.append(what)
    msg = "; " + ", ".join(parts) + ", so no combination of E and nu is named"
    held = [(k, v, se) for k, (v, se) in ident.held.items() if k in ("E", "nu")]
    shown = ", ".join(f"{k} = {v:.4g} +/- {se:.2g}" + (" Pa" if k == "E" else "") for k, v, se in held)
    if held:
        msg += f"; with {' and '.join(ident.on_bound)} held there the data give {shown}"
        E_held = dict((k, (v, se)) for k, v, se in held).get("E")
        if E_held is not None and not E_held[1] <= PARAMETERS["E"].resolution * abs(E_held[0]):
            msg += " (E not determined either)"
    redchi = float(getattr(result, "redchi", math.nan))
    if redchi > POOR_REDCHI:
        msg += (f"; the reduced chi-square is {redchi:.3g}: if the errors are right, the model at this bound does "
                "not describe the data (a wrong minimum) -- start the fit from nu near the other bound, or fix nu")
    else:
        msg += "; fix nu at the bound (or another known value) and report E"
    return msg
