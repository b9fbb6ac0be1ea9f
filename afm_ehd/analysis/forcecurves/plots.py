"""Plots of force curves and static force laws (matplotlib)."""
from __future__ import annotations

import numpy as np

from ...measurements import CurveDataError

__all__ = ["plot_force_separation", "plot_static_law"]

_COLOURS = {"approach": "tab:blue", "dwell": "tab:grey", "retract": "tab:red"}


def plot_force_separation(curve, ax=None, *, column: str = "force_corrected", static: bool = True):
    """Force [nN] against separation [nm], approach and retract; the drag-corrected force too if present.

    Parameters
    ----------
    curve : ForceCurve
        After ``zero_separation`` (and optionally ``remove_drag``).
    ax : matplotlib Axes, optional
    column : str
        Force column to plot.
    static : bool
        Overlay ``force_static`` (dashed) when the curve has it.
    """
    import matplotlib.pyplot as plt

    if "separation" not in curve or column not in curve:
        raise CurveDataError(curve.name, column, "run zero_separation first (needs separation and force columns)")
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    for seg, sl in curve.segment_slices().items():
        if seg == "dwell":
            continue
        D = curve["separation"][sl] * 1e9
        ax.plot(D, curve[column][sl] * 1e9, ".", ms=1.5, color=_COLOURS[seg], alpha=0.5, label=f"{seg} (measured)")
        if static and "force_static" in curve:
            ok = curve["drag_valid"][sl] > 0.5
            ax.plot(D[ok], curve["force_static"][sl][ok] * 1e9, "-", lw=0.8, color=_COLOURS[seg],
                    label=f"{seg}, drag removed")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("separation D [nm]")
    ax.set_ylabel("force F [nN] (repulsive > 0)")
    ax.set_title(curve.name, fontsize=9)
    ax.legend(fontsize=7)
    return ax


def plot_static_law(laws, fit=None, ax=None, *, log: bool = False):
    """Static force laws with 2-SE bands, and a fitted model (the ``FitResult`` of ``fit_dlvo`` or
    ``fit_force_law``) if given."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    if not isinstance(laws, (list, tuple)):
        laws = [laws]
    for law in laws:
        c = _COLOURS.get(law.segment, "tab:green")
        D = law.separation * 1e9
        ax.fill_between(D, (law.force - 2 * law.force_se) * 1e9, (law.force + 2 * law.force_se) * 1e9, color=c,
                        alpha=0.25, lw=0)
        ax.plot(D, law.force * 1e9, ".", ms=2, color=c, label=f"F_s, {law.segment} (band: 2 SE)")
    if fit is not None:
        D = np.linspace(min(l.separation.min() for l in laws), max(l.separation.max() for l in laws), 400)
        name = fit.datasets[0].model.name
        ax.plot(D * 1e9, fit.predict(D) * 1e9, "k-", lw=1, label="DLVO fit" if name == "dlvo" else f"{name} fit")
    if log:
        ax.set_yscale("symlog", linthresh=1e-3)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("separation D [nm]")
    ax.set_ylabel("static force F_s [nN]")
    ax.legend(fontsize=7)
    return ax
