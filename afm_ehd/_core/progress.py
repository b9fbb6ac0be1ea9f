"""The one progress-bar class of the package.

``tqdm.auto`` picks the notebook widget inside Jupyter, but without
ipywidgets installed it prints "IProgress not found. Please update jupyter
and ipywidgets" into every cell that shows a bar and falls back to text
anyway. The text bar is chosen directly then, so a notebook without
ipywidgets shows a plain bar and no warning.
"""
from __future__ import annotations

import importlib.util

__all__ = ["tqdm"]

if importlib.util.find_spec("ipywidgets") is not None:
    from tqdm.auto import tqdm
else:  # no widget to draw: the terminal bar, which renders as text in a notebook too
    from tqdm.std import tqdm
