"""Poisson-Boltzmann laws reusing what an earlier law solved (issue 28's fit speed), and the plate energy's accuracy.

A law posing the same reduced problem shares the table; a nearby one starts each gap's solve from the earlier
solution (a warm start). Either way the results must be those of the law alone, to the table's accuracy.
"""
import pickle
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.fitting import DLVOModel
from afm_ehd.measurements import StaticForceLaw
from afm_ehd.physics import _pb_first_integral as pbf
from afm_ehd.physics.poisson_boltzmann import PoissonBoltzmann

LAM = 5e-9
GAPS = LAM * np.geomspace(1e-3, 30.0, 400)


def pb(pot, reg, lam=LAM):
    return PoissonBoltzmann(potential=pot, regulation=reg, debye_length=lam)


def rel_diff(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12 * np.max(np.abs(b)))))


def test_same_reduced_problem_shares_the_table_and_gives_the_law_alone():
    """Another Debye length with the same potentials (a fit's screening step) shares the table: nothing is
    solved again, and the results are those of a fresh law to rounding (the table is extended downwards as
    the new law asks)."""
    first = pb((0.05, -0.02), 0.4)
    first.derjaguin_force(GAPS[GAPS > 0.2 * LAM], 5e-6)       # built down to 0.2 Debye lengths only
    other = pb((0.05, -0.02), 0.4, lam=7e-9)
    assert other.reusing(first) is other
    assert other._table is first._table and other._different is first._different
    h = 7e-9 / LAM * GAPS
    fresh = pb((0.05, -0.02), 0.4, lam=7e-9)
    # (the extension's panels are solved in a call of their own: collocation's Newton, which stops when all
    # gaps of a call have converged, leaves differences of ~1e-14 in P, 1e-12 in its series' derivative)
    for f, tol in (("pressure", 1e-13), ("energy_per_area", 1e-13), ("dpressure_dgap", 2e-12)):
        assert rel_diff(getattr(other, f)(h), getattr(fresh, f)(h)) <= tol, f
    # a different reduced problem shares nothing; a law that solved already is left alone
    third = pb((0.05, -0.021), 0.4).reusing(first)
    assert third._table is not first._table
    fresh.reusing(first)
    assert fresh._table is not first._table
    with pytest.raises(TypeError, match="PoissonBoltzmann"):
        fresh.reusing(ae.DoubleLayer(0.05, debye_length=LAM))


def test_warm_start_from_a_nearby_law_gives_the_law_alone():
    """A chain of warm starts (each law from the one before, steps 1e-8 to 5 %) over CR/CR, CP/CR, CC/CP
    and high opposite potentials: pressure and energy as a fresh law's to 1e-11 at 1e-3..30 Debye lengths.
    The last step of the high-potential chain once accepted P 41 % off at 0.0066 Debye lengths: Newton's
    inversion on the regulating surface stalled far from its level and still reported a point."""
    chains = [
        [((0.05, -0.02), 0.4), ((0.05 * (1 + 1.5e-8), -0.02), 0.4), ((0.052, -0.021), 0.43), ((0.05, -0.02), 0.38)],
        [((0.06, -0.02), (0.0, 0.3)), ((0.0601, -0.0201), (0.0, 0.31))],
        [((0.06, 0.02), (1.0, 0.0)), ((0.0601, 0.02), (1.0, 0.0))],
        [((0.25, -0.25), (0.2, 0.9)), ((0.2500000021384446, -0.24999999887513433), (0.19999999915519895, 0.9000000014579538)),
         ((0.24997728049375215, -0.2500109597141052), (0.20000597895531336, 0.8999797520215267)),
         ((0.24651974531547038, -0.24943598542309728), (0.1973737332252195, 0.9030042306770405))],
    ]
    for chain in chains:
        prev = pb(*chain[0])
        prev.pressure(GAPS)
        for pot, reg in chain[1:]:
            warm = pb(pot, reg).reusing(prev)
            cold = pb(pot, reg)
            for f in ("pressure", "energy_per_area"):
                assert rel_diff(getattr(warm, f)(GAPS), getattr(cold, f)(GAPS)) <= 1e-11, (pot, reg, f)
            prev = warm


def test_a_tiny_step_is_solved_from_the_warm_start_alone():
    """A forward-difference step (1.5e-8) solves every node from the previous solutions: no samples (grid)."""
    prev = pb((0.05, -0.02), 0.4)
    prev.derjaguin_force(GAPS[GAPS > 0.2 * LAM], 5e-6)
    warm = pb((0.05 * (1 + 1.5e-8), -0.02), 0.4).reusing(prev)
    warm.derjaguin_force(GAPS[GAPS > 0.2 * LAM], 5e-6)
    assert warm._different._first._grids == [None, None]
    cold = pb((0.05 * (1 + 1.5e-8), -0.02), 0.4)
    assert rel_diff(warm.pressure(GAPS), cold.pressure(GAPS)) <= 1e-12


def test_first_integral_warm_start_is_refused_for_other_kinds_of_surfaces():
    start = pbf.FirstIntegral((2.0, 0.4), (-1.0, 0.4))
    start(np.array([0.5, 1.0]))
    other = pbf.FirstIntegral((2.0, 0.0), (-1.0, 1.0), start=start)   # CP/CC lines: nothing to start from
    assert other._warm == [None, None]
    with pytest.raises(TypeError, match="FirstIntegral"):
        pbf.FirstIntegral((2.0, 0.4), (-1.0, 0.4), start="warm")


def test_plate_energy_far_out_against_a_quadrature_of_direct_solves():
    """W(h) = int_h^inf Pi far out, where e^-d falls by e^-8 across a panel: the polynomial through the
    integrand's nodes that was integrated before left W 5e-8 (16.9 Debye lengths) to 4e-5 (22) off; now
    Gauss-Legendre on the series times the exact exponential. Reference: Gauss-Legendre on direct solves."""
    law = pb((0.1, 0.0), (0.0, 1.0))
    table = law._get_table(np.array([1e-4]))
    x, w = np.polynomial.legendre.leggauss(60)
    for d0, tol in ((3.0, 1e-12), (11.9, 1e-11), (16.9, 1e-10), (22.0, 1e-8)):
        edges = np.append(np.arange(d0, table.d_hi, 1.0), table.d_hi)
        tot = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            dd = 0.5 * (a + b) + 0.5 * (b - a) * x
            tot += 0.5 * (b - a) * np.sum(w * law._solve(dd)[0])
        ref = tot + table.amplitude * np.exp(-table.d_hi)
        assert abs(table.energy(np.array([d0]))[0] / ref - 1) <= tol, d0
    # and continuous where the weak-overlap tail takes over (the jump was 1.9e-12 at 60 mV, constant potential)
    table = pb(0.06, 0.0)._get_table(np.array([1e-4]))
    d = table.d_hi * (1 - 1e-12)
    assert abs(table.energy(np.array([d]))[0] / (table.amplitude * np.exp(-d)) - 1) <= 2e-13


def test_fit_model_keeps_recent_laws_and_a_copy_starts_empty():
    """The DLVO model's terms keep the last laws by reduced problem: a change of A or the offset shares the
    table, the prediction is that of a fresh law's; a pickled model starts with none."""
    D = np.linspace(0.2 * LAM, 8 * LAM, 200)
    data = StaticForceLaw(D, np.zeros_like(D), np.full_like(D, 1e-12), "binned", 5e-6, curve="x")
    model = DLVOModel(double_layer="poisson_boltzmann", two_potentials=True)
    values = dict(A=1e-20, psi_probe=0.05, psi_wall=-0.02, regulation=0.4, debye_length=LAM, offset=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        first = model.predict(values, data)
        laws = [model.terms.build({**values, "A": 2e-20}), model.terms.build(values)]
        again = model.predict({**values, "A": 1.1e-20, "offset": 1e-10}, data)
    assert laws[0][1]._table is laws[1][1]._table
    assert len(model.terms._recent) == 1
    fresh = DLVOModel(double_layer="poisson_boltzmann", two_potentials=True)
    assert np.array_equal(first, fresh.predict(values, data))
    assert rel_diff(again, fresh.predict({**values, "A": 1.1e-20, "offset": 1e-10}, data)) <= 1e-13
    copy = pickle.loads(pickle.dumps(model))
    assert len(copy.terms._recent) == 0 and copy.terms._recent.size == model.terms._recent.size
