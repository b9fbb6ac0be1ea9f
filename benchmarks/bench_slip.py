"""Cost of the slip model: scenes without slip must run as fast as before it existed (issue 16).

Run:  python benchmarks/bench_slip.py --before /path/to/checkout/without/slip [--repeats 3]

Each representative scene (a two-way coupled oscillation on a soft layer, a
rigid-wall approach, linear_response over gaps and frequencies on a layer)
runs in a fresh subprocess per repeat, alternating between the tree given
by ``--before`` (e.g. ``git archive <commit> | tar -x -C DIR``) and this
one (which goes first alternates too), so that machine load hits both alike. Reported: best CPU time
(``time.process_time``) of the repeats and the after/before ratio; the
results of both trees are compared too (they must be equal bit for bit).
Also the same scenes with slip switched on, for the cost of slip itself.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

SCENES = {
    "simulate two-way, layer, 1 cycle": """
s = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6), ae.Oscillation(10e-9, 5e-9, 100.0){slip})
r = ae.simulate(s, samples=100)
out = [float(x) for x in r.force[::10]]
""",
    "simulate rigid approach": """
s = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.RigidWall(), ae.Approach(100e-9, 10e-9, 1e-6){slip})
r = ae.simulate(s, samples=2000)
out = [float(x) for x in r.force[::100]]
""",
    "linear_response layer 8 gaps x 8 freqs": """
import numpy as np
df = ae.linear_response(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6), np.geomspace(5e-9, 200e-9, 8),
                        np.geomspace(1.0, 1e4, 8){slipkw})
out = [float(x) for x in df.G_loss]
""",
}

RUNNER = """
import time, json, warnings
warnings.simplefilter("ignore")
import afm_ehd as ae
t0 = time.process_time()
{body}
print(json.dumps({{"cpu": time.process_time() - t0, "out": out}}))
"""


def run(tree: Path, body: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-c", RUNNER.format(body=body)], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", type=Path, required=True, help="a checkout of the package without slip")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    rows = []
    for name, tmpl in SCENES.items():
        plain = tmpl.format(slip="", slipkw="")
        slipped = tmpl.format(slip=", slip=ae.Slip(5e-9, 5e-9)", slipkw=", slip=ae.Slip(5e-9, 5e-9)")
        before, after, withslip = [], [], []
        for i in range(args.repeats):
            # alternate which tree goes first, so that a drift of the machine's load favours neither
            if i % 2 == 0:
                before.append(run(args.before, plain))
                after.append(run(HERE, plain))
            else:
                after.append(run(HERE, plain))
                before.append(run(args.before, plain))
            withslip.append(run(HERE, slipped))
        same = all(a["out"] == before[0]["out"] for a in after)
        b, a, s = (min(r["cpu"] for r in x) for x in (before, after, withslip))
        rows.append((name, b, a, a / b, s, same))
        print(f"{name:42s} before {b:7.3f} s  after {a:7.3f} s  ratio {a / b:5.3f}  with slip {s:7.3f} s  "
              f"identical results: {same}", flush=True)
    return rows


if __name__ == "__main__":
    main()
