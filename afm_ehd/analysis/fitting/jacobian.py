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

With these Jacobians the fit can also set Levenberg-Marquardt's first step
bound (``fit(..., first_step=...)``, :func:`first_step_factor`). MINPACK
bounds its first step by ``factor * ||D x0||`` (D the Jacobian's column
norms, ``factor`` 100): in lmfit's internal variables ``x0`` means nothing --
a modulus bounded by 10 Pa and 1e12 Pa sits at about -pi/2 whatever its
value -- so the first step is the plain Gauss-Newton step (``factor`` would
have to be ~1e-3 to bind). On a thin layer that step runs along the E-nu
valley (100 nm, 1 % noise, from E = 0.7 MPa, nu = 0.35: E -175 %, nu +0.57);
lmfit's bound transforms fold it back to E = 11 kPa, nu = 0.31, a trial far
outside the data's range that is rejected and makes the G* model build new
grids (40 % of the fit). It is an option, not the default: where E and nu
are not separately determined (L / D_c = 0.1, nu = 0.5) MINPACK's unbounded
step jumps to a bound and stops in a dozen evaluations, while the bounded
path can creep along the valley for hundreds.
"""
from __future__ import annotations

import math

import lmfit
import numpy as np

from ...solvers.errors import OutsideModelError

__all__ = ["provides_jacobian", "si_jacobian", "tied_derivatives", "make_dfun", "JacobianMemo", "first_step_factor",
           "FIRST_STEP"]

#: Relative step (of max(|u|, 1)) in internal units for the derivatives of tied expressions.
TIE_STEP = 1e-6
#: A first trust radius (MINPACK's scaled norm ``||D p||``) as a fraction of the start's residual norm for
#: ``fit(..., first_step=...)`` (see :func:`first_step_factor`): on the thin-layer case above 0.5 took 5
#: iterations and no far trial; 0.25 and 1 took 6 (1 with one rejected trial), MINPACK's default 6 and the far one.
FIRST_STEP = 0.5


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


def first_step_factor(scaling, J, r0, fraction=FIRST_STEP):
    """MINPACK's ``factor`` that makes Levenberg-Marquardt's first trust radius ``fraction * ||r0||``, or None.

    MINPACK (``lmder``, ``mode=1``) bounds its first step by ``||D p|| <= factor * ||D x0||``, ``D`` the
    column norms of the first Jacobian and ``x0`` the start, both in lmfit's internal (bound-transformed)
    variables of the scaled parameters. ``||D p||`` is, parameter by parameter, the change of the linearised
    residual; bounding it by a fraction of the residual itself keeps the first step within what the start's
    linearisation can answer for: a step that moves each parameter far but predicts a small change only
    through their cancellation -- a valley such as a thin layer's E and nu -- is cut to where the model
    still resembles its linearisation; a step that is not is taken whole (the trust radius doubles
    after every good step).

    Parameters
    ----------
    scaling : Scaling
        The fit's scaling (its ``internal`` Parameters: the start, bounds and which vary).
    J : numpy.ndarray
        ``d r / d theta`` [SI] at the start, columns for the varying internal parameters in order.
    r0 : numpy.ndarray
        The weighted residual at the start.
    fraction : float
        First trust radius over ``||r0||`` (default :data:`FIRST_STEP`).

    Only where it is needed: when the Gauss-Newton step from the start (in the scaled parameters, before
    lmfit's transforms) stays within every bound, MINPACK's default is kept (None) and the fit follows the
    path it always did; the bound applies when that step leaves a bound, which lmfit's transforms would
    fold back into a point unrelated to the step (the thin layer above).

    Returns
    -------
    float or None
        None when the Gauss-Newton step stays within the bounds, the start has no residual or the Jacobian
        no column (MINPACK's default then).
    """
    free = [n for n, p in scaling.internal.items() if p.vary]
    J = np.asarray(J, dtype=float)
    if not _leaves_bounds(scaling, J, r0, free):
        return None
    x0, grad = [], []
    for n in free:
        p = scaling.internal[n]
        q = lmfit.Parameter(n, value=p.value, min=p.min, max=p.max)
        t = q.setup_bounds()
        x0.append(t)
        grad.append(q.scale_gradient(t) * scaling.scale_of(n))
    d = np.linalg.norm(J * np.asarray(grad)[None, :], axis=0)
    d[d == 0.0] = 1.0  # as MINPACK
    radius = fraction * float(np.linalg.norm(r0))
    xnorm = float(np.linalg.norm(d * np.asarray(x0)))
    if not (radius > 0.0 and math.isfinite(radius)) or not math.isfinite(xnorm):
        return None
    return radius / xnorm if xnorm > 0.0 else radius  # MINPACK takes delta = factor when ||D x0|| = 0


def _leaves_bounds(scaling, J, r0, free) -> bool:
    """Whether the Gauss-Newton step from the start leaves a bound of the scaled parameters ``free``."""
    s = np.array([scaling.scale_of(n) for n in free])
    Ju = J * s[None, :]
    if not (np.all(np.isfinite(Ju)) and np.all(np.isfinite(r0))):
        return False
    step = np.linalg.lstsq(Ju, -np.asarray(r0, dtype=float), rcond=None)[0]
    for n, du in zip(free, step):
        p = scaling.internal[n]
        if not p.min <= p.value + du <= p.max:
            return True
    return False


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
    dfun = make_dfun(sets, scaling, free, sizes, col_deriv=bool(minimize_kws.get("col_deriv", False)),
                     penalise=penalise, memo=memo)
    dfun.start = J  # the start's SI Jacobian (for first_step_factor)
    return dfun, free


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
