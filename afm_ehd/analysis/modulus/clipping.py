"""Clipping step of :func:`complex_modulus`: samples where a signal saturated, found, excluded and reported."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import diagnostics as dg


def find_clipped(t: np.ndarray, h: np.ndarray, F: np.ndarray, fitter_factory: Callable) -> tuple[np.ndarray, list[str]]:
    """Samples to drop as clipped, and a description per clipped signal.

    Parameters
    ----------
    t, h, F : ndarray
        Time [s], drive [m] and force [N].
    fitter_factory : callable
        Returns a fitter of both signals; called with a mask it returns the
        two :class:`HarmonicFit` of the masked samples.

    Returns
    -------
    drop : ndarray of bool
        Samples found clipped.
    notes : list of str
        One description per clipped signal (empty: none clipped).
    """
    cand = {"drive": dg.find_plateaus(h), "force": dg.find_plateaus(F)}
    if not any(m.any() for m in cand.values()):
        return np.zeros(t.size, dtype=bool), []
    anyc = cand["drive"] | cand["force"]
    if (~anyc).sum() < 0.5 * t.size:
        return np.zeros(t.size, dtype=bool), []
    fits = fitter_factory()(~anyc)
    drop = np.zeros(t.size, dtype=bool)
    notes = []
    for fit, (name, m), y, unit in zip(fits, cand.items(), (h, F), ("m", "N")):
        if not m.any():
            continue
        model = fit.evaluate(t[m])
        level = y[m]
        top = level >= np.median(y)
        # A clipped signal's model overshoots the plateau it was cut at.
        over = np.where(top, model - level, level - model)
        if float(over.mean()) > 2.0 * fit.residual_rms:
            drop |= m
            notes.append(f"{name} is flat at {float(level[0]):.4g} {unit} on {100 * m.mean():.3g} % of the "
                         f"samples while the fitted oscillation passes {float(over.mean()):.3g} {unit} beyond")
    return drop, notes


def exclude_clipped(t: np.ndarray, h: np.ndarray, F: np.ndarray, clipping: str,
                    fitter_factory: Callable) -> tuple[np.ndarray | None, float]:
    """Find clipped samples, warn, and say which samples to keep.

    Parameters
    ----------
    t, h, F : ndarray
        Time [s], drive [m] and force [N].
    clipping : {"exclude", "keep"}
        What to do with clipped samples.
    fitter_factory : callable
        See :func:`find_clipped`.

    Returns
    -------
    keep : ndarray of bool or None
        Samples to fit (None: all of them).
    clipped_fraction : float
        Fraction of the samples found clipped.

    Warns
    -----
    ClippingWarning
        Whenever a signal is found clipped.
    """
    drop, notes = find_clipped(t, h, F, fitter_factory)
    if not notes:
        return None, 0.0
    clipped_fraction = float(drop.mean())
    if clipping == "exclude":
        dg.warn(dg.ClippingWarning, "; ".join(notes) + ": these samples (saturation) are excluded from the fit")
        return ~drop, clipped_fraction
    dg.warn(dg.ClippingWarning, "; ".join(notes) + ": G* is biased by the clipping; pass clipping='exclude'")
    return None, clipped_fraction
