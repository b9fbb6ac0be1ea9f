"""Hertz fits of afm_ehd against nanite's ``hertz_para`` on the same real curves, radius, nu and fit range (issue 26).

Run (nanite is GPL-3 and not a dependency: use an environment that has it, e.g.
``python3 -m venv /tmp/nv && /tmp/nv/bin/pip install nanite pandas matplotlib tqdm``):

    PYTHONPATH=. /tmp/nv/bin/python benchmarks/against_nanite.py [FILE...] [--radius 10e-6] [--nu 0.5]

Default files: the real curves of ``tests/data`` that nanite reads. nanite's own
test files (its sdist's ``tests/data``) can be given too; they are not copied here.

For every curve, four comparisons (R, nu fixed; E, contact point and a constant
baseline free; the approach; tip position as x):

* ``whole``: the whole approach, unweighted (nanite ``range_x=(0, 0)``,
  ``weight_cp=False``; ours the default). The same objective: E and the
  contact point must agree within a small fraction of their standard errors.
* ``window``: a window of indentation [-2 um, d/2] (d the deepest indentation
  of the whole fit) about *our estimated* contact point, i.e. the samples our
  ``fit_range`` selects, given to nanite as the same absolute tip-position
  range. Again the same objective.
* ``relative cp``: the same ``fit_range`` against nanite's
  ``range_type="relative cp"``, which centres the window on its *fitted*
  contact point (a whole-range fit, then three refits of a window about the
  last contact point). The windows, hence the samples, differ.
* ``nanite default``: nanite's default contact-point weighting
  (``weight_cp=1e-6`` m) over the whole approach against our unweighted fit.

Printed: one markdown row per curve and comparison with E (ours, nanite), the
difference in our standard errors, the contact-point difference, both sums of
squares (on each fit's own samples and weights) and the sample counts.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from afm_ehd.analysis.indentation import estimate_contact_point, fit_indentation, indentation_data  # noqa: E402
from afm_ehd.io import read_curves  # noqa: E402

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "data")
DEFAULT_FILES = [os.path.join(DATA, f) for f in ("fmt-jpk-fd_spot3-0192.jpk-force",
                                                 "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data")]
FAR = 2e-6  # the window's extent into the baseline [m]


def nanite_fit(idnt, radius, nu, range_x=(0, 0), range_type="absolute", weight_cp=False):
    """nanite's hertz_para fit of one Indentation; E, contact point, baseline with SEs, chi-square, samples."""
    params = idnt.get_initial_fit_parameters(model_key="hertz_para")
    params["R"].set(value=radius, vary=False)
    params["nu"].set(value=nu, vary=False)
    params["baseline"].set(vary=True)
    idnt.fit_model(model_key="hertz_para", params_initial=params, range_x=tuple(range_x), range_type=range_type,
                   x_axis="tip position", y_axis="force", segment="approach", weight_cp=weight_cp)
    fp = idnt.fit_properties
    p = fp["params_fitted"]
    return dict(E=p["E"].value, E_se=p["E"].stderr, cp=p["contact_point"].value, cp_se=p["contact_point"].stderr,
                baseline=p["baseline"].value, chisqr=fp["chi_sqr"], n=int(np.sum(idnt["fit range"])),
                xmin=fp["xmin"], xmax=fp["xmax"])


def ours_fit(curve, radius, nu, fit_range=None):
    res = fit_indentation(curve, "hertz", radius=radius, nu=nu, fit_range=fit_range)
    v, s = res.values, res.stderr
    # the fit's own samples: the window fit_range selects about the estimated contact point
    data = indentation_data(curve)
    if fit_range is not None:
        est = estimate_contact_point(data, "piecewise", exponent=1.5).contact_point
        d = data.indentation(est)
        data = data.window((d >= fit_range[0]) & (d <= fit_range[1]))
    model = v["baseline"] + np.where(data.indentation(v["contact_point"]) > 0,
                                     4 / 3 * v["E"] / (1 - nu ** 2) * math.sqrt(radius)
                                     * np.clip(data.indentation(v["contact_point"]), 0, None) ** 1.5, 0.0)
    return dict(E=v["E"], E_se=s["E"], cp=v["contact_point"], cp_se=s["contact_point"], baseline=v["baseline"],
                chisqr=float(np.sum((data.force - model) ** 2)), n=data.size,
                x=data.tip_position)


def compare(path, radius, nu):
    import nanite

    grp = nanite.IndentationGroup(path)
    curves = read_curves(path)
    rows = []
    for i, (idnt, curve) in enumerate(zip(grp, curves)):
        idnt.apply_preprocessing(["compute_tip_position"])
        name = f"{os.path.basename(path)[:40]}[{i}]"
        try:
            whole = ours_fit(curve, radius, nu)
        except Exception as exc:  # a curve we refuse (no contact, 1-sample approach): named, not compared
            print(f"| {name} | refused: {type(exc).__name__} | | | | | | | | |")
            continue
        rows.append((name, "whole", whole, nanite_fit(idnt, radius, nu)))
        est = estimate_contact_point(indentation_data(curve), "piecewise", exponent=1.5).contact_point
        depth = float(np.max(whole["cp"] - whole["x"]))
        fr = (-FAR, depth / 2)
        win = ours_fit(curve, radius, nu, fit_range=fr)
        # the same samples for nanite: tip positions est - d/2 .. est + FAR
        rows.append((name, "window", win, nanite_fit(idnt, radius, nu, range_x=(est - fr[1], est - fr[0]))))
        rows.append((name, "relative cp", win,
                     nanite_fit(idnt, radius, nu, range_x=(-fr[1], -fr[0]), range_type="relative cp")))
        rows.append((name, "nanite default", whole, nanite_fit(idnt, radius, nu, weight_cp=1e-6)))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", default=DEFAULT_FILES)
    ap.add_argument("--radius", type=float, default=10e-6)
    ap.add_argument("--nu", type=float, default=0.5)
    args = ap.parse_args()
    import nanite

    warnings.simplefilter("ignore")
    print(f"nanite {nanite.__version__}, R = {args.radius:g} m, nu = {args.nu:g}")
    print("| curve | range | E ours [Pa] | E nanite [Pa] | (ours - nanite) / SE | cp ours - nanite [nm] | "
          "SE ratio | sum sq ours [N^2] | nanite [N^2] | samples ours / nanite |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in args.files:
        for name, kind, o, n in compare(path, args.radius, args.nu):
            ratio = f"{o['E_se'] / n['E_se']:.4f}" if n["E_se"] else "-- (nanite: none)"
            print(f"| {name} | {kind} | {o['E']:.6g} | {n['E']:.6g} | {(o['E'] - n['E']) / o['E_se']:+.3f} | "
                  f"{(o['cp'] - n['cp']) * 1e9:+.3f} | {ratio} | {o['chisqr']:.6g} | "
                  f"{n['chisqr']:.6g} | {o['n']} / {n['n']} |")


if __name__ == "__main__":
    main()
