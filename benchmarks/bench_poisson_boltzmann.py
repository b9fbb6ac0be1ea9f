"""Cost of the exact Poisson-Boltzmann double layer (issue 28: "500 gaps under 5 ms"; "a DLVO fit under 0.5 s").

Run:  python benchmarks/bench_poisson_boltzmann.py [--repeats 5] [--markdown]

Best-of-N CPU time (time.process_time) of

* building a law's whole table, down to 1e-4 Debye lengths (``law.accuracy``
  asks for all of it),
* one evaluation at 500 gaps (log-spaced 0.05 to 20 Debye lengths) of the
  pressure, its derivative and the Derjaguin force, on a built law,
* a new law and its 500-gap force ("cold": what a new parameter set costs
  with nothing to start from, a simulation once, a fit at its first
  evaluation -- later ones reuse or start from the laws before, see
  ``PoissonBoltzmann.reusing``; the table is built down to the smallest gap
  asked for, here 0.05 Debye lengths),
* a DLVO fit (``"dlvo"`` model with ``double_layer="poisson_boltzmann"``) to
  1000 synthetic points: A, psi, the regulation parameter and the offset free,
  when the fit model exists in this checkout;
* the same with two free potentials (``two_potentials=True``: different
  surfaces, the first-integral solver at every evaluation), each timed run
  with a new model (nothing solved in an earlier run is reused).

``--before`` runs everything a second time with two different surfaces solved
by the Chebyshev collocation alone (the solver before the first-integral one,
still the fallback), and prints both tables: same process, same load.

The machine is shared: state ``uptime`` with the figures.
"""
from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

import afm_ehd as ae

CASES = {
    "identical, constant potential": dict(potential=0.06, regulation=0.0),
    "identical, regulated p = 0.5": dict(potential=0.06, regulation=0.5),
    "identical, constant charge": dict(potential=0.06, regulation=1.0),
    "different, CP 60 mV / CR -20 mV p = 0.3": dict(potential=(0.06, -0.02), regulation=(0.0, 0.3)),
    "different, CR 50 mV / CR -20 mV p = 0.4": dict(potential=(0.05, -0.02), regulation=0.4),
    "different, CC 60 mV / CP 20 mV": dict(potential=(0.06, 0.02), regulation=(1.0, 0.0)),
}
LAMBDA = 5e-9


def best(fn, repeats):
    out = []
    for _ in range(repeats):
        t = time.process_time()
        fn()
        out.append(time.process_time() - t)
    return min(out)


def law_rows(repeats):
    gaps = LAMBDA * np.geomspace(0.05, 20.0, 500)
    rows = []
    for name, kw in CASES.items():
        def build():
            law = ae.PoissonBoltzmann(**kw, debye_length=LAMBDA)
            law.accuracy  # builds the table
            return law
        law = build()
        t_build = best(build, repeats)
        t_p = best(lambda: law.pressure(gaps), repeats * 20)
        t_dp = best(lambda: law.dpressure_dgap(gaps), repeats * 20)
        t_f = best(lambda: law.derjaguin_force(gaps, 5e-6), repeats * 20)
        # a new law's force, as a fit or a simulation pays it: the table is built down to the gaps asked for
        t_cold = best(lambda: ae.PoissonBoltzmann(**kw, debye_length=LAMBDA).derjaguin_force(gaps, 5e-6), repeats)
        rows.append([name, f"{1e3 * t_build:.2f}", f"{1e3 * t_p:.3f}", f"{1e3 * t_dp:.3f}", f"{1e3 * t_f:.3f}",
                     f"{1e3 * t_cold:.2f}", f"{law.accuracy:.1e}"])
    return rows


def fit_rows(repeats):
    rows = [fit_row(repeats)]
    if rows[0] is None:
        return []
    return rows + [fit_row(repeats, two=True)]


def fit_row(repeats, two=False):
    from afm_ehd.analysis import fitting
    from afm_ehd.measurements import StaticForceLaw
    if "double_layer" not in getattr(fitting.DLVOModel.__init__, "__code__", None).co_varnames:
        return None
    R = 5e-6
    pot = (0.05, -0.02) if two else 0.05
    truth = [ae.VanDerWaals(1e-20), ae.PoissonBoltzmann(potential=pot, regulation=0.4, debye_length=LAMBDA)]
    D = np.linspace(0.2 * LAMBDA, 8 * LAMBDA, 1000)
    F = sum(f.derjaguin_force(D, R) for f in truth)
    se = np.full_like(D, 1e-3 * float(np.max(np.abs(F))))
    F = F + np.random.default_rng(0).normal(0.0, se)
    law = StaticForceLaw(D, F, se, "binned", R, curve="synthetic")
    psi = dict(psi_probe=0.04, psi_wall=-0.03) if two else dict(psi=0.04)

    def run():  # a new model each time: nothing its laws solved in an earlier run is reused
        model = fitting.DLVOModel(double_layer="poisson_boltzmann", two_potentials=two)
        params = fitting.make_parameters(A=1.5e-20, **psi, regulation=0.5,
                                         debye_length=dict(value=LAMBDA, vary=False), offset=0.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fitting.fit(law, params, model=model)
    res = run()
    t = best(run, repeats)
    v = res.params
    if two:
        return ["DLVO fit, PB law, 1000 points (A, psi_probe, psi_wall, p, offset free)", f"{1e3 * t:.0f}",
                f"nfev {res.nfev}", f"psi {v['psi_probe'].value * 1e3:.2f} / {v['psi_wall'].value * 1e3:.2f} mV",
                f"p {v['regulation'].value:.3f}"]
    return ["DLVO fit, PB law, 1000 points (A, psi, p, offset free)", f"{1e3 * t:.0f}",
            f"nfev {res.nfev}", f"psi {v['psi'].value * 1e3:.2f} mV", f"p {v['regulation'].value:.3f}"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--before", action="store_true",
                    help="also time different surfaces solved by collocation alone (the solver before)")
    args = ap.parse_args(argv)
    from _table import print_table
    from afm_ehd.physics import _pb_first_integral

    def nothing_solved(self, d, maxit=40):  # the first integral finds nothing: collocation solves every gap
        d = np.atleast_1d(np.asarray(d, dtype=float))
        return np.full(d.shape, np.nan), np.full(d.shape, np.inf), np.zeros(d.shape, bool)
    runs = [("now", None)]
    if args.before:
        runs.append(("before: collocation only", nothing_solved))
    for label, solver in runs:
        saved = _pb_first_integral.FirstIntegral.__call__
        if solver is not None:
            _pb_first_integral.FirstIntegral.__call__ = solver
        try:
            print(f"{label}: load {os.getloadavg()[0]:.2f} (1-min average), {os.cpu_count()} CPUs")
            print_table(["law", "build [ms]", "pressure 500 [ms]", "dp/dh 500 [ms]", "force 500 [ms]",
                         "cold force 500 [ms]", "table error"], law_rows(args.repeats), args.markdown)
            rows = fit_rows(args.repeats)
            if rows:
                print()
                print_table(["fit", "CPU [ms]", "evaluations", "fitted", ""], rows, args.markdown)
            print()
        finally:
            _pb_first_integral.FirstIntegral.__call__ = saved


if __name__ == "__main__":
    main()
