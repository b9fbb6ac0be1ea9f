"""``afm-ehd``: run the main job on built-in defaults.

Without arguments it simulates the paper's representative oscillatory scene
(R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz; 5 um layer, E = 17.5 MPa, nu = 0.45;
water; A = 1e-20 J, 100 mV, 1 mM), prints the scene's description and a
summary of the run, and writes the paper-style panels to a PNG.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from .. import __version__
from ..defaults import representative_scene
from ..solvers.accuracy import MIN_TOLERANCE, PRESETS
from ..solvers.time_domain import simulate


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="afm-ehd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"afm_ehd {__version__}")
    parser.add_argument("--cycles", type=float, default=1.0, help="oscillation cycles to simulate (default 1)")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="default",
                        help="accuracy preset: " + ", ".join(f"{k} = {v:g}" for k, v in PRESETS.items()))
    parser.add_argument("--tolerance", type=float, default=None,
                        help=f"relative error asked for, {MIN_TOLERANCE:g}-0.1 (overrides --preset)")
    parser.add_argument("--png", default="afm_ehd_default.png", help="where to write the panels (default %(default)s)")
    parser.add_argument("--output", default=None, help="also write the result to this HDF5 file")
    parser.add_argument("--progress", action="store_true", help="show a progress bar")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.cycles) and args.cycles > 0):
        parser.error(f"--cycles must be a finite number > 0, got {args.cycles!r}")
    png_dir = Path(args.png).resolve().parent
    if not png_dir.is_dir():
        parser.error(f"--png: directory {str(png_dir)!r} does not exist")
    if args.output is not None:
        from ..io.hdf5 import _check_new_path

        try:
            _check_new_path(args.output, False)  # before the run, not after it
        except (OSError, ValueError, TypeError) as exc:
            parser.error(f"--output: {exc}")
    if args.tolerance is not None and not MIN_TOLERANCE <= args.tolerance <= 0.1:
        parser.error(f"--tolerance must be in [{MIN_TOLERANCE:g}, 0.1], got {args.tolerance!r}")

    scene = representative_scene(cycles=args.cycles)
    print(scene.describe())
    print()
    t0 = time.perf_counter()
    result = simulate(scene, preset=args.preset, tolerance=args.tolerance, progress=args.progress,
                      output=args.output)
    elapsed = time.perf_counter() - t0
    print(result)
    print(f"total wall time including set-up: {elapsed:.2f} s")
    fig = result.plot(args.png)
    del fig
    print(f"panels written to {args.png}")
    if args.output:
        print(f"result written to {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
