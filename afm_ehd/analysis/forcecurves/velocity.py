"""Velocity series: curves at several speeds at one spot, regressed on speed at each separation.

At each separation bin the force of every curve is averaged together with
its tip velocity dD/dt, and ``F = F_s + s * dD/dt`` is fitted by weighted
least squares across the curves: the intercept is the static force F_s(D)
(no drag model needed), the slope ``s(D)`` checks the drag model. For
lubrication between a sphere and a plane ``s = -6 pi mu R^2 / D``; with
slip on both surfaces (slip length b) the flow in the gap is, to first
order in b/D, that of a no-slip gap wider by 2 b (effective-gap shift, from
the slit flux ``h^3 + 6 b h^2 ~ (h + 2 b)^3``), so

    s(D) = -6 pi mu_eff R^2 / (D + 2 b),

fitted over the bins for the effective viscosity mu_eff and b, less the
part of the drag that the baseline fit removed (its far-region fit applied
to the same drag law). Valid for D >> b; the full Vinogradova correction is
not used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

from ...measurements import CurveDataError
from .drag import _force_gradient, tip_velocity
from .laws import StaticForceLaw
from .preprocess import baseline_noise

__all__ = ["VelocitySeries", "velocity_series"]


@dataclass(frozen=True)
class VelocitySeries:
    """Result of :func:`velocity_series`.

    Attributes
    ----------
    static : StaticForceLaw
        Intercepts F_s(D) with standard errors (one point per bin).
    slope, slope_se : ndarray
        dF / d(dD/dt) per bin [N s/m].
    viscosity, viscosity_se : float
        Effective viscosity mu_eff [Pa s] from the slopes.
    slip_length, slip_length_se : float
        Slip length b [m] (effective-gap shift, see the module docstring).
    speeds : ndarray
        Mean |dD/dt| of each curve far from the wall [m/s].
    """

    static: StaticForceLaw
    slope: np.ndarray
    slope_se: np.ndarray
    viscosity: float
    viscosity_se: float
    slip_length: float
    slip_length_se: float
    speeds: np.ndarray


def velocity_series(curves, width: float, *, segment: str = "approach", radius: float | None = None,
                    separation_range=None, window: int = 15) -> VelocitySeries:
    """Static force and drag check from curves at different speeds.

    Parameters
    ----------
    curves : sequence of ForceCurve
        Preprocessed (``zero_separation``) curves with ``time``, one spot.
    width : float
        Separation bin width [m].
    segment : str
        Which segment to use.
    radius : float, optional
        Probe radius [m] (default: the first curve's metadata).
    separation_range : (float, float), optional
        Bins in this range [m] (default: covered by every curve, D > 0).
    window : int
        Savitzky-Golay window for dD/dt [samples].
    """
    curves = list(curves)
    if len(curves) < 3:
        raise ValueError(f"a velocity series needs curves at >= 3 speeds to estimate errors, got {len(curves)}")
    R = radius if radius is not None else curves[0].require("probe_radius", "for the drag slope")
    data = []
    for c in curves:
        v, _ = tip_velocity(c, window)
        sl = c.segment_slices().get(segment)
        if sl is None:
            raise CurveDataError(c.name, "segment", f"no {segment!r} segment")
        n = baseline_noise(c)
        # the deflection noise enters force and separation: |k - dF/dD| sigma at a given D (see drag.py)
        slope = _force_gradient(c, c["force_corrected"], c["separation"] > 0, 4 * window + 1)
        sig = np.abs(c.metadata.spring_constant - slope) * n.sigma
        data.append((c["separation"][sl], c["force_corrected"][sl], v[sl], sig[sl], n.correlation_length))
    lo = max(d[0].min() for d in data) if separation_range is None else separation_range[0]
    hi = min(d[0].max() for d in data) if separation_range is None else separation_range[1]
    lo = max(lo, width)
    edges = np.arange(lo, hi, width)
    Ds, Fs, Fse, S, Sse = [], [], [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        x, y, w = [], [], []
        for D, F, v, sig, tau in data:
            m = (D >= a) & (D < b)
            n = int(m.sum())
            if n == 0:
                break
            x.append(v[m].mean())
            y.append(F[m].mean())
            w.append(math.sqrt(float(np.mean(sig[m] ** 2)) * min(1.0, tau / n)))
        if len(x) < len(data):
            continue
        x, y, w = map(np.asarray, (x, y, w))
        A = np.column_stack([np.ones_like(x), x]) / w[:, None]
        coef, *_ = np.linalg.lstsq(A, y / w, rcond=None)
        cov = np.linalg.inv(A.T @ A)
        r = (y - coef[0] - coef[1] * x) / w
        cov = cov * max(1.0, float(r @ r) / max(len(x) - 2, 1))
        Ds.append(0.5 * (a + b))
        Fs.append(coef[0])
        Fse.append(math.sqrt(cov[0, 0]))
        S.append(coef[1])
        Sse.append(math.sqrt(cov[1, 1]))
    if len(Ds) < 3:
        raise ValueError("fewer than 3 separation bins are covered by every curve; widen the range or the bins")
    Ds, Fs, Fse, S, Sse = map(np.asarray, (Ds, Fs, Fse, S, Sse))

    # the baseline fit already took out the far-field part of the drag: a per-segment offset (with
    # virtual deflection the slope terms of approach and retract cancel) or a polynomial in D
    bstep = curves[0].last_step("subtract_baseline").parameters
    sl0 = curves[0].segment_slices()[segment]
    D0 = curves[0]["separation"][sl0]
    zfar = curves[0]["base_height"][sl0] >= bstep["far_region"][segment][0]
    deg = 0 if bstep["virtual_deflection"] else bstep["degree"]

    def model(D, mu, b):
        g_far = np.polyval(np.polyfit(D0[zfar], 1.0 / (D0[zfar] + 2.0 * b), deg), D)
        return -6.0 * math.pi * mu * R ** 2 * (1.0 / (D + 2.0 * b) - g_far)

    (mu, b), pcov = curve_fit(model, Ds, S, p0=(max(-S[0] * Ds[0] / (6 * math.pi * R ** 2), 1e-6), 0.0), sigma=Sse,
                              absolute_sigma=False, bounds=([0.0, -0.49 * Ds.min()], [np.inf, np.inf]))
    perr = np.sqrt(np.diag(pcov))
    z = curves[0].last_step("zero_separation").parameters
    law = StaticForceLaw(Ds, Fs, Fse, "velocity series", R, 1.0, z["contact_se"], z["zero"], 0, curves[0].name)
    speeds = np.array([abs(np.median(d[2][d[0] > np.median(d[0])])) for d in data])
    return VelocitySeries(law, S, Sse, float(mu), float(perr[0]), float(b), float(perr[1]), speeds)
