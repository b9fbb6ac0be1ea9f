"""File input/output: HDF5 result files."""
from .hdf5 import FORMAT_VERSION, ResultWriter, read_result, write_result

__all__ = ["read_result", "write_result", "ResultWriter", "FORMAT_VERSION"]
