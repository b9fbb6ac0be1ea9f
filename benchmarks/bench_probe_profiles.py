"""Probe profiles: CPU time of paraboloid scenes before/after, and what the exact sphere / blunted cone cost.

The paraboloid keeps its closed-form far field on its own code path, so its
runs should cost what they did before probe profiles existed. Compare against
another checkout of the code (e.g. ``git archive <commit> | tar -x -C /tmp/base``)::

    python benchmarks/bench_probe_profiles.py [--baseline /tmp/base] [--repeats 3]

Each case runs in a fresh subprocess per repeat (``time.process_time`` of
the call alone, best of ``--inner`` calls in it and of ``--repeats``
subprocesses), alternating between the two code roots so that machine load
hits both alike. ``--identical`` first checks that both versions do the same
work: equal step, Newton and Jacobian counts, bit-identical outputs, and
the number of Python function calls (cProfile), which unlike CPU time does
not depend on the machine's load.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASES = {
    "simulate representative (layer, DLVO, 1 cycle)": """
from afm_ehd.defaults import representative_scene
scene = representative_scene()
run = lambda: ae.simulate(scene)
""",
    "simulate high-frequency (layer, 20 cycles)": """
from afm_ehd.defaults import high_frequency_scene
scene = high_frequency_scene(cycles=5)
run = lambda: ae.simulate(scene)
""",
    "linear_response 20 gaps x 20 frequencies (half-space, DLVO)": """
import numpy as np
probe = ae.Sphere(10e-6{profile})
laws = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))
run = lambda: ae.linear_response(probe, ae.Fluid(1e-3), ae.ElasticHalfSpace(1e6, 0.45), np.geomspace(5e-9, 5e-7, 20),
                                 np.geomspace(1.0, 1e4, 20), laws)
""",
}

#: Same work, not just the same time: the runs' step counts and a hash of their output arrays.
FINGERPRINT = """
import cProfile, hashlib, json, pstats, warnings
warnings.simplefilter("ignore")
import numpy as np
import afm_ehd as ae
{setup}
prof = cProfile.Profile()
prof.enable()
out = run()
prof.disable()
calls = pstats.Stats(prof).total_calls  # Python-level calls: deterministic, unlike CPU time here
if hasattr(out, "stats"):
    s = out.stats
    data = np.ascontiguousarray(np.asarray(out.force, dtype=float))
    counts = [s.steps, s.rejected_steps, s.newton_iterations, s.jacobian_evaluations]
else:
    data = np.ascontiguousarray(out[["G_storage", "G_loss"]].to_numpy(dtype=float))
    counts = []
print(json.dumps([counts, hashlib.sha256(data.tobytes()).hexdigest()[:16], calls]))
"""

SCRIPT = """
import json, time, warnings
warnings.simplefilter("ignore")
import afm_ehd as ae
{setup}
best = float("inf")
for _ in range({inner}):  # later calls are warm (imports, cached quadrature rules): both versions alike
    t = time.process_time()
    run()
    best = min(best, time.process_time() - t)
print(json.dumps(best))
"""


def cpu_time(root, setup, inner=1):
    env = dict(os.environ, PYTHONPATH=root, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", SCRIPT.format(setup=setup, inner=inner)], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fingerprint(root, setup):
    env = dict(os.environ, PYTHONPATH=root, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", FINGERPRINT.format(setup=setup)], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="code root of the version to compare against")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--inner", type=int, default=1, help="calls per subprocess (the best counts)")
    ap.add_argument("--only", help="run only the cases whose name contains this")
    ap.add_argument("--identical", action="store_true",
                    help="also check that both versions do the same work (step counts, bit-identical output)")
    args = ap.parse_args(argv)
    print(f"{'case':<62} {'this':>9} {'baseline':>9} {'ratio':>7}")
    for name, setup in CASES.items():
        if args.only and args.only not in name:
            continue
        if args.identical and args.baseline:
            a, b = fingerprint(HERE, setup.format(profile="")), fingerprint(args.baseline, setup.format(profile=""))
            same = a[:2] == b[:2]
            print(f"  {name}: [steps, rejected, Newton, Jacobians], output hash, Python calls: this {a}, baseline "
                  f"{b}: {'same work and output' if same else 'DIFFERENT'}, {a[2] - b[2]:+d} calls", flush=True)
        this, base = [], []
        for _ in range(args.repeats):
            this.append(cpu_time(HERE, setup.format(profile=""), args.inner))
            if args.baseline:
                base.append(cpu_time(args.baseline, setup.format(profile=""), args.inner))
        b = min(base) if base else float("nan")
        print(f"{name:<62} {min(this):9.3f} {b:9.3f} {min(this) / b:7.3f}", flush=True)
    if args.only:
        return
    # what the other profiles cost (this version only)
    for label, profile in (("exact sphere", ', "exact"'),):
        setup = CASES["linear_response 20 gaps x 20 frequencies (half-space, DLVO)"].format(profile=profile)
        t = min(cpu_time(HERE, setup) for _ in range(args.repeats))
        print(f"{'linear_response as above, ' + label:<62} {t:9.3f}")
    setup = CASES["linear_response 20 gaps x 20 frequencies (half-space, DLVO)"].replace(
        "ae.Sphere(10e-6{profile})", "ae.BluntedCone(10e-6, 0.5, 20e-6)")
    t = min(cpu_time(HERE, setup) for _ in range(args.repeats))
    print(f"{'linear_response as above, blunted cone':<62} {t:9.3f}")


if __name__ == "__main__":
    main()
