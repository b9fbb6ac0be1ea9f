"""Where a run's output goes while it is computed: the :class:`ResultSink` protocol.

A long time-domain run hands its samples, chunk by chunk, to a sink as it goes
(so a crash loses at most the last chunk) and returns the whole
:class:`~afm_ehd.results.Result` at the end. The solver knows only this
protocol; :class:`afm_ehd.io.hdf5.ResultFile` is the sink that writes an HDF5
file (what ``afm_ehd.simulate(..., output=path)`` builds), so the solvers
never import :mod:`afm_ehd.io`. Any object with these methods will do (an
in-memory list for a test, a socket for a live plot).
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["ResultSink"]


@runtime_checkable
class ResultSink(Protocol):
    """What a solver calls on its output, in this order.

    ``reserve()`` once the run's arguments are checked and before any work;
    ``open(...)`` once the run's grid is known; ``append(...)`` for every
    chunk of samples and ``append_profile(...)`` for every radial profile, in
    time order; then ``close(stats)`` when the run completed, and in every case
    ``abandon()`` last (a no-op after a successful ``close``). Arrays are
    float64 in SI units (s, m, N, Pa), as in :class:`~afm_ehd.results.Result`.
    """

    def reserve(self) -> None:
        """Refuse the run now, before any work, if its output cannot be taken (e.g. the file exists)."""

    def open(self, scene, component_names, profile_radii) -> None:
        """Start the output of a run of ``scene`` with force/pressure components ``component_names``
        (list of str) and radial profiles on ``profile_radii`` [m] ((nr,) array, or None for none)."""

    def append(self, time, apex_height, gap, deflection, force, force_components, pressure_components,
               regime, *, base_height=None, cantilever_deflection=None) -> None:
        """One chunk of samples: 1-D arrays of equal length; the components are dicts of arrays by name;
        ``base_height`` and ``cantilever_deflection`` only with a cantilever."""

    def append_profile(self, time, pressure, deflection, gap) -> None:
        """Radial profiles at the times ``time`` ((k,) array): arrays ``(k, nr)`` [Pa, m, m]."""

    def close(self, stats) -> None:
        """The run completed with :class:`~afm_ehd.results.SolverStats` ``stats``: make the output whole."""

    def abandon(self) -> None:
        """The run ended (completed, failed or interrupted): release the output, leaving what was appended."""
