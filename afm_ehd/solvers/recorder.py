"""Output samples of a time-domain run: rows, profiles, chunks handed to a sink, the Result."""
from __future__ import annotations

import numpy as np

from .static import surface_pressure

__all__ = ["Recorder"]


class Recorder:
    """Collects output samples; flushes them to a :class:`~afm_ehd.results.ResultSink` every ``chunk`` samples."""

    def __init__(self, problem, profile_times, sink=None, chunk: int = 200):
        self.pb = problem
        self.rows = []
        self.profile_times = sorted(profile_times)
        self.profiles = {"time": [], "pressure": [], "deflection": [], "gap": []}
        self.sink = sink
        self.chunk = chunk
        self._flushed = 0

    def add(self, t, p_hd, w, h, regime, Z=None, zdot=None, forces=None):
        """One sample; ``Z``/``zdot`` are the apex height and speed when the apex is an unknown (or known
        already); ``forces`` is ``pb.forces_at(t, p_hd, h, zdot)`` when the caller has it."""
        pb = self.pb
        F, comps = pb.forces_at(t, p_hd, h, zdot) if forces is None else forces
        axis = pb.axis_pressures(p_hd, h)
        apex = float(pb.motion.apex_height(t)) if Z is None else float(Z)
        row = (t, apex, float(h[0]), float(w[0]), F, comps, axis, regime)
        if pb.cantilever is not None:
            base = pb.apex(t)
            row += (base, float(pb.cantilever.deflection(apex, base)))
        self.rows.append(row)
        if self.sink is not None and len(self.rows) - self._flushed >= self.chunk:
            self.flush()

    def add_profile(self, t, p_hd, w, h):
        p_tot = p_hd + (surface_pressure(self.pb.forces, h) if self.pb.forces else 0.0)
        self.profiles["time"].append(t)
        self.profiles["pressure"].append(p_tot.copy())
        self.profiles["deflection"].append(w.copy())
        self.profiles["gap"].append(h.copy())
        if self.sink is not None:
            self.sink.append_profile(np.array([t]), p_tot[None, :], w[None, :], h[None, :])

    def flush(self):
        if self.sink is None or self._flushed == len(self.rows):
            return
        new = self.rows[self._flushed:]
        a = self._arrays(new)
        extra = {}
        if self.pb.cantilever is not None:
            extra = {"base_height": a["base_height"], "cantilever_deflection": a["cantilever_deflection"]}
        self.sink.append(a["time"], a["apex_height"], a["gap"], a["deflection"], a["force"],
                           a["force_components"], a["pressure_components"], a["regime"], **extra)
        self._flushed = len(self.rows)

    def _arrays(self, rows):
        names = self.pb.names
        out = {
            "time": np.array([r[0] for r in rows], dtype=float),
            "apex_height": np.array([r[1] for r in rows], dtype=float),
            "gap": np.array([r[2] for r in rows], dtype=float),
            "deflection": np.array([r[3] for r in rows], dtype=float),
            "force": np.array([r[4] for r in rows], dtype=float),
            "force_components": {n: np.array([r[5][n] for r in rows], dtype=float) for n in names},
            "pressure_components": {n: np.array([r[6][n] for r in rows], dtype=float) for n in names},
            "regime": np.array([r[7] for r in rows], dtype=object).astype(str),
        }
        if self.pb.cantilever is not None:
            out["base_height"] = np.array([r[8] for r in rows], dtype=float)
            out["cantilever_deflection"] = np.array([r[9] for r in rows], dtype=float)
        return out

    def result(self, stats):
        from ..results import Result

        a = self._arrays(self.rows)
        profiles = None
        if self.profiles["time"]:
            profiles = {"time": np.array(self.profiles["time"]), "r": self.pb.r.copy(),
                        "pressure": np.array(self.profiles["pressure"]),
                        "deflection": np.array(self.profiles["deflection"]), "gap": np.array(self.profiles["gap"])}
        extra = {}
        if self.pb.cantilever is not None:
            extra = {"base_height": a["base_height"], "cantilever_deflection": a["cantilever_deflection"]}
        return Result(scene=self.pb.scene, time=a["time"], apex_height=a["apex_height"], gap=a["gap"],
                      deflection=a["deflection"], force=a["force"], force_components=a["force_components"],
                      pressure_components=a["pressure_components"], regime=a["regime"], profiles=profiles,
                      stats=stats, **extra)
