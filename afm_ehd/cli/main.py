"""``afm-ehd``: the package's main jobs from the command line.

Without a subcommand it simulates the paper's representative oscillatory
scene (R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz; 5 um layer, E = 17.5 MPa,
nu = 0.45; water; A = 1e-20 J, 100 mV, 1 mM), prints the scene's
description and a summary of the run, and writes the paper-style panels to
a PNG. Subcommands: simulate, describe, modulus, linear-response, forcelaw, indent, fit, inspect,
microrheology.

Exit status 0 on success, 1 when the work fails (outside the model, solver
limits, a file that cannot be written), 2 for bad input. Errors print as one
line; ``--debug`` shows the traceback.
"""
from __future__ import annotations

import argparse
import sys
import warnings

from .._version import __version__
from ._common import EXIT_FAILED, EXIT_OK, EXIT_USAGE, UsageError, add_accuracy, add_common

PROG = "afm-ehd"

EXAMPLES = {
    None: """examples:
  afm-ehd                                   the representative scene, panels to afm_ehd_default.png
  afm-ehd --cycles 3 --output run.h5        three cycles, the result written to HDF5 as it runs
  afm-ehd simulate example_data/scenes/high_frequency.toml -o hf.h5 --plot
  afm-ehd describe example_data/scenes/approach_strong_coupling.toml
  afm-ehd modulus example_data/recordings -o table.csv --plot
  afm-ehd linear-response example_data/scenes/high_frequency.toml --gaps 5e-9:50e-9:10 --frequencies 100,1e3
  afm-ehd forcelaw example_data/force_curves -o laws.h5 --gap-offset 1e-9 --plot
  afm-ehd fit example_data/gstar_table.csv --params example_data/gstar_params.toml --radius 10e-6 --wall layer
run 'afm-ehd SUBCOMMAND --help' for each subcommand's options""",
    "simulate": """examples:
  afm-ehd simulate example_data/scenes/representative.toml --plot
  afm-ehd simulate example_data/scenes/high_frequency.toml -o hf.h5 --csv --tolerance 1e-4
  afm-ehd simulate scene.toml -o run.h5 --overwrite       replace an earlier result
SCENE is a scene file (.toml, see example_data/scenes/) or a result file (.h5), whose scene is run again;
without SCENE the built-in representative scene runs. -o writes HDF5 (.h5, as the run goes) or CSV (.csv).""",
    "describe": """examples:
  afm-ehd describe example_data/scenes/representative.toml
  afm-ehd describe run.h5                     the scene stored in a result file
  afm-ehd describe --toml > my_scene.toml     the built-in scene as a file to edit""",
    "modulus": """examples:
  afm-ehd modulus example_data/small_oscillation.csv --frequency 1e3 --discard-transient
  afm-ehd modulus example_data/recordings/ -o table.csv --plot
  afm-ehd modulus run1.h5 run2.h5 -o table.csv
A CSV recording has the columns time [s], apex_height [m], force [N] (others via --columns);
an HDF5 result file of an oscillation brings its frequency.""",
    "linear-response": """examples:
  afm-ehd linear-response example_data/scenes/high_frequency.toml --gaps 5e-9:50e-9:10 --frequencies 100,1e3
  afm-ehd linear-response scene.toml --gaps 1e-8,2e-8 --frequencies 1e3 -o table.csv --plot
--gaps and --frequencies take a list 'a,b,c' or 'start:stop:n' (n log-spaced values), SI units (m, Hz);
the scene's probe, liquid, wall and surface forces are used, its motion only for the defaults.""",
    "indent": """examples:
  afm-ehd indent tests/data/fmt-jpk-fd_spot3-0192.jpk-force --radius 10e-6 -o moduli.csv --plot
  afm-ehd indent maps/ --model hertz --radius 2.5e-6 --nu 0.5 --fit-range=-2e-6,1e-6 -o moduli.csv
  afm-ehd indent gel.txt --spring-constant 0.05 --sensitivity 50e-9 --model dimitriadis --thickness 5e-6 --radius 5e-6
""",
    "forcelaw": """examples:
  afm-ehd forcelaw example_data/force_curves -o laws.h5 --gap-offset 1e-9 --plot --csv
  afm-ehd forcelaw curves/*.jpk-force -o laws.h5 --contact free --viscosity 0.89e-3 --keep-going
  afm-ehd forcelaw scan.txt --spring-constant 0.05 --sensitivity 50e-9 --segment approach -o laws.h5
CURVES are force-curve files (afm_ehd .h5/.csv layouts; JPK, Igor .ibw, AFM Workshop .csv, NT-MDT .txt with
afm_ehd[formats]) or folders of them. Each curve: baseline polynomial (--degree, --far), zero of separation
(--contact), rigid-wall drag removal (--viscosity, --radius, --gap-offset), then the static law F_s(D) of each
segment. The drag needs a time column. A failed curve prints one line; exit 1 and nothing written unless
--keep-going. laws.h5 is read back by afm_ehd.io.read_force_laws (layout: docs/force_curves.md).""",
    "inspect": """examples:
  afm-ehd inspect tests/data/fmt-jpk-fd_spot3-0192.jpk-force
  afm-ehd inspect curves/                 every force-curve file of the folder
Per file: reader, curves and grid, segments and samples, modality, columns, calibration (and whether the file
stores it), speeds and duration. Nothing is computed. An unreadable file prints one line; exit 1.""",
    "fit": """examples:
  afm-ehd fit example_data/gstar_table.csv --params example_data/gstar_params.toml --radius 10e-6 --wall layer
  afm-ehd fit table.csv --params p.toml --radius 10e-6 -o report.txt --plot       (table.csv from afm-ehd modulus)
  afm-ehd fit table.csv --params p.toml --radius 10e-6 -o fit.json                the result, for load_fit
  afm-ehd fit curve.h5 --params p.toml --radius 2.5e-6 --wall rigid --surface-forces van_der_waals,double_layer
  afm-ehd fit laws.h5 --model dlvo --salt 1e-3        a force law from afm-ehd forcelaw; starting values guessed
  afm-ehd fit tests/data/fmt-jpk-fd_spot3-0192.jpk-force --model indentation --radius 10e-6 --plot
          --tip-trajectory --min-separation 2e-9                    a force curve (simulate as the model)
DATA is a G* table (CSV: gap or mean_gap [m], frequency [Hz], G_storage, G_loss [N/m], G_storage_se, G_loss_se
[N/m], or --relative-error). The parameter file (TOML, schema afm_ehd.parameters) lists every parameter the model
reads -- viscosity, E, nu (and L for --wall layer; A, psi, debye_length with --surface-forces; offset) -- with
value, vary, min, max or expr, in SI units. See docs/fitting_guide.md.""",
}


def _formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description="Elastohydrodynamics of a sphere near a soft coating: "
                                     "simulate scenes, describe them, turn recordings into G', G'', force curves into force laws, and fit "
                                     "E, nu to G* tables. Without a "
                                     "subcommand: simulate the paper's representative scene and plot it.",
                                     epilog=EXAMPLES[None], formatter_class=_formatter)
    parser.add_argument("--version", action="version", version=f"afm_ehd {__version__}")
    default = parser.add_argument_group("without a subcommand (the default job)")
    default.add_argument("--cycles", type=float, default=None, help="oscillation cycles to simulate (default 1)")
    default.add_argument("--png", default="afm_ehd_default.png", metavar="PNG",
                         help="where to write the panels: a file (.png, .pdf, .svg, ...) or a folder "
                              "(default %(default)s)")
    default.add_argument("--output", default=None, metavar="FILE",
                         help="also write the result: .h5 (HDF5, as the run goes) or .csv (time series)")
    default.add_argument("--overwrite", action="store_true", help="replace an existing --output file")
    default.add_argument("--progress", action="store_true", help="show a progress bar even when not on a terminal")
    add_accuracy(default)
    add_common(parser, suppress=False)

    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", title="subcommands")

    from . import fit, forcelaw, indent, inspect, linear_response, microrheology, modulus, run

    run.add_simulate_parser(sub, _formatter, EXAMPLES["simulate"])
    run.add_describe_parser(sub, _formatter, EXAMPLES["describe"])
    modulus.add_parser(sub, _formatter, EXAMPLES["modulus"])
    linear_response.add_parser(sub, _formatter, EXAMPLES["linear-response"])
    forcelaw.add_parser(sub, _formatter, EXAMPLES["forcelaw"])
    indent.add_parser(sub, _formatter, EXAMPLES["indent"])
    inspect.add_parser(sub, _formatter, EXAMPLES["inspect"])
    fit.add_parser(sub, _formatter, EXAMPLES["fit"])
    microrheology.add_parser(sub, _formatter)
    return parser


def _dispatch(args) -> int:
    from . import fit, forcelaw, indent, inspect, linear_response, microrheology, modulus, run

    if args.command is None:
        return run.default_job(args)
    return {"simulate": run.cmd_simulate, "describe": run.cmd_describe, "modulus": modulus.cmd_modulus,
            "linear-response": linear_response.cmd_linear_response, "forcelaw": forcelaw.cmd_forcelaw,
            "fit": fit.cmd_fit, "indent": indent.cmd_indent, "inspect": inspect.cmd_inspect,
            "microrheology": microrheology.cmd_microrheology}[args.command](args)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text


def main(argv=None) -> int:
    """Run ``afm-ehd`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error argparse has printed
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    debug = getattr(args, "debug", False)
    from ..solvers.errors import OutsideModelError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            # deprecations are for developers of the code that raises them (mpmath warns on module walks): a
            # CLI user can do nothing about them, and they would break the one-line-per-problem output
            warnings.simplefilter("ignore", DeprecationWarning)
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            warnings.showwarning = _show_warning  # restored on leaving the block
            return _dispatch(args)
    except BrokenPipeError:  # the reader went away (afm-ehd ... | head): not an error of ours
        _silence_stdout()
        return EXIT_OK
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except UsageError as exc:
        if debug:
            raise
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except OutsideModelError as exc:
        if debug:
            raise
        print(f"{PROG}: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except (ValueError, TypeError) as exc:  # the library's own input checks
        if debug:
            raise
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 -- the promise is one line, not a traceback
        if debug:
            raise
        print(f"{PROG}: {type(exc).__name__}: {_one_line(exc)} (run with --debug for the traceback)",
              file=sys.stderr)
        return EXIT_FAILED


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real stdout (captured in tests): nothing to silence
        pass


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"{PROG}: {category.__name__}: {message}", file=sys.stderr if file is None else file)


if __name__ == "__main__":
    sys.exit(main())
