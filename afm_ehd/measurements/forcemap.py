"""Many force curves: a force map (curves on a lateral grid) or any list of curves."""
from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Callable, Iterable

import numpy as np

from .._core.arrays import masked_grid
from ..physics._checks import shown
from .curve import ForceCurve

__all__ = ["ForceMap", "LazyCurves"]


class LazyCurves(Sequence):
    """Curves made on access: ``curves[i]`` is ``reader(i)``, nothing is kept (a sequence for :class:`ForceMap`).

    Parameters
    ----------
    length : int
        Number of curves.
    reader : callable
        ``reader(i) -> ForceCurve`` for ``0 <= i < length`` (e.g. a reader
        of one curve of a file, :class:`afm_ehd.io.jpk_maps.JpkCurves`).
    indices : range, optional
        The reader's indices this sequence shows (a slice of another one).
    """

    __slots__ = ("reader", "indices")

    def __init__(self, length: int, reader: Callable, indices: range | None = None):
        self.reader = reader
        self.indices = range(int(length)) if indices is None else indices

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, key):
        if isinstance(key, slice):
            return LazyCurves(0, self.reader, self.indices[key])
        if isinstance(key, numbers.Integral) and not isinstance(key, bool):
            curve = self.reader(self.indices[key])  # IndexError out of range, as a tuple's
            if not isinstance(curve, ForceCurve):
                raise TypeError(f"the reader gave a {type(curve).__name__} for curve {key}, not a ForceCurve")
            return curve
        raise TypeError(f"index the curves with an integer or a slice, got {type(key).__name__}")

    def __iter__(self):
        for i in self.indices:
            yield self.reader(i)

    def __repr__(self) -> str:
        return f"<LazyCurves {len(self)} curves read on access>"


class ForceMap:
    """An ordered collection of force curves, optionally on a lateral grid.

    Parameters
    ----------
    curves : iterable of ForceCurve, or LazyCurves
        The curves, in file order. A :class:`LazyCurves` is kept as it is:
        its curves are read on access, one at a time (the map of
        ``read_curves(path, lazy=True)``; their types and grid indices are
        not checked here, the reader checks its curves).
    shape : (int, int), optional
        Grid shape (nx, ny) of a force map; each curve's
        ``metadata.grid_index`` must then lie inside it.

    Notes
    -----
    ``fmap[i]`` is a curve, ``fmap[a:b]`` a smaller map, ``len(fmap)`` the
    number of curves; :meth:`apply` runs a processing function on every
    curve (with a progress bar) and returns the processed map (in memory).
    On a lazy map (``lazy`` True) every access reads the curve again: loop
    over it once (``for curve in fmap``) rather than indexing it repeatedly.
    """

    __slots__ = ("curves", "shape")

    def __init__(self, curves: Iterable[ForceCurve], shape=None):
        lazy = isinstance(curves, LazyCurves)
        curves = curves if lazy else tuple(curves)
        for i, c in enumerate(() if lazy else curves):
            if not isinstance(c, ForceCurve):
                raise TypeError(f"curves[{i}] must be a ForceCurve, got {type(c).__name__}")
        if shape is not None:
            shape = tuple(int(s) for s in shape)
            if len(shape) != 2 or min(shape) < 1:
                raise ValueError(f"shape must be a pair of integers >= 1 (nx, ny), got {shown(shape)}")
            for c in () if lazy else curves:
                gi = c.metadata.grid_index
                if gi is not None and not (gi[0] < shape[0] and gi[1] < shape[1]):
                    raise ValueError(f"curve {c.name}: grid_index {gi} lies outside the map shape {shape}")
        self.curves = curves
        self.shape = shape

    @property
    def lazy(self) -> bool:
        """True if the curves are read on access (:class:`LazyCurves`), not held in memory."""
        return isinstance(self.curves, LazyCurves)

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
        return (f"<ForceMap {len(self)} curves{'' if self.shape is None else f' on a {self.shape} grid'}"
                f"{', read on access' if self.lazy else ''}>")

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
        out = masked_grid((self.shape[1], self.shape[0]))
        for v, c in zip(values, self.curves):
            gi = c.metadata.grid_index
            if gi is None:
                raise ValueError(f"curve {c.name} has no grid_index")
            out[gi[1], gi[0]] = v
        return out
