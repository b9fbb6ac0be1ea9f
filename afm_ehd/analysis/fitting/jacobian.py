"""Model Jacobians in a fit: lmfit's ``Dfun`` through the internal scaling, and the SI Jacobian of the analysis.

A :class:`~afm_ehd.analysis.fitting.models.FitModel` may provide
``jacobian(values, data, names)``: ``d(weighted residual) / d theta`` [SI]
for the base parameters ``names``, shape ``(n_residuals, len(names))``, or
None where it has no exact derivative. When every model of a fit does,
:func:`~afm_ehd.analysis.fitting.fit` gives Levenberg-Marquardt these
Jacobians instead of its forward differences (whose step, ``epsfcn``, then
no longer matters) and the identifiability analysis reuses the one at the
solution.

The minimiser works on ``u = theta / s`` (:mod:`~afm_ehd.analysis.fitting.scaling`),
so a free parameter's column is ``s dr/dtheta``; a tied parameter
(``expr``) adds ``dr/dtheta_tied * dtheta_tied/dtheta_free`` to the columns
of the free parameters it reads, the latter from central differences of the
expressions alone (exact for linear ties, no model evaluation); fixed
parameters have no column. lmfit applies its own bound transformation on top.
"""
from __future__ import annotations

import lmfit
import numpy as np

from ...solvers.errors import OutsideModelError

__all__ = ["provides_jacobian", "si_jacobian", "tied_derivatives", "make_dfun", "JacobianMemo"]

#: Relative step (of max(|u|, 1)) in internal units for the derivatives of tied expressions.
TIE_STEP = 1e-6


def provides_jacobian(sets) -> bool:
    """Whether every data set's model has a ``jacobian`` hook."""
    return all(callable(getattr(ds.model, "jacobian", None)) for ds in sets)


def tied_derivatives(scaling, internal: dict, free) -> dict:
    """``tied name -> {free name: d tied / d free}`` [SI per SI] at internal values ``internal``."""
    tied = [n for n, p in scaling.user.items() if p.expr is not None]
    if not tied:
        return {}
    out = {t: {} for t in tied}
    for f in free:
        h = TIE_STEP * max(abs(internal[f]), 1.0)
        up, down = dict(internal), dict(internal)
        up[f] += h
        down[f] -= h
        si_up, si_down = scaling.to_si(up), scaling.to_si(down)
        dfree = si_up[f] - si_down[f]  # < 2 h s at a bound (to_si clips)
        if dfree == 0.0:
            continue
        for t in tied:
            d = (si_up[t] - si_down[t]) / dfree
            if d != 0.0:
                out[t][f] = d
    scaling.to_si(internal)  # leave the tied values at the point itself
    return {t: d for t, d in out.items() if d}


def si_jacobian(sets, values: dict, free, sizes, tied=None, penalise=False):
    """``d r / d theta`` [SI] of the stacked residual for the free (global) parameters ``free``, or None.

    ``sizes[k]``: residual length of set k; ``tied`` as :func:`tied_derivatives`.
    None when a model returns None. With ``penalise``, a set whose model
    fails at ``values`` contributes zeros (its residual is the constant penalty there).
    """
    free = list(free)
    tied = tied or {}
    col = {n: i for i, n in enumerate(free)}
    blocks = []
    for k, ds in enumerate(sets):
        mapping = ds.mapping()
        wanted = [b for b, g in mapping.items() if g in col or g in tied]
        block = np.zeros((sizes[k], len(free)))
        if wanted:
            local = {b: float(values[g]) for b, g in mapping.items()}
            try:
                jm = ds.model.jacobian(local, ds.data, wanted)
            except (OutsideModelError, ValueError):
                if not penalise:
                    raise
                jm = np.zeros((sizes[k], len(wanted)))
            if jm is None:
                return None
            jm = np.asarray(jm, dtype=float)
            if jm.shape != (sizes[k], len(wanted)):
                raise ValueError(f"{ds.model!r}.jacobian returned shape {jm.shape}, expected "
                                 f"{(sizes[k], len(wanted))} (residuals x parameters {wanted})")
            for c, b in enumerate(wanted):
                g = mapping[b]
                if g in col:
                    block[:, col[g]] += jm[:, c]
                for f, d in tied.get(g, {}).items():
                    block[:, col[f]] += jm[:, c] * d
        blocks.append(block)
    return np.vstack(blocks) if blocks else np.zeros((0, len(free)))


class JacobianMemo:
    """The last few SI Jacobians of one fit, keyed by the exact internal values of every parameter and the free
    names: a point asked for again is answered without a model run. Levenberg-Marquardt asks three times at
    the start (:func:`fit_dfun`'s check, scipy's shape check, MINPACK's first iteration) -- 2 of 9 model
    Jacobians of a 6-iteration G* fit -- and the identifiability analysis asks at the solution, where MINPACK
    took one if its last step was rejected."""

    def __init__(self, maxlen=3):
        self.maxlen, self.entries = int(maxlen), []

    @staticmethod
    def key(internal: dict, free) -> tuple:
        return tuple(free), tuple((n, float(v)) for n, v in internal.items())

    def get(self, key):
        for k, J in self.entries:
            if k == key:
                return J
        return None

    def put(self, key, J):
        self.entries.append((key, J))
        if len(self.entries) > self.maxlen:
            self.entries.pop(0)


def _memo_jacobian(memo, sets, scaling, internal, free, sizes, penalise):
    """SI Jacobian at internal values ``internal`` for ``free``, from ``memo`` when it holds the point."""
    key = None if memo is None else memo.key(internal, free)
    J = None if key is None else memo.get(key)
    if J is None:
        tied = tied_derivatives(scaling, internal, free)
        J = si_jacobian(sets, scaling.to_si(internal), free, sizes, tied, penalise)
        if key is not None and J is not None:
            memo.put(key, J)
    return J


def make_dfun(sets, scaling, free, sizes, *, col_deriv=False, penalise=False, memo=None):
    """lmfit ``Dfun(params)``: the Jacobian with respect to the internal (scaled) free parameters.

    The columns follow the parameters varying in the ``params`` lmfit passes (``free`` at the fit; fewer
    when :func:`lmfit.conf_interval` refits with one held). ``memo`` (a :class:`JacobianMemo`) answers a
    point asked for again.
    """

    def dfun(pars, *args, **kws):
        free = [n for n, p in pars.items() if p.vary and p.expr is None]
        s = np.array([scaling.scale_of(n) for n in free])
        J = _memo_jacobian(memo, sets, scaling, pars.valuesdict(), free, sizes, penalise)
        if J is None:
            raise ValueError("a model returned no Jacobian during the fit after providing one at the start")
        J = J * s[None, :]
        return J.T if col_deriv else J

    dfun.memo = memo
    return dfun


def fit_dfun(sets, scaling, sizes, method, minimize_kws, penalise):
    """(Dfun or None, free names): the model Jacobian for lmfit when ``method`` is ``"leastsq"``, the
    caller passed no ``Dfun`` of its own, and every model provides one at the start values."""
    free = [n for n, p in scaling.internal.items() if p.vary]
    if method != "leastsq" or minimize_kws.get("Dfun") is not None or not free or not provides_jacobian(sets):
        return None, free
    memo = JacobianMemo()
    J = _memo_jacobian(memo, sets, scaling, _as_lmfit_passes(scaling.internal), free, sizes, penalise)
    if J is None or not np.all(np.isfinite(J)):
        return None, free
    return make_dfun(sets, scaling, free, sizes, col_deriv=bool(minimize_kws.get("col_deriv", False)),
                     penalise=penalise, memo=memo), free


def _as_lmfit_passes(internal) -> dict:
    """The start values as lmfit hands them to ``Dfun``: through its bound transform and back (a bounded value
    comes back an ulp or so off), so the start's Jacobian is taken once for this check, scipy's and MINPACK's."""
    out = {}
    for n, p in internal.items():
        v = p.value
        if p.vary:
            q = lmfit.Parameter(n, value=p.value, min=p.min, max=p.max)
            q.value = q.from_internal(q.setup_bounds())
            v = q.value
        out[n] = v
    return out


def jacobian_at(sets, scaling, values: dict, free, sizes, memo=None):
    """SI Jacobian at SI ``values`` (every parameter) for the identifiability analysis (from ``memo``, the
    fit's :class:`JacobianMemo`, when the minimiser took it there)."""
    return _memo_jacobian(memo, sets, scaling, scaling.to_internal(values), free, sizes, False)


class EvaluationLog:
    """The residuals a fit's minimiser asked for, keyed by the exact SI values of every parameter.

    Two uses, neither of which changes a result: a point asked for again (lmfit re-evaluates its best
    point after the minimisation, :func:`~afm_ehd.analysis.fitting.fit` once more to check it) is
    answered from the log instead of a new model run; and the forward-difference Jacobian that a
    minimiser without model derivatives took last (MINPACK's ``fdjac2``: one evaluation per free
    parameter, each moving that parameter alone from a point evaluated just before) is recovered,
    with the point it was taken at (:meth:`forward_jacobian`).

    Only the last ``maxlen`` evaluations are kept; penalised ones (a failed model) are never kept.
    """

    def __init__(self, names, free, maxlen):
        self.names, self.free, self.maxlen = tuple(names), tuple(free), int(maxlen)
        self.entries = []  # (key, values dict, residual), oldest first
        self._index = {}  # key -> residual (one dict look-up per evaluation, however long the log)

    def key(self, values: dict) -> tuple:
        return tuple(float(values[n]) for n in self.names)

    def lookup(self, values: dict):
        """A copy of the residual logged at exactly ``values``, or None."""
        r = self._index.get(self.key(values))
        return None if r is None else r.copy()

    def add(self, values: dict, r) -> None:
        k, r = self.key(values), np.array(r, dtype=float)  # (a copy: the caller may keep and change its own)
        self.entries.append((k, values, r))  # (values: the caller's fresh dict, never changed after)
        self._index[k] = r
        if len(self.entries) > self.maxlen:
            old, _, r_old = self.entries.pop(0)
            if self._index.get(old) is r_old:
                del self._index[old]

    def forward_jacobian(self):
        """``(values, J)``: the last forward-difference Jacobian ``d r / d theta`` [SI] in the log and the SI
        values it was taken at, columns in the order of ``free``; None when the log holds none."""
        n, e = len(self.free), self.entries
        for end in range(len(e) - 1, n - 1, -1):
            base = e[end - n]
            cols = {}
            for _, vals, r in e[end - n + 1:end + 1]:
                moved = [f for f in self.free if vals[f] != base[1][f]]
                if len(moved) != 1 or moved[0] in cols:
                    break
                f = moved[0]
                cols[f] = (r - base[2]) / (vals[f] - base[1][f])
            if len(cols) == n:
                return dict(base[1]), np.column_stack([cols[f] for f in self.free])
        return None
