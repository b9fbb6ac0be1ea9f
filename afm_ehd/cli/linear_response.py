"""``afm-ehd linear-response``: the complex stiffness G', G'' of a scene's probe, liquid and wall over gaps and frequencies."""
from __future__ import annotations

from pathlib import Path

from ._common import UsageError, add_accuracy, add_common, data_path, figure_path, float_list, tolerance, write_csv
from .run import load_scene

_SHOWN = ["gap", "frequency", "G_storage", "G_loss", "G_loss_rigid"]


def add_parser(sub, formatter, examples: str) -> None:
    """The options of ``afm-ehd linear-response`` on the subparsers ``sub``."""
    p = sub.add_parser("linear-response", help="G', G'' of a scene's wall over gaps and frequencies",
                       epilog=examples, formatter_class=formatter,
                       description="Small-oscillation complex stiffness in the frequency domain.")
    p.add_argument("scene", metavar="SCENE", help="scene file (.toml) or result file (.h5)")
    p.add_argument("--gaps", default=None, metavar="LIST", help="gaps [m] (default: the scene's mean gap)")
    p.add_argument("--frequencies", default=None, metavar="LIST",
                   help="frequencies [Hz] (default: the scene's oscillation frequency)")
    p.add_argument("--no-surface-forces", action="store_true", help="leave out the scene's surface forces")
    p.add_argument("-o", "--output", default=None, metavar="CSV", help="write the table (CSV); else print it")
    p.add_argument("--plot", nargs="?", const="", default=None, metavar="PNG", help="plot G', G'' against gap")
    p.add_argument("--overwrite", action="store_true", help="replace an existing table")
    add_accuracy(p)
    add_common(p, suppress=True)


def plot_table(table):
    """G' and G'' against gap, one colour per frequency, log-log; |G'| with open markers where G' < 0."""
    import numpy as np
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax = fig.subplots()
    for i, (f, rows) in enumerate(table.groupby("frequency", sort=True)):
        gap = rows["gap"].to_numpy() * 1e9
        ax.loglog(gap, np.abs(rows["G_storage"].to_numpy()), "o-", color=f"C{i}", ms=3, label=f"G' at {f:g} Hz")
        ax.loglog(gap, rows["G_loss"].to_numpy(), "s--", color=f"C{i}", ms=3, mfc="none", label=f"G'' at {f:g} Hz")
    ax.set(xlabel="gap $D$ [nm]", ylabel="stiffness $G'$, $G''$ [N/m]",
           title="complex stiffness $G^* = G' + iG''$ (small oscillation)")
    ax.legend(fontsize="small", ncols=2)
    return fig


def cmd_linear_response(args) -> int:
    from ..solvers import linear_response

    scene, stem = load_scene(args.scene)
    m = scene.motion
    if args.gaps is not None:
        gaps = float_list("--gaps", args.gaps, "m")
    else:
        gaps = [m.reference_gap]
    if args.frequencies is not None:
        freqs = float_list("--frequencies", args.frequencies, "Hz")
    elif m.period is not None:
        freqs = [m.frequency]
    else:
        raise UsageError(f"the scene's motion is a {m.name}: give --frequencies")
    out = data_path("-o", args.output, args.overwrite, allowed=("csv",))[0] if args.output else None
    png = None
    if args.plot is not None:
        default = out.with_suffix(".png") if out else Path(f"{stem}_linear_response.png")
        png = figure_path("--plot", args.plot or str(default), default.name)
    tol = tolerance(args.tolerance) if args.tolerance is not None else None
    forces = () if args.no_surface_forces else scene.surface_forces
    if not args.quiet:
        print(f"{len(gaps)} gap{'s' if len(gaps) != 1 else ''} x {len(freqs)} "
              f"frequenc{'ies' if len(freqs) != 1 else 'y'}; {scene.wall.describe_lines()[0]}; "
              f"surface forces: {', '.join(f.name for f in forces) or 'none'}"
              + (f"; {scene.slip.describe_line()}" if scene.slip is not None else ""))
    table = linear_response(scene.probe, scene.fluid, scene.wall, gaps, freqs, forces, preset=args.preset,
                            tolerance=tol, slip=scene.slip)
    if out is None:
        print(table[_SHOWN].to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    else:
        write_csv(table, out, args.overwrite)
        print(f"{len(table)} rows (G', G'' [N/m] by gap [m] and frequency [Hz]) written to {out}")
    if png is not None:
        plot_table(table).savefig(png)
        print(f"plot written to {png}")
    return 0
