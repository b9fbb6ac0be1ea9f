"""Static force laws (:class:`~afm_ehd.measurements.StaticForceLaw`) in an HDF5 file, exact round trip.

Layout (``afm_ehd.force_laws``, version 1)::

    /                  attrs: format = "afm_ehd.force_laws", version = 1, n_laws,
                              settings = JSON (how the laws were made, free form)
    /laws/<i>          one group per law, i = 0, 1, ... in the order written
        attrs          curve, segment, zero (str); radius [m], correlation_length [samples],
                       separation_se [m] (float); excluded (int); source = JSON (free form)
        separation     float64 (n,)  D [m]
        force          float64 (n,)  F_s [N], repulsive positive
        force_se       float64 (n,)  standard error of F_s [N]
        random_se      float64 (n,)  its sample-to-sample part [N]      (only if the law has it)
        systematic     float64 (n, m) shared error sources [N]           (only if the law has them)

The file is written under a temporary name and renamed, so a crash never
leaves half a file under the name asked for. Version 2 files carry checksums
(:mod:`afm_ehd.io.checksums`: HDF5 1.8 headers, Fletcher-32 on every array,
the root's ``digest`` over everything), checked on every read. Files written
since issue 30's hang (still version 2: older readers read them) start
with a 512-byte HDF5 user block holding the SHA-256 of the rest of the
file, checked before HDF5 opens it
(:func:`~afm_ehd.io.checksums.check_userblock`).
"""
from __future__ import annotations

import json
import os

import numpy as np

from ._files import check_new_path
from .checksums import (DATASET, LIBVER, USERBLOCK, ChecksumError, check_hdf5, hdf5_format, open_hdf5, seal_hdf5,
                        seal_userblock)

__all__ = ["FORCE_LAWS_FORMAT", "write_force_laws", "read_force_laws", "is_force_laws_hdf5"]

FORCE_LAWS_FORMAT = "afm_ehd.force_laws"
_VERSION = 2


def write_force_laws(laws, path, *, overwrite: bool = False, settings=None, sources=None) -> None:
    """Write static force laws to an HDF5 file (layout in the module docstring).

    Parameters
    ----------
    laws : sequence of StaticForceLaw
    path : str or path
    overwrite : bool
        Replace an existing file (else FileExistsError).
    settings : dict, optional
        JSON-able record of how the laws were made (stored as the root's ``settings``).
    sources : sequence of dict, optional
        One JSON-able record per law (e.g. the source file), stored as its ``source``.
    """
    import h5py

    from ..measurements.force_law import StaticForceLaw

    laws = list(laws)
    for i, law in enumerate(laws):
        if not isinstance(law, StaticForceLaw):
            raise TypeError(f"laws[{i}] must be a StaticForceLaw, got {type(law).__name__}")
    if sources is not None and len(sources) != len(laws):
        raise ValueError(f"sources must hold one record per law ({len(laws)}), got {len(sources)}")
    path = check_new_path(path, overwrite)
    tmp = f"{path}.partial-{os.getpid()}"
    try:
        with h5py.File(tmp, "w", libver=LIBVER, userblock_size=USERBLOCK) as f:
            f.attrs["format"] = FORCE_LAWS_FORMAT
            f.attrs["version"] = _VERSION
            f.attrs["n_laws"] = len(laws)
            f.attrs["settings"] = json.dumps(settings or {}, allow_nan=False)
            grp = f.create_group("laws")
            for i, law in enumerate(laws):
                g = grp.create_group(str(i))
                for name in ("curve", "segment", "zero"):
                    g.attrs[name] = str(getattr(law, name))
                for name in ("radius", "correlation_length", "separation_se"):
                    g.attrs[name] = float(getattr(law, name))
                g.attrs["excluded"] = int(law.excluded)
                g.attrs["source"] = json.dumps(sources[i] if sources is not None else {}, allow_nan=False)
                for name in ("separation", "force", "force_se", "random_se", "systematic"):
                    value = getattr(law, name)
                    if value is not None:
                        a = np.asarray(value, dtype=np.float64)
                        g.create_dataset(name, data=a, chunks=True if a.size else None, **(DATASET if a.size else {}))
            seal_hdf5(f)
        seal_userblock(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def is_force_laws_hdf5(path) -> bool:
    """True if ``path`` is an HDF5 file of this layout (ChecksumError if its user-block SHA-256 does not match:
    HDF5 is not let near a damaged file)."""
    import h5py

    return hdf5_format(h5py, path) == FORCE_LAWS_FORMAT


def read_force_laws(path, *, with_info: bool = False):
    """Read the laws written by :func:`write_force_laws`.

    Returns
    -------
    list of StaticForceLaw
        In the order written; with ``with_info`` also ``(settings, sources)``.

    Raises
    ------
    FileNotFoundError, ValueError
        No such file; not a force-law file or a newer version; damaged
        (:class:`~afm_ehd.io.checksums.ChecksumError`: its content does not
        match its checksums).
    """
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such force-law file: {path}")
    with open_hdf5(h5py, path, "force-law") as f:
        try:
            return _read(f, path, with_info)
        except ChecksumError:
            raise
        except (OSError, RuntimeError, KeyError, TypeError, IndexError) as exc:  # structures HDF5 cannot read
            raise ChecksumError(path, f"HDF5 cannot read it ({type(exc).__name__}: {exc})") from None



def _read(f, path, with_info):
    from ..measurements.force_law import StaticForceLaw

    fmt = f.attrs.get("format")
    if fmt != FORCE_LAWS_FORMAT:
        raise ValueError(f"{path} is not a force-law file (format {fmt!r}, expected {FORCE_LAWS_FORMAT!r})")
    version = int(f.attrs["version"])
    if version > _VERSION:
        raise ValueError(f"{path}: force-law file version {version} is newer than this afm_ehd reads "
                         f"({_VERSION}); update afm_ehd")
    if version >= 2:
        check_hdf5(f, path)
    settings = json.loads(f.attrs["settings"])
    laws, sources = [], []
    for i in range(int(f.attrs["n_laws"])):
        g = f["laws"][str(i)]
        arr = {k: (g[k][()] if k in g else None)
               for k in ("separation", "force", "force_se", "random_se", "systematic")}
        laws.append(StaticForceLaw(arr["separation"], arr["force"], arr["force_se"], str(g.attrs["segment"]),
                                   float(g.attrs["radius"]), float(g.attrs["correlation_length"]),
                                   float(g.attrs["separation_se"]), str(g.attrs["zero"]),
                                   int(g.attrs["excluded"]), str(g.attrs["curve"]), arr["random_se"],
                                   arr["systematic"]))
        sources.append(json.loads(g.attrs["source"]))
    return (laws, settings, sources) if with_info else laws
