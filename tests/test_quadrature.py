"""Cached quadrature rules: numpy's Gauss-Legendre rule to the last bit, computed once per order, and
read-only so that no caller can change the rule every later caller gets."""
import numpy as np
import pytest
from numpy.polynomial import legendre

from afm_ehd.numerics import quadrature as quad


@pytest.mark.parametrize("n", [1, 2, 7, 16, 153])
def test_gauss_legendre_unit_is_leggauss_on_the_unit_interval(n):
    x, w = legendre.leggauss(n)
    u, v, wu = quad.gauss_legendre_unit(n)
    np.testing.assert_array_equal(u, 0.5 * (1.0 + x))
    np.testing.assert_array_equal(v, 0.5 * (1.0 - x))
    np.testing.assert_array_equal(wu, 0.5 * w)
    assert wu.sum() == pytest.approx(1.0, rel=1e-14)
    again = quad.gauss_legendre_unit(n)
    assert all(a is b for a, b in zip(again, (u, v, wu)))  # the cached objects, not a new rule


@pytest.mark.parametrize("rule, args", [(quad.gauss_legendre_unit, (12,)), (quad.tanh_sinh_unit, ()),
                                        (quad.gauss_lobatto_reference, (2,)),
                                        (quad.gauss_lobatto_reference, (9,)), (quad.gauss_reference, (9,))])
def test_cached_rules_are_read_only(rule, args):
    arrays = rule(*args)
    before = [a.copy() for a in arrays]
    for a in arrays:
        assert not a.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 0.5
        with pytest.raises(ValueError, match="read-only"):
            a *= 2.0
    for a, b in zip(rule(*args), before):
        np.testing.assert_array_equal(a, b)


def test_grid_reference_rule_cannot_be_changed_through_a_grid():
    from afm_ehd.numerics.grid import RadialGrid

    grid = RadialGrid(np.linspace(0.0, 1e-6, 5), order=8, kind="gauss")
    with pytest.raises(ValueError, match="read-only"):
        grid.reference_weights[0] = 0.0
    x, w = legendre.leggauss(8)
    np.testing.assert_array_equal(grid.reference_nodes, x)
    np.testing.assert_array_equal(grid.reference_weights, w)
