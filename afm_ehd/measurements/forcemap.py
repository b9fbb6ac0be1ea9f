"""Many force curves: a force map (curves on a lateral grid) or any list of curves."""
from __future__ import annotations

import numbers
from typing import Callable, Iterable

import numpy as np

from ..physics._checks import shown
from .curve import ForceCurve

__all__ = ["ForceMap"]


class ForceMap:
    """An ordered collection of force curves, optionally on a lateral grid.

    Parameters
    ----------
    curves : iterable of ForceCurve
        The curves, in file order.
    shape : (int, int), optional
        Grid shape (nx, ny) of a force map; each curve's
        ``metadata.grid_index`` must then lie inside it.

    Notes
    -----
    ``fmap[i]`` is a curve, ``fmap[a:b]`` a smaller map, ``len(fmap)`` the
    number of curves; :meth:`apply` runs a processing function on every
    curve (with a progress bar) and returns the processed map.
    """

    __slots__ = ("curves", "shape")

    def __init__(self, curves: Iterable[ForceCurve], shape=None):
        curves = tuple(curves)
        for i, c in enumerate(curves):
            if not isinstance(c, ForceCurve):
                raise TypeError(f"curves[{i}] must be a ForceCurve, got {type(c).__name__}")
        if shape is not None:
            shape = tuple(int(s) for s in shape)
            if len(shape) != 2 or min(shape) < 1:
                raise ValueError(f"shape must be a pair of integers >= 1 (nx, ny), got {shown(shape)}")
            for c in curves:
                gi = c.metadata.grid_index
                if gi is not None and not (gi[0] < shape[0] and gi[1] < shape[1]):
                    raise ValueError(f"curve {c.name}: grid_index {gi} lies outside the map shape {shape}")
        self.curves = curves
        self.shape = shape

    def __len__(self) -> int:
        return len(self.curves)

    def __iter__(self):
        return iter(self.curves)

    def __getitem__(self, key):
        if isinstance(key, slice):
            return ForceMap(self.curves[key], self.shape)
        if isinstance(key, numbers.Integral) and not isinstance(key, bool):
            return self.curves[key]
        raise TypeError(f"index a ForceMap with an integer or a slice, got {type(key).__name__}")

    def __repr__(self) -> str:
        return f"<ForceMap {len(self)} curves{'' if self.shape is None else f' on a {self.shape} grid'}>"

    def apply(self, func: Callable, *args, progress: bool = False, **kwargs) -> "ForceMap":
        """``ForceMap([func(c, *args, **kwargs) for c in self])``, with a tqdm bar if ``progress``."""
        it = self.curves
        if progress:
            from afm_ehd._core.progress import tqdm

            it = tqdm(it, desc=getattr(func, "__name__", "curves"), unit="curve")
        return ForceMap([func(c, *args, **kwargs) for c in it], self.shape)

    def positions(self):
        """Table of the curves: ``index, name, grid_x, grid_y, x, y`` (positions in m; -1 / NaN when unknown)."""
        import pandas as pd

        rows = []
        for i, c in enumerate(self.curves):
            m = c.metadata
            gi = m.grid_index or (-1, -1)
            pos = m.position or (np.nan, np.nan)
            rows.append({"index": i, "name": c.name, "grid_x": gi[0], "grid_y": gi[1], "x": pos[0], "y": pos[1]})
        return pd.DataFrame(rows, columns=["index", "name", "grid_x", "grid_y", "x", "y"])

    def grid(self, values) -> np.ma.MaskedArray:
        """Per-curve scalar ``values`` arranged on the map grid, shape (ny, nx); cells with no curve are masked."""
        if self.shape is None:
            raise ValueError("this collection has no grid shape; build it with ForceMap(curves, shape=(nx, ny))")
        values = np.asarray(values, dtype=float)
        if values.shape != (len(self),):
            raise ValueError(f"values must hold one number per curve ({len(self)}), got shape {values.shape}")
        out = np.ma.masked_all((self.shape[1], self.shape[0]))
        for v, c in zip(values, self.curves):
            gi = c.metadata.grid_index
            if gi is None:
                raise ValueError(f"curve {c.name} has no grid_index")
            out[gi[1], gi[0]] = v
        return out
