"""File input/output: HDF5 result files (the only part of afm_ehd that touches files of results); force curves
in the package's own layouts and instrument files."""
from ._format import FORMAT_VERSION
from .checksums import ChecksumError
from .errors import FileInUseError, OutOfSpaceError, OutputFileError, OutputLostError
from .force_laws import is_force_laws_hdf5, read_force_laws, write_force_laws
from .hdf5 import ResultFile, read_result, write_result
from .registry import CURVE_FORMATS, CurveFormat, read_curves, write_curves
from .writer import ResultWriter
from . import jpk_modulation  # noqa: F401  (registers the 'jpk_modulation' curve format)

__all__ = ["read_result", "write_result", "ResultWriter", "ResultFile", "FORMAT_VERSION", "OutputFileError",
           "FileInUseError", "OutputLostError", "OutOfSpaceError", "read_curves", "write_curves", "CURVE_FORMATS",
           "CurveFormat", "read_force_laws", "write_force_laws", "is_force_laws_hdf5", "ChecksumError"]
