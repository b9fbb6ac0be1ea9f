"""The README section "From force curves to force laws" runs as written (its Python blocks, in order, one namespace)."""
import os
import re

import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..")


def test_force_curve_section_runs(monkeypatch):
    pytest.importorskip("afmformats")
    import matplotlib.pyplot as plt

    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        text = fh.read()
    start = text.index("## From force curves to force laws")
    end = text.index("\n## ", start + 10)
    blocks = re.findall(r"```python\n(.*?)```", text[start:end], re.S)
    assert blocks
    monkeypatch.chdir(ROOT)
    env = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), env)
    assert env["fit"].values["debye_length"] > 0 and not env["hysteresis"].significant
    plt.close("all")
