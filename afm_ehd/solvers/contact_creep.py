"""Viscoelastic walls in a run through contact: the contact creeps (Lee-Radok with internal variables).

At a constant Poisson ratio the elastic contact force at indentation
``delta`` scales exactly with Young's modulus, ``F = E Phi(delta)`` (``Phi``
from the elastic contact table at any modulus). For a linear-viscoelastic
wall whose contact radius does not decrease, Lee and Radok's correspondence
gives the hereditary force

    F(t) = int_0^t E(t - s) dPhi/ds ds,   E(t) = E_inf + sum E_i exp(-t / tau_i) + eta delta_D(t),

which the Prony form of the wall's modulus turns into internal variables,

    F = E_inf Phi + sum E_i q_i + eta dPhi/dt,   dq_i/dt = dPhi/dt - q_i / tau_i,

integrated with the apex height (and the cantilever balance) as one ODE.
The contact radius is the elastic one at the same indentation (it does not
depend on the modulus).

Once the indentation passes its maximum (at ``t_m``) the contact radius
shrinks and Lee-Radok no longer holds; Ting's (1966) construction takes
over: the contact radius at ``t`` is the one it had at the earlier time
``t1(t) <= t_m`` of the loading phase where

    int_{t1}^{t} E(t - s) d delta/ds ds = 0,

and the force is the hereditary integral over the loading up to ``t1``,

    F(t) = int_0^{t1} E(t - s) dPhi/ds ds = E_inf Phi(t1) + sum E_i exp(-(t - t1)/tau_i) q_i(t1).

The condition uses internal variables of the indentation,
``r_i = int exp(-(t - s)/tau_i) d delta/ds ds`` (``dr_i/dt = d delta/dt -
r_i/tau_i``), and the loading phase's dense history of ``q_i, r_i`` (one
scalar root per evaluation). The contact ends (``"separation"``) when no
``t1`` is left, ``int_0^t E(t - s) d delta/ds ds = 0``: the probe leaves
the wall faster than it recovers; the free recovery after that is not
followed (out of contact the wall is taken as undeformed again). Ting's
construction is derived for a half-space and one maximum of the contact
radius; on a layer (where it is used as it stands), after a re-growth of the
contact during the retract, or with a Newtonian term ``eta`` under a
cantilever (dropped from the condition for ``t1``) the run warns
(``AccuracyWarning``). No adhesion on a viscoelastic wall (an adhesive
viscoelastic contact edge is a crack with its own rate dependence, not
modelled here).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import integrate, optimize

from .._core.errors import AfmEhdError

from ..scene.validity import AccuracyWarning
from .contact_results import ContactEvent

__all__ = ["CreepRunner", "relaxation_of"]

#: The retract starts where the indentation rate falls below -TURN_SPEED of the motion's largest speed: a dwell's
#: zero rate, and the integrator's noise around it under a cantilever (the creep rate is a difference of nearly
#: equal forces over the drag: up to ~1e-5 of the speed at rtol 1e-6), are not a turn.
TURN_SPEED = 1e-4
#: A retracting contact counts as grown back where Ting's condition at the turn exceeds TURN_RTOL of its scale.
TURN_RTOL = 1e-9


def relaxation_of(wall, motion):
    """The wall's Prony form (a power law fitted two decades either side of the motion's frequency)."""
    from ..scene.scene import motion_frequency
    from .problem import TIME_DOMAIN_BAND_DECADES

    freq = motion_frequency(motion)
    band = (freq / 10.0**TIME_DOMAIN_BAND_DECADES, freq * 10.0**TIME_DOMAIN_BAND_DECADES)
    return wall.modulus.relaxation(band)


class _Regrowth(AfmEhdError):
    """Internal signal: a retracting contact grows back to its earlier maximum (caught here, never raised)."""


class CreepRunner:
    """The run on a viscoelastic wall; the table holds ``Phi = F / E_table`` (force per unit modulus).

    In contact the state is ``[Z, q_1..q_n, r_1..r_n]`` with a cantilever (``[q, r]`` with a prescribed
    apex): ``q_i`` the relaxation variables of ``Phi`` (Lee-Radok), ``r_i`` those of the indentation (Ting).
    """

    def __init__(self, table, e_table, rel, R, mu, hc, motion, cant, offset, rtol, atol, half_space=True):
        self.tb, self.e_table, self.rel = table, e_table, rel
        self.R, self.mu, self.hc = R, mu, hc
        self.m, self.cant, self.offset, self.rtol, self.atol = motion, cant, offset, rtol, atol
        self.half_space = half_space
        self.E_inf = rel.equilibrium_modulus
        self.E_i = np.array(rel.moduli, dtype=float)
        self.tau = np.array(rel.relaxation_times, dtype=float)
        self.eta = rel.viscosity
        self.n = self.E_i.size
        self.events = []
        self.rhs_calls = 0
        self.exact = True
        self.ting = False
        self.lee_radok_only = False  # set once the contact grows back: Ting's construction covers one maximum
        self.outside = None
        self.z_touch = min(0.0, table.z_max)
        self._g_scale = (self.E_inf + float(self.E_i.sum())) * max(-table.z_min, 1e-300)
        self._warned = set()
        self._v_eps = TURN_SPEED * max(float(motion.max_speed), 1e-300)
        self.hist = None  # (t_c, t_m, dense history of the loading phase)

    def extra_stats(self) -> dict:
        """``lee_radok_exact``: the contact radius never decreased; ``ting``: Ting's construction was applied."""
        return {"lee_radok_exact": self.exact, "ting": self.ting}

    def _warn(self, key, t, text):
        if key not in self._warned:
            self._warned.add(key)
            warnings.warn(f"t = {t:.4g} s, viscoelastic contact: {text}", AccuracyWarning, stacklevel=5)

    # Phi, dPhi/dZ and the drag at apex height Z in contact
    def _phi(self, Z):
        a = self.tb.radius(Z)
        F, dF = self.tb.force.value_slope(a)
        dd = self.tb.delta.value_slope(a)[1]
        phi = F / self.e_table
        dphi_dz = -(dF / dd) / self.e_table  # d Phi / dZ = -(dF/da) / (d delta/da) / E
        return a, phi, dphi_dz, math.exp(self.tb.log_drag(math.log(a)))

    def _split(self, t, y):
        """(Z, q, r) of a contact state."""
        n = self.n
        if self.cant is not None:
            return float(y[0]), y[1:1 + n], y[1 + n:]
        return float(self.m.apex_height(t)), y[:n], y[n:]

    # -- Ting's construction on the retract -----------------------------------------------------------------------
    def _g(self, t, delta, r, ddot, s):
        """``int_s^t E(t - u) d delta/du du`` with ``s`` in the loading phase."""
        Zs, _, rs = self._split(s, self.hist[2](s))
        g = self.E_inf * (delta + Zs) + float(self.E_i @ (r - np.exp(-(t - s) / self.tau) * rs))
        return g + self.eta * ddot

    def _t1(self, t, Z, r, ddot):
        """Ting's ``t1(t)``: the loading time with the same contact radius (clamped to the loading phase)."""
        t_c, t_m, _ = self.hist
        delta = -Z
        if self._g(t, delta, r, ddot, t_m) >= 0.0:
            return t_m
        if self._g(t, delta, r, ddot, t_c) <= 0.0:
            return t_c
        return optimize.brentq(lambda s: self._g(t, delta, r, ddot, s), t_c, t_m, xtol=1e-13 * max(t_m, 1e-300),
                               rtol=1e-15)

    def _ting(self, t, Z, r, ddot):
        """(force, contact radius) on the retract at apex height ``Z``."""
        t1 = self._t1(t, Z, r, ddot)
        Zs, qs, _ = self._split(t1, self.hist[2](t1))
        a, phi, _, C = self._phi(Zs)
        return self.E_inf * phi + float(self.E_i @ (np.exp(-(t - t1) / self.tau) * qs)), a, C

    # -- right-hand sides -------------------------------------------------------------------------------------------
    def _rates(self, zdot, dphi_dz, q, r):
        return np.concatenate([dphi_dz * zdot - q / self.tau, -zdot - r / self.tau])

    def _rhs_load(self, t, y):
        self.rhs_calls += 1
        Z, q, r = self._split(t, y)
        a, phi, dphi_dz, C = self._phi(Z)
        if self.cant is None:
            return self._rates(float(self.m.apex_velocity(t)), dphi_dz, q, r)
        k = self.cant.spring_constant
        zr = float(self.m.apex_height(t)) + self.offset
        zdot = (self.E_inf * phi + float(self.E_i @ q) - k * (Z - zr)) / (C + self.eta * max(-dphi_dz, 0.0))
        return np.concatenate([[zdot], self._rates(zdot, dphi_dz, q, r)])

    def _rhs_unload(self, t, y):
        self.rhs_calls += 1
        Z, q, r = self._split(t, y)
        _, _, dphi_dz, _ = self._phi(Z)
        if self.cant is None:
            return self._rates(float(self.m.apex_velocity(t)), dphi_dz, q, r)
        F, _, C = self._ting(t, Z, r, 0.0)
        zdot = (F - self.cant.spring_constant * (Z - float(self.m.apex_height(t)) - self.offset)) / C
        return np.concatenate([[zdot], self._rates(zdot, dphi_dz, q, r)])

    def _zdot(self, t, y, phase):
        if self.cant is None:
            return float(self.m.apex_velocity(t))
        return float((self._rhs_load if phase == "load" else self._rhs_unload)(t, y)[0])

    # -- rows -----------------------------------------------------------------------------------------------------
    def _static(self, t, y, phase, zdot):
        """(static force, contact radius, drag coefficient) of a contact state."""
        Z, q, r = self._split(t, y)
        if phase == "load":
            a, phi, dphi_dz, C = self._phi(Z)
            return self.E_inf * phi + float(self.E_i @ q) + self.eta * dphi_dz * zdot, a, C
        return self._ting(t, Z, r, -zdot if self.cant is None else 0.0)

    def _row(self, t, Z, phase, y=None):
        if self.cant is not None:
            zr = float(self.m.apex_height(t)) + self.offset
            total = self.cant.spring_constant * (Z - zr)
            base = zr - self.offset
        else:
            base = None
        if phase == "out":
            zdot = float(self.m.apex_velocity(t))
            C = 6.0 * math.pi * self.mu * self.R * self.R / max(Z, self.hc)
            if self.cant is None:
                return (t, None, Z, -C * zdot, -C * zdot, 0.0, "hydrodynamic")
            return (t, base, Z, total, total, 0.0, "hydrodynamic")
        zdot = self._zdot(t, y, phase)
        F, a, C = self._static(t, y, phase, zdot)
        if self.cant is None:
            drag = -C * zdot
            total = F + drag
        else:
            drag = total - F
        return (t, base, Z, total, drag, a, "adhesive neck" if F < 0 else "contact")

    # -- the run ----------------------------------------------------------------------------------------------------
    def _touch_prescribed(self, t, t_eval, armed, rows):
        """Rows out of contact up to the first output time at or below the wall; the crossing time or None."""
        heights = np.asarray(self.m.apex_height(t_eval), dtype=float)
        below = heights <= self.z_touch
        if not armed:  # after a separation below the wall: the apex must first rise above it
            above = np.nonzero(~below)[0]
            below[: (int(above[0]) if above.size else below.size)] = False
        below = np.nonzero(below)[0]
        stop = int(below[0]) if below.size else t_eval.size
        for tk in t_eval[:stop]:
            rows.append(self._row(float(tk), float(self.m.apex_height(tk)), "out"))
        if not below.size:
            return None, stop
        t_lo = float(t_eval[stop - 1]) if stop > 0 else t
        t_hi = float(t_eval[stop])
        f = lambda s_: float(self.m.apex_height(s_)) - self.z_touch  # noqa: E731
        return (optimize.brentq(f, t_lo, t_hi, xtol=1e-14 * max(t_hi, 1.0)) if f(t_lo) > 0 else t_lo), stop

    def _problem(self, phase):
        """(rhs, events) of one phase."""
        if phase == "out":
            if self.cant is not None:
                def rhs(t_, y):
                    self.rhs_calls += 1
                    zr = float(self.m.apex_height(t_)) + self.offset
                    return [-self.cant.spring_constant * (y[0] - zr) * max(y[0], self.hc)
                            / (6.0 * math.pi * self.mu * self.R * self.R)]

                def ev(t_, y):
                    return y[0] - self.z_touch
            else:
                def rhs(t_, y):
                    return [0.0]

                def ev(t_, y):
                    return float(self.m.apex_height(t_)) - self.z_touch
            ev.direction = -1.0
            ev.terminal = True
            return rhs, [ev]
        if phase == "load" and self.lee_radok_only:
            force_scale = max(abs(float(self.tb.force(self.tb.a_hi))), 1e-300)

            def released(t_, y):  # Lee-Radok's hereditary force reaches zero: the contact ends
                return self._static(t_, y, "load", self._zdot(t_, y, "load"))[0] / force_scale

            released.direction, released.terminal = -1.0, True
            return self._rhs_load, [released]
        if phase == "load":
            def turn(t_, y):  # the indentation passes its maximum: the retract starts (beyond a dwell's noise)
                return -self._zdot(t_, y, "load") + self._v_eps
            turn.direction = -1.0
            turn.terminal = True
            return self._rhs_load, [turn]

        def gone(t_, y):  # no t1 left: the probe leaves the recovering wall
            Z, _, r = self._split(t_, y)
            ddot = -float(self.m.apex_velocity(t_)) if self.cant is None else 0.0
            return self._g(t_, -Z, r, ddot, self.hist[0]) / self._g_scale

        def regrow(t_, y):  # the contact radius is back at its maximum
            Z, _, r = self._split(t_, y)
            ddot = -float(self.m.apex_velocity(t_)) if self.cant is None else 0.0
            return self._g(t_, -Z, r, ddot, self.hist[1]) / self._g_scale - TURN_RTOL

        gone.direction, gone.terminal = -1.0, True
        regrow.direction, regrow.terminal = 1.0, True
        return self._rhs_unload, [gone, regrow]

    def go(self, t_out, on_snap_in):
        """Integrate the run through its phases (out of contact, loading, Ting's unloading) and return the rows.

        Kept in one piece (about 100 lines): it is the phase state machine, and its state -- the phase, the
        integrator's last state, the largest contact radius, the loading history Ting's construction reads,
        the output cursor -- changes at every event; split into functions, that state would travel through
        every call and back.
        """
        from .contact_time import _Stop

        rows = []
        t, t_end, i = float(t_out[0]), float(t_out[-1]), 1
        n = self.n
        phase, y, a_max, armed = "out", None, 0.0, True
        Z = float(self.m.apex_height(t)) + (self.offset if self.cant is not None else 0.0)
        if Z <= self.z_touch:
            raise ValueError(f"the run starts with the sphere on the wall (apex rest height {Z:.6g} m); start the "
                             "motion with the sphere off the wall")
        rows.append(self._row(t, Z, "out"))
        # the internal variables are in units of Phi [N/Pa] and of the indentation [m]: their own absolute tolerances
        phi_scale = self.rtol * 1e-3 * abs(self.tb.force(self.tb.a_hi)) / self.e_table
        d_scale = self.rtol * 1e-3 * max(-self.tb.z_min, 1e-300)
        atol_c = np.concatenate([np.full(n, phi_scale), np.full(n, d_scale)])

        def enter(t_c, Z_c):
            self.events.append(ContactEvent(t_c, "contact", Z_c, 0.0))
            if on_snap_in == "stop":
                raise _Stop(t_c, Z_c, rows)
            y_c = np.zeros(2 * n)
            return y_c if self.cant is None else np.concatenate([[Z_c], y_c])

        while t < t_end:
            t_eval = t_out[i:]
            if phase == "out" and self.cant is None:
                t_c, done = self._touch_prescribed(t, t_eval, armed, rows)
                i += done
                armed = True
                if t_c is None:
                    break
                t, Z = t_c, float(self.m.apex_height(t_c))
                phase, y, a_max, t_start = "load", enter(t, Z), 0.0, t
                continue
            rhs, events = self._problem(phase)
            if phase == "out":
                y0, atol = [Z], self.atol
            else:
                y0 = y
                atol = atol_c if self.cant is None else np.concatenate([[self.atol], atol_c])
            sol = integrate.solve_ivp(rhs, (t, t_end), y0, method="LSODA", t_eval=t_eval, events=events,
                                      rtol=self.rtol, atol=atol, dense_output=phase == "load")
            ts = np.atleast_1d(np.asarray(sol.t, dtype=float))
            ys = np.asarray(sol.y, dtype=float).reshape(len(y0), -1) if ts.size else np.zeros((len(y0), 0))
            if phase == "load":
                self.hist = (t_start, None, sol.sol)
            for j, tk in enumerate(ts):
                if phase == "out":
                    rows.append(self._row(float(tk), float(ys[0, j]), "out"))
                else:
                    Zk = self._split(float(tk), ys[:, j])[0]
                    if phase == "unload":
                        a_now = self._static(float(tk), ys[:, j], phase, self._zdot(float(tk), ys[:, j], phase))[1]
                        if a_now < a_max * (1.0 - 10.0 * self.rtol):  # (beyond the ODE noise)
                            self.exact = False
                    else:
                        a_max = max(a_max, self.tb.radius(Zk))
                    rows.append(self._row(float(tk), Zk, phase, ys[:, j]))
                i += 1
            hit = [k for k, te in enumerate(sol.t_events) if te.size] if sol.status == 1 else []
            if not hit:
                if sol.status != 0:
                    from .errors import ConvergenceError

                    raise ConvergenceError(f"the contact run's integrator failed at t = {t:.6g} s: {sol.message}")
                break
            k = hit[0]
            t = float(sol.t_events[k][0])
            ye = np.asarray(sol.y_events[k][0], dtype=float)
            if phase == "out":
                Z = min(float(ye[0]), self.tb.z_max)
                phase, y, a_max, t_start = "load", enter(t, Z), 0.0, t
                if self.cant is not None:
                    y[0] = Z
            elif phase == "load" and self.lee_radok_only:  # released: the hereditary force is zero
                Z = self._split(t, ye)[0]
                self.events.append(ContactEvent(t, "separation", Z, 0.0))
                phase, armed = "out", Z > self.z_touch
            elif phase == "load":
                # the retract starts: Ting's construction on the loading phase's history
                self.hist = (t_start, t, sol.sol)
                self.ting = True
                if not self.half_space:
                    self._warn("layer", t, "Ting's construction for the shrinking contact is derived for a half-space;"
                                           " on a layer it is an approximation")
                if self.cant is not None and self.eta > 0:
                    self._warn("eta", t, "the relaxation's Newtonian term is left out of Ting's condition for the "
                                         "shrinking contact under a cantilever (an approximation)")
                phase, y = "unload", ye
            elif k == 0:  # gone
                Z = self._split(t, ye)[0]
                self.events.append(ContactEvent(t, "separation", Z, 0.0))
                self.exact = False
                phase, armed = "out", Z > self.z_touch
                # (Z may be < 0: the wall recovers under the probe; contact reopens when the apex comes down
                # through the undeformed wall again)
            else:  # regrow: Lee-Radok from here on, over the whole history
                # (Ting's construction covers one maximum of the contact radius; restarted on the history since the
                # regrowth only, its search for t1 fails on the next down-stroke and ends the contact there, as a
                # small modulation about a deep indentation showed: a separation 5 nm into a 250 nm contact)
                self._warn("regrow", t, "the contact grows back to its earlier maximum after a retract; Ting's "
                                        "construction covers one maximum: from here on the force is Lee-Radok's "
                                        "hereditary integral, exact while the contact grows, an approximation on "
                                        "later down-strokes (first-order right for small oscillations)")
                self.lee_radok_only = True
                phase, y = "load", ye
        return rows
