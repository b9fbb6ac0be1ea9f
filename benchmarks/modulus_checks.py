"""False alarms and detection rates of complex_modulus's clipping, sign and channel checks (issue 30).

Run:  python benchmarks/modulus_checks.py [--trials 200] [--markdown] [--only false|sign|clip]

Three tables, each over ``--trials`` seeded recordings per row (20 cycles,
random G* with G'' > 0 as in ``tests/modulus_noise.py`` unless said, 8-400
samples per cycle):

* ``false``: clean records (no clipping, no slip), float or quantised to
  8-16 bits over 1.1 times the range, noise free to snr 10, white or AR(1)
  noise; also elastic contacts (G'' = 0 exactly).  Reported: the fraction of
  records given a ClippingWarning or a PassivityWarning (should be 0, or
  0.13 % for PassivityWarning on G'' = 0, the one-sided 3-SE test).
* ``sign``: the force's sign flipped, drive and force swapped, a piezo
  extension passed as apex height; the fraction warned, by loss tangent
  G''/|G'| and signal-to-noise ratio.
* ``clip``: the force clipped at a fraction of its amplitude (float and 12
  bits); the fraction warned, the samples excluded, and how often the error
  of G* lies within the 95 % ellipse of its covariance (0.95 when honest) and
  the median |G - G_true| / |G_true|; level inf: the same records unclipped.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402
from modulus_noise import noise  # noqa: E402

from afm_ehd.analysis import AnalysisWarning, ClippingWarning, PassivityWarning, complex_modulus  # noqa: E402


def record(rng, *, kind="white", snr=100.0, bits=None, G=None, spc=None, cycles=20.0):
    """(t, h, F, f, G): a clean recording, noise in the force, optionally quantised to ``bits``."""
    if G is None:
        G = 10 ** rng.uniform(-3, 1) * complex(rng.uniform(-1, 1), rng.uniform(0.05, 1))
    spc = 10 ** rng.uniform(math.log10(8.5), math.log10(400)) if spc is None else spc
    f = 10 ** rng.uniform(1, 3)
    n = int(round(cycles * spc))
    t = 0.0123 + np.arange(n) / (spc * f)
    hh = 1e-9 * np.exp(1j * rng.uniform(0, 2 * np.pi))
    e = np.exp(2j * np.pi * f * t)
    h = 2e-7 + (hh * e).real
    amp = abs(G * hh)
    F = 1e-10 * amp / 1e-9 + (-G * hh * e).real
    if math.isfinite(snr):
        F = F + noise(rng, kind, n, amp / snr)
    if bits is not None:
        q = 1.1 * float(np.ptp(F)) / 2**bits
        F = np.round(F / q) * q
    return t, h, F, f, G


def analyse(t, h, F, f, **kw):
    """(result or None if refused, set of warning categories)."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            r = complex_modulus(t, h, F, f, **kw)
        except ValueError:
            r = None
    return r, {x.category for x in w if issubclass(x.category, AnalysisWarning)}


def inside95(r, G):
    d = np.array([(r.G - G).real, (r.G - G).imag])
    return float(d @ np.linalg.solve(r.covariance, d)) < 5.991


def false_alarms(trials, seed):
    rows = []
    settings = [(kind, snr, bits, elastic) for elastic in (False, True) for kind in ("white", "ar0.9")
                for snr in (math.inf, 1e3, 30.0, 10.0) for bits in (None, 8, 12, 16)
                if not (kind != "white" and not math.isfinite(snr))]
    for i, (kind, snr, bits, elastic) in enumerate(settings):
        rng = np.random.default_rng(seed + i)
        clip = passive = 0
        for _ in range(trials):
            G = 10 ** rng.uniform(-3, 1) * rng.choice([-1.0, 1.0]) if elastic else None
            t, h, F, f, G = record(rng, kind=kind, snr=snr, bits=bits, G=None if G is None else complex(G))
            _, cats = analyse(t, h, F, f)
            clip += ClippingWarning in cats
            passive += PassivityWarning in cats
        rows.append(["G''=0" if elastic else "G''>0", kind, "inf" if not math.isfinite(snr) else f"{snr:g}",
                     "float" if bits is None else str(bits), trials, f"{clip / trials:.3g}",
                     f"{passive / trials:.3g}"])
    return ["contact", "noise", "snr", "bits", "records", "ClippingWarning", "PassivityWarning"], rows


def slips(trials, seed):
    rows = []
    for i, (slip, tan, snr) in enumerate((s, tn, r) for s in ("sign", "swap", "piezo") for tn in (1.0, 0.1, 0.01, 0.0)
                                         for r in (100.0, 10.0)):
        rng = np.random.default_rng(seed + i)
        warned = 0
        for _ in range(trials):
            Gp = 10 ** rng.uniform(-3, 1) * rng.choice([-1.0, 1.0])
            t, h, F, f, G = record(rng, snr=snr, G=complex(Gp, tan * abs(Gp)))
            if slip == "sign":
                args = (t, h, -F, f)
            elif slip == "swap":
                args = (t, F, h, f)
            else:
                args = (t, 3e-7 - h, F, f)
            _, cats = analyse(*args)
            warned += PassivityWarning in cats
        rows.append([slip, f"{tan:g}", f"{snr:g}", trials, f"{warned / trials:.3g}"])
    return ["slip", "G''/|G'|", "snr", "records", "PassivityWarning"], rows


def clipping(trials, seed):
    rows = []
    for i, (bits, snr, level) in enumerate((b, s, lv) for b in (None, 12) for s in (100.0, 10.0)
                                           for lv in (math.inf, 1.0, 0.9, 0.5, 0.3)):
        rng = np.random.default_rng(seed + i)
        warned = refused = inside = 0
        excl, err = [], []
        for _ in range(trials):
            t, h, F0, f, G = record(rng, snr=math.inf, spc=10 ** rng.uniform(math.log10(20), math.log10(400)))
            amp = 0.5 * float(np.ptp(F0))
            mid = 0.5 * float(F0.max() + F0.min())
            F = F0 + rng.normal(0, amp / snr, t.size)
            F = np.clip(F, mid - level * amp, mid + level * amp)
            if bits is not None:
                q = 2.2 * amp / 2**bits
                F = np.round(F / q) * q
            r, cats = analyse(t, h, F, f)
            warned += ClippingWarning in cats
            if r is None:
                refused += 1
                continue
            excl.append(r.clipped_fraction)
            inside += inside95(r, G)
            err.append(abs(r.G - G) / abs(G))
        ok = trials - refused
        rows.append(["float" if bits is None else str(bits), f"{snr:g}", f"{level:g}", trials,
                     f"{warned / trials:.3g}", refused, f"{np.mean(excl) if excl else math.nan:.3g}",
                     f"{inside / ok if ok else math.nan:.3g}", f"{np.median(err) if err else math.nan:.2g}"])
    return ["bits", "snr", "clip level / amplitude", "records", "ClippingWarning", "refused", "excluded",
            "within 95 % ellipse", "median |dG|/|G|"], rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--only", choices=("false", "sign", "clip"))
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    for name, fn in (("false", false_alarms), ("sign", slips), ("clip", clipping)):
        if args.only and args.only != name:
            continue
        c0 = time.process_time()
        header, rows = fn(args.trials, args.seed)
        print(f"\n{name}: {time.process_time() - c0:.0f} s CPU")
        print_table(header, [[str(c) for c in r] for r in rows], markdown=args.markdown)


if __name__ == "__main__":
    main()
