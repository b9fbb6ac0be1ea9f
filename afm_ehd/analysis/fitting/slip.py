r"""The ``"slip"`` fit model: drag forces at several gaps and speeds against the Navier slip law.

With Navier slip (length ``b``) on both surfaces, or on one, the drag on a
sphere of radius R near a rigid wall at gap ``h = D + offset`` and speed
``dD/dt`` is the no-slip (Taylor) drag times Vinogradova's correction
``f*`` (:func:`afm_ehd.physics.slip.drag_factor`):

    F = -6 pi mu R^2 (dD/dt) f*(h; b) / h.

Parameters ``viscosity`` [Pa s], ``slip_length`` [m] and the nuisance
``offset`` [m] (where the no-slip planes lie relative to the zero of
separation; usually fixed). Several speeds separate the law's dependence
on D from that on dD/dt; b and mu trade off when the gaps are all much
larger than b.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics import slip as slip_law
from ...solvers.errors import GapClosedError
from .models import FitModel, register_model

__all__ = ["DragData", "SlipModel", "SURFACES"]

#: Which surfaces slip: ``"both"`` (equal b on probe and wall) or ``"one"``.
SURFACES = ("both", "one")


@dataclass(frozen=True)
class DragData:
    """Hydrodynamic drag forces measured at several gaps and speeds.

    Attributes
    ----------
    separation : ndarray
        Gap D [m].
    velocity : ndarray
        dD/dt [m/s] (negative on approach).
    drag_force : ndarray
        Hydrodynamic force [N] (positive repulsive).
    force_se : ndarray
        Its standard error [N], > 0.
    radius : float
        Probe radius R [m].
    """

    separation: np.ndarray
    velocity: np.ndarray
    drag_force: np.ndarray
    force_se: np.ndarray
    radius: float

    def __post_init__(self):
        arrays = {k: np.asarray(getattr(self, k), dtype=float).ravel()
                  for k in ("separation", "velocity", "drag_force", "force_se")}
        sizes = {k: a.size for k, a in arrays.items()}
        if len(set(sizes.values())) != 1:
            raise ValueError(f"separation, velocity, drag_force and force_se must have equal lengths, got {sizes}")
        for k, a in arrays.items():
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{k} must be finite; non-finite value at index {int(np.argmin(np.isfinite(a)))}")
            object.__setattr__(self, k, a)
        if np.any(arrays["force_se"] <= 0):
            raise ValueError(f"force_se must be > 0 N, found {float(arrays['force_se'].min())!r}")
        r = self.radius
        if not (isinstance(r, (int, float)) and not isinstance(r, bool) and math.isfinite(r) and r > 0):
            raise ValueError(f"radius must be finite and > 0 m, got {r!r}")
        object.__setattr__(self, "radius", float(r))


@register_model("slip")
class SlipModel(FitModel):
    """Lubrication drag with Navier slip (module notes).

    Parameters
    ----------
    surfaces : {"both", "one"}
        Equal slip on probe and wall, or slip on one of them.
    """

    nuisance = ("offset",)

    def __init__(self, surfaces: str = "both"):
        if surfaces not in SURFACES:
            raise ValueError(f"surfaces must be one of {list(SURFACES)}, got {surfaces!r}")
        self.surfaces = surfaces

    def __repr__(self):
        return f"SlipModel(surfaces={self.surfaces!r})"

    def parameter_names(self) -> tuple:
        return ("viscosity", "slip_length", *self.nuisance)

    def check_data(self, data):
        if not isinstance(data, DragData):
            raise TypeError(f"the 'slip' model fits DragData (separation, velocity, drag_force, force_se, radius), "
                            f"got {type(data).__name__}")
        return data

    def predict(self, values: dict, data: DragData, separation=None, velocity=None) -> np.ndarray:
        """Drag force [N] at the data's gaps and speeds (or at ``separation`` [m], ``velocity`` [m/s])."""
        D = np.asarray(data.separation if separation is None else separation, dtype=float)
        v = np.asarray(data.velocity if velocity is None else velocity, dtype=float)
        h = D + float(values.get("offset", 0.0))
        if not float(np.min(h)) > 0.0:
            raise GapClosedError(f"offset = {values.get('offset', 0.0):.4g} m closes the gap (smallest separation "
                                 f"{float(np.min(D)):.4g} m)", gap=float(np.min(h)))
        b = float(values["slip_length"])
        if not b >= 0.0:
            raise ValueError(f"slip_length must be >= 0 m, got {b!r}")
        f = slip_law.drag_factor(h, b, b if self.surfaces == "both" else 0.0)
        return -6.0 * math.pi * float(values["viscosity"]) * data.radius ** 2 * v * f / h

    def residual(self, values: dict, data: DragData) -> np.ndarray:
        return (self.predict(values, data) - data.drag_force) / data.force_se

    def guess(self, data: DragData, known: dict) -> dict:
        """Viscosity from the no-slip law by linear least squares; slip length a tenth of the smallest gap."""
        offset = known.get("offset", 0.0)
        h = data.separation + offset
        c = -6.0 * math.pi * data.radius ** 2 * data.velocity / h / data.force_se
        y = data.drag_force / data.force_se
        mu = abs(float(c @ y) / float(c @ c)) if float(c @ c) > 0 else 1e-3
        return {"viscosity": max(mu, 1e-5), "slip_length": 0.1 * float(np.min(h)) if np.min(h) > 0 else 1e-9,
                "offset": 0.0}

    def plot(self, axes, data, values, label=""):
        """Drag over -6 pi R^2 dD/dt (an apparent viscosity / gap) against gap, and normalised residuals."""
        top, bottom = axes
        o = np.argsort(data.separation)
        c = -6.0 * math.pi * data.radius ** 2 * data.velocity[o]
        model = self.predict(values, data)[o]
        top.errorbar(data.separation[o], data.drag_force[o] / c, np.abs(data.force_se[o] / c), fmt="o", ms=2,
                     color="C0", alpha=0.6, label="data")
        top.plot(data.separation[o], model / c, "-", color="C3", lw=1.2, label=f"slip ({self.surfaces})")
        top.set_ylabel("F / (-6 pi R^2 dD/dt) [Pa s / m]")
        top.set_title(label or "drag with slip")
        top.legend(fontsize=7)
        bottom.plot(data.separation[o], (model - data.drag_force[o]) / data.force_se[o], "o", ms=2, color="C0")
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xlabel("separation D [m]")
        bottom.set_ylabel("(model - data) / error")
