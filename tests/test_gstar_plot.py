"""G* fits' plot on a table from afm-ehd modulus: frequencies estimated per recording differ in their last digits."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import afm_ehd as ae  # noqa: E402
from afm_ehd.analysis.fitting import GStarData, GStarModel  # noqa: E402


def _table():
    gaps = np.geomspace(5e-9, 50e-9, 6)
    df = ae.linear_response(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticHalfSpace(1e6, 0.45), gaps, [100.0, 1e3])
    # what complex_modulus reports: each recording's own frequency estimate
    jitter = 1 + 1e-5 * np.random.default_rng(0).standard_normal(len(df))
    err = 0.01 * np.hypot(df.G_storage, df.G_loss)
    return GStarData(df.gap, df.frequency * jitter, df.G_storage, df.G_loss, err, err)


def test_frequency_groups_gather_the_nominal_frequencies():
    data = _table()
    assert data.frequencies.size == 12  # one distinct value per row
    groups = data.frequency_groups()
    assert [round(f) for f, _ in groups] == [100, 1000]
    assert [int(m.sum()) for _, m in groups] == [6, 6]


def test_plot_draws_one_entry_and_one_model_line_per_frequency():
    data = _table()
    fig = Figure()
    axes = fig.subplots(2, 1)
    values = {"E": 1e6, "nu": 0.45, "viscosity": 0.1, "offset": 0.0}
    GStarModel(radius=10e-6, wall="half_space").plot(axes, data, values)
    labels = axes[0].get_legend_handles_labels()[1]
    assert len(labels) == 4  # G' and G'' at 100 Hz and 1 kHz (36 entries with exact-frequency groups)
    lines = [ln for ln in axes[0].get_lines() if ln.get_linestyle() in ("-", "--") and len(ln.get_xdata()) > 1]
    assert len(lines) >= 4 and all(len(ln.get_xdata()) == 6 for ln in lines[:4])
