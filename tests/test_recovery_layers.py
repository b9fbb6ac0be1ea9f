"""A reduced run of the layer recovery study (benchmarks/fitting_recovery_layers.py; the full grid and its
table are in docs/fitting_recovery_layers.md): the standard errors of E and nu on bonded layers either cover
the truth or come with an IdentifiabilityWarning.

Slow (about 1.5 min of CPU): every trial is a fit of a 75-row G* table with E and nu free.
"""
import importlib.util
import math
import warnings
from pathlib import Path

import pytest

from afm_ehd.analysis.fitting import IdentifiabilityWarning, fit, guess_parameters
from afm_ehd.analysis.fitting.parameters import COMBINATIONS

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def load_study():
    spec = importlib.util.spec_from_file_location("fitting_recovery_layers",
                                                  ROOT / "benchmarks" / "fitting_recovery_layers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_dip_at_the_end_of_the_thin_layer_valley_is_flagged():
    """7.7 nm layer (L / D_c = 0.1), nu = 0.3, seed 1: the fit ends in a dip of the constant-M valley at
    nu = 0.4962 +/- 0.0016 (126 SE from the truth; E = 31 +/- 12 kPa, 79 SE off). The local analysis sees
    two determined directions; the profile of nu rises 0.31 of t^2 on its lower side, so E and nu are
    flagged and the warning names M, which holds (1.3709e6 +/- 1.3e4 against 1.346e6)."""
    study = load_study()
    ratio, nu, seed = 0.1, 0.3, 1
    L, data = study.noisy(ratio, nu, seed)
    model = study.model_for(ratio, nu, data)
    params = guess_parameters(data, model=model, vary=("E", "nu"),
                              values={"viscosity": study.MU, "L": L, "offset": 0.0, "E": 0.7 * study.E0})
    params["nu"].value = nu - 0.05
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(data, params, model=model)
    ident = res.identifiability
    assert abs(res.values["nu"] - nu) > 50 * res.stderr["nu"]  # the failure the check is for
    assert not [n for n in ident.undetermined if n not in ident.unreliable]  # the local analysis alone: silent
    assert ident.unreliable == ("E", "nu") and ident.profile["ratio"] < 0.5
    msgs = [str(w.message) for w in caught if issubclass(w.category, IdentifiabilityWarning)]
    assert len(msgs) == 2 and all("curved valley" in m and "M =" in m for m in msgs), msgs
    assert ident.determined == "M"
    m, se = ident.combinations["M"]
    assert abs(m - COMBINATIONS["M"][0](study.E0, nu)) < 2 * se


def test_reduced_grid_covers_or_warns():
    """12 trials in each of a thin (L / D_c = 0.1, nu = 0.3), an intermediate (1, 0.4) and a thick (10, 0.4)
    cell: no miss of E or nu beyond 2 SE goes without a warning (before the profile check the thin cell had
    one, seed 1 above), the thick cell warns on none and covers E and nu in at least 10 of 12 trials (95 %
    expected: P(< 10) = 2 %), and no fit fails."""
    study = load_study()
    cells = [(0.1, 0.3), (1.0, 0.4), (10.0, 0.4)]
    rows = {}
    for ratio, nu in cells:
        for seed in range(12):
            row = study.run_trial((ratio, nu, seed))
            rows[(row["cell"], seed)] = row
    table = {c["cell"]: c for c in study.summarise(rows, [r for r, _ in cells], sorted({n for _, n in cells}), 12)}
    for ratio, nu in cells:
        c = table[study.cell_key(ratio, nu)]
        assert c["failed"] == 0 and c["silent_misses"] == 0, c
    thick = table[study.cell_key(10.0, 0.4)]
    assert thick["warned"] == 0
    assert thick["E_quiet"]["cov2"] >= 10 / 12 and thick["nu_quiet"]["cov2"] >= 10 / 12, thick
    thin = table[study.cell_key(0.1, 0.3)]
    assert thin["warned"] >= 10 and thin["combination"]["name"] == "M"
    assert math.isfinite(thin["combination"]["cov2"])
