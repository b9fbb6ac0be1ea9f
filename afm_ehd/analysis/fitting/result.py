"""The result of a fit: lmfit's MinimizerResult kept whole, plus plots and identifiability."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import lmfit
import numpy as np

from .parameters import COMBINATIONS, PARAMETERS, _base_name, combination_value

__all__ = ["FitResult", "FitSummary"]


class FitResult:
    """A thin wrapper around :class:`lmfit.minimizer.MinimizerResult`.

    Attributes
    ----------
    result : lmfit.minimizer.MinimizerResult
        lmfit's own result: ``params``, ``residual``, ``chisqr``, ``redchi``,
        ``covar``, ``nfev``, ``success``, ... (standard errors are scaled by
        the reduced chi-square unless the fit passed ``scale_covar=False``;
        see :attr:`scale_covar`).
    minimizer : lmfit.Minimizer
        For :meth:`conf_interval` and :meth:`sample`. It works on scaled
        parameters (see :mod:`afm_ehd.analysis.fitting.scaling`); use
        those methods rather than calling it directly.
    datasets : list of Dataset
    identifiability : Identifiability or None
        See :mod:`afm_ehd.analysis.fitting.identifiability`.
    seconds : float
        Wall time of the fit [s].
    warnings : tuple of str
        Messages of the warnings the fit issued about its result (a
        parameter on a bound, an implausible value, a parameter the data do
        not constrain), so they travel with the result.
    error_model : dict
        How the standard errors were computed: ``errors`` (``"model"``: the
        models' declared correlated/systematic errors, see
        :mod:`~afm_ehd.analysis.fitting.error_model`; ``"independent"``:
        lmfit's covariance), ``scale_covar`` (True: scaled by the reduced
        chi-square; False: the data's errors taken as absolute) and, for
        ``"model"``, the ``correlation_length`` used per data set and the
        number of ``systematic_sources``.
    jacobian : {"model", "finite differences"}
        Where the minimiser's (and the identifiability analysis's) Jacobian
        came from: the models' exact ``jacobian`` hooks or differences.
    scale_covar : bool
        True: the covariance (standard errors) is scaled by the reduced
        chi-square (lmfit's default); False: the data's errors are taken as absolute.
    """

    jacobian = "finite differences"
    scale_covar = True

    def __init__(self, minimizer, result, datasets, identifiability, seconds, *, internal=None, scaling=None,
                 warnings=(), error_model=None):
        self.minimizer = minimizer
        self._internal = internal if internal is not None else result
        self._scaling = scaling
        self.result = result
        self.datasets = list(datasets)
        self.identifiability = identifiability
        self.seconds = float(seconds)
        self.warnings = tuple(warnings)
        self.error_model = dict(error_model or {"errors": "independent", "scale_covar": True})
        self.posterior = None

    # -- lmfit's quantities -----------------------------------------------------------
    @property
    def params(self) -> lmfit.Parameters:
        """Best-fit Parameters (values, ``stderr``, ``correl``)."""
        return self.result.params

    @property
    def values(self) -> dict:
        """Best-fit values [SI] by name."""
        return dict(self.result.params.valuesdict())

    def table(self):
        """Every parameter as a DataFrame: ``value, stderr, unit, status`` (free, fixed or tied), SI units."""
        import pandas as pd

        rows = []
        for n, p in self.params.items():
            status = "tied" if p.expr is not None else ("free" if p.vary else "fixed")
            base = _base_name(n)
            rows.append({"parameter": n, "value": p.value,
                         "stderr": p.stderr if status != "fixed" and p.stderr is not None else math.nan,
                         "unit": PARAMETERS[base].unit if base in PARAMETERS else "", "status": status})
        return pd.DataFrame(rows).set_index("parameter")

    def predict(self, *args, dataset=0, **kws):
        """The fitted model of one data set: ``model.predict(best values, data, *args, **kws)``.

        Parameters
        ----------
        *args, **kws
            Passed to the model's ``predict`` (the force-law models take
            separations [m] to evaluate at; without them, the data's own).
        dataset : int or str
            Which data set of a global fit (index or name).
        """
        if isinstance(dataset, str):
            found = [ds for ds in self.datasets if ds.name == dataset]
            if not found:
                raise KeyError(f"no data set named {dataset!r}; the fit has {[d.name for d in self.datasets]}")
            ds = found[0]
        else:
            ds = self.datasets[dataset]
        if not hasattr(ds.model, "predict"):
            raise TypeError(f"model {ds.model.name!r} has no predict method")
        return ds.model.predict(self._local(ds), ds.data, *args, **kws)

    @property
    def stderr(self) -> dict:
        """Standard errors [SI] of the free parameters (nan where lmfit has none)."""
        return {n: (p.stderr if p.stderr is not None else math.nan) for n, p in self.result.params.items()
                if p.vary and p.expr is None}

    @property
    def correlations(self) -> dict:
        """``(a, b) -> correlation`` of the free parameters."""
        out = {}
        for n, p in self.result.params.items():
            for m, c in (p.correl or {}).items():
                out[(n, m)] = float(c)
        return out

    @property
    def residual(self) -> np.ndarray:
        """Weighted residuals ``(model - data) / error`` at the best fit, all sets concatenated."""
        return np.asarray(self.result.residual)

    @property
    def chisqr(self) -> float:
        return float(self.result.chisqr)

    @property
    def redchi(self) -> float:
        return float(self.result.redchi)

    @property
    def nfev(self) -> int:
        return int(self.result.nfev)

    def fit_report(self, **kws) -> str:
        """lmfit's fit report, followed by the identifiability summary."""
        text = lmfit.fit_report(self.result, **kws)
        text += f"\n[[Timing]]\n    {self.seconds:.3g} s, {self.nfev} function evaluations"
        em = self.error_model
        how = "scaled by the reduced chi-square" if em.get("scale_covar", True) else "taken as absolute"
        text += f"\n[[Error model]]\n    {em.get('errors')}; the data's errors {how}"
        if em.get("correlation_length"):
            text += ("\n    correlation length [samples]: "
                     + ", ".join(f"{k or 'data'} {v:.3g}" for k, v in em["correlation_length"].items())
                     + f"; systematic sources: {em.get('systematic_sources', 0)}")
        if self.warnings:
            text += "\n[[Warnings]]\n" + "\n".join("    " + w for w in self.warnings)
        if self.identifiability is not None:
            text += "\n[[Identifiability]]\n" + "\n".join("    " + line for line in
                                                        self.identifiability.report().splitlines())
        return text

    def conf_interval(self, **kws):
        """:func:`lmfit.conf_interval` (profile-likelihood intervals) at the solution, in SI.

        Returns ``{name: [(probability, value [SI]), ...]}`` as lmfit does.
        """
        ci = lmfit.conf_interval(self.minimizer, self._internal, **kws)
        s = self._scaling.scale_of if self._scaling is not None else (lambda n: 1.0)
        return {n: [(prob, v * s(n)) for prob, v in rows] for n, rows in ci.items()}

    # -- combinations --------------------------------------------------------------------
    def combination(self, name: str | None = None) -> tuple[float, float]:
        """Value and standard error [Pa] of an elastic combination.

        Parameters
        ----------
        name : {"E*", "M", "G", "E"}, optional
            Default: the combination the data determine best
            (``identifiability.determined``; ``"E"`` if E and nu are not both free).

        Returns
        -------
        (value, stderr) : tuple of float
            With nu fixed, the error is E's propagated; with both free, from the
            Jacobian covariance (:class:`Identifiability`).
        """
        ident = self.identifiability
        if name is None:
            name = ident.determined if ident is not None and ident.determined else "E"
        if name not in COMBINATIONS:
            raise ValueError(f"combination must be one of {sorted(COMBINATIONS)}, got {name!r}")
        v = self.values
        if "E" not in v or "nu" not in v:
            raise ValueError("combinations need E and nu among the parameters")
        value = combination_value(name, v["E"], v["nu"])
        if ident is not None and name in ident.combinations:
            return ident.combinations[name][0], ident.combinations[name][1]
        se_E = self.stderr.get("E", 0.0)
        if self.params["nu"].vary:
            return value, math.nan
        return value, float(value * se_E / v["E"]) if math.isfinite(se_E) else math.nan

    # -- model and plots ----------------------------------------------------------------
    def _local(self, ds) -> dict:
        v = self.values
        return {b: float(v[g]) for b, g in ds.mapping().items()}

    def residuals_by_set(self) -> dict:
        """Set name -> weighted residual array at the best fit."""
        return {ds.name: ds.model.residual(self._local(ds), ds.data) for ds in self.datasets}

    def plot(self, path=None, *, figsize=None):
        """Figure with data and model (top) and normalised residuals (bottom), one column per set.

        Parameters
        ----------
        path : str or path-like, optional
            Also save the figure there (format from the suffix).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        n = len(self.datasets)
        fig, axes = plt.subplots(2, n, figsize=figsize or (5.0 * n, 5.5), sharex="col", squeeze=False,
                                 gridspec_kw={"height_ratios": [3, 1]})
        for j, ds in enumerate(self.datasets):
            label = f"{ds.model.name}" + (f" -- {ds.name}" if ds.name else "")
            ds.model.plot((axes[0, j], axes[1, j]), ds.data, self._local(ds), label=label)
        free = [n for n, p in self.params.items() if p.vary and p.expr is None]
        parts = [_fmt(n, self.values[n], self.stderr.get(n)) for n in free] + [f"reduced chi-square {self.redchi:.3g}"]
        per_line = max(1, 2 * n)
        text = "\n".join(", ".join(parts[i:i + per_line]) for i in range(0, len(parts), per_line))
        fig.suptitle(text, fontsize=8)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig

    # -- posterior sampling ---------------------------------------------------------------
    def sample(self, *, steps: int = 1000, nwalkers: int | None = None, burn: int = 200, thin: int = 1,
               seed=None, progress: bool = False):
        """Posterior samples with lmfit's emcee interface (needs the ``mcmc`` extra: ``pip install afm_ehd[mcmc]``).

        The residuals are already weighted by the data's errors
        (``is_weighted=True``); flat priors within the parameter bounds.

        Parameters
        ----------
        steps, nwalkers, burn, thin : int
            emcee chain controls (``nwalkers`` defaults to max(2 x free, 10), even).
        seed : int, optional
            Seed of emcee's random numbers.

        Returns
        -------
        lmfit.minimizer.MinimizerResult
            With ``flatchain`` (pandas DataFrame of samples); also stored as
            :attr:`posterior`.

        Raises
        ------
        ImportError
            If emcee is not installed (names the extra).
        """
        try:
            import emcee  # noqa: F401
        except ImportError:
            raise ImportError("posterior sampling needs emcee: install the extra with "
                              "`pip install afm_ehd[mcmc]` (or `pip install emcee`)") from None
        free = [n for n, p in self.params.items() if p.vary and p.expr is None]
        nwalkers = nwalkers or max(10, 2 * len(free) + (2 * len(free)) % 2)
        nwalkers += nwalkers % 2
        steps, burn = int(steps), int(burn)
        if not 0 <= burn < steps:
            raise ValueError(f"burn must be in [0, steps), got burn = {burn!r}, steps = {steps!r}")
        start = self._internal.params.copy()
        post = self.minimizer.emcee(params=start, steps=steps, nwalkers=nwalkers, burn=burn, thin=thin,
                                    is_weighted=True, seed=seed, progress=progress)
        if self._scaling is not None:
            post.chain = post.chain * np.array([self._scaling.scale_of(n) for n in post.var_names])
            post = self._scaling.si_result(post)
        self.posterior = post
        return post

    # -- files ---------------------------------------------------------------------------
    def summary(self) -> "FitSummary":
        """What the fit found, without lmfit's objects: for stores, tables and files (:class:`FitSummary`)."""
        stderr = {n: p.stderr for n, p in self.params.items()
                  if (p.vary or p.expr is not None) and p.stderr is not None}
        return FitSummary(self.values, stderr, self.correlations, self.chisqr, self.redchi, self.nfev,
                          int(self.result.ndata), self.warnings, dict(self.error_model),
                          ", ".join(repr(ds.model) for ds in self.datasets))

    def to_dict(self) -> dict:
        """JSON-ready summary: parameters (lmfit's own serialisation), statistics, identifiability."""
        ident = self.identifiability
        return {
            "params": self.params.dumps(),
            "chisqr": self.chisqr, "redchi": self.redchi, "nfev": self.nfev, "ndata": int(self.result.ndata),
            "success": bool(self.result.success), "seconds": self.seconds,
            "warnings": list(self.warnings), "error_model": _jsonable(self.error_model),
            "datasets": [{"name": ds.name, "model": repr(ds.model)} for ds in self.datasets],
            "identifiability": None if ident is None else {
                "rank": ident.rank, "condition_number": ident.condition_number,
                "undetermined": list(ident.undetermined), "determined": ident.determined,
                "combinations": {k: list(v) for k, v in ident.combinations.items()},
                "on_bound": {k: list(v) for k, v in ident.on_bound.items()},
                "held": {k: list(v) for k, v in ident.held.items()},
                "singular_values": [float(s) for s in ident.singular_values]},
        }

    def save(self, path) -> None:
        """Write :meth:`to_dict` as JSON with its SHA-256 (member ``sha256``); read it back with :func:`load_fit`."""
        from ...io.checksums import seal_json

        with open(path, "w") as fh:
            json.dump(seal_json(self.to_dict()), fh, indent=1)

    def __repr__(self):
        free = [n for n, p in self.params.items() if p.vary and p.expr is None]
        return ("FitResult(" + ", ".join(_fmt(n, self.values[n], self.stderr.get(n)) for n in free)
                + f", redchi={self.redchi:.3g}, nfev={self.nfev})")


@dataclass(frozen=True)
class FitSummary:
    """What a fit found, as plain numbers: what a batch store keeps of a :class:`FitResult`.

    Attributes
    ----------
    values : dict
        Every parameter's value [SI] (free, fixed and tied).
    stderr : dict
        Standard errors [SI] of the free and tied parameters that have one.
    correlations : dict
        ``(a, b) -> correlation`` of the free parameters.
    chisqr, redchi : float
        Weighted chi-square and its reduced value.
    nfev, ndata : int
        Model evaluations and data points.
    warnings : tuple of str
        The fit's warning messages.
    error_model : dict
        As :attr:`FitResult.error_model`.
    model : str
        The model(s) fitted.
    """

    values: dict
    stderr: dict
    correlations: dict
    chisqr: float
    redchi: float
    nfev: int
    ndata: int
    warnings: tuple
    error_model: dict
    model: str

    def to_record(self) -> dict:
        """Flat, file-ready form (string keys, no nested dicts of dicts): read back with :meth:`from_record`."""
        em = dict(self.error_model)
        lengths = em.pop("correlation_length", None)
        if isinstance(lengths, dict):
            em["correlation_length"] = max(lengths.values()) if lengths else 1.0
        return {"values": dict(self.values), "stderr": dict(self.stderr),
                "correlations": {f"{a}/{b}": c for (a, b), c in self.correlations.items()},
                "chisqr": self.chisqr, "redchi": self.redchi, "nfev": self.nfev, "ndata": self.ndata,
                "warnings": list(self.warnings), "error_model": em, "model": self.model}

    @classmethod
    def from_record(cls, rec: dict) -> "FitSummary":
        corr = {tuple(k.split("/", 1)): float(v) for k, v in dict(rec["correlations"]).items()}
        return cls({k: float(v) for k, v in dict(rec["values"]).items()},
                   {k: float(v) for k, v in dict(rec["stderr"]).items()}, corr, float(rec["chisqr"]),
                   float(rec["redchi"]), int(rec["nfev"]), int(rec["ndata"]), tuple(str(w) for w in rec["warnings"]),
                   dict(rec["error_model"]), str(rec["model"]))


def load_fit(path) -> dict:
    """Read a saved fit: the dict of :meth:`FitResult.to_dict` with ``params`` as lmfit Parameters.

    Raises :class:`~afm_ehd.io.checksums.ChecksumError` (a ValueError) if the file no longer matches its SHA-256.
    """
    from ...io.checksums import read_json

    data = read_json(path)
    data["params"] = lmfit.Parameters().loads(data["params"])
    return data


def _jsonable(d: dict) -> dict:
    return {k: (_jsonable(v) if isinstance(v, dict) else v) for k, v in d.items()}


def _fmt(name, value, se):
    unit = PARAMETERS[_base_name(name)].unit if _base_name(name) in PARAMETERS else ""
    se_txt = f" +/- {se:.2g}" if se is not None and math.isfinite(se) else ""
    return f"{name} = {value:.4g}{se_txt} {unit}".rstrip()
