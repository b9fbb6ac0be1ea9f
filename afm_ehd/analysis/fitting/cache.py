"""Grids and operators reused across the evaluations of a fit.

A fit re-runs the forward model tens of times with nearby parameters. What
each evaluation needs, and when it must be rebuilt:

* the radial **grid** depends on the smallest gap (its core resolves
  ``sqrt(2 R D_min)``) and on how far the pressure reaches (the largest gap
  or the characteristic distance D_c). A grid is kept while the current gaps
  stay inside the range it was designed for; it is designed with margins
  (:data:`MIN_GAP_MARGIN`, :data:`REACH_MARGIN`), so offsets and moduli can
  move a long way before a new grid is needed. A coating thickness enters
  the outer radius, so a grid is also keyed by ``L``.
* the **deflection operator** depends on the grid and the wall, but scales
  exactly as 1/E at fixed nu and L (a half-space's as 1/E*, whatever nu):
  one operator per (grid, nu, L) -- per grid for a half-space -- serves
  every modulus through :meth:`DeflectionOperator.scaled`. A new nu (or L)
  reuses the wall-independent pieces on the grid (unit half-space matrix,
  wavenumber rules, Bessel matrices: ``parts`` of
  :func:`~afm_ehd.numerics.deflection.build_deflection_operator`), so it
  costs a matrix product, not the quadratures. A thin layer's operator
  uses the same split between local-series and Hankel-space panels for
  every nu on a grid (:func:`~afm_ehd.numerics.deflection.fixed_series_panels`):
  judged per nu, a panel flipped at some nu and the model jumped there.
* the **Reynolds matrices** depend on the grid and the viscosity.
* surface forces enter no cached object: changing A, psi or the Debye
  length rebuilds nothing.
"""
from __future__ import annotations

import contextlib
import math
import threading
from collections import OrderedDict

import numpy as np
from scipy import special

from ...numerics.deflection import build_deflection_operator, fixed_series_panels
from ...numerics.grid import RadialGrid
from ...numerics.reynolds import ReynoldsDiscretisation
from ...scene.walls import ElasticHalfSpace, ElasticLayer, RigidWall, grid_options
from ...solvers._setup import Discretisation, check_domain, serial_blas

__all__ = ["OperatorCache", "sizing_distance", "serial_section", "MIN_GAP_MARGIN", "REACH_MARGIN", "DERIVATIVE_STEP"]

#: A new grid resolves gaps down to this fraction of the smallest current gap.
MIN_GAP_MARGIN = 0.7
#: ... and reaches this multiple of the current largest gap (or D_c).
REACH_MARGIN = 2.0
#: Steps of the operator derivatives in nu (absolute) and L (relative) (see OperatorCache.deflection_derivatives).
DERIVATIVE_STEP = {"nu": 1e-3, "L": 1e-3}
#: Fourth-order difference weights: central (offsets -2..2) and one-sided (offsets 0, -1, ..., -4).
_CENTRAL = ((-2, 1.0 / 12.0), (-1, -8.0 / 12.0), (1, 8.0 / 12.0), (2, -1.0 / 12.0))
_BACKWARD = ((0, 25.0 / 12.0), (-1, -4.0), (-2, 3.0), (-3, -4.0 / 3.0), (-4, 1.0 / 4.0))
#: Grids kept (oldest dropped first, with their operator pieces).
MAX_GRIDS = 16

_X, _WX = np.polynomial.legendre.leggauss(160)
_X = 15.0 * (_X + 1.0)  # x = r / sqrt(2 R D) on [0, 30]; K1(x)^2 ~ exp(-2x) is 1e-26 there
_WX = 15.0 * _WX
_KERNEL = _X**3 * special.k1(_X) ** 2
_SCAN = np.geomspace(1e-13, 1.0, 131)


def sizing_distance(radius: float, viscosity: float, wall, frequency: float) -> float:
    """Weak-coupling estimate of D_c [m] (where the first-order G' equals G''_rigid), vectorised.

    The same quantity as :func:`afm_ehd.solvers.linear_response.weak_coupling_distance`
    (which sizes :func:`~afm_ehd.linear_response`'s grids), computed with one fixed
    160-point Gauss rule and one compliance call over a log scan of gaps
    instead of adaptive quadrature per gap: ~1 ms, to about 1 % -- a grid
    size only needs the order of magnitude. 0 for a rigid wall.
    """
    if isinstance(wall, RigidWall):
        return 0.0
    omega = 2.0 * math.pi * frequency
    mu, R = viscosity, radius
    if isinstance(wall, ElasticHalfSpace):
        return (27.0 * math.pi**2 / (6.0 * 2.0**3.5) * omega * mu * R**1.5 / wall.plane_strain_modulus) ** (2.0 / 3.0)
    c = np.sqrt(2.0 * R * _SCAN)
    comp = wall.compliance((_X[None, :] / c[:, None]).ravel()).reshape(c.size, _X.size)
    val = comp @ (_WX * _KERNEL)
    g1 = omega**2 * 2.0 * math.pi * (6.0 * mu * R**3 / c) ** 2 * val / c**4
    grig = 6.0 * math.pi * mu * R**2 * omega / _SCAN
    excess = np.log(g1 / grig)
    if excess[0] <= 0.0:
        return 0.0
    if excess[-1] >= 0.0:
        return 1.0
    j = int(np.nonzero(excess <= 0.0)[0][0])
    x0, x1 = math.log(_SCAN[j - 1]), math.log(_SCAN[j])
    return math.exp(x0 + (x1 - x0) * excess[j - 1] / (excess[j - 1] - excess[j]))


class _SerialFlag(threading.local):
    active = False


_SERIAL = _SerialFlag()


@contextlib.contextmanager
def serial_section():
    """Run BLAS single-threaded for a whole block of model evaluations (entered once per fit)."""
    if _SERIAL.active:
        yield
        return
    with serial_blas():
        _SERIAL.active = True
        try:
            yield
        finally:
            _SERIAL.active = False


def _wall_keys(wall):
    """(grid key, operator key, reference modulus) of a wall: what its operator depends on beyond 1/E."""
    if isinstance(wall, RigidWall):
        return ("rigid",), ("rigid",), 1.0
    if isinstance(wall, ElasticHalfSpace):
        return ("half_space",), ("half_space",), wall.plane_strain_modulus
    if isinstance(wall, ElasticLayer):
        return (("layer", wall.thickness), ("layer", wall.poisson_ratio, wall.thickness), wall.youngs_modulus)
    raise TypeError(f"wall must be a RigidWall, ElasticHalfSpace or ElasticLayer, got {type(wall).__name__}")


class OperatorCache:
    """Discretisations for repeated model evaluations, rebuilt only when needed (see module notes).

    Parameters
    ----------
    resolution : str or mapping
        Grid preset or options (see :func:`afm_ehd.scene.walls.grid_options`).
    domain : float
        Outer-radius factor (see :func:`afm_ehd.solvers.accuracy.controls`).
    max_operators : int
        Deflection operators kept (least recently used dropped first).
    min_gap_margin, reach_margin : float
        Design margins of a new grid (defaults :data:`MIN_GAP_MARGIN`,
        :data:`REACH_MARGIN`): wider margins rebuild less often, narrower ones
        give smaller grids (cheaper time steps).

    Attributes
    ----------
    stats : dict
        Counts of ``grid_builds``, ``operator_builds``, ``operator_reuses``
        and ``reynolds_builds``.
    """

    def __init__(self, resolution="fast", domain: float = 0.5, max_operators: int = 8, *,
                 min_gap_margin: float = MIN_GAP_MARGIN, reach_margin: float = REACH_MARGIN):
        if not 0.0 < min_gap_margin <= 1.0 or not reach_margin >= 1.0:
            raise ValueError(f"min_gap_margin must be in (0, 1] and reach_margin >= 1, got {min_gap_margin!r}, "
                             f"{reach_margin!r}")
        self.min_gap_margin, self.reach_margin = float(min_gap_margin), float(reach_margin)
        self.options = grid_options(resolution)
        self.domain = check_domain(domain)
        self.max_operators = int(max_operators)
        self._grids = []  # [grid key, slot, design min gap, design reach, grid, area weights, serial]
        self._ops = OrderedDict()
        self._dops = OrderedDict()  # operator derivatives, as _ops
        self._reynolds = OrderedDict()
        self._parts = {}  # grid serial -> wall-independent operator pieces (see build_deflection_operator)
        self.stats = {"grid_builds": 0, "operator_builds": 0, "operator_reuses": 0, "reynolds_builds": 0}

    def _grid(self, radius, wall, gkey, slot, min_gap, reach):
        for entry in self._grids:
            k, s, dmin, dreach, grid, weights, serial = entry
            if k == (radius, gkey) and s == slot and dmin <= min_gap and dreach >= reach:
                return grid, weights, serial
        dmin, dreach = self.min_gap_margin * min_gap, self.reach_margin * reach
        c_min, c_max = math.sqrt(2.0 * radius * dmin), math.sqrt(2.0 * radius * dreach)
        grid = RadialGrid.stretched(c_min, wall.default_r_max(c_max) * self.domain, kind="lobatto", **self.options)
        weights = grid.area_weights()
        # one grid per slot (gap group): replace the slot's old grid
        for e in self._grids:
            if e[0] == (radius, gkey) and e[1] == slot:
                self._parts.pop(e[6], None)
        self._grids = [e for e in self._grids if not (e[0] == (radius, gkey) and e[1] == slot)]
        self.stats["grid_builds"] += 1
        serial = self.stats["grid_builds"]  # operators are keyed by it (an id() could be reused)
        self._grids.append([(radius, gkey), slot, dmin, dreach, grid, weights, serial])
        while len(self._grids) > MAX_GRIDS:
            self._parts.pop(self._grids.pop(0)[6], None)
        return grid, weights, serial

    @staticmethod
    def _series(wall, grid, parts):
        """A layer's series panels on this grid, the same for every nu (see fixed_series_panels), or None."""
        if not isinstance(wall, ElasticLayer):
            return None
        key = ("series_panels", wall.thickness)
        if key not in parts:
            parts[key] = fixed_series_panels(grid, wall.thickness)
        return parts[key]

    def discretisation(self, radius: float, viscosity: float, wall, min_gap: float, reach: float,
                       slot=0) -> Discretisation:
        """Discretisation for gaps from ``min_gap`` with the pressure reaching out to ``reach`` [m].

        Parameters
        ----------
        radius, viscosity : float
            Sphere radius [m], liquid viscosity [Pa s].
        wall : RigidWall, ElasticHalfSpace or ElasticLayer
        min_gap, reach : float
            Smallest gap [m] and largest of (largest gap, D_c) [m].
        slot : hashable
            Which group of gaps this is (each keeps its own grid).
        """
        gkey, okey, modulus = _wall_keys(wall)
        grid, weights, serial = self._grid(radius, wall, gkey, slot, min_gap, reach)
        key = (serial, okey)
        if key in self._ops:
            ref_modulus, op = self._ops[key]
            self._ops.move_to_end(key)
            self.stats["operator_reuses"] += 1
            if modulus != ref_modulus:
                op = op.scaled(ref_modulus / modulus)
        else:
            parts = self._parts.setdefault(serial, {})
            op = build_deflection_operator(grid, wall.response, parts=parts, series_panels=self._series(wall, grid, parts))
            self._ops[key] = (modulus, op)
            self.stats["operator_builds"] += 1
            while len(self._ops) > self.max_operators:
                self._ops.popitem(last=False)
        rkey = (serial, viscosity)
        if rkey not in self._reynolds:
            self._reynolds[rkey] = ReynoldsDiscretisation(grid, viscosity)
            self.stats["reynolds_builds"] += 1
            while len(self._reynolds) > 4 * self.max_operators:
                self._reynolds.popitem(last=False)
        return Discretisation(grid, self._reynolds[rkey], op, weights, radius)

    def deflection_derivatives(self, radius: float, viscosity: float, wall, min_gap: float, reach: float,
                               slot=0, names=("E", "nu", "L")) -> dict:
        """``name -> dK/d theta`` on the grid :meth:`discretisation` gives for the same arguments.

        ``K`` scales as 1/E, so ``dK/dE = -K/E``; a half-space's as
        ``(1 - nu^2)``, so ``dK/dnu = -2 nu K / (1 - nu^2)`` -- both exact. A
        layer's operator is linear in the compliance ``C(k; nu, L)``, an
        analytic function of nu and L, and on a fixed grid with the fixed
        series split (:func:`~afm_ehd.numerics.deflection.fixed_series_panels`,
        taken at this L for every stencil point) so is the operator: its nu
        and L derivatives are fourth-order differences of operators with
        steps :data:`DERIVATIVE_STEP` (one-sided at nu = 0.5), accurate to
        ~1e-10 of the derivative -- the wavenumber rules of the Hankel-space
        parts are kept, so nothing switches inside the stencil except, for a
        thick layer's remainder, the number of wavenumber panels, which
        follows 18 / L. Cached per (grid, nu, L), rescaled for E like the
        operators.

        Parameters
        ----------
        names : sequence of {"E", "nu", "L"}
            The wall parameters wanted (those the wall has).
        """
        from ...scene.walls import ElasticLayer as _Layer

        disc = self.discretisation(radius, viscosity, wall, min_gap, reach, slot=slot)
        K = disc.K
        out = {}
        if isinstance(wall, RigidWall):
            return out
        E, nu = wall.youngs_modulus, wall.poisson_ratio
        if "E" in names:
            out["E"] = -K / E
        if isinstance(wall, ElasticHalfSpace):
            if "nu" in names:
                out["nu"] = K * (-2.0 * nu / (1.0 - nu * nu))
            return out
        gkey, okey, modulus = _wall_keys(wall)
        grid, _, serial = self._grid(radius, wall, gkey, slot, min_gap, reach)
        parts = self._parts.setdefault(serial, {})
        mask = self._series(wall, grid, parts)
        for name in ("nu", "L"):
            if name not in names:
                continue
            key = (serial, okey, name)
            if key in self._dops:
                ref, mat = self._dops[key]
                self._dops.move_to_end(key)
                out[name] = mat * (ref / modulus)
                continue
            h = DERIVATIVE_STEP[name]
            if name == "nu":
                rule, step = (_CENTRAL, h) if nu + 2.0 * h <= 0.5 else (_BACKWARD, h)

                def at(j):
                    return _Layer(E, nu + j * step, wall.thickness)
            else:
                rule, step = _CENTRAL, h * wall.thickness

                def at(j):
                    return _Layer(E, nu, wall.thickness + j * step)
            mat = sum(w * (K if j == 0 else build_deflection_operator(grid, at(j).response, parts=parts,
                                                                    series_panels=mask).matrix)
                      for j, w in rule) / step
            self._dops[key] = (modulus, mat)
            while len(self._dops) > 2 * self.max_operators:
                self._dops.popitem(last=False)
            out[name] = mat
        return out
