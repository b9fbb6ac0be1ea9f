"""The time-domain state as blocks that scene components contribute.

The unknowns of the differential-algebraic system are stacked from blocks,
each owning a slice of the state vector, the residual rows of its equation,
the Jacobian of those rows against every block, and its share of the local
error norm:

=============  ======  =======================================================  ============================
block          size    equation (rows)                                          present when
=============  ======  =======================================================  ============================
pressure       N - 1   Reynolds, Galerkin: ``M (Z' + w') + A(h) p_hd = 0``      always
deflection     N       wall: ``w - K (p_hd + p_sf(h)) = 0``                     the wall is elastic
deflection     N       ``w + tau_eta w' - K_g p - sum a_i q_i = 0``             the wall is viscoelastic
relaxation     n N     ``tau_i q_i' + q_i - w = 0``, i = 1..n                   ... with n Prony terms
apex           1       cantilever: ``k (Z - Z_base - offset) - F = 0``          the scene has a cantilever
=============  ======  =======================================================  ============================

(viscoelastic wall: ``K_g`` the operator at the instantaneous modulus
``E_g = E_inf + sum E_i``, ``a_i = E_i / E_g``, ``tau_eta = eta / E_g``;
derivation in docs/model.md.)

``h = Z + f(r) + w`` (``f = r^2 / 2R`` for the paraboloid); ``Z`` and ``Z'`` are the prescribed motion's
unless the apex block makes ``Z`` an unknown. The pressure block's error
share is that of the force, the deflection block's that of the deflection,
the apex block's that of the apex height (over the minimum gap). A new state
variable (viscoelastic internal variables, say) is one more block.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics.surface_forces import unchecked
from .problem import Problem
from .static import surface_pressure_derivative

__all__ = ["System", "Evaluation", "ERROR_ATOL"]

#: Absolute error floors of the error norm (relative to the gap and force scales):
#: 10x the Newton floor, since a budget below what Newton resolves would reject
#: every step (seen at the start of runs with rtol <= 1e-7).
ERROR_ATOL = 1e-9


class Evaluation:
    """The state at one time with everything the residual rows share (gap, pressure, stiffness)."""

    __slots__ = ("t", "x", "xdot", "_system", "_parts", "Z", "zdot", "w", "wdot", "h", "p_hd", "A", "S", "_dpb",
                 "_laws", "_F", "_hmin")

    def __init__(self, system: "System", t, x, xdot):
        # built at every Newton iteration: only what every residual needs is formed here, the rest on demand
        self.t, self.x, self.xdot = t, x, xdot
        self._system = system
        ws = system._w_slice
        if ws is None:
            self.w = w = self.wdot = None
        else:
            self.w = w = x[ws]
            self.wdot = xdot[ws]
        if system._apex_i is not None:
            i = system._apex_i
            self.Z = Z = float(x[i])
            self.zdot = float(xdot[i])
            self.h = system.pb.gap_at(Z, w if w is not None else 0.0)
        else:
            # the prescribed motion at t, shared by all evaluations at one time (Newton iterations,
            # corrector and predictor); h = (Z + r2) + w as in Problem.gap
            self.Z, self.zdot, base = system.motion_at(t)
            self.h = base + w if w is not None else base + 0.0
        self._parts = self.p_hd = self.A = self.S = self._dpb = self._laws = self._F = self._hmin = None

    @property
    def parts(self) -> dict:
        """The state vector's parts by block name (views of ``x``)."""
        if self._parts is None:
            x = self.x
            self._parts = {name: x[s] for name, s in self._system._items}
        return self._parts

    @property
    def hmin(self) -> float:
        """Smallest nodal gap [m]."""
        if self._hmin is None:
            self._hmin = float(self.h.min())
        return self._hmin

    def pressure(self, pb):
        """Hydrodynamic pressure at every node (the outer node carries the closed-form outer solution)."""
        if self.p_hd is None:
            p = np.empty(pb.N)
            p[:-1] = self.x[self._system._p_slice]
            p[-1] = pb.outer_pressure(self.zdot, self.h[-1])
            self.p_hd = p
        return self.p_hd

    def law_pressures(self, pb):
        """Each surface-force law's nodal pressure [Pa] (their unchecked fast paths: the gaps are
        checked once here; a bad gap goes through the checked methods, which raise)."""
        if self._laws is None:
            h = self.h
            if self.hmin > 0.0 and float(h.max()) < math.inf:
                self._laws = [fast(h) for fast in pb._fast_pressures]
            else:
                self._laws = [f.pressure(h) for f in pb.forces]
        return self._laws

    def surface_pressure(self, pb):
        """Sum of the surface pressures [Pa] at the nodes, summed as :func:`.static.surface_pressure`."""
        out = None
        for value in self.law_pressures(pb):
            out = value if out is None else out + value
        return np.zeros_like(self.h) if out is None else np.asarray(out, dtype=float)

    def stiffness(self, pb):
        if self.A is None:
            self.A = pb.disc.reynolds.stiffness(self.h)
        return self.A

    def surface_stiffness(self, pb):
        """dp_sf/dh at the nodes [Pa/m]."""
        if self.S is None:
            self.S = surface_pressure_derivative(pb.forces, self.h) if pb.forces else np.zeros(pb.N)
        return self.S

    def outer_derivatives(self, pb):
        """(d p_b / d h_b, d p_b / d Z') of the outer-node pressure."""
        if self._dpb is None:
            self._dpb = pb.outer_pressure_derivatives(self.zdot, self.h[-1])
        return self._dpb

    def force(self, pb):
        if self._F is None:
            h = self.h
            laws = self.law_pressures(pb) if pb.forces and self.hmin > 0.0 else None
            self._F = pb.forces_at(self.t, self.pressure(pb), h, self.zdot, laws)
        return self._F


class _Block:
    name = ""

    def __init__(self, pb: Problem):
        self.pb = pb
        self.seen = 0.0  # largest value met so far (error scale)

    def error(self, ev_new, ev_pred, tol) -> float:
        raise NotImplementedError


class PressureBlock(_Block):
    """Free nodal pressures: the Reynolds rows; its error share is the force's."""

    name = "pressure"

    def __init__(self, pb):
        super().__init__(pb)
        self.size = pb.N - 1
        self.scale = pb.p_scale

    def residual(self, ev):
        pb = self.pb
        p_hd = ev.pressure(pb)
        rate = ev.zdot + ev.wdot if ev.wdot is not None else np.full(pb.N, ev.zdot)
        # A(h) p without forming A: most Newton iterations reuse a factorised Jacobian and need no A
        return (pb.M @ rate)[:-1] + pb.disc.reynolds.stiffness_times(ev.h, p_hd)[:-1]

    def jacobian(self, ev, a0, system):
        pb = self.pb
        A = ev.stiffness(pb)
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        JA = pb.disc.reynolds.stiffness_gap_derivative(ev.h, ev.pressure(pb))
        out = {"pressure": A[:-1, :-1]}
        if "deflection" in system.slices:
            J11w = a0 * pb.M[:-1, :] + JA[:-1, :]
            J11w[:, -1] += A[:-1, -1] * dpb_dh
            out["deflection"] = J11w
        if "apex" in system.slices:
            col = a0 * pb.m1[:-1] + JA[:-1, :].sum(axis=1) + A[:-1, -1] * (dpb_dh + a0 * dpb_dv)
            out["apex"] = col[:, None]
        return out

    def error(self, ev_new, ev_pred, tol):
        pb = self.pb
        F_new, _ = ev_new.force(pb)
        F_pred = ev_pred.force(pb)[0] if ev_pred.hmin > 0 else F_new
        # relative to the largest force met so far (floor: 1e-3 of the rigid viscous force,
        # which overestimates a soft wall's force several-fold and would loosen the control)
        self.seen = max(self.seen, abs(F_new))
        return abs(F_new - F_pred) / max(tol * max(1e-3 * pb.f_scale, self.seen), ERROR_ATOL * pb.f_scale)


class DeflectionBlock(_Block):
    """Nodal wall deflection: the wall rows ``w = K p``."""

    name = "deflection"

    def __init__(self, pb):
        super().__init__(pb)
        self.size = pb.N
        self.scale = pb.h_min_scale

    def residual(self, ev):
        pb = self.pb
        p_hd = ev.pressure(pb)
        p_tot = p_hd + (ev.surface_pressure(pb) if pb.forces else 0.0)
        return ev.w - pb.K @ p_tot

    def jacobian(self, ev, a0, system):
        pb = self.pb
        N = pb.N
        S = ev.surface_stiffness(pb)
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        J22 = np.eye(N) - pb.K * S[None, :]
        J22[:, -1] -= pb.K[:, -1] * dpb_dh
        out = {"pressure": -pb.K[:, :-1], "deflection": J22}
        if "apex" in system.slices:
            out["apex"] = (-(pb.K @ S) - pb.K[:, -1] * (dpb_dh + a0 * dpb_dv))[:, None]
        return out

    def error(self, ev_new, ev_pred, tol):
        w_sc = self.pb.h_min_scale
        self.seen = max(self.seen, float(np.abs(ev_new.w).max()))
        return float(np.abs(ev_new.w - ev_pred.w).max()) / max(tol * max(1e-3 * w_sc, self.seen), ERROR_ATOL * w_sc)


class ApexBlock(_Block):
    """Apex height of a sphere on a massless cantilever: ``k (Z - Z_base - offset) = F``."""

    name = "apex"

    def __init__(self, pb):
        super().__init__(pb)
        self.size = 1
        self.scale = pb.h_min_scale
        self.k = pb.cantilever.spring_constant

    def residual(self, ev):
        pb = self.pb
        rest = pb.cantilever.rest_height(pb.apex(ev.t))
        return np.array([self.k * (ev.Z - rest) - ev.force(pb)[0]])

    def force_gradient(self, ev, a0):
        """(dF/dp_free, dF/dw, dF/dZ) of the total force at fixed everything else."""
        pb = self.pb
        S = ev.surface_stiffness(pb)
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        hb = ev.h[-1]
        # far-field viscous force: closed form (with the slip factor) for the paraboloid, quadrature otherwise
        far_dh, far_v = pb.far_viscous_force_derivatives(ev.zdot, hb)
        far_h = pb.W[-1] * dpb_dh + far_dh
        if pb.far is None:
            far_h -= 2.0 * math.pi * pb.R * sum(float(unchecked(f, "pressure")(np.array([hb]))[0]) for f in pb.forces)
        else:
            far_h += pb.far_surface_stiffness(hb)
        dF_dw = pb.W * S
        dF_dw[-1] += far_h
        dF_dZ = float(dF_dw.sum()) + a0 * (pb.W[-1] * dpb_dv + far_v)
        return pb.W[:-1], dF_dw, dF_dZ

    def jacobian(self, ev, a0, system):
        dF_dp, dF_dw, dF_dZ = self.force_gradient(ev, a0)
        out = {"pressure": -dF_dp[None, :], "apex": np.array([[self.k - dF_dZ]])}
        if "deflection" in system.slices:
            out["deflection"] = -dF_dw[None, :]
        return out

    def error(self, ev_new, ev_pred, tol):
        h = self.pb.h_min_scale
        return abs(ev_new.Z - ev_pred.Z) / max(tol * h, ERROR_ATOL * h)


class System:
    """The blocks of one run, stacked into one state vector."""

    def __init__(self, pb: Problem):
        self.pb = pb
        self.blocks = [PressureBlock(pb)]
        if not pb.rigid and getattr(pb, "relaxation", None) is not None:
            self.blocks.append(ViscoelasticDeflectionBlock(pb))
            if pb.relaxation.moduli:
                self.blocks.append(RelaxationBlock(pb))
        elif not pb.rigid:
            self.blocks.append(DeflectionBlock(pb))
        if pb.cantilever is not None:
            self.blocks.append(ApexBlock(pb))
        self.slices = {}
        i = 0
        for b in self.blocks:
            self.slices[b.name] = slice(i, i + b.size)
            b.slice = self.slices[b.name]
            i += b.size
        self.size = i
        self.scale = np.concatenate([np.full(b.size, b.scale) for b in self.blocks])
        self.neg_scale = -self.scale
        # looked up once: every Newton iteration builds an Evaluation
        self._items = tuple(self.slices.items())
        self._w_slice = self.slices.get("deflection")
        self._apex_slice = self.slices.get("apex")
        self._apex_i = None if self._apex_slice is None else self._apex_slice.start
        self._p_slice = self.slices["pressure"]
        self._motion = (None, None)
        # the blocks of the elastic (or rigid) wall with or without a cantilever have one residual function
        # that writes every row in place (:meth:`_fused_residual`); other block sets stack their blocks' rows
        kinds = tuple(type(b) for b in self.blocks)
        self._fused = kinds in _FUSED_KINDS
        if self._fused:
            self._m1_free = np.ascontiguousarray(pb.m1[:-1])
            self._M_free = np.ascontiguousarray(pb.M[:-1])
            self._apex_block = self.blocks[-1] if kinds[-1] is ApexBlock else None
            self._neg_K_free = None if self._w_slice is None else -pb.K[:, :-1]

    def motion_at(self, t):
        """(Z, Z', Z + r2) of the prescribed motion at ``t``, kept for the last ``t`` asked for."""
        if self._motion[0] != t:
            pb = self.pb
            Z = pb.motion.apex_height(t)
            self._motion = (t, (Z, float(pb.motion.apex_velocity(t)), Z + pb.r2))
        return self._motion[1]

    def split(self, x) -> dict:
        return {name: x[s] for name, s in self.slices.items()}

    def join(self, **parts) -> np.ndarray:
        """The state vector from its parts; a block without a part may derive it (``b.default(parts)``)."""
        return np.concatenate([np.asarray(parts[b.name] if b.name in parts else b.default(parts),
                                          dtype=float).reshape(b.size) for b in self.blocks])

    @property
    def deflection_seen(self) -> float:
        """Largest |w| met so far [m] (0 for a rigid wall)."""
        return self.blocks[1].seen if len(self.blocks) > 1 and self.blocks[1].name == "deflection" else 0.0

    def evaluate(self, t, x, xdot) -> Evaluation:
        return Evaluation(self, t, x, xdot)

    def residual(self, ev) -> np.ndarray:
        if self._fused:
            return self._fused_residual(ev)
        return np.concatenate([b.residual(ev) for b in self.blocks])

    def _fused_residual(self, ev) -> np.ndarray:
        """The rows of :class:`PressureBlock`, :class:`DeflectionBlock` and :class:`ApexBlock` (those present)
        written into one vector: the same equations as their ``residual`` methods, summed in another order
        (round-off), at a third of the Python cost (the Newton iteration's hot path)."""
        pb = self.pb
        out = np.empty(self.size)
        p_hd = ev.pressure(pb)
        h = ev.h
        n1 = pb.N - 1
        r1 = out[:n1]
        # Reynolds rows M (Z' + w') + A(h) p, A(h) p without forming A
        r1[:] = pb.disc.reynolds.stiffness_times_free(h, p_hd)
        ws = self._w_slice
        if ws is None:
            r1 += ev.zdot * self._m1_free
        else:
            r1 += self._M_free @ (ev.wdot + ev.zdot)
            # wall rows w - K (p_hd + p_sf(h))
            if pb.forces:
                laws = ev.law_pressures(pb)
                p_tot = p_hd + laws[0]
                for value in laws[1:]:
                    p_tot += value
            else:
                p_tot = p_hd
            r2 = out[ws]
            np.matmul(pb.K, p_tot, out=r2)
            np.subtract(ev.w, r2, out=r2)
        ab = self._apex_block
        if ab is not None:
            out[self._apex_i] = ab.k * (ev.Z - pb.cantilever.rest_height(pb.apex(ev.t))) - ev.force(pb)[0]
        return out

    def jacobian(self, ev, a0) -> np.ndarray:
        """dR/dx + a0 dR/dx' (a0 the BDF coefficient of the newest state)."""
        if self._fused:
            return self._fused_jacobian(ev, a0)
        J = np.empty((self.size, self.size))
        for b in self.blocks:
            rows = self.slices[b.name]
            cols = b.jacobian(ev, a0, self)
            for other in self.blocks:
                J[rows, self.slices[other.name]] = cols.get(other.name, 0.0)
        return J

    def _fused_jacobian(self, ev, a0) -> np.ndarray:
        """The Jacobian of :meth:`_fused_residual`: the blocks' ``jacobian`` entries, written straight into
        one matrix (no per-block temporaries), the Reynolds stiffness and its gap derivative from one pass
        (:meth:`~afm_ehd.numerics.reynolds.ReynoldsDiscretisation.stiffness_pair`)."""
        pb = self.pb
        n1 = pb.N - 1
        # column-major, as LAPACK's getrf takes it: the factorisation then needs no transposed copy
        J = np.empty((self.size, self.size), order="F")
        A, JA = pb.disc.reynolds.stiffness_pair(ev.h, ev.pressure(pb))
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        ws, ai = self._w_slice, self._apex_i
        # Reynolds rows (PressureBlock.jacobian)
        J[:n1, :n1] = A[:-1, :-1]
        if ws is not None:
            Jpw = J[:n1, ws]
            np.multiply(self._M_free, a0, out=Jpw)
            Jpw += JA[:-1]
            Jpw[:, -1] += A[:-1, -1] * dpb_dh
        if ai is not None:
            J[:n1, ai] = a0 * self._m1_free + JA[:-1, :].sum(axis=1) + A[:-1, -1] * (dpb_dh + a0 * dpb_dv)
        if ws is not None:
            # wall rows (DeflectionBlock.jacobian): I - K S, the outer node's pressure through its gap
            K = pb.K
            S = ev.surface_stiffness(pb)
            J[ws, :n1] = self._neg_K_free
            Jww = J[ws, ws]
            np.multiply(K, -S, out=Jww)
            Jww.flat[::pb.N + 1] += 1.0
            Jww[:, -1] -= K[:, -1] * dpb_dh
            if ai is not None:
                J[ws, ai] = -(K @ S) - K[:, -1] * (dpb_dh + a0 * dpb_dv)
        if ai is not None:
            # the cantilever's row (ApexBlock.jacobian)
            ab = self._apex_block
            dF_dp, dF_dw, dF_dZ = ab.force_gradient(ev, a0)
            J[ai, :n1] = -dF_dp
            if ws is not None:
                J[ai, ws] = -dF_dw
            J[ai, ai] = ab.k - dF_dZ
        return J

    def increment(self, dx) -> float:
        """Newton increment in units of each block's scale."""
        # one division and one max over the whole vector instead of a max per block: dividing by a positive
        # scale is monotonic and correctly rounded, so the largest quotient is the largest |dx| of a block
        # over its scale, the same float as the per-block loop gave
        return float((np.abs(dx) / self.scale).max())

    def error(self, ev_new, ev_pred, tol) -> float:
        """Local error over its budget ``tol`` (<= 1 accepts), the largest over the blocks."""
        return max(b.error(ev_new, ev_pred, tol) for b in self.blocks)


class ViscoelasticDeflectionBlock(DeflectionBlock):
    """Wall rows of a viscoelastic wall: ``w + tau_eta w' - K_g p - sum_i a_i q_i = 0``.

    The relaxation modulus ``E(t) = E_inf + sum E_i exp(-t/tau_i) + eta delta(t)``
    relates the pressure to the strain-like field ``u = K_1^-1 w`` (``K_1`` the
    operator at unit modulus) as a generalized Maxwell model; with the dashpot
    strains of the arms mapped back through ``K_1`` (``q_i``, in metres) the
    operator is never inverted: see docs/model.md.
    """

    def __init__(self, pb):
        super().__init__(pb)
        rel = pb.relaxation
        E_g = rel.instantaneous_modulus
        self.Kg = pb.K_instant
        self.tau_eta = rel.viscosity / E_g
        self.weights = np.asarray(rel.moduli, dtype=float) / E_g

    def residual(self, ev):
        pb = self.pb
        p_tot = ev.pressure(pb) + (ev.surface_pressure(pb) if pb.forces else 0.0)
        res = ev.w - self.Kg @ p_tot
        if self.tau_eta:
            res = res + self.tau_eta * ev.wdot
        if self.weights.size:
            res = res - self.weights @ ev.parts["relaxation"].reshape(self.weights.size, pb.N)
        return res

    def jacobian(self, ev, a0, system):
        pb = self.pb
        N, K = pb.N, self.Kg
        S = ev.surface_stiffness(pb)
        dpb_dh, dpb_dv = ev.outer_derivatives(pb)
        J22 = np.eye(N) * (1.0 + a0 * self.tau_eta) - K * S[None, :]
        J22[:, -1] -= K[:, -1] * dpb_dh
        out = {"pressure": -K[:, :-1], "deflection": J22}
        if "apex" in system.slices:
            out["apex"] = (-(K @ S) - K[:, -1] * (dpb_dh + a0 * dpb_dv))[:, None]
        if "relaxation" in system.slices:
            out["relaxation"] = np.kron(-self.weights[None, :], np.eye(N))
        return out


class RelaxationBlock(_Block):
    """Prony internal variables ``q_i`` (one deflection-like vector [m] per relaxation time):
    ``tau_i q_i' + q_i - w = 0``. At rest (relaxed) every ``q_i = w``."""

    name = "relaxation"

    def __init__(self, pb):
        super().__init__(pb)
        self.taus = np.asarray(pb.relaxation.relaxation_times, dtype=float)
        self.n = self.taus.size
        self.size = self.n * pb.N
        self.scale = pb.h_min_scale

    def default(self, parts):
        return np.tile(np.asarray(parts["deflection"], dtype=float), self.n)

    def residual(self, ev):
        N = self.pb.N
        q = ev.parts["relaxation"].reshape(self.n, N)
        qdot = ev.xdot[self.slice].reshape(self.n, N)
        return (self.taus[:, None] * qdot + q - ev.w[None, :]).ravel()

    def jacobian(self, ev, a0, system):
        N = self.pb.N
        return {"relaxation": np.kron(np.diag(1.0 + a0 * self.taus), np.eye(N)),
                "deflection": np.tile(-np.eye(N), (self.n, 1))}

    def error(self, ev_new, ev_pred, tol):
        w_sc = self.pb.h_min_scale
        q_new, q_pred = ev_new.parts["relaxation"], ev_pred.parts["relaxation"]
        self.seen = max(self.seen, float(np.abs(q_new).max()))
        return float(np.abs(q_new - q_pred).max()) / max(tol * max(1e-3 * w_sc, self.seen), ERROR_ATOL * w_sc)


#: Block sets whose residual :meth:`System._fused_residual` writes in one piece.
_FUSED_KINDS = frozenset({(PressureBlock,), (PressureBlock, DeflectionBlock), (PressureBlock, ApexBlock),
                          (PressureBlock, DeflectionBlock, ApexBlock)})
