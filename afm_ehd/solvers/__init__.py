"""Solvers: linear response (frequency domain) and, later, the time domain."""
from .errors import ConvergenceError, GapClosedError, OutsideModelError, SnapInError
from .linear_response import characteristic_distance, linear_response, master_curves, weak_coupling_storage

__all__ = ["linear_response", "characteristic_distance", "master_curves", "weak_coupling_storage",
           "OutsideModelError", "SnapInError", "GapClosedError", "ConvergenceError"]
