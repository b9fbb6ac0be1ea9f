"""Which parameters -- or which combinations of them -- the data determine.

At the solution, the Jacobian ``J = d r / d theta`` of the weighted
residuals is taken by central differences in *scaled* coordinates
``u_j = theta_j / t_j``, with ``t_j`` the parameter's resolution scale: for
``scale="log"`` parameters (E, L, viscosity, ...) ``t_j = resolution *
|theta_j|`` (a relative standard error of 0.5 by default), for linear ones
(nu, A, psi, offset) ``t_j = resolution`` (0.1 for nu, ...; for the offset
half the smallest recorded gap). In these coordinates a unit standard
error is the threshold of "not determined", so the singular values ``s`` of
``J`` (times ``1 / sqrt(reduced chi-square)``) say it directly: a
direction with ``s < 1`` is not determined, the number of ``s >= 1`` is the
*statistical rank*, and ``s_max / s_min`` the condition number.

When E and nu are both free and either is undetermined, the elastic
combinations of :data:`~afm_ehd.analysis.fitting.parameters.COMBINATIONS`
(E*, the p-wave modulus M, G, E) are ranked by their relative standard
error; the best-determined one is what the data measure (a half-space sees
E*, a thin compressible film M, a thin incompressible film G).

The Jacobian is local; where E and nu lie in a curved valley it can report
both determined when they are not. When both are free and the weakest
direction is weak, the chi-square profile of nu at 2 SE checks the
standard errors (:mod:`~afm_ehd.analysis.fitting.profile_check`); if it rises
far less than quadratically, E and nu are listed as ``unreliable`` (and
undetermined).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .parameters import COMBINATIONS, PARAMETERS, _base_name
from .profile_check import PROFILE_BELOW, profile_nu
from .scaling import TYPICAL

__all__ = ["Identifiability", "analyse", "scaled_jacobian"]

#: Central-difference step in scaled coordinates (1e-3 of the resolution scale).
STEP = 1e-3
#: Singular values below this fraction of the largest count as exactly null.
NULL_RCOND = 1e-7


@dataclass(frozen=True)
class Identifiability:
    """Identifiability of the free parameters at the solution.

    Attributes
    ----------
    names : tuple of str
        Free parameters, in Jacobian column order.
    scales : numpy.ndarray
        Resolution scale ``t_j`` of each [parameter unit].
    singular_values : numpy.ndarray
        Of the scaled Jacobian over ``sqrt(redchi)``, descending.
    rank : int
        Number of singular values >= 1 (determined directions).
    condition_number : float
        ``s_max / s_min`` (inf if rank deficient to round-off).
    stderr : dict
        Standard error of each free parameter from this Jacobian [unit] (inf if undetermined).
    undetermined : tuple of str
        Free parameters whose standard error exceeds their resolution scale.
    null_directions : list of dict
        For each singular value < 1: parameter -> component of the unit
        singular vector (scaled coordinates).
    combinations : dict
        ``name -> (value [Pa], standard error [Pa])`` for the elastic
        combinations, when E and nu are both free.
    determined : str or None
        The best-determined elastic combination when E or nu is undetermined
        (None unless E and nu are both free, or when even the best has a
        relative error above E's resolution: then no elastic constant is measured).
    covariance : numpy.ndarray
        Covariance of the free parameters (natural units) from the Jacobian
        (pseudo-inverse where singular).
    profile : dict or None
        When E and nu are both free and the least-determined direction is
        weak: the chi-square profile of nu at 2 SE
        (:func:`~afm_ehd.analysis.fitting.profile_check.profile_nu`).
    unreliable : tuple of str
        Free parameters whose standard errors that profile contradicts (E
        and nu; also listed in ``undetermined``).
    on_bound : dict
        Free parameters that end on one of their bounds (within the
        difference step, ``STEP`` of their resolution scale): name ->
        ``(side, bound)``, side ``"lower"`` or ``"upper"``. The minimiser
        stopped there, not at a minimum, so no elastic combination is named
        (``determined`` is None): its error would be that of a point the
        data push beyond the bound.
    held : dict
        When some parameters are on a bound: name -> ``(value, standard
        error)`` of each other free parameter with those held at their
        bounds (the fit as if they were fixed there), e.g. E with nu held at
        0.5 for a layer that behaves as incompressible.
    """

    names: tuple
    scales: np.ndarray
    singular_values: np.ndarray
    rank: int
    condition_number: float
    stderr: dict
    undetermined: tuple
    null_directions: list = field(default_factory=list)
    combinations: dict = field(default_factory=dict)
    determined: str | None = None
    covariance: np.ndarray | None = None
    profile: dict | None = None
    unreliable: tuple = ()
    on_bound: dict = field(default_factory=dict)
    held: dict = field(default_factory=dict)

    def report(self) -> str:
        """Plain-text summary."""
        lines = [f"identifiability: {len(self.names)} free, statistical rank {self.rank}, "
                 f"condition number {self.condition_number:.3g}",
                 "  singular values (scaled, > 1 = determined): "
                 + ", ".join(f"{s:.3g}" for s in self.singular_values)]
        for n in self.names:
            flag = "  NOT DETERMINED" if n in self.undetermined else ""
            lines.append(f"  {n:14s} se {self.stderr[n]:.4g} (resolution {self.scales[self.names.index(n)]:.3g})"
                         f"{flag}")
        if self.profile is not None:
            lines.append("  chi-square profile of nu at 2 SE (rise / t^2, 1 if quadratic): " + ", ".join(
                f"nu = {nu:.4g}: {rise / (t * t):.2g}" for nu, t, rise in self.profile["sides"])
                + ("" if self.profile["reliable"] else "  STANDARD ERRORS OF E, nu UNRELIABLE"))
        for n, (side, b) in self.on_bound.items():
            lines.append(f"  {n} ends on its {side} bound {b:.6g}" + (
                "; with it held there: " + ", ".join(f"{k} = {v:.5g} +/- {se:.3g}" for k, (v, se) in self.held.items())
                if self.held else ""))
        for d in self.null_directions:
            lines.append("  undetermined direction: " + ", ".join(f"{v:+.3f} {k}" for k, v in d.items()))
        if self.combinations:
            for k, (v, se) in sorted(self.combinations.items(), key=lambda kv: kv[1][1] / abs(kv[1][0])):
                mark = "  <- determined" if k == self.determined else ""
                lines.append(f"  {k:3s} = {v:.5g} +/- {se:.3g} Pa (rel {se / abs(v):.2g}){mark}")
        return "\n".join(lines)


def _scale(name, value, local_scales):
    base = _base_name(name)
    if name in local_scales:
        return local_scales[name]
    spec = PARAMETERS.get(base)
    if spec is None:
        return max(abs(value), 1e-300) * 0.5
    if spec.scale == "log":
        return spec.resolution * max(abs(value), 1e-300)
    if not math.isfinite(spec.resolution):  # data-relative (offsets) but no data scale given: 1 typical size
        return TYPICAL.get(base, 1.0)
    return spec.resolution


def scaled_jacobian(residual, values: dict, names, scales, bounds=None):
    """Central-difference Jacobian ``d r / d u`` with ``u_j = theta_j / scales[j]``.

    ``bounds`` (name -> (min, max)) keeps the steps inside the parameter
    ranges (one-sided at a bound: nu = 0.5 is a legal value, 0.5001 is not).
    """
    bounds = bounds or {}
    cols = []
    for n, t in zip(names, scales):
        h = STEP * t
        lo, hi = bounds.get(n, (-math.inf, math.inf))
        up, down = dict(values), dict(values)
        up[n] = min(values[n] + h, hi)
        down[n] = max(values[n] - h, lo)
        cols.append((residual(up) - residual(down)) / ((up[n] - down[n]) / t))
    return np.column_stack(cols)


def analyse(residual, values: dict, names, redchi: float, local_scales=None, bounds=None,
            jacobian=None, residual0=None, profile=False) -> Identifiability:
    """Identifiability at ``values`` (dict of every parameter) for the free ``names``.

    Parameters
    ----------
    residual : callable
        ``values dict -> weighted residual array``.
    values : dict
        Best-fit values of all parameters [SI].
    names : sequence of str
        The free parameters.
    redchi : float
        Reduced chi-square of the fit when the covariance is scaled by it (lmfit's default), 1 when
        the data's errors are taken as absolute.
    local_scales : dict, optional
        Resolution scales overriding the defaults (the offsets' come from the data).
    bounds : dict, optional
        name -> (min, max): the difference steps stay inside.
    jacobian : numpy.ndarray, optional
        ``d r / d theta`` [SI] at ``values``, columns in the order of
        ``names`` (the models' exact Jacobian): used instead of central differences.
    residual0 : numpy.ndarray, optional
        The residual at ``values``, for the profile of nu.
    profile : bool
        Check the standard errors of E and nu against the chi-square profile
        of nu (:mod:`.profile_check`; ``fit`` does). ``values`` must then be
        the minimum of the chi-square.
    """
    names = tuple(names)
    local_scales = dict(local_scales or {})
    scales = np.array([_scale(n, values[n], local_scales) for n in names], dtype=float)
    if jacobian is not None:
        J = np.asarray(jacobian, dtype=float) * scales[None, :]
    else:
        J = scaled_jacobian(residual, values, names, scales, bounds)
    f = 1.0 / math.sqrt(max(redchi, 1e-300))
    U, s, Vt = np.linalg.svd(J * f, full_matrices=False)
    rank = int(np.sum(s >= 1.0))
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    # directions below this are null to the accuracy of a central difference (~1e-7)
    tiny = s <= s[0] * NULL_RCOND
    inv = np.where(tiny, 0.0, 1.0 / np.where(tiny, 1.0, s))
    cov_u = (Vt.T * inv**2) @ Vt
    var_u = np.where(np.any(np.abs(Vt[tiny]) > 1e-6, axis=0), math.inf, np.diag(cov_u)) if np.any(tiny) \
        else np.diag(cov_u)
    stderr = {n: float(math.sqrt(v) * t) for n, v, t in zip(names, var_u, scales)}
    undetermined = tuple(n for n, v in zip(names, var_u) if not v < 1.0)
    nulls = [{n: float(c) for n, c in zip(names, Vt[i]) if abs(c) > 0.05} for i in range(s.size) if s[i] < 1.0]
    cov = cov_u * np.outer(scales, scales)
    profile, unreliable, check = None, (), profile
    if check and "E" in names and "nu" in names and not {"E", "nu"} & set(undetermined) and s[-1] < PROFILE_BELOW:
        # local errors can miss a curved valley of (E, nu): check them against the chi-square profile of nu
        profile = profile_nu(residual, values, names, cov, redchi, scales, bounds, residual0, J / scales[None, :])
        if profile is not None and not profile["reliable"]:
            unreliable = ("E", "nu")
            undetermined = undetermined + unreliable
    combos, determined = {}, None
    if "E" in names and "nu" in names:
        iE, inu = names.index("E"), names.index("nu")
        E, nu = values["E"], values["nu"]
        for key, (fn, _) in COMBINATIONS.items():
            val = fn(E, nu)
            if not math.isfinite(val):
                continue
            hE, hn = 1e-6 * E, 1e-6
            dE = (fn(E + hE, nu) - fn(E - hE, nu)) / (2 * hE)
            nu_lo, nu_hi = max(nu - hn, -0.999), min(nu + hn, 0.5)
            if key == "M" and nu_hi >= 0.5:
                continue
            dn = (fn(E, nu_hi) - fn(E, nu_lo)) / (nu_hi - nu_lo)
            g = np.zeros(len(names))
            g[iE], g[inu] = dE, dn
            gu = g * scales
            if np.any(tiny) and np.linalg.norm(Vt[tiny] @ gu) > 1e-3 * np.linalg.norm(gu):
                continue  # the combination moves along an exactly null direction
            var = float(gu @ cov_u @ gu)
            if not math.isfinite(var):
                continue
            combos[key] = (float(val), math.sqrt(max(var, 0.0)))
    on_bound = _on_bound(values, names, scales, bounds)
    held = _held(names, J * f, scales, values, on_bound) if on_bound else {}
    # at a bound a combination is named only where the fit describes the data: a half-space that slid to
    # nu = 0.5 still measures E* = E / (1 - nu^2), but a layer fit that slid to the wrong bound at a reduced
    # chi-square of 24 measures nothing (see below)
    adequate = False  # (unknown without the residual: name none at a bound)
    if residual0 is not None:
        r0 = np.asarray(residual0, dtype=float)
        dof = r0.size - len(names)
        adequate = dof > 0 and float(r0 @ r0) / dof <= POOR_REDCHI
    if "E" in names and "nu" in names:
        if combos and ("E" in undetermined or "nu" in undetermined) and (not on_bound or adequate):
            best = min(combos, key=lambda k: combos[k][1] / abs(combos[k][0]))
            # named only if measured: a relative error within E's resolution (a film too thin or too stiff
            # to deform measurably under the gaps determines no elastic constant, and naming one misleads)
            # and never at a bound: a fit of a 68 nm incompressible layer (L / D_c = 1, nu = 0.5) that slid to
            # nu = 0 named M = 3.06e7 +/- 1.9e6 Pa, whose truth is infinite (8 of 100 trials, 0 % coverage)
            if combos[best][1] <= PARAMETERS["E"].resolution * abs(combos[best][0]):
                determined = best
    return Identifiability(names, scales, s, rank, cond, stderr, undetermined, nulls, combos, determined, cov,
                           profile, unreliable, on_bound, held)


#: A reduced chi-square above this, at a fit that ends on a bound, is the sign of a wrong minimum (for 73 degrees
#: of freedom P(redchi > 2) ~ 1e-7 when the errors are right): its warning quotes it, and no combination is named.
POOR_REDCHI = 2.0


def _on_bound(values, names, scales, bounds) -> dict:
    """name -> (side, bound) for the free parameters within a difference step (STEP * scale) of a bound."""
    out = {}
    for n, t in zip(names, scales):
        lo, hi = (bounds or {}).get(n, (-math.inf, math.inf))
        for side, b in (("lower", lo), ("upper", hi)):
            if b is not None and math.isfinite(b) and abs(values[n] - b) <= STEP * t:
                out[n] = (side, float(b))
    return out


def _held(names, Ju, scales, values, on_bound) -> dict:
    """Value and standard error of each free parameter not on a bound, with those on one held there: the
    covariance of the remaining columns of the scaled Jacobian ``Ju`` (already over sqrt(redchi))."""
    keep = [j for j, n in enumerate(names) if n not in on_bound]
    if not keep:
        return {}
    U, s, Vt = np.linalg.svd(Ju[:, keep], full_matrices=False)
    if not s.size or not s[-1] > s[0] * NULL_RCOND:
        return {names[j]: (float(values[names[j]]), math.inf) for j in keep}
    var = np.diag((Vt.T / s**2) @ Vt)
    return {names[j]: (float(values[names[j]]), float(math.sqrt(v) * scales[j])) for j, v in zip(keep, var)}
