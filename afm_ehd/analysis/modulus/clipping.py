"""Clipping step of :func:`complex_modulus`: samples where a signal saturated, found, excluded and reported.

A saturated detector or ADC holds a signal at exactly one value while the
true signal passes beyond it: runs of equal samples at the signal's maximum
or minimum (:func:`~.diagnostics.find_plateaus`).  In a noisy
continuous-valued signal such runs are clipping; in a quantised one they
are clipping when the oscillation fitted to the other samples passes beyond
them by more than half a quantisation step, beyond the scatter
(:func:`_is_clipped`).  Samples within :data:`CENSOR_SIGMAS` residual RMS of
a clip level are excluded with the clipped ones (censoring bias).

This holds at any clipped fraction: the fit of the samples left needs no
uniform sampling, only enough of them.  Measured over 150 seeded records
each (20 cycles, 41.3 or 100 samples per cycle, signal-to-noise 100), the
error of G* stays within the 95 % ellipse of its covariance for 91-96 % of
the records from a clip level at the peak (3.7 % of samples clipped) to 80 %
clipped -- the unclipped record gives 93-95 %; before, clipping at the peak
gave 83 %, at 12 % clipped 0 %, and from 50 % on no warning at all.  When
fewer than :data:`~._checks.MIN_SAMPLES_PER_CYCLE` samples per cycle are
left, G* cannot be measured: with ``clipping="exclude"`` that record is
refused (``ValueError``); with ``"keep"`` it is analysed with a
:class:`ClippingWarning` saying G* is biased.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.special

from . import diagnostics as dg
from ._checks import MIN_SAMPLES_PER_CYCLE

#: Samples whose fitted value lies within this many residual RMS of a clip level are left out with the
#: clipped ones: noise carried their neighbours past the level, so those kept are biased towards the mean.
CENSOR_SIGMAS = 3.0
#: Fewest samples per cycle off the plateaus with which they are tested against a fit of the others.
TEST_SAMPLES_PER_CYCLE = MIN_SAMPLES_PER_CYCLE / 2
#: A quantised plateau is clipping when the fit and the noise put more samples than this beyond it.
EXCEEDANCES = 10.0


@dataclass(frozen=True, eq=False)
class Clipping:
    """Outcome of the clipping test of one record.

    Attributes
    ----------
    drop : ndarray of bool
        Samples to exclude: those at a clip level and those within
        :data:`CENSOR_SIGMAS` residual RMS of it.
    plateau : ndarray of bool
        Samples at a clip level.
    notes : tuple of str
        One description per clipped signal (empty: none clipped).
    left_per_cycle : float
        Samples per cycle left when ``drop`` is excluded.
    testable : bool
        False when too few samples were left to fit (``drop`` then holds
        every sample at a plateau, untested).
    """

    drop: np.ndarray
    plateau: np.ndarray
    notes: tuple[str, ...]
    left_per_cycle: float
    testable: bool = True

    @property
    def fraction(self) -> float:
        """Fraction of the samples to exclude."""
        return float(self.drop.mean())


def _plateau_note(name: str, y: np.ndarray, m: np.ndarray, unit: str) -> str:
    levels = " and ".join(f"{v:.4g}" for v in sorted({float(y[m].max()), float(y[m].min())}))
    return f"{name} is flat at {levels} {unit} on {100 * m.mean():.3g} % of the samples"


def find_clipped(t: np.ndarray, h: np.ndarray, F: np.ndarray, cycles: float,
                 fitter_factory: Callable) -> Clipping:
    """Samples to drop as clipped, and a description per clipped signal.

    Parameters
    ----------
    t, h, F : ndarray
        Time [s], drive [m] and force [N].
    cycles : float
        Drive cycles the record spans.
    fitter_factory : callable
        Returns a fitter of both signals; called with a mask it returns the
        two :class:`HarmonicFit` of the masked samples.

    Returns
    -------
    Clipping
    """
    cand = {"drive": dg.find_plateaus(h), "force": dg.find_plateaus(F)}
    none = np.zeros(t.size, dtype=bool)
    if not any(m.any() for m in cand.values()):
        return Clipping(none, none, (), t.size / cycles)
    anyc = cand["drive"] | cand["force"]
    left = float((~anyc).sum()) / cycles
    fits = None
    if left >= TEST_SAMPLES_PER_CYCLE:
        try:
            fits = fitter_factory()(~anyc)
        except (ValueError, np.linalg.LinAlgError):
            fits = None
    if fits is None:
        # Too few samples off the plateaus to fit the oscillation: a signal that
        # sits at its extremes on that many samples is saturated (or has a
        # handful of levels), and G* cannot be measured from it either way.
        notes = tuple(_plateau_note(name, y, m, unit) for (name, m), y, unit
                      in zip(cand.items(), (h, F), ("m", "N")) if m.any())
        return Clipping(anyc, anyc, notes, left, testable=False)
    drop, plateau = none.copy(), none.copy()
    notes = []
    for fit, (name, m), y, unit in zip(fits, cand.items(), (h, F), ("m", "N")):
        if not m.any():
            continue
        model = fit.evaluate(t[m])
        level = y[m]
        top = level >= np.median(y)
        # A clipped signal's model overshoots the plateau it was cut at.
        over = np.where(top, model - level, level - model)
        model_all = fit.evaluate(t)
        if _is_clipped(over, model_all, y, m, fit.residual_rms):
            near = _censored(model_all, y, m, CENSOR_SIGMAS * fit.residual_rms)
            drop |= m | near
            plateau |= m
            beyond = float(over.mean())
            notes.append(_plateau_note(name, y, m, unit)
                         + (f" while the fitted oscillation passes {beyond:.3g} {unit} beyond" if beyond > 0
                            else " (the noise is cut there)")
                         + (f" ({100 * (near & ~m).mean():.3g} % more lie within {CENSOR_SIGMAS:g} residual RMS of "
                            "the clip level)" if (near & ~m).any() else ""))
    return Clipping(drop, plateau, tuple(notes), float((~drop).sum()) / cycles)


def _is_clipped(over: np.ndarray, model: np.ndarray, y: np.ndarray, plateau: np.ndarray, rms: float) -> bool:
    """Whether the plateaus ``plateau`` of signal ``y`` are clipping rather than quantisation.

    Parameters
    ----------
    over : ndarray
        Overshoot of the fitted oscillation beyond the plateau level at each
        plateau sample [signal units] (positive: beyond).
    model : ndarray
        The fitted oscillation at every sample [signal units].
    y : ndarray
        The signal.
    plateau : ndarray of bool
        Its samples at the extreme levels.
    rms : float
        Residual RMS of the fit [signal units].

    Notes
    -----
    A noisy continuous-valued signal has no two equal samples unless
    something held it there: its plateaus are clipping even when only the
    noise was cut (a clip level at the peak of the oscillation).  In a
    quantised signal (values on a grid of step ``q``, :func:`_quantum`) the
    samples at the extreme level were within half a step of it before
    rounding, so the fitted oscillation passes beyond it by at
    most ``q/2`` on average, give or take the scatter of that mean (3
    residual RMS over the square root of the number of separate runs at the
    plateau: the samples of one run share their noise under coloured noise).
    ``1e-9`` of the range covers rounding in noise-free records.  Whether a
    signal is quantised, and its step, are judged near its extremes too:
    values rounded to significant digits have no common step over their
    whole range but a coarse one at the peaks.  When the
    noise exceeds the step, the fitted oscillation is biased towards the
    mean by the censored samples it was fitted to, and its overshoot can
    stay small; then the number of samples that the fit and the noise put
    beyond the extreme level (:func:`_expected_beyond`), none of which the
    record holds, decides.
    """
    floor = 1e-9 * float(np.ptp(y))
    off, lo, hi = y[~plateau], float(y.min()), float(y.max())
    q = _quantum(off)
    if not math.isfinite(q):
        return False
    # The step near the extremes, where the plateaus are: values rounded to significant digits have coarser
    # steps there, and over their whole range no common step (they would pass for continuous-valued).
    q_near = _quantum(off[(off > hi - 0.25 * (hi - lo)) | (off < lo + 0.25 * (hi - lo))])
    if math.isfinite(q_near):
        q = max(q, q_near)
    if q == 0.0 and rms > floor:
        return True
    runs = int(np.count_nonzero(np.diff(plateau.astype(np.int8)) == 1) + plateau[0])
    if float(over.mean()) > 0.5 * q + 3.0 * rms / np.sqrt(max(runs, 1)) + floor:
        return True
    return _expected_beyond(model, y, plateau, rms, q) > EXCEEDANCES


def _expected_beyond(model: np.ndarray, y: np.ndarray, plateau: np.ndarray, rms: float, q: float) -> float:
    """Expected number of samples above the top level or below the bottom one (the larger), 0 if noise < step.

    The noise :math:`\\sigma_n = \\sqrt{rms^2 - q^2/12}` (the residual without
    the rounding) is taken as Gaussian about the fitted oscillation; a sample
    is beyond a level ``L`` when it would have rounded past it, above
    ``L + q/2``.  Without clipping ``L`` is the record's extreme, which about
    one sample of a Gaussian record is expected to pass; with clipping the
    fit passes it on every cycle.
    """
    sn2 = rms**2 - q**2 / 12.0
    if not sn2 > q**2:
        return 0.0
    sn = math.sqrt(sn2)
    out = 0.0
    top, bottom = float(y.max()), float(y.min())
    if (plateau & (y == top)).any():
        out = max(out, float(scipy.special.ndtr((model - top - 0.5 * q) / sn).sum()))
    if (plateau & (y == bottom)).any():
        out = max(out, float(scipy.special.ndtr((bottom - 0.5 * q - model) / sn).sum()))
    return out


def _quantum(values: np.ndarray) -> float:
    """Quantisation step of a signal's values [signal units], 0 for continuous-valued ones.

    The values are quantised when the differences between neighbouring
    distinct values are all whole multiples (to 1e-3) of the smallest one
    divided by 1..8 (that quotient is the step), or when 5 % or more of them
    repeat (the step is then taken as the smallest difference, an upper
    bound).  Noisy float data meet neither.
    """
    v = np.unique(values)
    if v.size < 2:
        return math.inf
    d = np.diff(v)
    dmin = float(d.min())
    for j in range(1, 9):
        k = d * (j / dmin)
        if float(np.max(np.abs(k - np.round(k)))) < 1e-3:
            return dmin / j
    return dmin if v.size < 0.95 * values.size else 0.0


def _censored(model: np.ndarray, y: np.ndarray, plateau: np.ndarray, margin: float) -> np.ndarray:
    """Samples whose model value lies within ``margin`` of a clip level (or beyond it).

    Noise would have pushed some of them past the level, where they were
    clipped; those kept are the ones noise pushed away from it, so near the
    level the kept samples are biased (censoring).  Beyond ``margin`` = 3
    residual RMS the clipped share is below 0.14 %.
    """
    near = np.zeros(y.size, dtype=bool)
    top, bottom = float(y.max()), float(y.min())
    at_top = plateau & (y == top)
    at_bottom = plateau & (y == bottom)
    if at_top.any():
        near |= model > top - margin
    if at_bottom.any():
        near |= model < bottom + margin
    return near


def exclude_clipped(t: np.ndarray, h: np.ndarray, F: np.ndarray, cycles: float, clipping: str,
                    fitter_factory: Callable) -> tuple[np.ndarray | None, float]:
    """Find clipped samples, warn or refuse, and say which samples to keep.

    Parameters
    ----------
    t, h, F : ndarray
        Time [s], drive [m] and force [N].
    cycles : float
        Drive cycles the record spans.
    clipping : {"exclude", "keep"}
        What to do with clipped samples.
    fitter_factory : callable
        See :func:`find_clipped`.

    Returns
    -------
    keep : ndarray of bool or None
        Samples to fit (None: all of them).
    clipped_fraction : float
        Fraction of the samples excluded as clipped (``"exclude"``), or at a
        clip level (``"keep"``).

    Warns
    -----
    ClippingWarning
        Whenever a signal is found clipped.

    Raises
    ------
    ValueError
        ``clipping="exclude"`` and fewer than ``MIN_SAMPLES_PER_CYCLE``
        samples per cycle are left once the clipped ones are excluded.
    """
    found = find_clipped(t, h, F, cycles, fitter_factory)
    if not found.notes:
        return None, 0.0
    what = "; ".join(found.notes)
    short = (f"the {int((~found.drop).sum())} samples left ({found.left_per_cycle:.3g} per cycle) are fewer "
             f"than the {MIN_SAMPLES_PER_CYCLE} per cycle a fit of the oscillation needs")
    if clipping == "exclude":
        if not found.testable or found.left_per_cycle < MIN_SAMPLES_PER_CYCLE:
            raise ValueError(f"{what} (saturation): {short}, so G* cannot be measured from this record; record "
                             "with a smaller gain or drive amplitude (clipping='keep' gives a biased G*)")
        dg.warn(dg.ClippingWarning, what + ": these samples (saturation) are excluded from the fit")
        return ~found.drop, found.fraction
    dg.warn(dg.ClippingWarning, what + (": G* is biased by the clipping; pass clipping='exclude'" if found.testable
                                        else f" (saturation): {short}; G* is biased by the clipping"))
    return None, float(found.plateau.mean())
