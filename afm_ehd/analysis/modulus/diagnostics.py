r"""Named warnings of the modulus analysis and the residual tests behind them.

Every case that would otherwise bias :math:`G^*` without a word is either
handled or reported with a subclass of :class:`AnalysisWarning` whose message
gives the figure that triggered it (see ``docs/errors.md``).

Residual spectrum near the drive frequency
------------------------------------------
For residuals :math:`r_i` of a fit over a record of duration :math:`T` [s]
the periodogram at :math:`\nu_k = f + k/T` is
:math:`I_k = |\sum_i r_i e^{-2\pi i \nu_k t_i}|^2 / N`; for white noise of
variance :math:`\sigma^2` its expectation is :math:`\sigma^2` and it is
:math:`\sigma^2\,\chi^2_2/2` distributed.  The estimator of the fundamental
weights the samples with the same rectangular window, so the variance of
:math:`(\mathrm{Re}A_1, \mathrm{Im}A_1)` under coloured noise of power
spectral density :math:`S` is the white formula with :math:`\sigma^2`
replaced by the local level :math:`\bar I = \mathrm{mean}_{2\le|k|\le k_{max}}
I_k` (bins :math:`|k| \le 1` are partly absorbed by the fit; :math:`k_{max}`
keeps the band inside :math:`[2f/3, 4f/3]`).
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.stats

from ..._core.errors import AfmEhdWarning

__all__ = [
    "AnalysisWarning",
    "DriftWarning",
    "HarmonicsWarning",
    "ClippingWarning",
    "FrequencyMismatchWarning",
    "NonstationaryWarning",
    "TransientWarning",
    "PassivityWarning",
]


class AnalysisWarning(AfmEhdWarning):
    """Base class: a recording is analysed, but a cause of bias was found."""


class DriftWarning(AnalysisWarning):
    """A fixed ``drift_order`` is lower than the drift in the data needs."""


class HarmonicsWarning(AnalysisWarning):
    """A fixed ``n_harmonics`` leaves significant harmonics out of the model."""


class ClippingWarning(AnalysisWarning):
    """A signal is flat at its extreme value (detector or ADC saturation)."""


class FrequencyMismatchWarning(AnalysisWarning):
    """The drive's residual has power next to the drive frequency: the given frequency is off."""


class NonstationaryWarning(AnalysisWarning):
    """The force's amplitude or phase changes during the record (force sidebands, drive clean)."""


class TransientWarning(AnalysisWarning):
    """G* of the second half of the record differs from G* of the whole record."""


class PassivityWarning(AnalysisWarning):
    """G'' is negative beyond its noise: the recording says the contact returns energy, which no passive one does.

    Usual causes: the force's sign is flipped (positive must be repulsive), the
    piezo extension was passed as the apex height, or drive and force are
    swapped.
    """


def warn(category: type[AnalysisWarning], message: str) -> None:
    """Issue ``category`` attributed to the user's call (the first frame outside this package)."""
    here = os.path.dirname(os.path.abspath(__file__))
    level, frame = 2, sys._getframe(1)  # stacklevel 2 is the caller of warn()
    while frame is not None and os.path.dirname(os.path.abspath(frame.f_code.co_filename)) == here:
        level += 1
        frame = frame.f_back
    warnings.warn(message, category, stacklevel=level)


#: Two-sided level of the flatness test that chooses white-noise errors.
WHITENESS_ALPHA = 0.01
#: Level of the sideband (frequency mismatch / nonstationarity) test.
SIDEBAND_ALPHA = 1e-3
#: Relative residual level below which a fit counts as noise free (tests skipped).
NOISE_FREE_RTOL = 1e-10
#: G'' below this many standard errors under zero is reported (one-sided p = 1.3e-3 for a true G'' = 0).
PASSIVITY_SIGMAS = 3.0


def band_kmax(cycles: float) -> int:
    """Largest offset :math:`k` of the noise band for a record of ``cycles`` cycles (< 2: none)."""
    if cycles < 4.0:
        return 0
    return int(min(13, max(2, math.floor(cycles / 3.0))))


def block_size(n: int) -> int:
    """Samples summed per block before the offset DFT (power of two, exact for short records)."""
    b = 1
    while b * 2 <= n // 8192 and b < 256:
        b *= 2
    return b


def baseband_blocks(t: np.ndarray, r: np.ndarray, cos1: np.ndarray, msin1: np.ndarray,
                    b: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Block sums of :math:`r_i e^{-i\omega t_i}` (shape (m, n/b)) and the block mean times [s].

    Summing ``b`` samples before applying :math:`e^{-2\pi i k t/T}` changes
    the offset DFT by a phase spread :math:`2\pi k b/N` within a block
    (:func:`block_size` keeps it below 0.03 rad: relative error < 1e-4).
    """
    idx = np.arange(0, t.size, b)
    zr = np.add.reduceat(r * cos1[:, None], idx, axis=0)
    zi = np.add.reduceat(r * msin1[:, None], idx, axis=0)
    cnt = np.diff(np.append(idx, t.size))
    tb = np.add.reduceat(t, idx) / cnt
    return (zr + 1j * zi).T, tb


def offsets_from_blocks(z: np.ndarray, tb: np.ndarray, duration: float, kmax: int,
                        t_ref: float) -> np.ndarray:
    """DFT at ``f + k/T``, ``k = -kmax..kmax``, from :func:`baseband_blocks` output, shape (m, 2 kmax + 1)."""
    k = np.arange(-kmax, kmax + 1)
    e = np.exp(-2j * np.pi * np.outer(tb - t_ref, k) / duration)
    return z @ e


def offsets_dft(t: np.ndarray, r: np.ndarray, f: float, duration: float, kmax: int,
                t_ref: float) -> np.ndarray:
    r"""Sums :math:`\sum_i r_{ij} e^{-2\pi i (f + k/T) t_i}` (up to one phase per signal),
    ``k = -kmax..kmax``; ``r`` has shape (n, m), the result (m, 2 kmax + 1)."""
    phase = 2.0 * np.pi * f * t
    z, tb = baseband_blocks(t, r, np.cos(phase), -np.sin(phase), block_size(t.size))
    return offsets_from_blocks(z, tb, duration, kmax, t_ref)


@dataclass(frozen=True)
class SpectrumTest:
    """Outcome of the residual-spectrum tests of one fit."""

    se_method: str
    scale: float  # factor on the white-noise covariance of the fundamental
    noise_ratio: float
    se_dof: float
    sideband_ratio: float
    sideband_pvalue: float


UNTESTED = SpectrumTest("white_untested", 1.0, math.nan, math.nan, math.nan, math.nan)


def spectrum_test(dft: np.ndarray, n: int, s2: float, dof: int, signal_var: float) -> SpectrumTest:
    """Choose white or local-PSD errors and test the sidebands ``f +- 1/T``.

    Parameters
    ----------
    dft : ndarray of complex, shape (2 kmax + 1,)
        :func:`offsets_dft` of the residual of one signal.
    n : int
        Number of samples.
    s2 : float
        Residual variance RSS/dof [signal units^2].
    dof : int
        Residual degrees of freedom.
    signal_var : float
        Variance of the signal about its mean [signal units^2] (noise-free guard).
    """
    kmax = (dft.size - 1) // 2
    if kmax < 2 or not s2 > NOISE_FREE_RTOL**2 * signal_var:
        return UNTESTED
    power = np.abs(dft) ** 2 / n
    k = np.arange(-kmax, kmax + 1)
    band = power[np.abs(k) >= 2]
    m = band.size
    level = float(band.mean())
    ratio = level / s2
    # I_k / sigma^2 ~ Gamma(1) each -> the mean of m is Gamma(m, 1/m); s2 has
    # many more degrees of freedom, so its own scatter is neglected.
    lo = scipy.stats.gamma.ppf(0.5 * WHITENESS_ALPHA, m, scale=1.0 / m)
    hi = scipy.stats.gamma.isf(0.5 * WHITENESS_ALPHA, m, scale=1.0 / m)
    side = float(power[np.abs(k) == 1].mean())
    side_ratio = side / level if level > 0 else math.inf
    # mean of 2 exponentials over mean of m: F(4, 2m); bins |k| = 1 are partly
    # absorbed by the fit, which only makes the test conservative.
    pval = float(scipy.stats.f.sf(side_ratio, 4, 2 * m))
    # A level below the white one is only trusted with enough bins (few bins
    # are partly absorbed by the fitted drift and harmonics).
    if lo <= ratio <= hi or (ratio < lo and m < 8):
        return SpectrumTest("white", 1.0, ratio, float(dof), side_ratio, pval)
    nu = 2.0 * m
    # nu / (nu - 2): makes E[(error / SE)^2] = 1 for a chi^2_nu noise level.
    inflate = nu / (nu - 2.0) if nu > 2 else 2.0
    return SpectrumTest("local_psd", ratio * inflate, ratio, nu, side_ratio, pval)


def find_plateaus(y: np.ndarray, min_count: int = 3, min_fraction: float = 2e-3) -> np.ndarray:
    """Candidate clipped samples: samples at exactly the extreme values.

    Returns a boolean mask of samples equal (to 1e-12 of the range) to the
    maximum or minimum when at least ``min_count`` such samples and
    ``min_fraction`` of all samples sit there; otherwise all False.  They
    need not be adjacent: a clip level at the peak of the oscillation cuts
    single samples that noise carried past it.  Whether they are clipped is
    decided in :mod:`.clipping`.
    """
    mask = np.zeros(y.size, dtype=bool)
    ptp = float(np.ptp(y))
    if ptp == 0:
        return mask
    tol = 1e-12 * ptp
    for extreme in (y.max(), y.min()):
        at = np.abs(y - extreme) <= tol
        c = int(at.sum())
        if c >= max(min_count, min_fraction * y.size):
            mask |= at
    return mask


def check_passivity(g: complex, cov: np.ndarray) -> None:
    r"""Warn (:class:`PassivityWarning`) when :math:`G''` lies more than 3 standard errors below zero.

    A passive contact dissipates energy over a cycle, :math:`G'' \ge 0`.
    A flipped force sign or a piezo extension passed as the apex height turns
    :math:`G^*` into :math:`-G^*`; swapped drive and force channels turn it
    into :math:`1/G^*`; both make :math:`G''` negative whenever the true one
    is positive, so the message gives both corrections.  :math:`G'` may be
    negative (attractive surface forces, inertia) and is not tested.
    Noise-free records (standard error 0) are held to ``1e-9 |G*|``.

    Parameters
    ----------
    g : complex
        :math:`G^*` [N/m].
    cov : ndarray, shape (2, 2)
        Covariance of :math:`(G', G'')` [(N/m)^2].
    """
    se = math.sqrt(max(float(cov[1, 1]), 0.0))
    if not (g.imag < -PASSIVITY_SIGMAS * se and g.imag < -1e-9 * abs(g)):
        return
    inv = 1.0 / g
    sigmas = (f"{-g.imag / se:.3g} standard errors" if se > 1e-9 * abs(g) else "far more than its rounding error "
              "(noise-free record)")
    warn(PassivityWarning,
         f"G'' = {g.imag:.4g} +- {se:.2g} N/m is negative by {sigmas}: a passive contact dissipates energy "
         f"(G'' >= 0). Most likely the force's sign is flipped (positive force must be repulsive; then "
         f"G* = {_complex(-g)} N/m), the drive is a piezo extension passed as apex height (pass "
         f"drive_coordinate='piezo_extension'; same correction), or drive and force are swapped (then "
         f"G* = {_complex(inv)} N/m)")


def _complex(z: complex) -> str:
    return f"{z.real:.4g} {'-' if z.imag < 0 else '+'} {abs(z.imag):.4g}i"
