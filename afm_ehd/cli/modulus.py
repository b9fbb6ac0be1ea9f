"""``afm-ehd modulus``: G', G'' of every recording (CSV or HDF5 result files, or folders of them), one row each."""
from __future__ import annotations

from pathlib import Path

from ._common import UsageError, add_common, data_path, figure_path, show_progress, write_csv

RECORDING_SUFFIXES = (".csv", ".h5", ".hdf5", ".he5")


def add_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd modulus`` on the subparsers ``sub``."""
    p = sub.add_parser("modulus", help="G', G'' of recordings, one row each", epilog=examples,
                       formatter_class=formatter,
                       description="Complex stiffness G', G'' [N/m] of each recording, with standard errors.")
    p.add_argument("recordings", nargs="+", metavar="RECORDING", help="CSV or HDF5 files, or folders of them")
    p.add_argument("-o", "--output", default=None, metavar="CSV", help="write the table (CSV); else print it")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG", help="plot G', G'' against gap")
    p.add_argument("--frequency", type=float, default=None, help="drive frequency [Hz] (default: estimated)")
    p.add_argument("--method", choices=["least_squares", "lockin"], default="least_squares",
                   help="estimator of the complex amplitudes (default least_squares)")
    p.add_argument("--discard-transient", action="store_true", help="drop the start-up cycles before settling")
    p.add_argument("--columns", default=None, metavar="MAP", help="CSV column names, e.g. time=t,apex_height=z,force=F")
    p.add_argument("--overwrite", action="store_true", help="replace an existing table")
    add_common(p, suppress=True)


def recording_files(values: list[str]) -> list[Path]:
    """The files named, with every recording file of a named folder (sorted, not recursive)."""
    files = []
    for value in values:
        path = Path(value)
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in RECORDING_SUFFIXES)
            if not found:
                raise UsageError(f"{value}: the folder holds no recording ({', '.join(RECORDING_SUFFIXES)})")
            files += found
        elif not path.exists():
            raise UsageError(f"{value} does not exist")
        elif path.suffix.lower() not in RECORDING_SUFFIXES:
            raise UsageError(f"{value}: unknown recording type '{path.suffix}'; use "
                             f"{', '.join(RECORDING_SUFFIXES)} (or a folder of them)")
        else:
            files.append(path)
    if len(set(files)) != len(files):
        raise UsageError("a recording is named twice")
    return files


def parse_columns(text: str | None) -> dict | None:
    """'time=t,apex_height=z,force=F' -> {'time': 't', ...}."""
    if not text:
        return None
    out = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise UsageError(f"--columns {text!r}: give name=column pairs, e.g. time=t,apex_height=z,force=F")
        out[key.strip()] = value.strip()
    unknown = set(out) - {"time", "apex_height", "force"}
    if unknown:
        raise UsageError(f"--columns: unknown names {sorted(unknown)}; allowed: time, apex_height, force")
    return out


def _load(path: Path, columns):
    """(recording, frequency known from the file or None)."""
    if path.suffix.lower() == ".csv":
        from ..io.checksums import read_table

        try:
            return read_table(path), None
        except (OSError, ValueError) as exc:
            raise UsageError(f"{path}: cannot read as CSV: {exc}") from None
    from ..io import read_result

    try:
        result = read_result(path)
    except (OSError, ValueError) as exc:
        raise UsageError(f"{path}: {exc}") from None
    motion = result.scene.motion
    if motion.period is None:
        raise UsageError(f"{path}: a {motion.name} has no complex modulus; an oscillation is needed")
    return result, motion.frequency


def cmd_modulus(args) -> int:
    import pandas as pd

    from ..analysis import complex_modulus

    files = recording_files(args.recordings)
    columns = parse_columns(args.columns)
    out = data_path("-o", args.output, args.overwrite, allowed=("csv",), inputs=files)[0] if args.output else None
    png = None
    if args.plot is not None:
        default = (out.with_suffix(".png").name if out else "modulus.png")
        png = figure_path("--plot", args.plot or (str(out.with_suffix(".png")) if out else default), default)
    if args.frequency is not None and not args.frequency > 0:
        raise UsageError(f"--frequency must be > 0 Hz, got {args.frequency}")

    from afm_ehd._core.progress import tqdm

    rows = []
    for path in tqdm(files, desc="modulus", unit="file", disable=not show_progress(args), leave=False):
        rec, f_file = _load(path, columns)
        try:
            fit = complex_modulus(rec, frequency=args.frequency or f_file, method=args.method,
                                  discard_transient=args.discard_transient, columns=columns)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{path}: {exc}") from None
        rows.append({"file": str(path), **fit.to_dict()})
    table = pd.DataFrame(rows)
    table["first_settled_cycle"] = table["first_settled_cycle"].astype("Int64")
    if out is None:
        with pd.option_context("display.width", 200, "display.max_columns", 8):
            print(table[["file", "mean_gap", "frequency", "G_storage", "G_storage_se", "G_loss", "G_loss_se",
                         "thd"]].to_string(index=False))
    else:
        write_csv(table, out, args.overwrite)
        print(f"{len(table)} recording{'s' if len(table) != 1 else ''}: G', G'' [N/m] written to {out}")
    if png is not None:
        from ..analysis import plot_modulus

        plot_modulus(table).savefig(png)
        print(f"plot written to {png}")
    return 0
