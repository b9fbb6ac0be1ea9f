"""Progress bars over simulated time, readable by people.

A tqdm bar whose total is the motion's duration in seconds shows raw floats
(``0.0075002212/1.000029493``); this one shows the percentage, the simulated
time with its unit and an estimate of the time left.
"""
from __future__ import annotations

_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| t = {n:.3g} of {total:.3g} s [{elapsed}<{remaining}]"


def time_progress_bar(duration: float, desc: str = "simulate"):
    """A tqdm bar over simulated time ``[0, duration]`` [s]; advance it with ``bar.update(dt)``."""
    from afm_ehd._core.progress import tqdm

    return tqdm(total=float(duration), desc=desc, leave=False, bar_format=_FORMAT)
