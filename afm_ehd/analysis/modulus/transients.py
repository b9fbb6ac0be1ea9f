r"""Start-up transients (cycle by cycle, and a settling test) and segments of long recordings."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._checks import (_CYCLE_EPS, _check_frequency, _check_nonneg_real, _check_positive_real,
                      _check_sampling, _median_dt, _record_cycles, _resolve_drift_order)
from .frequency import _estimate_frequency
from .recording import get_recording
from .results import TransientAnalysis, _frozen_array

#: chi^2 (2 degrees of freedom) between G* of the samples used and of their
#: second half above which the record counts as not settled (p = 0.01).
SETTLING_CHI2 = 9.21
#: ... and below which the remaining bias estimate is under one standard error.
SETTLED_CHI2 = 1.0


def cycle_moduli(t: np.ndarray, h: np.ndarray, F: np.ndarray, f: float,
                 drift_order: int, trig: tuple | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-cycle least-squares fits, vectorised over cycles with sums per cycle.

    Each whole cycle is fitted with ``[P_0, P_1(tau_k)] + [cos, -sin]`` (or
    without ``P_1`` if ``drift_order == 0``), ``tau_k`` the time scaled to
    the cycle.  Cycles with fewer than ``2 p`` samples (dropouts) are left
    out.  Returns cycle numbers, start times [s], ``G_k`` [N/m] and
    ``sqrt(var G'_k + var G''_k)`` [N/m].
    """
    cyc = (t - t[0]) * f
    k_whole = int(math.floor(_record_cycles(t, f) + _CYCLE_EPS))
    idx = np.floor(cyc + _CYCLE_EPS).astype(int)
    keep = idx < k_whole
    if trig is None:
        phase = 2.0 * np.pi * f * t
        trig = (np.cos(phase), np.sin(phase))
    idx, t, h, F, cyc = idx[keep], t[keep], h[keep], F[keep], cyc[keep]
    d = min(drift_order, 1)
    p = d + 3
    cols = [np.ones_like(t)]
    if d:
        cols.append(2.0 * (cyc - idx) - 1.0)
    cols += [trig[0][keep], -trig[1][keep]]

    counts = np.bincount(idx, minlength=k_whole)
    starts_i = np.concatenate([[0], np.cumsum(counts)[:-1]])
    nonempty = counts > 0

    def per_cycle(w: np.ndarray) -> np.ndarray:
        # idx is sorted: contiguous sums (reduceat) are much cheaper than bincount
        out = np.zeros(k_whole)
        out[nonempty] = np.add.reduceat(w, starts_i[nonempty])
        return out

    gram = np.empty((k_whole, p, p))
    for a in range(p):
        for b in range(a, p):
            gram[:, a, b] = gram[:, b, a] = per_cycle(cols[a] * cols[b])
    xty = np.empty((k_whole, p, 2))
    for a in range(p):
        xty[:, a, 0] = per_cycle(cols[a] * h)
        xty[:, a, 1] = per_cycle(cols[a] * F)
    ok = counts >= 2 * p
    # D2: a dropout cycle is skipped, not an error (also a cycle whose few
    # samples leave the 4x4 system near singular: scaled determinant test).
    dg_ = np.sqrt(np.einsum("kii->ki", gram[ok]))
    ok[ok] = np.linalg.det(gram[ok] / (dg_[:, :, None] * dg_[:, None, :])) > 1e-12
    if not ok.any():
        raise ValueError("time: no whole cycle has enough samples for a cycle-by-cycle fit")
    coef = np.zeros((k_whole, p, 2))
    coef[ok] = np.linalg.solve(gram[ok], xty[ok])
    # Residual sums of squares from the normal equations (y'y - c'X'y): the
    # per-cycle errors are only a noise allowance, rounding does not matter.
    dof = np.maximum(counts - p, 1)
    yty = np.stack([per_cycle(h * h), per_cycle(F * F)], axis=1)  # (K, 2)
    rss = np.maximum(yty - np.einsum("kpj,kpj->kj", coef, xty), 0.0)
    s2h = rss[:, 0] / dof
    s2F = rss[:, 1] / dof
    ginv = np.linalg.inv(gram[ok])
    tr = ginv[:, p - 2, p - 2] + ginv[:, p - 1, p - 1]
    hh = coef[ok, p - 2, 0] + 1j * coef[ok, p - 1, 0]
    ff = coef[ok, p - 2, 1] + 1j * coef[ok, p - 1, 1]
    if np.any(hh == 0):
        k = int(np.flatnonzero(ok)[np.flatnonzero(hh == 0)[0]])
        raise ValueError(f"drive (apex_height) has zero oscillation amplitude in cycle {k}")
    g = -ff / hh
    # |dG/dF|^2 tr(cov F) + |dG/dh|^2 tr(cov h): the real Jacobian of a
    # holomorphic map is |c| times a rotation.
    var = (s2F[ok] + s2h[ok] * np.abs(g) ** 2) * tr / np.abs(hh) ** 2
    numbers = np.flatnonzero(ok)
    return numbers, t[0] + numbers / f, g, np.sqrt(var)


#: Longest start-up transient looked for [cycles] (keeps the search O(K)).
MAX_TRANSIENT_CYCLES = 200


def first_settled(g: np.ndarray, err: np.ndarray, rtol: float, nsig: float) -> tuple[int, complex]:
    """Array index of the first settled cycle and the mean G* from there on.

    Long records: the noise allowance grows so that noise alone rarely
    exceeds it (|dev|/err is about Rayleigh distributed, P(> c) = exp(-c^2)),
    one violation per 1000 later cycles is tolerated (the per-cycle noise
    level is itself estimated from a few samples, so its tail is heavier),
    and only the first :data:`MAX_TRANSIENT_CYCLES` cycles are candidates.
    """
    k_tot = g.size
    if nsig > 0:
        nsig = max(nsig, math.sqrt(math.log(k_tot / 0.01)))
    tail_sum = np.cumsum(g[::-1])[::-1]
    last = min(k_tot, MAX_TRANSIENT_CYCLES)
    for k in range(last):
        ref = tail_sum[k] / (k_tot - k)
        dev = np.abs(g[k:] - ref)
        bad = int(np.count_nonzero(dev > rtol * abs(ref) + nsig * err[k:]))
        if bad <= (k_tot - k) // 1000:
            return k, complex(ref)
    k = last - 1
    return k, complex(tail_sum[k] / (k_tot - k))


def transient(t, h, F, f, drift_order, rtol, nsig, trig=None) -> TransientAnalysis:
    # A start-up transient is looked for in the first MAX_TRANSIENT_CYCLES
    # cycles against the mean of the cycles after them; twice that many
    # cycles are enough for the comparison (the settling test on the final
    # estimate covers the whole record).
    end = int(np.searchsorted(t, t[0] + (2 * MAX_TRANSIENT_CYCLES + 1e-9) / f))
    if end < t.size - 1:
        t, h, F = t[:end + 1], h[:end + 1], F[:end + 1]
        trig = None if trig is None else (trig[0][:end + 1], trig[1][:end + 1])
    numbers, starts, g, err = cycle_moduli(t, h, F, f, drift_order, trig)
    k, ref = first_settled(g, err, rtol, nsig)
    return TransientAnalysis(
        cycle_start_times=_frozen_array(starts), moduli=_frozen_array(g, complex),
        moduli_se=_frozen_array(err), first_settled_cycle=int(numbers[k]), reference=ref,
        rtol=rtol, noise_sigmas=nsig, cycle_numbers=_frozen_array(numbers, int),
    )


def settling_chi2(fit: Callable[[np.ndarray], tuple[complex, np.ndarray]], cyc: np.ndarray,
                  start: float, g_all: complex, cov_all: np.ndarray) -> float:
    r"""Squared Mahalanobis distance between G* from cycles ``>= start`` and from their second half.

    For a stationary record the later half estimates the same G* with
    covariance :math:`C_{late}`; nested least-squares estimates differ with
    covariance :math:`C_{late} - C_{all}`, so the statistic is about
    :math:`\chi^2_2`.  A decaying transient biases the full estimate more than
    the late one.  ``cyc`` is time in cycles from the record start.
    """
    end = float(cyc[-1])
    mid = start + 0.5 * (end - start)
    g_late, cov_late = fit(cyc >= mid)
    return settling_chi2_from(g_late, cov_late, g_all, cov_all)


def settling_chi2_from(g_late: complex, cov_late: np.ndarray, g_all: complex, cov_all: np.ndarray) -> float:
    """:func:`settling_chi2` from the two estimates and their (G', G'') covariances."""
    if abs(g_late - g_all) <= 1e-9 * abs(g_all):  # noise free and settled
        return 0.0
    delta = np.array([(g_late - g_all).real, (g_late - g_all).imag])
    c = cov_late - cov_all
    if not np.all(np.linalg.eigvalsh(c) > 1e-3 * np.trace(cov_late)):
        c = cov_late
    try:
        return float(delta @ np.linalg.solve(c, delta))
    except np.linalg.LinAlgError:
        return math.nan


def detect_transient(time: Any, drive: Any = None, force: Any = None,
                     frequency: float | None = None, *, drift_order: int | None = 1,
                     rtol: float = 1e-2, noise_sigmas: float = 3.0,
                     columns: Mapping[str, str] | None = None) -> TransientAnalysis:
    r"""Cycle-by-cycle :math:`G^*` and the first settled cycle.

    Each whole cycle :math:`k` (from ``time[0] + k/f`` to
    ``time[0] + (k+1)/f``) is fitted separately (fundamental plus a constant,
    or linear drift if ``drift_order >= 1``), giving :math:`G^*_k` and
    :math:`\sigma_k = \sqrt{\mathrm{var}G'_k + \mathrm{var}G''_k}`.  Cycles
    with too few samples (dropouts) are left out (``cycle_numbers`` lists
    the cycles analysed).  The first settled cycle is the smallest :math:`k`
    such that for all :math:`j\ge k`

    .. math:: |G^*_j - \bar G_k| \le r_{tol}\,|\bar G_k| + n_\sigma \sigma_j,

    where :math:`\bar G_k` is the mean of :math:`G^*_j` over :math:`j \ge k`.
    This per-cycle test misses transients smaller than the per-cycle noise;
    :func:`complex_modulus` adds a settling test on the final estimate.
    Records longer than 400 cycles are analysed over their first 400 cycles
    (a start-up transient is looked for in the first 200).

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus`.
    frequency : float, optional
        Drive frequency [Hz]; estimated from the drive if omitted.
    drift_order : int, default 1
        Per-cycle fits use ``min(drift_order, 1)`` (``None`` counts as 1).
    rtol : float, default 1e-2
        Relative tolerance.
    noise_sigmas : float, default 3
        Noise allowance in standard errors.
    columns : mapping, optional
        Column/attribute names, see :func:`complex_modulus`.

    Returns
    -------
    TransientAnalysis
    """
    t, h, F, _ = get_recording(time, drive, force, columns)
    d = _resolve_drift_order(drift_order, t.size)
    d = 1 if d is None else d
    rtol = _check_nonneg_real(rtol, "rtol")
    nsig = _check_nonneg_real(noise_sigmas, "noise_sigmas")
    f = _estimate_frequency(t, h, d, "drive").frequency if frequency is None else _check_frequency(frequency)
    _check_sampling(t, f)
    return transient(t, h, F, f, d, rtol, nsig)


# --------------------------------------------------------------------------
# Segments of long recordings
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """A stationary stretch of oscillation in a long recording.

    Attributes
    ----------
    number : int
        Position among the segments found (0, 1, ...).
    start, stop : int
        Sample slice ``start:stop`` of the (finite) recording.
    t_start, t_stop : float
        Times of the first and last sample [s].
    mean_drive : float
        Mean of the drive over the segment [m].
    drive_amplitude : float
        Median per-cycle drive amplitude [m].
    cycles : float
        Cycles spanned at the segmentation frequency.
    """

    number: int
    start: int
    stop: int
    t_start: float
    t_stop: float
    mean_drive: float
    drive_amplitude: float
    cycles: float


def _segment_frequency(t: np.ndarray, h: np.ndarray) -> float:
    # The derivative whitens steps and slow drift, so the FFT peak is the drive.
    dt = np.diff(t)
    v = np.diff(h) / dt
    return _estimate_frequency(0.5 * (t[1:] + t[:-1]), v, 1, "drive").coarse_frequency


def find_segments(time: Any, drive: Any = None, force: Any = None, frequency: float | None = None, *,
                  min_cycles: float = 3.0, amplitude_tol: float = 0.3, mean_tol: float = 0.5,
                  pause_fraction: float = 0.2, max_gap_cycles: float = 1.0,
                  columns: Mapping[str, str] | None = None, nan_policy: str = "omit") -> list[Segment]:
    r"""Split a long recording into stationary oscillation segments.

    The record is cut into windows of one drive period.  For each window the
    drive's mean :math:`m_k` [m] and amplitude :math:`a_k = \sqrt 2\,\mathrm{std}`
    [m] are taken.  A segment is a run of windows that oscillate
    (:math:`a_k` above ``pause_fraction`` of the 90th-percentile amplitude),
    whose neighbours differ by less than ``mean_tol`` :math:`a_k` in mean and
    by less than a factor ``1 + amplitude_tol`` in amplitude, and that has no
    time gap longer than ``max_gap_cycles`` periods (shorter dropouts stay
    inside).  Runs shorter than ``min_cycles`` are dropped; a window holding a
    gap step looks like neither neighbour and is dropped with them.

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus` (``force`` is only checked).
    frequency : float, optional
        Drive frequency [Hz]; estimated from the drive's derivative if omitted.
    min_cycles : float, default 3
        Shortest segment kept [cycles].
    amplitude_tol, mean_tol, pause_fraction, max_gap_cycles : float
        Thresholds described above (dimensionless).
    columns : mapping, optional
        Column names, see :func:`complex_modulus`.
    nan_policy : {"omit", "raise"}, default "omit"
        Non-finite samples (dropouts written as NaN) are left out by default.

    Returns
    -------
    list of Segment
        In time order; sample indices refer to the recording after
        non-finite samples were omitted.
    """
    t, h, _F, _ = get_recording(time, drive, force, columns, nan_policy=nan_policy)
    for name, v in (("min_cycles", min_cycles), ("amplitude_tol", amplitude_tol), ("mean_tol", mean_tol),
                    ("pause_fraction", pause_fraction), ("max_gap_cycles", max_gap_cycles)):
        _check_positive_real(v, name, "dimensionless")
    f = _segment_frequency(t, h) if frequency is None else _check_frequency(frequency)
    _check_sampling(t, f)
    win = np.floor((t - t[0]) * f + _CYCLE_EPS).astype(int)
    nwin = int(win[-1]) + 1
    cnt = np.bincount(win, minlength=nwin)
    s1 = np.bincount(win, weights=h, minlength=nwin)
    s2 = np.bincount(win, weights=h * h, minlength=nwin)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(cnt > 0, s1 / np.maximum(cnt, 1), 0.0)
        var = np.maximum(np.where(cnt > 0, s2 / np.maximum(cnt, 1) - mean**2, 0.0), 0.0)
    amp = np.sqrt(2.0 * var)
    spc = 1.0 / (f * _median_dt(t))
    filled = cnt >= 0.5 * spc
    if not filled.any():
        return []
    ref = float(np.percentile(amp[filled], 90))
    osc = filled & (amp > pause_fraction * ref)
    # a gap longer than max_gap_cycles between samples breaks the run
    gaps = np.flatnonzero(np.diff(t) * f > max_gap_cycles)
    gap_break = np.zeros(nwin, dtype=bool)
    gap_break[np.unique(win[gaps + 1])] = True
    brk = np.ones(nwin, dtype=bool)  # brk[k]: window k does not continue window k-1
    a0, a1 = amp[:-1], amp[1:]
    ratio = np.maximum(a0, a1) / np.maximum(np.minimum(a0, a1), np.finfo(float).tiny)
    same = (np.abs(mean[1:] - mean[:-1]) < mean_tol * np.minimum(a0, a1)) & (ratio < 1.0 + amplitude_tol)
    brk[1:] = ~(same & osc[1:] & osc[:-1]) | gap_break[1:]
    segments = []
    k = 0
    while k < nwin:
        if not osc[k]:
            k += 1
            continue
        j = k + 1
        while j < nwin and not brk[j]:
            j += 1
        if j - k >= min_cycles:
            a = int(np.searchsorted(win, k, side="left"))
            b = int(np.searchsorted(win, j, side="left"))
            segments.append(Segment(
                number=len(segments), start=a, stop=b, t_start=float(t[a]), t_stop=float(t[b - 1]),
                mean_drive=float(h[a:b].mean()), drive_amplitude=float(np.median(amp[k:j])),
                cycles=float((t[b - 1] - t[a]) * f + 1.0 / spc)))
        k = j
    return segments

