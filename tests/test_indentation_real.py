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


# -- the same fit range -----------------------------------------------------------------------------------------
# benchmarks/against_nanite.py, nanite 4.2.3: the window of indentation [-2 um, d/2] about our estimated contact
# point (d = 132.05 nm, the whole fit's deepest indentation of spot3), given to nanite as the same absolute range of
# tip positions [est - d/2, est + 2 um]: 840 samples for both.
SPOT3_HALF_DEPTH = 1.3205302082738455e-07 / 2
#: nanite on that window: E, its SE, contact point, its SE, sum of squares [N^2]
NANITE_SPOT3_WINDOW = (10976.454849992722, 178.9011228002418, 1.803975672610784e-05, 6.231362087212936e-10,
                       4.872895740780868e-19)
#: nanite's range_type="relative cp" with the same (-d/2, 2 um) range: its window follows its *fitted* contact
#: point (four passes); E, SE, contact point, the final window's tip positions xmin, xmax [m]
NANITE_SPOT3_RELATIVE_CP = (8517.686572983688, 214.9156427923251, 1.80467861959817e-05, 1.7980174690602144e-05,
                            2.0045137646719105e-05)


def _sum_of_squares(res, curve):
    from afm_ehd.analysis.indentation import indentation_data

    return res.chisqr * indentation_data(curve).force_se ** 2  # residuals are (model - F) / force_se


def test_fit_range_agrees_with_nanite_on_the_same_samples():
    c = _curve("fmt-jpk-fd_spot3-0192.jpk-force", 0)
    res = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, SPOT3_HALF_DEPTH))
    E, E_se, cp, cp_se, ss = NANITE_SPOT3_WINDOW
    assert res.result.ndata == 840
    assert abs(res.values["E"] - E) < 0.1 * E_se
    assert abs(res.values["contact_point"] - cp) < 0.1 * cp_se
    assert res.stderr["E"] == pytest.approx(E_se, rel=0.01)
    assert _sum_of_squares(res, c) <= ss * (1 + 1e-6)
    # the shallow window reads a quarter less than the whole approach (14742 Pa): spot3 stiffens with depth
    assert res.values["E"] < 0.8 * NANITE_HERTZ_PARA[0][2]


def test_nanite_relative_cp_differs_by_where_its_window_sits():
    # nanite re-centres the window on its fitted contact point, ours stays where the estimate put it (so the
    # objective does not jump during the fit). On spot3 nanite's window ends 17 nm shallower than ours; E of this
    # depth-dependent curve moves 14 SE with it. Fitted on nanite's final samples ours is nanite's.
    from afm_ehd.analysis.indentation import estimate_contact_point, indentation_data

    c = _curve("fmt-jpk-fd_spot3-0192.jpk-force", 0)
    E, E_se, cp, xmin, xmax = NANITE_SPOT3_RELATIVE_CP
    ours = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, SPOT3_HALF_DEPTH))
    assert abs(ours.values["E"] - E) > 10 * E_se
    d = indentation_data(c)
    m = (d.tip_position >= xmin) & (d.tip_position <= xmax)
    same = fit_indentation(c, "hertz", radius=10e-6, nu=0.5,
                           data=d.window(m, start=estimate_contact_point(d, "piecewise", exponent=1.5)))
    assert same.result.ndata == 836
    assert abs(same.values["E"] - E) < 0.1 * E_se
    assert abs(same.values["contact_point"] - cp) < 0.1 * same.stderr["contact_point"]


#: nanite on the same window of the QI curves [0..2] (half their 64, 36, 52 nm depth): its starting contact point,
#: estimated on the whole curve, lies outside the window, every window sample is baseline at the start, E has no
#: gradient and nanite stops at its start value 3000 Pa without standard errors (sum of squares [N^2]).
NANITE_QI_WINDOW_SS = {0: (6.43429822528256e-08, 5.083096049651027e-20),
                       1: (3.5547560817151386e-08, 4.2197839027853125e-20),
                       2: (5.155519925288875e-08, 4.3810063973107615e-20)}


@pytest.mark.parametrize("index", sorted(NANITE_QI_WINDOW_SS))
def test_fit_range_on_shallow_qi_curves_beats_nanite_stuck_at_its_start(index):
    depth, ss = NANITE_QI_WINDOW_SS[index]
    c = _curve("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", index)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, depth / 2))
    assert _sum_of_squares(res, c) < 0.95 * ss
    assert res.stderr["E"] > 0 and res.values["E"] != pytest.approx(3000.0, rel=1e-3)


def test_qi3_window_lower_minima_run_to_a_degenerate_soft_contact_so_no_multistart_is_offered():
    # nanite's 18 Pa on QI[3]'s window (contact point 255 nm farther out, a 0.09 % lower sum of squares than our
    # 788 Pa) is one of several local minima; started there our fit finds it too, and the sum of squares keeps falling
    # towards the window's far end, where every sample is "in contact" and a ~1 Pa Hertz curve models the baseline's
    # curvature: a multi-start over the contact point would pick that, not a better E (docs/indentation.md)
    c = _curve("fmt-jpk-fd_2020.02.07-16.29.05.036.jpk-qi-data", 3)
    depth = 6.577908140605034e-08  # of the whole-approach fit
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, depth / 2))
        x0 = ours.values["contact_point"]
        nanites = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, depth / 2),
                                  values={"contact_point": x0 + 255e-9, "E": 100.0})
        far = fit_indentation(c, "hertz", radius=10e-6, nu=0.5, fit_range=(-2e-6, depth / 2), identifiability=False,
                              values={"contact_point": {"value": x0 + 1.5e-6, "vary": False}, "E": 300.0})
    assert ours.values["E"] == pytest.approx(788, rel=0.01) and ours.result.ndata == 293
    assert nanites.values["E"] == pytest.approx(18.4, rel=0.02)
    assert nanites.values["contact_point"] - x0 == pytest.approx(255e-9, abs=2e-9)
    ss = _sum_of_squares(ours, c)
    assert 0.998 * ss < _sum_of_squares(nanites, c) < ss  # lower, by 0.09 %
    assert far.values["E"] < 2.0 and _sum_of_squares(far, c) < 0.97 * ss


def test_against_live_nanite_when_installed():
    # runs only where nanite (GPL-3, not a dependency) is installed: the recorded numbers above, recomputed
    nanite = pytest.importorskip("nanite")
    path = os.path.join(DATA, "fmt-jpk-fd_spot3-0192.jpk-force")
    idnt = nanite.IndentationGroup(path)[0]
    idnt.apply_preprocessing(["compute_tip_position"])
    params = idnt.get_initial_fit_parameters(model_key="hertz_para")
    params["R"].set(value=10e-6, vary=False)
    params["nu"].set(value=0.5, vary=False)
    params["baseline"].set(vary=True)
    idnt.fit_model(model_key="hertz_para", params_initial=params, range_x=(0, 0), range_type="absolute",
                   x_axis="tip position", y_axis="force", segment="approach", weight_cp=False)
    p = idnt.fit_properties["params_fitted"]
    res = fit_indentation(_curve("fmt-jpk-fd_spot3-0192.jpk-force", 0), "hertz", radius=10e-6, nu=0.5)
    assert abs(res.values["E"] - p["E"].value) < 0.1 * p["E"].stderr
    assert abs(res.values["contact_point"] - p["contact_point"].value) < 0.1 * p["contact_point"].stderr
