"""What every subcommand shares: argument types, output paths checked before the work, progress, errors.

Exit status: 0 done; 1 the work failed (a case outside the model, a solver
limit, a file that could not be written); 2 bad input (arguments, scene or
recording files), found before any long work starts.
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from ..solvers.accuracy import MIN_TOLERANCE, PRESETS
from .._core.errors import AfmEhdError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(AfmEhdError):
    """Bad input found by the CLI itself: exit status 2, message printed as one line."""


DATA_SUFFIXES = {".h5": "hdf5", ".hdf5": "hdf5", ".he5": "hdf5", ".csv": "csv"}


def figure_types() -> dict[str, str]:
    from matplotlib.figure import Figure

    return Figure().canvas.get_supported_filetypes()


def figure_path(option: str, value: str, default_name: str) -> Path:
    """Where a figure goes: a directory gets ``default_name`` inside it; the type must be one matplotlib writes.

    Checked before the run, so a long simulation never ends in an unwritable figure.
    """
    path = Path(value)
    if path.is_dir():
        path = path / default_name
    types = figure_types()
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in types:
        known = ", ".join(sorted(types))
        if not suffix:
            raise UsageError(f"{option} {value}: no such folder, and the name has no figure file type; give an "
                             f"existing folder or a file name ending in one of {known}")
        raise UsageError(f"{option} {value}: '.{suffix}' is not a figure file type; use one of {known} "
                         f"(e.g. {path.with_suffix('.png').name})")
    if not path.parent.is_dir():
        raise UsageError(f"{option} {value}: the directory {path.parent} does not exist")
    return path


def refuse_inputs(option: str, path: Path, inputs) -> None:
    """UsageError when the output ``path`` is one of the command's input files (``--overwrite`` would replace it)."""
    for given in inputs:
        given = Path(given)
        try:
            same = path.exists() and given.exists() and path.samefile(given)
        except OSError:
            same = False
        if same or path.resolve() == given.resolve():
            raise UsageError(f"{option} {path}: that is an input of this command ({given}); the output would "
                             "replace it. Give another file name")


def data_path(option: str, value: str, overwrite: bool, allowed=("hdf5", "csv"), inputs=()) -> tuple[Path, str]:
    """(path, kind) of a data file to be created; its type from the suffix, refusals before any work.

    ``inputs``: the command's input files, which the output may not be (not even with ``--overwrite``).
    """
    path = Path(value)
    kind = DATA_SUFFIXES.get(path.suffix.lower())
    if kind not in allowed:
        names = ", ".join(s for s, k in DATA_SUFFIXES.items() if k in allowed)
        raise UsageError(f"{option} {value}: unknown file type '{path.suffix}'; use {names}")
    if path.is_dir():
        raise UsageError(f"{option} {value} is a directory; give a file name")
    refuse_inputs(option, path, inputs)
    if path.exists() and not overwrite:
        raise UsageError(f"{option} {value} already exists; pass --overwrite to replace it")
    if not path.parent.is_dir():
        raise UsageError(f"{option} {value}: the directory {path.parent} does not exist")
    return path, kind


def write_csv(df, path: Path, overwrite: bool) -> None:
    """A DataFrame to CSV through a temporary file: never half a table, never someone else's new file.

    Its SHA-256 goes beside it, in ``<name>.sha256`` (:mod:`afm_ehd.io.checksums`), checked when afm_ehd reads
    the table back; the table itself stays a plain CSV for other programs.
    """
    tmp = path.with_name(f"{path.name}.partial-{os.getpid()}")
    try:
        from ..io.checksums import write_with_sidecar

        df.to_csv(tmp, index=False, float_format="%.17g")
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} already exists; pass --overwrite to replace it")
        write_with_sidecar(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"--tolerance must be a number, got {text!r}") from None
    if not (math.isfinite(value) and MIN_TOLERANCE <= value <= 0.1):
        raise UsageError(f"--tolerance must be in [{MIN_TOLERANCE:g}, 0.1], got {text}")
    return value


def add_accuracy(parser) -> None:
    parser.add_argument("--preset", choices=sorted(PRESETS), default="default",
                        help="accuracy preset: " + ", ".join(f"{k} = {v:g}" for k, v in PRESETS.items())
                        + " (default: default)")
    parser.add_argument("--tolerance", default=None, metavar="T",
                        help=f"relative error asked for, {MIN_TOLERANCE:g}-0.1 (overrides --preset)")


def add_calibration(parser, prefix: str = "") -> None:
    """--spring-constant, --sensitivity: the calibration of instrument files that do not store it (or a
    replacement of the file's); ``prefix`` says which use of the command reads them."""
    parser.add_argument("--spring-constant", type=float, default=None, metavar="K",
                        help=f"{prefix}spring constant [N/m] for instrument files that do not store it")
    parser.add_argument("--sensitivity", type=float, default=None, metavar="S",
                        help=f"{prefix}deflection sensitivity [m/V] for instrument files that do not store it")


def add_common(parser, suppress: bool) -> None:
    """--quiet / --debug on the top-level parser and on every subcommand (either place works)."""
    import argparse

    default = argparse.SUPPRESS if suppress else False
    parser.add_argument("-q", "--quiet", action="store_true", default=default,
                        help="no progress bar and no scene description")
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show the full traceback of an error")


def show_progress(args) -> bool:
    """Progress bars only for a person watching: off with --quiet or when stderr is not a terminal."""
    if getattr(args, "quiet", False):
        return False
    if getattr(args, "progress", False):
        return True
    return sys.stderr.isatty()


def float_list(option: str, text: str, unit: str) -> list[float]:
    """'1e-9,2e-9' or 'start:stop:n' (n log-spaced values) -> floats > 0."""
    import numpy as np

    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or not (0 < lo and 0 < hi) or not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError
            values = list(np.geomspace(lo, hi, n)) if n > 1 else [lo]
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{option} {text!r}: give numbers in {unit} as a list 'a,b,c' or as 'start:stop:n' "
                         f"(n log-spaced values), e.g. {option} 5e-9:50e-9:10") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise UsageError(f"{option} {text!r}: every value must be a finite number > 0 {unit}")
    return [float(v) for v in values]
