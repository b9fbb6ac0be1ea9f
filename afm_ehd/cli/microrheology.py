"""``afm-ehd microrheology``: G', G'' [Pa] of every modulation segment of JPK microrheology files, one row each."""
from __future__ import annotations

import math
import warnings
from pathlib import Path

from ._common import UsageError, add_common, data_path, figure_path, write_csv

EXAMPLES = """examples:
  afm-ehd microrheology map.jpk-force-map --radius 5e-6 --poisson-ratio 0.5 -o table.csv --plot
  afm-ehd microrheology cell*.jpk-force --shape pyramid --half-angle 0.6109 -o table.csv --fit power_law,zener
  afm-ehd microrheology map.jpk-force-map --radius 5e-6 --piezo-reference glass.jpk-force-map \\
          --drag-coefficient 2e-6 --thickness 4e-6 -o table.csv
FILES are JPK files with modulation segments (.jpk-force, .jpk-force-map, .jpk-qi-data) or force-curve files of
afm_ehd's own layouts holding them. Each segment: complex contact stiffness from base height and deflection,
piezo-lag (--piezo-reference, a hard sample measured at the same frequencies) and drag (--drag-coefficient, or
--viscosity with --drag-gap for the sphere-wall law) corrections, then E*, G* in Pa at the working indentation
(from the approach, or --indentation). The table has one row per curve and frequency; --fit adds the master
curve's fits, printed and written next to the table (<table>_master.csv). A curve that fails prints one line and
is skipped; exit 1 if no curve could be analysed."""


def add_parser(sub, formatter) -> None:
    """The ``microrheology`` subcommand's arguments."""
    p = sub.add_parser("microrheology", help="G', G'' [Pa] from JPK modulation (microrheology) recordings",
                       epilog=EXAMPLES, formatter_class=formatter,
                       description="Storage and loss moduli [Pa] of each modulation segment, with standard errors.")
    p.add_argument("files", nargs="+", metavar="FILE", help="JPK files with modulation segments")
    p.add_argument("-o", "--output", default=None, metavar="CSV", help="write the table (CSV); else print it")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG",
                   help="plot the master curve G'(f), G''(f) (default: next to the table)")
    p.add_argument("--shape", choices=["paraboloid", "sphere", "pyramid", "cone"], default="paraboloid",
                   help="indenter shape (default paraboloid)")
    p.add_argument("--radius", type=float, default=None, help="probe radius R [m] (paraboloid, sphere)")
    p.add_argument("--half-angle", type=float, default=None, metavar="RAD",
                   help="half-opening angle [rad] (pyramid, cone; 35 deg = 0.6109 rad)")
    p.add_argument("--poisson-ratio", type=float, default=0.5, help="sample Poisson ratio (default 0.5)")
    p.add_argument("--spring-constant", type=float, default=None, help="k [N/m] (default: from the file)")
    p.add_argument("--sensitivity", type=float, default=None, help="InvOLS [m/V] (default: from the file)")
    p.add_argument("--indentation", type=float, default=None, help="working indentation [m] (default: approach)")
    p.add_argument("--thickness", type=float, default=None, help="sample thickness [m]: bottom-effect correction")
    p.add_argument("--sliding", action="store_true", help="sample not bonded to the substrate (bottom effect)")
    p.add_argument("--bottom-model", choices=["garcia", "dimitriadis", "layer"], default="garcia",
                   help="bottom-effect model: Garcia 2018 or Dimitriadis 2002 series, or the exact bonded layer")
    p.add_argument("--piezo-reference", default=None, metavar="FILE",
                   help="modulation file on a hard reference: piezo lag correction")
    p.add_argument("--drag-coefficient", type=float, default=None, help="drag b at contact [N s/m]")
    p.add_argument("--viscosity", type=float, default=None, help="liquid viscosity [Pa s] (sphere-wall drag)")
    p.add_argument("--drag-gap", type=float, default=None, help="effective gap [m] of the sphere-wall drag")
    p.add_argument("--quantity", choices=["G", "E"], default="G", help="modulus of the master curve and fits")
    p.add_argument("--fit", default=None, metavar="LAWS", help="fit the master curve: power_law, zener or both")
    p.add_argument("--overwrite", action="store_true", help="replace an existing table")
    add_common(p, suppress=True)


def _read(path, args):
    from ..io import read_curves
    from ..io.jpk_modulation import JPK_SUFFIXES, read_jpk_modulation

    p = Path(path)
    if not p.exists():
        raise UsageError(f"{path} does not exist")
    try:
        if p.name.lower().endswith(JPK_SUFFIXES):
            return read_jpk_modulation(p, spring_constant=args.spring_constant, sensitivity=args.sensitivity,
                                       probe_radius=args.radius)
        return read_curves(p)
    except (OSError, ValueError, TypeError) as exc:
        raise UsageError(f"{path}: {exc}") from None


def cmd_microrheology(args) -> int:
    from ..analysis.microrheology import Indenter, master_curve, plot_master

    files = [Path(f) for f in args.files]
    out = data_path("-o", args.output, args.overwrite, allowed=("csv",), inputs=files)[0] if args.output else None
    mpath = None
    if out is not None:
        mpath = data_path("-o", str(out.with_name(out.stem + "_master.csv")), args.overwrite, allowed=("csv",),
                          inputs=files)[0]
    png = None
    if args.plot is not None:
        default = out.with_suffix(".png").name if out else "microrheology.png"
        png = figure_path("--plot", args.plot or (str(out.with_suffix(".png")) if out else default), default)
    laws = []
    if args.fit:
        laws = [s.strip() for s in args.fit.split(",") if s.strip()]
        bad = [s for s in laws if s not in ("power_law", "zener")]
        if bad:
            raise UsageError(f"--fit: unknown laws {bad}; allowed: power_law, zener")
    try:
        indenter = Indenter(args.shape, radius=args.radius if args.shape in ("paraboloid", "sphere") else None,
                            half_angle=args.half_angle if args.shape in ("pyramid", "cone") else None)
    except ValueError as exc:
        raise UsageError(f"--shape {args.shape}: {exc} (--radius / --half-angle)") from None
    if not 0.0 <= args.poisson_ratio <= 0.5:
        raise UsageError(f"--poisson-ratio must lie in [0, 0.5], got {args.poisson_ratio}")
    for name in ("indentation", "thickness", "drag_coefficient", "viscosity", "drag_gap", "spring_constant",
                 "sensitivity"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise UsageError(f"--{name.replace('_', '-')} must be > 0, got {v}")
    drag, piezo = _corrections(args)
    import pandas as pd

    frames = _analyse_files(files, args, indenter, piezo, drag)
    if not frames:
        print("no curve could be analysed")
        return 1
    frame = pd.concat(frames, ignore_index=True)
    q = args.quantity
    if out is None:
        with pd.option_context("display.width", 200, "display.max_columns", 9):
            print(frame[["curve", "frequency", f"{q}_storage", f"{q}_storage_se", f"{q}_loss", f"{q}_loss_se",
                         "indentation", "loss_tangent"]].to_string(index=False))
    else:
        write_csv(frame, out, args.overwrite)
        print(f"{len(frame)} segments of {frame['curve'].nunique()} curves: {q}', {q}'' [Pa] written to {out}")
    master = master_curve(frame, q)
    fits = _fit_laws(master, q, laws)
    if mpath is not None:
        write_csv(master, mpath, args.overwrite)
        print(f"master curve written to {mpath}")
    if png is not None:
        ax = plot_master(master, q, fits)
        ax.figure.savefig(png)
        print(f"plot written to {png}")
    return 0


def _corrections(args):
    """The drag correction and the piezo lag (from the hard reference file) the options ask for, or None."""
    from ..analysis.microrheology import DragCorrection, piezo_lag_from_reference

    drag = None
    if args.drag_coefficient is not None:
        drag = DragCorrection(args.drag_coefficient)
    elif args.viscosity is not None:
        if args.drag_gap is None or args.radius is None:
            raise UsageError("--viscosity (sphere-wall drag) needs --drag-gap and --radius")
        drag = DragCorrection.sphere(args.viscosity, args.radius, args.drag_gap)
    piezo = None
    if args.piezo_reference:
        ref = _read(args.piezo_reference, args)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                piezo = piezo_lag_from_reference(ref)
        except ValueError as exc:
            raise UsageError(f"--piezo-reference {args.piezo_reference}: {exc}") from None
        print("piezo lag [deg] at " + ", ".join(f"{f:g} Hz: {p:.3g}" for f, p in zip(piezo.frequency,
                                                                                 piezo.phase_degrees)))
    return drag, piezo


def _analyse_files(files, args, indenter, piezo, drag):
    """Per file, the table of every segment (failed curves printed and left out)."""
    from ..analysis.microrheology import analyse_map

    frames = []
    for path in files:
        fmap = _read(path, args)
        table = analyse_map(fmap, indenter, args.poisson_ratio, indentation=args.indentation, piezo=piezo,
                            drag=drag, thickness=args.thickness, bonded=not args.sliding,
                            bottom_model="dimitriadis" if args.sliding else args.bottom_model)
        for name, msg in table.failed:
            print(f"{name}: skipped: {msg}")
        if not table.frame.empty:
            frames.append(table.frame.assign(file=str(path)))
    return frames


def _fit_laws(master, q, laws):
    """Each law fitted to the master curve, printed; the fits that worked."""
    from ..analysis.microrheology import fit_spectrum, spectrum

    fits = []
    for law in laws:
        try:
            res = fit_spectrum(spectrum(master, q, "max"), law)
        except (ValueError, RuntimeError) as exc:
            print(f"{law} fit failed: {exc}")
            continue
        fits.append(res)
        vals = ", ".join(f"{k} = {p.value:.4g} +- {(p.stderr or math.nan):.2g}" for k, p in res.params.items())
        print(f"{law} ({q}): {vals} (reduced chi^2 {res.redchi:.3g})")
    return fits
