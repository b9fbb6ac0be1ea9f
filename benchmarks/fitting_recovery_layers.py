"""Recovery study of E and nu on bonded layers of known thickness: thin to thick, compressible to not.

Run:  nice python benchmarks/fitting_recovery_layers.py [--trials 100] [--ratios 0.1,1,10] [--nus 0.3,0.4,0.5]
                                                        [--workers 2] [--out docs] [--fresh] [--refit] [--docs-only]

The hard case of issue 24 on a grid: a bonded layer whose thickness L is
known, L / D_c = 0.1 .. 10 with D_c the weak-coupling distance of the
half-space of the same E and nu at 300 Hz (the middle frequency; 69 nm at
nu = 0.4, see :func:`coupling_length`), nu = 0.3 .. 0.5; R = 10 um,
mu = 0.1 Pa s, E = 1 MPa, a 75-row G* table (25 gaps 5..50 nm x 30, 300,
3000 Hz) from ``linear_response`` (default preset) with Gaussian noise of
1 % of |G*| on G' and G''. E and nu are free (start 0.7 E, nu - 0.05), the
viscosity, L and the offset (0) known; ``fit`` with the identifiability
analysis, from the fixed start (the study measures error bars, not guesses).

Scored per cell: how many trials raised IdentifiabilityWarning; over the
trials without it, the coverage of E and nu (truth within 2 reported SE; 1 SE
in brackets) and the pull SD; the misses without a warning (E or nu beyond
2 SE, or a failed fit); over the warned trials, the coverage of the
combination the warning names (M for a thin compressible layer, G for a thin
incompressible one); and the coverage of E and nu over all trials. The
target: coverage 90-98 % in every cell, or the warning where E and nu are
not determined.

Trials are stored one JSON line each in ``<out>/fitting_recovery_layers_trials.jsonl``
as they end (a killed run loses only the trials in flight; ``--fresh``
starts over); the summary goes to ``<out>/fitting_recovery_layers.json`` and into
``<out>/fitting_recovery_layers.md`` between its table markers (the text around them is kept).
``--limit`` rescores the stored trials with another limit of the profile check (no refits).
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
from afm_ehd.analysis.fitting.parameters import COMBINATIONS, PARAMETERS  # noqa: E402
from afm_ehd.analysis.fitting.profile_check import PROFILE_MIN_RATIO  # noqa: E402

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
                   nfev=res.nfev, redchi=res.redchi, jacobian=res.jacobian,
                   # what the local analysis found undetermined, and the profile check of nu (see
                   # afm_ehd.analysis.fitting.profile_check), so a cell can be rescored at another limit
                   local_undetermined=[n for n in ident.undetermined if n not in ident.unreliable]
                   if ident is not None else [],
                   errorbars=bool(res.result.errorbars),
                   on_bound=dict(ident.on_bound) if ident is not None else {},
                   profile=ident.profile if ident is not None else None)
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


def warned_at(row, limit):
    """Whether the fit warned, with the profile check of nu flagging below ``limit`` (rescoring without refits:
    the estimates do not depend on it)."""
    if row.get("local_undetermined") is None:  # a row from before the profile check: as recorded
        return bool(row.get("warned"))
    prof = row.get("profile")
    return (bool(row["local_undetermined"]) or not row.get("errorbars", True)
            or (prof is not None and prof["ratio"] < limit))


def determined_of(row):
    """The combination a warned fit names as determined: as the fit recorded it (``determined``), else by the
    identifiability analysis's rule from the stored combinations: the one of smallest relative error, if that is
    within E's resolution (0.5). (The rule alone would name one for a fit that ended on a bound of nu, where the
    analysis names none.)"""
    if "determined" in row:
        return row["determined"]
    combos = {k: v for k, v in (row.get("combinations") or {}).items() if v[0] and math.isfinite(v[1])}
    if not combos:
        return None
    best = min(combos, key=lambda k: combos[k][1] / abs(combos[k][0]))
    return best if combos[best][1] <= PARAMETERS["E"].resolution * abs(combos[best][0]) else None


def _stats(rows, q, truth):
    est = np.array([r["E" if q == "E" else "nu_fit"] if "error" not in r else math.nan for r in rows], float)
    se = np.array([(r.get("se_" + q) if r.get("se_" + q) is not None else math.nan) for r in rows], float)
    pull = (est - truth) / se
    fin = np.isfinite(pull)
    return {"n": len(rows), "cov2": _cov(est, se, truth, 2) if rows else math.nan,
            "cov1": _cov(est, se, truth, 1) if rows else math.nan,
            "pull_sd": float(np.std(pull[fin])) if fin.sum() > 2 else math.nan,
            "se_rel": float(np.nanmedian(se) / abs(truth)) if fin.any() else math.nan,
            "miss": [bool(not (np.isfinite(p) and abs(p) <= 2)) for p in pull]}


def summarise(rows, ratios, nus, trials, limit=PROFILE_MIN_RATIO):
    """Per cell: coverage of E and nu over all trials and over those without an IdentifiabilityWarning,
    the misses no warning flagged, and the coverage of the named combination over the warned trials."""
    table = []
    for ratio in ratios:
        for nu in nus:
            cell = cell_key(ratio, nu)
            rs = [rows[(cell, s)] for s in range(trials) if (cell, s) in rows]
            if not rs:
                continue
            good = [r for r in rs if "error" not in r]
            warned = [r for r in good if warned_at(r, limit)]
            quiet = [r for r in rs if r not in warned]  # failed fits count here: a failure is a miss
            out = {"cell": cell, "ratio": ratio, "nu": nu, "L": rs[0]["L"], "trials": len(rs),
                   "failed": len(rs) - len(good), "warned": len(warned),
                   "cpu_per_fit": float(np.mean([r["cpu"] for r in rs])),
                   "nfev": float(np.mean([r["nfev"] for r in good])) if good else math.nan,
                   "profile_checked": sum(r.get("profile") is not None for r in good)}
            for q, truth in (("E", E0), ("nu", nu)):
                out[q + "_all"] = _stats(rs, q, truth)
                out[q + "_quiet"] = _stats(quiet, q, truth)
            out["silent_misses"] = int(sum(a or b for a, b in zip(out["E_quiet"]["miss"], out["nu_quiet"]["miss"])))
            for k in ("E_all", "nu_all", "E_quiet", "nu_quiet"):
                out[k].pop("miss")
            named = [(r, determined_of(r)) for r in warned]
            named = [(r, d) for r, d in named if d]
            if warned:
                hit1 = hit2 = 0
                for r, d in named:
                    v, se = r["combinations"][d]
                    dev = abs(v - COMBINATIONS[d][0](E0, nu))  # inf where the truth is (M at nu = 0.5): a miss
                    hit1, hit2 = hit1 + (dev <= se), hit2 + (dev <= 2 * se)
                names = sorted({d for _, d in named}, key=lambda d: -[x for _, x in named].count(d))
                out["combination"] = {"names": names, "n_named": len(named), "n": len(warned),
                                      "cov2": hit2 / len(named) if named else math.nan,
                                      "cov1": hit1 / len(named) if named else math.nan}
            table.append(out)
    return table


def _pct(st):
    return "-" if not st["n"] else f"{st['cov2']:.0%} ({st['cov1']:.0%})"


def markdown(table, meta):
    lines = [f"Machine: {meta['machine']}. {meta['note']} Profile check of nu flagging below rise / t^2 = "
             f"{meta.get('limit', PROFILE_MIN_RATIO):g}.",
             "",
             "| L / D_c | L [nm] | nu | trials | IdentifiabilityWarning | E: cov 2 SE (1 SE), unwarned "
             "| nu: cov 2 SE (1 SE), unwarned | E pull SD, unwarned | nu pull SD, unwarned | misses without warning "
             "| warned: combination, cov 2 SE (1 SE) | E: cov, all trials | nu: cov, all trials | E SE (rel) "
             "| nu SE | failed | evaluations | CPU s / fit |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in table:
        comb = c.get("combination")
        comb_txt = "-" if not comb else (
            f"none named ({comb['n']})" if not comb["n_named"] else
            f"{'/'.join(comb['names'])} named in {comb['n_named']}/{comb['n']}: {comb['cov2']:.0%} ({comb['cov1']:.0%})")
        eq, nq, ea, na = c["E_quiet"], c["nu_quiet"], c["E_all"], c["nu_all"]
        lines.append(f"| {c['ratio']:g} | {c['L'] * 1e9:.3g} | {c['nu']:g} | {c['trials']} | "
                     f"{c['warned']}/{c['trials']} | {_pct(eq)} | {_pct(nq)} | {eq['pull_sd']:.2f} | "
                     f"{nq['pull_sd']:.2f} | {c['silent_misses']}/{c['trials'] - c['warned']} | {comb_txt} | "
                     f"{_pct(ea)} | {_pct(na)} | {ea['se_rel']:.2g} | {na['se_rel'] * c['nu']:.2g} | {c['failed']} | "
                     f"{c['nfev']:.0f} | {c['cpu_per_fit']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--ratios", default="0.1,1,10")
    ap.add_argument("--nus", default="0.3,0.4,0.5")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs"))
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--refit", action="store_true",
                    help="drop the stored trials of the cells asked for (--ratios x --nus) and fit them again")
    ap.add_argument("--docs-only", action="store_true")
    ap.add_argument("--note", default="")
    ap.add_argument("--limit", type=float, default=PROFILE_MIN_RATIO,
                    help="rescore with the profile check flagging below this rise / t^2 (no refits)")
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
    if a.refit:
        cells = {cell_key(r, n) for r in ratios for n in nus}
        rows = {k: v for k, v in rows.items() if k[0] not in cells}
        with open(path, "w") as fh:  # the other cells' trials stay as they were
            for row in rows.values():
                fh.write(json.dumps(row) + "\n")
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
    table = summarise(rows, ratios, nus, a.trials, a.limit)
    meta = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
                       f"when the summary was written", "note": a.note, "limit": a.limit}
    with open(os.path.join(a.out, "fitting_recovery_layers.json"), "w") as fh:
        json.dump({"meta": meta, "cells": table}, fh, indent=1)
    md = markdown(table, meta)
    write_page(os.path.join(a.out, "fitting_recovery_layers.md"), md)
    print(md)


BEGIN, END = "<!-- table: benchmarks/fitting_recovery_layers.py -->", "<!-- end of table -->"


def write_page(path, md):
    """Write the table into the page between its markers, keeping the text around them (a new page gets a
    title and the markers only)."""
    text = (open(path).read() if os.path.exists(path)
            else f"# Recovery of E and nu on bonded layers\n\n{BEGIN}\n{END}\n")
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{path} lacks the markers {BEGIN!r} ... {END!r} the table goes between")
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    with open(path, "w") as fh:
        fh.write(f"{head}{BEGIN}\n{md}{END}{tail}")


if __name__ == "__main__":
    main()
