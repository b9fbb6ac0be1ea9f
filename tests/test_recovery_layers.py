"""A reduced run of the layer recovery study (benchmarks/fitting_recovery_layers.py; the full grid and its
table are in docs/fitting_recovery_layers.md): the standard errors of E and nu on bonded layers either cover
the truth or come with an IdentifiabilityWarning; and the study's scoring (rescoring at another limit of the
profile check, the combination a warning names, the page written between its markers) on hand-made trial rows.

The fits are slow (about 1 min of CPU: every trial is a fit of a 75-row G* table with E and nu free); the
scoring tests take milliseconds.
"""
import importlib.util
import math
import warnings
from pathlib import Path

import pytest

from afm_ehd.analysis.fitting import IdentifiabilityWarning, fit, guess_parameters
from afm_ehd.analysis.fitting.parameters import COMBINATIONS

ROOT = Path(__file__).resolve().parents[1]


def load_study():
    spec = importlib.util.spec_from_file_location("fitting_recovery_layers",
                                                  ROOT / "benchmarks" / "fitting_recovery_layers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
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


@pytest.mark.slow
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
    # the warned thin-layer trials name M (the thin compressible film's constant) when they name one, and it holds
    comb = thin["combination"]
    assert thin["warned"] >= 10 and comb["names"] == ["M"] and comb["n_named"] >= 6, comb
    assert math.isfinite(comb["cov2"]) and comb["cov2"] >= 5 / 6, comb


# -- the scoring, on hand-made rows (no fits) ------------------------------------------------------------

def row(seed, E, se_E, nu, se_nu, *, nu_true=0.3, profile_ratio=None, local=(), combos=None, error=None):
    r = {"cell": "L/Dc=0.1 nu=0.3", "ratio": 0.1, "nu": nu_true, "seed": seed, "L": 7.7e-9, "cpu": 1.0}
    if error:
        r["error"] = error
        return r
    r.update(E=E, nu_fit=nu, se_E=se_E, se_nu=se_nu, nfev=10, local_undetermined=list(local), errorbars=True,
             combinations=combos or {},
             profile=None if profile_ratio is None else {"sides": [], "ratio": profile_ratio, "reliable": None})
    r["warned"] = bool(local) or (profile_ratio is not None and profile_ratio < 0.5)
    return r


def test_rescoring_follows_the_profile_limit_and_counts_misses_without_warning():
    study = load_study()
    E0, nu0 = study.E0, 0.3
    m_true = COMBINATIONS["M"][0](E0, nu0)
    rows = [row(0, E0 + 1e4, 2e4, nu0 + 0.01, 0.02),  # within 1 SE: covered
            row(1, E0 + 3e4, 2e4, nu0, 0.02),  # E 1.5 SE off: within 2 SE, not 1
            row(2, E0 + 5e4, 1e4, nu0, 0.02, profile_ratio=0.45,  # E 5 SE off, flagged at 0.5, not at 0.4
                combos={"M": [m_true * 1.01, 0.02 * m_true], "G": [1e5, 9e4]}),
            row(3, 5e5, 1e4, 0.45, 0.001, local=("nu",), combos={"G": [3e5, 3e5]}),  # warned, nothing named
            row(4, 0, 0, 0, 0, error="FitModelError: boom")]
    rows = {(r["cell"], r["seed"]): r for r in rows}
    assert study.warned_at(rows[("L/Dc=0.1 nu=0.3", 2)], 0.5) and not study.warned_at(rows[("L/Dc=0.1 nu=0.3", 2)], 0.4)
    assert study.determined_of(rows[("L/Dc=0.1 nu=0.3", 2)]) == "M"  # the smaller relative error
    assert study.determined_of(rows[("L/Dc=0.1 nu=0.3", 3)]) is None  # 100 % relative error: none named
    (c,) = study.summarise(rows, [0.1], [0.3], 5, limit=0.5)
    assert (c["trials"], c["failed"], c["warned"]) == (5, 1, 2)
    # unwarned: seeds 0, 1 and the failed 4 -> E within 2 SE in 2 of 3, within 1 SE in 1 of 3
    assert c["E_quiet"]["n"] == 3 and c["E_quiet"]["cov2"] == pytest.approx(2 / 3)
    assert c["E_quiet"]["cov1"] == pytest.approx(1 / 3) and c["nu_quiet"]["cov2"] == pytest.approx(2 / 3)
    assert c["silent_misses"] == 1  # the failed fit
    assert c["combination"] == {"names": ["M"], "n_named": 1, "n": 2, "cov2": 1.0, "cov1": 1.0}
    assert c["E_all"]["cov2"] == pytest.approx(2 / 5)  # seed 2 (5 SE off) and 3 (50 SE off) miss too
    (c4,) = study.summarise(rows, [0.1], [0.3], 5, limit=0.4)  # at 0.4 seed 2 is a miss without warning
    assert c4["warned"] == 1 and c4["silent_misses"] == 2 and c4["E_quiet"]["cov2"] == pytest.approx(2 / 4)
    md = study.markdown([c], {"machine": "test", "note": "note.", "limit": 0.5})
    assert "| 0.1 | 7.7 | 0.3 | 5 | 2/5 | 67% (33%) | 67% (67%) |" in md, md
    assert "| 1/3 | M named in 1/2: 100% (100%) |" in md, md


def test_page_keeps_its_text_around_the_table(tmp_path):
    study = load_study()
    page = tmp_path / "p.md"
    page.write_text(f"# Title\n\nbefore\n{study.BEGIN}\nold table\n{study.END}\nafter\n")
    study.write_page(page, "| new |\n")
    study.write_page(page, "| newer |\n")  # rewriting replaces, never stacks
    assert page.read_text() == f"# Title\n\nbefore\n{study.BEGIN}\n| newer |\n{study.END}\nafter\n"
    page.write_text("no markers\n")
    with pytest.raises(SystemExit, match="lacks the markers"):
        study.write_page(page, "| t |\n")


@pytest.mark.slow
def test_fixed_jacobian_profile_agrees_with_least_squares_on_a_gstar_fit(monkeypatch):
    """L / D_c = 1, nu = 0.4, seed 0 (profile ratio 0.56, near the 0.5 limit): the profile of nu taken with
    Gauss-Newton steps on the fit's Jacobian (what fit does) and with converged least squares give the same
    rises to 1e-3 relative, so the limit decides on the same figure."""
    import afm_ehd.analysis.fitting.identifiability as ident_mod
    from afm_ehd.analysis.fitting import profile_check

    study = load_study()
    seen = []

    def both(residual, values, names, cov, redchi, scales, bounds=None, residual0=None, jacobian=None):
        assert jacobian is not None  # the G* model's exact Jacobian reaches the check
        fixed = profile_check.profile_nu(residual, values, names, cov, redchi, scales, bounds, residual0, jacobian)
        lsq = profile_check.profile_nu(residual, values, names, cov, redchi, scales, bounds, residual0)
        seen.append((fixed, lsq))
        return fixed

    monkeypatch.setattr(ident_mod, "profile_nu", both)
    row = study.run_trial((1.0, 0.4, 0))
    assert "error" not in row and len(seen) == 1, row
    fixed, lsq = seen[0]
    assert len(fixed["sides"]) == len(lsq["sides"]) == 2
    for (nu, _, rise), (nu2, _, rise2) in zip(fixed["sides"], lsq["sides"]):
        assert nu == nu2 and rise == pytest.approx(rise2, rel=1e-3)
    assert 0.5 < fixed["ratio"] < 0.6 and fixed["reliable"] and not row["warned"]
