"""Renamed names: the deprecated alias of an attribute, and table columns read under their old names.

Standard errors end in ``_se`` (docs/design.md, "Names"); the G* chain called
them ``_err`` until it was renamed, so tables written by older versions, and
scripts reading the old attribute names, keep working with a
``DeprecationWarning`` that says what to use instead. Likewise durations are
``wall_time``: the batch records called theirs ``elapsed``.
"""
from __future__ import annotations

import warnings
from typing import Any

#: standard-error columns of the G* chain (modulus tables, G* tables): old name -> new name
SE_COLUMNS_RENAMED = {"frequency_err": "frequency_se", "G_storage_err": "G_storage_se", "G_loss_err": "G_loss_se"}


def deprecated_name(old: str, new: str, stacklevel: int = 3, *, what: str = "standard errors end in _se") -> None:
    """Warn that the attribute ``old`` is deprecated in favour of ``new``.

    ``stacklevel`` counts from this function: the default 3 names the line
    that read the attribute when it is called from the alias's property.
    ``what``: the naming rule of docs/design.md's Names the new name follows.
    """
    warnings.warn(f"{old} is deprecated and will be removed; use {new} ({what}, "
                  "docs/design.md 'Names')", DeprecationWarning, stacklevel=stacklevel)


def with_renamed_columns(df: Any, renames: dict[str, str] = SE_COLUMNS_RENAMED, *, source: str = "the table",
                         stacklevel: int = 3) -> Any:
    """``df`` with the columns named as in ``renames`` (old -> new), warning when any old name was read.

    An old column is renamed only when its new name is absent (a table that has
    both keeps both and is read by the new names).  ``df`` itself is never
    modified: a renamed copy is returned, or ``df`` when nothing is renamed.

    Parameters
    ----------
    df : pandas.DataFrame
        The table as read (from a file or built by a script).
    renames : dict, optional
        Old name -> new name; by default the G* chain's standard errors.
    source : str, default "the table"
        What the warning calls the table (a file's path).
    stacklevel : int, default 3
        As in :func:`warnings.warn`, counted from this function.
    """
    found = {old: new for old, new in renames.items() if old in df.columns and new not in df.columns}
    if not found:
        return df
    warnings.warn(f"{source}: its columns {list(df.columns)} use the deprecated names "
                  f"{', '.join(f'{o} (now {n})' for o, n in found.items())}; they are read under the new names "
                  "(standard errors end in _se, docs/design.md 'Names'): rename them in the file",
                  DeprecationWarning, stacklevel=stacklevel)
    return df.rename(columns=found)
