"""CPU time of representative scenes with and without the short-range laws (issue 16: "costs nothing when absent").

Run:  python benchmarks/bench_short_range.py [--repeats 3]

Prints the best-of-N CPU time (time.process_time) of

* a soft-layer oscillation with DLVO forces (time domain, two-way coupled),
* a linear-response table on the same layer,
* a rigid-wall approach of a sphere on a cantilever,

each as given (no short-range law) and, for comparison, with a hydration law
added. To compare two versions of the package, run it under each (PYTHONPATH)
in the same session and compare the "without" rows: the machine is shared, so
only CPU-time ratios of runs made side by side mean anything.
"""
from __future__ import annotations

import argparse
import time
import warnings

import afm_ehd as ae


def scenes():
    """(name, run without short-range laws, run with a hydration law added)."""
    R, D = 10e-6, 20e-9
    dlvo = (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.05, debye_length=5e-9))
    extra = (ae.Hydration(1e7, 0.3e-9),) if hasattr(ae, "Hydration") else ()
    layer = ae.ElasticLayer(1e6, 0.45, 1e-6)
    osc = ae.Oscillation(D, 0.5 * D, 100.0, cycles=1.0)
    app = ae.Approach(30e-9, 5e-9, 1e-6)

    def sim(wall, motion, forces, cantilever=None):
        return lambda: ae.simulate(ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), wall, motion, forces, cantilever),
                                   samples=100)

    def lr(forces):
        return lambda: ae.linear_response(ae.Sphere(R), ae.Fluid(1e-3), layer, gaps=[10e-9, 20e-9, 40e-9],
                                          frequencies=[1.0, 100.0, 1e4], surface_forces=forces)

    yield "soft layer oscillation, no surface force", sim(layer, osc, ()), sim(layer, osc, extra)
    yield "soft layer oscillation, DLVO", sim(layer, osc, dlvo), sim(layer, osc, dlvo + extra)
    yield "linear response 3 x 3, DLVO", lr(dlvo), lr(dlvo + extra)
    yield ("rigid approach on a cantilever, DLVO", sim(ae.RigidWall(), app, dlvo, ae.Cantilever(1.0)),
           sim(ae.RigidWall(), app, dlvo + extra, ae.Cantilever(1.0)))


def best(fn, repeats):
    out = []
    for _ in range(repeats):
        t = time.process_time()
        fn()
        out.append(time.process_time() - t)
    return min(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--without-only", action="store_true", help="time only the scenes without short-range laws")
    args = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, without, with_ in scenes():
            line = f"{name:40s} without: {best(without, args.repeats):7.3f} s CPU"
            if not args.without_only and hasattr(ae, "Hydration"):
                line += f"   with a hydration law: {best(with_, args.repeats):7.3f} s CPU"
            print(line, flush=True)


if __name__ == "__main__":
    main()
