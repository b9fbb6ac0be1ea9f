"""Coverage of the standard errors of complex_modulus under white and coloured noise.

Run:  python benchmarks/coverage_modulus.py [--trials 300] [--markdown]

Each setting: ``--trials`` seeded recordings of 20 cycles, 20-60 samples per
cycle, random G* and frequency, signal-to-noise ratio 10 (noise standard
deviation = amplitude / 10) in the force (drive clean) or in the drive
(force clean); noise kinds as in ``tests/modulus_noise.py``.  Reported: the
fraction of trials whose true G' and G'' lie within 1 and 2 reported standard
errors (Gaussian: 68 %, 95 %), the RMS of error / SE (1 when honest), and how
often the local-PSD errors were chosen over the white-noise ones.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402
from modulus_noise import NOISES, coverage  # noqa: E402
from tqdm import tqdm  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=300)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    settings = [(k, w) for w in ("force", "drive") for k in NOISES]
    for i, (kind, where) in enumerate(tqdm(settings, desc="settings")):
        z, methods = coverage(kind, where, args.trials, seed=2000 + i)
        w1, w2 = (z <= 1).mean(axis=0), (z <= 2).mean(axis=0)
        rms = np.sqrt((z**2).mean(axis=0))
        local = np.mean([m == "local_psd" for m in methods])
        rows.append([f"{kind} in the {where}", f"{100 * w1[0]:.0f} %, {100 * w1[1]:.0f} %",
                     f"{100 * w2[0]:.0f} %, {100 * w2[1]:.0f} %", f"{rms[0]:.2f}, {rms[1]:.2f}",
                     f"{100 * local:.0f} %"])
    print(f"{args.trials} trials per setting, 20 cycles, SNR 10")
    print_table(["noise", "within 1 SE (G', G'')", "within 2 SE (G', G'')", "RMS error / SE",
                 "local-PSD errors chosen"], rows, markdown=args.markdown)


if __name__ == "__main__":
    main()
