"""``afm-ehd fit``: lmfit fit of E, nu (and the rest) to a G* table, a force curve or a static force law.

Parameters come from a TOML file (required for G* tables and force curves;
for force laws the starting values are guessed from the law when none is
given).
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

from ._common import EXIT_OK, UsageError, add_calibration, add_common, figure_path, show_progress

REPORT_SUFFIXES = (".txt", ".json")


CURVE_SUFFIXES = (".h5", ".hdf5")
#: ``--model`` choices and the data each fits.
MODEL_CHOICES = ("gstar", "force_curve", "force_law", "dlvo", "indentation")
LAW_MODELS = ("force_law", "dlvo")


def add_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd fit`` on the subparsers ``sub``."""
    p = sub.add_parser("fit", help="fit E, nu, A, psi ... to a G* table, a force curve or a force law (lmfit)",
                       epilog=examples, formatter_class=formatter,
                       description="Weighted least-squares fit of the coating (and liquid, surface-force, offset) "
                                   "parameters to a G*(D, f) table, with linear_response as the model, to a "
                                   "force curve (afm_ehd HDF5 curve file), with simulate on its measured trajectory, "
                                   "or of the surface-force parameters to a static force law (afm-ehd forcelaw's "
                                   "HDF5 file).")
    p.add_argument("data", metavar="DATA", help="G* table (.csv), force-curve file or force-law file (.h5)")
    p.add_argument("--model", default=None, choices=("gstar", "force_curve", "force_law", "dlvo", "indentation"),
                   help="what to fit (default: by the data: gstar for a table, force_curve for a curve file, dlvo "
                        "for a force-law file, indentation for an instrument file; force_law fits the "
                        "--surface-forces laws to a force law; indentation: E and contact point of the contact part)")
    p.add_argument("--indentation-law", default="hertz", choices=("hertz", "sneddon_sphere", "jkr", "dmt",
                                                                 "power_law_rheology"),
                   help="--model indentation: the contact law (default hertz; afm-ehd indent has them all)")
    add_calibration(p, "--model indentation: ")
    p.add_argument("--params", default=None, metavar="TOML",
                   help="fit-parameter file (TOML); required except for force laws (default: guessed from the law)")
    p.add_argument("--radius", type=float, default=None, metavar="R",
                   help="probe radius [m]; required except for force laws (which carry theirs)")
    p.add_argument("--salt", type=float, default=None, metavar="C",
                   help="dlvo: the 1:1 salt concentration the liquid was made with [mol/L]; a fitted Debye length "
                        "far from its value is flagged")
    p.add_argument("--wall", default="half_space", choices=("half_space", "layer", "rigid"),
                   help="the model's wall (default half_space)")
    p.add_argument("--surface-forces", default=None, metavar="LIST",
                   help="surface forces of the model: van_der_waals, double_layer (comma-separated)")
    p.add_argument("--relative-error", type=float, default=None, metavar="X",
                   help="use X |G*| as the errors (for tables without error columns)")
    p.add_argument("--method", default="leastsq", help="lmfit minimiser (default leastsq)")
    p.add_argument("--curve-index", type=int, default=0, metavar="I",
                   help="force curves and laws: which curve (force law) of the file")
    p.add_argument("--min-separation", type=float, default=None, metavar="D",
                   help="force curves and laws: leave out samples below this separation [m] (contact, jumps)")
    p.add_argument("--max-separation", type=float, default=None, metavar="D",
                   help="force curves and laws: leave out samples above this separation [m]")
    p.add_argument("--tip-trajectory", action="store_true",
                   help="force curves: fit the force on the measured tip trajectory with no cantilever in the "
                        "model (quasi-static on a rigid wall); default: base height and deflection, spring in the "
                        "model (its spring_constant a parameter)")
    p.add_argument("-o", "--output", default=None, metavar="FILE",
                   help="write the report (.txt) or the result (.json); else print the report")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG",
                   help="data, model and normalised residuals (default name: the output's, .png)")
    p.add_argument("--no-correlations", action="store_true", help="leave the correlations out of the report")
    p.add_argument("--overwrite", action="store_true", help="replace an existing report")
    p.add_argument("--progress", action="store_true", help="show a progress bar even when not on a terminal")
    add_common(p, suppress=True)


def _hdf5_problem(path: Path):
    """Why an .h5 file cannot be fitted before its kind is asked (empty, damaged, a simulation result), or None."""
    import h5py

    from ..io.checksums import check_userblock

    if path.stat().st_size == 0:
        return "the file is empty (0 bytes)"
    check_userblock(path)  # ChecksumError before HDF5 parses a damaged file of ours (it can hang on one)
    try:
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("format")
    except OSError:
        return "not a readable HDF5 file (h5py cannot open it): the file is truncated or damaged"
    if kind == "afm_ehd.result":
        return "an afm_ehd simulation result, not data to fit (read it with afm_ehd.read_result)"
    return None


def data_model(args) -> str:
    """The model to fit: ``--model``, else by the data (a .csv: gstar; a force-law file: dlvo; else force_curve)."""
    path = Path(args.data)
    if path.suffix.lower() in CURVE_SUFFIXES:
        if not path.exists():
            raise UsageError(f"{args.data} does not exist")
        from ..io import is_force_laws_hdf5

        problem = _hdf5_problem(path)
        if problem:
            raise UsageError(f"{args.data}: {problem}")
        found = "dlvo" if is_force_laws_hdf5(path) else "force_curve"
    elif path.suffix.lower() != ".csv":  # an instrument file (jpk-force, ibw, txt, ...): contact mechanics
        found = "indentation"
    else:
        found = "gstar"
    model = args.model or found
    if model == "indentation":  # any force-curve file (an AFM Workshop curve is a .csv): cli/indent.py reads it
        return model
    if (model in LAW_MODELS) != (found == "dlvo") or (model == "gstar") != (found == "gstar"):
        kind = {"dlvo": "a force-law file", "force_curve": "a force-curve file", "gstar": "a G* table"}[found]
        raise UsageError(f"--model {model} does not fit {args.data}, which is {kind} (models for it: "
                         f"{', '.join(LAW_MODELS) if found == 'dlvo' else found})")
    return model


def _one_of_file(args, read, what: str, item: str):
    """Item ``--curve-index`` of a file read by ``read``, or a UsageError naming the file and the index."""
    try:
        items = read(args.data)
    except (OSError, ValueError, KeyError) as exc:
        raise UsageError(f"{args.data}: cannot read as a {what} file: {exc}") from None
    if not 0 <= args.curve_index < len(items):
        raise UsageError(f"--curve-index {args.curve_index}: {args.data} holds {len(items)} {item}(s)")
    return items[args.curve_index]


def load_force_law(args):
    """One static force law of an afm_ehd force-law file (from afm-ehd forcelaw)."""
    from ..io import read_force_laws

    return _one_of_file(args, read_force_laws, "force-law", "force law")


def load_curve_data(args):
    """CurveData of one preprocessed curve of an afm_ehd curve file (baseline, constant-compliance zero)."""
    from ..analysis.fitting import CurveData
    from ..analysis.forcecurves import ContactPointError, preprocess
    from ..io import read_curves
    from ..measurements import CurveDataError

    raw = _one_of_file(args, read_curves, "force-curve", "curve")
    try:
        curve = preprocess(raw)
        return CurveData.from_force_curve(curve, min_separation=args.min_separation,
                                          max_separation=args.max_separation, cantilever=not args.tip_trajectory)
    except (CurveDataError, ContactPointError, ValueError) as exc:
        raise UsageError(f"{args.data}: {exc}") from None


def load_table(value: str):
    """A G* table: CSV with gap (or mean_gap) [m], frequency [Hz], G_storage, G_loss [N/m] and their errors."""
    from ..io.checksums import read_table

    path = Path(value)
    if path.is_dir():
        raise UsageError(f"{value} is a directory; give a G* table (.csv, e.g. from afm-ehd modulus)")
    if not path.exists():
        raise UsageError(f"{value} does not exist")
    if path.suffix.lower() != ".csv":
        raise UsageError(f"{value}: unknown table type '{path.suffix}'; give a CSV G* table "
                         "(columns gap or mean_gap [m], frequency [Hz], G_storage, G_loss [N/m], their _se)")
    try:
        table = read_table(path)
    except (OSError, ValueError) as exc:
        raise UsageError(f"{value}: cannot read as CSV: {exc}") from None
    from .._core.deprecation import with_renamed_columns

    with warnings.catch_warnings():
        # the CLI hides deprecations (they are for the developers of the code issuing them), but an old
        # file's _err columns are the user's to rename: say so on stderr, once
        warnings.simplefilter("always", DeprecationWarning)
        return with_renamed_columns(table, source=value)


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
    what = f"{model.wall} model" if hasattr(model, "wall") else f"{model.name} model"
    missing = sorted(needed - set(file_params))
    if missing:
        raise UsageError(f"--params {source}: lacks {missing}, read by the {what} "
                         f"(it reads {sorted(needed)}); add a [parameters.<name>] table with value (and vary) each")
    unread = sorted(n for n, p in file_params.items() if n not in needed and p.expr is None)
    if unread:
        raise UsageError(f"--params {source}: {unread} are read by no part of the {what} "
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
    from ..analysis.fitting import fit

    kind = data_model(args)
    if kind == "indentation":  # closed-form contact laws: afm_ehd.analysis.indentation.fit_indentation
        from .indent import cmd_fit_indentation

        return cmd_fit_indentation(args)
    is_curve = kind == "force_curve"
    is_law = kind in LAW_MODELS
    table = load_table(args.data) if kind == "gstar" else None
    if args.params is None and not is_law:
        raise UsageError(f"--params is required to fit {'a force curve' if is_curve else 'a G* table'} "
                         "(a TOML file of starting values, see example_data/gstar_params.toml)")
    file_params = load_parameters(args.params) if args.params is not None else None
    if args.radius is None and not is_law:
        raise UsageError("--radius is required (the probe radius [m]; force laws carry their own)")
    if args.radius is not None and not (math.isfinite(args.radius) and args.radius > 0):
        raise UsageError(f"--radius must be a finite number > 0 m, got {args.radius:g}")
    if args.salt is not None and kind != "dlvo":
        raise UsageError("--salt is for --model dlvo (the stated salt a fitted Debye length is checked against)")
    from .forcelaw import warn_implausible  # SI plausibility (UnitWarning) as Scene and afm-ehd forcelaw check it

    warn_implausible({"--radius": args.radius, "--salt": args.salt, "--min-separation": args.min_separation,
                      "--max-separation": args.max_separation}, command="fit")
    forces = tuple(f.strip() for f in args.surface_forces.split(",") if f.strip()) if args.surface_forces else ()
    out, png = _output_paths(args)
    data, model = _data_and_model(args, kind, table, forces)
    try:
        if file_params is None:  # a force law without --params: every law parameter and the offset free
            from ..analysis.fitting import guess_parameters

            params = guess_parameters(data, model=model, vary=model.parameter_names())
        else:
            params = lmfit_parameters(file_params, model, data, args.params)
    except ValueError as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    setting, header = _report_header(args, kind, data, model, forces)
    if not args.quiet:
        free = [n for n, p in params.items() if p.vary and p.expr is None]
        print(f"{setting}; free: {', '.join(free) or 'none'}")
    try:
        result = fit(data, params, model=model, method=args.method, progress=show_progress(args))
    except ValueError as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    write_report(result, header, out, correlations=not args.no_correlations)
    if png is not None:
        import matplotlib.pyplot as plt

        fig = result.plot(png)
        plt.close(fig)
        print(f"plot written to {png}")
    return EXIT_OK


def _output_paths(args):
    """The report (-o) and plot (--plot) paths of ``afm-ehd fit``, checked before any work."""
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
    return out, png


def _data_and_model(args, kind, table, forces):
    """The data to fit and the registered model that fits it, by ``kind``."""
    from ..analysis.fitting import DLVOModel, ForceCurveModel, ForceLawModel, GStarData, GStarModel

    is_law, is_curve = kind in LAW_MODELS, kind == "force_curve"
    try:
        if is_law:
            data = load_force_law(args)
            if args.radius is not None and not math.isclose(args.radius, data.radius, rel_tol=1e-9):
                raise UsageError(f"--radius {args.radius:g} m differs from the force law's own radius "
                                 f"{data.radius:g} m (the law was derived with it); leave --radius out")
            rng = None if args.min_separation is None and args.max_separation is None else (
                args.min_separation if args.min_separation is not None else -math.inf,
                args.max_separation if args.max_separation is not None else math.inf)
            if kind == "dlvo":
                if forces and set(forces) != {"van_der_waals", "double_layer"}:
                    raise UsageError(f"--surface-forces {args.surface_forces}: the dlvo model is van_der_waals and "
                                     "double_layer; use --model force_law for other laws")
                model = DLVOModel(salt=args.salt, separation_range=rng)
            else:
                model = ForceLawModel(forces or ("van_der_waals", "double_layer"), separation_range=rng)
        elif is_curve:
            data = load_curve_data(args)
            model = ForceCurveModel(radius=args.radius, wall=args.wall, surface_forces=forces,
                                    cantilever=not args.tip_trajectory)
        else:
            data = GStarData.from_frame(table, relative_error=args.relative_error)
            model = GStarModel(radius=args.radius, wall=args.wall, surface_forces=forces)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{args.data}: {exc}") from None
    return data, model


def _report_header(args, kind, data, model, forces):
    """The one-line setting printed before the fit and the header of its report."""
    is_law, is_curve = kind in LAW_MODELS, kind == "force_curve"
    if is_law:
        laws = ", ".join(model.surface_forces)
        setting = f"{len(data)} points of force law {args.curve_index} ({data.curve or 'unnamed'}, {data.segment})"
        header = f"# afm-ehd fit {args.data} --model {kind}\n# probe radius {data.radius!r} m, laws: {laws}\n"
    else:
        what = "samples" if is_curve else "rows"
        laws = ", ".join(forces) or "none"
        setting = (f"{data.size} {what} of {args.data}; probe radius {model.radius:g} m, wall {model.wall}, "
                   f"surface forces {laws}")
        header = (f"# afm-ehd fit {args.data} --params {args.params}\n# probe radius {model.radius!r} m, wall "
                  f"{model.wall}, surface forces: {laws}\n")
    return setting, header


def write_report(result, header: str, out: Path | None, correlations: bool = True) -> None:
    """A fit's report to stdout (``out`` None), its JSON (``.json``, :meth:`FitResult.save`) or the report as
    text with its SHA-256 beside it; both written through a temporary file."""
    report = header + result.fit_report(show_correl=correlations) + "\n"
    if out is None:
        print(report, end="")
    elif out.suffix.lower() == ".json":
        _replace(out, lambda tmp: result.save(tmp))
        print(f"fit result written to {out}")
    else:
        _replace(out, lambda tmp: tmp.write_text(report, encoding="utf-8"), sidecar=True)
        print(f"report written to {out}")


def _replace(path: Path, write, sidecar: bool = False) -> None:
    """Write through a temporary file in the same folder, then rename: never half a report under ``path``
    (``sidecar``: with its SHA-256 in ``<name>.sha256``)."""
    import os

    from ..io.checksums import write_with_sidecar

    tmp = path.with_name(f"{path.stem}.partial-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        if sidecar:
            write_with_sidecar(tmp, path)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
