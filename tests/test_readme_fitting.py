"""The README section "Fitting measurements" runs as written, top to bottom, on the shipped data."""
import os
import re
import shutil
import warnings

import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..")


def section_blocks(title):
    with open(os.path.join(ROOT, "README.md")) as fh:
        text = fh.read()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return re.findall(r"```python\n(.*?)```", text[start:end if end > 0 else None], re.S)


def test_fitting_section_runs(tmp_path, monkeypatch):
    blocks = section_blocks("Fitting measurements")
    assert len(blocks) == 3
    os.makedirs(tmp_path / "example_data")
    shutil.copy(os.path.join(ROOT, "example_data", "gstar_table.csv"), tmp_path / "example_data")
    shutil.copy(os.path.join(ROOT, "example_data", "synthetic_dlvo_curve.h5"), tmp_path / "example_data")
    monkeypatch.chdir(tmp_path)
    env = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the documented examples raise no warning
        exec(compile(blocks[0], "README.md (fit)", "exec"), env)
        # the shipped table: E = 0.5 MPa, nu = 0.4, offset 1.5 nm
        res = env["result"]
        for name, truth in (("E", 0.5e6), ("nu", 0.4), ("offset", 1.5e-9)):
            assert abs(res.values[name] - truth) < 3 * res.stderr[name], name
        assert (tmp_path / "fit.png").exists()
        env2 = {}
        exec(compile(blocks[1], "README.md (global fit)", "exec"), env2)
        res2 = env2["result"]
        assert abs(res2.values["E"] - 1e6) < 3 * res2.stderr["E"]
        assert abs(res2.values["offset_spot2"] + 1e-9) < 3 * res2.stderr["offset_spot2"]
        env3 = {}
        exec(compile(blocks[2], "README.md (force curve)", "exec"), env3)
        res3 = env3["result"]
        # the shipped curve: A = 1e-20 J, psi = 40 mV, Debye length 10 nm (truth.json of the generator)
        for name, truth in (("A", 1e-20), ("psi", 0.04), ("debye_length", 10e-9)):
            assert abs(res3.values[name] - truth) < 3 * res3.stderr[name], name
        assert res3.identifiability.rank == 4
        assert (tmp_path / "curve_fit.png").exists()
