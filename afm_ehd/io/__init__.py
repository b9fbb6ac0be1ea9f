"""File input/output: HDF5 result files; force curves in the package's own layouts and instrument files."""
from .hdf5 import FORMAT_VERSION, ResultWriter, read_result, write_result
from .registry import CURVE_FORMATS, CurveFormat, read_curves, write_curves

__all__ = ["read_result", "write_result", "ResultWriter", "FORMAT_VERSION",
           "read_curves", "write_curves", "CURVE_FORMATS", "CurveFormat"]
