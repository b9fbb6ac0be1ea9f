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
depend on the modulus). While the contact radius shrinks (retract) the
correspondence is no longer exact (Ting 1966): the run goes on with the same
equations, and says so (``stats["lee_radok_exact"] = False``, an
``AccuracyWarning``); the contact ends where the hereditary force reaches
zero, and the wall's free recovery after that is not followed (out of
contact the wall is taken as undeformed again). No adhesion on a
viscoelastic wall (an adhesive viscoelastic contact edge is a crack with its
own rate dependence, not modelled here).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import integrate, optimize

from ..scene.validity import AccuracyWarning
from .contact_results import ContactEvent

__all__ = ["CreepRunner", "relaxation_of"]


def relaxation_of(wall, motion):
    """The wall's Prony form (a power law fitted two decades either side of the motion's frequency)."""
    from ..scene.scene import motion_frequency
    from .problem import TIME_DOMAIN_BAND_DECADES

    freq = motion_frequency(motion)
    band = (freq / 10.0**TIME_DOMAIN_BAND_DECADES, freq * 10.0**TIME_DOMAIN_BAND_DECADES)
    return wall.modulus.relaxation(band)


class CreepRunner:
    """The run on a viscoelastic wall; the table holds ``Phi = F / E_table`` (force per unit modulus)."""

    def __init__(self, table, e_table, rel, R, mu, hc, motion, cant, offset, rtol, atol):
        self.tb, self.e_table, self.rel = table, e_table, rel
        self.R, self.mu, self.hc = R, mu, hc
        self.m, self.cant, self.offset, self.rtol, self.atol = motion, cant, offset, rtol, atol
        self.E_inf = rel.equilibrium_modulus
        self.E_i = np.array(rel.moduli, dtype=float)
        self.tau = np.array(rel.relaxation_times, dtype=float)
        self.eta = rel.viscosity
        self.events = []
        self.rhs_calls = 0
        self.exact = True
        self.z_touch = min(0.0, table.z_max)

    def _inexact(self, t):
        if self.exact:
            self.exact = False
            warnings.warn(f"the contact radius decreases by t = {t:.4g} s on a viscoelastic wall: Lee-Radok's "
                          "hereditary force is exact only while it grows (Ting 1966); the retract is an "
                          "approximation", AccuracyWarning, stacklevel=5)

    # Phi, dPhi/dZ and the drag at apex height Z in contact
    def _phi(self, Z):
        a = self.tb.radius(Z)
        F, dF = self.tb.force.value_slope(a)
        dd = self.tb.delta.value_slope(a)[1]
        phi = F / self.e_table
        dphi_dz = -(dF / dd) / self.e_table  # d Phi / dZ = -(dF/da) / (d delta/da) / E
        return a, phi, dphi_dz, math.exp(self.tb.log_drag(math.log(a)))

    def _force(self, t, y, zdot):
        """(static force, drag, contact radius) in contact at state y = [Z, q...] moving at zdot."""
        a, phi, dphi_dz, C = self._phi(y[0])
        F = self.E_inf * phi + float(self.E_i @ y[1:]) + self.eta * dphi_dz * zdot
        return F, -C * zdot, a

    def _rhs_spring(self, t, y):
        self.rhs_calls += 1
        Z, q = y[0], y[1:]
        a, phi, dphi_dz, C = self._phi(Z)
        k = self.cant.spring_constant
        zr = float(self.m.apex_height(t)) + self.offset
        zdot = (self.E_inf * phi + float(self.E_i @ q) - k * (Z - zr)) / (C + self.eta * max(-dphi_dz, 0.0))
        return np.concatenate([[zdot], dphi_dz * zdot - q / self.tau])

    def _rhs_prescribed(self, t, y):
        self.rhs_calls += 1
        Z = float(self.m.apex_height(t))
        zdot = float(self.m.apex_velocity(t))
        _, _, dphi_dz, _ = self._phi(Z)
        return dphi_dz * zdot - y / self.tau

    # -- rows -----------------------------------------------------------------------------------------------------
    def _row(self, t, Z, contact, q=None, zdot=None):
        if self.cant is not None:
            zr = float(self.m.apex_height(t)) + self.offset
            total = self.cant.spring_constant * (Z - zr)
            base = zr - self.offset
        else:
            zdot = float(self.m.apex_velocity(t))
            base = None
        if not contact:
            C = 6.0 * math.pi * self.mu * self.R * self.R / max(Z, self.hc)
            if self.cant is None:
                return (t, None, Z, -C * zdot, -C * zdot, 0.0, "hydrodynamic")
            return (t, base, Z, total, total, 0.0, "hydrodynamic")
        if self.cant is not None:
            y = np.concatenate([[Z], q])
            zdot = float(self._rhs_spring(t, y)[0])
        F, drag, a = self._force(t, np.concatenate([[Z], q]), zdot)
        if self.cant is None:
            total = F + drag
        else:
            drag = total - F
        return (t, base, Z, total, drag, a, "adhesive neck" if F < 0 else "contact")

    def go(self, t_out, on_snap_in):
        from .contact_time import _Stop

        rows = []
        t, t_end, i = float(t_out[0]), float(t_out[-1]), 1
        n = self.E_i.size
        contact, q, a_max, armed = False, np.zeros(n), 0.0, True
        if self.cant is not None:
            Z = float(self.m.apex_height(t)) + self.offset
        else:
            Z = float(self.m.apex_height(t))
        if Z <= self.z_touch:
            raise ValueError(f"the run starts with the sphere on the wall (apex rest height {Z:.6g} m); start the "
                             "motion with the sphere off the wall")
        rows.append(self._row(t, Z, False))
        while t < t_end:
            t_eval = t_out[i:]
            if not contact and self.cant is None:
                # the prescribed apex: the first output time at or below the wall, then the crossing itself
                heights = np.asarray(self.m.apex_height(t_eval), dtype=float)
                below = heights <= self.z_touch
                if not armed:  # after a separation below the wall: the apex must first rise above it
                    above = np.nonzero(~below)[0]
                    below[: (int(above[0]) if above.size else below.size)] = False
                armed = True
                below = np.nonzero(below)[0]
                stop = int(below[0]) if below.size else t_eval.size
                for tk in t_eval[:stop]:
                    rows.append(self._row(float(tk), float(self.m.apex_height(tk)), False))
                    i += 1
                if not below.size:
                    break
                t_lo = float(t_eval[stop - 1]) if stop > 0 else t
                t_hi = float(t_eval[stop])
                f = lambda s_: float(self.m.apex_height(s_)) - self.z_touch  # noqa: E731
                t = optimize.brentq(f, t_lo, t_hi, xtol=1e-14 * max(t_hi, 1.0)) if f(t_lo) > 0 else t_lo
                Z = float(self.m.apex_height(t))
                contact, q, a_max = True, np.zeros(n), 0.0
                self.events.append(ContactEvent(t, "contact", Z, 0.0))
                if on_snap_in == "stop":
                    raise _Stop(t, Z, rows)
                continue
            if not contact:
                y0 = [Z]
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
            else:
                y0 = np.concatenate([[Z], q]) if self.cant is not None else q
                rhs = self._rhs_spring if self.cant is not None else self._rhs_prescribed

                def ev(t_, y):  # the hereditary force reaches zero: the contact ends
                    Zc = y[0] if self.cant is not None else float(self.m.apex_height(t_))
                    if Zc >= self.tb.z_max:
                        return -1.0
                    qc = y[1:] if self.cant is not None else y
                    _, phi, _, _ = self._phi(Zc)
                    return (self.E_inf * phi + float(self.E_i @ qc)) / (self.E_inf + float(self.E_i.sum()))
                ev.direction = -1.0
            ev.terminal = True
            # the internal variables are in units of Phi [N/Pa]: their own absolute tolerance
            phi_scale = self.rtol * 1e-3 * abs(self.tb.force(self.tb.a_hi)) / self.e_table
            atol = (np.concatenate([[self.atol], np.full(n, phi_scale)]) if contact and self.cant is not None
                    else (np.full(n, phi_scale) if contact else self.atol))
            sol = integrate.solve_ivp(rhs, (t, t_end), y0, method="LSODA", t_eval=t_eval, events=ev, rtol=self.rtol,
                                      atol=atol)
            ts = np.atleast_1d(np.asarray(sol.t, dtype=float))
            ys = np.asarray(sol.y, dtype=float).reshape(len(y0), -1) if ts.size else np.zeros((len(y0), 0))
            for j, tk in enumerate(ts):
                if contact:
                    Zk = ys[0, j] if self.cant is not None else float(self.m.apex_height(tk))
                    qk = ys[1:, j] if self.cant is not None else ys[:, j]
                    a_now = self.tb.radius(Zk)
                    if a_now < a_max * (1.0 - 10.0 * self.rtol):  # (beyond the ODE noise)
                        self._inexact(tk)
                    a_max = max(a_max, a_now)
                    rows.append(self._row(float(tk), float(Zk), True, qk))
                else:
                    Zk = ys[0, j] if self.cant is not None else float(self.m.apex_height(tk))
                    rows.append(self._row(float(tk), float(Zk), False))
                i += 1
            if sol.status == 1 and sol.t_events[0].size:
                t = float(sol.t_events[0][0])
                ye = np.asarray(sol.y_events[0][0], dtype=float)
                if contact:
                    Z = float(ye[0]) if self.cant is not None else float(self.m.apex_height(t))
                    self.events.append(ContactEvent(t, "separation", Z, 0.0))
                    self._inexact(t)  # the hereditary force vanishes only after the indentation has decreased
                    contact, armed = False, Z > self.z_touch  # (Z may be < 0: the wall recovers under the probe; contact reopens
                    #                    when the apex comes down through the undeformed wall again)
                else:
                    Z = min(float(ye[0]) if self.cant is not None else float(self.m.apex_height(t)), self.tb.z_max)
                    contact, q, a_max = True, np.zeros(n), 0.0
                    self.events.append(ContactEvent(t, "contact", Z, 0.0))
                    if on_snap_in == "stop":
                        raise _Stop(t, Z, rows)
                continue
            if sol.status != 0:
                from .errors import ConvergenceError

                raise ConvergenceError(f"the contact run's integrator failed at t = {t:.6g} s: {sol.message}")
            break
        return rows
