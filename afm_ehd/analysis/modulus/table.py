"""Batch analysis: many recordings, or the segments of one long recording, into a tidy table."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import pandas as pd
from pandas.core.groupby import DataFrameGroupBy
from afm_ehd._core.progress import tqdm

from ...physics._checks import shown as _shown
from ._checks import _check_choice
from .recording import carried_frequency, get_recording
from .stiffness import complex_modulus
from .transients import find_segments

ERRORS = ("raise", "skip", "record")

ROW_COLUMNS = (
    "mean_gap", "mean_force", "frequency", "frequency_se", "G_storage", "G_loss",
    "G_storage_se", "G_loss_se", "G_cov", "drive_amplitude", "force_amplitude", "thd",
    "drive_thd", "cycles_total", "cycles_used", "cycles_dropped", "first_settled_cycle",
    "method", "drift_order", "n_harmonics", "se_method", "noise_ratio", "frequency_source",
    "clipped_fraction", "settling_chi2",
)
_INT_COLUMNS = ("first_settled_cycle", "cycles_dropped", "drift_order", "n_harmonics")


def _items(recordings: Any) -> Iterable:
    if isinstance(recordings, DataFrameGroupBy):
        attrs = getattr(recordings, "obj", pd.DataFrame()).attrs
        for key, frame in recordings:
            if attrs and not frame.attrs:
                frame = frame.copy()
                frame.attrs.update(attrs)
            yield key, frame
    elif isinstance(recordings, Mapping):
        yield from recordings.items()
    else:
        yield from enumerate(recordings)


def modulus_table(recordings: Iterable[Any] | Mapping[Any, Any] | DataFrameGroupBy, *,
                  key_name: str = "label", errors: str = "raise", progress: bool = False,
                  **kwargs: Any) -> pd.DataFrame:
    """Complex stiffness of many recordings as a tidy DataFrame.

    Parameters
    ----------
    recordings : mapping, iterable or pandas ``DataFrameGroupBy``
        Recordings accepted by :func:`complex_modulus` as a single argument
        (DataFrame, object with ``time``/``apex_height``/``force``, or a
        ``(time, drive, force)`` tuple).  For a mapping or a groupby the keys
        are stored in column ``key_name``; for an iterable, the position is.
        The frequency a recording carries (``Result.scene.motion``,
        ``DataFrame.attrs["frequency"]``, ...; a groupby passes on the parent
        frame's ``attrs``) is used unless ``frequency`` is given.
    key_name : str, default "label"
        Name of the key column.
    errors : {"raise", "skip", "record"}, default "raise"
        What a recording that fails (``ValueError``/``TypeError``) does: stop
        the table, be left out, or give a row with its message in column
        ``error`` (results missing, ``<NA>``).
    progress : bool, default False
        Show a tqdm progress bar.
    **kwargs
        Passed to :func:`complex_modulus` (``frequency``, ``method``, ...).

    Returns
    -------
    pandas.DataFrame
        One row per recording with ``key_name`` and the columns of
        :meth:`ComplexModulus.to_dict` (``mean_gap`` [m], ``frequency`` [Hz],
        ``G_storage``, ``G_loss``, ``G_storage_se``, ``G_loss_se`` [N/m],
        ``thd``, ``cycles_used``, ``first_settled_cycle`` (nullable integer),
        ...), in input order; with ``errors="record"`` also ``error`` (str,
        empty when the row succeeded).
    """
    if isinstance(recordings, (str, bytes, pd.DataFrame)) or not (
            isinstance(recordings, (Iterable, DataFrameGroupBy))):
        raise TypeError(
            "recordings must be a mapping, an iterable of recordings or a DataFrame groupby; "
            f"got {type(recordings).__name__}"
        )
    if not isinstance(key_name, str):
        raise TypeError(f"key_name must be a str; got {_shown(key_name)}")
    if key_name in ROW_COLUMNS or key_name == "error":
        raise ValueError(f"key_name = {_shown(key_name)} would overwrite a result column; choose a name not in "
                         f"{list(ROW_COLUMNS) + ['error']}")
    _check_choice(errors, "errors", ERRORS)
    rows = []
    for key, rec in tqdm(_items(recordings), disable=not progress, desc="modulus_table"):
        try:
            res = complex_modulus(rec, **kwargs)
        except (ValueError, TypeError) as exc:
            if errors == "raise":
                raise type(exc)(f"recording {_shown(key)}: {exc}") from exc
            if errors == "record":
                rows.append({key_name: key, "error": f"{type(exc).__name__}: {exc}"})
            continue
        row = {key_name: key, **res.to_dict()}
        if errors == "record":
            row["error"] = ""
        rows.append(row)
    columns = [key_name] + list(ROW_COLUMNS) + (["error"] if errors == "record" else [])
    table = pd.DataFrame(rows, columns=columns)
    for c in _INT_COLUMNS:
        table[c] = table[c].astype("Int64")
    if errors != "record":
        table["cycles_dropped"] = table["cycles_dropped"].astype("int64")
    return table


def segment_table(time: Any, drive: Any = None, force: Any = None, frequency: float | None = None, *,
                  columns: Mapping[str, str] | None = None, nan_policy: str = "omit",
                  segment_options: Mapping[str, Any] | None = None, errors: str = "record",
                  **kwargs: Any) -> pd.DataFrame:
    """Split a long recording with :func:`find_segments` and analyse every segment.

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus`.
    frequency : float, optional
        Drive frequency [Hz]; carried by the recording or estimated from the
        drive's derivative over the whole record if omitted, and then used
        for every segment.
    columns, nan_policy
        As in :func:`complex_modulus` (non-finite samples omitted by default).
    segment_options : mapping, optional
        Keyword arguments of :func:`find_segments` (``min_cycles``, ...).
    errors : {"raise", "skip", "record"}, default "record"
        As in :func:`modulus_table`.
    **kwargs
        Passed to :func:`complex_modulus` for each segment.

    Returns
    -------
    pandas.DataFrame
        The :func:`modulus_table` columns with ``segment`` (number),
        ``t_start``, ``t_stop`` [s] and ``segment_mean_drive`` [m]; each
        row's ``mean_gap`` [m] is that of its fit.
    """
    t, h, F, _ = get_recording(time, drive, force, columns, nan_policy=nan_policy)
    if frequency is None and drive is None and force is None:
        frequency = carried_frequency(time)
    segs = find_segments(t, h, F, frequency, nan_policy="raise", **dict(segment_options or {}))
    if frequency is None and segs:
        from .frequency import _estimate_frequency

        longest = max(segs, key=lambda s: s.stop - s.start)
        sl = slice(longest.start, longest.stop)
        frequency = _estimate_frequency(t[sl], h[sl], 1, "drive").frequency
    recs = {s.number: (t[s.start:s.stop], h[s.start:s.stop], F[s.start:s.stop]) for s in segs}
    table = modulus_table(recs, key_name="segment", errors=errors, frequency=frequency, **kwargs)
    info = pd.DataFrame({"segment": [s.number for s in segs], "t_start": [s.t_start for s in segs],
                         "t_stop": [s.t_stop for s in segs],
                         "segment_mean_drive": [s.mean_drive for s in segs]})
    out = info.merge(table, on="segment", how="inner")
    return out.reset_index(drop=True)
