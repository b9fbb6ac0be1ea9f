"""Every exception and warning of afm_ehd in one place, under two roots.

``except afm_ehd.errors.AfmEhdError`` catches whatever the package raises on
purpose; ``warnings.simplefilter("error", afm_ehd.errors.AfmEhdWarning)``
turns every warning of the package into an error. Each class also derives
from the built-in class of its kind (``ValueError`` for bad input,
``RuntimeError`` for a case outside the model, ``OSError`` for files), so
code that catches those keeps working. The classes live beside the code
that raises them; docs/errors.md describes each.
"""
from ._core.errors import AfmEhdError, AfmEhdWarning
from .analysis.fitting.errors import (FitModelError, IdentifiabilityWarning, ImplausibleResultWarning,
                                      ImplausibleUnitsWarning, UnconstrainedParameterWarning)
from .analysis.forcecurves.errors import ContactPointError, HysteresisWarning
from .analysis.indentation.errors import NoContactError
from .analysis.microrheology.segment import (IndentationRangeWarning, MicrorheologyWarning, NegativeStorageWarning,
                                             PhaseRangeWarning)
from .analysis.modulus.diagnostics import (AnalysisWarning, ClippingWarning, DriftWarning, FrequencyMismatchWarning,
                                           HarmonicsWarning, NonstationaryWarning, PassivityWarning,
                                           TransientWarning)
from .batch._deadline import TaskTimeoutError
from .batch._no_worker import ClusterLostError
from .batch.store import StoreError
from .io.checksums import ChecksumError
from .io._toml import TomlFileError
from .io.errors import FileInUseError, OutOfSpaceError, OutputFileError, OutputLostError
from .io.parameter_toml import ParameterFileError
from .io.scene_toml import SceneFileError
from .measurements.errors import CurveDataError, OptionalDependencyError, UnknownFormatError, UnsupportedSegmentError
from .physics.units import UnitWarning
from .scene.validity import AccuracyWarning, ModelValidityWarning
from .solvers.errors import ConvergenceError, GapClosedError, OutsideModelError, SnapInError, SnapOffError

__all__ = [
    "AfmEhdError", "AfmEhdWarning",
    # bad input and data
    "CurveDataError", "UnsupportedSegmentError", "ContactPointError", "NoContactError", "UnknownFormatError",
    "OptionalDependencyError",
    "TomlFileError", "SceneFileError", "ParameterFileError", "StoreError",
    "ChecksumError", "TaskTimeoutError",
    # outside the model
    "OutsideModelError", "SnapInError", "SnapOffError", "GapClosedError", "ConvergenceError", "FitModelError",
    # batches on a cluster
    "ClusterLostError",
    # files
    "OutputFileError", "FileInUseError", "OutputLostError", "OutOfSpaceError",
    # warnings
    "ModelValidityWarning", "AccuracyWarning", "UnitWarning", "ImplausibleUnitsWarning", "AnalysisWarning",
    "DriftWarning", "HarmonicsWarning", "ClippingWarning", "FrequencyMismatchWarning", "NonstationaryWarning",
    "TransientWarning", "HysteresisWarning", "IdentifiabilityWarning", "UnconstrainedParameterWarning",
    "ImplausibleResultWarning", "PassivityWarning", "MicrorheologyWarning", "NegativeStorageWarning", "PhaseRangeWarning",
    "IndentationRangeWarning",
]
