"""Measured data: force curves (raw columns, metadata, processing history), force maps, static force laws,
and the noise of a measured signal.

See :mod:`afm_ehd.measurements.curve` for the sign conventions (stated once
for the whole package) and :mod:`afm_ehd.io` for reading and writing curves.
"""
from .curve import SEGMENT_NAMES, SIGNALS, CurveMetadata, ForceCurve, Step
from .errors import CurveDataError, OptionalDependencyError, UnknownFormatError
from .force_law import StaticForceLaw, derjaguin_energy
from .forcemap import ForceMap
from .noise import NoiseEstimate, estimate_noise

__all__ = ["ForceCurve", "CurveMetadata", "Step", "ForceMap", "StaticForceLaw", "derjaguin_energy", "NoiseEstimate",
           "estimate_noise", "SEGMENT_NAMES", "SIGNALS",
           "CurveDataError", "UnknownFormatError", "OptionalDependencyError"]
