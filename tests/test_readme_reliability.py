"""The Python block of the README's "Reliability" section runs as written."""
import os
import re

ROOT = os.path.join(os.path.dirname(__file__), "..")


def reliability_blocks():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        text = fh.read()
    section = text.split("\n## Reliability", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_reliability_section_runs(tmp_path, monkeypatch):
    blocks = reliability_blocks()
    assert blocks, "the Reliability section has no Python block"
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, "README.md (Reliability)", "exec"), {})
    assert sorted(os.listdir(tmp_path)) == ["run.h5"]
