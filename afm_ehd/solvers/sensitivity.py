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

The initial state is differentiated as the state it solves: at rest
(``initial="rest"``, zero rate) ``G(t0, x0, 0) = 0``; the quasi-steady start
(``"steady"``) together with its rate, which keeps ``dG/dt = 0`` along the
motion (:meth:`Tangent._steady_start`; holding the rate fixed instead was off
by up to 0.2 of the largest derivative on a soft wall moving from the start).

Cost (bench_sensitivity.py): one tangent iteration per step is one linearised
evaluation of the residual -- one Reynolds product on the quadrature points'
sparse maps, one product with the wall operator, one with the force weights,
for the state, its rate and every parameter's explicit share at once -- and one
multi-right-hand-side solve with the integrator's factorisation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, sparse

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
    the scene's own only in this parameter; ``step`` [parameter unit] > 0. The
    derivative is ``(p(plus) - p(minus)) / (2 step)``; ``minus`` may be the scene's
    own laws (a one-sided difference over ``2 step``), whose pressures each step
    has already computed, so the difference then costs one law evaluation, not two.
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
        self._w = self._z = None
        self.system = None
        self._M = sparse.csr_matrix(pb.M)  # (banded: the tangent's products with it at every step)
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
                # a minus side that is the scene's own law (a one-sided difference) takes the pressure the
                # step has already computed there (its index into the law pressures; None: evaluated)
                self._laws[n] = [(fp, fm, unchecked(fp, "pressure"), i if fm == pb.forces[i] else None,
                                  unchecked(fm, "pressure"))
                                 for i, (fp, fm) in enumerate(zip(s.plus, s.minus)) if fp != fm]

    # -- explicit derivatives ------------------------------------------------------------
    def _law_derivative(self, name, ev):
        """d p_sf / d theta at the gaps of ``ev``, and the far-field force's derivative (at the last node)."""
        spec = self.specs[name]
        pb = self.pb
        h = ev.h
        dp = None
        hb = float(h[-1])
        dfar = 0.0
        for fp, fm, p_plus, own, p_minus in self._laws[name]:
            d = p_plus(h) - (ev.law_pressures(pb)[own] if own is not None else p_minus(h))
            dp = d if dp is None else dp + d
            dfar += pb.far_surface_force(fp, hb) - pb.far_surface_force(fm, hb)
        if dp is None:
            dp = np.zeros_like(h)
        return dp / (2.0 * spec.step), dfar / (2.0 * spec.step)

    # -- the tangent's linear operator -------------------------------------------------------
    def explicit_parts(self, ev):
        """The parameters' explicit residual derivatives at ``ev`` as the pieces :meth:`linear` adds in.

        ``G_theta`` is never assembled column by column: each parameter's share enters the linearised rows
        where the state's own perturbations do, so one product per operator serves the state and every
        parameter (one Reynolds product, one K product, one W product per tangent iteration):

        * ``dp_out`` (P,): the outer-node pressure's own change (the viscosity's p_b / mu);
        * ``Y`` (N x P) or None: a pressure seen by the Reynolds stiffness only (the viscosity's -p / mu);
        * ``X`` (N x P) or None: a pressure seen by the wall and the force (a law's d p_sf / d theta);
        * ``XK`` (N x P) or None: seen by the wall only (E, a half-space's nu: ``dK p_tot = -K XK``);
        * ``Gw`` (N x P) or None: wall rows given as such (operator derivatives: ``-dK p_tot``);
        * ``dh`` (P,) or None: a shift of every gap (the offset of a prescribed apex);
        * ``F`` (P,): the force's own change (far field); ``Gz`` (P,): the apex row's (offset, k).
        """
        pb = self.pb
        P, N = len(self.names), pb.N
        hb = float(ev.h[-1])
        parts = {"dp_out": np.zeros(P), "Y": None, "X": None, "XK": None, "Gw": None, "dh": None,
                 "F": np.zeros(P), "Gz": np.zeros(P)}
        p = ev.pressure(pb)
        p_tot = None
        for j, name in enumerate(self.names):
            spec = self.specs[name]
            if isinstance(spec, LawParameter):
                dp_sf, dfar = self._law_derivative(name, ev)
                if parts["X"] is None:
                    parts["X"] = np.zeros((N, P))
                parts["X"][:, j] = dp_sf
                parts["F"][j] = dfar
            elif name == "viscosity":
                mu = pb.mu
                if parts["Y"] is None:
                    parts["Y"] = np.zeros((N, P))
                parts["Y"][:, j] = p * (-1.0 / mu)
                parts["dp_out"][j] = p[-1] / mu
                parts["F"][j] = pb.far_viscous_force(ev.zdot, hb) / mu
            elif name in self.ops:
                if p_tot is None:
                    p_tot = p + (ev.surface_pressure(pb) if pb.forces else 0.0)
                if parts["Gw"] is None:
                    parts["Gw"] = np.zeros((N, P))
                parts["Gw"][:, j] = -(self.ops[name] @ p_tot)
            elif name in ("E", "nu"):
                if p_tot is None:
                    p_tot = p + (ev.surface_pressure(pb) if pb.forces else 0.0)
                if parts["XK"] is None:
                    parts["XK"] = np.zeros((N, P))
                wall = pb.scene.wall
                nu = wall.poisson_ratio
                # dK/dE = -K / E, dK/dnu = -K 2 nu / (1 - nu^2) (half-space): -dK p_tot = -K (c p_tot)
                c = 1.0 / wall.youngs_modulus if name == "E" else 2.0 * nu / (1.0 - nu * nu)
                parts["XK"][:, j] = -c * p_tot
            elif name == "offset":
                if "apex" in self.system.slices:
                    parts["Gz"][j] = -pb.cantilever.spring_constant
                else:  # the prescribed apex moves: every gap by one at fixed Z'
                    parts["dh"] = np.zeros(P)
                    parts["dh"][j] = 1.0
            elif name == "spring_constant":
                parts["Gz"][j] = ev.Z - pb.cantilever.rest_height(pb.apex(ev.t))
        return parts

    def _consts(self, ev):
        """Scalars of ``ev`` the linearised rows share (outer pressure, far field, surface stiffness)."""
        pb = self.pb
        hb = float(ev.h[-1])
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        far_dh, far_v = pb.far_viscous_force_derivatives(ev.zdot, hb)
        Sv = None
        if pb.forces:
            Sv = ev.surface_stiffness(pb)
            if pb.far is None:  # Derjaguin: d/dh_b of 2 pi R W(h_b) is -2 pi R p_sf(h_b)
                far_dh = far_dh - 2.0 * math.pi * pb.R * float(ev.surface_pressure(pb)[-1])
            else:
                far_dh = far_dh + pb.far_surface_stiffness(hb)
        return dpb_dh, dpb_dv, far_dh, far_v, Sv, pb.disc.reynolds.linearisation(ev.h, ev.pressure(pb))

    def _perturbation(self, ev, S, Sdot, parts, consts):
        """(dp, dh, dzdot, q, u) of the state derivative S (n x P), its rate Sdot and the explicit parts:
        the nodal pressure, gap and apex-rate derivatives, ``q = dp + p_sf' dh`` (the total pressure the wall
        feels) and ``u`` the force's (q plus the laws' own change)."""
        sl = self.system.slices
        dpb_dh, dpb_dv, _, _, Sv, _ = consts
        P = S.shape[1]
        N = self.pb.N
        if self._w is not None:
            dh = S[self._w].copy()
            if self._z is not None:
                dh += S[self._z]
        elif self._z is not None:
            dh = np.repeat(S[self._z], N, axis=0)
        else:
            dh = np.zeros((N, P))
        if self._z is not None:
            dzdot = Sdot[self._z][0]
        else:
            dzdot = np.zeros(P)
        if parts is not None and parts["dh"] is not None:
            dh += parts["dh"][None, :]
        dp = np.empty((N, P))
        dp[:-1] = S[sl["pressure"]]
        dp[-1] = dpb_dh * dh[-1] + dpb_dv * dzdot
        if parts is not None:
            dp[-1] += parts["dp_out"]
        q = dp if Sv is None else dp + Sv[:, None] * dh
        u = q if parts is None or parts["X"] is None else q + parts["X"]
        return dp, dh, dzdot, q, u

    def _force_of(self, dh, dzdot, u, parts, consts):
        _, _, far_dh, far_v, _, _ = consts
        dF = self.pb.W @ u + far_dh * dh[-1] + far_v * dzdot
        return dF if parts is None else dF + parts["F"]

    def linear(self, ev, S, Sdot, parts=None, consts=None, force=False):
        """``G_x S + G_x' Sdot`` (n x P), plus ``G_theta`` with the explicit ``parts`` (:meth:`explicit_parts`);
        with ``force`` also the total force derivative (P,)."""
        pb, sysm = self.pb, self.system
        sl = sysm.slices
        if consts is None:
            consts = self._consts(ev)
        dp, dh, dzdot, q, u = self._perturbation(ev, S, Sdot, parts, consts)
        out = np.empty_like(S)
        if self._w is not None:
            rate = Sdot[self._w] + dzdot[None, :] if self._z is not None else Sdot[self._w]
        else:
            rate = np.repeat(dzdot[None, :], pb.N, axis=0)
        dpr = dp if parts is None or parts["Y"] is None else dp + parts["Y"]
        out[sl["pressure"]] = (self._M @ rate + pb.disc.reynolds.linearised_apply(consts[5], dpr, dh))[:-1]
        if self._w is not None:
            v = u if parts is None or parts["XK"] is None else u + parts["XK"]
            wall = S[self._w] - pb.K @ v
            if parts is not None and parts["Gw"] is not None:
                wall += parts["Gw"]
            out[self._w] = wall
        dF = None
        if force or self._z is not None:
            dF = self._force_of(dh, dzdot, u, parts, consts)
        if self._z is not None:
            row = pb.cantilever.spring_constant * S[self._z][0] - dF
            if parts is not None:
                row += parts["Gz"]
            out[self._z] = row
        return (out, dF) if force else out

    def explicit(self, ev):
        """``G_theta`` at ``ev`` (n x P) and the explicit force derivative (P,) at fixed x, x' and p_hd."""
        Z = np.zeros((self.system.size, len(self.names)))
        return self.linear(ev, Z, Z, self.explicit_parts(ev), force=True)

    def rate_times(self, ev, V):
        """``G_x' V`` (n x P): the residual's derivative along the rates (the blocks' a0 terms)."""
        return self.linear(ev, np.zeros_like(V), V)

    def jacobian_times(self, ev, a0, V):
        """``(G_x + a0 G_x') V`` (n x P) without forming the Jacobian (:meth:`System.jacobian` times V)."""
        return self.linear(ev, V, a0 * V)

    def force_derivative(self, ev, S, Sdot, parts):
        """Total d F / d theta (P,) of the state derivative S, its rate Sdot and the explicit parts."""
        consts = self._consts(ev)
        _, dh, dzdot, _, u = self._perturbation(ev, S, Sdot, parts, consts)
        return self._force_of(dh, dzdot, u, parts, consts)

    # -- the run loop's calls ------------------------------------------------------------
    @property
    def system(self):
        return self._system

    @system.setter
    def system(self, system):
        self._system = system
        if system is not None:
            self._w = system.slices.get("deflection")
            self._z = system.slices.get("apex")
            self._inv_scale = 1.0 / system.scale[:, None]

    def _factor(self, ev, a0):
        sysm = self.system
        J = sysm.jacobian(ev, a0) * sysm.scale[None, :]
        rows = 1.0 / np.abs(J).max(axis=1)
        return linalg.lu_factor(J * rows[:, None], check_finite=False), rows

    def _solve(self, lu, rhs):
        return self.system.scale[:, None] * linalg.lu_solve(lu[0], rhs * lu[1][:, None], check_finite=False)

    def start(self, system, t, x, xdot):
        """The initial state's derivative: at rest (``xdot = 0``) ``G_x s0 = -G_theta``; a quasi-steady start
        (a rate) with its rate's own dependence on theta (:meth:`_steady_start`)."""
        self.system = system
        ev = system.evaluate(t, x, xdot)
        parts = self.explicit_parts(ev)
        if np.any(xdot):
            S, Sdot = self._steady_start(ev, parts)
        else:
            Sdot = np.zeros((system.size, len(self.names)))
            S = self._solve(self._factor(ev, 0.0), -self.linear(ev, Sdot, Sdot, parts))
        self.hist = [(float(t), S)]
        self._last = (ev, S, Sdot, parts)

    def _steady_start(self, ev, parts):
        """``(s0, s0')`` of the quasi-steady start (:func:`.initial.initial_state`, ``initial="steady"``).

        That state solves ``R(t0, x, v) = 0`` with ``v`` the rate that keeps it steady, ``dR/dt = 0`` along
        ``(1, v)``; the latter is taken as the central difference ``Phi = [R(t0 + e, x + e v, v) - R(t0 - e,
        x - e v, v)] / 2e`` (e = 1e-4 of the time scale, the step of the start's own rate iteration).
        Both differentiated along theta give one linear system of twice the state's size,

            G_x s + G_x' s' = -G_theta,
            [G_x(+) (s + e s') + G_x'(+) s' + G_theta(+) - (the same at -)] / 2e = 0,

        with the Jacobians at the three states formed and factorised once.
        """
        pb, sysm = self.pb, self.system
        n, P = sysm.size, len(self.names)
        t, x, v = ev.t, ev.x, ev.xdot
        e = 1e-4 * pb.motion.time_scale
        Z = np.zeros((n, P))
        G0 = self.linear(ev, Z, Z, parts)
        shifted = [sysm.evaluate(t + sgn * e, x + sgn * e * v, v) for sgn in (1.0, -1.0)]
        Gs = [self.linear(evs, Z, Z, self.explicit_parts(evs)) for evs in shifted]
        Jx, Jd = [], []
        for evs in (ev, *shifted):
            j0 = sysm.jacobian(evs, 0.0)
            Jx.append(j0)
            Jd.append(sysm.jacobian(evs, 1.0) - j0)  # (the blocks are linear in a0)
        A = np.empty((2 * n, 2 * n))
        A[:n, :n], A[:n, n:] = Jx[0], Jd[0]
        A[n:, :n] = (Jx[1] - Jx[2]) / (2.0 * e)
        A[n:, n:] = 0.5 * (Jx[1] + Jx[2]) + (Jd[1] - Jd[2]) / (2.0 * e)
        rhs = -np.vstack([G0, (Gs[0] - Gs[1]) / (2.0 * e)])
        cols = np.concatenate([sysm.scale, sysm.scale / pb.motion.time_scale])
        A *= cols[None, :]
        rows = 1.0 / np.abs(A).max(axis=1)
        sol = cols[:, None] * linalg.solve(A * rows[:, None], rhs * rows[:, None], check_finite=False)
        return sol[:n], sol[n:]

    def _predict(self, t):
        """Lagrange extrapolation of S through the last (up to) three accepted points."""
        pts = self.hist
        if len(pts) == 1:
            return pts[0][1]
        ts = [p[0] for p in pts]
        acc = None
        for j, (tj, Sj) in enumerate(pts):
            lj = 1.0
            for m_, tm in enumerate(ts):
                if m_ != j:
                    lj *= (t - tm) / (tj - tm)
            acc = lj * Sj if acc is None else acc + lj * Sj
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
        H = a_rest[0] * self.hist[-1][1]
        if order == 2:
            H += a_rest[1] * self.hist[-2][1]
        parts = self.explicit_parts(ev)
        consts = self._consts(ev)
        S = None
        if lu is not None and not self.exact:
            S = self._iterate(ev, a0, H, parts, consts, lu, self._predict(t))
        if S is None:
            self.counts["factorisations"] += 1
            rhs = self.linear(ev, np.zeros_like(H), H, parts, consts)
            S = self._solve(self._factor(ev, a0), -rhs)
        self.hist = (self.hist + [(float(t), S)])[-3:]
        self._last = (ev, S, a0 * S + H, parts, consts)

    def _iterate(self, ev, a0, H, parts, consts, lu, S):
        """Modified Newton on the tangent residual ``G_x S + G_x' (a0 S + H) + G_theta = 0`` with a stale
        factorisation (one linearised evaluation per iteration); None if it does not converge."""
        scale = self.system.scale[:, None]
        inv_scale = self._inv_scale
        (lu_, piv), rows = lu
        rows = rows[:, None]
        inc_prev = math.inf
        for it in range(_MAX_ITERATIONS):
            res = self.linear(ev, S, a0 * S + H, parts, consts)
            dS = scale * _getrs(lu_, piv, res * rows)[0]
            S = S - dS
            self.counts["iterations"] += 1
            size = np.abs(S * inv_scale).max(axis=0)
            inc = float((np.abs(dS * inv_scale).max(axis=0) / np.where(size > 0, size, 1.0)).max())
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
        ev, S, Sdot, parts = self._last[:4]
        consts = self._last[4] if len(self._last) > 4 else self._consts(ev)
        _, dh, dzdot, _, u = self._perturbation(ev, S, Sdot, parts, consts)
        self._store(i, ev.t, self._force_of(dh, dzdot, u, parts, consts), S)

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
        ev_parts = self.explicit_parts(ev)
        consts = self._consts(ev)
        dh = dh_r + dw
        q = dp if consts[4] is None else dp + consts[4][:, None] * dh
        u = q if ev_parts["X"] is None else q + ev_parts["X"]
        self._store(i, t, self._force_of(dh, np.zeros(P), u, ev_parts, consts), S)
        self.hist = [(float(t), S)]
        self._last = (ev, S, np.zeros_like(S), ev_parts, consts)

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
