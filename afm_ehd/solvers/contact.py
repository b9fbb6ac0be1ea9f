"""Static, frictionless contact of a rigid axisymmetric probe with the elastic wall.

The probe's apex sits at height ``Z`` above the undeformed wall
(``Z = -delta``, ``delta`` the indentation); the gap is
``h(r) = Z + f(r) + w(r)`` with ``f`` the probe profile and ``w = K p`` the
wall deflection (``w > 0`` away from the probe) under the pressure ``p``
(``p > 0`` pushes the wall away). The contact conditions are

    h >= 0,   p_c >= 0,   h p_c = 0,

with ``p = p_c + q(h)``: ``p_c`` the contact (repulsive) pressure and ``q``
the adhesion law's tension, which acts where the gap is small. Frictionless:
no shear traction on the wall.

The contact set of an axisymmetric convex probe is a disc ``r < a``. The
problem is solved with ``a`` as the parameter: given ``a``, the pressure
inside the contact is expanded in the edge basis of
:mod:`afm_ehd.numerics.contact_basis` (the square-root edge of every
linear-elastic contact built in, exact half-space and layer operators), the
gap is set to zero at collocation points inside, and the strength of the
edge singularity is prescribed -- zero for a finite-stress edge (no
adhesion; Maugis-Dugdale, whose tension is then continuous at the edge) or
the Griffith value ``pi kappa^2 / E* = W`` (JKR). With a Maugis-Dugdale law
the tension ``-sigma0`` covers the disc ``r < c`` and the outer radius ``c``
of the cohesive zone solves ``h(c) = h0`` (one scalar root). Everything else
is linear: one small dense solve per ``(a, c)``.

Parameterising by ``a`` makes both the displacement-controlled and the
load-controlled curves single-valued, so the branches that turn back at
pull-off are found, not chased: a requested indentation (or load) is the
root of ``delta(a)`` (or ``F(a)``) on the stable branch, where
``d delta / da > 0`` (``dF/da > 0``); below the branch's minimum the probe
has jumped off (raised as :class:`SnapOffError`, or the curve stops there).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..numerics.contact_basis import EdgeBasis, edge_values
from ..physics import _checks
from ..physics.adhesion import ADHESION_LAWS, JKRAdhesion, MaugisDugdale
from ..scene.validity import AccuracyWarning
from ._contact_branch import _Branch, _pull_offs, _scale_radius
from ._contact_forces import OuterForces
from ._setup import serial_blas
from .contact_results import ContactCurve, ContactState, ContactStats, PullOff
from .errors import ConvergenceError, SnapOffError

__all__ = ["ContactState", "ContactCurve", "ContactStats", "PullOff", "contact_state", "contact_curve"]

#: Basis functions used at a contact radius of a few layer thicknesses or less (spectral: the Hertz
#: force is exact to 1e-12 with 4; the layers' edge boundary layers and Dugdale zones need more).
BASE_MODES = 12
KINK_MODES = 48
MAX_MODES = 96
#: A posteriori check of the basis size: the force and indentation at the widest returned contact radius (and at the
#: narrowest Dugdale zone), re-solved with twice the modes (with 3/4 of them at the cap), must agree to MODES_RTOL of
#: their scales; otherwise the curve is solved again with twice the modes (up to the cap). An estimate left above
#: MODES_WARN (the package's default accuracy) warns (AccuracyWarning), as does a chosen ``modes=`` above MODES_RTOL.
#: (1e-5: a Maugis-Dugdale zone at lambda ~ 1 is 3e-6 at its 28 modes, 1e-10 at 56 for 3x the cost; a blunted
#: cone whose cap edge lies inside the contact converges only algebraically: 2.4e-4 at 48 modes, 4.2e-5 at 96.)
MODES_RTOL = 1e-5
MODES_WARN = 1e-3
MODE_REFINEMENTS = 3
#: A solution whose gap outside the contact is below -PENETRATION_RTOL * delta-scale, or whose
#: contact pressure is below -PENETRATION_RTOL * its mean, is reported as violating the conditions.
PENETRATION_RTOL = 1e-6


# ---------------------------------------------------------------------------------------------------------------
# the problem at one contact radius
# ---------------------------------------------------------------------------------------------------------------

@dataclass
class _Solution:
    a: float
    c: float
    apex: float
    force: float
    coef: np.ndarray
    basis: EdgeBasis
    outer: tuple | None = None

    @property
    def indentation(self) -> float:
        return -self.apex


class _Contact:
    """Probe, wall and adhesion law; solves the contact at a given radius."""

    def __init__(self, probe, wall, adhesion, modes, surface_forces=(), mode_factor=1):
        self.mode_factor = mode_factor
        self.forces = OuterForces(surface_forces) if surface_forces else None
        self.probe = probe
        self.wall = wall
        self.response = wall.response
        self.adhesion = adhesion
        self.modes = modes
        self.estar = float(self.response.plane_strain_modulus)
        self.thickness = self.response.thickness
        self.solves = 0
        self.max_modes = 0
        self._cache = {}
        self._weights = {}
        self._last_m = None

    def modes_for(self, a: float, c: float | None = None) -> int:
        if self.modes is not None:
            return self.modes
        return min(self.mode_factor * self._base_modes(a, c), MAX_MODES)

    def _base_modes(self, a: float, c: float | None = None) -> int:
        m = BASE_MODES
        if self.thickness is not None:
            # the pressure's edge boundary layer is a thickness wide: Jacobi polynomials resolve a
            # width eps near the end with ~ 1/sqrt(eps) degrees
            m += int(math.ceil(4.0 * math.sqrt(a / self.thickness)))
        if c is not None and c > a:
            m = max(m, min(self._zone_modes(a, c), MAX_MODES))
        if any(0.0 < b < a for b in self.probe.breakpoints):
            # a curvature jump inside the contact (a blunted cone's cap edge) puts a weak singularity into the
            # pressure there, which polynomials resolve only algebraically (~ m^-2): 12 modes left 8.6e-3 of
            # Sneddon's force at a = 30 r_t, KINK_MODES leave <= 5.4e-4 up to a = 100 r_t
            m = max(m, KINK_MODES)
        return min(m, MAX_MODES)

    @staticmethod
    def _zone_modes(a: float, c: float) -> float:
        """Modes a Dugdale zone ``a < r < c`` needs (uncapped; inf for a collapsed zone)."""
        if not c > a * (1.0 + 1e-10):
            return math.inf
        return math.ceil(4.0 / math.sqrt((c * c - a * a) / (a * a))) + 4

    def _limit(self) -> float:
        return self.probe.domain_radius

    def _setup(self, a: float, modes: int):
        key = (a, modes)
        if key in self._cache:
            return self._cache[key]
        basis = EdgeBasis(self.response, a, modes, span=2.0 * a, weights=self._weights)
        u = np.cos(math.pi * (np.arange(modes) + 0.5) / modes)
        r_col = a * np.sqrt(0.5 * (1.0 - u))
        mat = np.empty((modes + 1, modes + 1))
        mat[:modes, :modes] = basis.matrix(r_col) * self.estar  # coefficients in units of E*
        mat[:modes, modes] = a  # apex height in units of a
        mat[modes, :modes] = edge_values(modes)
        mat[modes, modes] = 0.0
        lu = _lu(mat)
        shape = np.asarray(self.probe.height(r_col), dtype=float)
        out = (basis, r_col, lu, shape)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _linear(self, a, modes, c=None, tension=0.0):
        basis, r_col, lu, shape = self._setup(a, modes)
        rhs = np.empty(modes + 1)
        rhs[:modes] = -shape
        if c is not None:
            rhs[:modes] += tension * basis.disc(r_col, c)
        rhs[modes] = self._edge_target(a) / self.estar
        sol = _lu_solve(lu, rhs)
        self.solves += 1
        return basis, sol[:modes] * self.estar, sol[modes] * a

    def _edge_target(self, a: float) -> float:
        """``sum_n c_n P_n(-1)`` [Pa]: 0 for a finite-stress edge, the Griffith value for JKR."""
        if isinstance(self.adhesion, JKRAdhesion):
            return -self.adhesion.edge_intensity(self.estar) * math.sqrt(2.0 / a)
        return 0.0

    def _gap_at(self, basis, coef, apex, r, c=None, tension=0.0, outer=None):
        r = np.atleast_1d(r)
        w = basis.matrix(r) @ coef
        if c is not None:
            w = w - tension * basis.disc(r, c)
        if outer is not None:
            w = w + self.forces.deflection(self, basis, outer, basis.a, r)
        return apex + np.asarray(self.probe.height(r), dtype=float) + w

    def solve(self, a: float) -> _Solution:
        """The contact of radius ``a`` [m]."""
        if not a < self._limit():
            raise ValueError(f"contact radius {a:.6g} m reaches the probe's edge ({self._limit():.6g} m)")
        law = self.adhesion
        if self.forces is not None:
            modes = self.modes_for(a)
            basis, coef, apex, outer = self.forces.solve(self, a, modes, self._edge_target(a))
            self.max_modes = max(self.max_modes, modes)
            return _Solution(a, a, apex, 2.0 * math.pi * a * a * coef[0] + outer[3], coef, basis, outer)
        if not isinstance(law, MaugisDugdale):
            modes = self.modes_for(a)
            basis, coef, apex = self._linear(a, modes)
            self.max_modes = max(self.max_modes, modes)
            return _Solution(a, a, apex, 2.0 * math.pi * a * a * coef[0], coef, basis)
        s0, h0 = law.tension, law.range
        modes = self.modes_for(a)
        for _ in range(4):
            c = self._cohesive_radius(a, modes, s0, h0)
            need = self.modes_for(a, c)
            if need <= modes:
                break
            modes = need
        if self.modes is None and self._zone_modes(a, c) > 2 * MAX_MODES:
            # the zone is narrower than MAX_MODES resolve (the estimate is conservative by about 2: against Maugis
            # at 96 modes, 6e-6 of pi R W where it asks 143, 1e-3 at 240, 3e-2 at 330); unresolved, the gap at the
            # edge comes out wrong and the zone collapses onto the contact (lambda = 1660: c = a to 1e-13, a
            # pull-off 1000x JKR's, reported as completed)
            lam = law.maugis_parameter(self.probe.radius, self.estar)
            raise ValueError(f"MaugisDugdale range {h0:.4g} m: its Dugdale zone at contact radius {a:.4g} m "
                             f"(c/a - 1 = {c / a - 1:.2g}, Maugis parameter lambda = {lam:.4g}) is too narrow for the "
                             f"contact basis ({MAX_MODES} modes at most); use JKRAdhesion(work={law.work:.4g}), its "
                             "lambda -> infinity limit, or a longer range")
        basis, coef, apex = self._linear(a, modes, c, s0)
        self.max_modes = max(self.max_modes, modes)
        force = 2.0 * math.pi * a * a * coef[0] - s0 * math.pi * c * c
        return _Solution(a, c, apex, force, coef, basis)

    def _cohesive_radius(self, a, modes, s0, h0) -> float:
        def excess(c):
            basis, coef, apex = self._linear(a, modes, c, s0)
            return float(self._gap_at(basis, coef, apex, c, c, s0)[0]) - h0

        if self._last_m is not None:
            c = self._secant_zone(excess, a, self._last_m)
            if c is not None:
                self._last_m = c / a
                return c
        c = self._bracket_zone(excess, a, h0)
        self._last_m = c / a
        return c

    def _secant_zone(self, excess, a, m):
        """Secant steps in log(c/a - 1) from the last solution's zone (continuation along a curve): 3-5 solves."""
        if not m > 1.0 + 1e-12:
            return None
        x0 = math.log(m - 1.0)
        x1 = x0 + 0.02
        try:
            g0, g1 = excess(a * (1.0 + math.exp(x0))), excess(a * (1.0 + math.exp(x1)))
            for _ in range(16):
                if g1 == g0 or not math.isfinite(g1):
                    return None
                x2 = x1 - g1 * (x1 - x0) / (g1 - g0)
                if not -35.0 < x2 < 14.0 or a * (1.0 + math.exp(x2)) >= self._limit():
                    return None
                if abs(x2 - x1) < 1e-13:
                    return a * (1.0 + math.exp(x2))
                x0, g0, x1, g1 = x1, g1, x2, excess(a * (1.0 + math.exp(x2)))
        except (ValueError, FloatingPointError):
            return None
        return None

    def _bracket_zone(self, excess, a, h0):
        lo = a * (1.0 + 1e-13)
        g_lo = excess(lo)
        if g_lo >= 0.0:  # the gap at the edge itself already exceeds h0: no Dugdale zone
            return lo
        hi = a * 1.5
        limit = self._limit()
        while True:
            hi = min(hi, limit * (1.0 - 1e-12))
            g_hi = excess(hi)
            if g_hi > 0.0:
                break
            if hi >= limit * (1.0 - 1e-12) or hi > 1e9 * a:
                raise ConvergenceError(f"no edge of the Maugis-Dugdale zone found for contact radius {a:.4g} m: the "
                                       f"gap stays below the range h0 = {h0:.4g} m out to r = {hi:.4g} m")
            lo, g_lo = hi, g_hi
            hi *= 2.0
        return optimize.brentq(excess, lo, hi, xtol=1e-14 * a, rtol=1e-15, maxiter=200)

    # -- profiles and checks ----------------------------------------------------------------------------------
    def _zone(self, sol):
        law = self.adhesion
        if isinstance(law, MaugisDugdale):
            return sol.c, law.tension
        return None, 0.0

    def profile(self, sol: _Solution, radii):
        cz, s0 = self._zone(sol)
        w = sol.basis.matrix(radii) @ sol.coef
        p = sol.basis.pressure(sol.coef, radii)
        if cz is not None:
            w = w - s0 * sol.basis.disc(radii, cz)
            p = p - s0 * (radii < cz)
        if sol.outer is not None:
            w = w + self.forces.deflection(self, sol.basis, sol.outer, sol.a, radii)
        gap = sol.apex + np.asarray(self.probe.height(radii), dtype=float) + w
        if sol.outer is not None:
            # the surface forces at the local gap: q(0) on the contact, q(h) outside
            p = p + np.where(radii < sol.a, self.forces.q0, self.forces.pressure(np.maximum(gap, 0.0)))
        return p, w, gap

    def state(self, sol: _Solution) -> tuple[ContactState, tuple]:
        """The public state and its a posteriori checks (residual, penetration, tension excess)."""
        a, c = sol.a, sol.c
        cz, s0 = self._zone(sol)
        # zero gap inside, no penetration outside, no tension below the law's inside
        scale = max(abs(sol.apex), float(self.probe.height(a)), 1e-300)
        r_in = a * np.sin(0.5 * math.pi * np.linspace(0.02, 0.98, 12))
        resid = float(np.abs(self._gap_at(sol.basis, sol.coef, sol.apex, r_in, cz, s0, sol.outer)).max()) / scale
        r_out = a + (min(2.0 * max(a, c), 0.999 * self._limit()) - a) * np.linspace(0.0, 1.0, 9)[1:] ** 2
        h_out = self._gap_at(sol.basis, sol.coef, sol.apex, r_out, cz, s0, sol.outer)
        pen = max(0.0, -float(h_out.min())) / scale
        pc = sol.basis.pressure(sol.coef, r_in)
        mean = abs(sol.coef[0]) if sol.coef[0] != 0 else 1.0
        excess = max(0.0, -float(pc.min())) / mean if not isinstance(self.adhesion, JKRAdhesion) else 0.0
        st = ContactState(sol.indentation, sol.force, a, c, sol.coef.copy(), sol, self)
        return st, (resid, pen, excess)


def _lu(mat):
    from scipy.linalg import lu_factor

    return lu_factor(mat, check_finite=False)


def _lu_solve(lu, rhs):
    from scipy.linalg import lu_solve

    return lu_solve(lu, rhs, check_finite=False)


# ---------------------------------------------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------------------------------------------

def _unpack(target, wall, adhesion, surface_forces):
    from ..physics.surface_forces import validate_surface_forces
    from ..scene.bodies import PROBES
    from ..scene.scene import Scene
    from ..scene.walls import WALLS

    surface_forces = validate_surface_forces(surface_forces)
    if wall is None and isinstance(target, Scene):
        probe, wall = target.probe, target.wall
        surface_forces = surface_forces or tuple(target.surface_forces)
    else:
        probe = target
    if not isinstance(probe, tuple(PROBES.values())):
        raise TypeError(f"the first argument must be a Scene or a probe ({', '.join(c.__name__ for c in PROBES.values())}), "
                        f"got {type(probe).__name__} {_checks.shown(probe)}")
    is_wall = isinstance(wall, tuple(WALLS.values()))
    if is_wall and wall.is_viscoelastic:
        raise TypeError(f"{type(wall).__name__}: viscoelastic creep in contact is not modelled by the static solver; "
                        "use wall.at_modulus(E) for the elastic wall of a chosen modulus")
    if not is_wall or wall.is_rigid:
        raise TypeError(f"wall must be an elastic wall (ElasticHalfSpace, ElasticLayer, ElasticBilayer): a rigid wall "
                        f"cannot be indented, got {type(wall).__name__}")
    if adhesion is not None and not isinstance(adhesion, tuple(ADHESION_LAWS.values())):
        raise TypeError(f"adhesion must be None or an adhesion law ({', '.join(sorted(ADHESION_LAWS))}), got "
                        f"{type(adhesion).__name__} {_checks.shown(adhesion)}")
    if surface_forces and isinstance(adhesion, MaugisDugdale):
        raise ValueError("surface forces together with a MaugisDugdale law are not supported yet; use "
                         "JKRAdhesion or no adhesion law with surface forces")
    return probe, wall, adhesion, surface_forces


def _check_modes(modes):
    if modes is None:
        return None
    modes = _checks.positive_int("modes", modes)
    if not 2 <= modes <= MAX_MODES:
        raise ValueError(f"modes must be an integer in [2, {MAX_MODES}], got {_checks.shown(modes)}")
    return modes


def _thickness(wall):
    return wall.total_thickness


def _check_indentation(wall, values, name):
    L = _thickness(wall)
    if L is not None:
        bad = values[values >= L]
        if bad.size:
            raise ValueError(f"{name} {float(bad[0]):.6g} m reaches through the layer (thickness {L:.6g} m); "
                             f"indentations must be < the thickness, and small against it for linear elasticity")


def _mode_error(problem, probe, wall, adhesion, surface_forces, sols) -> float:
    """Relative change of force and indentation when the widest returned state (and the one with the narrowest
    Dugdale zone) is re-solved with twice the modes (3/4 of them at the cap): the basis' error estimate."""
    if not sols:
        return 0.0
    f_scale = max(abs(s.force) for s in sols) or 1.0
    picks = [max(sols, key=lambda s: s.a)]
    if isinstance(adhesion, MaugisDugdale):
        narrow = min(sols, key=lambda s: s.c / s.a)
        if narrow is not picks[0]:
            picks.append(narrow)
    err = 0.0
    for sol in picks:
        m = sol.basis.modes
        m2 = min(2 * m, MAX_MODES) if m < MAX_MODES else (3 * m) // 4
        other = _Contact(probe, wall, adhesion, m2, surface_forces).solve(sol.a)
        problem.solves += 1
        d_scale = max(abs(sol.indentation), float(probe.height(sol.a)), 1e-300)
        err = max(err, abs(other.force - sol.force) / f_scale, abs(other.indentation - sol.indentation) / d_scale)
    return float(err)


# ---------------------------------------------------------------------------------------------------------------
# public entry points
# ---------------------------------------------------------------------------------------------------------------

def contact_curve(target, wall=None, indentations=None, *, loads=None, contact_radii=None, adhesion=None,
                  surface_forces=(), modes=None, on_pull_off: str = "raise") -> ContactCurve:
    """Static force-indentation curve of a rigid probe pressed into an elastic wall.

    Exactly one of ``indentations``, ``loads`` and ``contact_radii`` is
    given. Frictionless contact (``gap >= 0``, contact pressure ``>= 0``,
    complementary) on the exact wall operator, with an optional adhesion law;
    see :mod:`afm_ehd.solvers.contact` and ``docs/contact.md``.

    Parameters
    ----------
    target : Scene or probe
        A :class:`~afm_ehd.Scene` (its probe, wall and surface forces are
        used) or a probe
        (:class:`~afm_ehd.Sphere`, :class:`~afm_ehd.BluntedCone`) with ``wall``.
    wall : ElasticHalfSpace, ElasticLayer or ElasticBilayer, optional
        The wall, when ``target`` is a probe.
    indentations : array_like, optional
        Indentations ``delta`` [m] (apex depth below the undeformed wall;
        negative values are allowed with adhesion, where the contact holds
        the wall up). Each must be below the layer's (total) thickness.
    loads : array_like, optional
        Forces [N] on the probe (positive: pushing into the wall).
    contact_radii : array_like, optional
        Contact radii [m], > 0: the cheapest input (no root search), and the
        one that reaches the unstable parts of an adhesive curve.
    adhesion : MaugisDugdale or JKRAdhesion, optional
        Adhesion law; None for a non-adhesive (Hertz-type) contact.
    surface_forces : sequence of surface-force laws
        Laws acting at the local gap, on the contact (``q(0)``) and around
        it (a Scene's own laws when a Scene is given and this is empty).
        Only laws finite at contact (double layer, hydration, ...): van der
        Waals diverges there (use an adhesion law). Not yet combined with
        :class:`MaugisDugdale`.
    modes : int, optional
        Edge-basis functions per contact (2 .. 96); chosen from the contact
        radius, the layer thickness and the Dugdale zone when not given.
    on_pull_off : {"raise", "stop"}
        A requested indentation or load beyond the end of the stable branch
        (the probe has jumped off the wall) raises :class:`SnapOffError`
        (``partial`` = the curve up to there) or ends the curve there.

    Returns
    -------
    ContactCurve
        Points on the stable branch (``d delta/da > 0`` for indentations,
        ``dF/da > 0`` for loads), in the order requested.

    Raises
    ------
    TypeError, ValueError
        Bad input (naming the value and the allowed range), e.g. an
        indentation through the layer, a rigid or viscoelastic wall.
    SnapOffError
        A requested point lies beyond pull-off (``on_pull_off="raise"``).
    """
    t0 = time.perf_counter()
    with serial_blas():  # small dense products: BLAS threads only contend (see _setup.serial_blas)
        probe, wall, adhesion, surface_forces = _unpack(target, wall, adhesion, surface_forces)
        modes = _check_modes(modes)
        factor, refinements = 1, 0
        while True:
            curve, err = _contact_curve(t0, probe, wall, indentations, loads, contact_radii, adhesion, surface_forces,
                                        modes, on_pull_off, factor, refinements)
            stats = (curve.partial if isinstance(curve, SnapOffError) else curve).stats
            if err <= MODES_RTOL or modes is not None or stats.modes >= MAX_MODES or refinements >= MODE_REFINEMENTS:
                break
            factor, refinements = 2 * factor, refinements + 1
        if err > (MODES_RTOL if modes is not None else MODES_WARN):
            chosen = f"modes={modes}" if modes is not None else f"{stats.modes} modes (the most it takes)"
            warnings.warn(f"contact_curve: with {chosen} the force or indentation changes by {err:.2g} of its scale "
                          f"when the basis is doubled (tolerance {MODES_RTOL if modes is not None else MODES_WARN:g}); "
                          + ("pass more modes, or modes=None to have them chosen and refined" if modes is not None
                             else "the contact is too wide against the layer or its Dugdale zone too narrow for the "
                                  "basis"), AccuracyWarning, stacklevel=2)
        if isinstance(curve, SnapOffError):
            raise curve
        return curve


def _contact_curve(t0, probe, wall, indentations, loads, contact_radii, adhesion, surface_forces, modes,
                   on_pull_off, factor=1, refinements=0):
    if on_pull_off not in ("raise", "stop"):
        raise ValueError(f"on_pull_off must be 'raise' or 'stop', got {_checks.shown(on_pull_off)}")
    attractive = adhesion is not None or bool(surface_forces)
    name, values = _targets(wall, indentations, loads, contact_radii, attractive)
    problem = _Contact(probe, wall, adhesion, modes, surface_forces, factor)
    # a branch turns back (pull-off) only with attraction at contact
    adhesive = adhesion is not None or (problem.forces is not None and problem.forces.q0 < 0)
    branch = _Branch(problem)
    sols, pull, stopped = _solve_branch(branch, probe, wall, name, values, adhesive)
    states, checks = [], []
    kept = [i for i, s in enumerate(sols) if s is not None]
    L = _thickness(wall)
    if L is not None and name != "indentations":
        for i in kept:
            if sols[i].indentation >= L:
                unit = "N" if name == "loads" else "m"
                raise ValueError(f"{'load' if name == 'loads' else 'contact radius'} {float(values[i]):.6g} {unit} indents the layer "
                                 f"{sols[i].indentation:.6g} m, through its thickness {L:.6g} m; the model (linear "
                                 "elasticity, small strain) needs indentations < the thickness, and small against it")
    for i in kept:
        st, chk = problem.state(sols[i])
        states.append(st)
        checks.append(chk)
    chk = np.max(np.array(checks), axis=0) if checks else np.zeros(3)
    msg = "completed"
    if stopped is not None:
        i, v, lo_v = stopped
        unit = "m" if name == "indentations" else "N"
        msg = (f"{name[:-1]} {v:.6g} {unit} is beyond the end of the stable branch ({lo_v:.6g} {unit}): the probe "
               "has jumped off the wall")
    err = _mode_error(problem, probe, wall, adhesion, surface_forces, [sols[i] for i in kept])
    stats = ContactStats(problem.solves, branch.updates, problem.max_modes, float(chk[0]), float(chk[1]),
                         float(chk[2]), time.perf_counter() - t0, msg, err, refinements)
    curve = ContactCurve(np.array([s.indentation for s in states]), np.array([s.force for s in states]),
                         np.array([s.contact_radius for s in states]), np.array([s.cohesive_radius for s in states]),
                         tuple(states), tuple(pull), stats)
    if stopped is not None and on_pull_off == "raise":
        # (returned, raised by contact_curve once the basis is checked)
        return SnapOffError(f"{msg} (on_pull_off='raise'; pass on_pull_off='stop' to keep the curve up to there)",
                            gap=None, partial=curve), err
    return curve, err


def _targets(wall, indentations, loads, contact_radii, attractive):
    """Which of indentations [m], loads [N] or contact radii [m] is given, and its checked values."""
    given = [(n, v) for n, v in (("indentations", indentations), ("loads", loads), ("contact_radii", contact_radii))
             if v is not None]
    if len(given) != 1:
        raise ValueError("give exactly one of indentations [m], loads [N] or contact_radii [m], got "
                         f"{[n for n, _ in given] or 'none'}")
    name, values = given[0]
    values = np.atleast_1d(_checks.finite_array(name, values)).ravel()
    if name == "contact_radii" and np.any(values <= 0):
        raise ValueError(f"contact_radii must be > 0 m, found {float(values[values <= 0][0])!r}")
    if name == "indentations":
        _check_indentation(wall, values, "indentation")
    if name != "indentations" and not attractive and np.any(values <= 0):
        raise ValueError(f"{name} must be > 0 without adhesion (a non-adhesive contact carries no tension), found "
                         f"{float(values[values <= 0][0])!r}")
    if name == "indentations" and not attractive and np.any(values <= 0):
        raise ValueError(f"indentations must be > 0 m without adhesion, found {float(values[values <= 0][0])!r}")
    return name, values


def _solve_branch(branch, probe, wall, name, values, adhesive):
    """The branch's solution at each value (None past pull-off), the pull-off points, and (index, value,
    branch end) of the first value beyond the stable branch (or None)."""
    sols, pull = [None] * values.size, []
    stopped = None
    if name == "contact_radii":
        for i, a in enumerate(values):
            sols[i] = branch.at(float(a))
        if adhesive:
            pull = _pull_offs(branch, float(values.max()))
    else:
        kind = "indentation" if name == "indentations" else "force"
        a_hi = branch.upper(kind, float(values.max()), _scale_radius(probe, wall, kind, float(np.abs(values).max())))
        lo_a, lo_v = 0.0, 0.0
        if adhesive:
            pull = _pull_offs(branch, a_hi)
            end = next(p for p in pull if p.control == ("displacement" if kind == "indentation" else "load"))
            lo_a, lo_v = end.contact_radius, (end.indentation if kind == "indentation" else end.force)
        order = np.argsort(values)[::-1]  # from the deepest point down: each bracket ends at the last root
        hi = a_hi
        for i in order:
            v = float(values[i])
            if v < lo_v:
                stopped = (i, v, lo_v)
                break
            if v == lo_v and lo_a > 0:
                a = lo_a
            elif lo_a == 0.0:
                lo = hi * 1e-6
                while branch.value(lo, kind) > v:
                    if lo < hi * 1e-12:
                        unit = "m" if kind == "indentation" else "N"
                        raise ValueError(
                            f"{kind} {v:.6g} {unit} is below the onset of contact ({branch.value(lo, kind):.6g} "
                            f"{unit} at a vanishing contact radius): the surface forces hold the probe off the wall "
                            "there; give values above it, or use static_equilibrium for the states out of contact")
                    lo *= 1e-3
                a = branch.root(kind, v, lo, hi)
            else:
                a = branch.root(kind, v, lo_a, hi)
            sols[i] = branch.at(a)
            # (hi stays at a_hi: the branch is monotone on [lo, a_hi], and a secant guess just past
            # the previous root must not be refused)
    return sols, pull, stopped



def contact_state(target, wall=None, *, indentation=None, load=None, contact_radius=None, adhesion=None,
                  surface_forces=(), modes=None) -> ContactState:
    """One static contact: :func:`contact_curve` at a single indentation, load or contact radius."""
    curve = contact_curve(target, wall, indentations=None if indentation is None else [indentation],
                          loads=None if load is None else [load],
                          contact_radii=None if contact_radius is None else [contact_radius],
                          adhesion=adhesion, surface_forces=surface_forces, modes=modes)
    return curve.states[0]
