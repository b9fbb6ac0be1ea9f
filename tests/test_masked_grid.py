"""Maps start from one helper, afm_ehd._core.arrays.masked_grid: every cell masked and holding NaN.

np.ma.masked_all left uninitialised memory under the mask, and arithmetic on a whole grid (a plot's unit
factor) overflowed on it now and then (issue 32; docs/indentation.md failed a CI run on it)."""
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from afm_ehd._core.arrays import masked_grid
from afm_ehd.analysis.microrheology import Indenter, analyse_map, parameter_maps, synthetic_curve
from afm_ehd.batch.maps import map_grid
from afm_ehd.measurements import ForceMap
from afm_ehd.physics.viscoelasticity import Zener

PACKAGE = Path(__file__).resolve().parents[1] / "afm_ehd"


def _nan_under_mask(g):
    return bool(g.mask.any()) and bool(np.all(np.isnan(g.data[g.mask])))


def test_masked_grid_is_all_masked_nan_with_masked_alls_other_properties():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # arithmetic on the masked cells raises nothing (NaN, not garbage)
        g = masked_grid((3, 4))
        assert g.shape == (3, 4) and g.dtype == np.float64 and g.mask.shape == (3, 4) and g.mask.all()
        assert np.all(np.isnan(g.data))
        ref = np.ma.masked_all((3, 4))
        assert g.fill_value == ref.fill_value and np.ma.count(g) == np.ma.count(ref) == 0
        g[1, 2] = 5.0
        assert np.ma.count(g) == 1 and g[1, 2] == 5.0 and np.isnan(g.data[0, 0])
        assert np.ma.is_masked((1e30 * g)[0, 0]) and float((1e3 * g).sum()) == 5e3


def test_the_maps_hold_nan_in_their_masked_cells():
    truth = Zener(1e3, 8e3, 0.005)
    sphere = Indenter("paraboloid", radius=10e-6)
    curves = [synthetic_curve(truth, sphere, indentation=300e-9, seed=i, index=i, grid_index=(i % 2, i // 2),
                              frequencies=(3.0, 10.0, 30.0, 100.0, 300.0)) for i in range(3)]
    fmap = ForceMap(curves, (2, 2))  # cell (1, 1) has no curve
    assert _nan_under_mask(fmap.grid(np.arange(3.0)))
    tab = analyse_map(fmap, sphere, 0.5, contact_point_height=1e-6)
    pm = parameter_maps(tab, "zener", "E")
    assert all(_nan_under_mask(pm[k]) for k in ("tau", "tau_se", "redchi"))
    table = pd.DataFrame({"grid_x": [0, 1, 0], "grid_y": [0, 0, 1], "status": ["ok", "failed", "ok"],
                          "psi": [0.01, None, 0.02], "grid_nx": 2, "grid_ny": 2})
    g = map_grid(table, "psi")
    assert _nan_under_mask(g) and g.count() == 2
    # (IndentationMap.grid: tests/test_indentation_maps.py::test_masked_cells_hold_nan_not_uninitialised_memory)


def test_masked_all_is_not_used_in_the_package():
    found = [f"{p.relative_to(PACKAGE)}:{i}" for p in sorted(PACKAGE.rglob("*.py"))
             for i, line in enumerate(p.read_text().splitlines(), 1)
             if re.search(r"\bmasked_all\s*\(", line)]
    assert not found, found
