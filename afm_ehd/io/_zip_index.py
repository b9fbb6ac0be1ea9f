"""The members of a big ZIP archive, read from its central directory into a few bytes each, and read one by one.

Python's :mod:`zipfile` keeps a ``ZipInfo`` object per member, ~560 bytes: for a 500 MB JPK QI map (37 000 curves,
18 members each) that is 375 MB, most of the file's size, before a curve is read. :class:`ZipIndex` walks the
central directory once, in a stream, and keeps for the members a caller wants (``keep(name)`` gives an integer key,
or None to skip it) five integers in typed arrays (40 bytes a member); :meth:`ZipIndex.read` then reads a member
from its local header, inflates it and checks its CRC. Stored and deflated members, ZIP64 sizes and offsets;
an archive or member that cannot be read raises ``zipfile.BadZipFile``, as zipfile does.
"""
from __future__ import annotations

import os
import struct
import zipfile
import zlib
from array import array

import numpy as np

__all__ = ["ZipIndex"]

_EOCD = struct.Struct("<4s4H2IH")           # end of central directory record, 22 bytes
_EOCD64_LOCATOR = struct.Struct("<4sIQI")   # 20 bytes
_EOCD64 = struct.Struct("<4sQ2H2I4Q")       # 56 bytes
_CENTRAL = struct.Struct("<4s6H3I5HII")     # central directory file header, 46 bytes
_LOCAL = struct.Struct("<4s5H3I2H")         # local file header, 30 bytes


class ZipIndex:
    """A ZIP archive's members as integer keys, read on demand.

    Parameters
    ----------
    path : str
        The archive.
    keep : callable
        ``keep(name) -> int or None``: the key a member is found by, or None
        to leave it out. Keys must be unique.
    """

    def __init__(self, path, keep):
        self.path = os.fspath(path)
        self._fh = None
        try:
            self._scan(keep)
        except BaseException:
            self.close()
            raise

    def _scan(self, keep):
        fh = self._file()
        size = os.fstat(fh.fileno()).st_size
        tail = min(size, _EOCD.size + 65535)
        fh.seek(size - tail)
        buf = fh.read(tail)
        at = buf.rfind(b"PK\x05\x06")
        if at < 0 or len(buf) - at < _EOCD.size:
            raise zipfile.BadZipFile(f"no end of central directory record ({size} bytes): not a complete ZIP archive")
        _, _, _, _, count, cd_size, cd_offset, _ = _EOCD.unpack_from(buf, at)
        if 0xFFFF in (count,) or 0xFFFFFFFF in (cd_size, cd_offset):
            loc = at - _EOCD64_LOCATOR.size
            if loc < 0 or buf[loc:loc + 4] != b"PK\x06\x07":
                raise zipfile.BadZipFile("a ZIP64 archive without its ZIP64 locator")
            _, _, eocd64, _ = _EOCD64_LOCATOR.unpack_from(buf, loc)
            fh.seek(eocd64)
            rec = fh.read(_EOCD64.size)
            if len(rec) != _EOCD64.size or rec[:4] != b"PK\x06\x06":
                raise zipfile.BadZipFile("a ZIP64 archive without its ZIP64 end record")
            _, _, _, _, _, _, _, count, cd_size, cd_offset = _EOCD64.unpack(rec)
        if cd_offset + cd_size > size:
            raise zipfile.BadZipFile(f"the central directory ends past the end of the file ({size} bytes): truncated")
        keys, offsets, csizes, usizes, info = array("q"), array("q"), array("q"), array("q"), array("q")
        fh.seek(cd_offset)
        for _ in range(count):
            head = fh.read(_CENTRAL.size)
            if len(head) != _CENTRAL.size or head[:4] != b"PK\x01\x02":
                raise zipfile.BadZipFile("a damaged central directory")
            (_, _, _, flags, method, _, _, crc, csize, usize, nlen, xlen, clen, _, _, _,
             offset) = _CENTRAL.unpack(head)
            raw = fh.read(nlen + xlen + clen)
            name = raw[:nlen].decode("utf-8" if flags & 0x800 else "cp437")
            key = keep(name)
            if key is None:
                continue
            if 0xFFFFFFFF in (csize, usize, offset):
                usize, csize, offset = _zip64(raw[nlen:nlen + xlen], usize, csize, offset)
            keys.append(key)
            offsets.append(offset)
            csizes.append(csize)
            usizes.append(usize)
            info.append(crc | (method << 32) | ((flags & 1) << 48))
        arrays = [np.frombuffer(a, dtype=np.int64) if len(a) else np.zeros(0, np.int64)
                  for a in (keys, offsets, csizes, usizes, info)]
        if arrays[0].size > 1 and np.any(arrays[0][1:] < arrays[0][:-1]):
            # members out of key order: sorted copies (JPK archives list their curves in order: no copy)
            order = np.argsort(arrays[0], kind="stable")
            arrays = [a[order] for a in arrays]
        self._keys, self._offsets, self._csizes, self._usizes, self._info = arrays
        if self._keys.size > 1 and np.any(self._keys[1:] == self._keys[:-1]):
            raise zipfile.BadZipFile("two members share a key")

    def _file(self):
        if self._fh is None:
            self._fh = open(self.path, "rb")
        return self._fh

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __del__(self):  # a lazy map dropped without close(): no ResourceWarning about its file
        try:
            self.close()
        except Exception:  # noqa: BLE001 -- interpreter shutdown
            pass

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_fh"] = None
        return state

    def __contains__(self, key) -> bool:
        i = int(np.searchsorted(self._keys, key))
        return i < self._keys.size and int(self._keys[i]) == key

    def nbytes(self) -> int:
        """Bytes the index holds."""
        return sum(a.nbytes for a in (self._keys, self._offsets, self._csizes, self._usizes, self._info))

    def read(self, key, name="") -> bytes:
        """The member with ``key``, inflated and CRC-checked (``KeyError`` if there is none; ``zipfile.BadZipFile`` if it is
        damaged; ``name`` is for the messages)."""
        i = int(np.searchsorted(self._keys, key))
        if i >= self._keys.size or int(self._keys[i]) != key:
            raise KeyError(f"no member {name or key} in the archive")
        offset, csize, usize, info = (int(a[i]) for a in (self._offsets, self._csizes, self._usizes, self._info))
        crc, method, encrypted = info & 0xFFFFFFFF, (info >> 32) & 0xFFFF, info >> 48
        if encrypted:
            raise zipfile.BadZipFile(f"member {name} is encrypted")
        fh = self._file()
        fh.seek(offset)
        head = fh.read(_LOCAL.size)
        if len(head) != _LOCAL.size or head[:4] != b"PK\x03\x04":
            raise zipfile.BadZipFile(f"member {name}: no local header at offset {offset}")
        nlen, xlen = _LOCAL.unpack(head)[-2:]
        fh.seek(nlen + xlen, 1)
        data = fh.read(csize)
        if len(data) != csize:
            raise zipfile.BadZipFile(f"member {name}: {len(data)} of its {csize} bytes (truncated)")
        if method == 8:
            try:
                data = zlib.decompress(data, -15)
            except zlib.error as exc:
                raise zipfile.BadZipFile(f"member {name}: cannot be inflated ({exc})") from None
        elif method != 0:
            raise zipfile.BadZipFile(f"member {name}: compression method {method} (only stored and deflated are read)")
        if len(data) != usize or zlib.crc32(data) != crc:
            raise zipfile.BadZipFile(f"member {name}: CRC or size does not match (damaged)")
        return data


def _zip64(extra: bytes, usize, csize, offset):
    pos = 0
    while pos + 4 <= len(extra):
        tag, length = struct.unpack_from("<2H", extra, pos)
        if tag == 1:
            vals = list(struct.unpack_from(f"<{length // 8}Q", extra, pos + 4))
            if usize == 0xFFFFFFFF:
                usize = vals.pop(0)
            if csize == 0xFFFFFFFF:
                csize = vals.pop(0)
            if offset == 0xFFFFFFFF:
                offset = vals.pop(0)
            return usize, csize, offset
        pos += 4 + length
    raise zipfile.BadZipFile("a ZIP64 member without its ZIP64 extra field")
