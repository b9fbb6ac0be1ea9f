"""Cost of the Poisson-Boltzmann law for asymmetric electrolytes (issue 28: "500 gaps under 5 ms").

Run:  python benchmarks/bench_pb_electrolyte.py [--repeat 3] [--markdown]

Best-of-N CPU time (time.process_time) of, for :class:`afm_ehd.PoissonBoltzmannElectrolyte`,

* a new law and its Derjaguin force at 500 gaps, log-spaced 0.05 to 20 Debye lengths ("cold": what every
  new parameter set costs; the table is built down to the smallest gap asked for),
* building the whole table (down to 1e-4 Debye lengths),
* the force at 500 gaps on a built law,

and, for comparison, the z:z law :class:`afm_ehd.PoissonBoltzmann` on the same 1:1 case. The machine is
shared: the machine line gives the load.
"""
from __future__ import annotations

import time

import numpy as np

import afm_ehd as ae
from _table import machine_line, print_table, table_arguments

C = 3e-3
CASES = {
    "2:1, identical, CP 60 mV": lambda: ae.PoissonBoltzmannElectrolyte.salt((2, 1), C, potential=0.06),
    "2:1, identical, CR 60 mV p = 0.5": lambda: ae.PoissonBoltzmannElectrolyte.salt((2, 1), C, potential=0.06,
                                                                                  regulation=0.5),
    "2:1, identical, CC 60 mV": lambda: ae.PoissonBoltzmannElectrolyte.salt((2, 1), C, potential=0.06,
                                                                          regulation=1.0),
    "1:2, identical, CR -40 mV p = 0.3": lambda: ae.PoissonBoltzmannElectrolyte.salt((1, 2), C, potential=-0.04,
                                                                                   regulation=0.3),
    "2:1 + 1:1 mixture, identical, CP -50 mV": lambda: ae.PoissonBoltzmannElectrolyte(
        ions=((2, 1e-3), (1, 3e-3), (-1, 5e-3)), potential=-0.05),
    "2:1, different, CP 60 / CR -20 mV p = 0.3 (collocation)": lambda: ae.PoissonBoltzmannElectrolyte.salt(
        (2, 1), C, potential=(0.06, -0.02), regulation=(0.0, 0.3)),
    "1:1 as ions, identical, CR 60 mV p = 0.5": lambda: ae.PoissonBoltzmannElectrolyte(
        ions=((1, C), (-1, C)), potential=0.06, regulation=0.5),
    "z:z law (PoissonBoltzmann), the same 1:1 case": lambda: ae.PoissonBoltzmann(potential=0.06, regulation=0.5,
                                                                                concentration=C),
}


def best(fn, repeat):
    out = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        out.append(time.process_time() - t)
    return min(out)


def main():
    args = table_arguments(__doc__.split("\n")[0], 3)
    rows = []
    for name, make in CASES.items():
        law = make()
        gaps = law.debye_length * np.geomspace(0.05, 20.0, 500)
        t_cold = best(lambda: make().derjaguin_force(gaps, 5e-6), args.repeat)
        t_build = best(lambda: make().accuracy, args.repeat)
        law.accuracy
        t_warm = best(lambda: law.derjaguin_force(gaps, 5e-6), 20 * args.repeat)
        rows.append([name, f"{1e3 * t_cold:.1f}", f"{1e3 * t_build:.1f}", f"{1e3 * t_warm:.2f}", f"{law.accuracy:.1e}"])
    print(machine_line())
    print_table(["law", "new law, force 500 [ms]", "whole table [ms]", "force 500, built [ms]", "table error"],
                rows, args.markdown)


if __name__ == "__main__":
    main()
