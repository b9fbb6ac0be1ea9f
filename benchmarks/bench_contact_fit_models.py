"""Per-evaluation cost of the contact (indentation) fit models inside a fit (issue 29: <= 10 ms per evaluation).

Run:  python benchmarks/bench_contact_fit_models.py [--markdown] [--repeat N]

The one fit model that evaluates a contact forward model is ``"indentation"``
(:class:`afm_ehd.analysis.fitting.IndentationModel`; the contact part of
``one_curve_cross_check`` and the indentation maps fit it too). Timed: one
``predict`` (the residual's cost) on a window of 800 samples (400 of baseline,
400 in contact, 0.4 um deep on a 1 um layer for the layer laws), as the
minimiser calls it, with

* ``E`` changing between evaluations (E, contact point and baseline fitted:
  the laws proportional to E reuse one law of E = 1 Pa per nu), and
* ``nu`` changing (a fit that varies nu: every trial nu builds its law; for
  ``exact_layer`` a correction table g(chi, nu) per trial nu, from the
  nu-independent contact bases, see :mod:`afm_ehd.solvers.layer_indentation`).

Then the whole ``vary_nu`` fit of the exact layer (42 evaluations) with the
process' tables cleared first, so every trial nu's table is inside the timing.
CPU time (time.process_time), best of --repeat, one BLAS thread.
"""
from __future__ import annotations

import os
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

from threadpoolctl import threadpool_limits  # noqa: E402

from _table import machine_line, print_table, table_arguments  # noqa: E402
from afm_ehd.analysis.fitting.indentation import IndentationModel  # noqa: E402
from afm_ehd.analysis.indentation import fit_indentation, indentation_data  # noqa: E402
from afm_ehd.measurements import ForceCurve  # noqa: E402
from afm_ehd.solvers import layer_indentation  # noqa: E402

R, E, L, K, ZC = 5e-6, 5e3, 1e-6, 0.05, 4e-6
#: law -> geometry options
LAWS = {"hertz": {"radius": R}, "sneddon_sphere": {"radius": R}, "cone": {"half_angle": 0.3},
        "pyramid": {"half_angle": 0.3}, "jkr": {"radius": R}, "dmt": {"radius": R},
        "dimitriadis": {"radius": R, "thickness": L}, "exact_layer": {"radius": R, "thickness": L},
        "power_law_rheology": {"radius": R, "speed": 1e-6}}


def curve(n=400, depth=0.4e-6, nu=0.3, seed=0):
    """An exact-layer approach: n baseline and n contact samples, 1 pN noise."""
    delta = np.linspace(0.0, depth, n + 1)[1:]
    F = layer_indentation.ExactLayerIndentation(R, E, L, nu).force(delta)
    z = np.concatenate([np.linspace(ZC + 2e-6, ZC + 1e-9, n), ZC - delta - F / K])
    f = np.concatenate([np.zeros(n), F]) + 1e-12 * np.random.default_rng(seed).standard_normal(2 * n)
    return ForceCurve({"base_height": z, "force": f, "segment": np.zeros(2 * n, dtype=np.int8)},
                      {"spring_constant": K, "source_file": "bench"})


def per_evaluation(model, data, values, vary, repeat, budget=0.2):
    """Best over ``repeat`` of the mean CPU time of one predict [s], each with a new value of ``vary``."""
    best, serial = np.inf, 0
    for _ in range(repeat):
        n, t0 = 0, time.process_time()
        while n < 5 or time.process_time() - t0 < budget:
            serial += 1
            v = dict(values)
            # new values every call (no table or law is met twice): E up by 1e-6 per call, nu within (0.2, 0.5)
            v[vary] = values["E"] * (1.0 + 1e-6 * serial) if vary == "E" else 0.2 + 0.3 * ((serial * 0.618034) % 1.0)
            model.predict(v, data)
            n += 1
        best = min(best, (time.process_time() - t0) / n)
    return best


def main():
    args = table_arguments(__doc__.splitlines()[0], 3)
    print(machine_line())
    warnings.simplefilter("ignore")
    rows = []
    with threadpool_limits(1):
        data = indentation_data(curve())
        for law, geometry in LAWS.items():
            model = IndentationModel(law, **geometry)
            d = model.check_data(data)
            values = model.guess(d, {})
            values.setdefault("W", 1e-5)
            values["E"] = E
            model.predict(values, d)
            t_e = per_evaluation(model, d, values, "E", args.repeat)
            t_nu = per_evaluation(model, d, values, "nu", args.repeat)
            rows.append([law, str(d.force.size), f"{t_e * 1e3:.3f}", f"{t_nu * 1e3:.3f}"])
        print_table(["law", "samples", "ms per evaluation, E changing", "ms per evaluation, nu changing"], rows,
                    args.markdown)
        c = curve()
        best, res = np.inf, None
        for _ in range(args.repeat):
            layer_indentation._tables.clear()
            t0 = time.process_time()
            res = fit_indentation(c, "exact_layer", radius=R, thickness=L, vary_nu=True, nu=0.45)
            best = min(best, time.process_time() - t0)
        print(f"\nexact_layer fit of E, nu, contact point and baseline (800 samples, fresh tables): {best:.3f} s CPU, "
              f"nfev {res.nfev} ({best / res.nfev * 1e3:.2f} ms per evaluation); nu = {res.values['nu']:.4f} +- "
              f"{res.stderr['nu']:.2g} (truth 0.3), E = {res.values['E']:.5g} +- {res.stderr['E']:.2g} Pa (truth {E:g})")


if __name__ == "__main__":
    main()
