"""``afm-ehd simulate``, ``afm-ehd describe`` and the default job (``afm-ehd`` without a subcommand)."""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

from ._common import UsageError, add_accuracy, add_common, data_path, figure_path, show_progress, tolerance, write_csv

DEFAULT_PNG = "afm_ehd_default.png"


def add_describe_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd describe`` on the subparsers ``sub``."""
    p = sub.add_parser("describe", help="dimensionless groups, coupling and what will be computed",
                       epilog=examples, formatter_class=formatter,
                       description="Describe scenes: dimensionless groups, scales, coupling, what is computed.")
    p.add_argument("scenes", nargs="*", metavar="SCENE", help="scene files (.toml) or result files (.h5); "
                                                               "none: the built-in representative scene")
    p.add_argument("--toml", action="store_true", help="print the scene as a TOML scene file instead")
    add_common(p, suppress=True)


def add_simulate_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd simulate`` on the subparsers ``sub``."""
    p = sub.add_parser("simulate", help="simulate a scene file in time", epilog=examples,
                       formatter_class=formatter, description="Simulate a scene in time and summarise the run.")
    p.add_argument("scene", nargs="?", default=None, metavar="SCENE", help="scene file (.toml) or result file (.h5)")
    p.add_argument("-o", "--output", default=None, metavar="FILE",
                   help="write the result: .h5 (HDF5, written as the run goes) or .csv (time series)")
    p.add_argument("--csv", nargs="?", const="", default=None, metavar="CSV",
                   help="also write the time series as CSV (default name: the output's or the scene's, .csv)")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG",
                   help="write the paper-style panels (default name: the output's or the scene's, .png)")
    p.add_argument("--cycles", type=float, default=None, help="override an oscillation's number of cycles")
    p.add_argument("--samples", type=int, default=None, help="output samples per cycle of an oscillation, or per ramp (default 200)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.add_argument("--progress", action="store_true", help="show a progress bar even when not on a terminal")
    add_accuracy(p)
    add_common(p, suppress=True)


def load_scene(value: str | None):
    """A scene from a TOML scene file or a result file's stored scene; the built-in default for None."""
    if value is None:
        from ..scene.defaults import representative_scene

        return representative_scene(), "representative"
    path = Path(value)
    if path.is_dir():
        raise UsageError(f"{value} is a directory; give a scene file (.toml) or a result file (.h5)")
    if not path.exists():
        raise UsageError(f"{value} does not exist")
    if path.suffix.lower() in (".h5", ".hdf5", ".he5"):
        from ..io import read_result

        try:
            return read_result(path, allow_incomplete=True).scene, path.stem
        except (OSError, ValueError) as exc:
            raise UsageError(f"{value}: {exc}") from None
    from ..io.scene_toml import SceneFileError, read_scene

    try:
        return read_scene(path), path.stem
    except SceneFileError as exc:
        raise UsageError(str(exc)) from None


def with_cycles(scene, cycles):
    if cycles is None:
        return scene
    if not (math.isfinite(cycles) and cycles > 0):
        raise UsageError(f"--cycles must be a finite number > 0, got {cycles!r}")
    if scene.motion.period is None:
        raise UsageError(f"--cycles applies to an oscillation; this scene's motion is {scene.motion.name}")
    return dataclasses.replace(scene, motion=dataclasses.replace(scene.motion, cycles=cycles))


def simulate_and_report(args, scene, *, png: str | None, output: str | None, csv: str | None) -> int:
    """Check every output before the run, simulate, print the summary, write what was asked."""
    from ..io.hdf5 import ResultFile
    from ..solvers.time_domain import simulate

    overwrite = bool(getattr(args, "overwrite", False))
    tol = tolerance(args.tolerance) if args.tolerance is not None else None
    png_path = figure_path("--png" if args.command is None else "--plot", png, DEFAULT_PNG) if png else None
    h5_path = None
    csv_paths = []
    if output is not None:
        path, kind = data_path("--output" if args.command is None else "-o", output, overwrite)
        if kind == "hdf5":
            h5_path = path
        else:
            csv_paths.append(path)
    if csv is not None:
        path, _ = data_path("--csv", csv, overwrite, allowed=("csv",))
        if path not in csv_paths:
            csv_paths.append(path)
    if len({p.resolve() for p in [*csv_paths, *([h5_path] if h5_path else [])]}) < len(csv_paths) + bool(h5_path):
        raise UsageError("two outputs name the same file")

    if not args.quiet:
        print(scene.describe())
        print()
    t0 = time.perf_counter()
    result = simulate(scene, preset=args.preset, tolerance=tol, progress=show_progress(args),
                      sink=None if h5_path is None else ResultFile(str(h5_path), overwrite),
                      **({"samples": args.samples} if getattr(args, "samples", None) else {}))
    elapsed = time.perf_counter() - t0
    print(result)
    print(f"total wall time including set-up: {elapsed:.2f} s")
    if png_path is not None:
        result.plot(png_path)
        print(f"panels written to {png if Path(png) == png_path else png_path}")
    for path in csv_paths:
        write_csv(result.to_dataframe(), path, overwrite)
        print(f"time series written to {path}")
    if h5_path is not None:
        print(f"result written to {h5_path}")
    return 0


def default_job(args) -> int:
    """The job ``afm-ehd`` does without a subcommand: the paper's representative scene, panels to a PNG."""
    scene, _ = load_scene(None)
    scene = with_cycles(scene, args.cycles)
    return simulate_and_report(args, scene, png=args.png, output=args.output, csv=None)


def cmd_simulate(args) -> int:
    scene, stem = load_scene(args.scene)
    scene = with_cycles(scene, args.cycles)
    if args.samples is not None and args.samples < 2:
        raise UsageError(f"--samples must be >= 2, got {args.samples}")
    base = Path(args.output).with_suffix("") if args.output else Path(stem)
    csv = None
    if args.csv is not None:
        csv = args.csv if args.csv != "" else str(base) + ".csv"
    png = None
    if args.plot is not None:
        png = args.plot if args.plot != "" else str(base) + ".png"
    return simulate_and_report(args, scene, png=png, output=args.output, csv=csv)


def cmd_describe(args) -> int:
    from ..io.scene_toml import scene_to_toml

    for i, value in enumerate(args.scenes or [None]):
        scene, _ = load_scene(value)
        if i:
            print()
        if args.toml:
            print(scene_to_toml(scene), end="")
        else:
            if len(args.scenes) > 1:
                print(f"== {value}")
            print(scene.describe())
    return 0
