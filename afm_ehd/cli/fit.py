"""``afm-ehd fit``: lmfit fit of E, nu (and the rest) to a G* table or a force curve, parameters from a TOML file."""
from __future__ import annotations

import math
from pathlib import Path

from ._common import EXIT_OK, UsageError, figure_path, show_progress

REPORT_SUFFIXES = (".txt", ".json")


CURVE_SUFFIXES = (".h5", ".hdf5")


def load_curve_data(args):
    """CurveData of one preprocessed curve of an afm_ehd curve file (baseline, constant-compliance zero)."""
    from ..analysis.fitting import CurveData
    from ..analysis.forcecurves import ContactPointError, preprocess
    from ..io import read_curves
    from ..measurements import CurveDataError

    try:
        curves = read_curves(args.data)
    except (OSError, ValueError, KeyError) as exc:
        raise UsageError(f"{args.data}: cannot read as a force-curve file: {exc}") from None
    if not 0 <= args.curve_index < len(curves):
        raise UsageError(f"--curve-index {args.curve_index}: {args.data} holds {len(curves)} curve(s)")
    try:
        curve = preprocess(curves[args.curve_index])
        return CurveData.from_force_curve(curve, min_separation=args.min_separation,
                                          max_separation=args.max_separation, cantilever=not args.tip_trajectory)
    except (CurveDataError, ContactPointError, ValueError) as exc:
        raise UsageError(f"{args.data}: {exc}") from None


def load_table(value: str):
    """A G* table: CSV with gap (or mean_gap) [m], frequency [Hz], G_storage, G_loss [N/m] and their errors."""
    import pandas as pd

    path = Path(value)
    if path.is_dir():
        raise UsageError(f"{value} is a directory; give a G* table (.csv, e.g. from afm-ehd modulus)")
    if not path.exists():
        raise UsageError(f"{value} does not exist")
    if path.suffix.lower() != ".csv":
        raise UsageError(f"{value}: unknown table type '{path.suffix}'; give a CSV G* table "
                         "(columns gap or mean_gap [m], frequency [Hz], G_storage, G_loss [N/m], their _err)")
    try:
        return pd.read_csv(path, comment="#")
    except (OSError, ValueError) as exc:
        raise UsageError(f"{value}: cannot read as CSV: {exc}") from None


def load_parameters(value: str):
    from ..io.parameter_toml import ParameterFileError, read_parameters

    if not Path(value).exists():
        raise UsageError(f"--params {value} does not exist")
    try:
        return read_parameters(value)
    except ParameterFileError as exc:
        raise UsageError(str(exc)) from None


def lmfit_parameters(file_params: dict, model, data, source: str):
    """lmfit Parameters: the file's, checked against what the model reads; the gap offset's default bounds added."""
    from ..analysis.fitting import guess_parameters

    needed = set(model.parameter_names())
    missing = sorted(needed - set(file_params))
    if missing:
        raise UsageError(f"--params {source}: lacks {missing}, read by the {model.wall} model "
                         f"(it reads {sorted(needed)}); add a [parameters.<name>] table with value (and vary) each")
    unread = sorted(n for n, p in file_params.items() if n not in needed and p.expr is None)
    if unread:
        raise UsageError(f"--params {source}: {unread} are read by no part of the {model.wall} model "
                         f"(it reads {sorted(needed)}; derived quantities need an expr); remove them or change "
                         "--wall / --surface-forces")
    specs = {}
    for name, p in file_params.items():
        if name not in needed:
            continue
        spec = {"expr": p.expr} if p.expr is not None else {"value": p.value, "vary": p.vary}
        if math.isfinite(p.min):
            spec["min"] = p.min
        if math.isfinite(p.max):
            spec["max"] = p.max
        specs[name] = spec
    free = tuple(n for n, p in file_params.items() if p.vary and p.expr is None)
    params = guess_parameters(data, model=model, vary=free, values=specs)
    for name, p in file_params.items():  # derived quantities (expr only), reported with the fit
        if name not in needed:
            params.add(name, expr=p.expr)
    return params


def cmd_fit(args) -> int:
    from ..analysis.fitting import ForceCurveModel, GStarData, GStarModel, fit

    is_curve = Path(args.data).suffix.lower() in CURVE_SUFFIXES
    if is_curve and not Path(args.data).exists():
        raise UsageError(f"{args.data} does not exist")
    table = None if is_curve else load_table(args.data)
    file_params = load_parameters(args.params)
    if not (math.isfinite(args.radius) and args.radius > 0):
        raise UsageError(f"--radius must be a finite number > 0 m, got {args.radius:g}")
    forces = tuple(f.strip() for f in args.surface_forces.split(",") if f.strip()) if args.surface_forces else ()
    out = None
    if args.output:
        out = Path(args.output)
        if out.suffix.lower() not in REPORT_SUFFIXES:
            raise UsageError(f"-o {args.output}: unknown report type '{out.suffix}'; use .txt (the report) or "
                             ".json (the result, read back with afm_ehd.analysis.fitting.load_fit)")
        if out.exists() and not args.overwrite:
            raise UsageError(f"-o {args.output} already exists; pass --overwrite to replace it")
        if not out.parent.is_dir():
            raise UsageError(f"-o {args.output}: the directory {out.parent} does not exist")
    png = None
    if args.plot is not None:
        default = (out.with_suffix(".png") if out else Path(f"{Path(args.data).stem}_fit.png"))
        png = figure_path("--plot", args.plot or str(default), default.name)
    try:
        if is_curve:
            data = load_curve_data(args)
            model = ForceCurveModel(radius=args.radius, wall=args.wall, surface_forces=forces,
                                    cantilever=not args.tip_trajectory)
        else:
            data = GStarData.from_frame(table, relative_error=args.relative_error)
            model = GStarModel(radius=args.radius, wall=args.wall, surface_forces=forces)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    params = lmfit_parameters(file_params, model, data, args.params)
    if not args.quiet:
        free = [n for n, p in params.items() if p.vary and p.expr is None]
        what = "samples" if is_curve else "rows"
        print(f"{data.size} {what} of {args.data}; probe radius {model.radius:g} m, wall {model.wall}, surface forces "
              f"{', '.join(forces) or 'none'}; free: {', '.join(free) or 'none'}")
    result = fit(data, params, model=model, method=args.method, progress=show_progress(args))
    report = (f"# afm-ehd fit {args.data} --params {args.params}\n# probe radius {model.radius!r} m, wall "
              f"{model.wall}, surface forces: {', '.join(forces) or 'none'}\n"
              + result.fit_report(show_correl=not args.no_correlations) + "\n")
    if out is None:
        print(report, end="")
    elif out.suffix.lower() == ".json":
        _replace(out, lambda tmp: result.save(tmp))
        print(f"fit result written to {out}")
    else:
        _replace(out, lambda tmp: tmp.write_text(report, encoding="utf-8"))
        print(f"report written to {out}")
    if png is not None:
        import matplotlib.pyplot as plt

        fig = result.plot(png)
        plt.close(fig)
        print(f"plot written to {png}")
    return EXIT_OK


def _replace(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename: never half a report under ``path``."""
    import os

    tmp = path.with_name(f"{path.stem}.partial-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
