r"""Lock-in demodulation: reference multiplication and a whole-cycle boxcar filter."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg

from . import diagnostics as dg
from ._basis import scaled_time
from ._checks import _CYCLE_EPS, _check_int, _max_harmonic, _record_cycles, _resolve_harmonics
from .harmonic_lstsq import DEFAULT_THD_HARMONICS as _DEFAULT_THD_HARMONICS
from .harmonic_lstsq import _thd, fit_signals, prepare_single
from .results import HarmonicFit, _frozen_array


def choose_lockin_model(t: np.ndarray, y: np.ndarray, f: float, d: int | None, n: int | None,
                        n_thd: int, spc: float) -> list[tuple[int, int]]:
    """Drift order and harmonic count per signal: the fixed ones, the rest from a least-squares fit."""
    if d is not None and n is not None:
        return [(d, n)] * y.shape[1]
    _, _, choices = fit_signals(t, y, f, d, n, n_thd, _max_harmonic(spc))
    return [c[:2] for c in choices]


def _cycle_means(t: np.ndarray, y: np.ndarray, f: float, k_whole: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxcar means of ``y`` over exact cycles ``[t0 + k/f, t0 + (k+1)/f]``.

    Trapezoidal integration of the linear interpolant between cycle
    boundaries, so a non-integer number of samples per cycle does not leak
    the oscillation into the means (residual leakage ~ (2 pi / spc)^2 / spc).
    """
    cum = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (y[1:] + y[:-1]))])

    def integral(tau: np.ndarray) -> np.ndarray:  # int_{t0}^{tau} y dt, tau clipped to record
        tau = np.clip(tau, t[0], t[-1])
        j = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 1)
        return cum[j] + 0.5 * (tau - t[j]) * (y[j] + np.interp(tau, t, y))

    b = t[0] + np.arange(k_whole + 1) / f
    ib = integral(b)
    if b[-1] > t[-1]:
        # The last boundary lies up to one sample interval past the record:
        # close the gap with the trapezoid to the periodic extension
        # y(b) ~ y(b - 1/f).
        y_end = float(np.interp(b[-1] - 1.0 / f, t, y))
        ib[-1] = cum[-1] + 0.5 * (b[-1] - t[-1]) * (y[-1] + y_end)
    return np.diff(ib) * f, 0.5 * (b[1:] + b[:-1])


def _window_weights(t: np.ndarray, f: float, k_whole: int) -> np.ndarray:
    """Quadrature weights for the integral over exactly ``[t0, t0 + k_whole/f]``.

    Trapezoidal rule on the linear interpolant of the samples; the window end
    is generally between two samples (non-integer samples per cycle), and if it
    lies past the last sample (by less than one sample interval) the missing
    piece is closed with the periodic extension ``y(b) ~ y(b - 1/f)``.  This
    makes the boxcar filter integrate whole periods, so the harmonics do not
    leak into each other (residual leakage ~ (2 pi n / spc)^2 / spc per cycle
    end instead of ~1/N for a plain sample sum).
    """
    n = t.size
    b = t[0] + k_whole / f
    w = np.zeros(n)
    m = int(np.searchsorted(t, b, side="right") - 1)  # last sample <= b
    dt = np.diff(t[: m + 1])
    w[:m] += 0.5 * dt
    w[1:m + 1] += 0.5 * dt
    gap = b - t[m]
    if gap > 0:
        if m + 1 < n:
            lam = gap / (t[m + 1] - t[m])
            w[m] += 0.5 * gap * (2.0 - lam)
            w[m + 1] += 0.5 * gap * lam
        else:
            back = b - 1.0 / f
            j = int(np.clip(np.searchsorted(t, back, side="right") - 1, 0, n - 2))
            lam = float(np.clip((back - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0))
            w[m] += 0.5 * gap
            w[j] += 0.5 * gap * (1.0 - lam)
            w[j + 1] += 0.5 * gap * lam
    return w


def fit_lockin(t: np.ndarray, y: np.ndarray, f: float, n_harmonics: int, drift_order: int,
                n_thd: int) -> HarmonicFit:
    k_whole = int(math.floor(_record_cycles(t, f) + _CYCLE_EPS))
    w_all = _window_weights(t, f, k_whole)
    sel = w_all > 0
    ts, ys, w = t[sel], y[sel], w_all[sel]
    span = (float(t[0]), float(t[0] + k_whole / f))
    # Drift: one-cycle boxcar averages reject the oscillation; fit a
    # polynomial through the cycle means at the cycle mid times and subtract.
    means, tmeans = _cycle_means(t, y, f, k_whole)
    d = min(drift_order, k_whole - 1)
    drift_coef = np.polynomial.legendre.legfit(scaled_time(tmeans, span), means, d)
    drift = np.polynomial.legendre.legval(scaled_time(ts, span), drift_coef)
    yd = ys - drift
    # Reference multiplication and boxcar averaging over the whole cycles.
    n_all = max(n_harmonics, n_thd)
    phase = 2.0 * np.pi * f * ts
    harm = np.empty(n_all, dtype=complex)
    model = np.zeros_like(ys)
    sandwich = np.empty((n_all, 2, 2))
    for n in range(1, n_all + 1):
        ref = np.vstack([np.cos(n * phase), -np.sin(n * phase)])  # (2, samples)
        # Mixer outputs int y*cos, int y*(-sin) and the 2x2 normalisation
        # (T/2 * identity for exact integration; corrects residual cross-talk).
        mix = ref @ (w * yd)
        gi = np.linalg.inv((ref * w) @ ref.T)
        a, b = gi @ mix
        harm[n - 1] = a + 1j * b
        sandwich[n - 1] = gi @ ((ref * w**2) @ ref.T) @ gi
        model += a * ref[0] + b * ref[1]
    resid = yd - model
    p = d + 1 + 2 * n_all
    dof = ys.size - p
    if dof < 1:
        raise ValueError(f"too few samples ({ys.size}) for lock-in demodulation with {p} parameters")
    s2 = float(resid @ resid) / dof
    nh = n_harmonics
    white = scipy.linalg.block_diag(*(sandwich[:nh] * s2))
    kmax = dg.band_kmax(float(k_whole))
    test = dg.UNTESTED
    if kmax:
        dft = dg.offsets_dft(ts, resid[:, None], f, k_whole / f, kmax, float(t[0]))[0]
        test = dg.spectrum_test(dft, ys.size, s2, dof, float(np.var(ys)))
    cov = white.copy()
    if test.scale != 1.0:
        cov[:2, :2] *= test.scale
        cov[:2, 2:] *= math.sqrt(test.scale)
        cov[2:, :2] *= math.sqrt(test.scale)
    return HarmonicFit(
        frequency=f,
        harmonics=_frozen_array(harm[:nh], complex),
        harmonics_covariance=_frozen_array(cov),
        drift_coefficients=_frozen_array(drift_coef),
        time_span=span,
        offset=float(drift_coef[0]),
        thd=_thd(harm[:n_thd]),
        thd_harmonics=n_thd,
        residual_rms=math.sqrt(float(resid @ resid) / ys.size),
        dof=dof,
        n_samples=int(ys.size),
        cycles=float(k_whole),
        method="lockin",
        drift_order=int(d),
        white_covariance=_frozen_array(white),
        se_method=test.se_method, noise_ratio=test.noise_ratio, se_dof=test.se_dof,
        sideband_ratio=test.sideband_ratio, sideband_pvalue=test.sideband_pvalue,
    )


def demodulate(time: Any, signal: Any, frequency: float, *, n_harmonics: int | None = None,
               drift_order: int | None = None,
               thd_harmonics: int = _DEFAULT_THD_HARMONICS) -> HarmonicFit:
    r"""Lock-in style demodulation of one signal at a known frequency.

    The largest whole number of cycles from the first sample is used.  Drift
    is removed by fitting a polynomial of degree ``drift_order`` through the
    one-cycle boxcar averages (exact for drift up to quadratic).  The
    detrended signal is multiplied by the references :math:`\cos n\omega t`
    and :math:`-\sin n\omega t` and integrated (trapezoidal weights
    :math:`w_i`) over exactly the whole cycles, a boxcar low-pass filter with
    zeros at every harmonic: :math:`(\mathrm{Re}A_n, \mathrm{Im}A_n) =
    M^{-1}\sum_i w_i y_i r_i` with :math:`M = \sum_i w_i r_i r_i^T \approx
    (T/2) I` (the exact :math:`M` removes the residual cos/sin cross-talk).
    The covariance is :math:`s^2 M^{-1}(\sum_i w_i^2 r_i r_i^T)M^{-1}` with
    :math:`s^2` the residual variance (white noise).  A trailing partial
    cycle is not used.  Accuracy for noise-free data: exact to rounding for an
    integer number of samples per cycle; otherwise limited by the
    quadrature (relative errors ~1e-8 for the fundamental, ~1e-3 for weak
    harmonics next to a strong fundamental at ~60 samples per cycle) and by
    non-uniform sampling.  Prefer :func:`fit_harmonics` for accuracy.

    ``drift_order`` and ``n_harmonics`` left to ``None`` are chosen from the
    data as in :func:`fit_harmonics` (by a least-squares fit of the same
    record).  Standard errors follow the same white / local-PSD choice.

    Parameters
    ----------
    time, signal, frequency, n_harmonics, drift_order, thd_harmonics
        As in :func:`fit_harmonics`.

    Returns
    -------
    HarmonicFit
        With ``method == "lockin"``.
    """
    t, y, f, spc, d = prepare_single(time, signal, frequency, drift_order, "signal")
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(_check_int(thd_harmonics, "thd_harmonics", 1), _max_harmonic(spc))
    d, n = choose_lockin_model(t, y[:, None], f, d, n, n_thd, spc)[0]
    return fit_lockin(t, y, f, n, d, n_thd)


