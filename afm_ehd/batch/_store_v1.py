"""Reading the batch stores of format 1 (one HDF5 file, one group per task) to convert them (:meth:`BatchStore.salvage`).

A format-1 record is ``/tasks/<key>`` with the record's arrays as datasets
and its JSON part, status and error as attributes, committed by a ``sha256``
attribute written last. Records whose SHA-256 matches are copied; the rest,
and everything HDF5 cannot read, is reported as lost.
"""
from __future__ import annotations

import hashlib
import json
import math
import os

import numpy as np

from ._frames import Damage


def _open(path):
    # through io's opener, as every HDF5 file afm_ehd reads: the user-block checksum checked before HDF5 parses a
    # file (a format-1 store has none), and a file HDF5 cannot open named with its size rather than h5py's raw error
    import h5py

    from ..io.checksums import open_hdf5

    return open_hdf5(h5py, os.fspath(path), "batch-store")


def is_v1(path) -> bool:
    try:
        with _open(path) as fh:
            fmt = fh.attrs.get("format")
            return (fmt.decode() if isinstance(fmt, bytes) else fmt) == "afm_ehd.batch"
    except (OSError, RuntimeError, KeyError, ValueError):
        return False


def _str(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def _digest(arrays: dict, meta_json: str, status: str, error_type: str, error_message: str) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    for part in (meta_json, status, error_type, error_message):
        h.update(b"\0" + part.encode())
    return h.hexdigest()


def _read_array(group, name):
    ds = group[name]
    a = ds[()]
    if ds.attrs.get("unicode", False):
        a = np.char.decode(a, "utf-8")
    return a


def salvage_v1(source: str, target: str, store_cls):
    """Copy the committed records of the format-1 store ``source`` into a new store ``target`` (a SalvageReport)."""
    from .store import SalvageReport

    lost, damage, order = [], [], []
    with _open(source) as fh, store_cls.open(target, "a") as dst:
        try:
            names = list(fh["tasks"])
        except (OSError, RuntimeError, KeyError) as exc:
            names = []
            damage.append(Damage(0, 0, None, f"the list of records cannot be read ({exc})"))
        records = []
        for name in names:
            try:
                g = fh["tasks"][name]
                a = g.attrs
                arrays = {k: _read_array(g, k) for k in g}
                if _digest(arrays, _str(a["meta"]), _str(a["status"]), _str(a["error_type"]),
                           _str(a["error_message"])) != _str(a["sha256"]):
                    raise ValueError("SHA-256 mismatch")
                records.append((int(a["seq"]) if "seq" in a else -1, float(a["stored_at"]), name, a, arrays))
            except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:
                lost.append(name)
                damage.append(Damage(0, 0, name, f"format-1 record unreadable ({type(exc).__name__}: {exc})"))
        for _, _, name, a, arrays in sorted(records, key=lambda r: (r[1], r[0])):
            dst.write(name, kind=_str(a["kind"]), label=_str(a["label"]), params=json.loads(_str(a["params"])),
                      options=json.loads(_str(a["options"])), status=_str(a["status"]),
                      record={**arrays, **json.loads(_str(a["meta"])), "timing": json.loads(_str(a["timing"]))},
                      error_type=_str(a["error_type"]), error_message=_str(a["error_message"]),
                      traceback=_str(a["traceback"]), wall_time=float(a["elapsed"]),
                      cpu_time=float(a.get("cpu_time", math.nan)), worker=_str(a["worker"]),
                      peak_rss=float(a["peak_rss"]), warnings=json.loads(_str(a["warnings"])))
            order.append(name)
        return SalvageReport(source, target, order, sorted(lost), damage)
