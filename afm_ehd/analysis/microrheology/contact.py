r"""Contact stiffness [N/m] to complex moduli [Pa]: indenter geometry and the bottom effect.

Small oscillations about a working indentation :math:`\delta_0` (Alcaraz et
al. 2003, Biophys. J. 84, 2071) see the incremental stiffness of the
contact, :math:`dF/d\delta`. For any frictionless axisymmetric contact on an
elastic half-space it is that of a flat punch of the current contact
radius :math:`a`, :math:`dF/d\delta = 2 a E/(1-\nu^2)`, so with the
correspondence principle the complex contact stiffness
:math:`k^*(\omega) = F^*/\delta^*` [N/m] gives Young's complex modulus

.. math::

    E^*(\omega) = \frac{1-\nu^2}{2\,a_\mathrm{eff}(\delta_0)\,\beta(\delta_0)}\;k^*(\omega),
    \qquad G^*(\omega) = \frac{E^*(\omega)}{2(1+\nu)}

(shear modulus), with :math:`\beta` the bottom-effect factor (1 on a thick
sample). The effective radius :math:`a_\mathrm{eff}` per indenter
(:data:`SHAPES`):

* ``paraboloid`` (Hertz, radius R): :math:`a = \sqrt{R\delta_0}`, so
  :math:`G^* = (1-\nu) k^*/(4\sqrt{R\delta_0})` -- Alcaraz 2003's eq. for
  the sphere in the paraboloid limit;
* ``sphere`` (exact sphere, Sneddon): :math:`\delta = (a/2)\ln((R+a)/(R-a))`
  solved for :math:`a` (equal to the paraboloid's to :math:`O(\delta/R)`);
* ``pyramid`` (four-sided, half-angle :math:`\theta` to the face, Bilodeau
  1992, :math:`F = 3E\tan\theta\,\delta^2/(4(1-\nu^2))`):
  :math:`a_\mathrm{eff} = \tfrac34\tan\theta\,\delta_0`, so
  :math:`G^* = (1-\nu) k^*/(3\tan\theta\,\delta_0)` -- Alcaraz 2003 eq. 5;
* ``cone`` (Sneddon, half-angle :math:`\theta`): :math:`a = 2\tan\theta\,\delta_0/\pi`.

Bottom effect (sample of thickness ``h`` bonded to a rigid substrate): the
static force of a paraboloid is :math:`F = F_\mathrm{Hertz} f(\chi)`,
:math:`\chi = \sqrt{R\delta}/h`, and the oscillation sees its derivative: since
:math:`\chi\propto\delta^{1/2}`, the stiffness factor is
:math:`\beta_k = f + \chi f'(\chi)/3` (not :math:`f`, which would bias
:math:`E^*` by :math:`\chi f'/3f`, 15 % at :math:`\chi = 0.3`). Three models
(``bottom_model``):

* ``"garcia"`` (default): Garcia & Garcia 2018,
  :math:`f = 1 + 1.133\chi + 1.497\chi^2 + 1.469\chi^3 + 0.755\chi^4`;
* ``"dimitriadis"``: Dimitriadis et al. 2002 as published for an
  incompressible sample, :math:`1 + 1.133\chi + 1.283\chi^2 + 0.769\chi^3 +
  0.0975\chi^4` (bonded) or :math:`1 + 0.884\chi + 0.781\chi^2 + 0.386\chi^3 +
  0.0048\chi^4` (sliding; the only model for it). The paper's general-:math:`\nu`
  expressions give the bonded :math:`\chi^4` coefficient as -0.0977, a sign
  its own numbers contradict, so they are not used; both series are for
  :math:`0.45 \le \nu \le 0.5`;
* ``"layer"``: the exact bonded layer of :mod:`.layer` (any
  :math:`\nu`), computed with this package's layer compliance.

Against the exact layer the series' stiffness factors differ by (measured):
Dimitriadis -0.06 % at :math:`\chi = 0.05`, -0.35 % at 0.1, -1.8 % at 0.2, -6 % at
0.35; Garcia +0.04 %, +0.09 %, +0.14 %, +0.28 % there and +1.6 % at 0.5. Beyond
:data:`BOTTOM_MAX_CHI` (0.1 and 0.4) a warning is issued. For cones and
pyramids no bottom-effect correction is offered here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics import _checks

__all__ = ["SHAPES", "Indenter", "contact_radius", "bottom_effect", "stiffness_to_modulus", "BOTTOM_MODELS",
           "BOTTOM_MAX_CHI"]

SHAPES = ("paraboloid", "sphere", "pyramid", "cone")


@dataclass(frozen=True)
class Indenter:
    """Indenter geometry.

    Parameters
    ----------
    shape : {"paraboloid", "sphere", "pyramid", "cone"}
    radius : float, optional
        R [m] (paraboloid, sphere), > 0.
    half_angle : float, optional
        Half-opening angle theta [rad] (pyramid: to the face; cone), in (0, pi/2): the unit of the
        indentation laws (:class:`afm_ehd.physics.indentation.Pyramid`) and of the probes. A value
        between 1 and 90 is refused with the conversion from degrees in the message.
    """

    shape: str
    radius: float | None = None
    half_angle: float | None = None

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"shape must be one of {list(SHAPES)}, got {_checks.shown(self.shape)}")
        if self.shape in ("paraboloid", "sphere"):
            if self.radius is None:
                raise ValueError(f"a {self.shape} indenter needs radius [m]")
            object.__setattr__(self, "radius", _checks.positive("radius", self.radius, "m"))
        else:
            if self.half_angle is None:
                raise ValueError(f"a {self.shape} indenter needs half_angle [rad]")
            a = _checks.real_number("half_angle", self.half_angle)
            if not 0.0 < a < math.pi / 2:
                hint = f" (degrees? {a:g} deg = {math.radians(a):.6g} rad)" if 1.0 <= a < 90.0 else ""
                raise ValueError(f"half_angle must lie in (0, pi/2) rad, got {_checks.shown(a)}{hint}")
            object.__setattr__(self, "half_angle", a)

    @property
    def hertz_exponent(self) -> float:
        """n in F ~ delta^n (3/2 for paraboloid and sphere -- the sphere to leading order -- 2 for cone, pyramid)."""
        return 1.5 if self.shape in ("paraboloid", "sphere") else 2.0


def contact_radius(indenter: Indenter, indentation: float) -> float:
    """Effective contact radius a_eff [m] at indentation delta [m] (module notes): dF/d delta = 2 a_eff E/(1-nu^2)."""
    d = _checks.positive("indentation", indentation, "m")
    if indenter.shape == "paraboloid":
        return math.sqrt(indenter.radius * d)
    if indenter.shape == "sphere":
        R = indenter.radius
        if not d < 0.95 * R:
            raise ValueError(f"indentation = {_checks.shown(d)} m must be < 0.95 R = {_checks.shown(0.95 * R)} m for "
                             "the sphere contact")
        # delta(a) = (a/2) ln((R+a)/(R-a)) increases monotonically from 0; Newton from the paraboloid value
        a = min(math.sqrt(R * d), 0.999 * R)
        for _ in range(60):
            g = 0.5 * a * math.log((R + a) / (R - a)) - d
            dg = 0.5 * math.log((R + a) / (R - a)) + a * R / (R * R - a * a)
            step = g / dg
            a_new = a - step
            if a_new <= 0 or a_new >= R:
                a_new = 0.5 * (a + (R if a_new >= R else 0.0))
            if abs(a_new - a) <= 1e-15 * R:
                a = a_new
                break
            a = a_new
        return a
    t = math.tan(indenter.half_angle)
    if indenter.shape == "pyramid":
        return 0.75 * t * d
    return 2.0 * t * d / math.pi


#: Dimitriadis et al. 2002 eqs. 11-12 as published for an incompressible sample (nu = 0.5): coefficients of
#: chi^0..chi^4. (Their general-nu expressions reproduce these except the sign of the bonded chi^4 term.)
DIMITRIADIS = {True: (1.0, 1.133, 1.283, 0.769, 0.0975), False: (1.0, 0.884, 0.781, 0.386, 0.0048)}
#: Garcia & Garcia 2018 (Biophys. J. 114, 2923), paraboloid on a bonded incompressible layer.
GARCIA = (1.0, 1.133, 1.497, 1.469, 0.755)
#: Poisson ratios for which the incompressible series are used.
SERIES_NU = (0.45, 0.5)
DIMITRIADIS_NU = SERIES_NU
#: Bottom-effect models: the two series and the exact bonded layer (:mod:`.layer`).
BOTTOM_MODELS = ("garcia", "dimitriadis", "layer")
#: Largest chi at which each model is used without an IndentationRangeWarning: where its stiffness factor
#: stays within 0.5 % of the exact bonded layer's (measured, tests/test_microrheology.py): Dimitriadis 0.35 %
#: at chi = 0.1 (1.8 % at 0.2), Garcia 0.28 % at 0.35 (1.6 % at 0.5).
BOTTOM_MAX_CHI = {"dimitriadis": 0.1, "garcia": 0.4, "layer": math.inf}
DIMITRIADIS_MAX_CHI = BOTTOM_MAX_CHI["dimitriadis"]


def _dimitriadis(nu: float, bonded: bool) -> tuple:
    return DIMITRIADIS[bool(bonded)]


def bottom_effect(indenter: Indenter, indentation: float, thickness: float, poisson_ratio: float,
                  bonded: bool = True, model: str = "garcia") -> tuple[float, float]:
    """Stiffness factor beta_k (E* = (1-nu^2) k* / (2 a beta_k)) and chi = sqrt(R delta)/h.

    Parameters
    ----------
    indenter : Indenter
        A paraboloid or sphere.
    indentation, thickness : float
        delta and h [m], > 0.
    poisson_ratio : float
        nu; in [0.45, 0.5] for the series (published for an incompressible sample), [0, 0.5] for ``"layer"``.
    bonded : bool
        Sample bonded to the substrate (True) or free to slide (False: Dimitriadis' series only).
    model : {"garcia", "dimitriadis", "layer"}
        The series ``f + chi f'/3`` of Garcia & Garcia 2018 or of Dimitriadis et al. 2002, or the exact
        bonded layer (:func:`.layer.layer_contact`; about 0.1-0.4 s per call).
    """
    if indenter.shape not in ("paraboloid", "sphere"):
        raise ValueError(f"the bottom-effect correction is available for paraboloid and sphere indenters, not "
                         f"{indenter.shape!r}; pass thickness=None")
    if model not in BOTTOM_MODELS:
        raise ValueError(f"bottom-effect model must be one of {list(BOTTOM_MODELS)}, got {_checks.shown(model)}")
    if not bonded and model != "dimitriadis":
        raise ValueError(f"a sliding sample (bonded=False) has only Dimitriadis' series; got model={model!r}")
    d = _checks.positive("indentation", indentation, "m")
    h = _checks.positive("thickness", thickness, "m")
    nu = float(poisson_ratio)
    chi = math.sqrt(indenter.radius * d) / h
    if model == "layer":
        from .layer import layer_contact

        _, s = layer_contact(d, indenter.radius, nu, h)
        a_h = contact_radius(indenter, d)
        return s * (1.0 - nu * nu) / (2.0 * a_h), chi
    if not SERIES_NU[0] <= nu <= SERIES_NU[1]:
        raise ValueError(f"poisson_ratio = {_checks.shown(nu)}: the {model} bottom-effect series (incompressible "
                         f"sample) needs poisson_ratio in [{SERIES_NU[0]}, {SERIES_NU[1]}]; use model='layer'")
    c = GARCIA if model == "garcia" else _dimitriadis(nu, bool(bonded))
    f = sum(ci * chi ** i for i, ci in enumerate(c))
    fp = sum(i * ci * chi ** (i - 1) for i, ci in enumerate(c) if i)
    return f + chi * fp / 3.0, chi


def stiffness_to_modulus(stiffness, covariance, indenter: Indenter, indentation: float, poisson_ratio: float,
                         thickness: float | None = None, bonded: bool = True, bottom_model: str = "garcia"):
    r"""Young's and shear complex moduli [Pa] from a complex contact stiffness [N/m].

    Parameters
    ----------
    stiffness : complex
        :math:`k^* = F^*/\delta^*` [N/m].
    covariance : (2, 2) array
        Covariance of (Re, Im) of ``stiffness`` [(N/m)^2].
    indenter : Indenter
    indentation : float
        Working indentation delta_0 [m], > 0.
    poisson_ratio : float
        nu in [0, 0.5].
    thickness : float, optional
        Sample thickness h [m] for the bottom-effect correction (paraboloid, sphere).
    bonded : bool
        Bonded (default) or sliding sample, for the bottom effect.
    bottom_model : {"garcia", "dimitriadis", "layer"}
        See :func:`bottom_effect`.

    Returns
    -------
    E, cov_E, G, cov_G, factor, chi
        E*, G* [Pa] with (Re, Im) covariances [Pa^2]; the factor E*/k* [1/m]; chi (nan without thickness).
    """
    nu = _checks.real_number("poisson_ratio", poisson_ratio)
    if not 0.0 <= nu <= 0.5:
        raise ValueError(f"poisson_ratio must lie in [0, 0.5], got {_checks.shown(nu)}")
    a = contact_radius(indenter, indentation)
    beta, chi = (1.0, math.nan) if thickness is None else bottom_effect(indenter, indentation, thickness, nu, bonded,
                                                                        bottom_model)
    factor = (1.0 - nu * nu) / (2.0 * a * beta)
    cov = np.asarray(covariance, dtype=float)
    E = complex(stiffness) * factor
    G = E / (2.0 * (1.0 + nu))
    return E, cov * factor ** 2, G, cov * (factor / (2.0 * (1.0 + nu))) ** 2, factor, chi
