"""``afm-ehd forcelaw``: measured force curves (files or folders, any supported format) to static force laws F_s(D).

Each curve is preprocessed (baseline, zero of separation), its model drag
removed, and the static law of each asked segment kept. A curve that fails
gets one line naming it and why; the laws are written only when every curve
worked, or with ``--keep-going`` for those that did.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from ._common import (EXIT_FAILED, EXIT_OK, UsageError, add_calibration, add_common, data_path, figure_path,
                      show_progress, write_csv)

PROG = "afm-ehd"


def add_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd forcelaw`` on the subparsers ``sub``."""
    p = sub.add_parser("forcelaw", help="force curves to static force laws F_s(D)", epilog=examples,
                       formatter_class=formatter,
                       description="Static force laws F_s(D) [N] with standard errors from measured force curves: "
                                   "baseline, zero of separation and model drag removed.")
    p.add_argument("curves", nargs="+", metavar="CURVES", help="force-curve files, or folders of them")
    p.add_argument("-o", "--output", default=None, metavar="H5", help="write the laws (HDF5, .h5); else summarise")
    p.add_argument("--csv", nargs="?", const="", default=None, metavar="CSV",
                   help="also write one table row per point (default name: the output's, .csv)")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG", help="plot F_s against D")
    g = p.add_argument_group("preprocessing")
    g.add_argument("--degree", type=int, choices=(0, 1, 2), default=1, help="baseline polynomial degree (default 1)")
    g.add_argument("--far", type=float, default=0.5,
                   help="fraction (0, 1) of each segment's travel, farthest out, fitted by the baseline (default 0.5)")
    g.add_argument("--contact", default="constant_compliance", metavar="HOW",
                   help="zero of separation: constant_compliance (default), free (closest approach; fit an "
                        "offset later) or the contact base height in m")
    g.add_argument("--segment", choices=("approach", "retract", "both"), default="both",
                   help="which segments give a law (default both)")
    add_calibration(g)
    g = p.add_argument_group("drag model (rigid wall, lubrication)")
    g.add_argument("--viscosity", type=float, default=1e-3, metavar="MU", help="liquid viscosity [Pa s] (default 1e-3)")
    g.add_argument("--viscosity-rel-se", type=float, default=0.0, metavar="X", help="its relative SE (default 0)")
    g.add_argument("--radius", type=float, default=None, metavar="R",
                   help="probe radius [m] (default: the file's probe radius)")
    g.add_argument("--radius-rel-se", type=float, default=0.0, metavar="X", help="its relative SE (default 0)")
    g.add_argument("--gap-offset", type=float, default=0.0, metavar="M",
                   help="hydrodynamic gap minus separation [m]: where the no-slip planes lie (default 0)")
    g.add_argument("--gap-offset-se", type=float, default=0.0, metavar="M", help="its SE [m] (default 0)")
    g.add_argument("--min-separation", type=float, default=0.5e-9, metavar="M",
                   help="samples closer than this [m] are contact, left out (default 5e-10)")
    p.add_argument("--keep-going", action="store_true",
                   help="write the laws of the curves that worked even if others failed (exit 0)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.add_argument("--progress", action="store_true", help="show a progress bar even when not on a terminal")
    add_common(p, suppress=True)


def curve_suffixes() -> tuple:
    from ..io.registry import CURVE_FORMATS

    return tuple(sorted({s for f in CURVE_FORMATS.values() for s in f.suffixes}, key=len, reverse=True))


def _suffix(path: Path) -> str:
    from ..io.registry import curve_suffix

    return curve_suffix(path)


def curve_files(values: list[str]) -> list[Path]:
    """The files named, with every force-curve file of a named folder (sorted, not recursive)."""
    suffixes = curve_suffixes()
    files = []
    for value in values:
        path = Path(value)
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.is_file() and _suffix(p) in suffixes)
            if not found:
                raise UsageError(f"{value}: the folder holds no force-curve file ({', '.join(sorted(suffixes))})")
            files += found
        elif not path.exists():
            raise UsageError(f"{value} does not exist")
        elif _suffix(path) not in suffixes:
            raise UsageError(f"{value}: unknown force-curve file type '{path.suffix}'; use one of "
                             f"{', '.join(sorted(suffixes))} (or a folder of them)")
        else:
            files.append(path)
    if len(set(files)) != len(files):
        raise UsageError("a force-curve file is named twice")
    return files


def parse_contact(text: str):
    """'constant_compliance', 'free' or a base height [m]."""
    if text in ("constant_compliance", "free"):
        return text
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise UsageError(f"--contact {text!r}: give constant_compliance, free, or the contact base height in m "
                         "(e.g. --contact 3.7e-6)")
    return value


def _positive(option, value, allow_zero=False):
    if value is None:
        return None
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise UsageError(f"{option} must be a finite number {'>= 0' if allow_zero else '> 0'}, got {value:g}")
    return value


#: option -> kind of afm_ehd.physics.units.PLAUSIBLE: values outside its SI range warn (UnitWarning), naming the option
PLAUSIBLE_OPTIONS = {"--viscosity": "viscosity", "--radius": "radius", "--gap-offset": "gap", "--gap-offset-se": "gap",
                     "--min-separation": "gap", "--max-separation": "gap", "--spring-constant": "spring_constant",
                     "--sensitivity": "sensitivity", "--salt": "concentration"}


def warn_implausible(options: dict, command: str = "forcelaw") -> None:
    """UnitWarning for each option far outside its plausible SI range (as ``Scene`` and ``Sphere`` warn)."""
    from ..physics.units import warn_if_implausible

    for option, value in options.items():
        if value is not None and math.isfinite(value):
            warn_if_implausible(f"{PROG} {command}", option, value, kind=PLAUSIBLE_OPTIONS[option])


def drag_model(args):
    import warnings

    from ..analysis.forcecurves import DragModel
    from ..physics.units import UnitWarning

    _positive("--viscosity", args.viscosity)
    _positive("--radius", args.radius)
    _positive("--min-separation", args.min_separation)
    for option, value in (("--viscosity-rel-se", args.viscosity_rel_se), ("--radius-rel-se", args.radius_rel_se),
                          ("--gap-offset-se", args.gap_offset_se)):
        _positive(option, value, allow_zero=True)
    if not math.isfinite(args.gap_offset):
        raise UsageError(f"--gap-offset must be a finite number [m], got {args.gap_offset:g}")
    warn_implausible({"--viscosity": args.viscosity, "--radius": args.radius, "--gap-offset": args.gap_offset,
                      "--gap-offset-se": args.gap_offset_se, "--min-separation": args.min_separation})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitWarning)  # said above, naming the options
        return DragModel(args.viscosity, radius=args.radius, viscosity_rel_se=args.viscosity_rel_se,
                         radius_rel_se=args.radius_rel_se, min_separation=args.min_separation,
                         gap_offset=args.gap_offset, gap_offset_se=args.gap_offset_se)


def _read(path: Path, calibration: dict):
    """The curves of one file; calibration options go to instrument files only (own layouts carry theirs)."""
    from ..io import read_curves
    from ..io.registry import CURVE_FORMATS

    import logging

    own = any(_suffix(path) in f.suffixes and f.detect is not None and f.detect(str(path))
              for f in CURVE_FORMATS.values())
    # afmformats logs a traceback before raising; the CLI's promise is one line (the error itself, below)
    quiet = logging.NullHandler()
    logger = logging.getLogger("afmformats")
    logger.addHandler(quiet)
    try:
        try:
            return list(read_curves(path))
        except ValueError as exc:  # CurveDataError: the file stores no calibration; use the user's, if given
            if own or not calibration or getattr(exc, "field", "") != "spring_constant/sensitivity":
                raise
        return list(read_curves(path, **calibration))
    finally:
        logger.removeHandler(quiet)


#: what to give on the command line when a curve lacks a field
_OPTION_FOR = {"spring_constant/sensitivity": "--spring-constant [N/m] and --sensitivity [m/V]",
               "spring_constant": "--spring-constant [N/m]", "sensitivity": "--sensitivity [m/V]",
               "probe_radius": "--radius [m]", "contact": "--contact free or --contact <base height in m>"}


def _report(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    option = _OPTION_FOR.get(getattr(exc, "field", None))
    if option:
        text += f" [command line: {option}]"
    return f"{PROG}: {type(exc).__name__}: {text}"


def process_curve(curve, *, degree, far, contact, model, segments):
    """Static laws of one curve, {segment: StaticForceLaw}."""
    from ..analysis.forcecurves import preprocess, remove_drag, static_law

    from ..measurements import CurveDataError

    curve = remove_drag(preprocess(curve, degree=degree, far=far, contact=contact), model)
    laws = {seg: static_law(curve, seg) for seg in segments}
    for seg, law in laws.items():
        if len(law) == 0:  # a law of no point is a failed curve, never a written result
            raise CurveDataError(curve.name, "segment", f"no point left for the static law ({law.excluded} samples "
                                                        "left out as contact or jumps; see --min-separation)",
                                 segment=seg)
    return laws


def laws_table(laws, sources):
    import pandas as pd

    parts = []
    for law, src in zip(laws, sources):
        df = law.to_dataframe()
        df.insert(0, "segment", law.segment)
        df.insert(0, "curve", law.curve)
        df.insert(0, "file", src["file"])
        parts.append(df)
    return pd.concat(parts, ignore_index=True)


def plot_laws(laws):
    """F_s [nN] against D [nm]: one colour per curve, approach solid, retract dashed, 2-SE bands."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax = fig.subplots()
    curves = list(dict.fromkeys(law.curve for law in laws))
    for law in laws:
        colour = f"C{curves.index(law.curve) % 10}"
        D, F, S = law.separation * 1e9, law.force * 1e9, law.force_se * 1e9
        ax.fill_between(D, F - 2 * S, F + 2 * S, color=colour, alpha=0.2, lw=0)
        ax.plot(D, F, "-" if law.segment == "approach" else "--", color=colour, lw=0.8,
                label=f"{law.curve}, {law.segment}" if len(laws) <= 12 else None)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(xlabel="separation $D$ [nm]", ylabel="static force $F_s$ [nN] (repulsive > 0)",
           title=f"static force laws of {len(curves)} curve{'s' if len(curves) != 1 else ''} (bands: 2 SE)")
    if len(laws) <= 12:
        ax.legend(fontsize="x-small")
    return fig


def cmd_forcelaw(args) -> int:
    from ..io.force_laws import write_force_laws

    files = curve_files(args.curves)
    contact = parse_contact(args.contact)
    if not 0.0 < args.far < 1.0:
        raise UsageError(f"--far must be a fraction in (0, 1), got {args.far:g}")
    model = drag_model(args)
    calibration = {k: _positive(f"--{k.replace('_', '-')}", getattr(args, k))
                   for k in ("spring_constant", "sensitivity") if getattr(args, k) is not None}
    warn_implausible({f"--{k.replace('_', '-')}": v for k, v in calibration.items()})
    segments = ("approach", "retract") if args.segment == "both" else (args.segment,)
    out = data_path("-o", args.output, args.overwrite, allowed=("hdf5",), inputs=files)[0] if args.output else None
    stem = out.with_suffix("") if out else Path("laws")
    csv = None
    if args.csv is not None:
        csv = data_path("--csv", args.csv or str(stem.with_suffix(".csv")), args.overwrite, allowed=("csv",),
                        inputs=files)[0]
    png = None
    if args.plot is not None:
        default = stem.with_suffix(".png")
        png = figure_path("--plot", args.plot or str(default), default.name)

    laws, sources, bad_files, failed, n_curves = _laws_of_files(files, args, calibration, contact, model, segments)

    worked = n_curves - failed
    what = ", ".join(part for part in (f"{bad_files} of {len(files)} files unreadable" if bad_files else "",
                                       f"{failed} of {n_curves} curves failed" if failed else "") if part)
    if what and not (args.keep_going and laws):
        hint = "; pass --keep-going to keep the laws of the curves that worked" if laws else ""
        print(f"{PROG}: {what}; nothing written{hint}", file=sys.stderr)
        return EXIT_FAILED
    if not laws:
        print(f"{PROG}: no force law to write", file=sys.stderr)
        return EXIT_FAILED
    if not args.quiet:
        for law, src in zip(laws, sources):
            print(f"{law.curve:<40s} {law.segment:<8s} {len(law):6d} points, D = {law.separation.min() * 1e9:7.2f} "
                  f"to {law.separation.max() * 1e9:7.2f} nm, {law.excluded} left out, zero: {law.zero.split(':')[0]}")
    settings = {"degree": args.degree, "far": args.far, "contact": contact, "segments": list(segments),
                "viscosity": model.viscosity, "viscosity_rel_se": model.viscosity_rel_se, "radius": model.radius,
                "radius_rel_se": model.radius_rel_se, "gap_offset": model.gap_offset,
                "gap_offset_se": model.gap_offset_se, "min_separation": model.min_separation,
                "calibration": calibration, "failed_curves": failed, "unreadable_files": bad_files}
    summary = f"{len(laws)} force law{'s' if len(laws) != 1 else ''} from {worked} curve{'s' if worked != 1 else ''}"
    if what:
        summary += f" ({what}: left out)"
    if out is not None:
        write_force_laws(laws, out, overwrite=args.overwrite, settings=settings, sources=sources)
        print(f"{summary} written to {out}")
    elif csv is None:
        print(summary)
    if csv is not None:
        write_csv(laws_table(laws, sources), csv, args.overwrite)
        print(f"table (separation [m], force [N], force_se [N], energy [J/m^2]) written to {csv}")
    if png is not None:
        plot_laws(laws).savefig(png)
        print(f"plot written to {png}")
    return EXIT_OK


def _laws_of_files(files, args, calibration, contact, model, segments):
    """Every file read and every curve turned into laws; one line per unreadable file or failed curve.

    Returns (laws, their sources, unreadable files, failed curves, curves).
    """
    import warnings

    from afm_ehd._core.progress import tqdm

    progress = show_progress(args)
    bad_files, failed, laws, sources, n_curves = 0, 0, [], [], 0
    for path in tqdm(files, desc="forcelaw", unit="file", disable=not progress or len(files) < 2, leave=False):
        try:
            curves = _read(path, calibration)
        except Exception as exc:  # noqa: BLE001 -- instrument readers raise all sorts; one line each, go on
            if args.debug:
                raise
            bad_files += 1
            print(f"{_report(exc)} (file {path})", file=sys.stderr)
            continue
        for curve in tqdm(curves, desc=path.name, unit="curve", disable=not progress or len(curves) < 2,
                          leave=False):
            n_curves += 1
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)  # a NaN on the way is a failure, not a law
                    got = process_curve(curve, degree=args.degree, far=args.far, contact=contact, model=model,
                                        segments=segments)
            except Exception as exc:  # noqa: BLE001 -- one line per failed curve, the others go on
                if args.debug:
                    raise
                failed += 1
                print(f"{_report(exc)} (file {path})", file=sys.stderr)
                continue
            for law in got.values():
                laws.append(law)
                sources.append({"file": str(path), "index": curve.metadata.index})

    return laws, sources, bad_files, failed, n_curves
