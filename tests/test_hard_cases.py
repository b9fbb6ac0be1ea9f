"""Hard cases at the edges of the model (issue 6), defined in benchmarks/hard_cases.py.

Each case ends converged (a refined tolerance changes the answer by less than
the tolerance asked) or in a documented OutsideModelError whose message names
the reason and the figure, carrying time, gap and a finite partial result.
Slow cases run with ``-m slow``.
"""
import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import afm_ehd as ae

_spec = importlib.util.spec_from_file_location(
    "hard_cases", Path(__file__).resolve().parents[1] / "benchmarks" / "hard_cases.py")
hard_cases = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("hard_cases", hard_cases)  # dataclasses look their module up
_spec.loader.exec_module(hard_cases)

CASES = [pytest.param(c, id=c.name, marks=[pytest.mark.slow] if c.slow else []) for c in hard_cases.cases()]


@pytest.mark.parametrize("case", CASES)
def test_hard_case(case):
    out = hard_cases.run(case)
    assert out.status in case.expect, f"{case.name}: {out.status} {out.detail}"
    if out.status == "converged":
        assert math.isfinite(out.change) and out.change < out.tolerance, out
        return
    exc_cls = getattr(ae, out.status)
    assert issubclass(exc_cls, ae.OutsideModelError)
    # the message names the physical reason and the figure that triggered it
    assert re.search(r"\d", out.detail) and any(
        word in out.detail for word in ("snap-in", "closing", "closes", "contact", "limit", "equilibrium")), out.detail
    gap = out.extra["gap"]
    assert gap is not None and math.isfinite(gap) and gap >= 0
    partial = out.extra["partial"]
    if case.solver == "simulate":
        assert out.extra["time"] is not None and math.isfinite(out.extra["time"])
        assert partial is not None and len(partial) >= 1
        assert np.all(np.isfinite(partial.force)) and np.all(np.isfinite(partial.deflection))
    else:  # linear_response: the rows computed before the failure
        assert partial is not None and np.all(np.isfinite(partial[["G_storage", "G_loss"]].to_numpy(dtype=float)))


def test_every_kind_of_case_runs_in_ci():
    """At least one non-slow case of each kind listed in the issue."""
    fast = [c.name for c in hard_cases.cases() if not c.slow]
    for fragment in ("nu=0.5", "nu=0.4999", "nu=0,", "nu=-0.5", "L=0.001", "L=1000", "half-space", "E=1e12",
                     "E=1 kPa", "f=0.0001", "0.95 D", "strong DLVO", "2500 mV", "snap-in", "adhesive",
                     "LR slip b=100 D", "sim slip b=100 D", "soft viscoelastic", "solvation oscillations"):
        assert any(fragment in n for n in fast), fragment
