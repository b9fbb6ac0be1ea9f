"""The result file format: its name, version, storage options and attribute digest.

Version history:

1. float64 series, variable-length UTF-8 ``regime``, no checksums.
2. (current) every dataset with HDF5's Fletcher-32 checksum filter, so a
   changed byte in a stored value is refused when it is read; ``regime`` as
   fixed-length ASCII (variable-length strings live in a heap that no filter
   covers); HDF5 1.8 object headers and superblock, whose own checksums
   cover the attributes (not 1.10's, whose "open for writing" flag would
   make a crashed run's file unreadable); and a ``digest`` attribute: the SHA-256 of every other
   attribute, so a consistent-looking edit of an attribute (a shortened
   ``component_names``) is refused too.
"""
from __future__ import annotations

import hashlib
import json
import math

import numpy as np

FORMAT = "afm_ehd.result"
FORMAT_VERSION = 2
#: h5py library-version bounds of new files: 1.8 object headers carry checksums
LIBVER = ("v108", "v108")
REGIME_DTYPE = "S7"  # "rigid", "one-way", "two-way"
#: Scene JSON longer than this [characters] goes to the dataset /scene (attributes hold at most 64 kB)
MAX_SCENE_ATTR = 32_000
SCENE_IN_DATASET = "@dataset /scene"
#: Attributes of the root group covered by ``digest`` (``stats`` once complete).
ROOT_ATTRS = ("format", "format_version", "afm_ehd_version", "scene", "component_names", "n_samples", "complete",
              "created", "last_write", "stats")


def _plain(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", errors="replace")
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return repr(v) if not math.isfinite(v) else v.hex()
    if isinstance(v, str):
        return v
    raise TypeError(f"unexpected attribute value {v!r} of type {type(v).__name__}")


def digest(root_attrs, n_profiles=None) -> str:
    """SHA-256 (hex) of the covered attributes, in a canonical form independent of HDF5's storage."""
    covered = {k: _plain(root_attrs[k]) for k in ROOT_ATTRS if k in root_attrs}
    if n_profiles is not None:
        covered["profiles/n_profiles"] = _plain(n_profiles)
    text = json.dumps(covered, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
