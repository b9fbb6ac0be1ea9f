"""Measured data a model can be fitted to: G*(D, f) tables."""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..._core.deprecation import deprecated_name, with_renamed_columns
from .errors import ImplausibleUnitsWarning

__all__ = ["GStarData", "GAP_COLUMNS"]

#: Column names accepted for the gap [m], in order of preference.
GAP_COLUMNS = ("gap", "mean_gap")
#: Gaps outside this range [m] are implausible for colloidal-probe AFM / SFA in SI units.
PLAUSIBLE_GAP = (1e-11, 1e-4)


def _column(df, name, what):
    if name not in df.columns:
        raise ValueError(f"G* table lacks the column {name!r} ({what}); columns are {list(df.columns)}")
    try:
        arr = df[name].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"column {name!r} ({what}) must be numeric") from None
    return arr


@dataclass(frozen=True, eq=False)
class GStarData:
    """A G*(D, f) table with standard errors, in SI units.

    Parameters
    ----------
    gap : array_like
        Recorded mean gaps D [m], > 0 (the model sees ``gap + offset``).
    frequency : array_like
        Oscillation frequencies f [Hz], > 0.
    G_storage, G_loss : array_like
        Storage and loss stiffness G', G'' [N/m]
        (``F = -(G' + i G'') h0 e^{i omega t}``).
    G_storage_se, G_loss_se : array_like
        Their standard errors [N/m], > 0; residuals are weighted by them
        (``G_storage_err``, ``G_loss_err``: their deprecated names, as
        attributes).

    Raises
    ------
    ValueError
        For NaN or infinite entries (naming the column and the first row),
        non-positive gaps, frequencies or errors, or mismatched lengths.

    Warns
    -----
    ImplausibleUnitsWarning
        When gaps lie outside 1e-11..1e-4 m (nm given as m?).
    """

    gap: np.ndarray
    frequency: np.ndarray
    G_storage: np.ndarray
    G_loss: np.ndarray
    G_storage_se: np.ndarray
    G_loss_se: np.ndarray

    def __post_init__(self):
        n = None
        for name in ("gap", "frequency", "G_storage", "G_loss", "G_storage_se", "G_loss_se"):
            try:
                arr = np.atleast_1d(np.asarray(getattr(self, name), dtype=float)).ravel().copy()
            except (TypeError, ValueError):
                raise TypeError(f"{name} must be an array of real numbers") from None
            if n is None:
                n = arr.size
                if n == 0:
                    raise ValueError("G* data must hold at least one row")
            elif arr.size != n:
                raise ValueError(f"{name} has {arr.size} values, gap has {n}")
            bad = ~np.isfinite(arr)
            if np.any(bad):
                i = int(np.nonzero(bad)[0][0])
                raise ValueError(f"{name} holds a non-finite value ({arr[i]!r}) at row {i}; drop or fill such rows "
                                 "before fitting")
            if name in ("gap", "frequency", "G_storage_se", "G_loss_se") and np.any(arr <= 0):
                i = int(np.nonzero(arr <= 0)[0][0])
                raise ValueError(f"{name} must be > 0, got {arr[i]!r} at row {i}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        lo, hi = PLAUSIBLE_GAP
        if self.gap.min() < lo or self.gap.max() > hi:
            warnings.warn(ImplausibleUnitsWarning(
                f"gaps range over {self.gap.min():.3g}..{self.gap.max():.3g}, outside the plausible "
                f"{lo:g}..{hi:g} m for a surface-force measurement: are they in nm rather than m? "
                "(every quantity is SI)"), stacklevel=3)
        if np.any(self.G_loss <= 0):
            warnings.warn(ImplausibleUnitsWarning(
                "some G_loss values are <= 0: a passive liquid film dissipates (G'' > 0); check the sign "
                "convention F = -(G' + i G'') h0 e^{i omega t}"), stacklevel=3)

    @classmethod
    def from_frame(cls, df: pd.DataFrame, *, relative_error: float | None = None) -> "GStarData":
        """Build from a DataFrame (e.g. :func:`afm_ehd.analysis.modulus_table` or :func:`afm_ehd.linear_response`).

        Parameters
        ----------
        df : pandas.DataFrame
            Columns ``gap`` or ``mean_gap`` [m], ``frequency`` [Hz],
            ``G_storage``, ``G_loss`` [N/m] and, unless ``relative_error``
            is given, ``G_storage_se``, ``G_loss_se`` [N/m] (a table of an
            older version, with ``G_storage_err``, ``G_loss_err``, is read
            too, with a ``DeprecationWarning``).
        relative_error : float, optional
            Use ``relative_error * |G*|`` as both errors instead of error
            columns (for tables without them, e.g. simulated ones).
        """
        if not isinstance(df, pd.DataFrame):
            raise TypeError(f"df must be a pandas DataFrame, got {type(df).__name__}")
        df = with_renamed_columns(df)
        gap_col = next((c for c in GAP_COLUMNS if c in df.columns), None)
        if gap_col is None:
            raise ValueError(f"G* table needs a gap column (one of {list(GAP_COLUMNS)}) [m]; columns are "
                             f"{list(df.columns)}")
        gap = _column(df, gap_col, "gap [m]")
        freq = _column(df, "frequency", "frequency [Hz]")
        gs = _column(df, "G_storage", "G' [N/m]")
        gl = _column(df, "G_loss", "G'' [N/m]")
        if relative_error is not None:
            rel = float(relative_error)
            if not 0 < rel < 1:
                raise ValueError(f"relative_error must be in (0, 1), got {relative_error!r}")
            es = el = rel * np.hypot(gs, gl)
        else:
            es = _column(df, "G_storage_se", "standard error of G' [N/m]; or pass relative_error")
            el = _column(df, "G_loss_se", "standard error of G'' [N/m]; or pass relative_error")
        return cls(gap, freq, gs, gl, es, el)

    @property
    def G_storage_err(self) -> np.ndarray:
        """Deprecated name of :attr:`G_storage_se` (standard errors end in ``_se``)."""
        deprecated_name("GStarData.G_storage_err", "G_storage_se")
        return self.G_storage_se

    @property
    def G_loss_err(self) -> np.ndarray:
        """Deprecated name of :attr:`G_loss_se` (standard errors end in ``_se``)."""
        deprecated_name("GStarData.G_loss_err", "G_loss_se")
        return self.G_loss_se

    @property
    def size(self) -> int:
        """Number of (gap, frequency) rows."""
        return int(self.gap.size)

    @property
    def frequencies(self) -> np.ndarray:
        """Distinct frequencies [Hz], ascending."""
        return np.unique(self.frequency)

    def frequency_groups(self, rtol: float = 0.02) -> list:
        """Rows recorded at one nominal frequency: ``[(median frequency [Hz], row mask), ...]``, ascending.

        Frequencies estimated from recordings differ in their last digits
        (999.97, 1000.02 Hz for a 1 kHz drive), so exact values would make one
        group per row. Sorted frequencies closer than ``rtol`` (relative) to
        their neighbour form one group.
        """
        f = np.asarray(self.frequency, dtype=float)
        if f.size == 0:
            return []
        order = np.argsort(f)
        fs = f[order]
        breaks = np.nonzero(np.diff(fs) > rtol * fs[1:])[0] + 1
        out = []
        for rows in np.split(order, breaks):
            mask = np.zeros(f.size, dtype=bool)
            mask[rows] = True
            out.append((float(np.median(f[rows])), mask))
        return out

    def to_frame(self) -> pd.DataFrame:
        """The table as a DataFrame (round-trips through :meth:`from_frame`)."""
        return pd.DataFrame({"gap": self.gap, "frequency": self.frequency, "G_storage": self.G_storage,
                             "G_loss": self.G_loss, "G_storage_se": self.G_storage_se,
                             "G_loss_se": self.G_loss_se})
