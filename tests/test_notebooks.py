"""The notebooks run: each jupytext script matches its .ipynb, and each .ipynb executes in a kernel of this Python.

Execution is by nbclient in a fresh kernel, from the notebooks folder, as a
reader would run them. The scripts (percent format) are the reviewable source;
``jupytext --sync notebooks/*.py`` refreshes the .ipynb after an edit.
"""
import os
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

FOLDER = Path(__file__).resolve().parent.parent / "notebooks"
SCRIPTS = sorted(FOLDER.glob("[0-9][0-9]_*.py"))


def _execute(nb):
    env_path = os.environ.get("PYTHONPATH", "")
    root = str(FOLDER.parent)
    if root not in env_path.split(os.pathsep):  # the kernel must import this checkout, installed or not
        os.environ["PYTHONPATH"] = root + (os.pathsep + env_path if env_path else "")
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(FOLDER)}}).execute()
    finally:
        if env_path:
            os.environ["PYTHONPATH"] = env_path
        else:
            os.environ.pop("PYTHONPATH", None)
    return nb


def test_there_are_the_notebooks_of_the_issue():
    assert {"01", "02", "03", "04", "05", "06"} <= {p.stem[:2] for p in SCRIPTS}


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script_and_notebook_are_paired(script):
    ipynb = script.with_suffix(".ipynb")
    assert ipynb.exists(), f"run: jupytext --to ipynb {script.name}"
    a = jupytext.read(script)
    b = nbformat.read(ipynb, as_version=4)
    src = lambda nb: [(c.cell_type, c.source.strip()) for c in nb.cells]  # noqa: E731
    assert src(a) == src(b), f"{ipynb.name} is out of date: run jupytext --sync {script.name}"


def test_kernel_is_this_python():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("import sys; print(sys.executable)")])
    out = _execute(nb).cells[0].outputs[0]["text"].strip()
    assert os.path.realpath(out) == os.path.realpath(sys.executable)


@pytest.mark.slow  # 5-40 s each: .ci/run executes them in a step of their own, outside the 5-minute default run
@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_notebook_executes(script):
    nb = _execute(nbformat.read(script.with_suffix(".ipynb"), as_version=4))
    images = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert images >= 1  # every notebook shows its results as figures
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
