r"""Harmonic least squares: one factorisation for drive and force, model chosen from the data.

Model of each signal: :math:`y(t) = \sum_{k=0}^{d} c_k P_k(\tau) +
\sum_{n=1}^{N}\mathrm{Re}(A_n e^{i 2\pi n f t})` (see :mod:`._basis`).

Cost.  The columns are generated block by block (:data:`._basis.CHUNK`
samples) and only the normal equations :math:`X^TX`, :math:`X^TY` of the
largest candidate model are kept, for all signals at once (drive and force
share :math:`X`).  Every candidate sub-model is then a small solve.  A
second pass forms the residuals of the chosen models, refines the
coefficients once against them (so the result matches a QR solve to
rounding) and takes their spectrum near the drive frequency.  Memory stays a
few MB beyond the inputs, time is two passes over the data.

Model choice.  ``drift_order`` and ``n_harmonics`` left to ``None`` are
chosen by the Bayesian information criterion
:math:`N\ln(\mathrm{RSS}/N) + p\ln N` over ``0..d_max`` and ``1..n_max``.
RSS below :math:`10^{-13}` of the signal's variance (above the rounding of the
normal equations) is floored so that a
noise-free record picks the smallest exact model.
"""

from __future__ import annotations

import contextlib
import functools
import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import ThreadpoolController

from . import diagnostics as dg
from ._basis import CHUNK, column_index, design_matrix
from typing import Any

from ._checks import (_as_signal, _check_frequency, _check_int, _check_sampling, _check_signal,
                      _check_time, _max_harmonic, _record_cycles, _resolve_drift_order,
                      _resolve_harmonics)
from .results import HarmonicFit, _frozen_array

#: Largest drift order and harmonic count tried when they are chosen from the data.
AUTO_DRIFT_MAX = 5
AUTO_HARMONICS_MAX = 5
_RSS_FLOOR = 1e-13  # above the ~1e-15 rounding of y'y - z'z
DEFAULT_THD_HARMONICS = 5


@dataclass
class Normal:
    """Normal equations of the full candidate model, for ``m`` signals."""

    gram: np.ndarray      # (p, p)
    xty: np.ndarray       # (p, m), signals centred on ``mean``
    yty: np.ndarray       # (m,)
    mean: np.ndarray      # (m,)
    n: int
    d_max: int
    n_max: int
    span: tuple[float, float]
    frequency: float
    late: "Normal | None" = None  # normal equations of the later samples (settling test)


@functools.lru_cache(maxsize=1)
def _controller() -> ThreadpoolController:
    # Building a controller scans the loaded libraries (~50 ms): once per process.
    return ThreadpoolController()


@contextlib.contextmanager
def _single_thread(n: int):
    """BLAS limited to one thread for long records, restored afterwards."""
    if n <= 100_000:
        yield
        return
    libs = _controller().select(user_api="blas").lib_controllers
    old = [c.num_threads for c in libs]
    for c in libs:
        c.set_num_threads(1)
    try:
        yield
    finally:
        for c, k in zip(libs, old):
            c.set_num_threads(k)


def accumulate(t: np.ndarray, y: np.ndarray, f: float, d_max: int, n_max: int,
               span: tuple[float, float], trig: tuple | None = None,
               split: int | None = None) -> tuple[Normal, Normal | None]:
    """Normal equations for ``y`` of shape (n, m) at frequency ``f`` [Hz].

    With ``split``, also those of samples ``split:`` alone (the settling test
    compares the two without another pass).  Both are centred on the mean of
    all samples, so they add.
    """
    mean = y.mean(axis=0)
    p = d_max + 1 + 2 * n_max
    parts = []
    for lo, hi in ((0, split), (split, t.size)) if split else ((0, t.size),):
        gram = np.zeros((p, p))
        xty = np.zeros((p, y.shape[1]))
        yty = np.zeros(y.shape[1])
        for a in range(lo, hi, CHUNK):
            e = min(a + CHUNK, hi)
            tr = None if trig is None else (trig[0][a:e], trig[1][a:e])
            x = design_matrix(t[a:e], f, n_max, d_max, span, tr)
            yc = y[a:e] - mean
            gram += x.T @ x
            xty += x.T @ yc
            yty += np.einsum("ij,ij->j", yc, yc)
        parts.append(Normal(gram, xty, yty, mean, hi - lo, d_max, n_max, span, f))
    if len(parts) == 1:
        return parts[0], None
    early, late = parts
    full = Normal(early.gram + late.gram, early.xty + late.xty, early.yty + late.yty, mean, t.size,
                  d_max, n_max, span, f)
    return full, late


def _factor(gram: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cholesky factor L of the equilibrated sub-Gram matrix, L^-1 and the column scaling.

    Small dense matrices: numpy's LAPACK calls only (scipy's wrappers cost
    ~0.2 ms each on a loaded machine, far more than the arithmetic).
    """
    g = gram[np.ix_(cols, cols)]
    norms = np.sqrt(np.diag(g))
    if not (norms > 0).all():
        raise ValueError("design matrix has an all-zero column; reduce n_harmonics")
    gs = g / np.outer(norms, norms)
    try:
        c = np.linalg.cholesky(gs)
    except np.linalg.LinAlgError:
        c = None
    if c is None or np.diag(c).min() <= 1e-7:
        raise ValueError(
            "design matrix is rank deficient (harmonic at the Nyquist frequency or too short "
            "a record for the drift order); reduce n_harmonics or drift_order"
        )
    return c, np.linalg.solve(c, np.eye(cols.size)), norms


def solve(nrm: Normal, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (p_sub, m) of a sub-model, RSS per signal (Gram formula), and (X^TX)^-1."""
    _, linv, norms = _factor(nrm.gram, cols)
    z = linv @ (nrm.xty[cols] / norms[:, None])
    coef = (linv.T @ z) / norms[:, None]
    rss = np.maximum(nrm.yty - np.einsum("ij,ij->j", z, z), 0.0)
    ginv = (linv.T @ linv) / np.outer(norms, norms)
    return coef, rss, ginv


def select(nrm: Normal, j: int, drift_order: int | None, n_harmonics: int | None,
           d_cap: int, n_cap: int) -> tuple[int, int]:
    """(drift order, harmonic count) for signal ``j``: the fixed ones, the rest by BIC."""
    ds = [drift_order] if drift_order is not None else range(min(d_cap, nrm.d_max) + 1)
    ns = [n_harmonics] if n_harmonics is not None else range(1, min(n_cap, nrm.n_max) + 1)
    floor = _RSS_FLOOR * max(nrm.yty[j], np.finfo(float).tiny)
    best, choice = math.inf, None
    for d in ds:
        # Harmonics are nested for a fixed drift order: one Cholesky factor of
        # the largest model gives every RSS as y'y minus a prefix sum of z^2.
        n_top = max(ns)
        while n_top >= min(ns):
            cols = column_index(d, n_top, nrm.d_max)
            try:
                if cols.size >= nrm.n:
                    raise ValueError
                _, linv, norms = _factor(nrm.gram, cols)
                break
            except ValueError:
                n_top -= 1
        else:
            continue
        z = linv @ (nrm.xty[cols, j] / norms)
        prefix = np.cumsum(z * z)
        for nh in ns:
            if nh > n_top:
                continue
            p = d + 1 + 2 * nh
            rss = max(nrm.yty[j] - prefix[p - 1], 0.0)
            bic = nrm.n * math.log(max(rss, floor) / nrm.n) + p * math.log(nrm.n)
            if choice is None or bic < best - 1e-9 * abs(best):
                best, choice = bic, (d, nh)
    if choice is None:
        raise ValueError(
            f"too few samples ({nrm.n}) for the fit parameters; reduce n_harmonics or drift_order "
            "or supply a longer record"
        )
    return choice


@dataclass
class Pass2:
    coef: list            # refined coefficients per signal (full length p)
    rss: np.ndarray       # (m,)
    dft: np.ndarray       # (m, 2 kmax + 1)


def residual_pass(t: np.ndarray, y: np.ndarray, nrm: Normal, coefs: list, kmax: int,
                  duration: float, trig: tuple | None = None) -> Pass2:
    """Residuals of the chosen models: RSS, one refinement step, spectrum near ``f``."""
    m = y.shape[1]
    p = nrm.gram.shape[0]
    cfull = np.zeros((p, m))
    for j, (cols, c) in enumerate(coefs):
        cfull[cols, j] = c
    xtr = np.zeros((p, m))
    rss = np.zeros(m)
    b = dg.block_size(t.size)
    chunk = max(b, CHUNK - CHUNK % b)
    zs, tbs = [], []
    c1 = nrm.d_max + 1
    for a in range(0, t.size, chunk):
        tc = t[a:a + chunk]
        tr = None if trig is None else (trig[0][a:a + chunk], trig[1][a:a + chunk])
        x = design_matrix(tc, nrm.frequency, nrm.n_max, nrm.d_max, nrm.span, tr)
        r = (y[a:a + chunk] - nrm.mean) - x @ cfull
        xtr += x.T @ r
        rss += np.einsum("ij,ij->j", r, r)
        if kmax:
            # the fundamental's columns are cos(wt) and -sin(wt): r e^{-iwt} for free
            z, tb = dg.baseband_blocks(tc, r, x[:, c1], x[:, c1 + 1], b)
            zs.append(z)
            tbs.append(tb)
    dft = (dg.offsets_from_blocks(np.hstack(zs), np.concatenate(tbs), duration, kmax, nrm.span[0])
           if kmax else np.zeros((m, 1), dtype=complex))
    out = []
    for j, (cols, c) in enumerate(coefs):
        _, linv, norms = _factor(nrm.gram, cols)
        delta = (linv.T @ (linv @ (xtr[cols, j] / norms))) / norms
        # The correction removes the rounding of the normal equations; the
        # residual shrinks by delta^T g (second order, tiny).
        rss[j] = max(rss[j] - float(delta @ xtr[cols, j]), 0.0)
        out.append(c + delta)
    return Pass2(out, rss, dft)


def _thd(harmonics: np.ndarray) -> float:
    if harmonics.size < 2:
        return math.nan
    a1 = abs(harmonics[0])
    if a1 == 0:
        return math.inf
    return float(np.sqrt(np.sum(np.abs(harmonics[1:]) ** 2)) / a1)


def harmonics_of(coef: np.ndarray, d: int) -> np.ndarray:
    return coef[d + 1::2] + 1j * coef[d + 2::2]


def build_fit(nrm: Normal, j: int, d: int, nh: int, coef: np.ndarray, rss: float, ginv: np.ndarray,
              test: dg.SpectrumTest, n_thd: int, cycles: float) -> HarmonicFit:
    """Assemble the :class:`HarmonicFit` of signal ``j``."""
    p = d + 1 + 2 * nh
    dof = nrm.n - p
    s2 = rss / dof
    white = s2 * ginv[d + 1:, d + 1:]
    cov = white.copy()
    if test.scale != 1.0:
        # The local noise level applies to the fundamental's block and its
        # cross terms; higher harmonics keep the white-noise level.
        sc = np.ones(2 * nh)
        sc[:2] = math.sqrt(test.scale)
        cov = white * np.outer(sc, sc)
    harm = harmonics_of(coef, d)
    if n_thd > nh:
        cols = column_index(d, n_thd, nrm.d_max)
        try:
            aux, _, _ = solve(nrm, cols)
            thd = _thd(harmonics_of(aux[:, j], d))
        except ValueError:
            thd = _thd(harm)
    else:
        thd = _thd(harm[:n_thd])
    drift = coef[:d + 1].copy()
    drift[0] += nrm.mean[j]
    return HarmonicFit(
        frequency=nrm.frequency, harmonics=_frozen_array(harm, complex),
        harmonics_covariance=_frozen_array(0.5 * (cov + cov.T)),
        drift_coefficients=_frozen_array(drift), time_span=nrm.span, offset=float(drift[0]),
        thd=thd, thd_harmonics=n_thd, residual_rms=math.sqrt(rss / nrm.n), dof=int(dof),
        n_samples=int(nrm.n), cycles=cycles, method="least_squares",
        drift_order=int(d), white_covariance=_frozen_array(0.5 * (white + white.T)),
        se_method=test.se_method, noise_ratio=test.noise_ratio, se_dof=test.se_dof,
        sideband_ratio=test.sideband_ratio, sideband_pvalue=test.sideband_pvalue,
    )


def candidate_limits(cycles: float, max_harm: int, drift_order: int | None,
                     n_harmonics: int | None, n_thd: int) -> tuple[int, int, int, int]:
    """(d_max, n_max) of the accumulated model and (d_cap, n_cap) of the search."""
    d_cap = min(AUTO_DRIFT_MAX, max(1, int(math.floor(cycles + 1e-9))))
    n_cap = min(AUTO_HARMONICS_MAX, max_harm)
    d_max = max(d_cap, drift_order or 0)
    n_max = max(n_cap, n_harmonics or 0, n_thd)
    return d_max, n_max, d_cap, n_cap


def fit_signals(t: np.ndarray, y: np.ndarray, f: float, drift_order: int | None,
                n_harmonics: int | None, n_thd: int, max_harm: int,
                fixed: list | None = None, trig: tuple | None = None,
                split: int | None = None) -> tuple[list[HarmonicFit], Normal, list]:
    """Fit every column of ``y`` (shape (n, m)); returns fits, the normal equations, choices.

    ``fixed`` (list of ``(d, nh)`` per signal) skips the model choice.  Each
    signal gets its own model; the choices are also returned as
    ``[(d, nh, d_best, nh_best), ...]`` with the BIC choice for comparison
    when the user fixed one of them.
    """
    span = (float(t[0]), float(t[-1]))
    cycles = _record_cycles(t, f)
    d_max, n_max, d_cap, n_cap = candidate_limits(cycles, max_harm, drift_order, n_harmonics, n_thd)
    if fixed is not None:
        d_max = max(d_max, *(c[0] for c in fixed))
        n_max = max(n_max, *(c[1] for c in fixed))
    # Short records: shrink the candidate set, never below the requested model.
    while d_max + 2 + 2 * n_max > t.size and d_max > max(drift_order or 0, 0):
        d_max -= 1
    while d_max + 2 + 2 * n_max > t.size and n_max > max(n_harmonics or 1, 1):
        n_max -= 1
    d_cap, n_cap = min(d_cap, d_max), min(n_cap, n_max)
    n_thd = min(n_thd, n_max)
    # n_max >= 1 always: the fundamental's columns are there for the spectrum.
    # Many small BLAS calls: threads only add synchronisation (2x slower on a
    # loaded machine), so long records run them single threaded.
    with _single_thread(t.size):
        nrm, late = accumulate(t, y, f, d_max, n_max, span, trig, split)
    nrm.late = late
    choices, coefs, ginvs = [], [], []
    for j in range(y.shape[1]):
        if fixed is not None:
            d, nh = fixed[j]
            best = (d, nh)
        else:
            d, nh = select(nrm, j, drift_order, n_harmonics, d_cap, n_cap)
            best = (d, nh)
            if drift_order is not None or n_harmonics is not None:
                best = select(nrm, j, None, None, max(d_cap, d), max(n_cap, nh))
        cols = column_index(d, nh, nrm.d_max)
        if cols.size >= t.size:
            raise ValueError(
                f"too few samples ({t.size}) for {cols.size} fit parameters; reduce n_harmonics or "
                "drift_order or supply a longer record"
            )
        coef, _, ginv = solve(nrm, cols)
        choices.append((d, nh) + best)
        coefs.append((cols, coef[:, j]))
        ginvs.append(ginv)
    kmax = dg.band_kmax(cycles)
    duration = cycles / f
    with _single_thread(t.size):
        p2 = residual_pass(t, y, nrm, coefs, kmax, duration, trig)
    fits = []
    for j in range(y.shape[1]):
        d, nh = choices[j][:2]
        p = d + 1 + 2 * nh
        s2 = p2.rss[j] / (t.size - p)
        var = nrm.yty[j] / t.size
        test = dg.spectrum_test(p2.dft[j], t.size, s2, t.size - p, var) if kmax else dg.UNTESTED
        fits.append(build_fit(nrm, j, d, nh, p2.coef[j], float(p2.rss[j]), ginvs[j], test, n_thd, cycles))
    return fits, nrm, choices


def prepare_single(time: Any, signal: Any, frequency: Any, drift_order: Any,
                   signal_name: str) -> tuple[np.ndarray, np.ndarray, float, float, int | None]:
    """Validated ``(t, y, f, samples per cycle, drift order or None)``."""
    t = _as_signal(time, "time")
    _check_time(t)
    y = _as_signal(signal, signal_name)
    _check_signal(y, signal_name, t.size)
    f = _check_frequency(frequency)
    spc, _ = _check_sampling(t, f)
    d = _resolve_drift_order(drift_order, t.size)
    return t, y, f, spc, d


def compare_models(nrm: Normal, j: int, d: int, nh: int, d_alt: int, nh_alt: int,
                   cov: np.ndarray) -> tuple[complex, float]:
    """Change of the fundamental between two sub-models and its chi^2 under ``cov`` (2x2)."""
    a = harmonics_of(solve(nrm, column_index(d, nh, nrm.d_max))[0][:, j], d)[0]
    b = harmonics_of(solve(nrm, column_index(d_alt, nh_alt, nrm.d_max))[0][:, j], d_alt)[0]
    delta = np.array([(b - a).real, (b - a).imag])
    try:
        chi2 = float(delta @ np.linalg.solve(cov, delta))
    except np.linalg.LinAlgError:
        chi2 = math.inf
    return complex(b - a), chi2


def warn_model(choice: tuple, chi2: float, figure: str) -> None:
    """DriftWarning / HarmonicsWarning when the data need a larger model than the one fixed."""
    d, nh, d_best, nh_best = choice
    if not chi2 > MODEL_CHI2:
        return
    if d_best > d:
        dg.warn(dg.DriftWarning,
                f"drift_order = {d} is too low for this record: the information criterion "
                f"chooses {d_best}, which changes {figure} by {math.sqrt(chi2):.3g} standard errors; "
                "leave drift_order=None to choose it from the data")
    if nh_best > nh:
        dg.warn(dg.HarmonicsWarning,
                f"n_harmonics = {nh} leaves harmonics {nh + 1}..{nh_best} out although the data show "
                f"them; fitting them changes {figure} by {math.sqrt(chi2):.3g} standard errors; "
                "leave n_harmonics=None to choose it from the data")


#: chi^2 (2 degrees of freedom) of the change of the estimate that, together
#: with the information criterion preferring the larger model, triggers a
#: warning (a 2-standard-error change).
MODEL_CHI2 = 4.0


def fit_harmonics(time: Any, signal: Any, frequency: float, *, n_harmonics: int | None = None,
                  drift_order: int | None = None,
                  thd_harmonics: int = DEFAULT_THD_HARMONICS) -> HarmonicFit:
    r"""Least-squares harmonic fit of one signal at a known frequency.

    Model: :math:`y(t) = \sum_{k=0}^{d} c_k P_k(\tau) +
    \sum_{n=1}^{N}\mathrm{Re}(A_n e^{i 2\pi n f t})`, with :math:`P_k` the
    Legendre polynomials and :math:`\tau\in[-1,1]` the scaled time (keeps the
    design matrix well conditioned for any time offset or drift order).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times [s]; finite and strictly increasing (need not be uniform).
    signal : array_like, shape (N,)
        Signal samples [any unit, e.g. m or N].
    frequency : float
        Fundamental frequency [Hz], > 0.
    n_harmonics : int, optional
        Number of harmonics (including the fundamental) in the model.  Default
        ``None``: chosen from the data (BIC over ``1..5``, below Nyquist).
        Fitting the harmonics that are present keeps the fundamental
        unbiased for a non-integer number of cycles.
    drift_order : int, optional
        Degree of the polynomial drift (0 = constant offset only).  Default
        ``None``: chosen from the data (BIC over ``0..min(5, cycles)``).
    thd_harmonics : int, default 5
        Highest harmonic included in the THD (clipped below Nyquist).  If it
        exceeds the model's harmonics, the THD comes from a fit with more
        harmonics; the fundamental always comes from the chosen model.

    Returns
    -------
    HarmonicFit
        Complex amplitudes with covariance :math:`s^2 (X^TX)^{-1}`
        (:math:`s^2 = \mathrm{RSS}/(N - p)`) when the residual spectrum near
        the fundamental is flat, otherwise with the fundamental's block scaled
        to the local residual power spectral density (``se_method``).

    Warns
    -----
    DriftWarning, HarmonicsWarning
        When a fixed ``drift_order`` / ``n_harmonics`` is smaller than the data
        need (BIC) and the fundamental moves by more than 2 standard errors.

    Raises
    ------
    ValueError, TypeError
        On invalid input (see ``docs/errors.md``).
    """
    t, y, f, spc, d = prepare_single(time, signal, frequency, drift_order, "signal")
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(_check_int(thd_harmonics, "thd_harmonics", 1), _max_harmonic(spc))
    fits, nrm, choices = fit_signals(t, y[:, None], f, d, n, n_thd, _max_harmonic(spc))
    c = choices[0]
    if c[2] > c[0] or c[3] > c[1]:
        _, chi2 = compare_models(nrm, 0, c[0], c[1], max(c[0], c[2]), max(c[1], c[3]),
                                 fits[0].fundamental_covariance)
        warn_model(c, chi2, "the fundamental")
    return fits[0]
