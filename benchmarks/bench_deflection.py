"""Benchmark of the pressure-to-deflection operator: error against an
independent quadrature and build/apply time, per wall and resolution.

Run:  python benchmarks/bench_deflection.py [--markdown]

The reference is tests/reference.py: the Hankel integral of the rigid
Reynolds pressure evaluated with adaptive Gauss-Kronrod quadrature and C(k)
in 50-digit arithmetic. Errors are max |w - w_ref| / max |w_ref| over
r / sqrt(2RD) in {0, 0.5, 1, 2, 5}; build time is the wall time to form the
influence matrix (targets = the grid's nodes, as the solvers use it), apply
time is one matrix-vector product.
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _table import print_table  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from reference import reynolds_deflection, reynolds_pressure  # noqa: E402

import afm_ehd as ae  # noqa: E402
from afm_ehd.numerics import RadialGrid  # noqa: E402
from afm_ehd.scene.walls import RESOLUTIONS  # noqa: E402

MU, R, V, D, E = 1e-3, 1e-3, 1e-6, 50e-9, 1e6
C = math.sqrt(2 * R * D)
SQ = math.sqrt(R * D)
R_T = np.array([0.0, 0.5, 1.0, 2.0, 5.0]) * C


def walls():
    yield "half-space nu=0.45", ae.ElasticHalfSpace(E, 0.45), None
    for sl in (0.01, 1.0, 100.0):
        for nu in (0.0, 0.45, 0.5):
            yield f"layer L/sqrt(RD)={sl:g} nu={nu:g}", ae.ElasticLayer(E, nu, sl * SQ), sl * SQ


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    head = ["wall", "resolution", "method", "nodes", "k-points", "rel. error", "build [ms]", "apply [us]"]
    rows = []
    for label, wall, L in walls():
        nu = wall.poisson_ratio
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = np.array([reynolds_deflection(r, E, nu, L, MU, R, V, D) for r in R_T])
        for res, opts in RESOLUTIONS.items():
            grid = RadialGrid.stretched(C, wall.default_r_max(C), **opts)
            t0 = time.perf_counter()
            op = wall.deflection_operator(grid)
            build = time.perf_counter() - t0
            p = reynolds_pressure(grid.nodes, MU, R, V, D)
            n_rep = 200
            t0 = time.perf_counter()
            for _ in range(n_rep):
                w_nodes = op(p)
            apply = (time.perf_counter() - t0) / n_rep
            # error at the probe radii: same grid, targets at R_T
            w = wall.deflection_operator(grid, R_T)(p)
            err = np.abs(w - ref).max() / np.abs(ref).max()
            rows.append([label, res, op.method, str(grid.size), str(op.n_wavenumbers), f"{err:.1e}",
                         f"{build * 1e3:.0f}", f"{apply * 1e6:.0f}"])
            del w_nodes
    print_table(head, rows, args.markdown)


if __name__ == "__main__":
    main()
