"""Hertz fits and the adequacy checks on every real force curve of some folders: a table of outcomes (issue 26).

Run:  python benchmarks/indentation_real_curves.py FOLDER_OR_FILE... [--radius 10e-6] [--nu 0.5] [--csv out.csv]

Every file is read with afm_ehd.io.read_curves (calibration from the file; a file without it is an outcome,
not an error of the script), every curve's approach fitted with the Hertz paraboloid, contact point and
baseline free, over the whole approach, then checked with indentation_checks (retract vs approach, shallow
half vs whole, drag). Printed: one markdown row per curve, then the counts per outcome. The public test data
of afmformats and nanite (their sdists' tests/data) are the inputs used in docs/indentation.md.
"""
from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from afm_ehd.analysis.indentation import fit_indentation, indentation_checks  # noqa: E402
from afm_ehd.io import read_curves  # noqa: E402


def files(items):
    out = []
    for it in items:
        p = Path(it)
        out += sorted(q for q in p.iterdir() if q.is_file()) if p.is_dir() else [p]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--radius", type=float, default=10e-6)
    ap.add_argument("--nu", type=float, default=0.5)
    ap.add_argument("--csv", default=None)
    args = ap.parse_args()
    logging.disable(logging.CRITICAL)
    warnings.simplefilter("ignore")
    rows = []
    for path in files(args.inputs):
        try:
            curves = list(read_curves(path))
        except BaseException as exc:  # noqa: B036 -- afmformats' errors derive from BaseException
            rows.append(dict(file=path.name, curve="", outcome=f"unread: {type(exc).__name__}",
                             detail=" ".join(str(exc).split())[:90]))
            continue
        for i, c in enumerate(curves):
            row = dict(file=path.name, curve=i)
            t = time.process_time()
            try:
                res = fit_indentation(c, "hertz", radius=args.radius, nu=args.nu)
                row.update(outcome="fitted", E=res.values["E"], E_se=res.stderr["E"],
                           contact_point=res.values["contact_point"], redchi=res.redchi, nfev=res.nfev)
                try:
                    chk = indentation_checks(c, "hertz", radius=args.radius, nu=args.nu)
                    row.update(depth=chk.max_indentation, retract_ratio=chk.retract_ratio,
                               depth_ratio=chk.depth_ratio, contact_shift=chk.contact_shift,
                               drag_ratio=chk.drag_ratio,
                               flags="; ".join(f.split(":")[0] if ":" in f else f for f in chk.flags))
                except Exception as exc:
                    row["flags"] = f"checks failed: {type(exc).__name__}"
            except Exception as exc:
                row.update(outcome=f"refused: {type(exc).__name__}", detail=" ".join(str(exc).split())[:90])
            row["seconds"] = time.process_time() - t
            rows.append(row)
    import pandas as pd

    table = pd.DataFrame(rows)
    if args.csv:
        table.to_csv(args.csv, index=False)

    def fmt(v, f):
        return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, f)

    print("| file | curve | outcome | E [Pa] | SE | redchi | depth [um] | E retract / approach | "
          "E shallow / whole | its contact shift [nm] | drag / F_max | flags |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["outcome"] == "fitted":
            print(f"| {r['file'][:48]} | {r['curve']} | fitted | {r['E']:.4g} | {r['E_se']:.2g} | "
                  f"{r['redchi']:.3g} | {fmt(r.get('depth', math.nan) * 1e6, '.3g')} | "
                  f"{fmt(r.get('retract_ratio'), '.3f')} | {fmt(r.get('depth_ratio'), '.3f')} | "
                  f"{fmt(r.get('contact_shift', math.nan) * 1e9, '.3g')} | "
                  f"{fmt(r.get('drag_ratio'), '.3f')} | {r.get('flags', '')} |")
        else:
            print(f"| {r['file'][:48]} | {r['curve']} | {r['outcome']} | | | | | | | | | {r.get('detail', '')} |")
    print()
    print(table["outcome"].value_counts().to_string())
    if "flags" in table:
        for flag in ("hysteresis", "depth-dependent", "drag"):
            print(f"{flag}: {int(table['flags'].fillna('').str.contains(flag).sum())} curves")


if __name__ == "__main__":
    main()
