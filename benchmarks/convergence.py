"""Convergence study: what accuracy costs in time, scene by scene and control by control.

Run:
    python benchmarks/convergence.py            # full study, ~7 min on one core of this machine
    python benchmarks/convergence.py --quick    # smoke version (CI), ~20 s

The full study writes docs/convergence.md (tables), docs/convergence.png
(error against wall time, one curve per scene) and docs/convergence.json
(every run). Records are saved after every run; rerunning with --resume skips
the runs already in the JSON file.

For every scene of :data:`SCENES`:

* tolerance ladder: ``simulate(scene, tolerance=tol)`` for tol = 1e-2 ... 1e-5
  (the presets are 1e-2, 1e-3, 1e-5), wall time, peak Python heap
  (tracemalloc, in a second run), steps, and the error of force, axis
  deflection, G' and G'' against an over-resolved reference (time tolerance
  rtol = 1e-7 per unit step, "default" grid, domain 3: the grid sweep shows
  the default grid within 2.2e-7 of the accurate one, and the "accurate" grid
  or larger domains make thin-layer operators take minutes to build; the
  time reference itself carries about 3e-7, from the absolute floors); the rigid scene
  is also checked against the closed form F = -6 pi mu R^2 Z'/Z;
* one-control sweeps from a fine baseline, giving the observed orders:
  time (rtol 1e-2 ... 1e-5 on the "fast" grid, against rtol 1e-7 on that
  grid), grid (fast/default at rtol 1e-5 against "accurate" at rtol 1e-5)
  and domain (0.5, 1, 2 against 3, "fast" grid, rtol 1e-5);
* linear response at the scene's mean gap and frequency for each tolerance,
  against the "default" grid with domain 3 (and, for the rigid scene,
  G'' = 6 pi mu R^2 omega / D).

Errors: force and deflection, max over the run of |x - x_ref| over max |x_ref|;
G', G'': |G - G_ref| / |G*_ref| from a first-harmonic fit over the whole run.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.physics.surface_forces import DoubleLayer, VanDerWaals

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = dict(rtol=1e-7, resolution="default", domain=3.0)
REFERENCE_LR = dict(resolution="default", domain=3.0)
LADDER = (1e-2, 1e-3, 1e-4, 1e-5)
TIME_SWEEP = (1e-2, 1e-3, 1e-4, 1e-5)
GRID_SWEEP = ("fast", "default")
DOMAIN_SWEEP = (0.5, 1.0, 2.0)


def _scenes():
    S, F = ae.Sphere, ae.Fluid
    osc = ae.Oscillation
    return {
        "rigid": ae.Scene(S(10e-6), F(1e-3), ae.RigidWall(), osc(20e-9, 10e-9, 100.0)),
        "half-space": ae.Scene(S(10e-6), F(0.1), ae.ElasticHalfSpace(1e6, 0.45), osc(10e-9, 5e-9, 300.0)),
        "thick layer": ae.Scene(S(10e-6), F(0.1), ae.ElasticLayer(1e6, 0.45, 20e-6), osc(10e-9, 5e-9, 300.0)),
        "thin compressible": ae.Scene(S(10e-6), F(0.1), ae.ElasticLayer(1e5, 0.3, 100e-9), osc(10e-9, 5e-9, 300.0)),
        "thin incompressible": ae.Scene(S(10e-6), F(0.1), ae.ElasticLayer(1e5, 0.5, 100e-9),
                                        osc(10e-9, 5e-9, 300.0)),
        "strong DLVO": ae.Scene(S(1e-3), F(1e-3), ae.ElasticLayer(17.5e6, 0.45, 5e-6), osc(50e-9, 40e-9, 1.0),
                                (VanDerWaals(1e-19), DoubleLayer(0.5, debye_length=10e-9))),
        "high frequency": ae.Scene(S(10e-6), F(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                                   osc(10e-9, 2e-9, 2e4, cycles=5)),
        "large amplitude": ae.Scene(S(10e-6), F(0.1), ae.ElasticHalfSpace(1e6, 0.45), osc(10e-9, 9.5e-9, 30.0)),
    }


#: Scene descriptions for the report.
SCENE_NOTES = {
    "rigid": "R = 10 um, rigid wall, D = 20 nm, h0 = 10 nm, 100 Hz, mu = 1 mPa s",
    "half-space": "R = 10 um, E = 1 MPa, nu = 0.45, D = 10 nm, h0 = 5 nm, 300 Hz, mu = 0.1 Pa s",
    "thick layer": "as half-space, layer L = 20 um (44 sqrt(2RD))",
    "thin compressible": "as half-space, E = 0.1 MPa, nu = 0.3, L = 100 nm (0.22 sqrt(2RD))",
    "thin incompressible": "as thin compressible, nu = 0.5",
    "strong DLVO": "R = 1 mm, layer 5 um, E = 17.5 MPa, D = 50 nm, h0 = 40 nm, 1 Hz, A = 1e-19 J, "
                   "psi = 0.5 V, Debye 10 nm",
    "high frequency": "R = 10 um, layer 1 um, E = 1 MPa, D = 10 nm, h0 = 2 nm, 20 kHz, 5 cycles",
    "large amplitude": "as half-space, h0 = 9.5 nm (0.95 D), 30 Hz",
}

QUICK_SCENES = ("rigid", "half-space")
QUICK_LADDER = (1e-2, 1e-3, 1e-4)
QUICK_REFERENCE = dict(rtol=1e-6, resolution="default", domain=4.0)


# -- measurement ---------------------------------------------------------------
def timed_run(scene, memory=False, **kw):
    """simulate() with wall time [s] (and peak traced heap [MB] from a second run)."""
    t0 = time.perf_counter()
    res = ae.simulate(scene, **kw)
    wall = time.perf_counter() - t0
    peak = math.nan
    if memory:
        tracemalloc.start()
        ae.simulate(scene, **kw)
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    return res, wall, peak


def modulus(res, frequency):
    cm = complex_modulus(res.time, res.apex_height, res.force, frequency=frequency)
    return complex(cm.G)


def errors(res, ref, frequency) -> dict:
    """Relative errors of force, axis deflection, G' and G'' against ``ref``."""
    f_ref = np.abs(ref.force).max()
    w_ref = np.abs(ref.deflection).max()
    out = {"force": float(np.abs(res.force - ref.force).max() / f_ref),
           "deflection": float(np.abs(res.deflection - ref.deflection).max() / w_ref) if w_ref > 0 else 0.0}
    g, g_ref = modulus(res, frequency), modulus(ref, frequency)
    out["G_storage"] = abs(g.real - g_ref.real) / abs(g_ref)
    out["G_loss"] = abs(g.imag - g_ref.imag) / abs(g_ref)
    return out


def rigid_closed_form_error(res, scene) -> float:
    """Error of the rigid-wall force against F = -6 pi mu R^2 Z' / Z (exact for the paraboloid)."""
    m = scene.motion
    exact = -6 * math.pi * scene.fluid.viscosity * scene.probe.radius**2 * m.apex_velocity(res.time) / m.apex_height(
        res.time)
    return float(np.abs(res.force - exact).max() / np.abs(exact).max())


def linear_errors(scene, tol, ref_row) -> tuple[dict, float]:
    m = scene.motion
    kw = dict(tolerance=tol) if tol is not None else REFERENCE_LR
    t0 = time.perf_counter()
    df = ae.linear_response(scene.probe, scene.fluid, scene.wall, [m.mean_gap], [m.frequency],
                            scene.surface_forces, **kw)
    wall = time.perf_counter() - t0
    g = complex(df.G_storage.iloc[0], df.G_loss.iloc[0])
    if ref_row is None:
        return {"G": [g.real, g.imag]}, wall
    g_ref = complex(*ref_row)
    return {"G_storage": abs(g.real - g_ref.real) / abs(g_ref), "G_loss": abs(g.imag - g_ref.imag) / abs(g_ref)}, wall



# -- the study -----------------------------------------------------------------
class Store:
    """Run records keyed by (scene, kind, control), saved to JSON after every run."""

    def __init__(self, path, resume):
        self.path = Path(path)
        self.records = {}
        if resume and self.path.exists():
            for rec in json.loads(self.path.read_text())["runs"]:
                self.records[(rec["scene"], rec["kind"], str(rec["control"]))] = rec

    def get(self, scene, kind, control):
        return self.records.get((scene, kind, str(control)))

    def put(self, rec):
        self.records[(rec["scene"], rec["kind"], str(rec["control"]))] = rec
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"machine": machine(), "runs": list(self.records.values())}, indent=1))
        os.replace(tmp, self.path)


def machine() -> str:
    return (f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}, python "
            f"{platform.python_version()}, numpy {np.__version__}")


def _code_fingerprint() -> str:
    """Hash of the package source: cached baselines from other code are never reused."""
    import hashlib

    h = hashlib.sha256()
    for path in sorted(Path(ae.__file__).parent.rglob("*.py")):
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def cached_run(scene, name, cache, **kw):
    """Baseline runs are kept as HDF5 files in ``cache`` (rerunning the study reuses them)."""
    if cache is None:
        return timed_run(scene, **kw)[0]
    tag = "_".join(f"{k}-{v}" for k, v in sorted(kw.items())).replace(" ", "")
    path = Path(cache) / _code_fingerprint() / f"{name.replace(' ', '_')}__{tag}.h5"
    if path.exists():
        return ae.read_result(path)
    res = timed_run(scene, **kw)[0]
    path.parent.mkdir(parents=True, exist_ok=True)
    ae.write_result(res, path, overwrite=True)
    return res


def study(names, ladder, reference, store, sweeps=True, log=print, cache=None):
    scenes = _scenes()
    for name in names:
        scene = scenes[name]
        f = scene.motion.frequency
        t0 = time.perf_counter()
        ref = cached_run(scene, name, cache, **reference)
        log(f"{name}: reference {time.perf_counter() - t0:.1f} s, {ref.stats.steps} steps")
        lr_ref, _ = linear_errors(scene, None, None)
        for tol in ladder:
            if store.get(name, "ladder", tol) is None:
                res, wall, peak = timed_run(scene, memory=True, tolerance=tol)
                rec = dict(scene=name, kind="ladder", control=tol, wall=wall, peak_mb=peak, steps=res.stats.steps,
                           newton=res.stats.newton_iterations, regime=res.stats.regime,
                           **errors(res, ref, f))
                if isinstance(scene.wall, ae.RigidWall):
                    rec["closed_form_force"] = rigid_closed_form_error(res, scene)
                lr, lr_wall = linear_errors(scene, tol, lr_ref["G"])
                rec.update({f"lr_{k}": v for k, v in lr.items()}, lr_wall=lr_wall)
                if isinstance(scene.wall, ae.RigidWall):
                    m = scene.motion
                    exact = 6 * math.pi * scene.fluid.viscosity * scene.probe.radius**2 * 2 * math.pi * f / m.mean_gap
                    df = ae.linear_response(scene.probe, scene.fluid, scene.wall, [m.mean_gap], [f], tolerance=tol)
                    rec["closed_form_G_loss"] = abs(float(df.G_loss.iloc[0]) - exact) / exact
                store.put(rec)
                log(f"  tolerance {tol:g}: {wall:.2f} s, F {rec['force']:.1e}, w {rec['deflection']:.1e}, "
                    f"G' {rec['G_storage']:.1e}, G'' {rec['G_loss']:.1e}")
        if not sweeps or isinstance(scene.wall, ae.RigidWall):
            continue
        sweep_specs = ([("time", r, dict(rtol=r, resolution="fast", domain=1.0),
                         dict(rtol=1e-7, resolution="fast", domain=1.0)) for r in TIME_SWEEP]
                       + [("grid", g, dict(rtol=1e-5, resolution=g, domain=1.0),
                           dict(rtol=1e-5, resolution="accurate", domain=1.0)) for g in GRID_SWEEP]
                       + [("domain", d, dict(rtol=1e-5, resolution="fast", domain=d),
                           dict(rtol=1e-5, resolution="fast", domain=3.0)) for d in DOMAIN_SWEEP])
        baselines = {}
        for kind, control, kw, base_kw in sweep_specs:
            if store.get(name, kind, control) is not None:
                continue
            key = str(base_kw)
            if key not in baselines:
                baselines[key] = cached_run(scene, name, cache, **base_kw)
            res, wall, _ = timed_run(scene, **kw)
            rec = dict(scene=name, kind=kind, control=control, wall=wall, steps=res.stats.steps,
                       **errors(res, baselines[key], f))
            store.put(rec)
            log(f"  {kind} {control}: {wall:.2f} s, {res.stats.steps} steps, F {rec['force']:.1e}, "
                f"w {rec['deflection']:.1e}")


# -- report --------------------------------------------------------------------
def _fmt(x):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1e}"


def observed_order(xs, es):
    """Least-squares slope of log(error) against log(control)."""
    xs, es = np.asarray(xs, float), np.asarray(es, float)
    ok = es > 0
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(xs[ok]), np.log(es[ok]), 1)[0])


def ladder_rows(store, names, ladder):
    rows, verdicts = [], []
    for name in names:
        for tol in ladder:
            r = store.get(name, "ladder", tol)
            if r is None:
                continue
            worst = max(r["force"], r["deflection"], r["G_storage"], r["G_loss"], r["lr_G_storage"], r["lr_G_loss"],
                        r.get("closed_form_force", 0.0), r.get("closed_form_G_loss", 0.0))
            ok = worst <= tol
            verdicts.append(ok)
            rows.append([name, f"{tol:g}", f"{r['wall']:.2f}", f"{r['peak_mb']:.0f}", str(r["steps"]),
                         _fmt(r["force"]), _fmt(r["deflection"]), _fmt(r["G_storage"]), _fmt(r["G_loss"]),
                         _fmt(r["lr_G_storage"]), _fmt(r["lr_G_loss"]), f"{r['lr_wall'] * 1e3:.0f}",
                         "yes" if ok else "NO"])
    head = ["scene", "tolerance", "wall [s]", "heap [MB]", "steps", "err F", "err w(0)", "err G'", "err G''",
            "LR err G'", "LR err G''", "LR [ms]", "within"]
    return head, rows, verdicts


def summary_rows(store, names, ladder):
    """One row per tolerance: worst error over the scenes and the cost range."""
    from afm_ehd.solvers.accuracy import PRESETS

    preset_of = {v: k for k, v in PRESETS.items()}
    rows = []
    for tol in ladder:
        recs = [(n, store.get(n, "ladder", tol)) for n in names]
        recs = [(n, r) for n, r in recs if r is not None]
        if not recs:
            continue

        def worst(keys):
            n, r = max(recs, key=lambda nr: max(nr[1][k] for k in keys))
            return max(r[k] for k in keys), n

        td, td_scene = worst(("force", "deflection", "G_storage", "G_loss"))
        lr, lr_scene = worst(("lr_G_storage", "lr_G_loss"))
        walls = [r["wall"] for _, r in recs]
        rows.append([preset_of.get(tol, "-"), f"{tol:g}", f"{td:.1e} ({td_scene})", f"{lr:.1e} ({lr_scene})",
                     f"{min(walls):.2f}-{max(walls):.2f}", f"{sum(walls):.1f}",
                     f"{max(r['peak_mb'] for _, r in recs):.0f}", "yes" if max(td, lr) <= tol else "NO"])
    return ["preset", "tolerance", "worst simulate error (scene)", "worst linear_response error (scene)",
            "simulate wall [s]", "sum [s]", "max heap [MB]", "within"], rows


def sweep_rows(store, names):
    rows = []
    for kind, controls, label in (("time", TIME_SWEEP, "rtol"), ("grid", GRID_SWEEP, "grid"),
                                  ("domain", DOMAIN_SWEEP, "domain")):
        for name in names:
            recs = [store.get(name, kind, c) for c in controls]
            if any(r is None for r in recs):
                continue
            cells = [f"{c}: F {_fmt(r['force'])}, w {_fmt(r['deflection'])} ({r['wall']:.2f} s)"
                     for c, r in zip(controls, recs)]
            if kind == "time":
                order = observed_order([r["steps"] for r in recs[1:]],
                                       [max(r["force"], r["deflection"]) for r in recs[1:]])
                order_s = (f"error ~ steps^{order:.2f}; ~ rtol^{observed_order(controls[1:], [max(r['force'], r['deflection']) for r in recs[1:]]):.2f} "
                           "(rtol 1e-2 left out: there the 200 samples per cycle, not rtol, set the step)")
            elif kind == "domain":
                order_s = f"error ~ domain^{observed_order(controls, [max(r['force'], r['deflection']) for r in recs]):.2f}"
            else:
                order_s = "nodes per panel " + "/".join(str(ae_order(g)) for g in controls) + " (spectral)"
            rows.append([kind, name, "; ".join(cells), order_s])
    return ["control", "scene", "runs (error vs baseline, wall)", "observed"], rows


def ae_order(grid):
    from afm_ehd.scene.walls import RESOLUTIONS

    return RESOLUTIONS[grid]["order"]


def plot(store, names, ladder, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5))
    for name in names:
        recs = [store.get(name, "ladder", t) for t in ladder]
        recs = [r for r in recs if r is not None]
        if not recs:
            continue
        walls = [r["wall"] for r in recs]
        errs = [max(r["force"], r["deflection"], r["G_storage"], r["G_loss"], 1e-12) for r in recs]
        ax.loglog(walls, errs, "o-", label=name)
    for t in ladder:
        ax.axhline(t, color="0.8", lw=0.8, zorder=0)
    ax.set_xlabel("wall time [s] (incl. set-up; " + machine().split(",")[0] + ", 1 core)")
    ax.set_ylabel("largest relative error (force, w(0), G', G'')")
    ax.set_title("simulate(scene, tolerance=1e-2 ... 1e-5): error against cost")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(store, names, ladder, out_dir, reference=REFERENCE, note=""):
    out_dir = Path(out_dir)
    head, rows, verdicts = ladder_rows(store, names, ladder)
    shead, srows = sweep_rows(store, names)
    lines = ["# Convergence study: error against cost", "",
             "Regenerate with `python benchmarks/convergence.py` (full study; `--quick` for the CI version).",
             f"Machine: {machine()}. Wall times include grid and operator set-up; BLAS single-threaded; the "
             "times are indicative to about 30 % (this VM's speed drifts by up to 20 % over minutes, and other "
             "jobs may share it).", ""]
    if note:
        lines += [note, ""]
    lines += ["## Scenes", ""] + [f"- **{n}**: {SCENE_NOTES[n]}" for n in names] + [""]
    lines += ["## Tolerance ladder (`simulate(scene, tolerance=...)`; presets fast = 1e-2, default = 1e-3, "
              "accurate = 1e-5)", "",
              f"Errors against the over-resolved reference (rtol {reference['rtol']:g}, grid "
              f"`{reference['resolution']}`, domain {reference['domain']:g}); "
              "`LR` = `linear_response(..., tolerance=...)` at the scene's mean gap and frequency; "
              "*within* = every error is below the tolerance.", ""]
    sum_head, sum_rows = summary_rows(store, names, ladder)
    lines += ["### Summary per tolerance", ""] + _markdown(sum_head, sum_rows) + ["", "### Per scene", ""]
    lines += _markdown(head, rows)
    rigid = store.get("rigid", "ladder", ladder[0]) if "rigid" in names else None
    if rigid is not None:
        cf = ", ".join(f"{t:g}: {_fmt(store.get('rigid', 'ladder', t).get('closed_form_force'))}" for t in ladder
                       if store.get("rigid", "ladder", t))
        cg = ", ".join(f"{t:g}: {_fmt(store.get('rigid', 'ladder', t).get('closed_form_G_loss'))}" for t in ladder
                       if store.get("rigid", "ladder", t))
        lines += ["", f"Rigid wall against the closed form F = -6 pi mu R^2 Z'/Z: {cf}; linear_response G'' "
                      f"against 6 pi mu R^2 omega / D: {cg}."]
    lines += ["", "Runs whose grid is the reference's own (tolerance 1e-5 uses the `default` grid) do not see "
              "their grid error in this table; the grid sweep below bounds it (`default` against `accurate`).",
              "", "## One control at a time: observed convergence", "",
              "time: rtol swept on the `fast` grid against rtol 1e-7 on that grid; "
              "grid: presets at rtol 1e-5 against the `accurate` grid at rtol 1e-5; "
              "domain: outer radius factor on the `fast` grid at rtol 1e-5 against domain 3 (so the "
              "order fitted over 0.5-2 slightly overstates the true one).", ""]
    lines += _markdown(shead, srows)
    lines += ["", "![error against wall time](convergence.png)", ""]
    (out_dir / "convergence.md").write_text("\n".join(lines) + "\n")
    plot(store, names, ladder, out_dir / "convergence.png")
    return verdicts


def _markdown(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="CI-size study (2 scenes, 3 tolerances)")
    ap.add_argument("--out", default=None, help="output directory (default docs/, or a temp dir with --quick)")
    ap.add_argument("--resume", action="store_true", help="skip runs already in the JSON file")
    ap.add_argument("--report-only", action="store_true", help="rewrite the report from the JSON file, no runs")
    ap.add_argument("--scenes", nargs="*", default=None, help="subset of scene names")
    ap.add_argument("--cache", default=None, help="directory for baseline runs (HDF5), default "
                    "benchmarks/.cache for the full study, none with --quick")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", ae.ModelValidityWarning)
    if args.quick:
        import tempfile

        out = Path(args.out or tempfile.mkdtemp(prefix="afm_ehd_convergence_"))
        names, ladder, reference, sweeps = list(QUICK_SCENES), QUICK_LADDER, QUICK_REFERENCE, False
    else:
        out = Path(args.out or ROOT / "docs")
        names, ladder, reference, sweeps = list(args.scenes or _scenes()), LADDER, REFERENCE, True
        args.cache = args.cache or ROOT / "benchmarks" / ".cache"
    out.mkdir(parents=True, exist_ok=True)
    store = Store(out / "convergence.json", args.resume or args.report_only)
    from afm_ehd.solvers._setup import serial_blas

    if args.report_only:
        names = [n for n in names if any(k[0] == n for k in store.records)]
    else:
      with serial_blas():
        study(names, ladder, reference, store, sweeps=sweeps, log=lambda s: print(s, flush=True), cache=args.cache)
    verdicts = report(store, names, ladder, out, reference)
    print(f"wrote {out / 'convergence.md'} and {out / 'convergence.png'}; "
          f"{sum(verdicts)}/{len(verdicts)} runs within their tolerance")
    return store, verdicts


if __name__ == "__main__":
    main()
