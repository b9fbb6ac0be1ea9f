r"""Slip length from the hydrodynamic drag on a sphere near a rigid wall.

With Navier slip (length ``b``) on both surfaces, or on one, the drag at
gap ``D`` and speed ``dD/dt`` is the no-slip (Taylor) drag times
Vinogradova's correction ``f*`` (:func:`afm_ehd.physics.slip.drag_factor`):

    F_hd = -6 pi mu R^2 (dD/dt) f*(D + D_0; b) / (D + D_0),

``D_0`` the gap offset (where the no-slip planes lie relative to the zero of
separation). :func:`fit_slip` fits ``b`` (and the viscosity, unless given)
to drag values measured at several gaps and speeds, by weighted least
squares; :func:`afm_ehd.analysis.forcecurves.velocity_series` uses the same
law for the drag slopes of curves recorded at several speeds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

from ...physics import slip as slip_law
from ...physics._checks import shown as _shown

__all__ = ["SlipFit", "fit_slip", "slip_drag", "SURFACES"]

#: Which surfaces slip: ``"both"`` (equal b on probe and wall) or ``"one"``.
SURFACES = ("both", "one")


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


@dataclass(frozen=True)
class SlipFit:
    """Result of :func:`fit_slip`.

    Attributes
    ----------
    slip_length, slip_length_se : float
        b and its standard error [m].
    viscosity, viscosity_se : float
        mu and its standard error [Pa s] (se 0 when the viscosity was given).
    surfaces : str
        ``"both"`` or ``"one"``.
    chi2, dof : float, int
        Weighted sum of squared residuals and degrees of freedom.
    correlation : float
        Correlation of the b and mu estimates (0 when mu was given).
    """

    slip_length: float
    slip_length_se: float
    viscosity: float
    viscosity_se: float
    surfaces: str
    chi2: float
    dof: int
    correlation: float


def fit_slip(separation, velocity, drag_force, force_se, radius, *, viscosity=None, surfaces="both",
             gap_offset=0.0, absolute_sigma=True) -> SlipFit:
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
        D_0 [m], where the no-slip planes lie relative to D = 0.
    absolute_sigma : bool
        True (default): ``force_se`` are the errors; False: scaled by the
        reduced chi^2.

    Returns
    -------
    SlipFit

    Raises
    ------
    ValueError
        Arrays of unequal length, fewer points than parameters + 1,
        non-positive errors or gaps, an unknown ``surfaces``.
    """
    if surfaces not in SURFACES:
        raise ValueError(f"surfaces must be one of {list(SURFACES)}, got {_shown(surfaces)}")
    D, v, F, se = (np.asarray(a, dtype=float).ravel() for a in (separation, velocity, drag_force, force_se))
    if not (D.size == v.size == F.size == se.size):
        raise ValueError(f"separation, velocity, drag_force and force_se must have equal lengths, got "
                         f"{D.size}, {v.size}, {F.size}, {se.size}")
    if not all(np.all(np.isfinite(a)) for a in (D, v, F, se)):
        raise ValueError("separation, velocity, drag_force and force_se must be finite")
    if np.any(se <= 0):
        raise ValueError(f"force_se must be > 0 N, found {_shown(float(se.min()))}")
    if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be finite and > 0 m, got {_shown(radius)}")
    if not (isinstance(gap_offset, (int, float)) and math.isfinite(gap_offset)):
        raise ValueError(f"gap_offset must be a finite number [m], got {_shown(gap_offset)}")
    h0 = float(np.min(D + gap_offset))
    if not h0 > 0:
        raise ValueError(f"separation + gap_offset must be > 0 m, found {_shown(h0)}")
    free_mu = viscosity is None
    npar = 2 if free_mu else 1
    if D.size <= npar:
        raise ValueError(f"fit_slip needs more than {npar} points, got {D.size}")
    c = -6.0 * math.pi * radius ** 2 * v
    # scales: the no-slip viscosity estimate and the smallest gap, so both fitted numbers are O(1)
    mu0 = float(viscosity) if not free_mu else max(abs(float(np.sum(F * c / D / se**2) / np.sum((c / D / se) ** 2))),
                                                   1e-30)

    def model(_, *p):
        b = p[-1] * h0
        mu = p[0] * mu0 if free_mu else mu0
        return mu * c * _shape(D, b, surfaces, gap_offset)

    p0 = (1.0, 0.1) if free_mu else (0.1,)
    lo, hi = ([0.0] * npar, [np.inf] * npar)
    popt, pcov = curve_fit(model, D, F, p0=p0, sigma=se, absolute_sigma=absolute_sigma, bounds=(lo, hi))
    scale = np.array([mu0, h0] if free_mu else [h0])
    pcov = pcov * np.outer(scale, scale)
    perr = np.sqrt(np.diag(pcov))
    r = (F - model(None, *popt)) / se
    b, b_se = float(popt[-1] * h0), float(perr[-1])
    mu, mu_se = (float(popt[0] * mu0), float(perr[0])) if free_mu else (float(viscosity), 0.0)
    corr = float(pcov[0, 1] / (perr[0] * perr[1])) if free_mu and perr[0] > 0 and perr[1] > 0 else 0.0
    return SlipFit(b, b_se, mu, mu_se, surfaces, float(r @ r), int(D.size - npar), corr)
