"""What a newcomer sees first: readable fit summaries, progress bars and figures (issue 14)."""
import io
from pathlib import Path

import numpy as np
import pandas as pd

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.results.result import _plot_branches
from afm_ehd.solvers._progress import time_progress_bar
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parent.parent


def test_print_fit_shows_scalars_not_arrays():
    fit = complex_modulus(pd.read_csv(ROOT / "example_data" / "small_oscillation.csv"), frequency=1e3,
                          discard_transient=True)
    text = str(fit)
    assert text == repr(fit)
    assert "covariance" not in text and "array" not in text and "\n" not in text
    assert f"{fit.G_storage:.5g}" in text and f"{fit.G_loss:.5g}" in text and "N/m" in text


def test_progress_bar_shows_percent_and_seconds():
    bar = time_progress_bar(1.000029493)
    bar.fp = io.StringIO()  # render into a string instead of the terminal
    bar.update(0.0075002212)
    line = bar.format_meter(**bar.format_dict)
    bar.close()
    assert "1%" in line and "t = 0.0075 of 1 s" in line
    assert "0.0075002212" not in line and "1.000029493" not in line


def _branches(z):
    fig = Figure()
    ax = fig.subplots()
    x = np.asarray(z)
    _plot_branches(ax, z, x, -x)
    return ax


def test_force_gap_loop_marks_approach_and_retract():
    t = np.linspace(0, 2 * np.pi, 101)
    ax = _branches(50e-9 + 45e-9 * np.cos(t))
    labels = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]
    assert labels == ["approach (gap closing)", "retract (gap opening)"]
    colours = {line.get_label(): line.get_color() for line in ax.get_lines()}
    assert colours["approach (gap closing)"] != colours["retract (gap opening)"]
    assert len(ax.texts) == 2  # one arrow per branch, giving the sense of travel


def test_pure_approach_has_one_branch():
    ax = _branches(np.linspace(50e-9, 10e-9, 30))
    assert [line.get_label() for line in ax.get_lines()] == ["approach (gap closing)"]


def test_result_plot_uses_the_branches():
    scene = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(50e-9, 20e-9, 10.0))
    fig = ae.simulate(scene, samples=60).plot()
    ax = fig.axes[2]
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {"approach (gap closing)",
                                                                   "retract (gap opening)"}
