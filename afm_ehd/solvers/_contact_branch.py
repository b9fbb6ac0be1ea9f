"""Branch following for the static contact solver: ``delta(a)`` and ``F(a)``, their roots and minima.

The contact radius ``a`` parameterises the solutions (:mod:`afm_ehd.solvers.contact`); a requested
indentation or load is a root on the stable branch, and the ends of an adhesive branch (pull-off
under load or displacement control) are the minima of ``F(a)`` and ``delta(a)``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from .contact_results import PullOff

__all__ = ["RADIUS_RTOL", "VALUE_RTOL"]

#: Relative accuracy of the contact radius found for a requested indentation or load.
RADIUS_RTOL = 1e-10
#: ... or of the indentation or load it gives (relative).
VALUE_RTOL = 1e-10


class _Branch:
    """delta(a) and F(a) with memoised solutions."""

    def __init__(self, problem):
        self.p = problem
        self.memo = {}
        self.updates = 0

    def at(self, a: float):
        if a not in self.memo:
            self.updates += 1
            self.memo[a] = self.p.solve(a)
        return self.memo[a]

    def value(self, a, kind):
        s = self.at(a)
        return s.indentation if kind == "indentation" else s.force

    def upper(self, kind, target_max, a_start) -> float:
        a = a_start
        for _ in range(200):
            if self.value(a, kind) > target_max:
                return a
            a *= 1.6
            if a >= self.p._limit():
                break
        raise ValueError(f"{kind} {target_max:.6g} {'m' if kind == 'indentation' else 'N'} needs a contact wider than "
                         f"the probe ({self.p._limit():.6g} m)")

    def minimum(self, kind, a_hi) -> tuple[float, float]:
        """(a, value) at the branch's minimum, searched from (0, a_hi) and beyond a_hi while it still falls."""
        grid = list(a_hi * np.geomspace(1e-2, 1.0, 10))
        vals = [self.value(a, kind) for a in grid]
        # a DMT-like branch has its minimum at a vanishing contact radius: follow it down
        while int(np.argmin(vals)) == 0 and grid[0] > 1.5e-3 * a_hi:
            grid.insert(0, grid[0] * 0.2)
            vals.insert(0, self.value(grid[0], kind))
        i = int(np.argmin(vals))
        # still falling at a_hi (contact radii or indentations that all lie below the minimum's radius): follow
        # it up; JKR's load-controlled pull-off from radii up to 0.96 of its own was reported 3.4 % short
        while i == len(grid) - 1 and grid[-1] * 1.6 < self.p._limit():
            grid.append(grid[-1] * 1.6)
            vals.append(self.value(grid[-1], kind))
            i = int(np.argmin(vals))
        if i == len(grid) - 1:
            return float(grid[i]), float(vals[i])
        lo = grid[i - 1] if i > 0 else 0.5 * grid[0]
        # the minimum value is quadratic in the radius: 1e-6 of it in a gives the value to ~1e-12
        res = optimize.minimize_scalar(lambda a: self.value(a, kind), bounds=(lo, grid[i + 1]), method="bounded",
                                       options={"xatol": 1e-6 * grid[i]})
        a = float(res.x) if res.fun <= vals[i] else float(grid[i])
        return a, self.value(a, kind)

    def root(self, kind, target, lo, hi) -> float:
        """The contact radius in [lo, hi] where ``kind`` equals ``target`` (monotone there).

        Secant steps from the two solved radii nearest to the target (a curve's points are
        close: 2-4 new solves each), guarded by the bracket; bisection-safe Brent otherwise.
        """
        f = lambda a: self.value(a, kind) - target  # noqa: E731
        known = [(a, self.value(a, kind)) for a in self.memo if lo <= a <= hi]
        if len(known) >= 2:
            # in (log a, log value) a Hertz-like branch (delta ~ a^2, F ~ a^3) is a straight line
            logs = target > 0 and all(v > 0 for _, v in known)
            tx = (lambda a: math.log(a)) if logs else (lambda a: a)  # noqa: E731
            ty = (lambda v: math.log(v) - math.log(target)) if logs else (lambda v: v - target)  # noqa: E731
            known.sort(key=lambda t: abs(ty(t[1])))
            pts = [(tx(a), ty(v)) for a, v in known[:3]][::-1]  # the nearest last
            for it in range(12):
                (x0, y0), (x1, y1) = pts[-2], pts[-1]
                if y1 == y0:
                    break
                if len(pts) >= 3 and it == 0:
                    # inverse quadratic interpolation through the three nearest solved points: the first
                    # guess is then usually within the tolerance of the root
                    (xa, ya), (xb, yb), (xc, yc) = pts[-3:]
                    if len({ya, yb, yc}) == 3:
                        x2 = (xa * yb * yc / ((ya - yb) * (ya - yc)) + xb * ya * yc / ((yb - ya) * (yb - yc))
                              + xc * ya * yb / ((yc - ya) * (yc - yb)))
                    else:
                        x2 = x1 - y1 * (x1 - x0) / (y1 - y0)
                else:
                    x2 = x1 - y1 * (x1 - x0) / (y1 - y0)
                a2 = math.exp(x2) if logs else x2
                if not lo < a2 < hi:
                    break
                v2 = self.value(a2, kind)
                if logs and not v2 > 0:
                    break
                y2 = ty(v2)
                a1 = math.exp(x1) if logs else x1
                scale = 1.0 if logs else max(abs(target), abs(v2), 1e-300)
                if abs(y2) <= VALUE_RTOL * scale or abs(a2 - a1) <= RADIUS_RTOL * a2:
                    return a2
                pts = [(x1, y1), (x2, y2)]
        return optimize.brentq(f, lo, hi, xtol=RADIUS_RTOL * hi, rtol=1e-15, maxiter=200)


def _scale_radius(probe, wall, kind, target) -> float:
    """A first contact radius for the search: Hertz's, capped for layers."""
    R = probe.radius
    if kind == "indentation":
        return math.sqrt(R * max(target, 1e-300)) * 0.5
    estar = wall.response.plane_strain_modulus
    return (3.0 * R * max(target, 1e-300) / (4.0 * estar)) ** (1.0 / 3.0) * 0.5



def _pull_offs(branch: _Branch, a_hi: float) -> list[PullOff]:
    out = []
    for kind, control in (("force", "load"), ("indentation", "displacement")):
        a, _ = branch.minimum(kind, a_hi)
        s = branch.at(a)
        out.append(PullOff(s.force, s.indentation, a, control))
    return out
