"""Force-map results as images: a column of a batch table on the map's grid, and its plot."""
from __future__ import annotations

import numpy as np

from .._core.arrays import masked_grid

__all__ = ["map_grid", "plot_map"]


def _table(table_or_store):
    from .store import BatchStore

    if hasattr(table_or_store, "columns") and hasattr(table_or_store, "iterrows"):
        return table_or_store
    if isinstance(table_or_store, BatchStore):
        return table_or_store.table()
    with BatchStore.open(table_or_store) as st:
        return st.table()


def map_grid(table, column: str, shape=None) -> np.ma.MaskedArray:
    """Values of ``column`` over the force map's grid, shape (ny, nx); cells without a successful task are masked.

    Parameters
    ----------
    table : DataFrame, BatchStore or path
        ``store.table()`` of a batch of :func:`force_map_tasks` (columns
        ``grid_x``, ``grid_y``, ``status`` and ``column``), the store, or its path.
    column : str
        E.g. ``"psi"``, ``"A_se"``, ``"contact"`` (SI units, as in the table).
    shape : (nx, ny), optional
        Default: the map's shape stored with the tasks (``grid_nx``,
        ``grid_ny``), else the extent of the grid indices.

    Raises
    ------
    ValueError
        No grid positions (curves without ``grid_index``), an unknown column,
        two tasks at one grid cell, or a cell outside ``shape``.
    """
    t = _table(table)
    if len(t) == 0:
        raise ValueError("the table is empty: no tasks to put on a grid")
    for c in ("grid_x", "grid_y", "status"):
        if c not in t.columns:
            raise ValueError(f"the table has no {c!r} column: it is not from force_map_tasks")
    t = t[(t.grid_x >= 0) & (t.grid_y >= 0)]
    if len(t) == 0:
        raise ValueError("no task has a grid position (the curves' metadata.grid_index is unknown)")
    if column not in t.columns:
        raise ValueError(f"no column {column!r} in the table; columns: {sorted(map(str, t.columns))}")
    if shape is None:
        nx, ny = int(t.grid_nx.max()) if "grid_nx" in t else -1, int(t.grid_ny.max()) if "grid_ny" in t else -1
        if nx < 1 or ny < 1:
            nx, ny = int(t.grid_x.max()) + 1, int(t.grid_y.max()) + 1
    else:
        nx, ny = (int(s) for s in shape)
    try:
        np.asarray(t[column], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"column {column!r} is not numeric (it holds e.g. {t[column].iloc[0]!r})") from None
    cells = list(zip(t.grid_x.astype(int), t.grid_y.astype(int)))
    if len(set(cells)) != len(cells):
        raise ValueError("several tasks share a grid cell (the table mixes batches?); filter the table first")
    out = masked_grid((ny, nx))
    for (ix, iy), status, v in zip(cells, t.status, t[column]):
        if not (ix < nx and iy < ny):
            raise ValueError(f"grid cell ({ix}, {iy}) lies outside the shape ({nx}, {ny})")
        if status == "ok" and v is not None and np.isfinite(float(v)):
            out[iy, ix] = float(v)
    return out


def plot_map(table, column: str, *, shape=None, scale: float = 1.0, unit: str = "", ax=None, cmap="viridis",
             failed_color="0.6"):
    """Image of ``column`` over the force map (see :func:`map_grid`); failed cells grey and crossed.

    ``scale`` divides the values (``scale=1e-3, unit="mV"`` shows a potential
    in mV). Returns the matplotlib Axes.
    """
    import matplotlib.pyplot as plt

    grid = map_grid(table, column, shape)
    t = _table(table)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4))
    ax.set_facecolor(failed_color)
    im = ax.imshow(grid / scale, origin="lower", cmap=cmap, interpolation="nearest")
    bar = ax.figure.colorbar(im, ax=ax)
    bar.set_label(f"{column} [{unit}]" if unit else column)
    bad = t[(t.status != "ok") & (t.grid_x >= 0) & (t.grid_y >= 0)]
    if len(bad):
        ax.plot(bad.grid_x, bad.grid_y, "x", color="k", ms=8, label=f"failed ({len(bad)})")
        ax.legend(loc="upper right", fontsize="small", framealpha=0.8)
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("grid x")
    ax.set_ylabel("grid y")
    return ax
