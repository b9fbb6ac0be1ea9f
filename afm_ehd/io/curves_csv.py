"""The package's CSV layout for force curves (many curves per file, exact round trip).

Layout (format version 1)::

    # afm_ehd sha256: <hex>               (SHA-256 of the rest of the file, checked on reading)
    # afm_ehd force curves, format 1
    # shape: null                         (or [nx, ny] for a force map)
    # curve 0: {JSON record: metadata, column order, raw columns, history, units}
    # curve 1: {...}
    curve,segment,time,base_height,deflection,...
    0,approach,0.0,1.2e-06,3.1e-10,...

One row per sample; ``curve`` is the curve's position in the file,
``segment`` its name (approach, dwell, retract). A cell is empty when that
curve lacks the column. Numbers are written with Python's shortest
round-trip repr and read back with a round-trip parser, so arrays come back
bit for bit. Units are in each curve's record (SI: s, m, N, V).
"""
from __future__ import annotations

import io
import json
import os

import numpy as np

from ._files import check_new_path
from .checksums import TEXT_PREFIX, read_text, seal_text
from ..measurements import SEGMENT_NAMES, ForceCurve, ForceMap
from .curves_hdf5 import _as_map

__all__ = ["MAGIC", "write_curves_csv", "read_curves_csv", "is_curves_csv"]

MAGIC = "# afm_ehd force curves, format 1"


def write_curves_csv(curves, path, *, overwrite: bool = False) -> None:
    """Write a curve, a list of curves or a :class:`ForceMap` to ``path`` (see the module docstring)."""
    import pandas as pd

    fmap = _as_map(curves)
    path = check_new_path(path, overwrite)
    names = []
    for c in fmap:
        names.extend(k for k in c.columns if k not in names and k != "segment")
    frames = []
    for i, c in enumerate(fmap):
        cols = {"curve": np.full(len(c), i), "segment": np.asarray(SEGMENT_NAMES)[c["segment"]]}
        for k in names:
            cols[k] = c[k] if k in c else np.full(len(c), np.nan)
        frames.append(pd.DataFrame(cols))
    table = pd.concat(frames, ignore_index=True)
    tmp = path + ".tmp"
    lines = [MAGIC, f"# shape: {json.dumps(list(fmap.shape) if fmap.shape else None)}"]
    lines += [f"# curve {i}: {json.dumps(c.info(), allow_nan=False)}" for i, c in enumerate(fmap)]
    # float_format=None writes repr(float): the shortest string that reads back to the same double
    body = "\n".join(lines) + "\n" + table.to_csv(index=False, na_rep="", lineterminator="\n")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        fh.write(seal_text(body))      # a first line with the SHA-256 of the rest, checked on reading
    os.replace(tmp, path)


def is_curves_csv(path) -> bool:
    """True if ``path`` starts with this layout's first line."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            first = fh.readline()
            if first.startswith(TEXT_PREFIX):
                first = fh.readline()
            return first.rstrip("\r\n") == MAGIC
    except OSError:
        return False


def read_curves_csv(path) -> ForceMap:
    """Read a file written by :func:`write_curves_csv`.

    Raises FileNotFoundError, or ValueError for a file not in this layout,
    whose records and rows disagree, or whose content does not match the
    SHA-256 on its first line (:class:`~afm_ehd.io.checksums.ChecksumError`;
    a file without that line, from an earlier afm_ehd or made by hand, is
    read unchecked).
    """
    import pandas as pd

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such force-curve file: {path}")
    infos = []
    text = read_text(path)
    with io.StringIO(text) as fh:
        if fh.readline().rstrip("\r\n") != MAGIC:
            raise ValueError(f"{path} is not an afm_ehd force-curve CSV file (first line must be {MAGIC!r})")
        header = 1
        shape = None
        for line in fh:
            if not line.startswith("#"):
                break
            header += 1
            body = line[1:].strip()
            if body.startswith("shape:"):
                shape = json.loads(body[6:])
            elif body.startswith("curve "):
                idx, rec = body[6:].split(":", 1)
                if int(idx) != len(infos):
                    raise ValueError(f"{path}: curve records out of order at line {header}")
                infos.append(json.loads(rec))
    # pandas >= 3 parses round-trip by default and deprecates the option
    precision = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    table = pd.read_csv(io.StringIO(text), skiprows=header, keep_default_na=False, na_values=[""], dtype={"segment": str},
                        **precision)
    codes = {n: i for i, n in enumerate(SEGMENT_NAMES)}
    curves = []
    for i, (key, rows) in enumerate(table.groupby("curve", sort=True)):
        if key != i or i >= len(infos):
            raise ValueError(f"{path}: rows for curve {key} have no matching record")
        cols = {}
        for name in infos[i]["columns"]:
            if name == "segment":
                cols[name] = np.array([codes[s] for s in rows["segment"]], dtype=np.int8)
            else:
                cols[name] = rows[name].to_numpy(dtype=np.float64)
        curves.append(ForceCurve.from_info(infos[i], cols))
    if len(curves) != len(infos):
        raise ValueError(f"{path}: {len(infos)} curve records but rows for {len(curves)} curves")
    return ForceMap(curves, shape)
