r"""Per map: the table of all segments, master curves with error bars, model fits and parameter maps.

* :func:`analyse_map` runs :func:`~.segment.analyse_curve` on every curve of a
  map and returns a :class:`MicrorheologyTable` (``table.frame``: one row per
  curve and frequency, columns of :meth:`SegmentModulus.row`).
* :func:`master_curve`: per frequency, the mean of the curves' moduli with
  two error bars: ``*_se`` the standard error of the mean over the curves
  (the spread of the sample, :math:`s/\sqrt{n}`), and ``*_se_within`` the
  measurement's own (root mean square of the per-curve SEs over
  :math:`\sqrt n`). A frequency with one curve takes the latter.
* :func:`fit_spectrum` fits a :class:`~afm_ehd.analysis.fitting.ModulusSpectrum`
  (a master curve or one curve's spectrum) with the ``"viscoelastic"`` fit
  model (power law or Zener) through :func:`afm_ehd.analysis.fitting.fit`.
* :func:`parameter_maps` fits every curve and lays the fitted parameters
  (and their SEs) out on the map's grid.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..._core.arrays import masked_grid
from ..fitting import ModulusSpectrum, ViscoelasticModel, fit, guess_parameters
from ..fitting.viscoelastic import LAWS
from .segment import _as_curves, analyse_curve

__all__ = ["MicrorheologyTable", "analyse_map", "master_curve", "spectrum", "fit_spectrum", "parameter_maps",
           "plot_master"]


@dataclass(frozen=True, eq=False)
class MicrorheologyTable:
    """All segments of a map.

    Attributes
    ----------
    segments : tuple of SegmentModulus
    frame : pandas.DataFrame
        One row per segment (:meth:`SegmentModulus.row`).
    shape : (int, int) or None
        Grid shape of the map.
    failed : tuple of (str, str)
        Curves that could not be analysed: (name, error message).
    """

    segments: tuple
    frame: object
    shape: tuple | None = None
    failed: tuple = ()


def analyse_map(curves, indenter, poisson_ratio: float = 0.5, *, keep_going: bool = True,
                **options) -> MicrorheologyTable:
    """:func:`analyse_curve` on every curve; a curve that fails is recorded in ``failed`` (or raises).

    Parameters
    ----------
    curves : ForceMap, ForceCurve or sequence of ForceCurve
    indenter, poisson_ratio, **options
        As for :func:`analyse_curve`.
    keep_going : bool
        Record a failing curve's error and go on (default), or raise it.
    """
    import pandas as pd

    curves_l = _as_curves(curves)
    segs, failed = [], []
    for c in curves_l:
        try:
            segs.extend(analyse_curve(c, indenter, poisson_ratio, **options))
        except (ValueError, KeyError) as exc:  # CurveDataError is a ValueError
            if not keep_going:
                raise
            failed.append((c.name, f"{type(exc).__name__}: {exc}"))
    frame = pd.DataFrame([s.row() for s in segs])
    return MicrorheologyTable(tuple(segs), frame, getattr(curves, "shape", None), tuple(failed))


def _frame(table):
    return table.frame if isinstance(table, MicrorheologyTable) else table


def master_curve(table, quantity: str = "G"):
    """Per-frequency mean storage and loss moduli with error bars (module notes).

    Parameters
    ----------
    table : MicrorheologyTable or DataFrame
    quantity : {"G", "E"}
        Shear or Young's modulus.

    Returns
    -------
    pandas.DataFrame
        Columns ``frequency``, ``n``, ``<q>_storage``, ``<q>_storage_se``, ``<q>_storage_se_within``,
        ``<q>_loss``, ... sorted by frequency. Rows with non-finite moduli are left out.
    """
    import pandas as pd

    if quantity not in ("G", "E"):
        raise ValueError(f"quantity must be 'G' or 'E', got {quantity!r}")
    df = _frame(table)
    cols = [f"{quantity}_storage", f"{quantity}_loss"]
    ok = np.isfinite(df[cols[0]]) & np.isfinite(df[cols[1]])
    df = df[ok]
    if df.empty:
        raise ValueError("no segment with finite moduli to build a master curve from")
    rows = []
    for f, g in df.groupby(df["frequency"].round(9)):
        n = len(g)
        row = {"frequency": float(f), "n": n}
        for c in cols:
            v = g[c].to_numpy()
            within = math.sqrt(float(np.mean(g[c + "_se"].to_numpy() ** 2)) / n)
            row[c] = float(v.mean())
            row[c + "_se_within"] = within
            row[c + "_se"] = float(v.std(ddof=1) / math.sqrt(n)) if n > 1 else within
        rows.append(row)
    return pd.DataFrame(rows).sort_values("frequency").reset_index(drop=True)


def spectrum(frame, quantity: str = "G", error: str = "se") -> ModulusSpectrum:
    """A :class:`ModulusSpectrum` from a master curve or from one curve's rows of the segment table.

    ``error``: ``"se"`` (master curve: SE of the mean over curves; segment rows: their own SEs),
    ``"se_within"`` (master curve: the measurement's own) or ``"max"`` (master curve: the larger of the two
    at each frequency -- with few curves the spread's SE is itself uncertain by ~1/sqrt(2(n-1)))."""
    q = quantity
    if error not in ("se", "se_within", "max"):
        raise ValueError(f"error must be 'se', 'se_within' or 'max', got {error!r}")
    f = frame["frequency"].to_numpy(float)
    s, lo = frame[f"{q}_storage"].to_numpy(float), frame[f"{q}_loss"].to_numpy(float)
    if error == "max":
        ss = np.maximum(frame[f"{q}_storage_se"].to_numpy(float), frame[f"{q}_storage_se_within"].to_numpy(float))
        ls = np.maximum(frame[f"{q}_loss_se"].to_numpy(float), frame[f"{q}_loss_se_within"].to_numpy(float))
    else:
        ss, ls = frame[f"{q}_storage_{error}"].to_numpy(float), frame[f"{q}_loss_{error}"].to_numpy(float)
    ok = np.isfinite(s) & np.isfinite(lo) & (ss > 0) & (ls > 0)
    return ModulusSpectrum(f[ok], s[ok], lo[ok], ss[ok], ls[ok], q)


def fit_spectrum(data: ModulusSpectrum, law: str = "power_law", *, time_scale: float = 1.0, values=None,
                 **fit_options):
    """Fit ``data`` with the ``"viscoelastic"`` model (``law`` ``"power_law"`` or ``"zener"``).

    Returns
    -------
    FitResult
        Of :func:`afm_ehd.analysis.fitting.fit` (parameters ``E0``, ``alpha`` or ``E_rubbery``,
        ``E_glassy``, ``tau``; shear moduli when the data are G).
    """
    model = ViscoelasticModel(law, time_scale)
    params = guess_parameters(data, model=model, vary=LAWS[law], values=values)
    fit_options.setdefault("on_model_error", "penalise")
    fit_options.setdefault("identifiability", False)
    return fit(data, params, model=model, **fit_options)


def parameter_maps(table, law: str = "power_law", quantity: str = "G", *, time_scale: float = 1.0,
                   shape=None) -> dict:
    """Fit every curve's spectrum and lay the parameters out on the grid.

    Returns
    -------
    dict
        ``{name: masked array (nx, ny)}`` for each parameter, its ``<name>_se`` and ``redchi``; cells
        without a curve or whose fit failed are masked. Also ``"fits"``: ``{curve: FitResult}``.
    """
    df = _frame(table)
    shape = shape or (table.shape if isinstance(table, MicrorheologyTable) else None)
    if shape is None:
        if df["ix"].isna().any():
            raise ValueError("the curves carry no grid index; pass shape=(nx, ny)")
        shape = (int(df["ix"].max()) + 1, int(df["iy"].max()) + 1)
    names = LAWS[law]
    out = {k: masked_grid(shape) for k in (*names, *(n + "_se" for n in names), "redchi")}
    fits = {}
    for curve, g in df.groupby("curve", sort=False):
        try:
            data = spectrum(g, quantity)
            if data.frequency.size <= len(names):
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = fit_spectrum(data, law, time_scale=time_scale)
        except (ValueError, RuntimeError):
            continue
        fits[curve] = res
        ix, iy = g["ix"].iloc[0], g["iy"].iloc[0]
        if ix is None or (isinstance(ix, float) and math.isnan(ix)):
            continue
        cell = (int(ix), int(iy))
        for n in names:
            p = res.params[n]
            out[n][cell] = p.value
            out[n + "_se"][cell] = p.stderr if p.stderr is not None else np.nan
        out["redchi"][cell] = res.redchi
    out["fits"] = fits
    return out


def plot_master(master, quantity: str = "G", fits=(), ax=None):
    """Master curve (storage and loss with error bars) and fitted laws on log-log axes; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4))
    q = quantity
    f = master["frequency"].to_numpy(float)
    ax.errorbar(f, master[f"{q}_storage"], master[f"{q}_storage_se"], fmt="o", color="C0", label=f"{q}'")
    ax.errorbar(f, master[f"{q}_loss"], master[f"{q}_loss_se"], fmt="s", color="C3", label=f"{q}''")
    ff = np.geomspace(f.min(), f.max(), 200)
    for res, style in zip(fits, ("-", "--", ":")):
        model = res.datasets[0].model
        if not isinstance(model, ViscoelasticModel):
            continue
        vals = {k: res.params[k].value for k in model.parameter_names()}
        m = np.asarray(model.physics(vals).complex_modulus(2 * math.pi * ff))
        ax.plot(ff, m.real, style, color="C0", label=f"{model.law} {q}'")
        ax.plot(ff, m.imag, style, color="C3", label=f"{model.law} {q}''")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"{q}', {q}'' [Pa]")
    ax.legend(fontsize=7)
    ax.figure.tight_layout()
    return ax
