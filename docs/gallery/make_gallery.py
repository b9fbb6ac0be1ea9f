"""Regenerate the paper-figure gallery (docs/gallery/*.png and the numbers in docs/gallery/README.md).

Run from the project root: ``python docs/gallery/make_gallery.py``. Without
``--preset`` every figure is made at the preset the gallery page states for it
(``PAGE_PRESET``: ``default``, relative error 1e-3, except the four
high-frequency sweeps at ``fast``, 1e-2); ``--preset fast|default|accurate``
makes every figure at that preset instead, ``--only NAME ...`` some figures,
``--out DIR`` writes the PNGs to DIR instead of beside this script. Each
figure's CPU and wall time is printed; the page's table "Presets, commands and
times" gives the measured ones. The cases and their numbers are
in ``gallery_cases.py``, ``gallery_hf.py`` and ``gallery_hf_sweeps.py`` (the ``check_*`` functions), the drawing in
``gallery_figures.py``; ``tests/test_gallery.py`` calls the same functions
and asserts each statement of the page, and notebook 06 draws the same
figures.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # the two modules beside this script, however it is loaded
    sys.path.insert(0, str(HERE))

import gallery_figures as figures  # noqa: E402
from gallery_cases import *  # noqa: E402,F401,F403  (the check_* functions, for the tests and notebook 06)
from gallery_hf import *  # noqa: E402,F401,F403
from gallery_hf_sweeps import *  # noqa: E402,F401,F403
import gallery_cases as cases  # noqa: E402
import gallery_hf as hf  # noqa: E402
import gallery_hf_sweeps as hfs  # noqa: E402

#: the gallery's case lists (the paper's where it gives them); tests/test_gallery.py's slow tests use the same
ARGS = {
    "dlvo_amplification": {"potentials": (0.025, 0.1, 0.5, 2.5)},
    "ramp_speeds": {"freqs": (1e-4, 1e-3, 1e-2, 1e-1)},
    "thickness_sweep": {"scaled": (0.07, 0.22, 0.7, 2.2, 7.0, 22.0, 70.0)},
    "poisson_sweep": {"nus": (0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.49, 0.5)},
    "hamaker_sweep": {"hamakers": (0.0, 1e-22, 3e-22, 1e-21, 3e-21, 1e-20)},
    "potential_sweep": {"potentials": (0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5)},
    "gap_frequency_sweep": {"freqs": hfs.HF_FREQS, "gaps": hfs.HF_GAPS},
    "amplitude_sweep": {"amplitudes": hfs.HF_AMPLITUDES},
    "frequency_dlvo_sweep": {"freqs": hfs.HF_FREQS},
    "complex_plane": {"freqs": hfs.HF_FREQS, "amplitudes": hfs.HF_AMPLITUDES},
}

#: figure name -> (what to compute at a preset, how to draw it); the keys are the PNG names
GALLERY = {
    "one_way_limits": (lambda p: cases.check_one_way_limits(run=True, preset=p), figures.one_way_limits),
    "representative": (lambda p: cases.check_representative(preset=p), lambda d: d["_results"][0].plot()),
    "dlvo_amplification": (lambda p: cases.check_dlvo_amplification(**ARGS["dlvo_amplification"], preset=p),
                           figures.dlvo_amplification),
    "approach_recession": (lambda p: cases.check_approach_recession(preset=p), figures.approach_recession),
    "ramp_speeds": (lambda p: cases.check_ramp_speeds(**ARGS["ramp_speeds"], preset=p), figures.ramp_speeds),
    "startup_transient": (lambda p: hf.check_high_frequency(preset=p), figures.startup_transient),
    "master_curves": (lambda p: hf.check_master_curves(), figures.master_curves),
    "quasi_steady": (lambda p: hf.check_quasi_steady(preset=p), figures.quasi_steady),
    "thickness_sweep": (lambda p: cases.check_thickness_sweep(**ARGS["thickness_sweep"], preset=p),
                        figures.thickness_sweep),
    "poisson_sweep": (lambda p: cases.check_poisson_sweep(**ARGS["poisson_sweep"], preset=p), figures.poisson_sweep),
    "hamaker_sweep": (lambda p: cases.check_hamaker_sweep(**ARGS["hamaker_sweep"], preset=p), figures.hamaker_sweep),
    "potential_sweep": (lambda p: cases.check_potential_sweep(**ARGS["potential_sweep"], preset=p),
                        figures.potential_sweep),
    "gap_frequency_sweep": (lambda p: hfs.check_gap_frequency_sweep(**ARGS["gap_frequency_sweep"], preset=p),
                            figures.gap_frequency_sweep),
    "amplitude_sweep": (lambda p: hfs.check_amplitude_sweep(**ARGS["amplitude_sweep"], preset=p),
                        figures.amplitude_sweep),
    "frequency_dlvo_sweep": (lambda p: hfs.check_frequency_dlvo_sweep(**ARGS["frequency_dlvo_sweep"], preset=p),
                             figures.frequency_dlvo_sweep),
    "complex_plane": (lambda p: hfs.check_complex_plane(**ARGS["complex_plane"], preset=p), figures.complex_plane),
    "nonmonotonic": (lambda p: cases.check_nonmonotonic_features(preset=p), figures.nonmonotonic),
}

#: the preset each figure is made at, as docs/gallery/README.md states it (the page's "fast preset" section)
PAGE_PRESET = {name: "default" for name in GALLERY}
PAGE_PRESET.update(dict.fromkeys(("gap_frequency_sweep", "amplitude_sweep", "frequency_dlvo_sweep", "complex_plane"),
                                 "fast"))


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (``--preset``, ``--only``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="page", choices=("page", "fast", "default", "accurate"),
                        help="solver preset of every figure; 'page' (the default): each figure at the preset the "
                             "gallery page states for it (PAGE_PRESET)")
    parser.add_argument("--only", nargs="+", choices=sorted(GALLERY), help="figures to regenerate")
    parser.add_argument("--out", type=Path, default=HERE,
                        help="directory the PNGs are written to (default: docs/gallery, the page's own figures)")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    args.out.mkdir(parents=True, exist_ok=True)
    start, cpu = time.perf_counter(), time.process_time()
    for name in args.only or GALLERY:
        compute, draw = GALLERY[name]
        preset = PAGE_PRESET[name] if args.preset == "page" else args.preset
        t0, c0 = time.perf_counter(), time.process_time()
        data = compute(preset)
        fig = draw(data)
        fig.savefig(args.out / f"{name}.png", dpi=figures.DPI)
        print(f"== {name}.png (preset {preset}, {time.process_time() - c0:.0f} s CPU, "
              f"{time.perf_counter() - t0:.0f} s wall)", flush=True)
        for k, x in data.items():
            if isinstance(k, str) and not k.startswith("_"):
                print(f"  {k}: {x}")
    print(f"== total {time.process_time() - cpu:.0f} s CPU, {time.perf_counter() - start:.0f} s wall "
          f"(load average {os.getloadavg()[0]:.1f} at the end)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
