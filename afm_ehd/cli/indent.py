"""``afm-ehd indent``: force-curve files (any supported format, or folders of them) to a table of E, contact point
and adhesion, one row per curve, from closed-form indentation fits (:func:`afm_ehd.analysis.indentation.fit_indentation`).

A file or curve that fails gets its error in the table's ``error`` column (and one line on stderr); the batch
goes on. Exit 0 when at least one curve was fitted, 1 when none was, 2 for bad arguments (before any work).
"""
from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

from ._common import EXIT_FAILED, EXIT_OK, UsageError, add_calibration, add_common, data_path, figure_path, write_csv
from .forcelaw import _read, _report, curve_files

PROG = "afm-ehd"
MODELS = ("hertz", "sneddon_sphere", "cone", "pyramid", "jkr", "dmt", "dimitriadis", "exact_layer",
          "power_law_rheology")


def add_parser(sub, formatter_class, epilog):
    p = sub.add_parser("indent", help="force curves to Young's modulus, contact point and adhesion (indentation)",
                       epilog=epilog, formatter_class=formatter_class,
                       description="Indentation fits (Hertz, Sneddon sphere, cone, pyramid, JKR, DMT, Dimitriadis "
                                   "thin layer, the exact bonded layer of the contact solver) with the contact point "
                                   "free; pull-off force and work from the retract. One table row per curve.")
    p.add_argument("curves", nargs="+", metavar="CURVES", help="force-curve files, or folders of them")
    p.add_argument("--model", choices=MODELS, default="hertz", help="indentation law (default hertz: paraboloid)")
    p.add_argument("--radius", type=float, default=None, metavar="R",
                   help="tip radius [m] (default: the file's probe radius)")
    p.add_argument("--nu", type=float, default=0.5, help="Poisson ratio, fixed (default 0.5)")
    p.add_argument("--half-angle", type=float, default=None, metavar="RAD", help="cone/pyramid half-angle [rad]")
    p.add_argument("--thickness", type=float, default=None, metavar="H",
                   help="layer thickness [m] (dimitriadis, exact_layer)")
    p.add_argument("--fit-range", default=None, metavar="MIN,MAX",
                   help="indentation window [m] about the estimated contact point, MAX > 0, e.g. "
                        "--fit-range=-2e-6,1e-6 (with '=': argparse reads '-2e-6' alone as an option)")
    p.add_argument("--segment", choices=("approach", "retract"), default="approach", help="segment fitted")
    p.add_argument("--contact-method", choices=("piecewise", "deviation", "gradient"), default="piecewise",
                   help="starting contact-point estimator (default piecewise)")
    add_calibration(p)
    p.add_argument("-o", "--output", default=None, metavar="CSV", help="write the table (CSV); else print it")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG",
                   help="force vs indentation of every fitted curve with its fit (default name: the output's, .png)")
    p.add_argument("--map-plot", nargs="?", const="", default=None, metavar="PNG",
                   help="force maps (curves with grid positions): images of E, height (contact point) and pull-off "
                        "force and the histogram of E, one figure per map file (default name: the output's, "
                        "_map.png; several maps: _map-<file>.png)")
    p.add_argument("--checks", action="store_true",
                   help="also fit the retract and the approach's shallow half and compare (columns retract_ratio, "
                        "depth_ratio, drag_ratio, flags: hysteresis, depth-dependent, drag); 3 more fits per curve")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    add_common(p, suppress=True)
    return p


def _check(args):
    for option, value in (("--radius", args.radius), ("--thickness", args.thickness),
                          ("--half-angle", args.half_angle), ("--spring-constant", args.spring_constant),
                          ("--sensitivity", args.sensitivity)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UsageError(f"{option} must be a finite number > 0, got {value:g}")
    if args.model in ("dimitriadis", "exact_layer") and args.thickness is None:
        raise UsageError(f"--model {args.model} needs --thickness [m] (the layer's)")
    if args.model in ("cone", "pyramid") and args.half_angle is None:
        raise UsageError(f"--model {args.model} needs --half-angle [rad]")
    if not (math.isfinite(args.nu) and -1.0 < args.nu <= 0.5):
        raise UsageError(f"--nu must lie in (-1, 0.5] (0.5 = incompressible), got {args.nu:g}")
    if args.radius is not None:
        from ..analysis.fitting.indentation import check_radius

        try:
            check_radius(args.radius)
        except ValueError as exc:
            raise UsageError(f"--radius: {exc}") from None
    if args.fit_range is not None:
        try:
            lo, hi = (float(v) for v in args.fit_range.split(","))
        except ValueError:
            raise UsageError(f"--fit-range {args.fit_range!r}: give MIN,MAX in m, e.g. --fit-range=-2e-6,1e-6") from None
        args.fit_range = (lo, hi)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise UsageError(f"--fit-range MIN MAX needs MIN < MAX [m], got {lo:g} {hi:g}")
        if hi <= 0:
            raise UsageError(f"--fit-range {lo:g} {hi:g} holds no indentation: MAX is the deepest indentation "
                             "fitted and must be > 0 m")


def cmd_indent(args) -> int:
    import pandas as pd

    from ..analysis.indentation import fit_indentation_table

    _check(args)
    files = curve_files(args.curves)
    out = data_path("-o", args.output, args.overwrite, allowed=("csv",))[0] if args.output else None
    png = None
    if args.plot is not None:
        default = (out.with_suffix(".png") if out else Path("indentation.png"))
        png = figure_path("--plot", args.plot or str(default), default.name)
        if png.exists() and not args.overwrite:
            raise UsageError(f"{png} already exists; pass --overwrite to replace it")
    map_png = None
    if args.map_plot is not None:
        default = (out.with_name(out.stem + "_map.png") if out else Path("indentation_map.png"))
        map_png = figure_path("--map-plot", args.map_plot or str(default), default.name)
    calibration = {k: v for k, v in (("spring_constant", args.spring_constant), ("sensitivity", args.sensitivity))
                   if v is not None}
    maps = []
    options = dict(radius=args.radius, nu=args.nu, fit_range=tuple(args.fit_range) if args.fit_range else None,
                   segment=args.segment, half_angle=args.half_angle, thickness=args.thickness,
                   contact_method=args.contact_method, checks=args.checks)
    tables, fitted = [], []
    for path in files:
        try:
            curves = _read(path, calibration)
        except (KeyboardInterrupt, SystemExit, GeneratorExit):
            raise
        except BaseException as exc:  # noqa: B036 -- afmformats' errors derive from BaseException, not Exception;
            # an unreadable file is a row, not the end of the batch
            print(f"{_report(exc)} (file {path})", file=sys.stderr)
            tables.append(pd.DataFrame([{"file": str(path), "curve": "", "error": f"{type(exc).__name__}: {exc}"}]))
            continue
        if calibration:
            curves = [c.with_metadata(**{k: v for k, v in calibration.items() if getattr(c.metadata, k) is None})
                      if any(getattr(c.metadata, k) is None for k in calibration) else c for c in curves]
        table = fit_indentation_table(curves, args.model, **options)
        table.insert(0, "file", str(path))
        for _, row in table.iterrows():
            if row["error"]:
                print(f"{PROG}: {row['curve']}: {row['error']} (file {path})", file=sys.stderr)
        tables.append(table)
        if map_png is not None and "ix" in table and (table["error"] == "").any():
            maps.append((path, table))
        if png is not None:
            fitted += [(c, row) for c, (_, row) in zip(curves, table.iterrows()) if not row["error"]]
    table = pd.concat(tables, ignore_index=True)
    n_ok = int((table["error"] == "").sum())
    if out is not None:
        write_csv(table, out, args.overwrite)
        print(f"{n_ok} of {len(table)} curves fitted ({args.model}); table written to {out}")
    else:
        cols = [c for c in ("curve", "E", "E_se", "contact_point", "contact_point_se", "pull_off_force",
                            "retract_ratio", "depth_ratio", "flags", "error") if c in table]
        print(table[cols].to_string(index=False))
    if png is not None and fitted:
        _plot(fitted, args, png)
        print(f"plot written to {png}")
    if map_png is not None:
        _map_plots(maps, map_png, args)
    return EXIT_OK if n_ok else EXIT_FAILED


def _map_plots(maps, map_png, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..analysis.indentation import IndentationMap

    if not maps:
        print(f"{PROG}: --map-plot: no force map among the inputs (no fitted curve has a grid position)",
              file=sys.stderr)
        return
    for path, table in maps:
        t = table[table["ix"].notna()]
        name = map_png if len(maps) == 1 else map_png.with_name(f"{map_png.stem}-{Path(path).stem}{map_png.suffix}")
        if name.exists() and not args.overwrite:
            print(f"{PROG}: {name} already exists; pass --overwrite to replace it", file=sys.stderr)
            continue
        shape = (int(t["ix"].max()) + 1, int(t["iy"].max()) + 1)
        m = IndentationMap(table=t.astype({"ix": int, "iy": int}), shape=shape, model=args.model)
        plt.close(m.plot(path=name, title=f"{Path(path).name}: {args.model}, radius "
                                          f"{args.radius if args.radius else 'from the file'} m, nu {args.nu:g}"))
        print(f"map written to {name}")


def _plot(fitted, args, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..analysis.fitting.indentation import IndentationModel
    from ..analysis.indentation import indentation_data

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for i, (curve, row) in enumerate(fitted[:20]):
        data = indentation_data(curve, args.segment)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = IndentationModel(args.model if args.model in MODELS else "hertz",
                                     radius=args.radius or curve.metadata.probe_radius, half_angle=args.half_angle,
                                     thickness=args.thickness)
        values = {k: row[k] for k in ("E", "contact_point", "baseline") if k in row}
        values["nu"] = args.nu
        if "W" in row and isinstance(row["W"], float) and math.isfinite(row["W"]):
            values["W"] = row["W"]
        delta = data.indentation(values["contact_point"])
        o = np.argsort(delta)
        ax.plot(delta[o], data.force[o] - values["baseline"], ".", ms=1.5, color=f"C{i % 10}", alpha=0.5)
        ax.plot(delta[o], model.predict(values, data)[o] - values["baseline"], "-", lw=1, color=f"C{i % 10}",
                label=f"{row['curve']}: E = {row['E']:.4g} Pa")
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("indentation [m]")
    ax.set_ylabel("force - baseline [N]")
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


# -- afm-ehd fit --model indentation -------------------------------------------------------------------------------
#: afm-ehd fit options that mean nothing for an indentation fit (flagged rather than silently ignored)
_FIT_ONLY = (("--wall", "wall", "half_space"), ("--surface-forces", "surface_forces", None),
             ("--salt", "salt", None), ("--relative-error", "relative_error", None),
             ("--min-separation", "min_separation", None), ("--max-separation", "max_separation", None),
             ("--tip-trajectory", "tip_trajectory", False))


def cmd_fit_indentation(args) -> int:
    """``afm-ehd fit CURVES --model indentation``: one curve of a force-curve file (any readable format) fitted
    by :func:`afm_ehd.analysis.indentation.fit_indentation`; the report, JSON result and plot of ``afm-ehd fit``.

    ``--params`` (optional) gives starting values, ``vary`` and bounds of ``E``, ``nu`` (fixed at 0.5 unless the
    file frees it), ``contact_point``, ``baseline`` (and ``W`` for jkr/dmt); the law is ``--indentation-law``.
    """
    from ..analysis.indentation import NoContactError, fit_indentation
    from .fit import REPORT_SUFFIXES, load_parameters, write_report
    from ._common import figure_path

    for option, name, default in _FIT_ONLY:
        if getattr(args, name, default) != default:
            raise UsageError(f"{option} is not an option of --model indentation (closed-form contact laws on the "
                             "force vs tip position); see afm-ehd indent --help for its options")
    law = getattr(args, "indentation_law", None) or "hertz"
    if args.radius is not None:
        from ..analysis.fitting.indentation import check_radius

        try:
            check_radius(args.radius)
        except ValueError as exc:
            raise UsageError(f"--radius: {exc}") from None
    path = Path(args.data)
    if not path.exists():
        raise UsageError(f"{args.data} does not exist")
    out = Path(args.output) if args.output else None
    if out is not None:
        if out.suffix.lower() not in REPORT_SUFFIXES:
            raise UsageError(f"-o {args.output}: unknown report type '{out.suffix}'; use .txt (the report) or "
                             ".json (the result, read back with afm_ehd.analysis.fitting.load_fit)")
        if out.exists() and not args.overwrite:
            raise UsageError(f"-o {args.output} already exists; pass --overwrite to replace it")
    png = None
    if args.plot is not None:
        default = out.with_suffix(".png") if out else Path(f"{path.stem}_fit.png")
        png = figure_path("--plot", args.plot or str(default), default.name)
    values, nu, vary_nu = {}, 0.5, False
    if args.params is not None:
        allowed = {"E", "nu", "contact_point", "baseline", "W", "fluidity"}
        for name, p in load_parameters(args.params).items():
            if name not in allowed:
                raise UsageError(f"--params {args.params}: {name!r} is not a parameter of the indentation model "
                                 f"(it reads {sorted(allowed)})")
            if name == "nu":
                nu, vary_nu = p.value, bool(p.vary)
                continue
            spec = {"value": p.value, "vary": bool(p.vary)}
            spec.update({k: getattr(p, k) for k in ("min", "max") if math.isfinite(getattr(p, k))})
            values[name] = spec
    for option, value in (("--spring-constant", args.spring_constant), ("--sensitivity", args.sensitivity)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UsageError(f"{option} must be a finite number > 0, got {value:g}")
    calibration = {k: v for k, v in (("spring_constant", args.spring_constant), ("sensitivity", args.sensitivity))
                   if v is not None}
    try:
        curves = _read(path, calibration)
    except (KeyboardInterrupt, SystemExit, GeneratorExit):
        raise
    except BaseException as exc:  # noqa: B036 -- afmformats' errors derive from BaseException
        raise UsageError(f"{args.data}: cannot read as a force-curve file: {_report(exc)[len(PROG) + 2:]}") from None
    if not 0 <= args.curve_index < len(curves):
        raise UsageError(f"--curve-index {args.curve_index}: {args.data} holds {len(curves)} curve(s)")
    curve = curves[args.curve_index]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = fit_indentation(curve, law, radius=args.radius, nu=nu, vary_nu=vary_nu, values=values or None,
                                     method=args.method)
    except (NoContactError, ValueError, TypeError) as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    radius = args.radius if args.radius is not None else curve.metadata.probe_radius
    if not args.quiet:
        free = [n for n, p in result.params.items() if p.vary and p.expr is None]
        print(f"curve {args.curve_index} ({curve.name}) of {args.data}; {law}, radius {radius!r} m; "
              f"free: {', '.join(free)}")
    header = f"# afm-ehd fit {args.data} --model indentation --indentation-law {law}\n# tip radius {radius!r} m\n"
    write_report(result, header, out, correlations=not args.no_correlations)
    if png is not None:
        import matplotlib.pyplot as plt

        plt.close(result.plot(png))
        print(f"plot written to {png}")
    return EXIT_OK
