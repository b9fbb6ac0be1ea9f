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

from .checksums import LIBVER, attrs_digest

__all__ = ["FORMAT", "FORMAT_VERSION", "LIBVER", "digest"]

FORMAT = "afm_ehd.result"
FORMAT_VERSION = 2
REGIME_DTYPE = "S7"  # "rigid", "one-way", "two-way"
#: Scene JSON longer than this [characters] goes to the dataset /scene (attributes hold at most 64 kB)
MAX_SCENE_ATTR = 32_000
SCENE_IN_DATASET = "@dataset /scene"
#: Attributes of the root group covered by ``digest`` (``stats`` once complete).
ROOT_ATTRS = ("format", "format_version", "afm_ehd_version", "scene", "component_names", "n_samples", "complete",
              "created", "last_write", "stats")


def digest(root_attrs, n_profiles=None) -> str:
    """SHA-256 (hex) of the covered attributes, in a canonical form independent of HDF5's storage
    (:func:`afm_ehd.io.checksums.attrs_digest`, the mechanism of every file afm_ehd writes)."""
    covered = {k: root_attrs[k] for k in ROOT_ATTRS if k in root_attrs}
    if n_profiles is not None:
        covered["profiles/n_profiles"] = n_profiles
    return attrs_digest(covered)
