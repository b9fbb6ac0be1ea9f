r"""Slip length from the hydrodynamic drag on a sphere near a rigid wall.

With Navier slip (length ``b``) on both surfaces, or on one, the drag at
gap ``D`` and speed ``dD/dt`` is the no-slip (Taylor) drag times
Vinogradova's correction ``f*`` (:func:`afm_ehd.physics.slip.drag_factor`):

    F_hd = -6 pi mu R^2 (dD/dt) f*(D + D_0; b) / (D + D_0),

``D_0`` the gap offset (where the no-slip planes lie relative to the zero of
separation). :func:`fit_slip` fits ``b`` (and the viscosity, unless given)
to drag values measured at several gaps and speeds, by weighted least
squares: a thin wrapper over :func:`afm_ehd.analysis.fitting.fit` with the
``"slip"`` model (:class:`~afm_ehd.analysis.fitting.SlipModel`); :func:`afm_ehd.analysis.forcecurves.velocity_series` uses the same
law for the drag slopes of curves recorded at several speeds.
"""
from __future__ import annotations

import math

import numpy as np

from ...physics import slip as slip_law
from ...physics._checks import shown as _shown
from ..fitting import DragData, SlipModel, fit, guess_parameters
from ..fitting.slip import SURFACES

__all__ = ["fit_slip", "slip_drag", "SURFACES"]


def _shape(D, b, surfaces, offset=0.0):
    """Drag over ``-6 pi mu R^2 dD/dt`` [1/m]."""
    h = np.asarray(D, dtype=float) + offset
    return slip_law.drag_factor(h, b, b if surfaces == "both" else 0.0) / h


def slip_drag(separation, velocity, viscosity, radius, slip_length, surfaces="both", gap_offset=0.0):
    """Lubrication drag with Navier slip [N], ``-6 pi mu R^2 (dD/dt) f*(D + D_0; b) / (D + D_0)``.

    Parameters
    ----------
    separation : array
        D [m]; ``D + gap_offset`` must be > 0.
    velocity : array
        dD/dt [m/s] (negative on approach).
    viscosity : float
        mu [Pa s].
    radius : float
        R [m].
    slip_length : float
        b [m], >= 0.
    surfaces : {"both", "one"}
        Equal slip on probe and wall, or slip on one of them.
    gap_offset : float
        D_0 [m].
    """
    if surfaces not in SURFACES:
        raise ValueError(f"surfaces must be one of {list(SURFACES)}, got {_shown(surfaces)}")
    if not (math.isfinite(slip_length) and slip_length >= 0):
        raise ValueError(f"slip_length must be finite and >= 0 m, got {_shown(slip_length)}")
    h = np.asarray(separation, dtype=float) + gap_offset
    if np.any(h <= 0):
        raise ValueError(f"separation + gap_offset must be > 0 m, found {_shown(float(h.min()))}")
    return -6.0 * math.pi * viscosity * radius ** 2 * np.asarray(velocity, dtype=float) * _shape(
        separation, slip_length, surfaces, gap_offset)


def fit_slip(separation, velocity, drag_force, force_se, radius, *, viscosity=None, surfaces="both",
             gap_offset=0.0, absolute_sigma=True):
    """Fit the Navier slip length (and the viscosity) to drag forces at several gaps and speeds.

    Parameters
    ----------
    separation, velocity, drag_force, force_se : array
        Gap D [m] (``D + gap_offset > 0``), dD/dt [m/s], hydrodynamic force
        [N] (positive repulsive) and its standard error [N] (> 0), one value
        per sample; several speeds make the law's dependence on D and on
        dD/dt separate.
    radius : float
        Probe radius R [m].
    viscosity : float, optional
        mu [Pa s]; None (default) fits it too.
    surfaces : {"both", "one"}
        Equal slip on both surfaces, or slip on one.
    gap_offset : float
        D_0 [m], where the no-slip planes lie relative to D = 0 (fixed).
    absolute_sigma : bool
        True (default): ``force_se`` are the errors (``scale_covar=False``);
        False: scaled by the reduced chi^2 (lmfit's default).

    Returns
    -------
    FitResult
        ``values["slip_length"]``, ``stderr["slip_length"]`` [m] and
        ``viscosity`` [Pa s] (in ``stderr`` only when fitted).

    Raises
    ------
    ValueError
        Arrays of unequal length, fewer points than parameters + 1,
        non-positive errors or gaps, an unknown ``surfaces``.
    """
    if surfaces not in SURFACES:
        raise ValueError(f"surfaces must be one of {list(SURFACES)}, got {_shown(surfaces)}")
    data = DragData(separation, velocity, drag_force, force_se, radius)
    if not (isinstance(gap_offset, (int, float)) and math.isfinite(gap_offset)):
        raise ValueError(f"gap_offset must be a finite number [m], got {_shown(gap_offset)}")
    h0 = float(np.min(data.separation + gap_offset))
    if not h0 > 0:
        raise ValueError(f"separation + gap_offset must be > 0 m, found {_shown(h0)}")
    free_mu = viscosity is None
    npar = 2 if free_mu else 1
    if data.separation.size <= npar:
        raise ValueError(f"fit_slip needs more than {npar} points, got {data.separation.size}")
    values = {"offset": {"value": float(gap_offset), "vary": False}}
    if not free_mu:
        values["viscosity"] = {"value": float(viscosity), "vary": False}
    model = SlipModel(surfaces=surfaces)
    params = guess_parameters(data, model=model, vary=(), values=values)
    params["slip_length"].set(vary=True, min=0.0, max=np.inf)
    if free_mu:
        params["viscosity"].set(vary=True)
    return fit(data, params, model=model, scale_covar=not absolute_sigma, identifiability=False)
