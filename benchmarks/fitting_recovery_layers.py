"""Recovery study of E and nu on bonded layers of known thickness: thin to thick, compressible to not.

Run:  nice python benchmarks/fitting_recovery_layers.py [--trials 100] [--ratios 0.1,1,10] [--nus 0.3,0.4,0.5]
                                                        [--workers 2] [--out docs] [--fresh] [--docs-only]

The hard case of issue 24 on a grid: a bonded layer whose thickness L is
known, L / D_c = 0.1 .. 10 with D_c the weak-coupling distance of the
half-space of the same E and nu at 300 Hz (the middle frequency; 69 nm at
nu = 0.4, see :func:`coupling_length`), nu = 0.3 .. 0.5; R = 10 um,
mu = 0.1 Pa s, E = 1 MPa, a 75-row G* table (25 gaps 5..50 nm x 30, 300,
3000 Hz) from ``linear_response`` (default preset) with Gaussian noise of
1 % of |G*| on G' and G''. E and nu are free (start 0.7 E, nu - 0.05), the
viscosity, L and the offset (0) known; ``fit`` with the identifiability
analysis, from the fixed start (the study measures error bars, not guesses).

Scored per cell: coverage of E and nu (truth within 2 reported SE; 1 SE in
brackets), pull SD, scatter / mean SE, how many trials raised
IdentifiabilityWarning, and, where the data cannot separate E and nu, the
coverage of the combination the analysis names as determined (M for a thin
compressible layer, G for a thin incompressible one). The target: coverage
90-98 % in every cell, or the warning where E and nu are not determined.

Trials are stored one JSON line each in ``<out>/fitting_recovery_layers_trials.jsonl``
as they end (a killed run loses only the trials in flight; ``--fresh``
starts over); the summary goes to ``<out>/fitting_recovery_layers.json`` and ``.md``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import afm_ehd as ae  # noqa: E402
from afm_ehd.solvers.linear_response import weak_coupling_distance  # noqa: E402
from afm_ehd.analysis.fitting import GStarData, GStarModel, IdentifiabilityWarning, fit, guess_parameters  # noqa: E402
from afm_ehd.analysis.fitting.parameters import COMBINATIONS  # noqa: E402

R, MU, E0, NOISE, F_MID = 10e-6, 0.1, 1e6, 0.01, 300.0
GAPS = np.geomspace(5e-9, 50e-9, 25)
FREQS = np.array([30.0, 300.0, 3000.0])
TRIALS_FILE = "fitting_recovery_layers_trials.jsonl"


def coupling_length(E, nu):
    """D_c [m]: weak-coupling distance of the half-space (E, nu) at 300 Hz (G'_1 = G''_rigid)."""
    return weak_coupling_distance(ae.Sphere(R), ae.Fluid(MU), ae.ElasticHalfSpace(E, nu), F_MID)


def cell_key(ratio, nu):
    return f"L/Dc={ratio:g} nu={nu:g}"


_CLEAN = {}


def clean(ratio, nu):
    key = (ratio, nu)
    if key not in _CLEAN:
        L = ratio * coupling_length(E0, nu)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            df = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), ae.ElasticLayer(E0, nu, L), GAPS, FREQS)
        _CLEAN[key] = (L, df)
    return _CLEAN[key]


def noisy(ratio, nu, seed):
    L, df = clean(ratio, nu)
    rng = np.random.default_rng([int(round(ratio * 1000)), int(round(nu * 1000)), seed])
    mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
    err = NOISE * mag
    return L, GStarData(df.gap.to_numpy(), df.frequency.to_numpy(),
                        df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                        df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)


_MODELS = {}


def model_for(ratio, nu, data):
    """One G* model per cell and process, its grids shared by the cell's trials (same table layout, same start:
    the grids one fit builds once, ~1.2 s of CPU a fit on this machine, are not rebuilt per trial)."""
    if (ratio, nu) not in _MODELS:
        model = GStarModel(R, "layer")
        _MODELS[(ratio, nu)] = (model, model._plan(data))
    model, plan = _MODELS[(ratio, nu)]
    model._plans[data] = plan
    return model


def run_trial(task):
    ratio, nu, seed = task
    warnings.simplefilter("ignore")
    L, data = noisy(ratio, nu, seed)
    model = model_for(ratio, nu, data)
    c0 = time.process_time()
    row = {"cell": cell_key(ratio, nu), "ratio": ratio, "nu": nu, "seed": seed, "L": L}
    try:
        params = guess_parameters(data, model=model, vary=("E", "nu"),
                                  values={"viscosity": MU, "L": L, "offset": 0.0, "E": 0.7 * E0})
        params["nu"].value = nu - 0.05
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = fit(data, params, model=model)
        ident = res.identifiability
        row.update(E=res.values["E"], nu_fit=res.values["nu"], se_E=res.stderr["E"], se_nu=res.stderr["nu"],
                   warned=any(issubclass(w.category, IdentifiabilityWarning) for w in caught),
                   determined=ident.determined if ident is not None else None,
                   combinations={k: list(v) for k, v in (ident.combinations if ident is not None else {}).items()},
                   nfev=res.nfev, redchi=res.redchi, jacobian=res.jacobian)
    except Exception as exc:  # a failed fit is a result: stored and counted as a miss
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["cpu"] = time.process_time() - c0
    return row


def load(out):
    rows = {}
    path = os.path.join(out, TRIALS_FILE)
    if os.path.exists(path):
        with open(path) as fh:
            for line in fh:
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:
                    continue
                rows[(r["cell"], r["seed"])] = r
    return rows


def _cov(est, se, truth, k):
    ok = np.isfinite(est) & np.isfinite(se)
    return float(np.mean(np.where(ok, np.abs(est - truth) <= k * np.where(ok, se, 0.0), False)))


def summarise(rows, ratios, nus, trials):
    table = []
    for ratio in ratios:
        for nu in nus:
            cell = cell_key(ratio, nu)
            rs = [rows[(cell, s)] for s in range(trials) if (cell, s) in rows]
            if not rs:
                continue
            good = [r for r in rs if "error" not in r]
            out = {"cell": cell, "ratio": ratio, "nu": nu, "L": rs[0]["L"], "trials": len(rs),
                   "failed": len(rs) - len(good), "warned": sum(bool(r.get("warned")) for r in good),
                   "cpu_per_fit": float(np.mean([r["cpu"] for r in rs])),
                   "nfev": float(np.mean([r["nfev"] for r in good])) if good else math.nan}
            for q, truth in (("E", E0), ("nu", nu)):
                est = np.array([r["E" if q == "E" else "nu_fit"] for r in good] + [math.nan] * out["failed"], float)
                se = np.array([(r["se_" + q] if r["se_" + q] is not None else math.nan) for r in good]
                              + [math.nan] * out["failed"], float)
                pull = (est - truth) / se
                fin = np.isfinite(pull)
                out[q + "_stats"] = {"cov2": _cov(est, se, truth, 2), "cov1": _cov(est, se, truth, 1),
                          "pull_sd": float(np.std(pull[fin])) if fin.sum() > 2 else math.nan,
                          "scatter_over_se": float(np.nanstd(est) / np.nanmean(se)) if fin.any() else math.nan,
                          "se_rel": float(np.nanmedian(se) / abs(truth))}
            dets = [r["determined"] for r in good if r.get("determined")]
            if dets:
                name = max(set(dets), key=dets.count)
                truth = COMBINATIONS[name][0](E0, nu)
                vals = [r["combinations"].get(name, [math.nan, math.nan]) for r in good]
                est = np.array([v[0] for v in vals], float)
                se = np.array([v[1] for v in vals], float)
                out["combination"] = {"name": name, "cov2": _cov(est, se, truth, 2), "cov1": _cov(est, se, truth, 1),
                                      "n_determined": len(dets)}
            table.append(out)
    return table


def markdown(table, meta):
    lines = [f"Machine: {meta['machine']}; {meta['note']}",
             "",
             "| L / D_c | L [nm] | nu | trials | E: cov 2 SE (1 SE) | E pull SD | E SE (rel) | nu: cov 2 SE (1 SE) "
             "| nu pull SD | nu SE | IdentifiabilityWarning | determined combination: cov 2 SE (1 SE) | failed "
             "| evaluations | CPU s / fit |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in table:
        comb = c.get("combination")
        e, n = c["E_stats"], c["nu_stats"]
        comb_txt = (f"{comb['name']} ({comb['n_determined']} trials): {comb['cov2']:.0%} ({comb['cov1']:.0%})"
                    if comb else "-")
        lines.append(f"| {c['ratio']:g} | {c['L'] * 1e9:.3g} | {c['nu']:g} | {c['trials']} | "
                     f"{e['cov2']:.0%} ({e['cov1']:.0%}) | {e['pull_sd']:.2f} | {e['se_rel']:.2g} | "
                     f"{n['cov2']:.0%} ({n['cov1']:.0%}) | {n['pull_sd']:.2f} | {n['se_rel'] * c['nu']:.2g} | "
                     f"{c['warned']}/{c['trials']} | "
                     f"{comb_txt} | {c['failed']} | {c['nfev']:.0f} | {c['cpu_per_fit']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--ratios", default="0.1,1,10")
    ap.add_argument("--nus", default="0.3,0.4,0.5")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs"))
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--docs-only", action="store_true")
    ap.add_argument("--note", default="")
    a = ap.parse_args(argv)
    if a.trials < 1 or a.workers < 1:
        raise SystemExit(f"--trials and --workers must be >= 1, got {a.trials}, {a.workers}")
    ratios = [float(x) for x in a.ratios.split(",")]
    nus = [float(x) for x in a.nus.split(",")]
    bad = [x for x in nus if not 0.0 < x <= 0.5] + [x for x in ratios if not x > 0]
    if bad:
        raise SystemExit(f"--nus must lie in (0, 0.5] and --ratios be > 0, got {bad}")
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, TRIALS_FILE)
    if a.fresh and os.path.exists(path):
        os.remove(path)
    rows = load(a.out)
    tasks = [(r, n, s) for s in range(a.trials) for r in ratios for n in nus if (cell_key(r, n), s) not in rows]
    if tasks and not a.docs_only:
        t0 = time.perf_counter()
        with open(path, "a") as fh:
            if a.workers == 1:
                it = map(run_trial, tasks)
                pool = None
            else:
                import multiprocessing as mp
                pool = mp.get_context("fork").Pool(a.workers)
                it = pool.imap_unordered(run_trial, tasks)
            for i, row in enumerate(it, 1):
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                rows[(row["cell"], row["seed"])] = row
                if i % 20 == 0:
                    print(f"{i}/{len(tasks)} trials, {time.perf_counter() - t0:.0f} s", flush=True)
            if pool is not None:
                pool.close()
                pool.join()
    table = summarise(rows, ratios, nus, a.trials)
    meta = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
                       f"when the summary was written", "note": a.note}
    with open(os.path.join(a.out, "fitting_recovery_layers.json"), "w") as fh:
        json.dump({"meta": meta, "cells": table}, fh, indent=1)
    md = markdown(table, meta)
    with open(os.path.join(a.out, "fitting_recovery_layers.md"), "w") as fh:
        fh.write(md)
    print(md)


if __name__ == "__main__":
    main()
