"""Contact-point estimators for soft samples: starting values for the indentation fits.

Soft samples (cells, gels, brushes) have no constant-compliance region, so
the contact point cannot be read off a kink; these estimators look for where
the force leaves its baseline. All work on :class:`IndentationData` ordered
from far to near (the approach as recorded, the retract reversed) and return
a :class:`ContactPointEstimate` whose ``contact_point`` is a tip position [m]:

* ``"deviation"`` -- a straight baseline fitted to the far part of the
  segment; the segment must end more than ``nsigma`` standard deviations of
  the baseline noise above it, and the contact is the last point at or below
  the baseline before the final run of samples above 2 standard deviations
  (nanite's ``deviation_from_baseline`` is of this kind);
* ``"gradient"`` -- the same test on the smoothed slope dF/dZ, for curves
  whose baseline is tilted or wavy but whose slope rises clearly at contact;
* ``"piecewise"`` -- least squares of a straight baseline plus a power law
  ``A (x_c - x)_+^p`` (p = 3/2 for spheres/paraboloids, 2 for cones and
  pyramids) over the whole segment, profiled over x_c (linear in the other
  three, solved as batched normal equations) on a grid of 121 candidates
  over at most 600 samples, refined by 41 candidates there and 21 on every
  sample (final spacing 1/24000 of the span). The most accurate for noisy soft curves, and the default
  of the fits.

These are starting values: the fits (:func:`~afm_ehd.analysis.indentation.fit_indentation`)
free the contact point and report its standard error. This module imports
nothing of the fitting layer.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .data import IndentationData, far_region, robust_sigma
from .errors import NoContactError

__all__ = ["ContactPointEstimate", "estimate_contact_point", "CONTACT_METHODS"]

CONTACT_METHODS = ("piecewise", "deviation", "gradient")
#: points beyond the contact a segment must hold for an estimate to count
MIN_CONTACT_POINTS = 3
#: level [baseline standard deviations] above which the final run of samples counts as contact
ONSET = 2.0


@dataclass(frozen=True)
class ContactPointEstimate:
    """Where a segment reaches contact.

    Attributes
    ----------
    contact_point : float
        Tip position x_c [m] at contact.
    index : int
        Sample index (in the data's recorded order) closest to it.
    method : str
    baseline : float
        Baseline force at the contact point [N].
    baseline_slope : float
        dF/dx of the baseline [N/m] (0 for a flat one).
    noise : float
        Standard deviation of the baseline noise [N].
    rise : float
        Force at the end of the segment above the baseline [N].
    exponent : float or None
        The power law's exponent (``"piecewise"`` only).
    amplitude : float or None
        Its prefactor A [N/m^p] (``"piecewise"`` only).
    """

    contact_point: float
    index: int
    method: str
    baseline: float
    baseline_slope: float
    noise: float
    rise: float
    exponent: float | None = None
    amplitude: float | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _ordered(data: IndentationData):
    """(x, F, z, order) from far to near: the approach as recorded, the retract reversed."""
    order = np.arange(data.size) if data.segment == "approach" else np.arange(data.size)[::-1]
    z = data.base_height if data.base_height is not None else data.tip_position
    return data.tip_position[order], data.force[order], np.asarray(z)[order], order


def _baseline(x, F, z, fraction):
    far = far_region(z, fraction)
    if far.sum() < 8:
        raise NoContactError("", f"only {int(far.sum())} samples in the far {fraction:.0%} of the segment: too few "
                                 "for a baseline")
    coef = np.polyfit(x[far], F[far], 1)
    r = F - np.polyval(coef, x)
    sigma = robust_sigma(r[far]) or float(np.std(r[far])) or 1e-300
    return coef, r, sigma, far


def _check_rise(name, r, sigma, nsigma):
    # the mean of the last 3 samples: a marginal contact (a few samples deep, as in QI maps) still counts,
    # while noise alone reaches 5 sigma there with a probability of 1e-18
    rise = float(np.mean(r[-3:]))
    if not rise > nsigma * sigma:
        raise NoContactError(name, f"the segment never reaches contact: its end lies {rise:.3g} N above the "
                                   f"baseline, less than {nsigma:g} x its noise ({sigma:.3g} N); the curve holds no "
                                   "indentation to fit", rise=rise, noise=sigma)
    return rise


def _deviation(x, F, z, fraction, nsigma, name):
    coef, r, sigma, _ = _baseline(x, F, z, fraction)
    rise = _check_rise(name, r, sigma, nsigma)
    # the segment's end is above nsigma (checked); the contact region is the final run above the onset level
    # ONSET sigma, walked back to the last sample at or below the baseline
    onset = min(ONSET, nsigma) * sigma
    below = np.flatnonzero(r <= onset)
    start = int(below[-1]) + 1 if below.size else 0  # first sample of the final run above the onset level
    if x.size - start < MIN_CONTACT_POINTS:
        raise NoContactError(name, f"only {x.size - start} samples lie above the baseline at the end of the "
                                   f"segment (need {MIN_CONTACT_POINTS})", rise=rise, noise=sigma)
    at_or_below = np.flatnonzero(r[:start] <= 0.0)
    i = int(at_or_below[-1]) if at_or_below.size else max(start - 1, 0)
    return i, coef, sigma, rise


def _gradient(x, F, z, fraction, nsigma, name, window):
    coef, r, sigma, far = _baseline(x, F, z, fraction)
    rise = _check_rise(name, r, sigma, nsigma)
    w = int(window) if window else max(5, (x.size // 50) | 1)
    kernel = np.ones(w) / w
    Fs = np.convolve(F, kernel, mode="same")
    zs = np.convolve(z, kernel, mode="same")
    with np.errstate(divide="ignore", invalid="ignore"):
        g = -np.gradient(Fs, zs)  # the approach lowers z: a rising force is a positive slope
    g[~np.isfinite(g)] = 0.0
    inner = far.copy()
    inner[: w] = inner[-w:] = False  # the smoothing's edges
    if inner.sum() < 4:
        inner = far
    g0, gs = float(np.median(g[inner])), robust_sigma(g[inner]) or 1e-300
    below = np.flatnonzero(g[: x.size - w // 2] <= g0 + nsigma * gs)
    start = int(below[-1]) + 1 if below.size else 0
    if x.size - start < MIN_CONTACT_POINTS:
        raise NoContactError(name, f"the force's slope does not rise above {nsigma:g} x its baseline noise at the end "
                                   "of the segment", rise=rise, noise=sigma)
    back = np.flatnonzero(g[:start] <= g0)
    i = int(back[-1]) if back.size else max(start - 1, 0)
    return i, coef, sigma, rise


def _piecewise_scan(grid, x, F, p):
    """Residual sum of squares and coefficients (b0, b1, A) of ``b0 + b1 x + A (xc - x)_+^p`` for every xc in grid.

    The normal equations of the three columns, batched over the candidates (a 3 x 3 solve each);
    candidates with A <= 0 or a singular system get an infinite sum.
    """
    n, Sx, Sxx = float(x.size), float(x.sum()), float(x @ x)
    SF, SxF, SFF = float(F.sum()), float(x @ F), float(F @ F)
    near = x < grid.max()  # u = 0 for every candidate beyond the largest one: leave those samples out of its sums
    xn, Fn = x[near], F[near]
    T = np.maximum(grid[:, None] - xn[None, :], 0.0)
    U = T * np.sqrt(T) if p == 1.5 else (T * T if p == 2.0 else T ** p)  # pow() is 5x slower than sqrt
    Su, Sxu, Suu, SuF = U.sum(1), U @ xn, np.einsum("ij,ij->i", U, U), U @ Fn
    M = np.empty((grid.size, 3, 3))
    M[:, 0, 0], M[:, 0, 1], M[:, 1, 1] = n, Sx, Sxx
    M[:, 0, 2] = M[:, 2, 0] = Su
    M[:, 1, 2] = M[:, 2, 1] = Sxu
    M[:, 1, 0] = Sx
    M[:, 2, 2] = Suu
    rhs = np.stack([np.full(grid.size, SF), np.full(grid.size, SxF), SuF], axis=1)
    ok = Suu > 0
    coef = np.zeros((grid.size, 3))
    ssr = np.full(grid.size, math.inf)
    if np.any(ok):
        # columns of very different magnitude (x ~ 1e-5 m, u ~ 1e-9 m^1.5): equilibrate before solving
        d = np.sqrt(np.einsum("kii->ki", M[ok]))
        Ms = M[ok] / (d[:, :, None] * d[:, None, :])
        try:
            c = np.linalg.solve(Ms, (rhs[ok] / d)[..., None])[..., 0] / d
        except np.linalg.LinAlgError:
            c = np.stack([np.linalg.lstsq(m, r, rcond=None)[0] for m, r in zip(M[ok], rhs[ok])])
        coef[ok] = c
        ssr[ok] = SFF - np.einsum("ki,ki->k", c, rhs[ok])  # at the solution, ||F - X c||^2 = F.F - c.X^T F
        ssr[ok & (coef[:, 2] <= 0)] = math.inf
    return ssr, coef


def _piecewise(x, F, z, fraction, nsigma, name, exponent):
    i0, coef0, sigma, rise = _deviation(x, F, z, fraction, nsigma, name)
    # coarse and finer scans on a decimated copy, the finest on every sample, around the best candidate
    step = max(1, x.size // 600)
    inside = x[MIN_CONTACT_POINTS:-MIN_CONTACT_POINTS] if x.size > 2 * MIN_CONTACT_POINTS + 2 else x
    lo, hi = float(np.min(inside)), float(np.max(inside))
    grid = np.linspace(lo, hi, 121)
    ssr, coef = _piecewise_scan(grid, x[::step], F[::step], exponent)
    for size, every in ((41, step), (21, 1)):
        if not np.any(np.isfinite(ssr)):
            return i0, float(x[i0]), coef0, sigma, rise, None
        k = int(np.argmin(ssr))
        h = grid[1] - grid[0]
        grid = np.linspace(grid[k] - h, grid[k] + h, size)
        ssr, coef = _piecewise_scan(grid, x[::every], F[::every], exponent)
    if not np.any(np.isfinite(ssr)):
        return i0, float(x[i0]), coef0, sigma, rise, None
    k = int(np.argmin(ssr))
    xc = float(grid[k])
    b0, b1, A = coef[k]
    i = int(np.argmin(np.abs(x - xc)))
    # report the baseline at xc and its slope (the scan's columns are 1, x, u)
    return i, xc, np.array([b0 + b1 * xc, b1, A]), sigma, rise, float(A)


def estimate_contact_point(data: IndentationData, method: str = "piecewise", *, nsigma: float = 5.0,
                           baseline_fraction: float = 0.3, exponent: float = 1.5,
                           window: int | None = None) -> ContactPointEstimate:
    """Estimate the contact point of one segment.

    Parameters
    ----------
    data : IndentationData
        From :func:`~afm_ehd.analysis.indentation.indentation_data`.
    method : {"piecewise", "deviation", "gradient"}
        See the module notes.
    nsigma : float
        Threshold in baseline standard deviations (> 0): the force (or its
        slope) must end the segment above it.
    baseline_fraction : float
        Fraction (0, 1) of the base-height travel, farthest from the sample,
        taken as the baseline.
    exponent : float
        Power of the ``"piecewise"`` model (> 1): 1.5 for spheres, 2 for cones.
    window : int, optional
        Smoothing window [samples] of ``"gradient"`` (default n / 50, >= 5).

    Raises
    ------
    NoContactError
        The segment never rises above the baseline by ``nsigma`` standard deviations.
    """
    if not isinstance(data, IndentationData):
        raise TypeError(f"data must be IndentationData (analysis.indentation.indentation_data), got "
                        f"{type(data).__name__}")
    if method not in CONTACT_METHODS:
        raise ValueError(f"method must be one of {CONTACT_METHODS}, got {method!r}")
    nsigma = float(nsigma)
    if not (nsigma > 0 and math.isfinite(nsigma)):
        raise ValueError(f"nsigma must be a finite number > 0, got {nsigma!r}")
    if not (isinstance(baseline_fraction, (int, float)) and 0.0 < baseline_fraction < 1.0):
        raise ValueError(f"baseline_fraction must be a fraction in (0, 1), got {baseline_fraction!r}")
    if not (isinstance(exponent, (int, float)) and exponent > 1.0 and math.isfinite(exponent)):
        raise ValueError(f"exponent must be a finite number > 1, got {exponent!r}")
    x, F, z, order = _ordered(data)
    try:
        if method == "deviation":
            i, coef, sigma, rise = _deviation(x, F, z, baseline_fraction, nsigma, data.curve)
            xc, amp, p = float(x[i]), None, None
        elif method == "gradient":
            i, coef, sigma, rise = _gradient(x, F, z, baseline_fraction, nsigma, data.curve, window)
            xc, amp, p = float(x[i]), None, None
        else:
            i, xc, coef, sigma, rise, amp = _piecewise(x, F, z, baseline_fraction, nsigma, data.curve, exponent)
            p = float(exponent) if amp is not None else None
    except NoContactError as exc:
        if exc.curve == "":
            raise NoContactError(data.curve, str(exc).split("contact_point: ", 1)[-1], exc.rise, exc.noise) from None
        raise
    if amp is not None:
        base, slope = float(coef[0]), float(coef[1])
    else:
        base, slope = float(np.polyval(coef, xc)), float(coef[0])
    return ContactPointEstimate(float(xc), int(order[i]), method, base, slope, float(sigma), float(rise), p, amp)
