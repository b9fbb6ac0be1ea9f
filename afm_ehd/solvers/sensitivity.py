"""Forward sensitivities of a time-domain run: ``d(force)/d(theta)`` at the output times.

The staggered direct method on the run's own discretisation. The residual
``G(t, x, x'; theta) = 0`` of :mod:`.state`, differentiated along a parameter
``theta`` at the converged state of every accepted BDF step, gives the
tangent-linear system

    (G_x + a0 G_x') s_n = -(G_theta + G_x' sum_j a_j s_{n-j}),     s' = a0 s_n + sum_j a_j s_{n-j}

for ``s = dx / d theta``, with the step's own BDF coefficients ``a0, a_j``
(variable steps; BDF1 after every (re)start), the Newton matrix rebuilt at
the converged state (the iteration itself may run on a stale one) and one
LU factorisation shared by all parameters. ``s`` is therefore the exact
derivative of the discrete solution on the run's step sequence, not a
difference of two runs (whose step sequences differ). Where the run is
one-way coupled the quasi-static formulas are differentiated instead.

Parameters and their explicit residual derivatives ``G_theta`` (at fixed x, x'):

* ``"viscosity"``: the Reynolds stiffness scales as ``1 / mu``; the outer-node
  pressure and the far-field drag as ``mu``;
* ``"E"``: the deflection operator scales as ``1 / E`` (half-space and layer);
  ``"nu"`` for a half-space: as ``1 - nu^2``; other operator parameters (a
  layer's nu or L) through ``operator_derivatives`` (``dK/d theta`` on the run's grid);
* a surface-force law parameter: the laws at ``theta +/- step``
  (:class:`LawParameter`), differenced pointwise (a one-off difference of the
  residual, never of a run);
* ``"offset"``: with a cantilever its rest offset; without, a shift of the
  prescribed apex height (``Z + offset``);
* ``"spring_constant"``: the cantilever's k.

The initial state is differentiated as the static state it solves
(``G(t0, x0, v) = 0`` at fixed rate ``v``): exact for ``initial="rest"``; for
``"steady"`` the rate's own dependence on theta is neglected, an error that
is of the order of the start's coupling number and decays with the
elastohydrodynamic relaxation (measured in the tests).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from ..physics.surface_forces import unchecked
from .static import surface_pressure

__all__ = ["LawParameter", "Sensitivities", "simulate_sensitivities", "BUILTIN_PARAMETERS"]

_getrs = linalg.get_lapack_funcs("getrs", dtype=np.float64)
#: Relative accuracy (per parameter, in the blocks' scales) to which S is iterated with a stale Newton matrix.
DEFAULT_TOLERANCE = 1e-4
_MAX_ITERATIONS = 12

#: Parameters whose residual derivative is known in closed form (see module notes).
BUILTIN_PARAMETERS = ("viscosity", "E", "nu", "offset", "spring_constant")


@dataclass(frozen=True, eq=False)
class LawParameter:
    """A surface-force law parameter: the scene's laws at ``theta + step`` and ``theta - step``.

    ``plus`` and ``minus`` are tuples of laws in the scene's order, differing from
    the scene's own only in this parameter; ``step`` [parameter unit] > 0.
    """

    plus: tuple
    minus: tuple
    step: float

    def __post_init__(self):
        object.__setattr__(self, "plus", tuple(self.plus))
        object.__setattr__(self, "minus", tuple(self.minus))
        if not (isinstance(self.step, (int, float)) and self.step > 0 and math.isfinite(self.step)):
            raise ValueError(f"LawParameter step must be a finite number > 0, got {self.step!r}")


@dataclass(frozen=True, eq=False)
class Sensitivities:
    """Derivatives of a run's outputs at its output times, one array per parameter name.

    Attributes
    ----------
    names : tuple of str
    time : ndarray
        Output times [s] (those of the Result).
    force : dict
        ``name -> d(total force)/d(theta)`` [N per parameter unit].
    apex_height : dict
        ``name -> d(apex height)/d(theta)`` [m per parameter unit].
    cantilever_deflection : dict or None
        With a cantilever: ``name -> d(Z - Z_base - offset)/d(theta)``.
    counts : dict
        ``iterations`` (tangent iterations on the integrator's factorisation) and
        ``factorisations`` (the tangent's own).
    """

    names: tuple
    time: np.ndarray
    force: dict
    apex_height: dict
    cantilever_deflection: dict | None
    #: tangent iterations with the integrator's factorisation, and own factorisations
    counts: dict | None = None


class Tangent:
    """The sensitivity state of one run; the run loop (:mod:`.time_domain`) calls it at every event."""

    def __init__(self, pb, parameters, operator_derivatives=None, exact=False, tol=DEFAULT_TOLERANCE):
        self.pb = pb
        self.exact, self.tol = bool(exact), float(tol)
        self.counts = {"iterations": 0, "factorisations": 0}
        self.names = tuple(parameters)
        self.specs = dict(parameters)
        self.ops = dict(operator_derivatives or {})
        self._check()
        self.rows = {}  # output index -> (t, dF, dZ, d deflection) arrays over the parameters
        self.system = None
        self.hist = []  # [(t, s)], newest last, at most 2

    # -- set-up ------------------------------------------------------------------------
    def _check(self):
        pb = self.pb
        scene = pb.scene
        if pb.relaxation is not None:
            raise ValueError("sensitivities are not available for a viscoelastic wall")
        for name in self.names:
            spec = self.specs[name]
            if isinstance(spec, LawParameter):
                if len(spec.plus) != len(pb.forces) or len(spec.minus) != len(pb.forces):
                    raise ValueError(f"parameter {name!r}: LawParameter needs {len(pb.forces)} laws on each side")
                continue
            if spec is not None:
                raise TypeError(f"parameter {name!r}: spec must be None (built in) or a LawParameter, got {spec!r}")
            if name in self.ops:
                continue
            if name not in BUILTIN_PARAMETERS:
                raise ValueError(f"unknown parameter {name!r}: built in are {BUILTIN_PARAMETERS}; a surface-force "
                                 "law parameter needs a LawParameter, another operator parameter an entry of "
                                 "operator_derivatives")
            if name in ("E", "nu") and pb.rigid:
                raise ValueError(f"parameter {name!r}: the wall is rigid")
            if name == "nu" and type(scene.wall).__name__ != "ElasticHalfSpace":
                raise ValueError("parameter 'nu' is built in for a half-space only; give dK/dnu in "
                                 "operator_derivatives for other walls")
            if name == "spring_constant" and pb.cantilever is None:
                raise ValueError("parameter 'spring_constant': the scene has no cantilever")
        # only the laws the parameter changes are differenced (the others cancel exactly)
        self._laws = {}
        for n, s in self.specs.items():
            if isinstance(s, LawParameter):
                pairs = [(fp, fm) for fp, fm in zip(s.plus, s.minus) if fp != fm]
                self._laws[n] = [(fp, fm, unchecked(fp, "pressure"), unchecked(fm, "pressure")) for fp, fm in pairs]

    def _dK(self, name):
        pb = self.pb
        if name in self.ops:
            return self.ops[name]
        wall = pb.scene.wall
        if name == "E":
            return pb.K * (-1.0 / wall.youngs_modulus)
        nu = wall.poisson_ratio
        return pb.K * (-2.0 * nu / (1.0 - nu * nu))

    # -- explicit derivatives ------------------------------------------------------------
    def _law_derivative(self, name, h):
        """d p_sf / d theta at gaps h, and the far-field force's derivative (at h[-1])."""
        spec = self.specs[name]
        pb = self.pb
        dp = np.zeros_like(h)
        hb = float(h[-1])
        dfar = 0.0
        for fp, fm, p_plus, p_minus in self._laws[name]:
            dp += p_plus(h) - p_minus(h)
            dfar += pb.far_surface_force(fp, hb) - pb.far_surface_force(fm, hb)
        return dp / (2.0 * spec.step), dfar / (2.0 * spec.step)

    def explicit(self, ev):
        """``G_theta`` at ``ev`` (n x P) and the explicit force derivative (P,) at fixed x, x' and p_hd."""
        pb, sysm = self.pb, self.system
        sl = sysm.slices
        G = np.zeros((sysm.size, len(self.names)))
        dF = np.zeros(len(self.names))
        p = ev.pressure(pb)
        hb = ev.h[-1]
        rp = sl["pressure"]
        rw = sl.get("deflection")
        ra = sl.get("apex")
        p_tot = None
        for j, name in enumerate(self.names):
            spec = self.specs[name]
            if isinstance(spec, LawParameter):
                dp_sf, dfar = self._law_derivative(name, ev.h)
                dF_law = float(pb.W @ dp_sf) + dfar
                if rw is not None:
                    G[rw, j] = -(pb.K @ dp_sf)
                if ra is not None:
                    G[ra, j] = -dF_law
                dF[j] = dF_law
            elif name == "viscosity":
                mu = pb.mu
                G[rp, j] = -self._free_stiffness_times(ev)[:-1] / mu
                if rw is not None:
                    G[rw, j] = -pb.K[:, -1] * (p[-1] / mu)
                far = pb.far_viscous_force(ev.zdot, hb) / mu
                if ra is not None:
                    G[ra, j] = -(pb.W[-1] * p[-1] / mu + far)
                dF[j] = far
            elif name in ("E", "nu") or name in self.ops:
                if p_tot is None:
                    p_tot = p + (ev.surface_pressure(pb) if pb.forces else 0.0)
                G[rw, j] = -(self._dK(name) @ p_tot)
            elif name == "offset":
                if ra is not None:
                    G[ra, j] = -pb.cantilever.spring_constant
                else:  # the prescribed apex moves: d/dZ of the rows at fixed Z'
                    G[:, j] = self._gap_shift(ev)
            elif name == "spring_constant":
                G[ra, j] = ev.Z - pb.cantilever.rest_height(pb.apex(ev.t))
        return G, dF

    def _free_stiffness_times(self, ev):
        """``A(h) [p_free, 0]``: the Reynolds flux of the free pressures alone."""
        p0 = ev.pressure(self.pb).copy()
        p0[-1] = 0.0
        return self.pb.disc.reynolds.stiffness_times(ev.h, p0)

    def _outer_column(self, ev):
        """``A(h)[:, -1]``, the Reynolds matrix's column of the outer node (no matrix formed)."""
        e = np.zeros(self.pb.N)
        e[-1] = 1.0
        return self.pb.disc.reynolds.stiffness_times(ev.h, e)

    def _gap_shift(self, ev):
        """d G / d Z at fixed state and Z' (every gap moved by one): the residual's response to an apex shift."""
        pb, sysm = self.pb, self.system
        sl = sysm.slices
        A = ev.stiffness(pb)
        dpb_dh, _ = ev.outer_derivatives(pb)
        JA = pb.disc.reynolds.stiffness_gap_derivative(ev.h, ev.pressure(pb))
        out = np.zeros(sysm.size)
        out[sl["pressure"]] = JA[:-1, :].sum(axis=1) + A[:-1, -1] * dpb_dh
        if "deflection" in sl:
            S = ev.surface_stiffness(pb)
            out[sl["deflection"]] = -(pb.K @ S) - pb.K[:, -1] * dpb_dh
        return out

    def rate_times(self, ev, V):
        """``G_x' V`` (n x P): the residual's derivative along the rates (the blocks' a0 terms)."""
        pb, sysm = self.pb, self.system
        sl = sysm.slices
        out = np.zeros_like(V)
        rp = sl["pressure"]
        if "deflection" in sl:
            out[rp] += pb.M[:-1, :] @ V[sl["deflection"]]
        if "apex" in sl:
            _, dpb_dv = ev.outer_derivatives(pb)
            vZ = V[sl["apex"]][0]
            out[rp] += np.outer(pb.m1[:-1] + self._outer_column(ev)[:-1] * dpb_dv, vZ)
            if "deflection" in sl:
                out[sl["deflection"]] += np.outer(-pb.K[:, -1] * dpb_dv, vZ)
            _, far_v = pb.far_viscous_force_derivatives(ev.zdot, ev.h[-1])
            out[sl["apex"]] += -(pb.W[-1] * dpb_dv + far_v) * vZ
        return out

    # -- the force -----------------------------------------------------------------------
    def force_derivative(self, ev, dp_hd, dh, dzdot, dF_explicit):
        """Total d F / d theta (P,) from the pressure, gap and rate derivatives (N x P, N x P, P)."""
        pb = self.pb
        hb = float(ev.h[-1])
        far_dh, far_v = pb.far_viscous_force_derivatives(ev.zdot, hb)
        dF = pb.W @ dp_hd + far_dh * dh[-1] + far_v * dzdot + dF_explicit
        if pb.forces:
            S = ev.surface_stiffness(pb)
            if pb.far is None:
                far_ss = -2.0 * math.pi * pb.R * float(surface_pressure(pb.forces, np.array([hb]))[0])
            else:
                far_ss = pb.far_surface_stiffness(hb)
            dF = dF + pb.W @ (S[:, None] * dh) + far_ss * dh[-1]
        return dF

    def _state_derivatives(self, ev, S, Sdot, explicit=True):
        """(d p_hd, d h, d Z') (N x P, N x P, P) of the state derivative S and its rate Sdot at ev;
        ``explicit``: with the parameters' own share (the outer pressure's mu, the prescribed offset)."""
        pb, sl = self.pb, self.system.slices
        P = S.shape[1]
        dh = np.zeros((pb.N, P))
        dzdot = np.zeros(P)
        if "deflection" in sl:
            dh += S[sl["deflection"]]
        if "apex" in sl:
            dh += S[sl["apex"]][0][None, :]
            dzdot = Sdot[sl["apex"]][0].copy()
        elif explicit and "offset" in self.names:
            dh[:, self.names.index("offset")] += 1.0
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        dp = np.empty((pb.N, P))
        dp[:-1] = S[sl["pressure"]]
        dp[-1] = dpb_dh * dh[-1] + dpb_dv * dzdot
        if explicit and "viscosity" in self.names:
            dp[-1, self.names.index("viscosity")] += ev.pressure(pb)[-1] / pb.mu
        return dp, dh, dzdot

    def jacobian_times(self, ev, a0, V):
        """``(G_x + a0 G_x') V`` (n x P) without forming the Jacobian (:meth:`System.jacobian` times V)."""
        pb, sysm = self.pb, self.system
        sl = sysm.slices
        Vdot = a0 * V
        dp, dh, dzdot = self._state_derivatives(ev, V, Vdot, explicit=False)
        out = np.empty_like(V)
        rate = np.zeros((pb.N, V.shape[1]))
        if "deflection" in sl:
            rate += Vdot[sl["deflection"]]
        if "apex" in sl:
            rate += dzdot[None, :]
        out[sl["pressure"]] = (pb.M @ rate + pb.disc.reynolds.linearised_times(ev.h, ev.pressure(pb), dp, dh))[:-1]
        if "deflection" in sl:
            S = ev.surface_stiffness(pb)
            out[sl["deflection"]] = V[sl["deflection"]] - pb.K @ (dp + S[:, None] * dh)
        if "apex" in sl:
            dF = self.force_derivative(ev, dp, dh, dzdot, 0.0)
            out[sl["apex"]] = pb.cantilever.spring_constant * V[sl["apex"]] - dF[None, :]
        return out

    # -- the run loop's calls ------------------------------------------------------------
    def _factor(self, ev, a0):
        sysm = self.system
        J = sysm.jacobian(ev, a0) * sysm.scale[None, :]
        rows = 1.0 / np.abs(J).max(axis=1)
        return linalg.lu_factor(J * rows[:, None], check_finite=False), rows

    def _solve(self, lu, rhs):
        return self.system.scale[:, None] * linalg.lu_solve(lu[0], rhs * lu[1][:, None], check_finite=False)

    def start(self, system, t, x, xdot):
        """The initial state's derivative: ``G_x s0 = -G_theta`` at the initial rate (see module notes)."""
        self.system = system
        ev = system.evaluate(t, x, xdot)
        G, _ = self.explicit(ev)
        S = self._solve(self._factor(ev, 0.0), -G)
        self.hist = [(float(t), S)]
        self._last = (ev, S, np.zeros_like(S), None)

    def _predict(self, t):
        """Lagrange extrapolation of S through the last (up to) three accepted points."""
        pts = self.hist[-3:]
        acc = 0.0
        for j, (tj, Sj) in enumerate(pts):
            lj = 1.0
            for m_, (tm, _) in enumerate(pts):
                if m_ != j:
                    lj *= (t - tm) / (tj - tm)
            acc = acc + lj * Sj
        return acc

    def accepted(self, t, x, xdot, coefficients, ev=None, lu=None):
        """One accepted BDF step to ``(t, x)`` with coefficients ``(a0, a_rest, order)``.

        ``lu``: the integrator's factorised Newton matrix ``((lu, piv), row scales)`` (possibly built at an
        earlier state and a0): S is then iterated with it to :attr:`tol` on the exact tangent residual
        (``exact=False``); without it, or if that iteration stalls, the matrix is refactorised here.
        """
        sysm = self.system
        a0, a_rest, order = coefficients
        if ev is None or ev.x is not x:
            ev = sysm.evaluate(t, x, xdot)
        past = [self.hist[-1][1]] + ([self.hist[-2][1]] if order == 2 else [])
        H = sum(a * s for a, s in zip(a_rest, past))
        G, dF_explicit = self.explicit(ev)
        rhs = G + self.rate_times(ev, H)
        S = None
        if lu is not None and not self.exact:
            S = self._iterate(ev, a0, rhs, lu, self._predict(t))
        if S is None:
            self.counts["factorisations"] += 1
            S = self._solve(self._factor(ev, a0), -rhs)
        self.hist = (self.hist + [(float(t), S)])[-3:]
        self._last = (ev, S, a0 * S + H, dF_explicit)

    def _iterate(self, ev, a0, rhs, lu, S):
        """Modified Newton on ``J S + rhs = 0`` with a stale factorisation; None if it does not converge."""
        scale = self.system.scale[:, None]
        inc_prev = math.inf
        for it in range(_MAX_ITERATIONS):
            res = self.jacobian_times(ev, a0, S) + rhs
            dS = -scale * _getrs(lu[0][0], lu[0][1], res * lu[1][:, None])[0]
            S = S + dS
            self.counts["iterations"] += 1
            size = np.abs(S / scale).max(axis=0)
            inc = float((np.abs(dS / scale).max(axis=0) / np.where(size > 0, size, 1.0)).max())
            if not math.isfinite(inc):
                return None
            if it == 0:
                if inc < 0.5 * self.tol:
                    return S
                inc_prev = inc
                continue
            rate = inc / inc_prev
            inc_prev = inc
            if rate >= 0.9:
                return None
            if inc * rate / (1.0 - rate) < self.tol:
                return S
        return None

    def record(self, i):
        """Store the outputs' derivatives at output sample ``i`` (the newest state)."""
        ev, S, Sdot, dF_explicit = self._last
        if dF_explicit is None:
            _, dF_explicit = self.explicit(ev)
        dp, dh, dzdot = self._state_derivatives(ev, S, Sdot)
        dF = self.force_derivative(ev, dp, dh, dzdot, dF_explicit)
        self._store(i, ev.t, dF, S)

    def _store(self, i, t, dF, S):
        sl, names = self.system.slices, self.names
        if "apex" in sl:
            dZ = S[sl["apex"]][0].copy()
            dd = dZ - np.array([1.0 if n == "offset" else 0.0 for n in names])
        else:
            dZ = np.array([1.0 if n == "offset" else 0.0 for n in names])
            dd = None
        self.rows[i] = (float(t), np.asarray(dF, dtype=float), dZ, dd)

    def one_way(self, i, t, p_hd, w, h):
        """A one-way coupled sample (prescribed apex): the quasi-static formulas differentiated; it
        restarts the tangent's history as the run restarts its integrator there."""
        pb, sysm = self.pb, self.system
        parts = {"pressure": p_hd[:-1]}
        if "deflection" in sysm.slices:
            parts["deflection"] = np.zeros(pb.N)
        x_r = sysm.join(**parts)
        ev_r = sysm.evaluate(t, x_r, np.zeros_like(x_r))  # the rigid gap, no flow of the wall
        G, _ = self.explicit(ev_r)
        sl = sysm.slices
        A = ev_r.stiffness(pb)
        dp_f = np.linalg.solve(A[:-1, :-1], -G[sl["pressure"]])
        P = len(self.names)
        S = np.zeros((sysm.size, P))
        S[sl["pressure"]] = dp_f
        dw = 0.0
        if "deflection" in sl:
            dw = pb.K[:, :-1] @ dp_f - G[sl["deflection"]]
            S[sl["deflection"]] = dw
        dh_r = np.zeros((pb.N, P))
        if "offset" in self.names:
            dh_r[:, self.names.index("offset")] = 1.0
        dpb_dh, _ = ev_r.outer_derivatives(pb)
        dp = np.empty((pb.N, P))
        dp[:-1] = dp_f
        dp[-1] = dpb_dh * dh_r[-1]
        if "viscosity" in self.names:
            dp[-1, self.names.index("viscosity")] += p_hd[-1] / pb.mu
        # the force is read at the deformed gap with the rigid-gap pressure (as the run records it)
        x = sysm.join(**{**parts, "deflection": w}) if "deflection" in sl else x_r
        ev = sysm.evaluate(t, x, np.zeros_like(x))
        _, dF_explicit = self.explicit(ev)
        dF = self.force_derivative(ev, dp, dh_r + dw, np.zeros(P), dF_explicit)
        self._store(i, t, dF, S)
        self.hist = [(float(t), S)]
        self._last = (ev, S, np.zeros_like(S), None)

    def result(self, res):
        """The :class:`Sensitivities` of the samples recorded (those of the Result ``res``)."""
        idx = sorted(self.rows)
        t = np.array([self.rows[i][0] for i in idx])
        cols = {k: np.array([self.rows[i][k] for i in idx]) for k in (1, 2)}
        force = {n: cols[1][:, j] for j, n in enumerate(self.names)}
        apex = {n: cols[2][:, j] for j, n in enumerate(self.names)}
        defl = None
        if self.pb.cantilever is not None:
            d = np.array([self.rows[i][3] for i in idx])
            defl = {n: d[:, j] for j, n in enumerate(self.names)}
        return Sensitivities(self.names, t, force, apex, defl, dict(self.counts))


def simulate_sensitivities(scene, parameters, *, operator_derivatives=None, exact: bool = False,
                           tangent_tolerance: float = DEFAULT_TOLERANCE, **simulate_options):
    """Run :func:`afm_ehd.simulate` and the derivatives of its outputs along the parameters.

    Parameters
    ----------
    scene : Scene
        An elastic (not viscoelastic) or rigid wall, with or without cantilever.
    parameters : sequence of str or mapping
        Names (:data:`BUILTIN_PARAMETERS`) or ``name -> None`` (built in) /
        :class:`LawParameter` (a surface-force law parameter).
    operator_derivatives : mapping, optional
        ``name -> dK/d theta`` [m/Pa per unit] on the run's grid, for operator
        parameters that are not built in (a layer's nu or L): a callable taking the
        run's :class:`~afm_ehd.solvers._setup.Discretisation` and returning the matrix.
    exact : bool
        Refactorise the Newton matrix at every converged state (the reference); by
        default the integrator's own factorisation is reused and the tangent
        iterated on its exact residual to ``tangent_tolerance`` (relative, per
        parameter), refactorising only where that iteration stalls.
    tangent_tolerance : float
        See ``exact``.
    **simulate_options
        As for :func:`afm_ehd.simulate` (``preset``, ``tolerance``, ``samples``, ``coupling``, ...).

    Returns
    -------
    (Result, Sensitivities)

    Raises
    ------
    ValueError
        A parameter the scene does not have or that is not supported.
    As :func:`afm_ehd.simulate` otherwise.
    """
    from .time_domain import _simulate

    if isinstance(parameters, str):
        parameters = [parameters]
    if not isinstance(parameters, dict):
        parameters = {n: None for n in parameters}
    ops = dict(operator_derivatives or {})

    def factory(pb):
        return Tangent(pb, parameters, {n: (f(pb.disc) if callable(f) else f) for n, f in ops.items()},
                       exact=exact, tol=tangent_tolerance)

    return _simulate(scene, tangent=factory, **simulate_options)
