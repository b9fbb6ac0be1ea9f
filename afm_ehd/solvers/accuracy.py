"""Accuracy presets and the numerical controls that deliver a requested tolerance.

A *tolerance* is the relative error a user is promised on the returned force
and axis deflection (the largest error over the run, over the largest value),
and on G', G'' (over |G*|). Three numerical controls spend it:

* the time-step tolerance ``rtol`` (time domain only): the integrator keeps
  the local error per unit step below ``rtol`` on the time scale, so the
  global error is proportional to ``rtol``;
* the radial grid ``resolution`` (nodes per panel and panel sizes);
* the ``domain`` factor on the grid's outer radius: the far field beyond it
  is the rigid closed form, and the elastic correction it omits falls like
  ``domain**-3``.

:func:`controls` splits the tolerance between them with constants measured
by the convergence study (``python benchmarks/convergence.py``; table and
plot in docs/convergence.md): each share is chosen so that the measured error
stays below the tolerance on every scene of the study.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

from ..physics import _checks
from ..scene.scene import ONE_WAY_THRESHOLD
from ..scene.validity import AccuracyWarning
from ..scene.walls import grid_options
from ._setup import check_domain

__all__ = ["PRESETS", "Controls", "controls", "MIN_TOLERANCE", "grid_accuracy_limit"]

#: Named tolerances.
PRESETS = {"fast": 1e-2, "default": 1e-3, "accurate": 1e-5}

#: Smallest tolerance accepted: below it the absolute error floors of the time
#: stepping (1e-9 of the gap and force scales, above the Newton floor 1e-10)
#: take over from the tolerance (a 1e-7 request measured 3e-7).
MIN_TOLERANCE = 1e-6

#: Measured global time error over rtol, worst scene of the study (0.26), with
#: a margin: rtol = tolerance * TIME_SHARE / TIME_ERROR_RATIO.
TIME_ERROR_RATIO = 0.3
TIME_SHARE = 0.5
#: Domain-truncation error at domain = 1, worst scene of the study (2.6e-6,
#: half-space), with a margin; error ~ DOMAIN_ERROR * domain**-3.
DOMAIN_ERROR = 5e-6
DOMAIN_SHARE = 0.25
#: The coarsest grid preset whose error bound is below GRID_SHARE * tolerance is
#: used. Bounds from the study's grid sweep (worst: 6e-6 of w(0) on the fast
#: grid, 2.2e-7 on the default grid, thin incompressible layer) with a margin.
#: Thin, nearly incompressible layers are worse on every grid (see
#: :func:`grid_accuracy_limit`).
GRID_SHARE = 0.1
GRID_ERROR = {"fast": 1e-5, "default": 1e-6, "accurate": 1e-7}
#: Axis-deflection accuracy reachable on layers with nu > 0.49 and L below 0.1
#: sqrt(2 R D_min): the deflection benchmark measures 7.5e-5 / 1.1e-5 / 1.7e-5
#: (fast / default / accurate) at L = 0.01 sqrt(RD), nu = 0.5, and a time-domain
#: run asked for 1e-6 reached 6e-5.
THIN_INCOMPRESSIBLE_LIMIT = 2e-4
#: One-way coupling is used below this fraction of the tolerance (capped by
#: rtol): :data:`~afm_ehd.scene.scene.ONE_WAY_THRESHOLD` at the default preset,
#: so that ``Scene.describe`` and ``simulate`` agree (1e-4 / 1e-3 is 0.1 exactly).
ONE_WAY_FRACTION = ONE_WAY_THRESHOLD / PRESETS["default"]


@dataclass(frozen=True)
class Controls:
    """Numerical controls of one solver run.

    Attributes
    ----------
    tolerance : float
        Relative error promised (nan when the controls were set by hand).
    rtol : float
        Time-step tolerance (local error per unit time scale).
    resolution : str or dict
        Radial grid preset or grid options (see :func:`afm_ehd.scene.walls.grid_options`).
    domain : float
        Outer grid radius as a multiple of the wall's default.
    one_way_limit : float
        Coupling number below which one-way coupling is used.
    """

    tolerance: float
    rtol: float
    resolution: object
    domain: float
    one_way_limit: float

    def to_dict(self) -> dict:
        return {"tolerance": self.tolerance, "rtol": self.rtol, "resolution": self.resolution,
                "domain": self.domain, "one_way_limit": self.one_way_limit}


def check_tolerance(tolerance) -> float:
    tol = _checks.positive("tolerance", tolerance)
    if not MIN_TOLERANCE <= tol <= 0.1:
        raise ValueError(f"tolerance must be in [{MIN_TOLERANCE:g}, 0.1], got {_checks.shown(tolerance)}")
    return tol


def controls(preset: str = "default", tolerance=None, *, rtol=None, resolution=None, domain=None) -> Controls:
    """Numerical controls for a preset or a tolerance; explicit controls override.

    Parameters
    ----------
    preset : {"fast", "default", "accurate"}
        Named tolerance (1e-2, 1e-3, 1e-5); ignored when ``tolerance`` is given.
    tolerance : float, optional
        Relative error asked for, in [1e-6, 0.1].
    rtol, resolution, domain : optional
        Expert overrides of the individual controls. With any of them the
        promise no longer holds and ``Controls.tolerance`` is nan.

    Returns
    -------
    Controls
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {_checks.shown(preset)}")
    if tolerance is None:
        tol = PRESETS[preset]
    else:
        tol = check_tolerance(tolerance)
    time_rtol = tol * TIME_SHARE / TIME_ERROR_RATIO
    grid = next((name for name in ("fast", "default", "accurate") if GRID_ERROR[name] <= GRID_SHARE * tol),
                "accurate")
    dom = min(8.0, max(0.5, (DOMAIN_ERROR / (DOMAIN_SHARE * tol)) ** (1.0 / 3.0)))
    promised = tol
    if rtol is not None:
        time_rtol = _checks.positive("rtol", rtol)
        if time_rtol >= 1.0:
            raise ValueError(f"rtol must be < 1, got {_checks.shown(rtol)}")
        promised = math.nan
    if resolution is not None:
        grid_options(resolution)
        grid = resolution
        promised = math.nan
    if domain is not None:
        dom = check_domain(domain)
        promised = math.nan
    # one-way coupling drops terms of relative size ~ the coupling number (measured
    # deflection error 1.4-2 x the number)
    return Controls(tolerance=promised, rtol=time_rtol, resolution=grid, domain=dom,
                    one_way_limit=min(time_rtol, ONE_WAY_FRACTION * tol))


def grid_accuracy_limit(wall, min_length_scale: float) -> float:
    """Best relative deflection accuracy the grids reach for ``wall`` (0: no limit known).

    Thin, nearly incompressible layers (nu > 0.49, L < 0.1 ``min_length_scale``,
    the lubrication radius sqrt(2 R D_min)) are limited to
    :data:`THIN_INCOMPRESSIBLE_LIMIT`.
    """
    nu, L = wall.poisson_ratio, wall.thickness
    if nu is not None and L is not None and nu > 0.49 and L < 0.1 * min_length_scale:
        return THIN_INCOMPRESSIBLE_LIMIT
    return 0.0


def limited(ctrl: Controls, wall, min_length_scale: float) -> Controls:
    """``ctrl`` with its promise raised to what the grids can reach for ``wall``, warning if it was raised."""
    limit = grid_accuracy_limit(wall, min_length_scale)
    if not ctrl.tolerance < limit:
        return ctrl
    warnings.warn(AccuracyWarning(
        f"tolerance {ctrl.tolerance:g} cannot be met for this thin, nearly incompressible layer "
        f"(nu = {wall.poisson_ratio:g}, L = {wall.thickness:.3g} m < 0.1 sqrt(2 R D_min) = "
        f"{0.1 * min_length_scale:.3g} m): the axis deflection is accurate to about {limit:g}; "
        f"the result promises {limit:g}"), stacklevel=3)
    return replace(ctrl, tolerance=limit)
