r"""Drive frequency from a signal: FFT peak, bounded Brent search, Gauss--Newton polish."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from ._basis import column_index, design_matrix, scaled_time
from ._checks import (MIN_SAMPLES_PER_CYCLE, _as_signal, _check_drift_order, _check_int, _check_signal,
                      _check_time, _median_dt)
from .harmonic_lstsq import accumulate, solve
from .results import FrequencyEstimate


def _coarse_frequency(t: np.ndarray, y: np.ndarray) -> float:
    n = t.size
    tg = np.linspace(t[0], t[-1], n)
    yg = np.interp(tg, t, y)
    yg = yg - np.polyval(np.polyfit(tg - tg.mean(), yg, 1), tg - tg.mean())
    dt = (t[-1] - t[0]) / (n - 1)
    nfft = 1 << int(math.ceil(math.log2(8 * n)))
    spec = np.abs(np.fft.rfft(yg * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    duration = n * dt
    valid = freqs > 0.75 / duration
    valid[-1] = False
    if not valid.any() or not (spec[valid] > 0).any():
        raise ValueError("drive has no oscillation from which a frequency can be estimated")
    k = int(np.flatnonzero(valid)[np.argmax(spec[valid])])
    f_peak = freqs[k]
    if 0 < k < spec.size - 1 and min(spec[k - 1], spec[k], spec[k + 1]) > 0:
        la, lb, lc = np.log(spec[k - 1:k + 2])
        den = la - 2 * lb + lc
        if den < 0:
            f_peak = freqs[k] + 0.5 * (la - lc) / den * (freqs[1] - freqs[0])
    return float(f_peak)


def _rss_at(t: np.ndarray, y: np.ndarray, f: float, drift_order: int) -> float:
    if t.size > 100_000:
        # Long records: normal equations built block by block (no N x p
        # matrix, no SVD); the Brent search only needs RSS to ~1e-10.
        nrm, _ = accumulate(t, y[:, None], f, drift_order, 1, (float(t[0]), float(t[-1])))
        return float(solve(nrm, column_index(drift_order, 1, drift_order))[1][0])
    x = design_matrix(t, f, 1, drift_order, (t[0], t[-1]))
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    r = y - x @ coef
    return float(r @ r)


def _lstsq_last(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Last coefficient of a least-squares fit and its white-noise variance."""
    n, p = x.shape
    norms = np.sqrt(np.einsum("ij,ij->j", x, x))
    q, r = np.linalg.qr(x / norms, mode="reduced")
    coef = scipy.linalg.solve_triangular(r, q.T @ y)
    resid = y - (x / norms) @ coef
    # the covariance's last diagonal entry: the last row of R^-1 (upper triangular) is e_p / r_pp, so no inverse
    # is formed (a triangular solve against the identity cost more than the rest of the fit under threaded BLAS)
    var = float((resid @ resid) / (n - p) / r[-1, -1] ** 2)
    return float(coef[-1] / norms[-1]), var / norms[-1] ** 2


def estimate_frequency(time: Any, signal: Any, *, drift_order: int = 1) -> FrequencyEstimate:
    r"""Estimate the fundamental frequency of a (drive) signal.

    1. Coarse: Hann-windowed, 8x zero-padded FFT of the linearly detrended
       signal (interpolated onto a uniform grid if needed), peak refined by
       parabolic interpolation of the log magnitude.
    2. Bounded Brent minimisation of the residual sum of squares of a
       one-harmonic + polynomial-drift fit over :math:`\pm 1/(2T)` around the
       coarse value (:math:`T` = record duration).
    3. Gauss--Newton polishing with the analytic frequency derivative.

    Accuracy: the estimator is the nonlinear least-squares (maximum
    likelihood for white noise) estimate; for noise-free data it is exact to
    rounding (relative error ~1e-12 on a 20-cycle record), and with noise it
    attains the Cramér--Rao bound
    :math:`\sigma_f \approx \sqrt{6}/(\pi\,\mathrm{SNR}\sqrt{N}\,T)`
    (SNR = amplitude / noise std per sample, :math:`N` samples).  The
    linearised standard error is returned as ``frequency_se``.  Requires a
    record of at least about two cycles for a reliable coarse estimate.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times [s].
    signal : array_like, shape (N,)
        Signal samples (usually the apex height [m]).
    drift_order : int, default 1
        Polynomial drift degree in the refinement fit.

    Returns
    -------
    FrequencyEstimate
    """
    t = _as_signal(time, "time")
    _check_time(t)
    y = _as_signal(signal, "signal")
    _check_signal(y, "signal", t.size)
    d = _check_drift_order(_check_int(drift_order, "drift_order", 0), t.size)
    return _estimate_frequency(t, y, d, "signal")


def _estimate_frequency(t: np.ndarray, y: np.ndarray, d: int, name: str) -> FrequencyEstimate:
    if t.size < 2 * MIN_SAMPLES_PER_CYCLE:
        raise ValueError(f"{name}: too few samples ({t.size}) to estimate a frequency")
    if np.ptp(y) == 0:
        raise ValueError(f"{name} has zero amplitude (constant signal); cannot estimate a frequency")
    f_c = _coarse_frequency(t, y)
    duration = t[-1] - t[0] + _median_dt(t)
    lo = max(f_c - 0.5 / duration, 0.25 * f_c)
    hi = f_c + 0.5 / duration
    opt = scipy.optimize.minimize_scalar(lambda f: _rss_at(t, y, f, d), bounds=(lo, hi),
                                         method="bounded",
                                         options={"xatol": 1e-3 / duration})
    f = float(opt.x)
    # Gauss-Newton polishing; time measured from the record centre.
    tm = 0.5 * (t[0] + t[-1])
    half = 0.5 * (t[-1] - t[0])
    u = t - tm
    span = (float(t[0]), float(t[-1]))
    err = math.nan
    for _ in range(20):
        w = 2 * np.pi * f
        x = design_matrix(u, f, 1, 0, span)[:, 1:]  # cos(w u), -sin(w u)
        poly = np.polynomial.legendre.legvander(scaled_time(t, span), d)
        base = np.hstack([poly, x])
        coef, *_ = np.linalg.lstsq(base, y, rcond=None)
        a, b = coef[d + 1], coef[d + 2]
        deriv = -(u / half) * (a * np.sin(w * u) + b * np.cos(w * u))
        coef_n, var_last = _lstsq_last(np.hstack([base, deriv[:, None]]), y)
        dw = coef_n / half
        err = math.sqrt(var_last) / half / (2 * np.pi)
        f_new = f + dw / (2 * np.pi)
        if not (lo <= f_new <= hi):
            break
        step = abs(f_new - f)
        f = f_new
        if step <= 1e-15 * f:
            break
    return FrequencyEstimate(frequency=float(f), frequency_se=float(err), coarse_frequency=float(f_c),
                             method="fft-peak + parabolic interpolation + nonlinear least squares")


