"""Hertz fits on real soft-sample curves (tests/data, from afmformats' test data; LICENSE-afmformats) against
nanite's ``hertz_para`` on the same curve, radius, nu and range: a published peer reference.

The reference numbers were produced with nanite 4.2.3 (https://github.com/AFM-analysis/nanite, GPL-3; only its
numbers are used here, no code) with

    IndentationGroup(path)[i].apply_preprocessing(["compute_tip_position"])
    params = hertz_para defaults; baseline free; R = 10e-6 m; nu = 0.5 fixed;
    contact_point and E started from get_initial_fit_parameters("hertz_para")
    fit_model(model_key="hertz_para", range_x=(0, 0), range_type="absolute", x_axis="tip position",
              y_axis="force", segment="approach", weight_cp=False)

i.e. the whole approach, unweighted, constant baseline, contact point free -- the objective our default fit
minimises too (one force standard error for every sample). Both therefore find the same least-squares minimum;
what is left is where each minimiser stops on a flat objective. So E and the contact point must agree within a
tenth of their standard errors, and the standard errors (both from the Jacobian at the minimum, scaled by the
reduced chi-square) within 1 %. nanite's own test suite (tests/test_fit_base.py) quotes the contact point
1.802931023582261e-05 m for the first curve, with a 2e-10 m tolerance.
"""
import os
import warnings

import pytest

pytest.importorskip("afmformats")

from afm_ehd.io import read_curves  # noqa: E402
from afm_ehd.analysis.indentation import fit_indentation  # noqa: E402

DATA = os.path.join(os.path.dirname(__file__), "data")
NANITE_VERSION = "4.2.3"
#: file, curve index, nanite's E [Pa], its SE, contact point [m], its SE, baseline [N]
NANITE_HERTZ_PARA = [
    ("fmt-jpk-fd_spot3-0192.jpk-force", 0, 14738.892552475281, 66.93754320182562, 1.802932413240635e-05,
     2.8881408457787144e-10, -4.806720996321774e-10),
    ("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", 0, 992.0885395241532, 201.48102077797262,
     3.4547752347474207e-06, 6.461140581344399e-09, -1.1551439086709781e-10),
    ("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", 1, 2482.6835810654643, 571.6421289598755,
     3.4231585707815187e-06, 4.121871283366759e-09, -1.1980378056697909e-10),
    ("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", 2, 1210.6446899948448, 279.670432096445,
     3.4519470219881937e-06, 5.921837100076758e-09, -1.2019712650599475e-10),
    ("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", 3, 836.5452287258073, 183.84960066206983,
     3.4581026604626425e-06, 7.1444291005843605e-09, -1.2018120655350533e-10),
]

_cache = {}


def _curve(name, index):
    if name not in _cache:
        _cache[name] = read_curves(os.path.join(DATA, name))
    return _cache[name][index]


@pytest.mark.parametrize("name,index,E,E_se,cp,cp_se,baseline", NANITE_HERTZ_PARA,
                         ids=[f"{n[:18]}[{i}]" for n, i, *_ in NANITE_HERTZ_PARA])
def test_hertz_agrees_with_nanite_hertz_para(name, index, E, E_se, cp, cp_se, baseline):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the QI curves barely reach contact: identifiability warnings are expected
        res = fit_indentation(_curve(name, index), "hertz", radius=10e-6, nu=0.5)
    v, s = res.values, res.stderr
    assert abs(v["E"] - E) < 0.1 * E_se
    assert abs(v["contact_point"] - cp) < 0.1 * cp_se
    assert abs(v["baseline"] - baseline) < 0.1 * s["baseline"]
    assert s["E"] == pytest.approx(E_se, rel=0.01)
    assert s["contact_point"] == pytest.approx(cp_se, rel=0.01)
    if index == 0 and name.startswith("fmt-jpk-fd_spot3"):
        assert v["contact_point"] == pytest.approx(1.802931023582261e-05, abs=2e-10)  # nanite's own test value


@pytest.mark.slow  # reading three more instrument files takes 1.5-3 s; the default run keeps the nanite comparison
def test_every_real_curve_fits_or_fails_with_a_named_error():
    # the creep-compliance gel and the stress-relaxation cell (nanite reads neither) fit on their approach; the
    # other files' outcomes are pinned so a change in the estimators or the reader shows
    from afm_ehd.analysis.indentation import fit_indentation_table

    meta = {"spring_constant": 0.05, "sensitivity": 50e-9}
    files = {"fmt-jpk-cc_pr14-polymergel-2021.06.30.jpk-force": ({}, 994.0),
             "fmt-jpk-sr_cell1-0008.jpk-force": ({}, 573.4)}
    for name, (opts, E) in files.items():
        curves = read_curves(os.path.join(DATA, name), **opts)
        row = fit_indentation_table([curves[0]], radius=10e-6).iloc[0]
        assert row["error"] == "", (name, row["error"])
        assert row["E"] == pytest.approx(E, rel=0.01), name
    curves = read_curves(os.path.join(DATA, "fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv"), **meta)
    row = fit_indentation_table([curves[0]], radius=10e-6).iloc[0]
    assert row["error"] == "" and row["E"] > 0  # uncalibrated: k and the sensitivity are made up


def test_map_table_carries_the_grid_cells():
    from afm_ehd.analysis.indentation import fit_indentation_table

    name = "fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data"
    curves = [_curve(name, i) for i in range(4)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = fit_indentation_table(curves, radius=10e-6)
    assert list(zip(table["ix"], table["iy"])) == [(0, 0), (1, 0), (2, 0), (3, 0)]
    ref = {i: E for n, i, E, *_ in NANITE_HERTZ_PARA if n == name}
    for i, E in ref.items():
        assert table["E"][i] == pytest.approx(E, rel=2e-3)
