"""Cost of viscoelastic walls against the elastic wall they generalise (CPU time, best of 3).

Run:  python benchmarks/bench_viscoelastic.py [--repeats 3]

Scene: R = 10 um, mu = 0.1 Pa s, layer L = 1 um, nu = 0.45, small oscillation
(D = 20 nm, h0 = 0.2 nm, 1 kHz, 4 cycles, 32 samples per cycle). Elastic
E = 3 MPa; Zener 0.3 -> 3 MPa with tau = 1 / omega; Kelvin-Voigt 0.3 MPa
with tau = 1 / omega; power law 1 MPa at 1 / omega, alpha = 0.2 (its Prony
fit over 10 Hz - 100 kHz). For each: simulate CPU time, unknowns, steps, and
the simulated G', G'' against linear_response (over |G*|). Each Prony term
adds one grid-sized block to the dense Newton system, so the cost grows
roughly like (2 + terms)^3 per factorisation.
"""
from __future__ import annotations

import math
import platform
import time
import warnings

import numpy as np

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus

PROBE, FLUID = ae.Sphere(10e-6), ae.Fluid(0.1)
F = 1e3
TAU = 1.0 / (2.0 * math.pi * F)
GAP = 20e-9


def walls():
    return {
        "elastic E=3 MPa": ae.ElasticLayer(3e6, 0.45, 1e-6),
        "Kelvin-Voigt": ae.ViscoelasticLayer(ae.KelvinVoigt.from_retardation_time(3e5, TAU), 0.45, 1e-6),
        "Zener": ae.ViscoelasticLayer(ae.Zener(3e5, 3e6, TAU), 0.45, 1e-6),
        "power law 0.2": ae.ViscoelasticLayer(ae.PowerLaw(1e6, 0.2, TAU), 0.45, 1e-6),
    }


def measure(wall, repeats=3):
    scene = ae.Scene(PROBE, FLUID, wall, ae.Oscillation(GAP, 0.01 * GAP, F, cycles=4))
    best, res = math.inf, None
    for _ in range(repeats):
        t = time.process_time()
        res = ae.simulate(scene, samples=32)
        best = min(best, time.process_time() - t)
    fit = complex_modulus(res, frequency=F, discard_transient=True)
    lin = ae.linear_response(PROBE, FLUID, wall, [GAP], [F]).iloc[0]
    mag = abs(complex(lin.G_storage, lin.G_loss))
    return best, res.stats, max(abs(fit.G_storage - lin.G_storage), abs(fit.G_loss - lin.G_loss)) / mag


def main(argv=None):
    import argparse
    import os

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="best of this many runs (default 3)")
    args = ap.parse_args(argv)

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}; numpy {np.__version__}")
    print(f"{'wall':18s} {'CPU [s]':>8s} {'steps':>6s} {'jac':>5s} {'err G*':>8s}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, wall in walls().items():
            cpu, stats, err = measure(wall, args.repeats)
            print(f"{name:18s} {cpu:8.2f} {stats.steps:6d} {stats.jacobian_evaluations:5d} {err:8.1e}", flush=True)


if __name__ == "__main__":
    main()
