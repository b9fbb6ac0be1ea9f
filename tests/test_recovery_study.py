"""Smoke test of the recovery study (benchmarks/fitting_recovery.py) on its cheap closed-form settings.

The full study runs by hand (docs/fitting_recovery.md); this checks that a short run on the static force
laws writes its page, stores every trial as it ends, resumes without redoing stored trials (a torn last line
from a killed run is ignored), and that the fitted potentials come back on the sign they started on.
"""
import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAWS = "force law, weak DLVO;force law, strong DLVO"


def load_study():
    spec = importlib.util.spec_from_file_location("fitting_recovery", ROOT / "benchmarks" / "fitting_recovery.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_short_study_writes_its_page_and_resumes(tmp_path):
    mod = load_study()
    ran, results = mod.main(["--trials", "4", "--settings", LAWS, "--out", str(tmp_path)])
    assert ran == 2 * (4 + 1)  # 4 seeded trials and the (closed-form: empty) tolerance check per setting
    store = tmp_path / "fitting_recovery_trials.jsonl"
    lines = [json.loads(x) for x in store.read_text().splitlines()]
    assert len(lines) == ran and all("cpu" in r for r in lines)
    assert {r["setting"] for r in results} == set(LAWS.split(";"))
    for r in results:
        assert r["trials"] == 4 and r["failed"] == 0
        # strong DLVO takes the zero of separation from contact (free, the offset trades off against psi)
        assert set(r["quantities"]) == ({"A", "psi", "debye_length", "offset"} if "weak" in r["setting"]
                                        else {"A", "psi", "debye_length"})
        assert len(r["quantities"]["psi"]["pulls"]) == 4
    # every trial starts at psi > 0 and ends there (only |psi| is determined)
    assert all(r["values"]["psi"][0] > 0 for r in lines if "values" in r)
    md = (tmp_path / "fitting_recovery.md").read_text()
    assert "| force law, strong DLVO | force_law | 4 | psi |" in md
    assert (tmp_path / "fitting_recovery.png").stat().st_size > 10_000
    # a killed run leaves a torn line; the next run ignores it and runs only the missing trials
    with open(store, "a") as fh:
        fh.write('{"setting": "force law, weak DLVO", "seed": 5, "val')
    ran, results = mod.main(["--trials", "6", "--settings", LAWS, "--out", str(tmp_path), "--no-docs"])
    assert ran == 2 * 2
    ran, results = mod.main(["--trials", "6", "--settings", LAWS, "--out", str(tmp_path)])
    assert ran == 0 and all(r["trials"] == 6 for r in results)
