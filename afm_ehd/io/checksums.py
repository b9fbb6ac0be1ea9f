"""Checksums of the files afm_ehd writes: one mechanism, checked on every read.

HDF5 files (results, force curves, force laws) are written with

- HDF5 1.8 object headers and superblock (:data:`LIBVER`), whose own
  checksums cover the file's structure and attributes;
- a Fletcher-32 checksum on every chunk of every numeric dataset
  (:data:`DATASET`), so HDF5 refuses a changed byte of a stored value;
- in files written at once (force curves, force laws), a 512-byte HDF5 user
  block holding the SHA-256 of every byte after it (:data:`USERBLOCK`,
  :func:`seal_userblock`), checked before HDF5 parses anything
  (:func:`check_userblock`): HDF5's own parser can loop forever on a damaged
  file (64 zeroed bytes in a force-law file's root attributes did), so the
  checks below, which HDF5 has to read first, cannot be the only ones;
- a ``digest`` attribute of the root group, written last: the SHA-256 of a
  canonical form of what the file holds. A file written at once (force
  curves, force laws) covers everything in it (:func:`seal_hdf5`,
  :func:`check_hdf5`: names, attributes and every dataset's values, the
  variable-length strings no filter covers included); a result file, which
  grows by appends, covers its attributes (:func:`attrs_digest`), its data
  being covered by the Fletcher-32 checksums.

Text files carry the SHA-256 of their content too. A file in afm_ehd's own
layout (force curves as CSV) has it on its first line, ``# afm_ehd sha256:
<hex>``, covering the rest (:func:`seal_text`, :func:`check_text`); a fit's
JSON has it as the member ``"sha256"`` over the canonical form of the others
(:func:`seal_json`, :func:`check_json`); a table or report meant for other
programs (the CLI's CSV tables, fit reports) stays as it is, with its
checksum beside it in ``<name>.sha256`` in the format of ``sha256sum``
(:func:`write_with_sidecar`, :func:`check_sidecar`; ``sha256sum -c
<name>.sha256`` checks it too). A file whose content does not match raises
:class:`ChecksumError` naming the file; a file without a checksum (made by
hand or by another program) is read as it is.
"""
from __future__ import annotations

import hashlib
import json
import math
import os

import numpy as np

from .._core.errors import AfmEhdError

__all__ = ["ChecksumError", "LIBVER", "DATASET", "attrs_digest", "tree_digest", "seal_hdf5", "check_hdf5",
           "seal_text", "check_text", "read_text", "seal_json", "check_json", "read_json", "read_table", "TEXT_PREFIX",
           "write_with_sidecar", "check_sidecar", "sidecar", "open_hdf5", "USERBLOCK", "USERBLOCK_PREFIX",
           "seal_userblock", "check_userblock", "hdf5_format"]

#: h5py library-version bounds of new files: 1.8 object headers carry checksums
LIBVER = ("v108", "v108")
#: create_dataset options of every numeric dataset
DATASET = {"fletcher32": True}
TEXT_PREFIX = "# afm_ehd sha256: "
#: user-block size of the HDF5 files written at once (h5py.File(..., userblock_size=USERBLOCK))
USERBLOCK = 512
#: the user block's record: this, the SHA-256 (hex) of the bytes after the user block, "\n", then NUL bytes
USERBLOCK_PREFIX = b"afm_ehd sha256 v1 "
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class ChecksumError(AfmEhdError, ValueError):
    """A file afm_ehd wrote whose content no longer matches its checksum (damaged, truncated or edited)."""

    def __init__(self, path, detail: str):
        super().__init__(f"{path} is damaged: {detail}. The file was changed after afm_ehd wrote it (a bad disk or "
                         "copy, a truncated download, an edit); write it again or use a backup")
        self.path = str(path)


def plain(v):
    """A canonical JSON-able form of an HDF5 attribute value (floats exactly, as hex)."""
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
    if isinstance(v, np.ndarray):
        return [v.dtype.str, list(v.shape), [plain(x) for x in v.ravel().tolist()]]
    raise TypeError(f"unexpected attribute value {v!r} of type {type(v).__name__}")


def attrs_digest(covered: dict) -> str:
    """SHA-256 (hex) of attribute values (name -> value), independent of how HDF5 stores them."""
    text = json.dumps({k: plain(v) for k, v in covered.items()}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def tree_digest(f) -> str:
    """SHA-256 (hex) of everything in the open HDF5 file ``f`` but the root's ``digest``: every group's and
    dataset's name and attributes, every dataset's type, shape and values."""
    import h5py

    names = [""]
    f.visit(names.append)
    h = hashlib.sha256()
    for name in sorted(names):
        obj = f[name] if name else f
        attrs = {k: plain(obj.attrs[k]) for k in obj.attrs if name or k != "digest"}
        kind = "dataset" if isinstance(obj, h5py.Dataset) else "group"
        h.update(json.dumps([name, kind, attrs], sort_keys=True, separators=(",", ":")).encode() + b"\0")
        if kind == "dataset":
            a = obj[()]
            if isinstance(a, np.ndarray) and a.dtype.kind == "O":   # variable-length strings
                parts = [x if isinstance(x, bytes) else str(x).encode("utf-8") for x in a.ravel()]
                h.update(json.dumps([list(a.shape), [len(p) for p in parts]]).encode())
                h.update(b"".join(parts))
            else:
                a = np.asarray(a)
                h.update(f"{a.dtype.str}{list(a.shape)}".encode())
                h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def seal_hdf5(f) -> None:
    """Store :func:`tree_digest` as the root's ``digest`` (the last thing written to a file written at once)."""
    f.attrs["digest"] = tree_digest(f)


def check_hdf5(f, path) -> None:
    """ChecksumError unless ``f``'s content matches its ``digest`` (and every chunk its Fletcher-32)."""
    stored = f.attrs.get("digest")
    if isinstance(stored, bytes):
        stored = stored.decode(errors="replace")
    if not isinstance(stored, str):
        raise ChecksumError(path, "its checksum (attribute digest) is missing")
    try:
        actual = tree_digest(f)
    except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:  # fletcher32, broken structures
        raise ChecksumError(path, f"HDF5 cannot read it back ({type(exc).__name__}: {exc})") from None
    if actual != stored:
        raise ChecksumError(path, "its content does not match its SHA-256 checksum")


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def seal_text(body: str) -> str:
    """``body`` with a first line holding its SHA-256."""
    return f"{TEXT_PREFIX}{_sha(body)}\n{body}"


def check_text(text, path) -> str:
    """The body of a text file written with :func:`seal_text` (checked), or ``text`` if it carries no checksum.

    ``text`` may be the file's bytes: the checksum is then checked before they are decoded, so a damaged byte is
    reported as damage, not as a decoding error.
    """
    raw = text if isinstance(text, bytes) else text.encode("utf-8")
    prefix = TEXT_PREFIX.encode()
    if raw.startswith(prefix):
        first, sep, body = raw.partition(b"\n")
        if not sep or first[len(prefix):].strip() != hashlib.sha256(body).hexdigest().encode():
            raise ChecksumError(path, "its content does not match the SHA-256 on its first line")
    else:
        body = raw
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ChecksumError(path, f"it is not UTF-8 text ({exc})") from None


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def seal_json(obj: dict) -> dict:
    """``obj`` with a ``"sha256"`` member: the SHA-256 of the canonical JSON of the others."""
    return {**obj, "sha256": _sha(_canonical(obj))}


def check_json(obj, path) -> dict:
    """``obj`` without its ``"sha256"`` (checked); ``obj`` itself if it has none."""
    if not isinstance(obj, dict) or "sha256" not in obj:
        return obj
    rest = {k: v for k, v in obj.items() if k != "sha256"}
    if obj["sha256"] != _sha(_canonical(rest)):
        raise ChecksumError(path, "its content does not match its SHA-256 (member sha256)")
    return rest


def read_text(path) -> str:
    """The content of a text file afm_ehd wrote, checked (:func:`check_text`; a file without a checksum as it is)."""
    with open(path, "rb") as fh:
        return check_text(fh.read(), path)


def read_json(path):
    """A JSON file afm_ehd wrote, checked (:func:`check_json`); ChecksumError if it is no longer JSON at all."""
    with open(path, "rb") as fh:
        raw = fh.read()
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise ChecksumError(path, f"it is not valid JSON ({type(exc).__name__}: {exc})") from None
    return check_json(obj, path)


def sidecar(path) -> str:
    """The checksum file of ``path``: ``<path>.sha256``."""
    return os.fspath(path) + ".sha256"


def _file_sha(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_with_sidecar(tmp, path) -> None:
    """Move the finished file ``tmp`` to ``path`` with its checksum beside it (``<path>.sha256``, written first)."""
    line = f"{_file_sha(tmp)}  {os.path.basename(os.fspath(path))}\n"
    side_tmp = f"{sidecar(path)}.partial-{os.getpid()}"
    try:
        with open(side_tmp, "w", encoding="utf-8") as fh:
            fh.write(line)
        os.replace(side_tmp, sidecar(path))
    finally:
        if os.path.exists(side_tmp):
            os.remove(side_tmp)
    os.replace(tmp, path)


def check_sidecar(path) -> None:
    """ChecksumError if ``<path>.sha256`` exists and does not match the file (nothing to check without it)."""
    side = sidecar(path)
    if not os.path.exists(side):
        return
    with open(side, encoding="utf-8", errors="replace") as fh:
        stored = fh.read().split()
    if not stored or stored[0] != _file_sha(path):
        raise ChecksumError(path, f"its content does not match the SHA-256 in {os.path.basename(side)} (if you "
                            "changed the file on purpose, delete that file)")


def read_table(path, **kwargs):
    """A CSV table (DataFrame), checked against its ``.sha256`` if it has one; ``#`` lines are comments."""
    import pandas as pd

    check_sidecar(path)
    return pd.read_csv(path, comment="#", **kwargs)


def _userblock_record(hexdigest: str) -> bytes:
    line = USERBLOCK_PREFIX + hexdigest.encode("ascii") + b"\n"
    return line + bytes(USERBLOCK - len(line))


def _sha_after_userblock(fh) -> str:
    h = hashlib.sha256()
    fh.seek(USERBLOCK)
    for block in iter(lambda: fh.read(1 << 20), b""):
        h.update(block)
    return h.hexdigest()


def seal_userblock(path) -> None:
    """Write the SHA-256 of everything after the user block into the user block of the closed HDF5 file ``path``
    (made with ``userblock_size=USERBLOCK``): the last step before the file is renamed to its name."""
    with open(path, "r+b") as fh:
        if fh.read(USERBLOCK + len(HDF5_SIGNATURE))[USERBLOCK:] != HDF5_SIGNATURE:
            raise RuntimeError(f"{path} was not written with a {USERBLOCK}-byte user block")
        record = _userblock_record(_sha_after_userblock(fh))
        fh.seek(0)
        fh.write(record)
        fh.flush()
        os.fsync(fh.fileno())


def check_userblock(path) -> bool:
    """Check an HDF5 file's user-block SHA-256 before HDF5 reads the file (HDF5 can hang on a damaged one).

    True: the record is there and matches every byte after the user block. False: the file starts with HDF5's
    signature (a file of an older afm_ehd, without a user block) or with neither the record nor a user block
    (not HDF5, or damaged beyond HDF5 finding its superblock: h5py's to tell). :class:`ChecksumError`: the record
    does not match, or the file has a user block without the record (its first bytes damaged; afm_ehd does not
    read HDF5 files with other user blocks).
    """
    path = os.fspath(path)
    with open(path, "rb") as fh:
        head = fh.read(USERBLOCK + len(HDF5_SIGNATURE))
        if head.startswith(USERBLOCK_PREFIX):
            if head[:USERBLOCK] != _userblock_record(_sha_after_userblock(fh)):
                raise ChecksumError(path, "its content does not match the SHA-256 in its first "
                                          f"{USERBLOCK} bytes")
            return True
    if head.startswith(HDF5_SIGNATURE) or head[USERBLOCK:] != HDF5_SIGNATURE:
        return False
    raise ChecksumError(path, f"its first {USERBLOCK} bytes (an HDF5 user block) do not hold afm_ehd's SHA-256 "
                              "record (damaged, or written by another program)")


def hdf5_format(h5py, path):
    """The root's ``format`` attribute of the HDF5 file ``path`` (None if h5py cannot open it), its user-block
    checksum checked first (:func:`check_userblock`: ChecksumError, rather than HDF5 parsing a damaged file)."""
    try:
        check_userblock(path)
        with h5py.File(os.fspath(path), "r") as f:
            fmt = f.attrs.get("format")
    except OSError:
        return None
    return fmt.decode(errors="replace") if isinstance(fmt, bytes) else fmt


def open_hdf5(h5py, path: str, kind: str):
    """``h5py.File(path, "r")`` of a file afm_ehd wrote as ``kind`` (e.g. "force-curve"), its errors ours.

    Not HDF5 at all (empty, truncated, another format): ``ValueError`` naming the file, its size and
    ``kind``; HDF5 whose superblock or root header fails its checksum: :class:`ChecksumError` (h5py's raw
    "file signature not found" named neither file nor cause). The user block's SHA-256 is checked before HDF5
    opens the file (:func:`check_userblock`).
    """
    sealed = check_userblock(path)
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        with open(path, "rb") as fh:
            head = fh.read(8)
        if not sealed and head != HDF5_SIGNATURE:
            raise ValueError(f"{path} is not an HDF5 file ({os.path.getsize(path)} bytes, without HDF5's "
                             f"signature), so not an afm_ehd {kind} file: empty, truncated or another "
                             "format") from None
        raise ChecksumError(path, f"HDF5 cannot open it ({exc})") from None
