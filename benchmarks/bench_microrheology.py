"""Time of the microrheology pipeline: one modulation segment, and a 16-curve, 6-frequency map from a JPK file.

Run:  python benchmarks/bench_microrheology.py [--samples 512] [--repeat 3] [--markdown]

* segment: :func:`afm_ehd.analysis.microrheology.analyse_curve` on a curve with one modulation segment of
  ``--samples`` samples (estimator with its default model choice, piezo-lag and drag corrections, conversion
  to E*, G*, the checks), contact point given; target (issue 27) < 20 ms.
* map: a 4 x 4 JPK map (written in the JPK layout, 6 segments of ``--samples`` samples at 1-300 Hz per curve)
  read with ``read_curves``, every curve analysed with the contact point from its approach, master curve,
  power-law and Zener fits; target < 5 s.
* real map: the same on the real JPK map of ``tests/data`` (PyFMReader's, 16 curves, 1000-4000 samples per
  segment, pyramid), without piezo and drag corrections (none were recorded).

Best of ``--repeat`` runs, wall (perf_counter) and CPU (process_time) time. State the machine's load (uptime) with the figures: the VM is shared.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
from _table import print_table  # noqa: E402
from jpk_synth import K, curve_segments, write_jpk  # noqa: E402

from afm_ehd.analysis.microrheology import (DragCorrection, Indenter, PiezoLag, analyse_curve,  # noqa: E402
                                            analyse_map, fit_spectrum, master_curve, spectrum, synthetic_curve)
from afm_ehd.io import read_curves  # noqa: E402
from afm_ehd.physics.viscoelasticity import PowerLaw  # noqa: E402

FREQS = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0)


REAL_MAP = os.path.join(HERE, "..", "tests", "data", "pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map")


def best(fn, repeat):
    """(wall, cpu) of the fastest of ``repeat`` runs [s]."""
    out = (np.inf, np.inf)
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        out = min(out, (time.perf_counter() - t0, time.process_time() - c0))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=512, help="samples per modulation segment")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    ind = Indenter("paraboloid", radius=5e-6)
    truth = PowerLaw(2e3, 0.15, 1.0)
    cycles = 8.0
    spc = args.samples / cycles
    one = synthetic_curve(truth, ind, frequencies=(100.0,), samples_per_cycle=int(spc), max_rate=1e9, seed=0,
                          spring_constant=K)
    piezo = PiezoLag(FREQS, tuple(np.exp(-1j * np.radians(0.05 * f)) for f in FREQS))
    drag = DragCorrection(5e-7)
    t_seg = best(lambda: analyse_curve(one, ind, 0.5, contact_point_height=1e-6, piezo=piezo, drag=drag),
                 args.repeat)
    curves = [synthetic_curve(truth, ind, frequencies=FREQS, samples_per_cycle=int(spc), max_rate=1e9, seed=i,
                              spring_constant=K) for i in range(16)]
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "map.jpk-force-map")
        write_jpk(path, [curve_segments(c) for c in curves], layout="map", grid=(4, 4))

        def whole_map():
            fmap = read_curves(path)
            table = analyse_map(fmap, ind, 0.5, piezo=piezo, drag=drag)
            master = master_curve(table, "G")
            for law in ("power_law", "zener"):
                fit_spectrum(spectrum(master, "G", "max"), law)
            return table

        t_map = best(whole_map, args.repeat)
        n_seg = len(whole_map().frame)
    pyramid = Indenter("pyramid", half_angle=np.radians(35.0))

    def real_map():
        master = master_curve(analyse_map(read_curves(REAL_MAP), pyramid, 0.5), "G")
        for law in ("power_law", "zener"):
            fit_spectrum(spectrum(master[master["frequency"] < 300.0], "G", "max"), law)

    t_real = best(real_map, args.repeat)
    rows = [["one segment", f"{args.samples}", f"{1e3 * t_seg[0]:.1f} ms", f"{1e3 * t_seg[1]:.1f} ms", "< 20 ms"],
            [f"map 4x4, {len(FREQS)} frequencies ({n_seg} segments)", f"{args.samples}", f"{t_map[0]:.2f} s",
             f"{t_map[1]:.2f} s", "< 5 s"],
            ["real JPK map 4x4, 6 frequencies (96 segments)", "1000-4000", f"{t_real[0]:.2f} s", f"{t_real[1]:.2f} s",
             "< 5 s"]]
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f} (1 min)")
    print_table(["case", "samples/segment", "best wall time", "its CPU time", "target"], rows, args.markdown)


if __name__ == "__main__":
    main()
