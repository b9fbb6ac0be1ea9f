"""Benchmark of the fitting layer: a 3-parameter fit (E, nu, offset) to a 50-gap x 5-frequency G* table,
and a 4-parameter fit (E, A, psi, offset) to an approach + retract force curve.

Run:  python benchmarks/bench_fitting.py [--repeat N] [--curve | --curve-only | --law-only | --gstar-only | --hard-only]

Scene (the linear_response benchmark's): R = 10 um, mu = 0.1 Pa s, a 1 um
layer of E = 1 MPa, nu = 0.45 on a rigid base (L / sqrt(2 R D) = 0.4-1.4,
where E and nu are both measurable), gaps 5..50 nm recorded 1 nm short
(offset 1 nm), 10 Hz..10 kHz, noise 1 % of |G*| on G' and G''. The fit
starts from the data's own guesses (E from the G'/G'' crossover, nu 0.45
nominal moved to 0.35, offset 0) and is timed from the guess to the
identifiability analysis inclusive (``--gstar-only`` times these G* fits alone). Also: a half-space fit of (E, offset),
and the error of the fit grid (GStarModel's default) against an accurate
linear_response on four scenes, against the 1 % noise.

Force curve (``--curve``; ``--curve-only`` skips the rest): sphere R = 10 um on a
k = 5 N/m cantilever in water (1e-3 Pa s), piezo at 5 um/s from 150 nm to 5 nm
above contact and back (2 x 500 samples), a 5 um layer (E = 1 MPa, nu = 0.45)
with DLVO forces (A = 1e-20 J, psi = 40 mV, Debye length 10 nm), contact
estimated 1 nm off (offset 1 nm), white deflection noise 0.05 nm. E, A, psi and
the offset are fitted from E = 0.7 MPa, A = 0.5e-20 J, psi = 30 mV, offset 0
with the solver's default tolerance (1e-3); model time is the time spent in
``simulate``.

Static force law (always; ``--law-only`` skips the rest): A, psi, Debye length and
offset of a DLVO law (60 separations 2..60 nm, R = 2.5 um, noise 2 % + 2 pN), a
fit so cheap (about 0.1 ms per model evaluation) that it times the fitting
layer's own work: parameter scaling and copies, the BLAS limit, the
identifiability analysis. CPU time per fit, best of --repeat runs of 40 fits.

Thin layer, 75 rows (``--hard``; ``--hard-only`` skips the rest): the hard case of issue 24, a 100 nm
layer (E = 1 MPa, nu = 0.4) on 25 gaps 5..50 nm x 30, 300, 3000 Hz, noise 1 %, E, nu and the offset free
from 0.7 E, nu = 0.35, offset 0. Reported: CPU time per Levenberg-Marquardt iteration (the fit's CPU time
after the guess, identifiability analysis included, over the iterations) against (one model evaluation) x (free parameters + 1), the cost of an iteration
with forward differences; the target (issue 24) is a ratio <= 2. Iterations are MINPACK's Jacobians (the
calls of lmfit's Dfun less scipy's shape check at the start). A model evaluation is given two ways: the
mean CPU time of ``predict`` during that fit (it includes the grids built at the start, ~0.3 s, and
the operators rebuilt for a new nu) and the median (a warm evaluation, the stricter ratio); the trial
points that needed a new grid are counted. The same fit follows with ``first_step=FIRST_STEP`` (the first
Levenberg-Marquardt step bounded by half the start's residual: no far trial) and with lmfit's forward
differences (the model's Jacobian declined), for comparison.

Targets (one core, CPU time): the 3-parameter G* fit (layer L = 1 um, E, nu, offset; guess included)
<= 1 s (issue 29; issue 12 asked < 5 s) and the half-space fit < 5 s; the force-curve fit under 60 s.
The machine may be shared: the load average is printed; times are the best of
--repeat, as wall time and as the process's CPU time (BLAS runs single-threaded,
so CPU time is the time on one core and barely depends on the load).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import afm_ehd as ae  # noqa: E402
from afm_ehd.analysis.fitting import GStarData, GStarModel, fit, guess_parameters  # noqa: E402
try:  # (a version before fit's first_step: the benchmark runs without that variant, for side-by-side figures)
    from afm_ehd.analysis.fitting.jacobian import FIRST_STEP  # noqa: E402
except ImportError:
    FIRST_STEP = None

R, MU = 10e-6, 0.1
GAPS = np.geomspace(5e-9, 50e-9, 50)
FREQS = np.geomspace(10.0, 1e4, 5)
OFFSET, NOISE, TARGET = 1e-9, 0.01, 5.0
GSTAR_TARGET = 1.0  # [s CPU] the 3-parameter G* fit (issue 29)


def synthetic(wall, seed=0):
    df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS)
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    rng = np.random.default_rng(seed)
    err = NOISE * mag
    return GStarData(df.gap.to_numpy() - OFFSET, df.frequency.to_numpy(),
                     df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                     df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)


def timed(fn, calls, clock):
    """``fn`` adding its time (by ``clock``) to ``calls["t"]`` and counting its calls in ``calls["n"]``."""
    def wrapped(*args):
        t0 = clock()
        try:
            return fn(*args)
        finally:
            calls["t"] += clock() - t0
            calls["n"] += 1

    return wrapped


def timed_fit(data, kind, vary, values):
    model = GStarModel(R, kind)
    calls = {"t": 0.0, "n": 0}
    model.predict = timed(model.predict, calls, time.perf_counter)
    t0, c0 = time.perf_counter(), time.process_time()
    params = guess_parameters(data, model=model, vary=vary, values=values)
    if "nu" in vary:
        params["nu"].value = 0.35
    t_guess = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit(data, params, model=model)
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    return res, total, t_guess, calls["t"], model, cpu


CURVE = {"radius": 10e-6, "viscosity": 1e-3, "spring_constant": 5.0, "speed": 5e-6, "top": 150e-9, "bottom": 5e-9,
         "samples": 500, "noise": 0.05e-9, "truth": {"E": 1e6, "nu": 0.45, "L": 5e-6, "A": 1e-20, "psi": 0.04,
                                                     "debye_length": 10e-9, "offset": 1e-9}}
CURVE_TARGET = 60.0


def synthetic_curve(model, samples=CURVE["samples"], seed=0, truth=None):
    """Approach + retract at constant piezo speed, deflection from the model at the truth, plus white noise."""
    from afm_ehd.analysis.fitting import CurveData

    c = CURVE
    truth = dict(c["truth"], viscosity=c["viscosity"], spring_constant=c["spring_constant"], **(truth or {}))
    ta = np.linspace(0.0, (c["top"] - c["bottom"]) / c["speed"], samples)
    tr = ta[-1] + (ta[1] - ta[0]) * np.arange(1, samples + 1)  # retract: samples more, at the same rate
    t = np.concatenate([ta, tr])
    z = np.concatenate([c["top"] - c["speed"] * ta, c["bottom"] + c["speed"] * (tr - ta[-1])])
    seg = np.r_[np.zeros(samples, int), np.full(samples, 2)]
    height = z - truth["offset"]  # the contact estimate is off by the offset
    clean = CurveData(t, height, np.zeros_like(t), c["noise"], spring_constant=c["spring_constant"], segment=seg)
    d = model.predict(truth, clean)
    rng = np.random.default_rng(seed)
    return CurveData(t, height, d + c["noise"] * rng.standard_normal(d.size), c["noise"],
                     spring_constant=c["spring_constant"], segment=seg, name="synthetic"), truth


def curve_benchmark(repeat):
    from afm_ehd.analysis.fitting import ForceCurveModel

    c = CURVE
    model = ForceCurveModel(c["radius"], "layer", ("van_der_waals", "double_layer"))
    t0 = time.perf_counter()
    data, truth = synthetic_curve(model)
    print(f"\nforce curve: {data.size} samples (approach + retract), synthetic data made in "
          f"{time.perf_counter() - t0:.1f} s wall")
    best = None
    for _ in range(max(1, repeat)):
        model = ForceCurveModel(c["radius"], "layer", ("van_der_waals", "double_layer"))
        params = guess_parameters(data, model=model, vary=("E", "A", "psi", "offset"),
                                  values={k: truth[k] for k in ("viscosity", "nu", "L", "debye_length",
                                                                "spring_constant")})
        params["E"].value, params["A"].value, params["psi"].value = 0.7e6, 0.5e-20, 0.03
        t0, c0 = time.perf_counter(), time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = fit(data, params, model=model)
        wall_s, cpu = time.perf_counter() - t0, time.process_time() - c0
        if best is None or cpu < best[2]:
            best = (res, wall_s, cpu, model)
    res, wall_s, cpu, model = best
    share = model.model_seconds / wall_s
    print(f"E, A, psi, offset on a 5 um layer, default tolerance: {cpu:.1f} s CPU, {wall_s:.1f} s wall; "
          f"{res.nfev} fit evaluations, {model.evaluations} model runs in all (fit + identifiability); "
          f"model time {model.model_seconds:.1f} s wall = {share:.0%} of the fit ({model.model_seconds / model.evaluations:.2f} s "
          f"per run); cache {model.cache.stats}; target < {CURVE_TARGET:g} s on one core: "
          f"{'met' if cpu < CURVE_TARGET else 'NOT met'} by CPU time")
    for n in ("E", "A", "psi", "offset"):
        se = res.stderr[n]
        print(f"  {n:7s} fitted {res.values[n]:.6g} +/- {se:.2g}  truth {truth[n]:.6g}  "
              f"({(res.values[n] - truth[n]) / se:+.2f} SE)")
    print(f"  reduced chi-square {res.redchi:.3f}")


def law_benchmark(repeat, fits=40):
    from afm_ehd.analysis.fitting import ForceLawModel
    from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force

    D = np.linspace(2e-9, 60e-9, 60)
    F = dlvo_force(D, 2.5e-6, 1e-20, 0.04, 10e-9, 1e-9)
    se = 0.02 * np.abs(F) + 2e-12
    data = StaticForceLaw(D, F + se * np.random.default_rng(0).standard_normal(D.size), se, "binned", 2.5e-6)
    model = ForceLawModel(("van_der_waals", "double_layer"))
    calls = {"t": 0.0, "n": 0}
    model.residual = timed(model.residual, calls, time.process_time)
    best = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(max(1, repeat)):
            calls["t"], calls["n"] = 0.0, 0
            c0 = time.process_time()
            for _ in range(fits):
                res = fit(data, guess_parameters(data, model=model, vary=("A", "psi", "debye_length", "offset")),
                          model=model)
            cpu = (time.process_time() - c0) / fits
            if best is None or cpu < best[0]:
                best = (cpu, calls["t"] / fits, calls["n"] / fits, res)
    cpu, t_model, n_model, res = best
    print(f"\nstatic DLVO force law, A, psi, Debye length, offset (60 points): {cpu * 1e3:.2f} ms CPU per fit "
          f"(guess included, best of {max(1, repeat)} x {fits} fits), {res.nfev} fit evaluations, "
          f"{n_model:.0f} model evaluations in all; model {t_model * 1e3:.2f} ms = {t_model / cpu:.0%}, "
          f"the rest is the fitting layer and lmfit")


def hard_case_benchmark(repeat):
    """The 75-row thin-layer fit of issue 24: CPU per iteration over (one evaluation) x (parameters + 1)."""
    L, nu, gaps, freqs = 100e-9, 0.4, np.geomspace(5e-9, 50e-9, 25), np.array([30.0, 300.0, 3000.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(1e6, nu, L), gaps, freqs)
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    rng = np.random.default_rng(0)
    err = NOISE * mag
    data = GStarData(df.gap.to_numpy(), df.frequency.to_numpy(),
                     df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                     df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)
    for jacobian, kws in (("model", {}), ("model", {"first_step": FIRST_STEP}), ("finite differences", {})):
        if FIRST_STEP is not None or not kws:
            _hard_case_fit(data, L, nu, repeat, jacobian, kws)


def _hard_case_fit(data, L, nu, repeat, jacobian, kws):
    import lmfit

    best = None
    for _ in range(max(1, repeat)):
        model = GStarModel(R, "layer")
        ev, jac = {"t": 0.0, "n": 0}, {"t": 0.0, "n": 0}
        each = []  # CPU time of every evaluation, for the median (a warm one: no grid or operator built)

        def predict(*args, _inner=model.predict):
            c = time.process_time()
            try:
                return _inner(*args)
            finally:
                each.append(time.process_time() - c)

        model.predict = timed(predict, ev, time.process_time)
        # Levenberg-Marquardt's iterations: the Jacobians lmfit hands to MINPACK, less scipy's shape check at the
        # start (counted where lmfit asks, so a Jacobian the fit answers from its memo still counts)
        dfun_calls = {"n": 0}
        inner_jac = lmfit.Minimizer._jacobian

        def counted(self, *args, **kws):
            dfun_calls["n"] += 1
            return inner_jac(self, *args, **kws)

        lmfit.Minimizer._jacobian = counted
        if jacobian == "model":
            model.jacobian = timed(model.jacobian, jac, time.process_time)
        else:  # the model declines (returns None): fit falls back to lmfit's forward differences
            model.jacobian = lambda *args: None
        params = guess_parameters(data, model=model, vary=("E", "nu", "offset"),
                                  values={"L": L, "viscosity": MU, "E": 0.7e6})
        params["nu"].value = 0.35
        ev0 = dict(ev)
        each.clear()
        c0 = time.process_time()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = fit(data, params, model=model, **kws)
        finally:
            lmfit.Minimizer._jacobian = inner_jac
        cpu = time.process_time() - c0
        n_eval, t_eval = ev["n"] - ev0["n"], ev["t"] - ev0["t"]
        # iterations: MINPACK's Jacobians, or lmfit's forward differences: (n + 1) evaluations each
        free = len([p for p in res.params.values() if p.vary and p.expr is None])
        iters = max(1, dfun_calls["n"] - 1) if dfun_calls["n"] else max(1, round(n_eval / (free + 1)))
        per_eval, warm = t_eval / max(n_eval, 1), float(np.median(each)) if each else float("nan")
        ratio = (cpu / iters) / (per_eval * (free + 1))
        ratio_warm = (cpu / iters) / (warm * (free + 1))
        if best is None or cpu < best[0]:
            best = (cpu, res, iters, n_eval, per_eval, ratio, free, jac, warm, ratio_warm, dict(model.cache.stats))
    cpu, res, iters, n_eval, per_eval, ratio, free, jac, warm, ratio_warm, stats = best
    print(f"\nthin layer L=100nm nu=0.4, 75 rows: E, nu, offset{''.join(f', {k}={v}' for k, v in kws.items())}: "
          f"{cpu:.2f} s CPU for fit + identifiability (Jacobian: {res.jacobian}), {iters} iterations, {n_eval} model "
          f"evaluations of {per_eval * 1e3:.1f} ms CPU each (median {warm * 1e3:.1f} ms), {jac['n']} model "
          f"Jacobians of {jac['t'] / max(jac['n'], 1) * 1e3:.1f} ms; per iteration {cpu / iters * 1e3:.0f} ms = "
          f"{ratio:.2f} x (one mean evaluation x {free + 1}), {ratio_warm:.2f} x (one median evaluation x "
          f"{free + 1}); target <= 2: {'met' if max(ratio, ratio_warm) <= 2 else 'NOT met'} (both); grids built "
          f"{stats['grid_builds']} (one per gap group at the start: {len(model._plan(data)[1])})")
    for n, t in (("E", 1e6), ("nu", nu), ("offset", 0.0)):
        print(f"  {n:7s} fitted {res.values[n]:.6g} +/- {res.stderr[n]:.2g}  truth {t:.6g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-grid-check", action="store_true", help="skip the fit-grid error check (slow)")
    ap.add_argument("--curve", action="store_true", help="also time the force-curve fit (minutes)")
    ap.add_argument("--curve-only", action="store_true", help="time only the force-curve fit")
    ap.add_argument("--law-only", action="store_true", help="time only the static force-law fit")
    ap.add_argument("--gstar-only", action="store_true",
                    help="time only the two G* fits (layer E, nu, offset; half-space E, offset): no grid check")
    ap.add_argument("--hard", action="store_true", help="also time the 75-row thin-layer fit of issue 24")
    ap.add_argument("--hard-only", action="store_true", help="time only the 75-row thin-layer fit")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores (one used: BLAS serial), load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; python {platform.python_version()}")
    if args.curve_only:
        curve_benchmark(args.repeat)
        return
    if args.hard_only:
        hard_case_benchmark(args.repeat)
        return
    if not args.gstar_only:
        law_benchmark(max(args.repeat, 5))
    if args.law_only:
        return
    layer = ae.ElasticLayer(1e6, 0.45, 1e-6)
    hs = ae.ElasticHalfSpace(1e6, 0.45)
    print(f"table: {GAPS.size} gaps x {FREQS.size} frequencies, noise {NOISE:.0%} of |G*|, true offset {OFFSET:g} m")
    for label, wall, kind, vary, values, truth, target in (
            ("layer L=1um: E, nu, offset", layer, "layer", ("E", "nu", "offset"), {"L": 1e-6, "viscosity": MU},
             {"E": 1e6, "nu": 0.45, "offset": OFFSET}, GSTAR_TARGET),
            ("half-space: E, offset", hs, "half_space", ("E", "offset"), {"nu": 0.45, "viscosity": MU},
             {"E": 1e6, "offset": OFFSET}, TARGET)):
        data = synthetic(wall)
        best = None
        for _ in range(max(1, args.repeat)):
            out = timed_fit(data, kind, vary, values)
            if best is None or out[5] < best[5]:  # best of --repeat by CPU time (wall time follows the load)
                best = out
        res, total, t_guess, t_model, model, cpu = best
        print(f"\n{label}: {cpu:.2f} s CPU, {total:.2f} s wall in total (guess {t_guess:.2f} s wall, fit + "
              f"identifiability {total - t_guess:.2f} s), {res.nfev} fit evaluations, {model.evaluations} model "
              f"evaluations in all, model time {t_model:.2f} s ({t_model / total:.0%} of wall); cache "
              f"{model.cache.stats}; target <= {target:g} s CPU on one core: "
              f"{'met' if cpu <= target else 'NOT met'} (best of {max(1, args.repeat)} by CPU time)")
        for n, t in truth.items():
            print(f"  {n:7s} fitted {res.values[n]:.6g} +/- {res.stderr[n]:.2g}  truth {t:.6g}  "
                  f"({(res.values[n] - t) / res.stderr[n]:+.2f} SE)")
    if args.curve:
        curve_benchmark(args.repeat)
    if args.hard:
        hard_case_benchmark(args.repeat)
    if args.skip_grid_check or args.gstar_only:
        return
    print("\nfit grid (GStarModel default) against linear_response(preset='accurate'), max over the table, "
          "in units of |G*| and of the 1 % noise:")
    for label, wall, kind in (("half-space", hs, "half_space"), ("layer 1 um", layer, "layer"),
                              ("layer 50 nm nu=0.3", ae.ElasticLayer(1e6, 0.3, 50e-9), "layer"),
                              ("layer 30 nm nu=0.5", ae.ElasticLayer(1e6, 0.5, 30e-9), "layer")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS, preset="accurate")
        data = GStarData.from_frame(ref, relative_error=NOISE)
        gs, gl = GStarModel(R, kind).predict({"E": wall.youngs_modulus, "nu": wall.poisson_ratio,
                                              "L": getattr(wall, "thickness", 0.0), "viscosity": MU,
                                              "offset": 0.0}, data)
        mag = np.hypot(ref.G_storage, ref.G_loss).to_numpy()
        err = max(np.max(np.abs(gs - ref.G_storage) / mag), np.max(np.abs(gl - ref.G_loss) / mag))
        print(f"  {label:20s} {err:.1e} of |G*| = {err / NOISE:.1e} noise SE")


if __name__ == "__main__":
    main()
