"""Grid and operators shared by the solvers for one (probe, fluid, wall)."""
from __future__ import annotations

import contextlib
import contextvars
import math
from dataclasses import dataclass

import numpy as np

from ..physics._checks import shown as _shown
from ..numerics.deflection import DeflectionOperator, build_deflection_operator
from ..numerics.far_field import ProfileFarField
from ..numerics.grid import RadialGrid, refine_for_gap
from ..numerics.reynolds import ReynoldsDiscretisation
from ..physics import _checks
from ..scene.walls import grid_options

__all__ = ["Discretisation", "discretise", "check_domain", "serial_blas", "reject_unbounded_laws",
           "reuse_discretisations", "gap_refinement", "laws_to_resolve", "WallOperatorCache"]

# Off (None) unless a caller opts in: batch workers reuse one grid and wall operator across tasks that
# ask for the same discretisation, without any process-wide state in ordinary use.
_MEMO = contextvars.ContextVar("afm_ehd_discretisations", default=None)


@contextlib.contextmanager
def reuse_discretisations(memo, operators=None):
    """Within the block, :func:`discretise` looks its arguments up in ``memo`` (a mutable mapping) first.

    ``operators`` (a :class:`WallOperatorCache`, optional) serves the wall operators of what ``memo``
    misses: a run on the same grid with another modulus, viscosity or surface force then builds no operator.
    """
    token = _MEMO.set((memo, operators))
    try:
        yield memo
    finally:
        _MEMO.reset(token)


class WallOperatorCache:
    """Wall operators kept across runs that share a grid, owned and passed by the caller.

    A run's grid depends on the probe, the motion's gap range, the preset and
    the domain, and rarely on the wall's modulus; its deflection operator
    depends on the grid and the wall, and scales exactly as ``1 / E*`` for a
    half-space (whatever nu) and as ``1 / E`` for a layer at fixed nu and
    thickness. This cache keeps one operator per (grid, half-space) or (grid,
    layer nu, L) and hands out rescaled copies for other moduli
    (:meth:`~afm_ehd.numerics.deflection.DeflectionOperator.scaled`); other
    walls (bilayers, viscoelastic, rigid) are kept per exact wall. A new nu on
    a known grid reuses the grid's wall-independent pieces (unit half-space
    matrix, wavenumber rules, Bessel matrices: ``parts`` of
    :func:`~afm_ehd.numerics.deflection.build_deflection_operator`), so it
    costs a matrix product, not the quadratures.

    Pass it to the solver behind :func:`afm_ehd.simulate`,
    ``afm_ehd.solvers.time_domain.simulate(scene, operators=cache)`` (a
    hand-written loop over E or the viscosity), or to
    :func:`reuse_discretisations` next to a discretisation memo (batch
    workers, fit models). Nothing is kept outside the object: a run without
    one builds its operator as before.

    Parameters
    ----------
    rescale : bool
        Serve another modulus by rescaling the kept operator (default): the
        cheapest, equal to a new build to round-off (1e-15). False: build
        the operator for every new modulus from the grid's kept pieces (a
        matrix product, a few ms), bitwise what a run without the cache
        gets, whatever order the runs come in (batch workers, whose results
        must not depend on which tasks a worker happened to run before).
    max_grids : int
        Grids whose pieces are kept (least recently used dropped first, with their operators).
    max_operators : int
        Operators kept (least recently used dropped first).

    Attributes
    ----------
    stats : dict
        Counts of ``builds`` (operators built) and ``reuses`` (served from the cache, rescaled or not).
    """

    def __init__(self, rescale: bool = True, max_grids: int = 8, max_operators: int = 32):
        from collections import OrderedDict

        if not isinstance(rescale, bool):
            raise TypeError(f"rescale must be True or False, got {_shown(rescale)}")
        self.rescale = rescale

        if not (isinstance(max_grids, int) and isinstance(max_operators, int)) or max_grids < 1 or max_operators < 1:
            raise ValueError(f"max_grids and max_operators must be integers >= 1, got {_shown(max_grids)}, "
                             f"{_shown(max_operators)}")
        self.max_grids, self.max_operators = max_grids, max_operators
        self._parts = OrderedDict()  # grid key -> the grid's wall-independent pieces
        self._ops = OrderedDict()  # (grid key, wall key) -> (reference modulus, operator)
        self.stats = {"builds": 0, "reuses": 0}

    def __repr__(self):
        return f"WallOperatorCache({len(self._parts)} grids, {len(self._ops)} operators, stats={self.stats})"

    @staticmethod
    def _grid_key(grid):
        # equal edges, order, kind and length scale: the same operator (grids are rebuilt per run, never shared)
        return (grid.kind, int(grid.order), grid.length_scale, grid.edges.tobytes())

    @staticmethod
    def _wall_key(wall):
        """(key, modulus): the operator depends on the wall through ``key`` and scales as 1 / modulus."""
        from ..scene.walls import ElasticHalfSpace, ElasticLayer

        if type(wall) is ElasticHalfSpace:
            return ("half_space",), wall.plane_strain_modulus
        if type(wall) is ElasticLayer:
            return ("layer", wall.poisson_ratio, wall.thickness), wall.youngs_modulus
        return ("wall", wall), 1.0

    def operator(self, wall, grid) -> DeflectionOperator:
        """The deflection operator of ``wall`` for pressures on ``grid`` (deflections at its nodes)."""
        gkey = self._grid_key(grid)
        wkey, modulus = self._wall_key(wall)
        key = (gkey, wkey) if self.rescale else (gkey, wkey, modulus)
        if key in self._ops:
            self._ops.move_to_end(key)
            self._parts.move_to_end(gkey)
            self.stats["reuses"] += 1
            ref, op = self._ops[key]
            return op if modulus == ref else op.scaled(ref / modulus)
        if gkey not in self._parts:
            self._parts[gkey] = {}
            while len(self._parts) > self.max_grids:
                old, _ = self._parts.popitem(last=False)
                for k in [k for k in self._ops if k[0] == old]:
                    del self._ops[k]
        self._parts.move_to_end(gkey)
        op = build_deflection_operator(grid, wall.response, parts=self._parts[gkey])
        self.stats["builds"] += 1
        self._ops[key] = (modulus, op)
        while len(self._ops) > self.max_operators:
            self._ops.popitem(last=False)
        return op


class _SerialBlas:
    """Process-wide, reference-counted BLAS thread limit.

    BLAS thread counts are process state, so nested limits entered and left
    in overlapping threads would restore each other's settings (the last to
    leave restoring 1 and leaving BLAS single-threaded for good). Here the
    first caller to enter saves the settings and limits BLAS to one thread,
    later callers only count, and the last to leave restores what the first
    saved: the process's own setting is back once no solve runs.

    The loaded BLAS libraries are found once, on the first entry (by then
    the solvers have imported NumPy and SciPy's LAPACK): ``threadpool_limits``
    scanned every loaded library on each outermost entry, 2-2.5 ms of CPU per
    ``simulate``/``linear_response`` call or fit, which a batch of short tasks
    paid once per task. The thread counts saved and restored are read afresh
    at each first entry.
    """

    def __init__(self):
        import threading

        self._lock = threading.Lock()
        self._depth = 0
        self._limiter = None
        self._controller = None

    def __enter__(self):
        with self._lock:
            if self._depth == 0:
                if self._controller is None:
                    from threadpoolctl import ThreadpoolController

                    self._controller = ThreadpoolController()
                self._limiter = self._controller.limit(limits=1, user_api="blas")
            self._depth += 1
        return self

    def __exit__(self, *exc):
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                limiter, self._limiter = self._limiter, None
                limiter.restore_original_limits()
        return False


_SERIAL_BLAS = _SerialBlas()


def serial_blas():
    """Context manager running BLAS/LAPACK single-threaded.

    The solvers' dense systems are a few hundred unknowns wide, where BLAS
    threads only add synchronisation; on a loaded 2-core machine multi-threaded
    OpenBLAS made a 1 s simulation take 12 s. The limit is reference-counted
    across threads (see :class:`_SerialBlas`): while any solve runs, BLAS is
    single-threaded for the whole process (thread counts are process state);
    once the last one ends, the setting from before the first is restored.
    """
    return _SERIAL_BLAS


@dataclass(frozen=True, eq=False)
class Discretisation:
    """Everything that depends on the geometry but not on gap, time or frequency."""

    grid: RadialGrid
    reynolds: ReynoldsDiscretisation
    deflection: DeflectionOperator
    area_weights: np.ndarray
    #: the probe's apex radius [m]
    radius: float
    #: the probe; None stands for the paraboloid ``Sphere(radius)`` (callers that build grids themselves)
    probe: object = None
    #: profile height f(r) at the nodes [m]; None: the paraboloid's ``r^2 / 2R``
    shape: np.ndarray | None = None
    #: :class:`~afm_ehd.numerics.far_field.ProfileFarField` beyond the grid, None for the paraboloid
    #: (whose far field the solvers take in closed form)
    far: ProfileFarField | None = None

    def __post_init__(self):
        if self.shape is None:
            object.__setattr__(self, "shape", self.grid.nodes**2 / (2.0 * self.radius))

    @property
    def K(self) -> np.ndarray:
        return self.deflection.matrix

    def base_gap(self, apex_height: float) -> np.ndarray:
        """Undeformed gap ``Z + f(r)`` at the nodes [m] (``f = r^2 / 2R`` for the paraboloid)."""
        return apex_height + self.shape


def check_domain(domain) -> float:
    """Validate the outer-radius factor of the solvers' grids."""
    domain = _checks.positive("domain", domain)
    if not 0.1 <= domain <= 100.0:
        raise ValueError(f"domain must be in [0.1, 100] (multiple of the default outer radius), got {_shown(domain)}")
    return domain


def gap_refinement(surface_forces):
    """(gap step per panel, gap extent) [m] the laws ask the grid to resolve, or None (no short-range law).

    Each law with ``gap_scales`` (``()`` for the DLVO laws) gives (the gap over which it varies, the gap
    beyond the apex past which it is negligible). Measured: the solvation force at 1-10 molecular diameters to 1e-6 (1e-2 on the default
    grid alone), a brush's to 2e-5 (1e-3).
    """
    scales = [f.gap_scales for f in surface_forces if f.gap_scales]
    if not scales:
        return None
    return min(s for s, _ in scales), max(reach for _, reach in scales)


def laws_to_resolve(surface_forces, min_gap: float, radius: float, force_scale: float) -> tuple:
    """The laws among ``surface_forces`` whose gap scales are worth a finer grid for a run.

    A short-range law whose largest possible force, ``2 pi R |p|(min_gap) reach`` (``|p|`` its envelope
    for an oscillating law), is below 1e-9 of ``force_scale`` [N] (the run's other forces) cannot
    change the result at any tolerance offered: refining for it (a hydration law at 30 decay lengths,
    a brush never compressed) would only double the cost.
    """
    out = []
    for f in surface_forces:
        if f.gap_scales:
            size = f.envelope(min_gap)  # |p|, or an oscillating law's amplitude
            if not 2.0 * math.pi * radius * float(size) * f.gap_scales[1] > 1e-9 * force_scale:
                continue
        out.append(f)
    return tuple(out)


def discretise(probe, fluid, wall, min_gap: float, max_gap: float, resolution="default",
               domain: float = 1.0, slip=None, *, surface_forces=(), operators=None) -> Discretisation:
    """Grid resolving the pressure at ``min_gap`` and reaching the far field at ``max_gap``.

    ``resolution`` is a name in :data:`afm_ehd.scene.walls.RESOLUTIONS` or a
    mapping of grid options; ``domain`` multiplies the wall's default outer
    radius (convergence studies vary it). ``slip`` (a
    :class:`~afm_ehd.scene.slip.Slip` or None) enters the Reynolds mobility;
    a zero slip is no slip. Short-range laws among ``surface_forces`` (those
    with ``gap_scales``: hydration, solvation, brushes) refine the grid where
    the gap changes by more than their own scale per panel
    (:func:`~afm_ehd.numerics.grid.refine_for_gap`); other laws leave the
    grid as it is. ``operators`` (a :class:`WallOperatorCache`) serves the wall operator (else the one
    given to :func:`reuse_discretisations`, else the operator is built).
    """
    lengths = slip.lengths if slip is not None and slip.active else None
    refine = gap_refinement(surface_forces)
    memo, context_operators = _MEMO.get() or (None, None)
    if operators is None:
        operators = context_operators
    if operators is not None and not isinstance(operators, WallOperatorCache):
        raise TypeError(f"operators must be a WallOperatorCache or None, got {type(operators).__name__}")
    if memo is not None:
        key = (probe, fluid, wall, min_gap, max_gap, resolution if isinstance(resolution, str)
               else tuple(sorted(dict(resolution).items())), domain, refine)
        if lengths is not None:  # keys without slip stay as they were
            key += (lengths,)
        if key not in memo:
            memo[key] = _discretise(probe, fluid, wall, min_gap, max_gap, resolution, domain, lengths, refine,
                                    operators)
        return memo[key]
    return _discretise(probe, fluid, wall, min_gap, max_gap, resolution, domain, lengths, refine, operators)


def _discretise(probe, fluid, wall, min_gap, max_gap, resolution, domain, lengths=None, refine=None,
                operators=None) -> Discretisation:
    options = grid_options(resolution)
    c_min = probe.lubrication_radius(min_gap)
    c_max = probe.lubrication_radius(max_gap)
    r_max = wall.default_r_max(c_max) * check_domain(domain)
    far = None
    if probe.is_paraboloid:
        grid = RadialGrid.stretched(c_min, r_max, kind="lobatto", **options)
        if refine is not None:
            grid = RadialGrid(refine_for_gap(grid.edges, probe.radius, *refine), order=grid.order, kind="lobatto",
                              length_scale=c_min)
        shape = grid.nodes**2 / (2.0 * probe.radius)
    else:
        # the grid stops short of the domain's edge; the profile's curvature jumps become panel edges
        # (no grading: the pressure stays smooth to its third derivative there)
        r_max = min(r_max, probe.grid_limit)
        kinks = tuple(b for b in probe.breakpoints if b < r_max * (1.0 - 1e-9))
        if kinks:
            options = {**options, "breakpoints": kinks, "grading_levels": 0}
        grid = RadialGrid.stretched(min(c_min, r_max), r_max, kind="lobatto", **options)
        if refine is not None:  # sized by the apex paraboloid, which the profile follows where the laws act
            grid = RadialGrid(refine_for_gap(grid.edges, probe.radius, *refine), order=grid.order, kind="lobatto",
                              length_scale=min(c_min, r_max))
        shape = probe.height(grid.nodes)
        far = ProfileFarField(probe.height, grid.r_max, probe.domain_radius, probe.breakpoints, slip=lengths)
    op = wall.deflection_operator(grid) if operators is None else operators.operator(wall, grid)
    return Discretisation(grid, ReynoldsDiscretisation(grid, fluid.viscosity, lengths), op, grid.area_weights(),
                          probe.radius, probe, shape, far)


def reject_unbounded_laws(forces):
    """Laws whose pressure decays too slowly (p ~ 1/h) give no finite force on a sphere."""
    for f in forces:
        try:
            f.derjaguin_force(1e-9, 1e-6)
        except ValueError:
            raise ValueError(f"surface force {_shown(f)} has no finite force on a sphere (its pressure decays like 1/h, "
                             "so the integral over the wall diverges); the solvers cannot use it") from None
