"""The public time-domain entry point: :func:`simulate` with an output file.

The solver (:func:`afm_ehd.solvers.time_domain.simulate`) streams its output
to a sink (:class:`afm_ehd.results.ResultSink`) and writes no files; this
wrapper turns ``output=path`` into the sink that writes it
(:class:`afm_ehd.io.hdf5.ResultFile`). It lives in the root package, above
every layer, because it joins two that must not call each other: ``io`` sits
below ``solvers`` in the layer order (so io cannot run the solver), and the
solvers import nothing of ``io`` (so the solver cannot open the file); both
rules are asserted in tests/test_structure.py.
"""
from __future__ import annotations

import numpy as np

from .io.hdf5 import ResultFile
from .physics._checks import shown as _shown
from .scene.scene import Scene
from .solvers import time_domain

__all__ = ["simulate"]


def simulate(scene: Scene, *, preset: str = "default", tolerance: float | None = None,
             rtol: float | None = None, resolution=None, domain: float | None = None,
             samples: int | None = None, profile_times=(), coupling: str = "auto", initial: str | None = None,
             progress: bool = False, output=None, overwrite: bool = False, max_steps: int = 200_000):
    """Solve the scene's motion in time.

    Parameters
    ----------
    scene : Scene
        What to simulate. With a cantilever the motion drives its base and the
        apex height is solved for (``Result.base_height``,
        ``Result.cantilever_deflection``).
    preset : {"fast", "default", "accurate"}
        Named tolerance: 1e-2, 1e-3, 1e-5.
    tolerance : float, optional
        Relative error asked for on force and axis deflection (largest error
        over the run, over the largest value), in [1e-6, 0.1]; overrides
        ``preset``. The time step, grid and domain are chosen from it (see
        :func:`afm_ehd.solvers.accuracy.controls`); the measured errors and
        costs are in docs/convergence.md.
    rtol : float, optional
        Expert override: time-step tolerance (local error per unit time
        scale, relative to the largest force and deflection so far).
    resolution : str or mapping, optional
        Expert override: radial grid preset (``"fast"``, ``"default"``,
        ``"accurate"``, ``"reference"``) or grid options.
    domain : float, optional
        Expert override: outer grid radius as a multiple of the default.
    samples : int, optional
        Output samples per cycle (oscillation) or per run (approach,
        recession, measured), >= 8; the integrator lands on every output
        time. None (default): 200, or for a :class:`MeasuredMotion` its own
        sample times, so a measured curve and the model line up point by point.
    profile_times : sequence of float
        Times [s] at which radial profiles of pressure, deflection and gap
        are stored (snapped to the nearest output time).
    coupling : {"auto", "two-way", "one-way"}
        ``"auto"`` switches between one-way and two-way coupling by the
        coupling numbers (see module docstring); the others force a regime
        (a rigid wall is always "rigid"; a cantilever on a soft wall is
        always "two-way").
    initial : {"steady", "rest"}, optional
        The state at the first sample (see :mod:`afm_ehd.solvers.initial`):
        ``"steady"`` -- the quasi-steady two-way state of the motion at its
        start, as if it had been going on for long (the default for
        approach, recession and measured motions); ``"rest"`` -- the wall
        deformed by the surface forces alone and no flow, the motion starting
        impulsively (the default for an oscillation, which starts at rest at
        its highest point).
    progress : bool
        Show a progress bar (tqdm) over simulated time.
    output : str or path, optional
        HDF5 file written as the run goes (every 200 samples), so a crash
        loses at most the last chunk; read it with :func:`afm_ehd.read_result`.
    overwrite : bool
        Allow replacing an existing ``output`` file.
    max_steps : int
        Step limit; reaching it raises :class:`ConvergenceError`.

    Returns
    -------
    Result
        Time series on the axis, forces by component, profiles and solver
        statistics (steps, rejected steps, Newton iterations, Jacobians,
        wall time, regime).

    Raises
    ------
    GapClosedError
        The gap closes (contact): outside lubrication theory.
    SnapInError
        Attractive surface forces run away (no equilibrium can be followed),
        or the static force gradient exceeds a cantilever's spring constant
        while the sphere moves towards the wall (jump-to-contact);
        :class:`SnapOffError` (a subclass) when it moves away (snap-off).
    ConvergenceError
        ``max_steps`` reached, or ``initial="steady"`` has no quasi-steady state.

    Warns
    -----
    ModelValidityWarning
        Deflection large against the layer thickness or contact radius
        (small strain doubtful), with the offending figure.
    """
    if not isinstance(overwrite, (bool, np.bool_)):
        raise TypeError(f"overwrite must be True or False, got {_shown(overwrite)}")
    return time_domain.simulate(scene, preset=preset, tolerance=tolerance, rtol=rtol, resolution=resolution,
                                domain=domain, samples=samples, profile_times=profile_times, coupling=coupling,
                                initial=initial, progress=progress,
                                sink=None if output is None else ResultFile(output, overwrite), max_steps=max_steps)
