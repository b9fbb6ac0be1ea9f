"""Measured force curves as data: raw columns, metadata, processing history, force maps.

See :mod:`afm_ehd.measurements.curve` for the sign conventions (stated once
for the whole package) and :mod:`afm_ehd.io` for reading and writing curves.
"""
from .curve import SEGMENT_NAMES, SIGNALS, CurveMetadata, ForceCurve, Step
from .errors import CurveDataError, OptionalDependencyError, UnknownFormatError
from .forcemap import ForceMap

__all__ = ["ForceCurve", "CurveMetadata", "Step", "ForceMap", "SEGMENT_NAMES", "SIGNALS",
           "CurveDataError", "UnknownFormatError", "OptionalDependencyError"]
