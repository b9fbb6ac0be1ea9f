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
to the same drag law). Valid for D >> b (``slip="shift"``, the default).

The exact Navier-slip drag (``slip="both"``: equal slip length on probe and
wall; ``slip="one"``: one slipping surface) fits

    s(D) = -6 pi mu R^2 f*(D + D_0; b) / (D + D_0)

with Vinogradova's correction ``f*`` (:func:`afm_ehd.physics.slip.drag_factor`,
:mod:`.slipfit`)
and ``D_0`` the given ``gap_offset`` (where the no-slip planes would lie,
e.g. a hard-core layer), valid at any D / b; b is bounded below by 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

from ...measurements import CurveDataError
from ...physics._checks import shown as _shown
from .drag import _force_gradient, tip_velocity
from ...measurements.force_law import StaticForceLaw
from .preprocess import baseline_noise
from .slipfit import _shape as _slip_shape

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
        Slip length b [m] (see ``slip_model`` and the module docstring).
    speeds : ndarray
        Mean |dD/dt| of each curve far from the wall [m/s].
    slip_model : str
        ``"shift"`` (first-order gap shift D + 2b), ``"both"`` (equal Navier
        slip on both surfaces, exact) or ``"one"`` (one surface, exact).
    gap_offset : float
        Hydrodynamic gap minus separation [m] used by the exact models.
    """

    static: StaticForceLaw
    slope: np.ndarray
    slope_se: np.ndarray
    viscosity: float
    viscosity_se: float
    slip_length: float
    slip_length_se: float
    speeds: np.ndarray
    slip_model: str = "shift"
    gap_offset: float = 0.0

    def drag_slope(self, separation):
        """The fitted drag law dF / d(dD/dt) [N s/m] at separations [m] (without the baseline's share)."""
        D = np.asarray(separation, dtype=float)
        return -6.0 * math.pi * self.viscosity * self.static.radius ** 2 * _drag_shape(
            D, self.slip_length, self.slip_model, self.gap_offset)


#: The drag laws ``velocity_series`` can fit, by name.
SLIP_MODELS = ("shift", "both", "one")


def _drag_shape(D, b, model, offset):
    """Drag over -6 pi mu R^2 [1/m]: 1 / (D + 2b) (shift) or f*(D + D_0; b) / (D + D_0) (exact)."""
    if model == "shift":
        return 1.0 / (D + 2.0 * b)
    return _slip_shape(D, b, model, offset)


def velocity_series(curves, width: float, *, segment: str = "approach", radius: float | None = None,
                    separation_range=None, window: int = 15, slip: str = "shift",
                    gap_offset: float = 0.0) -> VelocitySeries:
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
    slip : {"shift", "both", "one"}
        Drag law fitted to the slopes: the first-order gap shift ``D + 2 b``
        (default), or the exact Navier-slip drag with equal slip length on
        both surfaces or slip on one surface (see the module docstring).
    gap_offset : float
        Hydrodynamic gap minus separation [m] for the exact laws (default 0),
        e.g. a hard-core layer's thickness; finite, and ``D + gap_offset``
        must stay > 0 over the bins.

    Raises
    ------
    ValueError
        Fewer than 3 curves or bins, an unknown ``slip``, a bad ``gap_offset``.
    """
    if slip not in SLIP_MODELS:
        raise ValueError(f"slip must be one of {list(SLIP_MODELS)}, got {_shown(slip)}")
    if not (isinstance(gap_offset, (int, float)) and math.isfinite(gap_offset)):
        raise ValueError(f"gap_offset must be a finite number [m], got {_shown(gap_offset)}")
    curves = list(curves)
    if len(curves) < 3:
        raise ValueError(f"a velocity series needs curves at >= 3 speeds to estimate errors, got {len(curves)}")
    R = radius if radius is not None else curves[0].require("probe_radius", "for the drag slope")
    data = _series_data(curves, segment, window)
    Ds, Fs, Fse, S, Sse, B, cov_S = _bin_slopes(data, curves, width, separation_range, slip)
    model = _drag_model(curves, segment, R, B, width, slip, gap_offset, Ds)
    mu, b, perr = _fit_drag(model, Ds, S, Sse, cov_S, R, slip, gap_offset)
    z = curves[0].last_step("zero_separation").parameters
    law = StaticForceLaw(Ds, Fs, Fse, "velocity series", R, 1.0, z["contact_se"], z["zero"], 0, curves[0].name)
    speeds = np.array([abs(np.median(d[2][d[0] > np.median(d[0])])) for d in data])
    return VelocitySeries(law, S, Sse, float(mu), float(perr[0]), float(b), float(perr[1]), speeds, slip,
                          float(gap_offset))


def _series_data(curves, segment, window):
    """Per curve: separation, force, tip speed, force noise, noise correlation length and far-region speed
    of ``segment`` (the inputs of the bins)."""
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
        # the tip's speed where the baseline was fitted: the drag share the baseline took out scales with it
        bpar = c.last_step("subtract_baseline").parameters
        far = c["base_height"][sl] >= bpar["far_region"][segment][0]
        v_far = float(v[sl][far].mean()) if far.any() else float(np.median(v[sl]))
        data.append((c["separation"][sl], c["force_corrected"][sl], v[sl], sig[sl], n.correlation_length, v_far))
    return data


def _bin_slopes(data, curves, width, separation_range, slip):
    """Per separation bin: the static force (intercept) and the drag slope dF/dv across the curves, their
    SEs, the far-speed regression B, and the slopes' covariance (with the contact-point errors for the
    exact slip laws)."""
    lo = max(d[0].min() for d in data) if separation_range is None else separation_range[0]
    hi = min(d[0].max() for d in data) if separation_range is None else separation_range[1]
    lo = max(lo, width)
    edges = np.arange(lo, hi, width)
    Ds, Fs, Fse, S, Sse, B, Y, L = [], [], [], [], [], [], [], []
    v_far = np.array([d[5] for d in data])
    for a, b in zip(edges[:-1], edges[1:]):
        x, y, w = [], [], []
        for D, F, v, sig, tau, _ in data:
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
        # slope of the far-region speeds on this bin's speeds: near contact the bent cantilever slows the
        # tip below the piezo speed, so the baseline's per-curve drag offset (proportional to the far
        # speed) enters this bin's slope larger than it would at the far speed (beta = 1 there)
        B.append(float(np.linalg.lstsq(A, v_far / w, rcond=None)[0][1]))
        Y.append(y)
        L.append((np.linalg.pinv(A) / w[None, :])[1])  # slope = L . y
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
    Ds, Fs, Fse, S, Sse, B, Y, L = map(np.asarray, (Ds, Fs, Fse, S, Sse, B, Y, L))
    cov_S = np.diag(Sse ** 2)
    if slip != "shift":
        # each curve's zero of separation errs by its contact_se, the same at every bin: through the
        # force gradient G_kj of curve j at bin k it moves every slope, S_k += sum_j L_kj G_kj delta_j,
        # correlated over the bins (the dominant error of b near contact, where F_s is steep)
        se = np.array([float(c.last_step("zero_separation").parameters.get("contact_se", 0.0)) for c in curves])
        G = np.gradient(Y, Ds, axis=0)
        J = L * G * se[None, :]
        cov_S = cov_S + J @ J.T

    return Ds, Fs, Fse, S, Sse, B, cov_S


def _drag_model(curves, segment, R, B, width, slip, gap_offset, Ds):
    """The slope model ``model(D, mu, b)`` of the bins, net of the far-field drag the baseline removed."""
    # the baseline fit already took out the far-field part of the drag: a per-segment offset (with
    # virtual deflection the slope terms of approach and retract cancel) or a polynomial in D
    bstep = curves[0].last_step("subtract_baseline").parameters
    sl0 = curves[0].segment_slices()[segment]
    D0 = curves[0]["separation"][sl0]
    zfar = curves[0]["base_height"][sl0] >= bstep["far_region"][segment][0]
    deg = 0 if bstep["virtual_deflection"] else bstep["degree"]

    if slip != "shift" and not Ds.min() - 0.5 * width + gap_offset > 0:
        raise ValueError(f"gap_offset = {_shown(gap_offset)} m puts the no-slip planes above the smallest bin "
                         f"(from {Ds.min() - 0.5 * width:.3g} m): D + gap_offset must be > 0")

    if slip == "shift":
        def shape(D, b):
            return _drag_shape(D, b, slip, gap_offset)
    else:
        # a bin's slope is the mean drag over its samples, not the drag at its centre (1/D varies by
        # ~2 % across a 2 nm bin at 4 nm, a bias of several standard errors): average over the bin
        xg, wg = np.polynomial.legendre.leggauss(6)
        half = 0.5 * width

        def shape(D, b):
            pts = D[:, None] + half * xg[None, :]
            return (_drag_shape(pts.ravel(), b, slip, gap_offset).reshape(pts.shape) @ wg) / 2.0

    def model(D, mu, b):
        g_far = np.polyval(np.polyfit(D0[zfar], _drag_shape(D0[zfar], b, slip, gap_offset), deg), D)
        return -6.0 * math.pi * mu * R ** 2 * (shape(D, b) - g_far * B)  # (D is always Ds)

    return model


def _fit_drag(model, Ds, S, Sse, cov_S, R, slip, gap_offset):
    """Viscosity and slip length fitted to the bins' slopes, their SEs inflated for neighbouring-bin noise."""
    mu0 = max(-S[0] * Ds[0] / (6 * math.pi * R ** 2), 1e-6)
    if slip == "shift":
        (mu, b), pcov = curve_fit(model, Ds, S, p0=(mu0, 0.0), sigma=Sse, absolute_sigma=False,
                                  bounds=([0.0, -0.49 * Ds.min()], [np.inf, np.inf]))
    else:
        # fitted in units of (mu0, smallest gap): the trust region then sees two numbers of order 1
        # instead of 1e-3 Pa s and 1e-8 m. A Navier slip length is >= 0.
        d0 = float(Ds.min() + gap_offset)
        (m_, b_), pc = curve_fit(lambda D, m, bb: model(D, m * mu0, bb * d0), Ds, S, p0=(1.0, 0.1), sigma=cov_S,
                                 absolute_sigma=False, bounds=([0.0, 0.0], [np.inf, np.inf]))
        mu, b = m_ * mu0, b_ * d0
        pcov = pc * np.outer([mu0, d0], [mu0, d0])
    # neighbouring bins share noise (coloured deflection noise, the smoothing window of dD/dt), which
    # the fit's reduced chi^2 does not see: inflate by the AR(1) variance factor of its residuals
    r = (S - model(Ds, mu, b)) / Sse
    rho = float(r[1:] @ r[:-1]) / float(r @ r) if float(r @ r) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.9)
    pcov = pcov * (1.0 + rho) / (1.0 - rho)
    perr = np.sqrt(np.diag(pcov))
    return mu, b, perr
