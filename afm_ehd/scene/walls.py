"""The wall the sphere moves against: rigid, elastic half-space or bonded layer.

Every wall offers

* ``compliance(k)`` -- Hankel-space compliance ``C(k)`` [m^3/N] with
  ``w~(k) = C(k) p~(k)`` (see :mod:`afm_ehd.physics.elasticity`);
* ``deflection(pressure, r)`` -- the surface deflection [m] at radii ``r``
  under an axisymmetric pressure, given as a callable ``p(r)`` [Pa] or as
  nodal values on a :class:`~afm_ehd.numerics.grid.RadialGrid`;
* ``deflection_operator(grid, targets)`` -- the discretised operator the
  solvers reuse.

Deflection ``w > 0`` pushes the wall surface away from the sphere.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import warnings

import numpy as np

from ..physics._checks import shown as _shown
from ..numerics.deflection import DeflectionOperator, WallResponse, build_deflection_operator
from ..numerics.grid import RadialGrid
from ..numerics.breakpoints import find_breakpoints
from ..physics import _checks
from ..physics.units import warn_if_implausible
from ..physics import elasticity as el
from ..physics import viscoelasticity as ve
from .validity import ModelValidityWarning

__all__ = ["RigidWall", "ElasticHalfSpace", "ElasticLayer", "ElasticBilayer", "ViscoelasticHalfSpace",
           "ViscoelasticLayer", "WALLS", "wall_from_dict", "RESOLUTIONS",
           "grid_options"]

#: Radial grid presets (for the solvers and for :meth:`deflection` with a
#: callable pressure): nodes per panel, core panel width and outer growth ratio
#: (lengths in units of the pressure's length scale). ``"reference"`` is an
#: over-resolved grid for convergence checks. Measured errors are in
#: docs/convergence.md.
RESOLUTIONS = {
    "fast": dict(order=8, core_panel=0.5, growth=1.6),
    "default": dict(order=10, core_panel=0.5, growth=1.5),
    "accurate": dict(order=12, core_panel=0.35, growth=1.4),
    "reference": dict(order=14, core_panel=0.25, growth=1.3),
}


def grid_options(resolution) -> dict:
    """Grid options for ``resolution``: a name in :data:`RESOLUTIONS` or a mapping
    with keys ``order`` (int, 2-40), ``core_panel`` (> 0, <= 4) and ``growth`` (> 1, <= 4)."""
    if isinstance(resolution, str):
        if resolution not in RESOLUTIONS:
            raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)} or a mapping of grid options, "
                             f"got {_checks.shown(resolution)}")
        return dict(RESOLUTIONS[resolution])
    if not hasattr(resolution, "keys"):
        raise TypeError(f"resolution must be a preset name or a mapping, got {type(resolution).__name__}")
    extra = set(resolution) - {"order", "core_panel", "growth"}
    if extra or len(resolution) != 3:
        raise ValueError(f"resolution mapping needs exactly the keys 'order', 'core_panel', 'growth', "
                         f"got {sorted(resolution)}")
    order = _checks.positive_int("resolution['order']", resolution["order"])
    if not 2 <= order <= 40:
        raise ValueError(f"resolution['order'] must be in [2, 40], got {_checks.shown(order)}")
    core_panel = _checks.positive("resolution['core_panel']", resolution["core_panel"])
    if core_panel > 4.0:
        raise ValueError(f"resolution['core_panel'] must be <= 4 length scales, got {_checks.shown(core_panel)}")
    growth = _checks.real_number("resolution['growth']", resolution["growth"])
    if not 1.0 < growth <= 4.0:
        raise ValueError(f"resolution['growth'] must be in (1, 4], got {_checks.shown(growth)}")
    return dict(order=order, core_panel=core_panel, growth=growth)


def _estimate_length_scale(pressure) -> float:
    """Radius [m] where |p| first falls to half its axis value (searched over 1e-12..1 m)."""
    r = np.logspace(-12, 0, 1201)
    p = np.abs(np.asarray(pressure(r), dtype=float))
    if p.shape != r.shape or not np.all(np.isfinite(p)):
        raise ValueError("pressure(r) must return finite values of the same shape as r")
    peak = p.max()
    if peak == 0.0:
        return 1e-6
    below = np.nonzero(p < 0.5 * p[0] if p[0] > 0 else p < 0.5 * peak)[0]
    ell = float(r[below[0]]) if below.size else 1e-2
    r_peak = float(r[np.argmax(p)])
    if p[0] < 0.5 * peak or r_peak > 2.0 * ell:
        warnings.warn(f"the pressure peaks off the axis (at r = {r_peak:.3g} m): the estimated length scale "
                      f"{ell:.3g} m may not resolve it; pass length_scale (the finest radial scale) and "
                      "breakpoints", ModelValidityWarning, stacklevel=4)
    return ell


class _Wall:
    """Shared behaviour of the wall types (not public).

    Every wall answers ``is_rigid``, ``is_viscoelastic``, ``thickness``
    (the top layer's [m], None for a half-space or a rigid wall) and
    ``total_thickness`` (all its layers' [m], None likewise), so callers
    ask the wall rather than test its type or its attributes.
    """

    name: ClassVar[str]

    @property
    def response(self) -> WallResponse:
        raise NotImplementedError

    @property
    def is_rigid(self) -> bool:
        return False

    @property
    def is_viscoelastic(self) -> bool:
        """True for a wall whose modulus depends on frequency (it has ``modulus``, ``at_frequency``)."""
        return False

    @property
    def total_thickness(self) -> float | None:
        """Thickness [m] of all the wall's deformable layers above its rigid base; None for a half-space or a rigid
        wall (the bilayer adds its base layer)."""
        return self.thickness

    def default_r_max(self, length_scale: float) -> float:
        """Outer grid radius [m] for a pressure of radial scale ``length_scale``.

        At 100 length scales the Reynolds pressure has fallen to 1e-8 of its
        axis value and carries 1e-4 of the force (which the solvers add in
        closed form); the deflection's slow far field needs no grid there
        because the ring kernels are exact at any distance.
        """
        return 100.0 * length_scale

    def deflection_operator(self, grid: RadialGrid, targets=None) -> DeflectionOperator:
        """Pressure-to-deflection operator for pressures on ``grid`` (see :mod:`afm_ehd.numerics.deflection`)."""
        return build_deflection_operator(grid, self.response, targets)

    def deflection(self, pressure, r=None, *, grid: RadialGrid | None = None, length_scale: float | None = None,
                   breakpoints=(), resolution: str = "default") -> np.ndarray:
        """Surface deflection [m] under an axisymmetric pressure.

        Parameters
        ----------
        pressure : callable or array_like
            Either a vectorised callable ``p(r)`` [Pa] of radius [m], or
            nodal pressures [Pa] on ``grid``.
        r : array_like, optional
            Radii [m] where the deflection is wanted. Required for a callable
            pressure; defaults to the grid nodes for nodal pressures.
        grid : RadialGrid, optional
            The grid of nodal pressures (array form only).
        length_scale : float, optional
            Radius [m] over which the pressure varies, e.g. ``sqrt(2 R D)``
            for a sphere at gap ``D``. Estimated from the callable (radius of
            half the axis value) when not given.
        breakpoints : sequence of float
            Radii [m] where the pressure jumps or has a kink or root
            singularity (edge of a loaded disc or of a Hertz contact); the
            grid is graded towards them. When none are given they are
            found from the callable (edges of its support, jumps, kinks:
            :func:`afm_ehd.numerics.breakpoints.find_breakpoints`), so a
            disc or Hertz load meets the grid's accuracy without them.
        resolution : {"fast", "default", "accurate"}
            Grid preset for the callable form (see :data:`RESOLUTIONS`).

        Returns
        -------
        numpy.ndarray
            Deflection [m] at ``r``. The pressure is taken as zero beyond the
            grid's outer radius (100 length scales for a half-space, or twice
            the largest requested radius).
        """
        if callable(pressure):
            if r is None:
                raise ValueError("r (radii [m] where the deflection is wanted) is required for a callable pressure")
            r_arr = _checks.finite_array("r", r)
            if np.any(r_arr < 0):
                raise ValueError(f"r must be >= 0 m, found {_shown(r_arr[r_arr < 0].ravel()[0])}")
            if np.ndim(breakpoints) == 0:
                breakpoints = (breakpoints,)
            breakpoints = tuple(_checks.positive(f"breakpoints[{i}]", b, "m") for i, b in enumerate(breakpoints))
            options = grid_options(resolution)
            ell = _estimate_length_scale(pressure) if length_scale is None else _checks.positive("length_scale", length_scale, "m")
            r_max = max(self.default_r_max(ell), 2.0 * float(r_arr.max()), 2.0 * max(breakpoints, default=0.0))
            if not breakpoints and not self.is_rigid:
                # unmarked jumps, kinks and support edges cost 1-2 % at any grid: find them
                breakpoints = find_breakpoints(pressure, 1e-4 * ell, r_max)
            # continuous (Lobatto) panels unless there are discontinuities
            kind = "gauss" if len(tuple(breakpoints)) else "lobatto"
            grid = RadialGrid.stretched(ell, r_max, kind=kind, breakpoints=tuple(breakpoints),
                                        **options)
            p_nodes = np.asarray(pressure(grid.nodes), dtype=float)
            if p_nodes.shape != grid.nodes.shape or not np.all(np.isfinite(p_nodes)):
                raise ValueError("pressure(r) must return finite values of the same shape as r")
            if self.is_rigid:
                return np.zeros_like(r_arr)
            op = self.deflection_operator(grid, r_arr.ravel())
            return op(p_nodes).reshape(r_arr.shape)
        if pressure is None or isinstance(pressure, (str, bytes)) or not hasattr(pressure, "__len__"):
            raise TypeError(f"pressure must be a callable p(r) [Pa] or an array of nodal values [Pa], "
                            f"got {type(pressure).__name__}")
        if grid is None:
            raise ValueError("grid is required when pressure is given as nodal values")
        if not isinstance(grid, RadialGrid):
            raise TypeError(f"grid must be a RadialGrid, got {type(grid).__name__}")
        p_nodes = _checks.finite_array("pressure", pressure)
        if p_nodes.ndim == 0 or p_nodes.shape[-1] != grid.size:
            raise ValueError(f"pressure must hold one value per grid node ({grid.size}), got shape {p_nodes.shape}")
        op = self.deflection_operator(grid, None if r is None else _checks.finite_array("r", r).ravel())
        return op(p_nodes)


@dataclass(frozen=True)
class RigidWall(_Wall):
    """A wall that does not deform."""

    name: ClassVar[str] = "rigid"
    thickness: ClassVar[None] = None
    poisson_ratio: ClassVar[None] = None

    @property
    def is_rigid(self) -> bool:
        return True

    @property
    def response(self) -> WallResponse:
        return WallResponse(self.compliance, None, None)

    def compliance(self, k) -> np.ndarray:
        """Zero compliance [m^3/N]."""
        return np.zeros_like(np.asarray(k, dtype=float))

    def to_dict(self) -> dict:
        return {"wall": self.name}

    def describe_lines(self) -> list[str]:
        return ["rigid wall"]

    def default_r_max(self, length_scale: float) -> float:
        # no deflection far field; the hydrodynamic far field is added in closed form
        return 40.0 * length_scale


@dataclass(frozen=True)
class _ElasticWall(_Wall):
    """Isotropic linear-elastic material parameters shared by the elastic walls."""

    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self):
        object.__setattr__(self, "youngs_modulus", _checks.positive("youngs_modulus", self.youngs_modulus, "Pa"))
        object.__setattr__(self, "poisson_ratio", _checks.poisson_ratio("poisson_ratio", self.poisson_ratio))
        warn_if_implausible(type(self).__name__, "youngs_modulus", self.youngs_modulus)

    @property
    def shear_modulus(self) -> float:
        """G = E / 2(1 + nu) [Pa]."""
        return el.shear_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def plane_strain_modulus(self) -> float:
        """E* = E / (1 - nu^2) [Pa]."""
        return el.plane_strain_modulus(self.youngs_modulus, self.poisson_ratio)



@dataclass(frozen=True)
class ElasticHalfSpace(_ElasticWall):
    """Semi-infinite linear-elastic wall.

    Parameters
    ----------
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio nu in (-1, 0.5]; 0.5 (incompressible) is exact.
    """

    name: ClassVar[str] = "elastic_half_space"
    thickness: ClassVar[None] = None

    @property
    def response(self) -> WallResponse:
        return WallResponse(self.compliance, self.plane_strain_modulus, None)

    def compliance(self, k) -> np.ndarray:
        """``2 / (E* k)`` [m^3/N]."""
        return el.halfspace_compliance(k, self.youngs_modulus, self.poisson_ratio)

    def to_dict(self) -> dict:
        return {"wall": self.name, "youngs_modulus": self.youngs_modulus, "poisson_ratio": self.poisson_ratio}

    def describe_lines(self) -> list[str]:
        return [f"elastic half-space, E = {self.youngs_modulus:.4g} Pa, nu = {self.poisson_ratio:g}"]


@dataclass(frozen=True)
class ElasticLayer(_ElasticWall):
    """Linear-elastic layer of thickness L bonded to a rigid base.

    The top surface is shear-free (the liquid carries no significant shear
    stress at lubrication scale); the base is perfectly bonded.

    Parameters
    ----------
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    poisson_ratio : float
        Poisson ratio nu in (-1, 0.5]; 0.5 (incompressible) is exact.
    thickness : float
        Layer thickness L [m], > 0.
    """

    thickness: float
    name: ClassVar[str] = "elastic_layer"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "thickness", _checks.positive("thickness", self.thickness, "m"))
        warn_if_implausible(type(self).__name__, "thickness", self.thickness)

    @property
    def response(self) -> WallResponse:
        return WallResponse(self.compliance, self.plane_strain_modulus, self.thickness,
                            self.youngs_modulus, self.poisson_ratio)

    def compliance(self, k) -> np.ndarray:
        """Bonded-layer compliance [m^3/N] (see :func:`afm_ehd.physics.elasticity.layer_compliance`)."""
        return el.layer_compliance(k, self.youngs_modulus, self.poisson_ratio, self.thickness)

    @property
    def winkler_compliance(self) -> float:
        """``C(0) = L / (lambda + 2 G)`` [m^3/N]: thin compressible-layer limit."""
        return el.layer_compliance_at_zero(self.youngs_modulus, self.poisson_ratio, self.thickness)

    def default_r_max(self, length_scale: float) -> float:
        # A bonded layer's deflection decays like the pressure beyond a few
        # thicknesses, so thin layers need less than the half-space's 100 scales.
        return min(100.0 * length_scale, max(40.0 * length_scale, 40.0 * self.thickness))

    def to_dict(self) -> dict:
        return {"wall": self.name, "youngs_modulus": self.youngs_modulus, "poisson_ratio": self.poisson_ratio,
                "thickness": self.thickness}

    def describe_lines(self) -> list[str]:
        return [f"elastic layer on rigid base, E = {self.youngs_modulus:.4g} Pa, nu = {self.poisson_ratio:g}, "
                f"L = {self.thickness:.4g} m"]


@dataclass(frozen=True)
class ElasticBilayer(_ElasticWall):
    """Two linear-elastic layers on a rigid base (a coating on a soft underlayer, a cell on a gel).

    The top layer (E, nu, L) is perfectly bonded to the base layer (E_b, nu_b,
    L_b), which is perfectly bonded to a rigid base; shear-free top surface.
    The compliance is :func:`afm_ehd.physics.elasticity.bilayer_compliance`;
    the deflection operator is the one every layered wall gets (the top
    layer's half-space part with exact ring kernels, plus the remainder,
    which decays like ``exp(-2 k L)``, in Hankel space; or the full
    compliance in Hankel space), without the single layer's local
    thin-layer series, so very thin coatings under large spheres cost more
    to set up than an :class:`ElasticLayer`.

    Parameters
    ----------
    youngs_modulus, poisson_ratio : float
        Top layer: E [Pa] > 0 and nu in (-1, 0.5].
    thickness : float
        Top layer thickness L [m], > 0.
    base_youngs_modulus, base_poisson_ratio : float
        Second layer: E_b [Pa] > 0 and nu_b in (-1, 0.5].
    base_thickness : float
        Second layer thickness L_b [m], > 0.
    """

    thickness: float
    base_youngs_modulus: float
    base_poisson_ratio: float
    base_thickness: float
    name: ClassVar[str] = "elastic_bilayer"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "thickness", _checks.positive("thickness", self.thickness, "m"))
        object.__setattr__(self, "base_youngs_modulus",
                           _checks.positive("base_youngs_modulus", self.base_youngs_modulus, "Pa"))
        object.__setattr__(self, "base_poisson_ratio",
                           _checks.poisson_ratio("base_poisson_ratio", self.base_poisson_ratio))
        object.__setattr__(self, "base_thickness", _checks.positive("base_thickness", self.base_thickness, "m"))
        warn_if_implausible(type(self).__name__, "thickness", self.thickness)
        warn_if_implausible(type(self).__name__, "base_youngs_modulus", self.base_youngs_modulus,
                            kind="youngs_modulus")
        warn_if_implausible(type(self).__name__, "base_thickness", self.base_thickness, kind="thickness")

    @property
    def response(self) -> WallResponse:
        # E* of the top layer: the half-space the wall tends to at short wavelength; the top
        # thickness sets the remainder's decay. No E/nu: the single-layer series does not apply.
        return WallResponse(self.compliance, self.plane_strain_modulus, self.thickness)

    def compliance(self, k) -> np.ndarray:
        """Bilayer compliance [m^3/N] (see :func:`afm_ehd.physics.elasticity.bilayer_compliance`)."""
        return el.bilayer_compliance(k, self.youngs_modulus, self.poisson_ratio, self.thickness,
                                     self.base_youngs_modulus, self.base_poisson_ratio, self.base_thickness)

    @property
    def total_thickness(self) -> float:
        """L + L_b [m]."""
        return self.thickness + self.base_thickness

    def default_r_max(self, length_scale: float) -> float:
        # as a single layer of the total thickness: the deflection decays beyond a few of it
        return min(100.0 * length_scale, max(40.0 * length_scale, 40.0 * self.total_thickness))

    def to_dict(self) -> dict:
        return {"wall": self.name, "youngs_modulus": self.youngs_modulus, "poisson_ratio": self.poisson_ratio,
                "thickness": self.thickness, "base_youngs_modulus": self.base_youngs_modulus,
                "base_poisson_ratio": self.base_poisson_ratio, "base_thickness": self.base_thickness}

    def describe_lines(self) -> list[str]:
        return [f"elastic bilayer on rigid base: top E = {self.youngs_modulus:.4g} Pa, nu = {self.poisson_ratio:g}, "
                f"L = {self.thickness:.4g} m; base layer E = {self.base_youngs_modulus:.4g} Pa, "
                f"nu = {self.base_poisson_ratio:g}, L = {self.base_thickness:.4g} m"]




class _ViscoelasticWall(_Wall):
    """A wall whose Young's modulus depends on frequency at a constant Poisson ratio (not public).

    By the correspondence principle its compliance at angular frequency
    ``omega`` is the elastic one with ``E -> E*(omega)``. The elastic
    operator (:meth:`compliance`, :attr:`response`) is that of the
    reference modulus ``modulus.reference_modulus``; the solvers rescale it
    by ``E_ref / E*(omega)`` (linear_response) or use the modulus's Prony
    form (simulate). So :meth:`deflection` and :meth:`compliance` are the
    responses at ``E_ref`` -- the instantaneous (glassy) one for Zener and
    Prony, the spring's for Kelvin-Voigt, ``|E*|`` at ``omega = 1/tau0`` for
    the power law; :meth:`at_frequency` and :meth:`at_modulus` give the
    elastic wall at any other modulus.
    """

    @property
    def is_viscoelastic(self) -> bool:
        return True

    def _check_material(self):
        m = self.modulus
        if isinstance(m, Mapping):
            try:
                m = ve.modulus_from_dict(m)
            except (TypeError, ValueError) as exc:  # say where: the wall's modulus table
                raise type(exc)(f"modulus ({_shown(m.get('model'))}): {exc}") from None
        if not isinstance(m, tuple(ve.MODULI.values())):
            raise TypeError(f"modulus must be one of {', '.join(c.__name__ for c in ve.MODULI.values())} (or its "
                            f"to_dict() mapping), got {type(m).__name__} {_shown(m)}")
        object.__setattr__(self, "modulus", m)
        object.__setattr__(self, "poisson_ratio", _checks.poisson_ratio("poisson_ratio", self.poisson_ratio))
        warn_if_implausible(type(self).__name__, "youngs_modulus", m.reference_modulus)

    @property
    def youngs_modulus(self) -> float:
        """The reference modulus [Pa] at which :meth:`compliance` and the operator are built."""
        return self.modulus.reference_modulus

    @property
    def shear_modulus(self) -> float:
        return el.shear_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def plane_strain_modulus(self) -> float:
        return el.plane_strain_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def response(self) -> WallResponse:
        return self.at_modulus(self.youngs_modulus).response

    def compliance(self, k) -> np.ndarray:
        """Compliance [m^3/N] at the reference modulus (see :attr:`youngs_modulus`)."""
        return self.at_modulus(self.youngs_modulus).compliance(k)

    def complex_compliance(self, k, frequency) -> np.ndarray:
        """``C(k) E_ref / E*(omega)`` [m^3/N] at ``frequency`` [Hz] (correspondence principle)."""
        f = _checks.positive("frequency", frequency, "Hz")
        return self.compliance(k) * (self.youngs_modulus / complex(self.modulus.complex_modulus(2.0 * np.pi * f)))

    def at_frequency(self, frequency: float):
        """The elastic wall of modulus ``|E*(2 pi frequency)|`` (for sizing grids and coupling estimates)."""
        f = _checks.positive("frequency", frequency, "Hz")
        return self.at_modulus(float(abs(self.modulus.complex_modulus(2.0 * np.pi * f))))

    def default_r_max(self, length_scale: float) -> float:
        return self.at_modulus(self.youngs_modulus).default_r_max(length_scale)

    def _material_text(self) -> str:
        return f"{self.modulus.describe()}, nu = {self.poisson_ratio:g}"


@dataclass(frozen=True)
class ViscoelasticHalfSpace(_ViscoelasticWall):
    """Semi-infinite linear-viscoelastic wall.

    Parameters
    ----------
    modulus : KelvinVoigt, Zener, Prony or PowerLaw
        Frequency-dependent Young's modulus (:mod:`afm_ehd.physics.viscoelasticity`),
        or its ``to_dict()`` mapping.
    poisson_ratio : float
        Poisson ratio nu in (-1, 0.5], constant over frequency.
    """

    modulus: object
    poisson_ratio: float
    name: ClassVar[str] = "viscoelastic_half_space"
    thickness: ClassVar[None] = None

    def __post_init__(self):
        self._check_material()

    def at_modulus(self, youngs_modulus: float) -> ElasticHalfSpace:
        """The elastic half-space of Young's modulus ``youngs_modulus`` [Pa] and this Poisson ratio."""
        return ElasticHalfSpace(youngs_modulus, self.poisson_ratio)

    def to_dict(self) -> dict:
        return {"wall": self.name, "modulus": self.modulus.to_dict(), "poisson_ratio": self.poisson_ratio}

    def describe_lines(self) -> list[str]:
        return [f"viscoelastic half-space, {self._material_text()}"]


@dataclass(frozen=True)
class ViscoelasticLayer(_ViscoelasticWall):
    """Linear-viscoelastic layer of thickness L bonded to a rigid base (shear-free top surface).

    Parameters
    ----------
    modulus : KelvinVoigt, Zener, Prony or PowerLaw
        Frequency-dependent Young's modulus, or its ``to_dict()`` mapping.
    poisson_ratio : float
        Poisson ratio nu in (-1, 0.5], constant over frequency.
    thickness : float
        Layer thickness L [m], > 0.
    """

    modulus: object
    poisson_ratio: float
    thickness: float
    name: ClassVar[str] = "viscoelastic_layer"

    def __post_init__(self):
        self._check_material()
        object.__setattr__(self, "thickness", _checks.positive("thickness", self.thickness, "m"))
        warn_if_implausible(type(self).__name__, "thickness", self.thickness)

    def at_modulus(self, youngs_modulus: float) -> ElasticLayer:
        """The elastic layer of Young's modulus ``youngs_modulus`` [Pa] with this Poisson ratio and thickness."""
        return ElasticLayer(youngs_modulus, self.poisson_ratio, self.thickness)

    @property
    def winkler_compliance(self) -> float:
        """``C(0)`` [m^3/N] at the reference modulus."""
        return self.at_modulus(self.youngs_modulus).winkler_compliance

    def to_dict(self) -> dict:
        return {"wall": self.name, "modulus": self.modulus.to_dict(), "poisson_ratio": self.poisson_ratio,
                "thickness": self.thickness}

    def describe_lines(self) -> list[str]:
        return [f"viscoelastic layer on rigid base, {self._material_text()}, L = {self.thickness:.4g} m"]




WALLS: dict[str, type] = {cls.name: cls for cls in (RigidWall, ElasticHalfSpace, ElasticLayer, ElasticBilayer,
                                                    ViscoelasticHalfSpace, ViscoelasticLayer)}


def wall_from_dict(data: dict):
    """Rebuild a wall from :meth:`to_dict` output."""
    return _checks.from_registry(WALLS, "wall", data, "wall type")
