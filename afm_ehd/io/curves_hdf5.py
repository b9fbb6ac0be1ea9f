"""The package's HDF5 layout for force curves (many curves per file, exact round trip).

Layout (format ``afm_ehd.force_curves``, version 1)::

    /                       attrs: format = "afm_ehd.force_curves", version = 1,
                                   n_curves, shape = JSON [nx, ny] or "null"
    /info                   n variable-length UTF-8 strings: one JSON record per
                            curve (metadata, column order, raw columns, history, units)
    /columns/<name>/data    every curve holding column <name>, concatenated
                            (float64; int8 for "segment")
    /columns/<name>/length  int64, one entry per curve: its number of samples,
                            0 when the curve lacks the column

Floats are stored as float64 and JSON numbers with Python's shortest
round-trip repr, so reading gives back the same arrays and metadata bit for
bit. Version 2 files carry checksums (:mod:`afm_ehd.io.checksums`: HDF5 1.8
headers, Fletcher-32 on the columns, the root's ``digest`` over everything),
checked on every read; version 1 files (none) are still read. Files
written since issue 30's hang (still version 2: older readers read them)
start with a 512-byte HDF5 user block holding the SHA-256 of the rest of the
file, checked before HDF5 opens it (:func:`~afm_ehd.io.checksums.check_userblock`). Concatenated columns keep a 4096-curve map to a few dozen datasets,
which is what makes reading fast.
"""
from __future__ import annotations

import json
import os

import numpy as np

from ._files import check_new_path
from .checksums import (DATASET, LIBVER, USERBLOCK, ChecksumError, check_hdf5, hdf5_format, open_hdf5, seal_hdf5,
                        seal_userblock)
from ..measurements import ForceCurve, ForceMap

__all__ = ["FORMAT", "VERSION", "write_curves_hdf5", "read_curves_hdf5", "is_curves_hdf5"]

FORMAT = "afm_ehd.force_curves"
VERSION = 2


def _as_map(curves) -> ForceMap:
    if isinstance(curves, ForceMap):
        return curves
    if isinstance(curves, ForceCurve):
        return ForceMap([curves])
    return ForceMap(curves)


def write_curves_hdf5(curves, path, *, overwrite: bool = False) -> None:
    """Write a curve, a list of curves or a :class:`ForceMap` to ``path``.

    Raises FileExistsError if ``path`` exists and ``overwrite`` is false. The
    file is written to a temporary name and renamed, so a crash never leaves
    a half-written file under ``path``.
    """
    import h5py

    fmap = _as_map(curves)
    path = check_new_path(path, overwrite)
    names = []
    for c in fmap:
        names.extend(k for k in c.columns if k not in names)
    tmp = path + ".tmp"
    with h5py.File(tmp, "w", libver=LIBVER, userblock_size=USERBLOCK) as f:
        f.attrs["format"] = FORMAT
        f.attrs["version"] = VERSION
        f.attrs["n_curves"] = len(fmap)
        f.attrs["shape"] = json.dumps(list(fmap.shape) if fmap.shape else None)
        f.create_dataset("info", data=[json.dumps(c.info(), allow_nan=False) for c in fmap],
                         dtype=h5py.string_dtype("utf-8"))
        grp = f.create_group("columns")
        for name in names:
            parts = [c[name] for c in fmap if name in c]
            lengths = np.array([len(c) if name in c else 0 for c in fmap], dtype=np.int64)
            g = grp.create_group(name)
            data = np.concatenate(parts).astype(np.int8 if name == "segment" else np.float64)
            g.create_dataset("data", data=data, chunks=True if data.size else None, **(DATASET if data.size else {}))
            g.create_dataset("length", data=lengths, chunks=True if lengths.size else None,
                             **(DATASET if lengths.size else {}))
        seal_hdf5(f)
    seal_userblock(tmp)
    os.replace(tmp, path)


def is_curves_hdf5(path) -> bool:
    """True if ``path`` is an HDF5 file in this layout (ChecksumError if its user-block SHA-256 does not match:
    HDF5 is not let near a damaged file)."""
    import h5py

    return hdf5_format(h5py, path) == FORMAT


def read_curves_hdf5(path) -> ForceMap:
    """Read a file written by :func:`write_curves_hdf5`.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        The file is HDF5 but not in this layout (or a newer version), or is
        damaged (:class:`~afm_ehd.io.checksums.ChecksumError`: its content does
        not match its checksums; lengths that do not add up).
    """
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such force-curve file: {path}")
    with open_hdf5(h5py, path, "force-curve") as f:
        try:
            return _read(f, path)
        except ChecksumError:
            raise
        except (OSError, RuntimeError, KeyError, TypeError, IndexError) as exc:  # structures HDF5 cannot read
            raise ChecksumError(path, f"HDF5 cannot read it ({type(exc).__name__}: {exc})") from None



def _read(f, path):
    if f.attrs.get("format") != FORMAT:
        raise ValueError(f"{path} is not an afm_ehd force-curve file (format attribute "
                         f"{f.attrs.get('format')!r}); simulation results are read with afm_ehd.read_result")
    if int(f.attrs["version"]) > VERSION:
        raise ValueError(f"{path} has force-curve format version {int(f.attrs['version'])}; this afm_ehd reads "
                         f"up to {VERSION}: upgrade afm_ehd")
    if int(f.attrs["version"]) >= 2:
        check_hdf5(f, path)
    infos = [json.loads(s) for s in f["info"].asstr()[()]]
    shape = json.loads(f.attrs["shape"])
    columns = [{} for _ in infos]
    for name, g in f["columns"].items():
        data = g["data"][()]
        lengths = g["length"][()]
        if lengths.size != len(infos) or lengths.sum() != data.size:
            raise ValueError(f"{path}: column {name!r} is damaged ({data.size} samples, lengths add up to "
                             f"{int(lengths.sum())} over {lengths.size} curves for {len(infos)} records)")
        stops = np.cumsum(lengths)
        for i, (a, b) in enumerate(zip(stops - lengths, stops)):
            if b > a:
                columns[i][name] = data[a:b]
    curves = [ForceCurve.from_info(info, cols) for info, cols in zip(infos, columns)]
    return ForceMap(curves, shape)
