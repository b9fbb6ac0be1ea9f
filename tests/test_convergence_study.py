"""Smoke test of the convergence study (benchmarks/convergence.py --quick).

The full study runs by hand; this runs its CI-size version and checks that
it writes its report, that every run meets the tolerance it asked for, and
that the error falls as the cost rises.
"""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


pytestmark = pytest.mark.slow  # about 20 s: .ci/run runs it in its own step, outside the 5-minute default run


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("convergence", ROOT / "benchmarks" / "convergence.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path_factory.mktemp("convergence")
    store, verdicts = mod.main(["--quick", "--out", str(out)])
    return mod, store, verdicts, out


def test_quick_study_writes_report(quick_study):
    mod, store, verdicts, out = quick_study
    md = (out / "convergence.md").read_text()
    assert "| half-space | 0.001 |" in md
    assert (out / "convergence.png").stat().st_size > 10_000
    assert (out / "convergence.json").exists()


def test_every_run_meets_its_tolerance(quick_study):
    _, _, verdicts, _ = quick_study
    assert verdicts and all(verdicts)


def test_error_falls_as_cost_rises(quick_study):
    mod, store, _, _ = quick_study
    recs = [store.get("half-space", "ladder", t) for t in mod.QUICK_LADDER]
    errs = [max(r["force"], r["deflection"]) for r in recs]
    walls = [r["wall"] for r in recs]
    steps = [r["steps"] for r in recs]
    assert errs[-1] < 0.2 * errs[0], errs
    assert np.all(np.diff(steps) > 0), steps
    assert walls[-1] > walls[0], walls


def test_rigid_scene_matches_closed_form(quick_study):
    mod, store, _, _ = quick_study
    for t in mod.QUICK_LADDER:
        assert store.get("rigid", "ladder", t)["closed_form_force"] < 1e-9
