"""Force maps: E, contact point (the sample's height) and adhesion of every curve, on the map's grid, as images.

:func:`fit_indentation_map` fits every curve of a force map (or of any list of
curves that carry ``metadata.grid_index``) with :func:`fit_indentation_table`
and keeps the table with the map's shape; :meth:`IndentationMap.grid` puts a
column on the grid and :meth:`IndentationMap.plot` draws the modulus map (log
colour scale), the height map (contact point, relative to the lowest fitted
cell), the pull-off force map and the histogram of E. A curve that failed is a
grey, crossed cell; its error stays in the table.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._core.arrays import masked_grid

__all__ = ["IndentationMap", "fit_indentation_map"]

#: column -> (title, unit shown, factor from SI to that unit, log colour scale)
_PANELS = {"E": ("Young's modulus E", "Pa", 1.0, True),
           "height": ("height (contact point)", "um", 1e6, False),
           "contact_point": ("contact point (tip position)", "um", 1e6, False),
           "pull_off_force": ("pull-off force", "nN", 1e9, False),
           "adhesion_work": ("work of separation", "fJ", 1e15, False),
           "E_se": ("standard error of E", "Pa", 1.0, True),
           "redchi": ("reduced chi-square", "", 1.0, True),
           "W": ("work of adhesion W", "mJ/m^2", 1e3, False)}


@dataclass(frozen=True)
class IndentationMap:
    """The fits of a force map.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per curve (:func:`fit_indentation_table`'s columns, with ``ix``, ``iy``).
    shape : (int, int)
        Grid shape (nx, ny).
    model : str
        The indentation law fitted.
    """

    table: object
    shape: tuple
    model: str

    @property
    def fitted(self) -> int:
        """How many curves were fitted."""
        return int((self.table["error"] == "").sum())

    def grid(self, column: str = "E") -> np.ma.MaskedArray:
        """``column`` on the grid, shape (ny, nx) (row = y index); cells without a fitted curve are masked.

        ``"height"`` is the contact point relative to the lowest fitted one [m]
        (the tip position at contact is the sample surface: a topography).

        Raises
        ------
        ValueError
            An unknown column (naming the columns there are).
        """
        t = self.table
        name = "contact_point" if column == "height" else column
        if name not in t.columns:
            raise ValueError(f"no column {column!r} in the map's table; columns: {sorted(map(str, t.columns))} "
                             "(or 'height')")
        nx, ny = self.shape
        out = masked_grid((ny, nx))  # NaN under the mask
        ok = (t["error"] == "").to_numpy()
        for ix, iy, good, v in zip(t["ix"], t["iy"], ok, t[name]):
            try:
                v = float(v)
            except (TypeError, ValueError):
                continue
            if (good or name in ("pull_off_force", "adhesion_work")) and np.isfinite(v):
                out[int(iy), int(ix)] = v
        if column == "height" and out.count():
            out = out - out.min()
        return out

    def plot(self, columns=("E", "height", "pull_off_force"), path=None, *, histogram: bool = True, title=None):
        """One image per column (failed cells grey and crossed) and, if ``histogram``, the distribution of E.

        Parameters
        ----------
        columns : sequence of str
            Table columns (or ``"height"``); those absent from the table are
            left out (``pull_off_force`` without retracts).
        path : str or Path, optional
            Save the figure there (PNG, dpi 120).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt
        from matplotlib.colors import LogNorm

        cols = [c for c in columns if c == "height" and "contact_point" in self.table or c in self.table]
        n = len(cols) + (1 if histogram else 0)
        if n == 0:
            raise ValueError(f"none of the columns {list(columns)} is in the map's table")
        fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.4), squeeze=False)
        axes = axes[0]
        nx, ny = self.shape
        failed = [(int(ix), int(iy)) for ix, iy, e in zip(self.table["ix"], self.table["iy"], self.table["error"])
                  if e]
        for ax, col in zip(axes, cols):
            label, unit, factor, log = _PANELS.get(col, (col, "", 1.0, False))
            values = self.grid(col) * factor
            cmap = plt.get_cmap("viridis").with_extremes(bad="white")
            positive = values.compressed()[values.compressed() > 0]
            norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if log and positive.size and \
                positive.min() < positive.max() else None
            extent = (-0.5, nx - 0.5, -0.5, ny - 0.5)
            im = ax.imshow(values, origin="lower", cmap=cmap, norm=norm, extent=extent, interpolation="nearest")
            for ix, iy in failed:
                ax.add_patch(plt.Rectangle((ix - 0.5, iy - 0.5), 1, 1, color="0.6"))
                ax.plot([ix - 0.4, ix + 0.4], [iy - 0.4, iy + 0.4], color="0.3", lw=0.6)
            fig.colorbar(im, ax=ax, shrink=0.85, label=f"{label} [{unit}]" if unit else label)
            ax.set_xlabel("x index")
            ax.set_ylabel("y index")
            ax.set_title(label, fontsize=9)
        if histogram:
            ax = axes[-1]
            E = self.grid("E").compressed()
            E = E[E > 0]
            if E.size:
                bins = np.geomspace(E.min() / 1.05, E.max() * 1.05, min(40, max(5, E.size // 3)) + 1)
                ax.hist(E, bins=bins, color="C0")
                ax.set_xscale("log")
                ax.axvline(float(np.median(E)), color="C3", lw=1, label=f"median {np.median(E):.3g} Pa")
                ax.legend(fontsize=7)
            ax.set_xlabel("E [Pa]")
            ax.set_ylabel("curves")
            ax.set_title(f"{self.fitted} of {len(self.table)} curves fitted ({self.model})", fontsize=9)
        if title:
            fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


def fit_indentation_map(curves, model: str = "hertz", *, shape=None, progress: bool = False, **options):
    """Fit every curve of a force map; the results on the map's grid.

    Parameters
    ----------
    curves : ForceMap or sequence of ForceCurve
        Each curve with ``metadata.grid_index`` (as read from a force-map or
        QI file).
    model : str
        Indentation law (:func:`fit_indentation`).
    shape : (int, int), optional
        Grid shape (nx, ny); default the ForceMap's, else the extent of the
        grid indices.
    progress : bool
        A tqdm progress bar.
    **options
        Passed to :func:`fit_indentation` for every curve (``radius``, ``nu``,
        ``fit_range``, ...).

    Returns
    -------
    IndentationMap

    Raises
    ------
    ValueError
        A curve without a grid index (naming it), or a grid index outside ``shape``.
    """
    from .fit import fit_indentation_table

    is_map = hasattr(curves, "curves") and hasattr(curves, "grid")  # a measurements.ForceMap
    map_shape = curves.shape if is_map else None
    curves = list(curves.curves if is_map else curves)
    if not curves:
        raise ValueError("curves is empty: no force map to fit")
    cells = []
    for c in curves:
        gi = getattr(getattr(c, "metadata", None), "grid_index", None)
        if gi is None:
            raise ValueError(f"curve {getattr(c, 'name', c)!r} has no metadata.grid_index: not a force-map curve "
                             "(use fit_indentation_table for a list of curves)")
        cells.append(tuple(int(v) for v in gi))
    if shape is None:
        shape = map_shape
    if shape is None:
        shape = (max(c[0] for c in cells) + 1, max(c[1] for c in cells) + 1)
    nx, ny = (int(s) for s in shape)
    for c, (ix, iy) in zip(curves, cells):
        if not (0 <= ix < nx and 0 <= iy < ny):
            raise ValueError(f"curve {c.name!r}: grid_index {(ix, iy)} lies outside shape = {(nx, ny)}")
    if len(set(cells)) != len(cells):
        raise ValueError("two curves share a grid cell; fit the maps one at a time")
    it = curves
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(curves, desc="indentation fits", unit="curve")
    table = fit_indentation_table(it, model, **options)
    return IndentationMap(table=table, shape=(nx, ny), model=model)
