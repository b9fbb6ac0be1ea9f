"""A new Poisson-Boltzmann law's first evaluation (issue 28: "one PB force-law evaluation at 500 gaps under 5 ms").

Its cost is the number of passes of the table's refinement (numpy's per-call overhead over the solver's
iterations), not the number of nodes: the initial panels are laid out so that the benchmark's laws need one.
"""
import numpy as np
import pytest

from afm_ehd.physics import _pb_first_integral as pbf
from afm_ehd.physics.poisson_boltzmann import PoissonBoltzmann

LAM = 5e-9
GAPS = LAM * np.geomspace(0.05, 20.0, 500)


@pytest.mark.parametrize("kw", [dict(potential=0.06, regulation=0.5),
                                dict(potential=(0.06, -0.02), regulation=(0.0, 0.3)),
                                dict(potential=(0.05, -0.02), regulation=0.4),
                                dict(potential=(0.06, 0.02), regulation=(1.0, 0.0))])
def test_a_new_law_builds_its_table_in_one_pass(kw):
    """The benchmark's cold rows: one call of the solver (160 nodes) for the force at 500 gaps from 0.05 Debye
    lengths. CC 60 mV against CP 20 mV (its pressure changes sign near one Debye length) split two panels of the
    layout before and took a second pass of 64 nodes; the table still meets its tolerance."""
    law = PoissonBoltzmann(**kw, debye_length=LAM)
    calls = []
    solve = law._solve

    def counted(d):
        calls.append(np.size(d))
        return solve(d)
    object.__setattr__(law, "_solve", counted)
    force = law.derjaguin_force(GAPS, 5e-6)
    assert calls == [160]
    assert np.all(np.isfinite(force))
    assert law._table._error <= 1e-10


def test_first_integral_illinois_steps_over_missing_values():
    """The compacted Illinois iteration: a root bracketed where part of the bracket has no value (NaN: no
    solution there) is found to rounding, with P at the root; points already at a root are not iterated."""
    root = np.array([0.3, 0.55, 0.7, 0.2])

    def f(x, idx):
        r = root[idx]
        v = np.where(x < r + 0.2, np.tanh(3.0 * (x - r)), np.nan)   # no value beyond r + 0.2
        return v, 2.0 + x

    lo, hi = np.zeros(4), np.ones(4)
    flo, fhi = np.tanh(-3.0 * root), np.array([1.0, 1.0, 1.0, 1.0])
    flo[3] = 0.0   # already at its root: lo is returned
    x, fx, P = pbf._illinois(f, lo, hi, flo, fhi, 2.0 + lo, 2.0 + hi, 60)
    assert np.allclose(x[:3], root[:3], rtol=0, atol=1e-12)
    assert x[3] == 0.0 and fx[3] == 0.0
    assert np.allclose(P[:3], 2.0 + root[:3], rtol=1e-13, atol=0)
