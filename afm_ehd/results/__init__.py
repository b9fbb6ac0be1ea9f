"""Results of time-domain runs: :class:`Result` and :class:`SolverStats`."""
from .result import PROFILE_KEYS, REGIMES, Result, SolverStats

__all__ = ["Result", "SolverStats", "REGIMES", "PROFILE_KEYS"]
