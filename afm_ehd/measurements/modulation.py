"""Modulation segments of a force curve (microrheology): what each one is and where its samples are.

Readers (:mod:`afm_ehd.io.jpk_modulation`) put a list of dicts in
``metadata.extra["modulation"]``; :func:`modulation_segments` turns it into
:class:`ModulationInfo` records.
"""
from __future__ import annotations

from dataclasses import dataclass

from .curve import ForceCurve

__all__ = ["ModulationInfo", "modulation_segments"]


@dataclass(frozen=True)
class ModulationInfo:
    """One modulation segment of a curve.

    Attributes
    ----------
    index : int
        Its number among the curve's modulation segments (0, 1, ...).
    segment : int
        Its JPK segment number.
    frequency : float
        Modulation frequency [Hz] (header).
    amplitude : float
        Nominal z amplitude [m] (header).
    start_phase : float
        Start phase as the header gives it.
    duration : float
        [s].
    samples : slice
        Its samples in the curve's columns.
    """

    index: int
    segment: int
    frequency: float
    amplitude: float
    start_phase: float
    duration: float
    samples: slice


def modulation_segments(curve: ForceCurve) -> list:
    """The :class:`ModulationInfo` of each modulation segment of ``curve`` (empty list if none)."""
    out = []
    for m in curve.metadata.extra_dict.get("modulation", []):
        out.append(ModulationInfo(int(m["index"]), int(m["segment"]), float(m["frequency"]), float(m["amplitude"]),
                                  float(m["start_phase"]), float(m["duration"]),
                                  slice(int(m["start"]), int(m["stop"]))))
    return out


