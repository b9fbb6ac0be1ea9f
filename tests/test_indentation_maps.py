"""Force maps of indentation fits: E, height and adhesion on the grid, failed cells kept, the figure written."""
import numpy as np
import pytest

from afm_ehd.analysis.indentation import IndentationMap, fit_indentation_map
from afm_ehd.measurements import ForceCurve, ForceMap
from afm_ehd.physics import indentation as laws

from test_indentation_analysis import R, ZC, synthetic

NX, NY = 4, 3


def _cell(ix, iy):
    """E 5 kPa, 20 kPa on the diagonal; the sample surface 50 nm higher per x step (a tilted sample)."""
    E = 2e4 if ix == iy else 5e3
    c = synthetic(laws.HertzParaboloid(R, E, 0.5), noise=1e-13, n_far=300, n_contact=300, seed=3 * ix + 7 * iy)
    z = c["base_height"] + 50e-9 * ix
    if (ix, iy) == (3, 0):  # a curve that stops short of the surface: never in contact
        keep = np.flatnonzero(c["base_height"] > ZC)
        cols = {"base_height": z[keep], "force": c["force"][keep], "segment": np.asarray(c["segment"])[keep]}
    else:
        cols = {"base_height": z, "force": c["force"], "segment": c["segment"]}
    return ForceCurve(cols, {"spring_constant": 0.05, "source_file": "synthetic", "grid_index": (ix, iy)}), E


@pytest.fixture(scope="module")
def fitted():
    cells = [_cell(ix, iy) for iy in range(NY) for ix in range(NX)]
    fmap = ForceMap([c for c, _ in cells], shape=(NX, NY))
    return fit_indentation_map(fmap, "hertz", radius=R, identifiability=False), cells


def test_map_recovers_E_and_the_topography_and_keeps_the_failed_cell(fitted):
    m, cells = fitted
    assert isinstance(m, IndentationMap) and m.shape == (NX, NY) and m.fitted == NX * NY - 1
    E = m.grid("E")
    assert E.shape == (NY, NX) and E.mask[0, 3] and E.count() == NX * NY - 1
    truth = np.array([[2e4 if ix == iy else 5e3 for ix in range(NX)] for iy in range(NY)])
    np.testing.assert_allclose(E[~E.mask], truth[~E.mask], rtol=1e-4)
    # the contact point moves with the sample surface: 50 nm per x step, none along y
    h = m.grid("height")
    want = 50e-9 * np.arange(NX)[None, :].repeat(NY, 0)
    np.testing.assert_allclose(h[~h.mask], (want - want[~h.mask].min())[~h.mask], atol=1e-11)
    row = m.table[(m.table.ix == 3) & (m.table.iy == 0)].iloc[0]
    assert row["error"].startswith("NoContactError")


def test_map_plot_and_bad_input(fitted, tmp_path):
    m, cells = fitted
    fig = m.plot(path=tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 10_000 and len(fig.axes) >= 4  # 3 images, colour bars, histogram
    with pytest.raises(ValueError, match="no column 'psi' in the map's table"):
        m.grid("psi")
    plain = synthetic()
    with pytest.raises(ValueError, match="has no metadata.grid_index: not a force-map curve"):
        fit_indentation_map([plain], radius=R)
    with pytest.raises(ValueError, match=r"grid_index \(1, 2\) lies outside shape = \(1, 1\)"):
        fit_indentation_map([cells[NX * 2 + 1][0]], radius=R, shape=(1, 1))


def test_masked_cells_hold_nan_not_uninitialised_memory(fitted):
    # masked_all left garbage under the mask: the plot's unit factor overflowed on it now and then
    m, _ = fitted
    for column in ("E", "height"):
        g = m.grid(column)
        assert g.mask.any() and np.all(np.isnan(g.data[g.mask])), column
