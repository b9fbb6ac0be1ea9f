"""Results of time-domain runs: :class:`Result`, :class:`SolverStats`, and the :class:`ResultSink` protocol a run
streams its output to."""
from .result import PROFILE_KEYS, REGIMES, Result, SolverStats
from .sink import ResultSink

__all__ = ["Result", "SolverStats", "ResultSink", "REGIMES", "PROFILE_KEYS"]
