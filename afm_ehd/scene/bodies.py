"""The probe and the liquid."""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..physics import _checks, profiles
from ..physics.constants import WATER_DENSITY
from ..physics.units import warn_if_implausible

__all__ = ["Sphere", "BluntedCone", "Fluid", "PROBES", "probe_from_dict"]


#: Sphere profiles: the lubrication model's paraboloid (default) and the exact sphere.
SPHERE_PROFILES = ("paraboloid", "exact")

#: Fraction of the lubrication domain's edge ``a`` the solvers' grids may reach for a non-parabolic
#: profile; the rest, ``[grid edge, a]``, is the rigid-wall far field integrated by quadrature
#: (the exact sphere's height has a square-root singularity at its equator ``r = R``, which
#: polynomial panels near it would resolve badly).
GRID_FRACTION = 0.5


@dataclass(frozen=True)
class Sphere:
    """Rigid spherical probe (colloidal probe or SFA surface).

    Parameters
    ----------
    radius : float
        Sphere radius R [m], > 0.
    profile : {"paraboloid", "exact"}
        Gap shape. ``"paraboloid"`` (default): the lubrication model's
        ``h = D + r^2 / (2R) + w`` on an unbounded plane, the form of every
        closed-form limit (Taylor's ``6 pi mu R^2 V / D``). ``"exact"``:
        ``h = D + R - sqrt(R^2 - r^2) + w`` for ``r < R``, with the
        Reynolds pressure vanishing at the equator ``r = R``; it differs
        from the paraboloid by a relative gap of about ``r^2 / (4 R^2)``
        and in the drag by a relative ``O(D/R)``.
    """

    radius: float
    profile: str = "paraboloid"

    def __post_init__(self):
        object.__setattr__(self, "radius", _checks.positive("radius", self.radius, "m"))
        if not isinstance(self.profile, str) or self.profile not in SPHERE_PROFILES:
            raise ValueError(f"profile must be one of {list(SPHERE_PROFILES)}, got {_checks.shown(self.profile)}")
        warn_if_implausible("Sphere", "radius", self.radius)

    # -- the profile interface the solvers use (shared with BluntedCone) -------------
    @property
    def is_paraboloid(self) -> bool:
        """True for the paraboloid, whose far field the solvers take in closed form."""
        return self.profile == "paraboloid"

    @property
    def domain_radius(self) -> float:
        """Radius [m] where the lubrication pressure is set to zero (inf: the paraboloid's plane)."""
        return math.inf if self.is_paraboloid else self.radius

    @property
    def grid_limit(self) -> float:
        """Largest outer radius [m] of the solvers' grids (inf for the paraboloid)."""
        return math.inf if self.is_paraboloid else GRID_FRACTION * self.radius

    @property
    def breakpoints(self) -> tuple:
        """Radii [m] where the profile's curvature jumps (none)."""
        return ()

    def height(self, r):
        """Profile height above the apex [m] at radii ``r`` [m] (``0 <= r <= R`` for the exact sphere)."""
        r = _radii(r, self.domain_radius)
        if self.is_paraboloid:
            return profiles.paraboloid_height(r, self.radius)
        return profiles.sphere_height(r, self.radius)

    def slope(self, r):
        """``dh/dr`` of :meth:`height` at radii ``r`` [m] (``0 <= r < R`` for the exact sphere)."""
        r = _radii(r, self.domain_radius, closed=self.is_paraboloid)
        if self.is_paraboloid:
            return profiles.paraboloid_slope(r, self.radius)
        return profiles.sphere_slope(r, self.radius)

    def lubrication_radius(self, gap: float) -> float:
        """Radius [m] where the profile height equals ``gap`` [m]: the radial extent of the pressure.

        ``sqrt(2 R D)`` for the paraboloid; ``sqrt(D (2R - D))`` (at most R) for the exact sphere.
        """
        if self.is_paraboloid:
            return math.sqrt(2.0 * self.radius * gap)
        return profiles.sphere_cap_radius_at_height(min(gap, self.radius), self.radius)

    def describe_line(self) -> str:
        return f"sphere R = {self.radius:.4g} m" + ("" if self.is_paraboloid else " (exact profile)")

    def to_dict(self) -> dict:
        # the paraboloid writes what files held before profiles existed
        return {"radius": self.radius} if self.is_paraboloid else {"radius": self.radius, "profile": self.profile}


@dataclass(frozen=True)
class BluntedCone:
    """Rigid conical probe with a spherical tip (a sharp AFM tip worn round, or a blunted indenter).

    A spherical cap of radius ``tip_radius`` joined tangentially to a cone of
    half angle ``half_angle`` (between the cone's surface and the axis) at
    ``r_t = R_t cos(alpha)``, where the cap's height is ``R_t (1 - sin alpha)``;
    beyond, the height grows as ``(r - r_t) cot(alpha)``. The lubrication
    domain ends at ``outer_radius`` (the Reynolds pressure vanishes there):
    for a cone the drag grows like ``ln(outer_radius)``, so it must be stated.
    Lubrication needs a small surface slope, ``cot(alpha) << 1`` (an obtuse
    cone) or a transition radius far outside the lubrication radius.

    Parameters
    ----------
    tip_radius : float
        Radius of the spherical tip R_t [m], > 0 (the apex curvature radius:
        scales such as ``sqrt(2 R D)`` use it as ``R``).
    half_angle : float
        Cone half angle alpha [rad], 0 < alpha < pi/2.
    outer_radius : float
        Edge of the lubrication domain [m], > r_t.
    """

    tip_radius: float
    half_angle: float
    outer_radius: float

    def __post_init__(self):
        object.__setattr__(self, "tip_radius", _checks.positive("tip_radius", self.tip_radius, "m"))
        alpha = _checks.real_number("half_angle", self.half_angle)
        if not 0.0 < alpha < math.pi / 2:
            raise ValueError(f"half_angle must be in (0, pi/2) rad (between the cone's surface and its axis), "
                             f"got {_checks.shown(alpha)}")
        object.__setattr__(self, "half_angle", alpha)
        a = _checks.positive("outer_radius", self.outer_radius, "m")
        r_t = self.transition_radius
        if not a > r_t:
            raise ValueError(f"outer_radius must be > the transition radius R_t cos(alpha) = {r_t:.6g} m (else the "
                             f"probe is a sphere: use Sphere(radius, profile='exact')), got {_checks.shown(a)}")
        object.__setattr__(self, "outer_radius", a)
        warn_if_implausible("BluntedCone", "tip_radius", self.tip_radius, kind="radius")
        warn_if_implausible("BluntedCone", "outer_radius", a, kind="radius")

    @property
    def radius(self) -> float:
        """Apex curvature radius [m] (= tip_radius), the ``R`` of the lubrication scales."""
        return self.tip_radius

    @property
    def transition_radius(self) -> float:
        """Radius [m] where the cap meets the cone, ``R_t cos(alpha)``."""
        return profiles.cone_transition(self.tip_radius, self.half_angle)[0]

    is_paraboloid = False

    @property
    def domain_radius(self) -> float:
        return self.outer_radius

    @property
    def grid_limit(self) -> float:
        return GRID_FRACTION * self.outer_radius

    @property
    def breakpoints(self) -> tuple:
        """The transition radius, where the curvature drops from ``~1/R_t`` to 0."""
        return (self.transition_radius,)

    def height(self, r):
        """Profile height above the apex [m] at radii ``0 <= r <= outer_radius`` [m]."""
        return profiles.blunted_cone_height(_radii(r, self.outer_radius), self.tip_radius, self.half_angle)

    def slope(self, r):
        """``dh/dr`` of :meth:`height`."""
        return profiles.blunted_cone_slope(_radii(r, self.outer_radius), self.tip_radius, self.half_angle)

    def lubrication_radius(self, gap: float) -> float:
        """Radius [m] where the profile height equals ``gap`` [m] (at most outer_radius)."""
        return min(profiles.blunted_cone_radius_at_height(gap, self.tip_radius, self.half_angle), self.outer_radius)

    def describe_line(self) -> str:
        return (f"blunted cone R_t = {self.tip_radius:.4g} m, half angle {math.degrees(self.half_angle):.4g} deg, "
                f"lubrication domain r < {self.outer_radius:.4g} m")

    def to_dict(self) -> dict:
        return {"probe": "blunted_cone", "tip_radius": self.tip_radius, "half_angle": self.half_angle,
                "outer_radius": self.outer_radius}


#: Probe classes by the ``probe`` key of their ``to_dict`` (a mapping without it is a Sphere).
PROBES = {"sphere": Sphere, "blunted_cone": BluntedCone}


def probe_from_dict(data):
    """Rebuild a probe from its ``to_dict`` mapping; a mapping without a ``probe`` key is a :class:`Sphere`."""
    if isinstance(data, Mapping) and "probe" in data:
        return _checks.from_registry(PROBES, "probe", data, "probe")
    return _checks.from_mapping(Sphere, data, "probe")


def _radii(r, limit, closed=True):
    try:
        r = np.asarray(r, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"r must be an array of radii [m], got {type(r).__name__} {_checks.shown(r)}") from None
    ok = np.isfinite(r) & (r >= 0) & ((r <= limit) if closed else (r < limit))
    if not np.all(ok):
        bad = float(r[~ok].ravel()[0]) if r.ndim else float(r)
        raise ValueError(f"r must lie in [0, {limit:.6g}{']' if closed else ')'} m (the probe's lubrication "
                         f"domain), got {bad!r}")
    return r


@dataclass(frozen=True)
class Fluid:
    """Incompressible Newtonian liquid.

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity mu [Pa s], > 0.
    density : float
        Mass density rho [kg/m^3], > 0; only used for the Womersley number.
    """

    viscosity: float
    density: float = WATER_DENSITY

    def __post_init__(self):
        object.__setattr__(self, "viscosity", _checks.positive("viscosity", self.viscosity, "Pa s"))
        object.__setattr__(self, "density", _checks.positive("density", self.density, "kg/m^3"))
        warn_if_implausible("Fluid", "viscosity", self.viscosity)
        warn_if_implausible("Fluid", "density", self.density)

    def to_dict(self) -> dict:
        return {"viscosity": self.viscosity, "density": self.density}
