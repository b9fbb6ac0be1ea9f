"""The frames of a batch store (see :mod:`afm_ehd.batch.store`): encoding, checking, scanning for damage."""
from __future__ import annotations

import hashlib
import json
import os
import struct
from dataclasses import dataclass

import numpy as np

MAGIC = b"\x89AEHDfr\n"
PREFIX = struct.Struct("<8sIQ32s")
LENGTHS = struct.Struct("<IQ")
#: Largest header accepted when scanning [bytes] (a traceback and a few JSON values are far below)
MAX_HEADER = 64 << 20


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"record values must be arrays, numbers, strings, None, lists or dicts, got {type(value).__name__}")


def dumps(value) -> str:
    """Canonical JSON (sorted keys, NaN allowed) of a record's values."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True, default=_jsonable)


@dataclass(frozen=True)
class Damage:
    """A stretch of a store that failed its checks and was skipped.

    Attributes
    ----------
    offset, length : int
        Where [bytes from the start of the file].
    key : str or None
        The task whose record it held, if its header could still be read.
    reason : str
        What failed (``"header checksum"``, ``"payload checksum"``, ``"incomplete"``...).
    torn : bool
        At the end of the file with nothing valid after it: what a killed writer leaves.
    """

    offset: int
    length: int
    key: str | None
    reason: str
    torn: bool = False

    def __str__(self):
        who = f"record {self.key!r}" if self.key is not None else "unidentified bytes"
        return f"{who} at bytes {self.offset}-{self.offset + self.length}: {self.reason}"


def encode_frame(header: dict, arrays: dict | None = None) -> bytes:
    """One frame (see the module notes) of ``header`` (a JSON-able dict) and ``arrays`` (name -> ndarray)."""
    specs, parts = [], []
    for name, a in (arrays or {}).items():
        a = np.ascontiguousarray(a)
        b = a.tobytes()
        specs.append([name, a.dtype.str, list(a.shape), len(b)])
        parts.append(b)
    payload = b"".join(parts)
    head = dumps({**header, "arrays": specs, "payload_sha256": hashlib.sha256(payload).hexdigest()}).encode()
    lengths = LENGTHS.pack(len(head), len(payload))
    return MAGIC + lengths + hashlib.sha256(lengths + head).digest() + head + payload


def decode_arrays(header: dict, payload: bytes) -> dict:
    out, pos = {}, 0
    for name, dt, shape, n in header["arrays"]:
        dtype = np.dtype(dt)
        if dtype.itemsize == 0:
            out[name] = np.zeros(shape, dtype)
        else:
            out[name] = np.frombuffer(payload, dtype=dtype, count=n // dtype.itemsize, offset=pos).reshape(shape).copy()
        pos += n
    return out


@dataclass(frozen=True)
class Frame:
    offset: int   # of the magic
    start: int    # of the payload
    end: int      # one past the payload
    header: dict


def pread(fd, n: int, offset: int) -> bytes:
    out = b""
    while len(out) < n:
        b = os.pread(fd, n - len(out), offset + len(out))
        if not b:
            break
        out += b
    return out


def _frame_at(fd, off: int, size: int):
    """(Frame, None) of a frame whose header checks at ``off``, or (None or the header dict, reason)."""
    if size - off < PREFIX.size:
        return None, "incomplete"
    pre = pread(fd, PREFIX.size, off)
    magic, hlen, plen, hsum = PREFIX.unpack(pre)
    if magic != MAGIC:
        return None, "no frame start"
    start = off + PREFIX.size + hlen
    if hlen > MAX_HEADER:
        return None, "header checksum"
    if start > size:
        return None, "incomplete"
    head = pread(fd, hlen, off + PREFIX.size)
    if hashlib.sha256(pre[8:20] + head).digest() != hsum:
        return None, "header checksum"
    try:
        header = json.loads(head)
        if not isinstance(header, dict):
            raise ValueError("not an object")
    except ValueError:
        return None, "header unreadable"
    if start + plen > size:
        return header, "incomplete"
    return Frame(off, start, start + plen, header), None


def payload_ok(fd, frame: Frame) -> bool:
    data = pread(fd, frame.end - frame.start, frame.start)
    return len(data) == frame.end - frame.start and hashlib.sha256(data).hexdigest() == frame.header.get("payload_sha256")


def _next_magic(fd, start: int, size: int) -> int:
    """Offset of the next MAGIC at or after ``start`` (``size`` if none)."""
    block = 1 << 20
    pos = start
    while pos < size:
        chunk = pread(fd, min(block + len(MAGIC) - 1, size - pos), pos)
        i = chunk.find(MAGIC)
        if i >= 0:
            return pos + i
        pos += block
    return size


def scan(fd, size: int, verify: bool):
    """(good frames in file order, damaged stretches) of the file open as ``fd`` with ``size`` bytes."""
    frames, damage = [], []
    off = 0
    while off < size:
        frame, reason = _frame_at(fd, off, size)
        if frame is None or not isinstance(frame, Frame):
            key = frame.get("key") if isinstance(frame, dict) else None
            nxt = _next_magic(fd, off + 1, size)
            damage.append(Damage(off, nxt - off, key if isinstance(key, str) else None, reason))
            off = nxt
            continue
        if verify and frame.header.get("frame") == "record" and not payload_ok(fd, frame):
            nxt = _next_magic(fd, frame.start, size)
            damage.append(Damage(off, nxt - off, frame.header.get("key"), "payload checksum"))
            off = nxt
            continue
        frames.append(frame)
        off = frame.end
    if not verify and frames and frames[-1].header.get("frame") == "record" and not payload_ok(fd, frames[-1]):
        last = frames.pop()  # the last frame written is the one a killed writer can have left with holes
        damage.append(Damage(last.offset, size - last.offset, last.header.get("key"), "payload checksum"))
        damage.sort(key=lambda d: d.offset)
    tail = frames[-1].end if frames else 0
    damage = [Damage(d.offset, d.length, d.key, d.reason, torn=d.offset >= tail) for d in damage]
    return frames, damage
