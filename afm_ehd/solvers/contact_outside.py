"""The scene's surface forces out of contact in a run through contact: the static branch of the deformed wall.

Out of contact the wall is elastic and at rest under the surface forces
alone (the film's drag is a separate term of the run's force balance), so
its state at apex height ``Z`` is the static equilibrium

    w = K p_sf(Z + r^2 / 2R + w)

of :func:`~afm_ehd.solvers.static.static_equilibrium` on the solvers' grid
and exact wall operator, and the static force is the grid's integral of the
laws' pressure plus their Derjaguin far field beyond it. It is tabulated once
per run, from the highest apex height down, as the correction
``dF(Z) = F(Z) - F_D(Z)`` to the rigid-wall Derjaguin force ``F_D`` of the
laws (which the run evaluates exactly at every step). Going down, the branch
ends where the wall's elastic stiffness no longer beats the attraction (the
wall's own snap-in, a fold of the static branch: found by bisection to
``FOLD_RTOL``); there the correction behaves like ``sqrt(Z - Z_f)``, so it is
interpolated by a cubic spline in ``log(Z - Z_f)``. Without a fold (repulsive
or weak laws) the table stops at ``FLOOR`` and ``Z_f = 0``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import interpolate

from ._setup import discretise
from .errors import SnapInError
from .problem import derjaguin
from .static import static_equilibrium, surface_pressure

__all__ = ["OutsideForces"]

#: Table nodes per decade of apex height (spline error ~1e-5 of the force at 24; 8e-4 at 8), and the lowest apex height [m] tabulated without a fold.
NODES_PER_DECADE = 24
FLOOR = 1e-10
#: Relative accuracy of the fold's apex height (bisection).
FOLD_RTOL = 1e-6
#: Newton iterations per static state (from the neighbouring state: 2-6 on the branch; past the fold none converge).
MAX_ITER = 25


class OutsideForces:
    """Static force of the scene's surface forces on the deformed wall, out of contact.

    Parameters
    ----------
    probe, fluid, wall
        The scene's bodies (an elastic wall).
    laws : sequence of surface-force laws
    z_top : float
        Highest apex height [m] the run reaches (the table's top).

    Attributes
    ----------
    fold : float or None
        Apex height [m] where the static branch ends (the wall snaps onto
        the probe), None if it reaches ``FLOOR``.
    solves : int
        Static equilibria computed.
    """

    def __init__(self, probe, fluid, wall, laws, z_top: float):
        self.laws = tuple(laws)
        self.R = probe.radius
        self.solves = 0
        z_top = max(float(z_top), 10.0 * FLOOR)
        # domain 0.1: the grid ends at 10 lubrication radii of the top height, where the gap is 100 z_top and the
        # laws have long decayed (their far field is the Derjaguin term); the default 100 only costs (N^3)
        self.disc = discretise(probe, fluid, wall, FLOOR, z_top, "default", 0.1, surface_forces=self.laws)
        zs = np.geomspace(z_top, FLOOR, int(math.ceil(NODES_PER_DECADE * math.log10(z_top / FLOOR))) + 1)
        Z_ok, dF, w = [], [], None
        self.fold = None
        for Z in zs:
            got = self._solve(float(Z), w)
            if got is None:
                self.fold = self._bisect(Z_ok[-1] if Z_ok else None, float(Z), w)
                break
            F, w = got
            Z_ok.append(float(Z))
            dF.append(F - self.derjaguin(float(Z)))
        if self.fold is not None and Z_ok:
            # nodes graded towards the fold, where the correction has its square-root behaviour
            w_hi, z_last = w, Z_ok[-1]
            for x in np.geomspace(1.0, 1e-5, 31)[1:]:
                Z = self.fold + (z_last - self.fold) * x
                got = self._solve(float(Z), w_hi)
                if got is None:
                    break
                F, w_hi = got
                Z_ok.append(float(Z))
                dF.append(F - self.derjaguin(float(Z)))
        if len(Z_ok) < 2:
            raise SnapInError(f"the surface forces snap the wall onto the probe already at the run's highest apex "
                              f"height {z_top:.4g} m: start the motion further away", gap=z_top)
        self.z_low = Z_ok[-1]
        shift = self.fold if self.fold is not None else 0.0
        self._shift = shift
        x = np.log(np.array(Z_ok[::-1]) - shift)
        self._spline = interpolate.CubicSpline(x, np.array(dF[::-1]))
        self._x_lo, self._x_hi = float(x[0]), float(x[-1])

    @property
    def touch(self) -> float:
        """Lowest apex height [m] out of contact: the fold, or 0 (the undeformed wall) without one."""
        return self.fold if self.fold is not None else 0.0

    def _solve(self, Z, w):
        try:
            eq = static_equilibrium(self.disc.K, self.disc.base_gap(Z), self.laws, initial=w, max_iter=MAX_ITER)
        except SnapInError:
            return None
        finally:
            self.solves += 1
        h = eq.gap
        p = surface_pressure(self.laws, h)
        far = sum(self._far(f, float(h[-1])) for f in self.laws)
        return float(self.disc.area_weights @ p) + far, eq.deflection

    def _far(self, law, h_b):
        if self.disc.far is None:
            return derjaguin(law, h_b, self.R)
        return self.disc.far.surface_force((law,), h_b)

    def _bisect(self, top, bottom, w):
        """The fold between ``top`` (the last stable height, deflection ``w``) and ``bottom`` (the first failed)."""
        if top is None:
            return None
        while top - bottom > FOLD_RTOL * bottom:
            mid = 0.5 * (top + bottom)
            got = self._solve(mid, w)
            if got is None:
                bottom = mid
            else:
                top, w = mid, got[1]
        return bottom

    def derjaguin(self, Z: float) -> float:
        """Rigid-wall Derjaguin force [N] of the laws at apex gap ``Z`` (> 0)."""
        Z = max(Z, FLOOR)
        return sum(derjaguin(f, Z, self.R) for f in self.laws)

    def correction(self, Z: float) -> float:
        """``F(Z) - F_D(Z)`` [N]: the wall's static deformation's part (clamped beyond the table's ends)."""
        x = math.log(max(Z - self._shift, 1e-300))
        return float(self._spline(min(max(x, self._x_lo), self._x_hi)))

    def force(self, Z: float) -> float:
        """Static force [N] of the laws on the deformed wall at apex height ``Z`` out of contact."""
        return self.derjaguin(Z) + self.correction(Z)
