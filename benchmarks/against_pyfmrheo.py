"""Microrheology of afm_ehd against PyFMRheo on the same real JPK map (issue 27).

PyFMRheo (MIT) and its reader PyFMReader are not dependencies. Two steps:

1. In an environment that has them (and numpy, pandas, scipy)::

       python3 -m venv /tmp/peer && /tmp/peer/bin/pip install pyfmrheo pyfmreader
       /tmp/peer/bin/python benchmarks/against_pyfmrheo.py --peer OUT.json [MAP]

   writes PyFMRheo's numbers for every curve: the transfer function F/delta at
   each modulation frequency (its ``TransferFunction`` of the indentation and
   the force after its rolling-average detrend), and its whole microrheology
   routine (``doMicrorheologyFFT``: Hertz fit, working indentation wc, G', G''
   of a pyramid). The default map is the real PyFMReader test map in
   ``tests/data``, whose PyFMRheo output ships as
   ``tests/data/pyfmrheo-0.1.3_map-data-2021.11.05-17.37.44.432.json``.

2. With afm_ehd::

       PYTHONPATH=. python benchmarks/against_pyfmrheo.py [--reference OUT.json] [MAP]

   prints, per frequency, the differences of the complex contact stiffness in
   afm_ehd's standard errors and relative, and per curve the two working
   indentations, as markdown tables.

PyFMReader must read the file under its original name: it takes the file id from
the name and fails on a renamed file, so step 1 copies the map to a temporary
file named as the original. PyFMRheo needs ``shift_height()`` on JPK curves
(PyFMReader's heights grow away from the sample); without it its indentation
``z - d`` has the wrong sign of ``z`` and F/delta comes out negative.

Contact model of both: a four-sided pyramid with a half-angle of 35 degrees
(PyFMRheo's example for this map), nu = 0.5, no piezo or drag correction.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "tests", "data")
MAP = os.path.join(DATA, "pyfm-jpk-mr_map-data-2021.11.05-17.37.44.432.jpk-force-map")
ORIGINAL_NAME = "map-data-2021.11.05-17.37.44.432.jpk-force-map"
REFERENCE = os.path.join(DATA, "pyfmrheo-0.1.3_map-data-2021.11.05-17.37.44.432.json")
HALF_ANGLE_DEG = 35.0
POISSON = 0.5


def peer(path: str, out: str) -> None:
    """Step 1: PyFMRheo's numbers on every curve of the map (needs pyfmrheo, pyfmreader)."""
    from importlib.metadata import version

    from pyfmreader import loadfile
    from pyfmrheo.models.rheology import TransferFunction
    from pyfmrheo.routines.MicrorheologyFFT import doMicrorheologyFFT
    from pyfmrheo.utils.signal_processing import detrend_rolling_average

    with tempfile.TemporaryDirectory() as tmp:
        named = os.path.join(tmp, ORIGINAL_NAME)
        shutil.copyfile(path, named)
        f = loadfile(named)
        k = f.filemetadata["spring_const_Nbym"]
        sens = f.filemetadata["defl_sens_nmbyV"] / 1e9
        key = f.filemetadata["height_channel_key"]
        curves = []
        for i in range(f.filemetadata["Entry_tot_nb_curve"]):
            c = f.getcurve(i)
            c.preprocess_force_curve(sens, key)
            c.shift_height()
            rows = []
            for _, seg in c.modulation_segments:
                fr = seg.segment_metadata["frequency"]
                z, d, _ = detrend_rolling_average(fr, seg.zheight, seg.vdeflection, seg.time, "z", "d", [])
                ok = np.isfinite(z) & np.isfinite(d)
                ind = np.asarray(z)[ok] - np.asarray(d)[ok]
                _, G, gamma2, _, _ = TransferFunction(ind, np.asarray(d)[ok] * k, 1.0 / (seg.time[1] - seg.time[0]),
                                                      frequency=fr)
                rows.append({"frequency": fr, "stiffness_real": float(G.real), "stiffness_imag": float(G.imag),
                             "coherence": float(gamma2)})
            # PyFMRheo's whole routine; the Hertz fit's settings as in its microrheology example
            p = dict(curve_seg="extend", poc_method="RoV", poc_win=350e-9, sigma=0, k=k, offset_type="percentage",
                     max_offset=0.5, min_offset=0.0, correct_tilt=False, downsample_flag=False, pts_downsample=300,
                     fit_range_type="full", min_ind=0, max_ind=0, contact_model="pyramid", tip_param=HALF_ANGLE_DEG,
                     fit_line=False, d0=0, auto_init_E0=True, E0=1000, f0=0, slope=0, bcoef=0, max_freq=0,
                     piezo_char_data=None, corr_amp=False, poisson=POISSON, wc=None)
            try:
                fr, gs, gl, *_, wc = doMicrorheologyFFT(c, p)
                routine = {"frequency": [float(x) for x in fr], "G_storage": [float(x) for x in gs],
                           "G_loss": [float(x) for x in gl], "working_indentation": float(wc)}
            except Exception as exc:  # a failure of the peer is a result of the comparison
                routine = {"error": f"{type(exc).__name__}: {exc}"}
            curves.append({"curve": i, "stiffness": rows, "routine": routine})
    with open(out, "w") as fh:
        json.dump({"pyfmrheo": version("pyfmrheo"), "pyfmreader": version("pyfmreader"), "file": ORIGINAL_NAME,
                   "spring_constant": k, "sensitivity": sens, "height_channel": key,
                   "half_angle_deg": HALF_ANGLE_DEG, "poisson_ratio": POISSON, "curves": curves}, fh, indent=1)
    print(f"wrote {out}: {len(curves)} curves")


def ours(path: str):
    """afm_ehd's table of the map (pyramid, nu 0.5, no corrections)."""
    sys.path.insert(0, os.path.join(HERE, ".."))
    from afm_ehd.analysis.microrheology import Indenter, analyse_map
    from afm_ehd.io import read_curves

    with warnings.catch_warnings():
        # the 300 Hz rows warn (E' < 0 without a piezo correction): that is part of what is compared
        warnings.simplefilter("ignore")
        return analyse_map(read_curves(path), Indenter("pyramid", half_angle=math.radians(HALF_ANGLE_DEG)),
                           poisson_ratio=POISSON).frame


def compare(frame, reference: dict):
    """Rows (curve, frequency, z_real, z_imag, relative, wc ours, wc PyFMRheo) of the two analyses."""
    rows = []
    index = frame["curve"].str.extract(r"\[(\d+)\]$", expand=False).astype(int)
    for c in reference["curves"]:
        mine = frame[index == c["curve"]]
        wc_peer = c["routine"].get("working_indentation", math.nan)
        for r in c["stiffness"]:
            o = mine[mine["frequency"] == r["frequency"]].iloc[0]
            kp = complex(r["stiffness_real"], r["stiffness_imag"])
            rows.append({"curve": c["curve"], "frequency": r["frequency"],
                         "z_real": (kp.real - o["k_storage"]) / o["k_storage_se"],
                         "z_imag": (kp.imag - o["k_loss"]) / o["k_loss_se"],
                         "relative": abs(kp / complex(o["k_storage"], o["k_loss"]) - 1.0),
                         "wc": o["indentation"], "wc_pyfmrheo": wc_peer})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", nargs="?", default=MAP)
    ap.add_argument("--peer", metavar="OUT.json", help="step 1: write PyFMRheo's numbers (needs pyfmrheo)")
    ap.add_argument("--reference", default=REFERENCE, help="PyFMRheo's numbers (step 1's output)")
    args = ap.parse_args(argv)
    if args.peer:
        return peer(args.map, args.peer)
    with open(args.reference) as fh:
        reference = json.load(fh)
    rows = compare(ours(args.map), reference)
    print(f"PyFMRheo {reference['pyfmrheo']} against afm_ehd, {len(reference['curves'])} curves\n")
    print("| f [Hz] | median abs z, k' | median abs z, k'' | largest abs z | median relative difference |")
    print("|---|---|---|---|---|")
    for f in sorted({r["frequency"] for r in rows}):
        sel = [r for r in rows if r["frequency"] == f]
        zr = np.abs([r["z_real"] for r in sel])
        zi = np.abs([r["z_imag"] for r in sel])
        rel = np.median([r["relative"] for r in sel])
        print(f"| {f:g} | {np.median(zr):.2f} | {np.median(zi):.2f} | {max(zr.max(), zi.max()):.2f} | {rel:.2%} |")
    print("\n| curve | wc afm_ehd [um] | wc PyFMRheo [um] | ratio |")
    print("|---|---|---|---|")
    for r in rows:
        if r["frequency"] == rows[0]["frequency"]:
            print(f"| {r['curve']} | {r['wc'] * 1e6:.3f} | {r['wc_pyfmrheo'] * 1e6:.3f} | "
                  f"{r['wc_pyfmrheo'] / r['wc']:.3f} |")


if __name__ == "__main__":
    main()
