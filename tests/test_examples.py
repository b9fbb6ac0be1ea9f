"""The shipped example data and notebook work as documented."""
import json
import os

import matplotlib
import pandas as pd
import pytest

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus

ROOT = os.path.join(os.path.dirname(__file__), "..")


def test_example_recording_matches_linear_response():
    rec = pd.read_csv(os.path.join(ROOT, "example_data", "small_oscillation.csv"))
    assert list(rec.columns) == ["time", "apex_height", "force"]
    fit = complex_modulus(rec, frequency=1e3, discard_transient=True)
    lin = ae.linear_response(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6), [20e-9], [1e3]).iloc[0]
    mag = abs(complex(lin.G_storage, lin.G_loss))
    assert abs(fit.G_storage - lin.G_storage) < 1e-2 * mag
    assert abs(fit.G_loss - lin.G_loss) < 1e-2 * mag


@pytest.mark.slow  # run by .ci/run's notebook step, outside the 5-minute default run
def test_quickstart_notebook_runs(monkeypatch):
    matplotlib.use("Agg")
    with open(os.path.join(ROOT, "notebooks", "quickstart.ipynb")) as fh:
        nb = json.load(fh)
    monkeypatch.chdir(os.path.join(ROOT, "notebooks"))
    env = {}
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":  # IPython magics (%matplotlib inline) are the notebook's, not Python
            source = "".join(cell["source"])  # a list of lines or one string, as nbformat saved it
            code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("%"))
            exec(compile(code, "quickstart.ipynb", "exec"), env)
    assert "fit" in env and env["fit"].G_loss > 0
    # the saved notebook shows its figure (a reader on GitHub or the site sees the stored outputs)
    assert any("image/png" in out.get("data", {}) for cell in nb["cells"] for out in cell.get("outputs", []))
