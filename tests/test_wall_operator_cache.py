"""WallOperatorCache: wall operators reused across runs that share a grid (rescaled for the modulus)."""
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.numerics.grid import RadialGrid
from afm_ehd.solvers import WallOperatorCache
from afm_ehd.solvers.time_domain import simulate

C = 1e-6


def _grid():
    # rebuilt per call, as each run rebuilds its grid: the cache must recognise equal grids
    return RadialGrid.stretched(C, 20 * C, order=8, kind="lobatto")


@pytest.mark.parametrize("wall, other", [
    (ae.ElasticHalfSpace(1e6, 0.45), ae.ElasticHalfSpace(3e6, 0.3)),  # 1/E* whatever nu
    (ae.ElasticLayer(1e6, 0.45, 2 * C), ae.ElasticLayer(4e6, 0.45, 2 * C)),  # 1/E at fixed nu, L
])
def test_other_modulus_is_a_rescaled_copy_of_the_built_operator(wall, other):
    cache = WallOperatorCache()
    first = cache.operator(wall, _grid())
    assert np.array_equal(first.matrix, wall.deflection_operator(_grid()).matrix)
    again = cache.operator(other, _grid())
    assert cache.stats == {"builds": 1, "reuses": 1}
    fresh = other.deflection_operator(_grid()).matrix
    assert np.abs(again.matrix - fresh).max() <= 1e-14 * np.abs(fresh).max()


def test_new_nu_or_grid_builds_and_reuses_the_grid_pieces():
    cache = WallOperatorCache()
    cache.operator(ae.ElasticLayer(1e6, 0.45, 2 * C), _grid())
    wall = ae.ElasticLayer(1e6, 0.3, 2 * C)
    op = cache.operator(wall, _grid())
    assert cache.stats == {"builds": 2, "reuses": 0}
    fresh = wall.deflection_operator(_grid()).matrix
    assert np.abs(op.matrix - fresh).max() <= 1e-14 * np.abs(fresh).max()
    coarse = RadialGrid.stretched(C, 10 * C, order=8, kind="lobatto")
    assert cache.operator(wall, coarse).matrix.shape == (coarse.size, coarse.size)
    assert cache.stats["builds"] == 3
    rigid = cache.operator(ae.RigidWall(), coarse)
    assert not np.any(rigid.matrix)


def test_grids_beyond_the_limit_are_dropped_with_their_operators():
    cache = WallOperatorCache(max_grids=1)
    wall = ae.ElasticHalfSpace(1e6, 0.45)
    cache.operator(wall, _grid())
    cache.operator(wall, RadialGrid.stretched(C, 10 * C, order=8, kind="lobatto"))
    cache.operator(wall, _grid())
    assert cache.stats == {"builds": 3, "reuses": 0}
    with pytest.raises(ValueError, match="max_grids"):
        WallOperatorCache(max_grids=0)


def test_simulate_with_a_cache_gives_the_same_run():
    def scene(E):
        return ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(E, 0.45),
                        ae.Approach(60e-9, 10e-9, 20e-6), ())
    cache = WallOperatorCache()
    for E in (1e6, 2e6):
        plain = ae.simulate(scene(E), preset="fast")
        cached = simulate(scene(E), preset="fast", operators=cache)
        assert np.abs(cached.force - plain.force).max() <= 1e-12 * np.abs(plain.force).max()
    assert cache.stats == {"builds": 1, "reuses": 1}
    with pytest.raises(TypeError, match="operators must be a WallOperatorCache"):
        simulate(scene(1e6), preset="fast", operators={})


def test_batch_worker_memo_serves_an_e_sweep_from_one_operator():
    from afm_ehd.batch.runner import DiscretisationMemo, execute

    def run(inputs, options):
        sc = ae.Scene(ae.Sphere(10e-6), ae.Fluid(1e-3), ae.ElasticHalfSpace(inputs["E"], 0.45),
                      ae.Approach(60e-9, 10e-9, 20e-6), ())
        return float(ae.simulate(sc, preset="fast").force.max())

    memo = DiscretisationMemo()
    out = [execute(run, {"E": E}, {}, memo) for E in (1e6, 3e6, 1e6)]
    assert [o["status"] for o in out] == ["ok", "ok", "ok"]
    # not rescaled (bitwise a fresh build, in any task order): the second modulus is built on the kept grid pieces
    assert memo.operators.stats == {"builds": 2, "reuses": 0} and len(memo.operators._parts) == 1
    assert [o["record"] for o in out[:2]] == [execute(run, {"E": E}, {}, None)["record"] for E in (1e6, 3e6)]
    with pytest.raises(TypeError, match="rescale"):
        WallOperatorCache(rescale=1)
