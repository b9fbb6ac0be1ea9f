"""The package's progress bars: a plain text bar where no notebook widget can be drawn."""
import importlib
import importlib.util

import tqdm.auto
import tqdm.std


def test_text_bar_without_ipywidgets(monkeypatch):
    import afm_ehd._core.progress as progress

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ipywidgets" else real(name, *a))
    try:
        importlib.reload(progress)
        # tqdm.auto would print "IProgress not found" into each notebook cell
        assert progress.tqdm is tqdm.std.tqdm
    finally:
        monkeypatch.undo()
        importlib.reload(progress)
    expected = tqdm.auto.tqdm if real("ipywidgets") is not None else tqdm.std.tqdm
    assert progress.tqdm is expected
