"""``afm-ehd inspect FILES...``: what a force-curve file holds, before anything is computed.

For each file (or each force-curve file of a folder): the reader that reads
it, the number of curves and the grid, the segments and their sample counts
(of the first curve, and their range over the curves), the columns, the
calibration (spring constant, deflection sensitivity) and whether the file
stores it, the nominal speeds, the duration, and the modality (force-distance,
creep-compliance, stress-relaxation) as the reader mapped the segments. A
file that cannot be read prints one line (the reader's own error) and the
others go on; the exit status is then 1.
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

from ._common import EXIT_OK, add_common
from .forcelaw import PROG, _report, _suffix, curve_files

EXIT_FAILED = 1

#: placeholder calibration to look inside files that store none (afmformats needs one to give a force column)
_PLACEHOLDER = {"spring_constant": 1.0, "sensitivity": 1e-9}


def add_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd inspect`` on the subparsers ``sub``."""
    p = sub.add_parser("inspect", help="what a force-curve file holds (curves, segments, calibration)",
                       epilog=examples, formatter_class=formatter,
                       description="What is in force-curve files, before anything is computed.")
    p.add_argument("files", nargs="+", metavar="FILES", help="force-curve files, or folders of them")
    add_common(p, suppress=True)


def _reader(path: Path) -> str:
    from ..io.registry import CURVE_FORMATS

    suffix = _suffix(path)
    for fmt in CURVE_FORMATS.values():
        if suffix in fmt.suffixes and fmt.detect is not None and fmt.detect(str(path)):
            return fmt.name
    return next((f.name for f in CURVE_FORMATS.values() if suffix in f.suffixes and f.detect is None), "?")


def _read(path: Path):
    """(curves, calibration stored in the file?)."""
    from ..io import read_curves

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unit checks belong to the analysis; inspect only describes
        try:
            return read_curves(path), True
        except ValueError as exc:
            if getattr(exc, "field", "") != "spring_constant/sensitivity":
                raise
        return read_curves(path, **_PLACEHOLDER), False


def _g(value, unit, scale=1.0) -> str:
    return "unknown" if value is None else f"{value / scale:.4g} {unit}"


def describe(path: Path) -> list[str]:
    """Lines describing one file (raises the reader's error if it cannot be read)."""
    curves, stored = _read(path)
    first = curves[0]
    m = first.metadata
    extra = dict(m.extra)
    lines = [f"{path}: {len(curves)} curve{'s' if len(curves) != 1 else ''}"
             + (f" on a {curves.shape[0]} x {curves.shape[1]} grid" if curves.shape else "")
             + f" (reader {_reader(path)}" + (f", {extra['format']}" if extra.get("format") else "")
             + (f", {extra['instrument']}" if extra.get("instrument") else "") + ")"]
    counts = {}
    for c in curves:
        for seg, sl in c.segment_slices().items():
            counts.setdefault(seg, []).append(sl.stop - sl.start)
    segs = []
    for seg, sl in first.segment_slices().items():
        n = counts[seg]
        spread = f" (over the curves {min(n)} to {max(n)})" if min(n) != max(n) else ""
        segs.append(f"{seg} {sl.stop - sl.start}{spread}")
    lines.append("  segments of curve 0: " + ", ".join(segs) + " samples")
    note = str(extra.get("segments", ""))
    named = note.split(":")[0]
    if named in ("creep-compliance", "stress-relaxation"):
        modality, note = named, note.split(":", 1)[1].strip()
    else:
        modality = "with a dwell" if "dwell" in first.segment_slices() else "force-distance"
    lines.append(f"  modality: {modality}" + (f" ({note})" if note and note != "from the file" else ""))
    lines.append("  columns: " + ", ".join(f"{k} [{first.units.get(k, '')}]" if first.units.get(k) else k
                                          for k in first.columns if k != "segment"))
    if stored:
        lines.append(f"  calibration (from the file): spring constant {_g(m.spring_constant, 'N/m')}, "
                     f"sensitivity {_g(m.sensitivity, 'nm/V', 1e-9)}")
    else:
        lines.append("  calibration: not stored in the file (give --spring-constant [N/m] and --sensitivity [m/V] "
                     "to afm-ehd forcelaw)")
    speed = f"  speeds: approach {_g(m.approach_speed, 'um/s', 1e-6)}, retract {_g(m.retract_speed, 'um/s', 1e-6)}"
    if "time" in first:
        t = first["time"]
        speed += f"; duration {t[-1] - t[0]:.4g} s"
    else:
        speed += "; no time column (drag removal needs one)"
    lines.append(speed)
    when = " ".join(str(extra[k]) for k in ("date", "time") if extra.get(k))
    if when:
        lines.append(f"  recorded: {when}")
    for key in ("base_height", "deflection scale", "time column"):
        if key in extra:
            lines.append(f"  {key}: {extra[key]}")
    return lines


def cmd_inspect(args) -> int:
    files = curve_files(args.files)
    failed = 0
    for path in files:
        try:
            text = describe(path)
        except Exception as exc:  # noqa: BLE001 -- read_curves raises only the package's errors; one line each
            failed += 1
            print(f"{_report(exc)} (file {path})", file=sys.stderr)
            continue
        print("\n".join(text))
    if failed:
        print(f"{PROG}: {failed} of {len(files)} files unreadable", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
