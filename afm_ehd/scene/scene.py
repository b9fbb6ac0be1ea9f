"""A scene: what is simulated -- probe, liquid, wall, motion and surface forces."""
from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..physics._checks import shown as _shown
from ..numerics.far_field import ProfileFarField
from ..physics import _checks, profiles
from ..physics.surface_forces import surface_force_from_dict, validate_surface_forces
from ..physics.units import UnitWarning
from .bodies import PROBES, Fluid, Sphere, probe_from_dict
from .cantilever import Cantilever, cantilever_from_dict
from .contact_groups import contact_depth, contact_description
from .motion import MOTIONS, motion_from_dict
from .slip import Slip, slip_from_dict
from .validity import ModelValidityWarning
from .walls import WALLS, RigidWall, wall_from_dict

__all__ = ["Scene", "SceneDescription", "ModelValidityWarning", "ONE_WAY_THRESHOLD", "motion_frequency",
           "LUBRICATION_LIMIT", "WOMERSLEY_LIMIT", "MAX_COUPLING", "check_magnitudes"]

#: Coupling numbers below this mean the deflection may be computed from the
#: rigid-wall pressure without feeding back (one-way coupling). One-way coupling
#: drops terms of relative size ~ the coupling number, so this is the one-way
#: limit of the default accuracy preset (0.1 of its tolerance 1e-3); the solvers
#: scale it with the tolerance asked for (``Controls.one_way_limit``) and
#: :meth:`Scene.describe` judges by it, so both call the same scenes one-way.
ONE_WAY_THRESHOLD = 1e-4
#: Largest gap-to-radius ratio ``max_gap / R`` accepted without a warning.
LUBRICATION_LIMIT = 0.1
#: Largest Womersley number ``rho omega D^2 / mu`` accepted without a warning.
WOMERSLEY_LIMIT = 0.1
#: Largest estimated coupling number (one-way axis deflection over the minimum
#: gap) a solve can carry: the coupled system's condition number is at least
#: this large, so beyond 1 / machine epsilon no digit of the solution survives.
MAX_COUPLING = 1.0 / float(np.finfo(float).eps)

_TINY, _HUGE = sys.float_info.min, sys.float_info.max


def check_magnitudes(probe, fluid, wall, min_gap: float, max_gap: float, speed: float, surface_forces=(), *,
                     where: str = "scene", speed_label: str = "peak speed") -> None:
    """Reject inputs whose derived scales leave double precision, naming the inputs.

    Every parameter may be legal on its own (a radius of 1e308 m is a
    positive finite number) while a scale the solvers form from several of
    them over- or underflows -- the lubrication radius ``sqrt(2 R D)``, the
    viscous pressure ``3 mu R V / D^2`` and force ``6 pi mu R^2 V / D``, the
    Reynolds coefficient ``h^3 / 12 mu`` at the smallest and at the largest
    gap of the grid, the surface pressures at the minimum gap -- or the wall
    is so compliant that the estimated coupling number ``p C(1 / sqrt(2 R
    D_min)) / D_min`` exceeds :data:`MAX_COUPLING`. Such inputs would end in
    NaN, an overflow deep inside a solver or a message about an internal
    variable; this check raises one ValueError that names the inputs instead.

    Parameters
    ----------
    probe, fluid, wall
        Validated scene components.
    min_gap, max_gap : float
        Smallest and largest apex height [m].
    speed : float
        Peak sphere speed [m/s] (for a small oscillation, ``omega * min_gap``:
        the coupling number is then the deflection per unit amplitude).
    surface_forces : sequence of surface-force laws
    where : str
        Prefix of the message (the function or object being checked).
    speed_label : str
        How ``speed`` is described in the message.

    Raises
    ------
    ValueError
        Naming the offending scale, its value and the inputs it is formed from.
    """
    R, mu = probe.radius, fluid.viscosity
    inputs = (f"radius = {_checks.shown(R)} m, viscosity = {_checks.shown(mu)} Pa s, min gap = {_checks.shown(min_gap)} m, max gap = {_checks.shown(max_gap)} m, "
              f"{speed_label} = {_checks.shown(speed)} m/s")

    def scale(what, value, unit):
        if not _TINY <= abs(value) <= _HUGE:
            raise ValueError(f"{where}: {what} = {_checks.shown(value)} {unit} is outside double precision (magnitudes from "
                             f"{_TINY:.3g} to {_HUGE:.3g}); it is formed from {inputs}; use physical values")

    root_2r = math.sqrt(2.0) * math.sqrt(R)
    c_min = root_2r * math.sqrt(min_gap)
    scale("the lubrication radius sqrt(2 R D_min)", c_min, "m")
    # the solvers' grids reach 100 lubrication radii at the largest gap, up to 100 times further
    scale("the grid's outer radius 1e4 sqrt(2 R D_max)", 1e4 * root_2r * math.sqrt(max_gap), "m")
    p_visc = 3.0 * mu * R * (speed / min_gap) / min_gap
    scale("the viscous pressure scale 3 mu R V / D_min^2", p_visc, "Pa")
    scale("the viscous force scale 6 pi mu R^2 V / D_min", 6.0 * math.pi * mu * R * (R / min_gap) * speed, "N")
    scale("the Reynolds coefficient D_min^3 / (12 mu)", min_gap * min_gap * (min_gap / (12.0 * mu)), "m^3/(Pa s)")
    h_far = 1e8 * max_gap  # gap at the outer radius: D + r^2 / 2R
    scale("the Reynolds coefficient at the grid's outer radius (1e8 D_max)^3 / (12 mu)",
          h_far * h_far * (h_far / (12.0 * mu)), "m^3/(Pa s)")
    p_total = p_visc
    with np.errstate(all="ignore"):
        for f in surface_forces:
            p = float(f.pressure(min_gap))
            dp = float(f.dpressure_dgap(min_gap))
            if not (math.isfinite(p) and math.isfinite(dp)):
                raise ValueError(f"{where}: {_checks.shown(f)} gives a pressure of {_checks.shown(p)} Pa (gap derivative {_checks.shown(dp)} Pa/m) at the "
                                 f"minimum gap {_checks.shown(min_gap)} m, outside double precision; use physical values")
            p_total += abs(p)
        if wall.is_rigid:
            return
        compliance = float(wall.compliance(1.0 / c_min))
        coupling = p_total * compliance / min_gap
    if not coupling <= MAX_COUPLING:
        params = ", ".join(f"{k} = {_checks.shown(v)}" for k, v in wall.to_dict().items() if k != "wall")
        raise ValueError(
            f"{where}: the wall ({params}) is too compliant for these loads: the estimated one-way axis deflection "
            f"is {coupling:.3g} times the minimum gap (from {inputs}), beyond {MAX_COUPLING:.3g} = 1 / machine "
            "epsilon, where no digit of the coupled solution survives in double precision; use a stiffer wall, "
            "a larger gap or a slower motion")


def rigid_drag_ratio(probe, gap: float) -> float:
    """Rigid-wall Reynolds drag of ``probe`` at apex gap ``gap`` [m] over the paraboloid's ``6 pi mu R^2 V / D``.

    The drag is ``6 pi mu V int_0^a r^3 / h^3 dr`` (``p(a) = 0``, integrated by
    parts), evaluated on the solvers' far-field rule from the axis; exactly
    1 for the paraboloid.
    """
    if probe.is_paraboloid:
        return 1.0
    q = ProfileFarField(probe.height, 0.0, probe.domain_radius, probe.breakpoints).force(gap)
    return q * gap / (6.0 * math.pi * probe.radius**2)


def profile_groups(probe, min_gap: float, max_gap: float) -> dict:
    """The probe profile's entries of :meth:`Scene.describe` groups: its departure from the paraboloid.

    For the paraboloid, how far it is from the exact sphere: the relative gap
    difference ``(h_par - h_exact) / h_exact`` at ``10 sqrt(2 R D_min)``
    (where the pressure is down to ~1e-4 of its axis value; about
    ``r^2 / (4 R^2)`` there) and the relative rigid-wall drag difference at
    ``D_min`` (paraboloid over exact, about ``(D/R) (3 ln(R/D) - 3.5)``). For other profiles, the
    drag difference from the paraboloid of the same apex radius.
    """
    R = probe.radius
    if probe.is_paraboloid:
        r = min(10.0 * math.sqrt(2.0 * R * min_gap), R)
        exact = min_gap + float(profiles.sphere_height(r, R))
        return {"paraboloid gap error": ((min_gap + r * r / (2.0 * R)) / exact - 1.0,
                                         "h_paraboloid / h_exact_sphere - 1 at r = 10 sqrt(2 R D_min)"),
                "paraboloid drag error": (1.0 / rigid_drag_ratio(Sphere(R, "exact"), min_gap) - 1.0,
                                          "rigid drag, paraboloid / exact sphere - 1 at D_min")}
    name = "exact sphere" if isinstance(probe, Sphere) else "blunted cone"
    return {f"{name} drag / Taylor - 1": (rigid_drag_ratio(probe, min_gap) - 1.0,
                                          "rigid drag over the paraboloid's 6 pi mu R^2 V / D at D_min")}


#: Gap scale, as a fraction of the largest rest height, of a cantilever scene whose sphere reaches the wall.
CONTACT_GAP_FRACTION = 1e-3


def held_off_gap(radius: float, laws, spring_constant: float, rest_height: float, max_height: float) -> float:
    """Apex height [m] where a spring at rest height ``rest_height`` (<= 0) balances the laws' Derjaguin force.

    The largest stable root of ``F(Z) = k (Z - Z_rest)`` below ``max_height``
    (the first met coming from above, ``dF/dZ < k`` there); without one,
    :data:`CONTACT_GAP_FRACTION` ``* max_height``.
    """
    def excess(z):
        f = 0.0
        for law in laws:
            try:
                f += float(law.derjaguin_force(z, radius))
            except (ValueError, AttributeError):
                pass
        return f - spring_constant * (z - rest_height)

    z = np.geomspace(max_height * 1e-9, max_height, 400)[::-1]
    g = np.array([excess(v) for v in z])
    hit = np.nonzero((g[1:] > 0) & (g[:-1] <= 0))[0]
    if not hit.size:
        return CONTACT_GAP_FRACTION * max_height
    from scipy.optimize import brentq

    i = int(hit[0])
    return float(brentq(excess, z[i + 1], z[i], xtol=1e-12 * z[i], rtol=1e-13))


def motion_frequency(motion) -> float:
    """The motion's frequency [Hz]: an oscillation's own, else ``1 / (2 pi time scale)``."""
    return motion.characteristic_frequency


def _describe_viscoelastic(wall, motion, groups, scales, effects):
    """describe() lines of a viscoelastic wall: its modulus at the motion's frequency and how it is solved."""
    f = motion_frequency(motion)
    E = complex(wall.modulus.complex_modulus(2.0 * math.pi * f))
    scales["|E*(omega)|"] = (abs(E), "Pa", f"modulus magnitude at the motion's frequency {f:.4g} Hz")
    groups["tan delta"] = (E.imag / E.real, "loss tangent E''/E' at the motion's frequency")
    effects.append("viscoelastic deflection, two-way coupled: linear_response uses E*(omega) exactly; simulate "
                   "integrates the modulus's Prony form (one internal deflection per relaxation time"
                   + (", the dashpot as a viscous wall term" if getattr(wall.modulus, "viscosity", 0.0) else "")
                   + "); the coupling numbers use |E*| at the motion's frequency")


@dataclass(frozen=True)
class SceneDescription:
    """What a scene is and what will be computed for it.

    Attributes
    ----------
    groups : dict
        Dimensionless groups ``name -> (value, meaning)``.
    scales : dict
        Dimensional scales ``name -> (value, unit, meaning)``.
    coupling : str
        ``"rigid"``, ``"one-way"`` or ``"two-way"``.
    effects : list of str
        The physics the scene calls for.
    notes : list of str
        Caveats (validity warnings).
    """

    title: str
    groups: dict
    scales: dict
    coupling: str
    effects: list
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"title": self.title, "coupling": self.coupling, "effects": list(self.effects),
                "groups": {k: v[0] for k, v in self.groups.items()},
                "scales": {k: v[0] for k, v in self.scales.items()}, "notes": list(self.notes)}

    def __str__(self) -> str:
        lines = [self.title, "", "dimensionless groups:"]
        w = max((len(k) for k in self.groups), default=0)
        for k, (v, meaning) in self.groups.items():
            lines.append(f"  {k:<{w}}  {v:11.4g}   {meaning}")
        lines += ["", "scales:"]
        w = max((len(k) for k in self.scales), default=0)
        for k, (v, unit, meaning) in self.scales.items():
            lines.append(f"  {k:<{w}}  {v:11.4g} {unit:<4} {meaning}")
        lines += ["", f"elastic coupling: {self.coupling}", "computed: " + "; ".join(self.effects)]
        if self.notes:
            lines += [""] + [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    __repr__ = __str__


@dataclass(frozen=True)
class Scene:
    """Everything that defines one simulation.

    Parameters
    ----------
    probe : Sphere or BluntedCone
        The rigid probe (a sphere, paraboloid or exact profile, or a blunted cone).
    fluid : Fluid
        The liquid in the gap.
    wall : RigidWall, ElasticHalfSpace, ElasticLayer or ElasticBilayer
        The wall.
    motion : Oscillation, Approach, Recession or MeasuredMotion
        The prescribed motion: of the sphere's apex, or of the cantilever's
        base when there is a cantilever.
    surface_forces : sequence of surface-force laws
        e.g. ``(VanDerWaals(1e-20), DoubleLayer(0.1, concentration=1e-3))``;
        empty for hydrodynamics only.
    cantilever : Cantilever or None
        The spring carrying the sphere (see :mod:`afm_ehd.scene.cantilever`
        for the sign conventions). None (default): the apex follows the
        motion exactly.
    slip : Slip or None
        Navier slip lengths at the probe and the wall (see
        :mod:`afm_ehd.scene.slip`). None (default): no slip, and nothing of
        the slip model is evaluated.

    Raises
    ------
    TypeError
        A component of the wrong type (naming it).
    ValueError
        Two surface-force laws of one type, or magnitudes whose derived
        scales leave double precision (see :func:`check_magnitudes`), naming
        the inputs.

    Warns
    -----
    ModelValidityWarning
        When ``max_gap / R > LUBRICATION_LIMIT`` or the Womersley number
        exceeds ``WOMERSLEY_LIMIT``.
    """

    probe: Sphere
    fluid: Fluid
    wall: object
    motion: object
    surface_forces: tuple = ()
    cantilever: Cantilever | None = None
    slip: Slip | None = None

    def __post_init__(self):
        for name, value, kinds in (("probe", self.probe, tuple(PROBES.values())), ("fluid", self.fluid, (Fluid,)),
                                   ("wall", self.wall, tuple(WALLS.values())),
                                   ("motion", self.motion, tuple(MOTIONS.values()))):
            if not isinstance(value, kinds):
                allowed = ", ".join(k.__name__ for k in kinds)
                raise TypeError(f"{name} must be one of {allowed}, got {type(value).__name__} {_checks.shown(value)}")
        object.__setattr__(self, "surface_forces", validate_surface_forces(self.surface_forces))
        if self.cantilever is not None and not isinstance(self.cantilever, Cantilever):
            raise TypeError(f"cantilever must be a Cantilever or None, got {type(self.cantilever).__name__} "
                            f"{_shown(self.cantilever)}")
        if self.slip is not None and not isinstance(self.slip, Slip):
            raise TypeError(f"slip must be a Slip or None, got {type(self.slip).__name__} {_shown(self.slip)}")
        m = self.motion
        unloaded = self.unloaded_min_height
        if self.cantilever is None and not unloaded > 0 and isinstance(self.wall, RigidWall):
            raise ValueError(f"Scene: the smallest apex height is {_shown(unloaded)} m; it must be > 0 (the sphere "
                             "would touch the rigid wall); the apex may pass an elastic wall (indentation, see "
                             "simulate_contact), and with a Cantilever the base may pass the wall")
        if not self.rest_max_gap > 0:
            what = "base height plus the cantilever offset" if self.cantilever is not None else "apex height"
            raise ValueError(f"Scene: the largest {what} is {_shown(self.rest_max_gap)} m; it must be > 0 (the run "
                             "starts with the sphere off the wall)")
        if unloaded > 0:
            object.__setattr__(self, "_gap_scale", unloaded)
        elif self.cantilever is None:  # a prescribed apex indenting an elastic wall
            object.__setattr__(self, "_gap_scale", CONTACT_GAP_FRACTION * self.rest_max_gap)
        else:
            object.__setattr__(self, "_gap_scale", held_off_gap(self.probe.radius, self.surface_forces,
                                                              self.cantilever.spring_constant, unloaded,
                                                              self.rest_max_gap))
        for what, value in (("duration", m.duration), ("time scale", m.time_scale)):
            if not _TINY <= value <= _HUGE:
                raise ValueError(f"Scene: the motion's {what} = {_checks.shown(value)} s is outside double precision; "
                                 f"it is formed from {_checks.shown(m)}")
        check_magnitudes(self.probe, self.fluid, self.wall, self.rest_min_gap, self.rest_max_gap, m.max_speed,
                         self.surface_forces, where="Scene")
        eps = self.rest_max_gap / self.probe.radius
        if eps > LUBRICATION_LIMIT:
            warnings.warn(f"max_gap / radius = {eps:.3g} > {LUBRICATION_LIMIT}: the lubrication (small-gap) "
                          "approximation is doubtful", ModelValidityWarning, stacklevel=3)
        wo = self.womersley_number
        if wo > WOMERSLEY_LIMIT:
            warnings.warn(f"Womersley number rho omega D^2 / mu = {wo:.3g} > {WOMERSLEY_LIMIT}: liquid inertia "
                          "is not negligible, Reynolds lubrication is doubtful", ModelValidityWarning, stacklevel=3)

    # -- scales ---------------------------------------------------------------
    @property
    def unloaded_min_height(self) -> float:
        """Smallest unloaded apex height [m]: the motion's minimum (plus the cantilever offset); may be <= 0
        with a cantilever (the base passes the wall)."""
        return self.motion.min_gap + (self.cantilever.offset if self.cantilever is not None else 0.0)

    @property
    def rest_min_gap(self) -> float:
        """Smallest gap scale [m] of the run (grids, magnitudes, descriptions).

        The smallest unloaded apex height when it is > 0. When a cantilever's
        base passes the wall (:attr:`unloaded_min_height` <= 0) it is the gap
        at which the spring balances the surface forces on a rigid wall
        (Derjaguin), ``k (Z - Z_rest) = F(Z)``, at the deepest base height --
        a repulsive double layer holding the sphere off the wall -- or, when
        nothing holds it off (the sphere reaches the wall),
        :data:`CONTACT_GAP_FRACTION` of the largest rest height (as for a
        prescribed apex that indents an elastic wall).
        """
        return self._gap_scale  # (set in __post_init__; not a dataclass field, so fields() and replace() are as before)

    @property
    def rest_max_gap(self) -> float:
        """Largest unloaded apex height [m]."""
        return self.motion.max_gap + (self.cantilever.offset if self.cantilever is not None else 0.0)

    @property
    def lubrication_radius(self) -> float:
        """``sqrt(2 R D_min)`` [m]: radial extent of the pressure at closest approach."""
        return math.sqrt(2.0 * self.probe.radius * self.rest_min_gap)

    @property
    def womersley_number(self) -> float:
        D = self.motion.reference_gap
        return self.fluid.density * D * D / (self.fluid.viscosity * self.motion.time_scale)

    def viscous_pressure_scale(self) -> float:
        """Rigid-wall axis pressure ``3 mu R V_max / D_min^2`` [Pa] (the paper's Pi, viscous part)."""
        return 3.0 * self.fluid.viscosity * self.probe.radius * self.motion.max_speed / self.rest_min_gap**2

    def one_way_axis_deflection(self) -> dict:
        """Axis deflection [m] under the rigid-wall pressures at closest approach, by component.

        The hydrodynamic part uses the peak speed at the minimum gap (an upper
        bound for an oscillation); surface forces use the rigid gap
        ``D_min + r^2 / 2R``. Zero for a rigid wall.
        """
        R = self.probe.radius
        h_min = self.rest_min_gap
        out = {}
        if isinstance(self.wall, RigidWall):
            out["hydrodynamic"] = 0.0
            for f in self.surface_forces:
                out[f.name] = 0.0
            return out
        p_hd = self.viscous_pressure_scale()
        ell = self.lubrication_radius
        # a viscoelastic wall is estimated at |E*| of the motion's frequency
        wall = self.wall.at_frequency(motion_frequency(self.motion)) if self.wall.is_viscoelastic else self.wall
        out["hydrodynamic"] = float(wall.deflection(lambda r: p_hd / (1.0 + r**2 / ell**2) ** 2, [0.0],
                                                        length_scale=ell, resolution="fast")[0])
        for f in self.surface_forces:
            out[f.name] = float(wall.deflection(lambda r, f=f: f.pressure(h_min + r**2 / (2.0 * R)), [0.0],
                                                    length_scale=ell, resolution="fast")[0])
        return out

    # -- description ------------------------------------------------------------
    def describe(self) -> SceneDescription:
        """Dimensionless groups, coupling estimate and what will be computed.

        The elastic coupling is judged from the one-way axis deflection ``w``
        (see :meth:`one_way_axis_deflection`): ``w / D_min`` measures how much
        the deflection changes the gap, ``w / h0`` how much its rate competes
        with the sphere's own speed in the Reynolds equation (the paper's
        ``theta / (alpha epsilon)``). Both below :data:`ONE_WAY_THRESHOLD`
        means one-way coupling.

        A scene whose unloaded reference apex height is below the undeformed
        wall (an :class:`~afm_ehd.scene.motion.IndentationModulation`: the
        apex held at ``-depth``) works in contact, where those out-of-contact
        groups would be formed from a negative gap: its description gives the
        contact's groups instead (``delta/R``, ``A/delta``, ``L/a`` for a
        layer, ``omega tau`` and ``tan delta`` for a viscoelastic wall) and
        Hertz's scales, and says that the out-of-contact groups do not apply
        (:mod:`afm_ehd.scene.contact_groups`).
        """
        m, R = self.motion, self.probe.radius
        if contact_depth(self) > 0:  # an indentation: the out-of-contact groups would be formed from a negative gap
            return self._describe_contact()
        D, h0 = m.reference_gap, m.half_range
        groups = {
            "epsilon = D/R": (D / R, "gap over radius (lubrication needs << 1)"),
            "alpha = h0/D": (h0 / D, "amplitude (half travel) over gap"),
        }
        thickness = self.wall.thickness
        if thickness is not None:
            groups["script-L = L/sqrt(RD)"] = (thickness / math.sqrt(R * D),
                                               "thickness over lubrication radius (thin << 1 << semi-infinite)")
        groups["Womersley"] = (self.womersley_number, "rho omega D^2 / mu (inertia, needs << 1)")
        groups.update(profile_groups(self.probe, self.rest_min_gap, self.rest_max_gap))
        p_visc = self.viscous_pressure_scale()
        h_min = self.rest_min_gap
        self._surface_force_groups(groups, p_visc, h_min)
        scales = {
            "D": (D, "m", "reference gap"),
            "h0": (h0, "m", "amplitude / half travel"),
            "sqrt(2 R D_min)": (self.lubrication_radius, "m", "radial extent of the pressure"),
            "V_max": (m.max_speed, "m/s", "peak sphere speed"),
            "3 mu R V / D_min^2": (p_visc, "Pa", "viscous pressure scale"),
        }
        effects = ["hydrodynamics (Reynolds)"]
        effects += [f.name.replace("_", " ") for f in self.surface_forces]
        coupling = self._wall_coupling(groups, scales, effects, h_min, h0)
        if not self.surface_forces:
            effects.append("no surface forces")
        self._slip_and_cantilever(groups, scales, effects, h_min)
        notes = []
        if m.max_gap / R > LUBRICATION_LIMIT:
            notes.append("largest gap not small against radius: lubrication doubtful")
        if self.womersley_number > WOMERSLEY_LIMIT:
            notes.append("Womersley number not small: inertia neglected")
        return SceneDescription(self._title(), groups, scales, coupling, effects, notes)

    def _describe_contact(self) -> SceneDescription:
        """describe() of a scene whose reference apex is below the undeformed wall (see :mod:`.contact_groups`)."""
        groups, scales, effects, notes = contact_description(self, motion_frequency(self.motion))
        effects[1:1] = [f.name.replace("_", " ") + " (out of contact)" for f in self.surface_forces]
        self._slip(groups, scales, effects, self.rest_min_gap)
        if self.cantilever is not None:
            k = self.cantilever.spring_constant
            scales["k"] = (k, "N/m", "cantilever spring constant")
            groups["k_contact/k"] = (scales["k_contact"][0] / k, "contact stiffness over spring constant (the apex "
                                                                  "follows ~ k / (k + k_contact) of the base's modulation)")
            effects.append(f"{self.cantilever.describe_line()}: the motion drives the base, the apex height follows "
                           "from the force balance F = k d, d = Z - Z_base - offset")
        if self.rest_max_gap / self.probe.radius > LUBRICATION_LIMIT:
            notes.append("largest gap not small against radius: lubrication doubtful")
        if groups["Womersley"][0] > WOMERSLEY_LIMIT:
            notes.append("Womersley number not small: inertia neglected")
        return SceneDescription(self._title(), groups, scales, "two-way", effects, notes)

    def _title(self) -> str:
        return (f"Scene: {self.probe.describe_line()} in liquid mu = {self.fluid.viscosity:.4g} Pa s; "
                f"{self.wall.describe_lines()[0]}; {self.motion.name} {self._motion_text()}"
                + (f"; {self.cantilever.describe_line()}" if self.cantilever is not None else "")
                + (f"; {self.slip.describe_line()}" if self.slip is not None else ""))

    def _surface_force_groups(self, groups: dict, p_visc: float, h_min: float) -> None:
        """Each surface force's pressure over the viscous pressure at the minimum gap, into ``groups``."""
        for f in self.surface_forces:
            if f.pressure_group is not None:  # the paper's groups: script-H (van der Waals), script-R (EDL)
                symbol, what = f.pressure_group
                groups[symbol] = (abs(float(f.pressure(h_min))) / p_visc, f"{what} / viscous pressure at D - h0")
            elif f.is_oscillating:  # its local value may sit at a node of the cosine
                groups[f"{f.name}/viscous"] = (float(f.envelope(h_min)) / p_visc,
                                               f"{f.name} pressure envelope / viscous pressure at D - h0")
            else:
                groups[f"{f.name}/viscous"] = (abs(float(f.pressure(h_min))) / p_visc,
                                               f"|{f.name.replace('_', ' ')} pressure| / viscous pressure at D - h0")
            if f.characteristic_length is not None:  # short-range laws: how far into their range the sphere comes
                label, meaning = f.characteristic_label
                groups[f"D_min/{label}"] = (h_min / f.characteristic_length, f"minimum gap over {meaning}")

    def _wall_coupling(self, groups: dict, scales: dict, effects: list, h_min: float, h0: float) -> str:
        """The coupling (rigid, one-way, two-way) and the wall's groups, scales and effects."""
        m = self.motion
        if isinstance(self.wall, RigidWall):
            coupling = "rigid"
            effects.append("no elastic solve (rigid wall)")
        else:
            w = self.one_way_axis_deflection()
            w_max = max(abs(v) for v in w.values())
            groups["w/D_min"] = (w_max / h_min, "one-way axis deflection over minimum gap")
            groups["w/h0"] = (w_max / h0, "deflection over amplitude (rate coupling)")
            scales["w_one_way"] = (w_max, "m", "axis deflection under rigid-wall pressure")
            strong = max(w_max / h_min, w_max / h0) >= ONE_WAY_THRESHOLD
            coupling = "two-way" if strong else "one-way"
            if self.wall.is_viscoelastic:
                _describe_viscoelastic(self.wall, m, groups, scales, effects)
                coupling = "two-way"  # simulate integrates the wall's memory; no one-way shortcut
            else:
                effects.append("elastic deflection, " + ("two-way coupled (deflection feeds back into the pressure)"
                                                        if strong else "one-way (rigid-wall pressure loads the wall)"))
        return coupling

    def _slip_and_cantilever(self, groups: dict, scales: dict, effects: list, h_min: float) -> None:
        """The slip lengths' and the cantilever's groups, scales and effects."""
        m, R, mu = self.motion, self.probe.radius, self.fluid.viscosity
        self._slip(groups, scales, effects, h_min)
        if self.cantilever is not None:
            c = self.cantilever
            scales["k"] = (c.spring_constant, "N/m", "cantilever spring constant")
            F_visc = 6.0 * math.pi * mu * R * R * m.max_speed / self.rest_min_gap
            scales["F_visc / k"] = (F_visc / c.spring_constant, "m", "cantilever deflection under the viscous force")
            effects.append(f"{c.describe_line()}: the motion drives the base, the apex height follows from the "
                           "force balance F = k d, d = Z - Z_base - offset")

    def _slip(self, groups: dict, scales: dict, effects: list, h_min: float) -> None:
        """The slip lengths' groups, scales and effects."""
        if self.slip is not None:
            b = self.slip
            groups["b_probe/D_min"] = (b.probe / h_min, "probe slip length over minimum gap")
            groups["b_wall/D_min"] = (b.wall / h_min, "wall slip length over minimum gap")
            scales["b_probe"] = (b.probe, "m", "Navier slip length on the probe")
            scales["b_wall"] = (b.wall, "m", "Navier slip length on the wall")
            groups["f*(D_min)"] = (float(b.drag_factor(h_min)), "rigid-wall drag with slip over no-slip drag at D_min")
            effects.append(("Navier slip in the Reynolds mobility h^3 f(h) / 12 mu" if b.active
                            else "zero slip lengths: the no-slip mobility"))

    def _motion_text(self) -> str:
        return self.motion.describe_line()

    # -- serialisation --------------------------------------------------------------
    def to_dict(self) -> dict:
        out = {"probe": self.probe.to_dict(), "fluid": self.fluid.to_dict(), "wall": self.wall.to_dict(),
               "motion": self.motion.to_dict(), "surface_forces": [f.to_dict() for f in self.surface_forces]}
        if self.cantilever is not None:
            out["cantilever"] = self.cantilever.to_dict()
        if self.slip is not None:
            out["slip"] = self.slip.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        """Rebuild a scene from :meth:`to_dict` output (validity warnings are silenced).

        Raises TypeError if ``data`` or one of its entries is not a mapping,
        and ValueError for missing or unknown keys, naming them.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"scene data must be a mapping (Scene.to_dict() output), got {type(data).__name__}")
        keys = ("probe", "fluid", "wall", "motion", "surface_forces", "cantilever", "slip")
        missing = [k for k in keys[:4] if k not in data]
        extra = sorted(str(k) for k in set(data) - set(keys))
        if missing or extra:
            raise ValueError(f"scene data needs the keys {list(keys)} (surface_forces, cantilever and slip optional); "
                             f"missing {missing}, unexpected {extra}")
        laws = data.get("surface_forces", ())
        if isinstance(laws, (str, bytes, Mapping)) or not hasattr(laws, "__iter__"):
            raise TypeError(f"scene data 'surface_forces' must be a list of law mappings, got {type(laws).__name__}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)
            warnings.simplefilter("ignore", UnitWarning)  # warned when the scene was made
            return cls(probe_from_dict(data["probe"]),
                       _checks.from_mapping(Fluid, data["fluid"], "fluid"), wall_from_dict(data["wall"]),
                       motion_from_dict(data["motion"]), tuple(surface_force_from_dict(f) for f in laws),
                       cantilever_from_dict(data.get("cantilever")), slip_from_dict(data.get("slip")))
