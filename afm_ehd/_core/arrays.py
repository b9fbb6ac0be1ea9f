"""Array helpers every layer may use."""
from __future__ import annotations

import numpy as np

__all__ = ["masked_grid"]


def masked_grid(shape) -> np.ma.MaskedArray:
    """A float64 masked array of ``shape``, every cell masked and holding NaN.

    What a map starts from before its measured cells are filled in. Not
    ``np.ma.masked_all``, which leaves uninitialised memory under the mask:
    arithmetic on the whole grid (a plot's unit factor) then overflowed, now
    and then, on the garbage in the masked cells (a RuntimeWarning that
    failed a docs run). The fill value is numpy's default for float (1e20).
    """
    return np.ma.masked_array(np.full(shape, np.nan), mask=True)
