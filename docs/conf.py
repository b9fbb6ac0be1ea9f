"""Sphinx configuration of the afm_ehd documentation site.

Build: ``sphinx-build -W -b html docs docs/_build/html`` (warnings are errors).
The pages are the Markdown guides of this folder (MyST), the executed
notebooks of ``notebooks/`` (copied in at build time, shown with the outputs
they were saved with: executing them is the slow test set's job) and an API
reference generated from the numpydoc docstrings.
"""
import re
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from afm_ehd._version import __version__  # noqa: E402

project = "afm_ehd"
author = "the afm_ehd developers"
release = version = __version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.mathjax", "numpydoc"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "gallery/*.py", "**/.ipynb_checkpoints"]
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath", "amsmath"]
nb_execution_mode = "off"
autosummary_generate = True
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
# the guides link to files of the repository outside the site (scripts, example data, notebooks' sources)
suppress_warnings = ["myst.xref_missing", "myst.header", "misc.highlighting_failure"]
html_theme = "alabaster"


def _copy_notebooks(app):
    """The executed notebooks live in notebooks/; the site shows them from a copy (docs/_notebooks/)."""
    target = HERE / "_notebooks"
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir()
    for nb in sorted((HERE.parent / "notebooks").glob("*.ipynb")):
        shutil.copy(nb, target / nb.name)


_ABS = re.compile(r"(?<![`|\w])\|([^|`\n]{1,30})\|(?![`|\w])")


def _absolute_values_literal(app, what, name, obj, options, lines):
    """The docstrings write absolute values as |x| (plain text); reST would read a substitution."""
    for i, line in enumerate(lines):
        if not line.lstrip().startswith(("|", "+", "=")):
            parts = line.split("``")  # odd parts are literals already
            lines[i] = "``".join(_ABS.sub(r"``|\1|``", p) if k % 2 == 0 else p for k, p in enumerate(parts))


def setup(app):
    app.connect("builder-inited", _copy_notebooks)
    app.connect("autodoc-process-docstring", _absolute_values_literal)
