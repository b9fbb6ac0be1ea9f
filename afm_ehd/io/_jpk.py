"""What a JPK file holds, read from its headers alone (no data channel is decoded).

JPK force files (``.jpk-force``, ``.jpk-force-map``, ``.jpk-qi-data``,
``.jpk-qi-series``) are ZIP archives. A single curve keeps its segments in
``segments/<n>/``, a map or QI file one curve per ``index/<i>/segments/<n>/``.
Each segment has a ``segment-header.properties`` (Java properties: one
``key=value`` a line) giving ``force-segment-header.num-points`` and, for
single curves, ``force-segment-header.settings.style`` (``extend``,
``retract``, ``pause``, ``modulation``, ...). Maps give the style once for all
curves in ``shared-data/header.properties`` under
``force-segment-header-info.<k>.settings.style``, and each segment header
points to its ``<k>`` with ``force-segment-header.force-segment-header-info.*``.

This is enough to refuse, with a message naming the segment, files whose
segments the package cannot analyse (afmformats then only says it "could not
determine the file format recipe"), and for ``afm-ehd inspect``.
"""
from __future__ import annotations

import re
import zipfile

__all__ = ["JPK_SUFFIXES", "jpk_layout", "SUPPORTED_STYLES", "parse_properties"]

JPK_SUFFIXES = (".jpk-force", ".jpk-force-map", ".jpk-qi-data", ".jpk-qi-series")

#: segment styles in the orders afmformats reads: force-distance, creep-compliance, stress-relaxation
SUPPORTED_STYLES = (("extend", "retract"), ("extend", "pause", "retract"), ("pause", "extend", "pause", "retract"))

_SEGMENT = re.compile(r"^(?:index/(\d+)/)?segments/(\d+)/segment-header\.properties$")


_LINE = re.compile(r"((?:\\.|[^=:\s\\])+)\s*[=:\s]\s*(.*)$")
_ESCAPE = re.compile(r"\\(.)")
_KEY_END = re.compile(r"[=:\s]")


def parse_properties(text: str) -> dict:
    r"""Java properties text as a dict of strings (comments dropped, ``\:`` and ``\=`` unescaped)."""
    out = {}
    for line in text.splitlines():
        line = line.strip()
        if not line or line[0] in "#!":
            continue
        if "\\" not in line:
            # most lines: key=value without escapes (the general rule below gives the same, 3x slower)
            m = _KEY_END.search(line)
            if m is not None and m.group() == "=" and m.start() > 0:
                out[line[:m.start()]] = line[m.end():].lstrip()
                continue
        m = _LINE.match(line)
        if m is None:
            out[line.replace("\\", "")] = ""
            continue
        key, value = m.group(1), m.group(2)
        out[_ESCAPE.sub(r"\1", key)] = _ESCAPE.sub(r"\1", value)
    return out


def _properties(zf, name) -> dict:
    out = {}
    for line in zf.read(name).decode("latin-1").splitlines():
        line = line.strip()
        if not line or line[0] in "#!" or "=" not in line:
            continue
        key, value = line.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def jpk_layout(path, every_curve: bool = False) -> dict:
    """Curves and segments of a JPK file, from its headers.

    Parameters
    ----------
    path : str
        The file.
    every_curve : bool
        Also read the sample counts of every other curve's segments (one
        small header per segment; the first curve's are always read).

    Returns
    -------
    dict
        ``curves``: number of curves; ``segments``: for the first curve, a
        list of ``{"number", "style", "points"}`` (style None when the file
        does not say; points None likewise); ``points_by_curve``: the
        sample counts of each curve's segments (only the first curve's
        unless ``every_curve``).

    Raises
    ------
    zipfile.BadZipFile, KeyError, OSError
        Not a complete ZIP archive, a header missing (callers translate).
    """
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        found = {}
        for n in names:
            m = _SEGMENT.match(n)
            if m:
                found.setdefault(int(m.group(1) or 0), []).append((int(m.group(2)), n))
        shared = _properties(zf, "shared-data/header.properties") if "shared-data/header.properties" in names else {}
        if not found:
            return {"curves": 0, "segments": [], "points_by_curve": []}
        first = min(found)
        segments = []
        for number, name in sorted(found[first]):
            prop = _properties(zf, name)
            style = prop.get("force-segment-header.settings.style")
            if style is None:
                k = prop.get("force-segment-header.force-segment-header-info.*")
                if k is not None:
                    style = shared.get(f"force-segment-header-info.{k}.settings.style")
            pts = prop.get("force-segment-header.num-points")
            segments.append({"number": number, "style": style,
                             "points": int(pts) if pts is not None and pts.isdigit() else None})
        points = []
        for i in sorted(found) if every_curve else [first]:
            row = []
            for number, name in sorted(found[i]):
                if i == first:
                    row.append(segments[len(row)]["points"])
                    continue
                pts = _properties(zf, name).get("force-segment-header.num-points")
                row.append(int(pts) if pts is not None and pts.isdigit() else None)
            points.append(row)
    return {"curves": len(found), "segments": segments, "points_by_curve": points}
