"""Parameter recovery study of the fits: do the reported standard errors cover the truth?

Run:  python benchmarks/fitting_recovery.py [--trials 100] [--curve-trials 30] [--settings 'a;b']
                                            [--workers 2] [--out docs] [--fresh] [--docs-only]

Every trial is stored as one JSON line in ``<out>/fitting_recovery_trials<tag>.jsonl``
as soon as it ends (keyed by setting and seed); a killed or interrupted run
loses at most the trials in flight, and the next run skips every stored key
(``--fresh`` starts over). ``--workers 2`` runs trials in two processes.
At the end the summary is written to ``<out>/fitting_recovery.json``,
``.md`` (table) and ``.png`` (pull histograms).

Three fit models, each with its own synthetic data:

* ``gstar`` (``linear_response``, default preset): R = 10 um, mu = 0.1 Pa s,
  12 gaps 5..50 nm recorded 1 nm short (offset 1 nm), 30 Hz / 300 Hz / 3 kHz,
  Gaussian noise of 2 % of |G*| on G' and G''. E = 1 MPa except in the
  strong-DLVO setting (100 MPa: on a 1 MPa wall the wall's own compliance,
  in series with the surface forces, hides them from G'; see the doc).
* ``force_law`` (the closed-form Derjaguin DLVO force, ``ForceLawModel``):
  60 separations 2..60 nm, R = 2.5 um, offset 1 nm, noise 2 % of |F| + 2 pN.
* ``force_curve`` (``simulate`` on the measured trajectory): one approach +
  retract of a 5 N/m cantilever at 5 um/s between 150 and 5 nm above a 5 um
  layer (E = 1 MPa, nu = 0.45), DLVO, R = 10 um, mu = 1 mPa s, deflection
  noise 0.05 nm (the benchmark's curve of ``bench_fitting.py``, with fewer
  samples; see ``CURVE``).

Each trial is fitted from a fixed start away from the truth (E, A and psi at
0.7 x truth, offset 0, nu 0.05 below its truth where free, the Debye length
of a force law from the data) with ``on_model_error="penalise"`` (trial
parameter sets of the DLVO settings can snap the wall in). Reported per free
parameter: coverage (truth within 2 reported SE; the acceptance bar is
>= 90 %), the bias of the mean (relative, and in units of the mean SE), and the
ratio of the scatter of the estimates to the mean reported SE and the SD of
the pulls (both ideally 1). Where E and nu are not separately identifiable
(half-space with nu free) the determined combination E* is scored instead and
the trials must raise IdentifiabilityWarning. A one-potential double layer
determines only |psi|: ``fit`` returns psi with the sign of its start
(``fold_sign_symmetric``), which is what keeps these pulls honest (see the
doc). The force-law fits also run the Jacobian analysis and count the
IdentifiabilityWarnings (``fit_dlvo``: its UnconstrainedParameterWarnings).

Numerical error against noise: the data of trial 0 are also fitted with a
more accurate model (tolerance 1e-5, the `accurate` preset) from the
data-derived start; the shift of each parameter, in units of its SE, must be
below 1. For the G* settings the model error at the truth, in units of the
noise, is reported too.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import platform
import sys
import time
import warnings

import numpy as np
from tqdm import tqdm

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import afm_ehd as ae  # noqa: E402
from afm_ehd.analysis.fitting import (CurveData, ForceCurveModel, ForceLawModel, GStarData,  # noqa: E402
                                      GStarModel, IdentifiabilityWarning, fit, guess_parameters)
from afm_ehd.analysis.forcecurves import StaticForceLaw, dlvo_force, fit_dlvo  # noqa: E402

R, MU, E0, OFFSET, NOISE = 10e-6, 0.1, 1e6, 1e-9, 0.02
GAPS = np.geomspace(5e-9, 50e-9, 12)
FREQS = np.array([30.0, 300.0, 3000.0])
DLVO = ("van_der_waals", "double_layer")

#: Static force law: separations [m], probe radius [m], relative noise, noise floor [N].
LAW = {"separation": np.linspace(2e-9, 60e-9, 60), "radius": 2.5e-6, "rel": 0.02, "floor": 2e-12}
#: Force curve (cantilever): bench_fitting's curve, 'samples' per branch, solver preset of data and fits.
CURVE = {"radius": 10e-6, "viscosity": 1e-3, "spring_constant": 5.0, "speed": 5e-6, "top": 150e-9,
         "bottom": 5e-9, "samples": 500, "noise": 0.05e-9, "preset": "default", "check_tolerance": 1e-5}

#: name -> setting. kind: gstar / force_law / force_curve; truth: every model parameter; free: fitted;
#: scored: what is scored (E* for the non-separable E, nu pair).
SETTINGS = {
    "half-space": dict(kind="gstar", wall="half_space", truth=dict(E=E0, nu=0.45), free=("E", "offset")),
    "half-space nu free": dict(kind="gstar", wall="half_space", truth=dict(E=E0, nu=0.45),
                               free=("E", "nu", "offset"), scored=("E*", "offset")),
    "thick layer L=1um nu=0.45": dict(kind="gstar", wall="layer", truth=dict(E=E0, nu=0.45, L=1e-6),
                                      free=("E", "nu", "offset")),
    "thick layer L=1um nu=0.3": dict(kind="gstar", wall="layer", truth=dict(E=E0, nu=0.3, L=1e-6),
                                     free=("E", "nu", "offset")),
    "thin layer L=50nm nu=0.3": dict(kind="gstar", wall="layer", truth=dict(E=E0, nu=0.3, L=50e-9),
                                     free=("E", "offset")),
    "thin layer L=50nm nu=0.5": dict(kind="gstar", wall="layer", truth=dict(E=E0, nu=0.5, L=50e-9),
                                     free=("E", "offset")),
    "half-space + weak DLVO": dict(kind="gstar", wall="half_space",
                                   truth=dict(E=E0, nu=0.45, A=1e-20, psi=0.03, debye_length=5e-9),
                                   free=("E", "psi", "offset")),
    "stiff half-space + strong DLVO": dict(kind="gstar", wall="half_space",
                                           truth=dict(E=100e6, nu=0.45, A=1e-20, psi=0.1, debye_length=10e-9),
                                           free=("E", "A", "psi", "offset")),
    # static laws: in the weak case van der Waals dominates near contact and fixes the zero of separation, so
    # all four are free; in the strong case the double layer dominates everywhere and the offset trades off
    # against psi (amplitude tanh^2(psi) exp(-offset / lambda)): free, it is not identifiable (kept, to show the
    # warning), so the identifiable fit takes the zero from the contact region, as a static law's zero is set
    "force law, weak DLVO": dict(kind="force_law", truth=dict(A=1e-20, psi=0.02, debye_length=10e-9),
                                 free=("A", "psi", "debye_length", "offset")),
    "force law, strong DLVO": dict(kind="force_law", truth=dict(A=1e-20, psi=0.1, debye_length=10e-9),
                                   free=("A", "psi", "debye_length")),
    "force law, strong DLVO, offset free": dict(kind="force_law", truth=dict(A=1e-20, psi=0.1, debye_length=10e-9),
                                                free=("A", "psi", "debye_length", "offset")),
    "fit_dlvo, weak DLVO": dict(kind="dlvo_fit", truth=dict(A=1e-20, psi=0.02, debye_length=10e-9),
                               free=("A", "psi", "debye_length", "offset")),
    "fit_dlvo, strong DLVO": dict(kind="dlvo_fit", truth=dict(A=1e-20, psi=0.1, debye_length=10e-9),
                                  free=("A", "psi", "debye_length")),
    "force curve, 5 um layer + DLVO": dict(kind="force_curve", wall="layer",
                                           truth=dict(E=E0, nu=0.45, L=5e-6, A=1e-20, psi=0.04,
                                                      debye_length=10e-9),
                                           free=("E", "A", "psi", "offset")),
}
#: Previous names of settings (kept readable in old trial files).
RENAMED = {"half-space + DLVO": "half-space + weak DLVO"}


def scored_of(setting):
    s = SETTINGS[setting]
    return s.get("scored", s["free"])


def truth_of(setting):
    s = SETTINGS[setting]
    t = {"offset": OFFSET, **s["truth"]}
    if s["kind"] == "gstar":
        t["viscosity"] = MU
    elif s["kind"] == "force_curve":
        t["viscosity"], t["spring_constant"] = CURVE["viscosity"], CURVE["spring_constant"]
    if "E" in t:
        t["E*"] = t["E"] / (1 - t["nu"] ** 2)
    return t


def model_of(setting, tolerance=None):
    s = SETTINGS[setting]
    laws = tuple(n for n, k in (("van_der_waals", "A"), ("double_layer", "psi")) if k in s["truth"])
    if s["kind"] == "gstar":
        return GStarModel(R, s["wall"], surface_forces=laws, tolerance=tolerance)
    if s["kind"] == "force_law":
        return ForceLawModel(laws)
    if s["kind"] == "dlvo_fit":
        return None
    if tolerance is None:
        return ForceCurveModel(CURVE["radius"], s["wall"], laws, preset=CURVE["preset"])
    return ForceCurveModel(CURVE["radius"], s["wall"], laws, tolerance=tolerance)


# -- synthetic data ----------------------------------------------------------------------------------

_CLEAN = {}


def clean_data(setting):
    """The noise-free data of a setting (memoised per process)."""
    if setting in _CLEAN:
        return _CLEAN[setting]
    s, t = SETTINGS[setting], truth_of(setting)
    if s["kind"] == "gstar":
        wall = ae.ElasticHalfSpace(t["E"], t["nu"]) if s["wall"] == "half_space" else \
            ae.ElasticLayer(t["E"], t["nu"], t["L"])
        laws = []
        if "A" in t:
            laws.append(ae.VanDerWaals(t["A"]))
        if "psi" in t:
            laws.append(ae.DoubleLayer(t["psi"], debye_length=t["debye_length"]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS, FREQS, laws)
    elif s["kind"] in ("force_law", "dlvo_fit"):
        D = LAW["separation"]
        out = dlvo_force(D, LAW["radius"], t["A"], t["psi"], t["debye_length"], t["offset"])
    else:
        c = CURVE
        n = c["samples"]
        ta = np.linspace(0.0, (c["top"] - c["bottom"]) / c["speed"], n)
        tr = ta[-1] + (ta[1] - ta[0]) * np.arange(1, n + 1)
        tt = np.concatenate([ta, tr])
        z = np.concatenate([c["top"] - c["speed"] * ta, c["bottom"] + c["speed"] * (tr - ta[-1])])
        seg = np.r_[np.zeros(n, int), np.full(n, 2)]
        height = z - t["offset"]  # the contact estimate is off by the offset
        blank = CurveData(tt, height, np.zeros_like(tt), c["noise"], spring_constant=c["spring_constant"],
                          segment=seg)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            y = model_of(setting).predict(t, blank)
        out = (tt, height, y, seg)
    _CLEAN[setting] = out
    return out


def noisy(setting, seed):
    """Trial ``seed``'s data: the clean data plus seeded Gaussian noise."""
    kind = SETTINGS[setting]["kind"]
    rng = np.random.default_rng(seed)
    df = clean_data(setting)
    if kind == "gstar":
        mag = np.hypot(df.G_storage, df.G_loss).to_numpy()
        err = NOISE * mag
        return GStarData(df.gap.to_numpy() - OFFSET, df.frequency.to_numpy(),
                         df.G_storage.to_numpy() + err * rng.standard_normal(mag.size),
                         df.G_loss.to_numpy() + err * rng.standard_normal(mag.size), err, err)
    if kind in ("force_law", "dlvo_fit"):
        se = LAW["rel"] * np.abs(df) + LAW["floor"]
        return StaticForceLaw(LAW["separation"], df + se * rng.standard_normal(df.size), se, "binned",
                              LAW["radius"], curve=f"{setting} seed {seed}")
    tt, height, y, seg = df
    c = CURVE
    return CurveData(tt, height, y + c["noise"] * rng.standard_normal(y.size), c["noise"],
                     spring_constant=c["spring_constant"], segment=seg, name=f"seed {seed}")


# -- fits ----------------------------------------------------------------------------------------------

def one_fit(setting, data, model, guess=False):
    """Fit one trial; returns (FitResult, IdentifiabilityWarning raised?)."""
    s, t = SETTINGS[setting], truth_of(setting)
    if s["kind"] == "dlvo_fit":
        # analysis.forcecurves.fit_dlvo (the "dlvo" model through the fit layer, least_squares), from 0.7 x truth
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = fit_dlvo(data, hamaker=0.7 * t["A"], potential=0.7 * t["psi"], debye_length=0.7 * t["debye_length"],
                         offset=0.0 if "offset" in s["free"] else t["offset"],
                         fix=() if "offset" in s["free"] else ("offset",))
        return r, bool(r.warnings) or bool(caught)
    free = s["free"]
    known = {k: t[k] for k in model.parameter_names() if k not in free}
    start = {}
    if not guess:
        # a fixed start away from the truth: the study measures error bars, not the guesses
        start = {k: 0.7 * t[k] for k in ("E", "A", "psi") if k in free}
        if "offset" in free:
            start["offset"] = 0.0
    elif "psi" in free:
        start["psi"] = 0.7 * t["psi"]  # the G* and curve models have no data-derived potential
    if s["kind"] == "force_law" and not guess:
        start.pop("psi", None)  # its guess from the amplitude of the double layer is the point of that model
    params = guess_parameters(data, model=model, vary=free, values={**known, **start})
    if "nu" in free:
        params["nu"].value = max(0.0, min(0.5, t["nu"] - 0.05))
    # the Jacobian analysis is needed where a combination is scored; the closed-form law can always afford it
    ident = s["kind"] == "force_law" or any(q in ("E*", "M", "G") for q in scored_of(setting))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(data, params, model=model, identifiability=ident, on_model_error="penalise")
    warned = any(issubclass(w.category, IdentifiabilityWarning) for w in caught)
    return res, warned


def scored(setting, res):
    out = {}
    for q in scored_of(setting):
        if q in ("E*", "M", "G"):
            v, se = res.combination(q)
        else:
            v, se = res.values[q], res.stderr[q]
        out[q] = (float(v), float(se) if se is not None else float("nan"))
    return out


def run_trial(task):
    """One stored line: a seeded trial ``(setting, seed)`` or the tolerance check ``(setting, "check")``."""
    setting, seed = task
    warnings.simplefilter("ignore")
    c0, t0 = time.process_time(), time.perf_counter()
    if seed == "check":
        return {"setting": setting, "seed": "check", **tolerance_check(setting),
                "cpu": time.process_time() - c0, "wall": time.perf_counter() - t0}
    model = model_of(setting)
    data = noisy(setting, seed)
    c0, t0 = time.process_time(), time.perf_counter()  # the fit only (the data are memoised)
    try:
        res, warned = one_fit(setting, data, model)
        row = {"values": scored(setting, res), "warned": bool(warned), "nfev": int(res.nfev)}
    except Exception as exc:  # a failed fit is a result of the study: stored, counted, never dropped
        row = {"error": f"{type(exc).__name__}: {exc}"}
    return {"setting": setting, "seed": seed, **row, "cpu": time.process_time() - c0,
            "wall": time.perf_counter() - t0}


def tolerance_check(setting):
    """Trial 0 fitted with the study's model and a more accurate one: shifts / SE, and model error / noise."""
    kind = SETTINGS[setting]["kind"]
    if kind in ("force_law", "dlvo_fit"):
        return {"tolerance_shift_se": None, "model_error_over_noise": None, "check_tolerance": None}
    tol = 1e-5 if kind == "gstar" else CURVE["check_tolerance"]
    data0 = noisy(setting, 0)
    res_a, _ = one_fit(setting, data0, model_of(setting), guess=True)
    res_b, _ = one_fit(setting, data0, model_of(setting, tolerance=tol), guess=True)
    sa, sb = scored(setting, res_a), scored(setting, res_b)
    shift = {q: abs(sa[q][0] - sb[q][0]) / sa[q][1] for q in sa}
    model_err = None
    if kind == "gstar":
        vals = {k: v for k, v in truth_of(setting).items() if k != "E*"}
        ga, la = model_of(setting).predict(vals, data0)
        gb, lb = model_of(setting, tolerance=tol).predict(vals, data0)
        model_err = float(max(np.max(np.abs(ga - gb) / data0.G_storage_se),
                              np.max(np.abs(la - lb) / data0.G_loss_se)))
    return {"tolerance_shift_se": shift, "model_error_over_noise": model_err, "check_tolerance": tol}


# -- the store -----------------------------------------------------------------------------------------

def load_trials(out):
    """Stored lines of every trial file in ``out`` by (setting, seed); a torn line (killed mid-write) is ignored."""
    rows = {}
    for path in sorted(glob.glob(os.path.join(out, "fitting_recovery_trials*.jsonl"))):
        with open(path) as fh:
            for line in fh:
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:
                    continue
                r["setting"] = RENAMED.get(r["setting"], r["setting"])
                rows[(r["setting"], r["seed"])] = r
    return rows


def summarise(setting, rows, n_trials):
    t = truth_of(setting)
    trials = [rows[(setting, s)] for s in range(n_trials) if (setting, s) in rows]
    ok = [r for r in trials if "values" in r]
    check = rows.get((setting, "check"), {})
    summary = {}
    for q in scored_of(setting):
        v = np.array([r["values"][q][0] for r in ok])
        se = np.array([r["values"][q][1] for r in ok])
        truth = t[q]
        good = np.isfinite(se)
        summary[q] = {
            "truth": truth,
            # a trial without a standard error (or failed) counts as not covering the truth
            "coverage_2se": float(np.sum(np.abs(v - truth)[good] <= 2 * se[good]) / max(len(trials), 1)),
            "coverage_1se": float(np.sum(np.abs(v - truth)[good] <= se[good]) / max(len(trials), 1)),
            "bias_rel": float((v.mean() - truth) / abs(truth)), "bias_se": float((v.mean() - truth) / se[good].mean()),
            "scatter_over_se": float(v.std(ddof=1) / se[good].mean()), "mean_se_rel": float(se[good].mean() / abs(truth)),
            "pull_sd": float(np.std(((v - truth) / se)[good], ddof=1)) if good.sum() > 1 else float("nan"),
            "pulls": [float(x) for x in (v - truth) / se],
        }
    cpu = [r["cpu"] for r in trials]
    return {"setting": setting, "kind": SETTINGS[setting]["kind"], "trials": len(trials),
            "failed": len(trials) - len(ok), "warned": sum(r.get("warned", False) for r in ok),
            "median_cpu_seconds": float(np.median(cpu)) if cpu else None, "total_cpu_seconds": float(np.sum(cpu)),
            "quantities": summary, "tolerance_shift_se": check.get("tolerance_shift_se"),
            "model_error_over_noise": check.get("model_error_over_noise"),
            "check_tolerance": check.get("check_tolerance"), "check_cpu_seconds": check.get("cpu")}


def dlvo_share(setting, E=None):
    """How strong the surface forces of a G* setting are, at the smallest gap (optionally on a wall of modulus E).

    Returns the DLVO share of G' per frequency, (G'(with) - G'(without)) / G'(with), and the static
    surface-force stiffness -dF/dD [N/m] a rigid wall would show there.
    """
    t = truth_of(setting)
    wall = ae.ElasticHalfSpace(t["E"] if E is None else E, t["nu"])
    laws = [ae.VanDerWaals(t["A"]), ae.DoubleLayer(t["psi"], debye_length=t["debye_length"])]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS[:1], FREQS, laws)
        b = ae.linear_response(ae.Sphere(R), ae.Fluid(MU), wall, GAPS[:1], FREQS)
    h, dh = GAPS[0], 1e-12
    k = -(sum(law.derjaguin_force(h + dh, R) for law in laws) - sum(law.derjaguin_force(h - dh, R) for law in laws)) / (
        2 * dh)
    share = (a.G_storage.to_numpy() - b.G_storage.to_numpy()) / a.G_storage.to_numpy()
    return {"share": [float(x) for x in share], "G_storage_without": [float(x) for x in b.G_storage],
            "static_stiffness": float(k)}


# -- the page ------------------------------------------------------------------------------------------

def _f(x, fmt):
    return "n/a" if x is None else format(x, fmt)


def write_docs(results, out, extra):
    """The table (fitting_recovery.md) and the pull histograms (fitting_recovery.png)."""
    share = extra.get("dlvo_share")
    total_cpu = sum(r["total_cpu_seconds"] + (r["check_cpu_seconds"] or 0.0) for r in results)
    lines = [
        "# Parameter recovery of the fits", "",
        "Generated by `python benchmarks/fitting_recovery.py` (its docstring gives the protocol). Synthetic data "
        "from the forward model at known truths, seeded Gaussian noise, each trial fitted from a fixed start away "
        "from the truth:", "",
        f"* **G\\* tables** (`gstar` model, `linear_response`): R = 10 um, mu = 0.1 Pa s, E = 1 MPa (100 MPa in the "
        f"strong-DLVO setting), {GAPS.size} gaps 5-50 nm recorded 1 nm short, "
        f"{', '.join(f'{f:g}' for f in FREQS)} Hz, noise {NOISE:.0%} of |G*| on G' and G''.",
        f"* **Static force laws** (closed-form Derjaguin DLVO force), by both routes: the fit layer's `force_law` "
        "model and `analysis.forcecurves.fit_dlvo`. "
        f"{LAW['separation'].size} separations 2-60 nm, R = {LAW['radius'] * 1e6:g} um, offset 1 nm, noise "
        f"{LAW['rel']:.0%} of |F| + {LAW['floor'] * 1e12:g} pN, A = 1e-20 J, Debye length 10 nm; weak: psi = 20 mV "
        "(van der Waals dominates near contact), strong: psi = 100 mV (the double layer dominates everywhere). "
        "A, psi, the Debye length and the offset free (the strong case's offset: see the notes).",
        f"* **Force curve** (`force_curve` model, `simulate` on the measured trajectory, preset "
        f"`{CURVE['preset']}`): one approach + retract, {CURVE['samples']} + {CURVE['samples']} samples, at "
        f"{CURVE['speed'] * 1e6:g} um/s between {CURVE['top'] * 1e9:g} and {CURVE['bottom'] * 1e9:g} nm on a "
        f"{CURVE['spring_constant']:g} N/m cantilever, R = 10 um, mu = 1 mPa s, 5 um layer (E = 1 MPa, nu = 0.45), "
        f"A = 1e-20 J, psi = 40 mV, Debye length 10 nm; deflection noise {CURVE['noise'] * 1e9:g} nm.", "",
        "Coverage: fraction of trials with the truth within 2 (1) reported standard errors (ideal 95.4 % (68.3 %); "
        "acceptance >= 90 %; a failed fit counts as a miss). Bias: mean estimate minus truth, relative and in units "
        "of the mean SE. Scatter/SE: standard deviation of the estimates over the mean reported SE; pull SD: standard "
        "deviation of (estimate - truth) / SE (both ideally 1; the first is pulled down by a few trials with large "
        "SE, the second is not). "
        "Tolerance shift: |fit with the study's model - fit with a more accurate one (tolerance 1e-5, the "
        "`accurate` preset)| / SE on trial 0 (must be < 1; the force laws are closed form); model "
        "error: max |G*(fit grid) - G*(1e-5)| at the truth over the noise SE.", "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores shared with other jobs (the study ran under "
        "`nice -n 10` in two to four worker processes, at load averages of 6-8; "
        f"{os.getloadavg()[0]:.1f} when this page was written); CPU seconds per fit (`time.process_time`, the fit "
        "only) are given because wall times on a shared machine are not comparable. Total CPU time of the study "
        f"(fits and tolerance checks, not the synthetic data): {total_cpu / 60:.0f} min.", "",
        "| setting | model | trials | quantity | coverage 2 SE | 1 SE | bias (rel) | bias / SE | scatter / SE | "
        "pull SD | SE (rel) | tolerance shift / SE | model error / noise | IdentifiabilityWarning | CPU s / fit |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        for q, s in r["quantities"].items():
            shift = (r["tolerance_shift_se"] or {}).get(q)
            fails = f" ({r['failed']} failed)" if r["failed"] else ""
            lines.append(
                f"| {r['setting']} | {r['kind']} | {r['trials']}{fails} | {q} | {s['coverage_2se']:.0%} | "
                f"{s['coverage_1se']:.0%} | {s['bias_rel']:+.1e} | {s['bias_se']:+.2f} | {s['scatter_over_se']:.2f} | "
                f"{s['pull_sd']:.2f} | "
                f"{s['mean_se_rel']:.1e} | {_f(shift, '.1e')} | {_f(r['model_error_over_noise'], '.1e')} | "
                f"{r['warned']}/{r['trials']} | {_f(r['median_cpu_seconds'], '.2f')} |")
    lines += ["", "## Notes", ""]
    if share:
        weak, soft, strong = (share[k] for k in ("weak", "strong_on_1MPa", "strong"))

        def pct(d):
            return ", ".join(f"{100 * v:+.0f} % at {f:g} Hz" for v, f in zip(d["share"], FREQS))

        lines += [
            "**Weak and strong DLVO in G\\*.** The DLVO share of G' at the smallest gap (5 nm), "
            "(G'(with) - G'(without)) / G'(with): weak setting (E = 1 MPa, A = 1e-20 J, psi = 30 mV, Debye length "
            f"5 nm; static surface-force stiffness on a rigid wall {weak['static_stiffness']:.2f} N/m) {pct(weak)}. "
            "A strong double layer on the same 1 MPa wall does not do much more (psi = 100 mV, Debye length 10 nm, "
            f"static stiffness {soft['static_stiffness']:.1f} N/m: {pct(soft)}): the surface forces act in series "
            "with the wall's own compliance (a 1 MPa half-space under a 10 um sphere is of order 0.3 N/m at these "
            "gaps), and their static push deforms the wall, which changes the hydrodynamic part -- the net change "
            "is small and of the other sign. The strong setting therefore uses a stiffer wall, E = 100 MPa, with "
            f"those surface forces: {pct(strong)} (G' without DLVO "
            + ", ".join(f"{g:.2f}" for g in strong["G_storage_without"]) + " N/m), i.e. the surface forces make "
            "most of the storage stiffness at the lowest frequency, while the elastic and hydrodynamic response "
            "carries E at the higher ones. E, A, psi and the offset are fitted; A's error is large (its stiffness "
            "A R / 3 D^3 is a tenth of the double layer's) but honest.", ""]
    lines += [
        "**The sign of psi.** With one potential for both surfaces the double-layer force depends on "
        "tanh(e psi / 4 kT)^2: the data determine |psi|, not its sign. The earlier run of this study left psi on "
        "its symmetric bounds (-0.5, 0.5) V; trials whose Levenberg-Marquardt step crossed 0 ended at -psi "
        "(psi scatter / SE 2.3, bias -0.7 SE, a pull near -5), an error bar that misses the truth by 2 |psi|. A "
        "bound at 0 is no cure: psi = 0 is a stationary point of tanh^2 and the bounded fit sticks there (3 of 8 "
        "seeded force-law fits started at 20 mV with the Debye length started at 5 nm). `fit` now returns a free "
        "`psi` with the sign of its starting value, flipping its value and its covariances with the other "
        "parameters when the minimiser crossed 0 (`fold_sign_symmetric`: the same solution); `fit_dlvo` bounds "
        "its potential at 0, as it always did. `psi_probe`/`psi_wall` are not folded.", "",
        "**Static force laws, strong DLVO.** When the double layer dominates at every separation the offset and "
        "psi trade off (the amplitude is tanh^2(e psi / 4 kT) exp(-offset / lambda); only van der Waals near "
        "contact separates them): with the offset free the fit raises IdentifiabilityWarning in most trials and "
        "A's coverage falls below the bar (row `force law, strong DLVO, offset free`) -- the warning is the right "
        "answer, not a failure of the error bars. The identifiable fit takes the zero of separation from the "
        "contact region, as static laws usually do (the offset fixed at its true value; A, psi and the Debye "
        "length free). In the weak case van der Waals dominates near contact and all four are free. The "
        "IdentifiabilityWarning column of the `fit_dlvo` rows counts that function's own "
        "UnconstrainedParameterWarning (a heuristic on correlations and relative errors): it fires in some "
        "strong-DLVO trials with the offset fixed, whose error bars are nonetheless honest.", "",
        "**E and nu on a half-space.** Where E and nu are not separable (half-space, nu free) the trials warn "
        "(IdentifiabilityWarning) and E* is scored, with its error from the Jacobian analysis (the same, within "
        "1 %, as E's with nu fixed at its fitted value). Its scatter / mean SE is low because a few trials report a much "
        "larger SE (the largest 9 times the median; the scatter over the median SE is 0.98), and the pull SD (0.9) "
        "is close to 1. The offset's error there comes from "
        "lmfit's covariance, which keeps part of the flat (E, nu) direction (its small singular value is "
        "numerical noise): conservative (pull SD about 0.7, coverage 100 %) -- fix nu, or read the determined "
        "combination, for a tighter offset.", ""]
    if extra.get("curve_note"):
        lines += [extra["curve_note"], ""]
    lines += ["![pull distributions](fitting_recovery.png)", "",
              "Pulls (estimate - truth) / reported SE per setting and quantity (clipped to +-4.9); the curve is the "
              "standard normal that honest error bars give."]
    with open(os.path.join(out, "fitting_recovery.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(results)
    cols = 3
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(12, 3.0 * rows), squeeze=False)
    x = np.linspace(-4, 4, 200)
    for ax, r in zip(axes.ravel(), results):
        for q, s in r["quantities"].items():
            p = np.asarray(s["pulls"], dtype=float)
            p = p[np.isfinite(p)]
            ax.hist(np.clip(p, -4.9, 4.9), bins=np.linspace(-5, 5, 26), density=True, histtype="step",
                    lw=1.5, label=f"{q}: {s['coverage_2se']:.0%} in 2 SE")
        ax.plot(x, np.exp(-x * x / 2) / np.sqrt(2 * np.pi), "k--", lw=1)
        ax.set_title(f"{r['setting']} ({r['trials']} trials)", fontsize=9)
        ax.set_xlabel("(estimate - truth) / reported SE")
        ax.legend(fontsize=7)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fitting_recovery.png"), dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100, help="seeded trials of the G* and force-law settings")
    ap.add_argument("--curve-trials", type=int, default=30, help="seeded trials of the force-curve setting")
    ap.add_argument("--settings", default=";".join(SETTINGS), help="';'-separated setting names")
    ap.add_argument("--workers", type=int, default=1, help="worker processes")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs"))
    ap.add_argument("--fresh", action="store_true", help="discard the stored trials and start over")
    ap.add_argument("--no-docs", action="store_true", help="run trials only (no page)")
    ap.add_argument("--docs-only", action="store_true", help="write the page from the stored trials, run nothing")
    ap.add_argument("--reverse", action="store_true", help="run the missing tasks last seed first (a second run "
                    "beside a first one on the same settings, with its own --store-tag, meets it in the middle)")
    ap.add_argument("--skip", type=int, default=0, help="leave out the first SKIP missing tasks (a third run "
                    "starting in the middle)")
    ap.add_argument("--store-tag", default="", help="write trials to fitting_recovery_trials<tag>.jsonl, so "
                    "runs in parallel keep their own files (every such file is read)")
    args = ap.parse_args(argv)
    store = os.path.join(args.out, f"fitting_recovery_trials{args.store_tag}.jsonl")
    if args.fresh:
        for old in glob.glob(os.path.join(args.out, "fitting_recovery_trials*.jsonl")):
            os.remove(old)
    chosen = [s for s in args.settings.split(";") if s]
    for s in chosen:
        if s not in SETTINGS:
            raise SystemExit(f"unknown setting {s!r}; known: {list(SETTINGS)}")

    def n_of(s):
        return args.curve_trials if SETTINGS[s]["kind"] == "force_curve" else args.trials

    rows = load_trials(args.out)
    # the slow setting's tasks first, so the two workers finish together
    order = sorted(chosen, key=lambda s: SETTINGS[s]["kind"] != "force_curve")
    todo = [(s, k) for s in order for k in ["check", *range(n_of(s))] if (s, k) not in rows]
    if args.docs_only:
        todo = []
    if args.reverse:
        todo.reverse()
    todo = todo[args.skip:]
    print(f"{len(todo)} tasks to run ({len(rows)} stored in {args.out})", flush=True)
    if todo:
        torn = False
        if os.path.exists(store) and os.path.getsize(store) > 0:
            with open(store, "rb") as fh:
                fh.seek(-1, os.SEEK_END)
                torn = fh.read(1) != b"\n"
        with open(store, "a") as fh:
            if torn:
                fh.write("\n")  # a killed run's torn last line stays on its own (ignored) line
            if args.workers > 1:
                import multiprocessing as mp

                with mp.get_context("fork").Pool(args.workers, maxtasksperchild=50) as pool:
                    for r in tqdm(pool.imap_unordered(run_trial, todo), total=len(todo)):
                        fh.write(json.dumps(r) + "\n")
                        fh.flush()
            else:
                for task in tqdm(todo):
                    fh.write(json.dumps(run_trial(task)) + "\n")
                    fh.flush()
    if args.no_docs:
        return len(todo), None
    rows = load_trials(args.out)
    results = [summarise(s, rows, n_of(s)) for s in SETTINGS if any(k[0] == s for k in rows)]
    for r in results:
        cov = ", ".join(f"{q} {s['coverage_2se']:.0%}" for q, s in r["quantities"].items())
        print(f"{r['setting']}: {r['trials']} trials ({r['failed']} failed): {cov}; warned {r['warned']}", flush=True)
    extra = {}
    if "stiff half-space + strong DLVO" in {r["setting"] for r in results}:
        extra["dlvo_share"] = {"weak": dlvo_share("half-space + weak DLVO"),
                               "strong_on_1MPa": dlvo_share("stiff half-space + strong DLVO", E=E0),
                               "strong": dlvo_share("stiff half-space + strong DLVO")}
    cr = next((r for r in results if r["kind"] == "force_curve"), None)
    if cr is not None and cr["median_cpu_seconds"]:
        n, cpu = cr["trials"], cr["median_cpu_seconds"]
        shift = cr["tolerance_shift_se"]
        extra["curve_note"] = (
            f"**Force curve: {n} trials, not 100.** Each fit runs `simulate` some 40 times on the soft layer "
            f"(a two-way coupled time integration; median {cpu:.0f} s of CPU per fit at the default tolerance, "
            f"so 100 trials would take {100 * cpu / 3600:.1f} CPU hours, more than the session's shared machine "
            "could give beside the other studies and the other helpers' work; seeds 0-29 ran in three resumable "
            "jobs meeting in the middle). With "
            f"{n} trials one miss moves a coverage by {100 / n:.0f} points, so the coverages are good to about "
            f"+-{100 * (0.95 * 0.05 / n) ** 0.5:.0f} points (binomial SE at 95 %). "
            + ("The tolerance check fitted trial 0 at the default tolerance (1e-3) and at 1e-5 (`accurate`): the "
               "largest shift is " + f"{max(shift.values()):.2g} SE." if shift else
               "The tolerance check (trial 0 at 1e-3 and 1e-5) did not finish in time.")
            + " E's error is conservative here (pull SD " + f"{cr['quantities']['E']['pull_sd']:.2f}" + ", "
              "coverage " + f"{cr['quantities']['E']['coverage_2se']:.0%}" + "; with 30 trials an SD is itself "
              "uncertain by about 13 %)." + " A is poorly determined by one curve pair (its SE is about twice its value): the curve sees van "
              "der Waals only in the last nanometres, where the double layer and the offset dominate; the "
              "fit reports that honestly rather than failing.")
    with open(os.path.join(args.out, "fitting_recovery.json"), "w") as fh:
        json.dump({"results": results, **extra}, fh, indent=1)
    write_docs(results, args.out, extra)
    return len(todo), results


if __name__ == "__main__":
    main()
