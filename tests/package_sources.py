"""The package's source files, each parsed once per test run (the structure and constants tests walk them all).

Parsing the package's ~200 modules costs about a second; test_structure.py parsed them in four of its tests and
test_constants.py once more. The trees are shared: read them, never change them.
"""
from __future__ import annotations

import ast
import functools
import os


def syntax_tree(path: str) -> ast.Module:
    """The parsed module at ``path`` (cached by its normalised path)."""
    return _parse(os.path.normpath(os.path.abspath(path)))


@functools.lru_cache(maxsize=None)
def _parse(path: str) -> ast.Module:
    with open(path, encoding="utf-8") as fh:
        return ast.parse(fh.read())
