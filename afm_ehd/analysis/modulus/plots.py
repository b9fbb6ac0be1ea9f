"""Figures: G', G'' against gap, and the force-gap ellipse of one recording.

Both use :class:`matplotlib.figure.Figure` directly (no pyplot state, safe
with the Agg backend) and never show.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..._core.deprecation import with_renamed_columns
from ...physics._checks import shown as _shown
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

from ._checks import _CYCLE_EPS
from .recording import get_recording
from .stiffness import complex_modulus


def _new_axes(ax: Any) -> tuple[Figure, Any]:
    if ax is None:
        fig = Figure(figsize=(5.0, 4.0), layout="constrained")
        return fig, fig.add_subplot()
    from matplotlib.axes import Axes

    if not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None; got {type(ax).__name__}")
    return ax.figure, ax


def _tidy_log_axis(axis: Any, values: np.ndarray) -> None:
    """Labels at 1-2-5 (short ranges) or decades only, never the crowded minor labels."""
    v = values[np.isfinite(values) & (values > 0)]
    decades = math.log10(v.max() / v.min()) if v.size > 1 else 0.0
    subs = (1.0, 2.0, 5.0) if decades < 1.5 else (1.0,)
    axis.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=12))
    axis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def _frequency_text(f: float) -> str:
    return f"{f:.4g} Hz"


def plot_modulus(table: pd.DataFrame, *, ax: Any = None, x: str = "mean_gap") -> Figure:
    """Plot :math:`G'` and :math:`G''` against the mean gap on log-log axes.

    The gap axis is in nm.  Rows are grouped by ``frequency`` (to 4
    significant digits): one frequency goes into the title, several into the
    legend, one marker pair per frequency.  Negative :math:`G'` values are
    plotted as :math:`|G'|` with open markers, and the legend says so.  Lower
    error bars are clipped at 99.9 % of the value so they stay on the log
    axis.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`modulus_table` (columns ``x``, ``G_storage``,
        ``G_loss``, ``G_storage_se``, ``G_loss_se``; ``frequency`` optional;
        a table of an older version, with ``G_storage_err``, ``G_loss_err``,
        is read too, with a ``DeprecationWarning``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; a new Figure is created if omitted.
    x : str, default "mean_gap"
        Column for the abscissa ([m] for ``mean_gap``, drawn in nm).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"table must be a pandas DataFrame from modulus_table; got {type(table).__name__}")
    table = with_renamed_columns(table)
    need = [x, "G_storage", "G_loss", "G_storage_se", "G_loss_se"]
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks columns {missing}; needs {need}")
    nonnumeric = [c for c in need if not pd.api.types.is_numeric_dtype(table[c])]
    if nonnumeric:
        raise TypeError(f"table columns {nonnumeric} must be numeric; got dtypes "
                        f"{[str(table[c].dtype) for c in nonnumeric]}")
    fig, ax = _new_axes(ax)
    in_metres = x in ("mean_gap", "segment_mean_drive")
    scale = 1e9 if in_metres else 1.0
    if "frequency" in table.columns and pd.api.types.is_numeric_dtype(table["frequency"]):
        freq = table["frequency"].to_numpy(dtype=float)
        keys = np.array([float(f"{f:.4g}") if np.isfinite(f) else np.nan for f in freq])
    else:
        keys = np.full(len(table), np.nan)
    groups = [k for k in dict.fromkeys(keys.tolist()) if np.isfinite(k)] or [math.nan]
    several = len(groups) > 1
    any_negative = bool((table["G_storage"].to_numpy(dtype=float) < 0).any())
    xv_all = table[x].to_numpy(dtype=float) * scale
    markers = "osD^v<>"
    for gi, fkey in enumerate(groups):
        rows = (keys == fkey) if np.isfinite(fkey) else np.ones(len(table), dtype=bool)
        suffix = f" ({_frequency_text(fkey)})" if several else ""
        xv = xv_all[rows]
        for col, label, color in (("G_storage", "G'", f"C{2 * gi}"), ("G_loss", "G''", f"C{2 * gi + 1}")):
            val = table[col].to_numpy(dtype=float)[rows]
            err = table[col + "_se"].to_numpy(dtype=float)[rows]
            mag = np.abs(val)
            ok = (mag > 0) & np.isfinite(mag) & (xv > 0)
            lower = np.minimum(err, 0.999 * mag)
            neg = ok & (val < 0)
            pos = ok & ~(val < 0)
            if col == "G_storage" and any_negative:
                label = "|G'| (open: G' < 0)"
            label += suffix
            m = markers[gi % len(markers)]
            if pos.any():
                ax.errorbar(xv[pos], mag[pos], yerr=[lower[pos], err[pos]], fmt=m, color=color,
                            label=label, capsize=2)
            if neg.any():
                ax.errorbar(xv[neg], mag[neg], yerr=[lower[neg], err[neg]], fmt=m, color=color,
                            mfc="none", label=None if pos.any() else label, capsize=2)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ok_x = xv_all[np.isfinite(xv_all) & (xv_all > 0)]
    if ok_x.size:
        _tidy_log_axis(ax.xaxis, ok_x)
    mags = np.abs(np.concatenate([table["G_storage"].to_numpy(dtype=float),
                                  table["G_loss"].to_numpy(dtype=float)]))
    if np.any(mags > 0):
        _tidy_log_axis(ax.yaxis, mags)
    ax.set_xlabel("mean gap $\\bar h$ [nm]" if x == "mean_gap" else (f"{x} [nm]" if in_metres else x))
    ax.set_ylabel("stiffness [N/m]")
    if not several and np.isfinite(groups[0]):
        ax.set_title(f"f = {_frequency_text(groups[0])}")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    return fig


def plot_ellipse(time: Any, drive: Any = None, force: Any = None, *,
                 frequency: float | None = None, show_fit: bool = True, ax: Any = None,
                 columns: Mapping[str, str] | None = None, **fit_kwargs: Any) -> Figure:
    """Force against gap (phase plot / Lissajous ellipse): gap about its mean in nm, force in nN.

    With ``show_fit`` the cycles discarded as start-up transient (and any
    samples excluded as clipped) are drawn as light crosses, apart from the
    samples used, and the title gives the frequency and G*.

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus`.
    frequency : float, optional
        Drive frequency [Hz] for the fitted ellipse (carried or estimated if omitted).
    show_fit : bool, default True
        Overlay the fundamental-only ellipse
        :math:`(\\bar h + \\mathrm{Re}\\,\\hat h e^{i\\phi},
        \\bar F + \\mathrm{Re}\\,\\hat F e^{i\\phi})`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.
    columns : mapping, optional
        Column/attribute names.
    **fit_kwargs
        Passed to :func:`complex_modulus` (e.g. ``discard_transient=True``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, h, F, _ = get_recording(time, drive, force, columns,
                               nan_policy=fit_kwargs.get("nan_policy", "raise"))
    if not isinstance(show_fit, (bool, np.bool_)):
        raise TypeError(f"show_fit must be a bool; got {_shown(show_fit)}")
    fig, ax = _new_axes(ax)
    nm, nN = 1e9, 1e9
    # Gap about its mean: absolute heights (e.g. 199.75 nm) make long,
    # colliding tick labels for a nanometre oscillation.
    h0 = float(np.mean(h))
    if not show_fit:
        ax.plot((h - h0) * nm, F * nN, ".", ms=2, color="0.4", label="data")
    else:
        rec = time if drive is None and force is None else (t, h, F)
        res = complex_modulus(rec, frequency=frequency, columns=columns if rec is time else None,
                              **fit_kwargs)
        h0 = res.mean_gap
        used = (t - t[0]) * res.frequency >= res.cycles_dropped - _CYCLE_EPS
        ax.plot((h[used] - h0) * nm, F[used] * nN, ".", ms=2, color="0.4", label="data used")
        if (~used).any():
            ax.plot((h[~used] - h0) * nm, F[~used] * nN, "x", ms=3, color="C1", alpha=0.6,
                    label=f"discarded: first {res.cycles_dropped} cycles (transient)")
        phi = np.linspace(0, 2 * np.pi, 361)
        e = np.exp(1j * phi)
        ax.plot((res.drive_fit.fundamental * e).real * nm,
                (res.mean_force + (res.force_fit.fundamental * e).real) * nN, "-", color="C3",
                label="fundamental")
        ax.set_title(f"f = {_frequency_text(res.frequency)}: G' = {res.G_storage:.3g}, "
                     f"G'' = {res.G_loss:.3g} N/m", fontsize="medium")
        ax.legend(fontsize="small")
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
    ax.set_xlabel(f"apex height $h - \\bar h$ [nm] ($\\bar h$ = {h0 * nm:.4g} nm)")
    ax.set_ylabel("force $F$ [nN] (repulsive > 0)")
    return fig
