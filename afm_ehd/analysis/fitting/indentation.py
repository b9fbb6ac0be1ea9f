"""Fit model ``"indentation"``: closed-form indentation laws against force vs tip position.

The model force at tip position x is

    ``F(x) = baseline + law(delta)`` for ``delta = contact_point - x > 0``,
    ``F(x) = baseline`` otherwise,

with ``law`` one of :data:`afm_ehd.physics.indentation.INDENTATION_LAWS`
(Hertz paraboloid by default). The parameters are ``E`` [Pa], ``nu``
(fixed by default), ``contact_point`` [m] (a tip position, see
:mod:`afm_ehd.analysis.indentation.data`), ``baseline`` [N] and, for
``jkr`` and ``dmt``, the work of adhesion ``W`` [J/m^2]. The residuals are
``(model - F) / force_se`` with one standard error for every sample (the
baseline's noise), so the minimum is that of unweighted least squares, as
in nanite. The adhesive laws apply where ``delta >= 0`` (approach: the
contact forms at delta = 0); on a retract JKR follows its branch down to
its pull-off point ``delta_min < 0``.

The fit window (``fit_range``) is fixed on the data before the fit, in
indentation relative to the *estimated* contact point, so the objective
does not jump when the fitted contact point moves.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ...physics import indentation as _laws
from ...physics.units import PLAUSIBLE
from ..indentation.contact import estimate_contact_point
from ..indentation.data import IndentationData
from .models import FitModel, register_model

__all__ = ["IndentationModel", "INDENTATION_MODEL_LAWS"]

#: law name -> (geometry option the law needs, exponent of its force in delta)
INDENTATION_MODEL_LAWS = {"hertz": ("radius", 1.5), "sneddon_sphere": ("radius", 1.5), "cone": ("half_angle", 2.0),
                          "pyramid": ("half_angle", 2.0), "jkr": ("radius", 1.5), "dmt": ("radius", 1.5),
                          "dimitriadis": ("radius", 1.5), "exact_layer": ("radius", 1.5),
                          "power_law_rheology": ("radius", 1.5)}
_ADHESIVE = ("jkr", "dmt")
#: laws whose force is not proportional to E at fixed nu (evaluated afresh at each parameter set)
_NONLINEAR = _ADHESIVE + ("power_law_rheology",)


def check_radius(radius) -> float:
    """A tip radius [m] in the plausible range of :data:`afm_ehd.physics.units.PLAUSIBLE`, else ValueError.

    The physics laws only warn (UnitWarning) for such a radius; a fit would
    return a modulus off by the square root of a unit prefix, so the fit
    refuses it.
    """
    try:
        r = float(radius)
    except (TypeError, ValueError):
        raise TypeError(f"radius must be a real number [m], got {type(radius).__name__} {radius!r}") from None
    lo, hi = PLAUSIBLE["radius"][:2]
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"radius must be finite and > 0 m, got {radius!r}")
    if not lo <= r <= hi:
        # every reading of the number in a smaller unit that lands in range (10000 is 10 um as nm, 1 cm as um)
        meant = [f"{r:g} {unit}, pass {r * f:.4g}" for unit, f in (("um", 1e-6), ("nm", 1e-9), ("mm", 1e-3))
                 if lo <= r * f <= hi]
        hint = f"; if it was meant as {'; as '.join(meant)}" if meant else ""
        raise ValueError(f"radius = {r:g} m is outside the plausible {lo:g} to {hi:g} m of an indenter tip or "
                         f"colloidal probe (SI units){hint}")
    return r


@register_model("indentation")
class IndentationModel(FitModel):
    """Closed-form indentation law + baseline against force vs tip position (module notes).

    Parameters
    ----------
    law : str
        One of ``hertz`` (paraboloid), ``sneddon_sphere``, ``cone``,
        ``pyramid``, ``jkr``, ``dmt``, ``dimitriadis``, ``exact_layer`` (bonded
        layer of any thickness, from the contact solver:
        :mod:`afm_ehd.solvers.layer_indentation`), ``power_law_rheology``
        (viscoelastic, constant indentation rate: parameter ``fluidity``).
    radius : float
        Tip/probe radius R [m] (spherical laws), plausible range 1e-8..0.1 m.
    half_angle : float
        Cone half-opening or pyramid face angle [rad] (cone, pyramid).
    thickness : float
        Layer thickness h [m] (dimitriadis, exact_layer).
    bonded : bool
        Layer bonded to its substrate (dimitriadis).
    fit_range : (float, float), optional
        Window in indentation [m] relative to the estimated contact point:
        ``(min, max)`` with max > 0, e.g. ``(-2e-6, 1e-6)`` for 2 um of
        baseline and 1 um of indentation. Default: the whole segment.
    contact_method : str
        Estimator of the starting contact point (``piecewise``, ``deviation``,
        ``gradient``; :mod:`afm_ehd.analysis.indentation.contact`).
    speed : float
        Indentation rate [m/s] (power_law_rheology).
    reference_time : float
        t0 [s] at which E is the relaxation modulus (power_law_rheology; default 1 s).
    """

    nuisance = ("contact_point", "baseline")

    def __init__(self, law: str = "hertz", *, radius=None, half_angle=None, thickness=None, bonded: bool = True,
                 fit_range=None, contact_method: str = "piecewise", speed=None, reference_time: float = 1.0):
        if law not in INDENTATION_MODEL_LAWS:
            raise ValueError(f"law must be one of {sorted(INDENTATION_MODEL_LAWS)}, got {law!r}")
        self.law = law
        need = INDENTATION_MODEL_LAWS[law][0]
        self.radius = check_radius(radius) if need == "radius" or radius is not None else None
        if need == "radius" and radius is None:
            raise ValueError(f"the {law!r} law needs radius= [m]")
        if need == "half_angle" and half_angle is None:
            raise ValueError(f"the {law!r} law needs half_angle= [rad]")
        self.half_angle = half_angle
        if law in ("dimitriadis", "exact_layer") and thickness is None:
            raise ValueError(f"the {law!r} law needs thickness= [m] (the layer's)")
        self.thickness = thickness
        if law == "power_law_rheology" and speed is None:
            raise ValueError("the 'power_law_rheology' law needs speed= [m/s] (the indentation rate)")
        self.speed = speed
        self.reference_time = reference_time
        self.bonded = bonded
        self.contact_method = contact_method
        if fit_range is not None:
            try:
                lo, hi = (float(v) for v in fit_range)
            except (TypeError, ValueError):
                raise TypeError(f"fit_range must be (min, max) indentation in m, got {fit_range!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"fit_range must be (min, max) indentation in m with min < max, got {fit_range!r}")
            if hi <= 0:
                raise ValueError(f"fit_range = ({lo:g}, {hi:g}) m holds no indentation: its upper end is the deepest "
                                 "indentation fitted and must be > 0 m (indentation is positive into the sample)")
            fit_range = (lo, hi)
        self.fit_range = fit_range
        self._build(1e4, 0.5, 1e-3)  # checks the geometry once (the fit's trial values are not re-warned)

    def __repr__(self):
        geo = {k: getattr(self, k) for k in ("radius", "half_angle", "thickness") if getattr(self, k) is not None}
        extra = ", ".join(f"{k}={v!r}" for k, v in geo.items())
        return f"IndentationModel({self.law!r}, {extra}, fit_range={self.fit_range!r})"

    def parameter_names(self) -> tuple:
        return ("E", "nu", "contact_point", "baseline") + (("W",) if self.law in _ADHESIVE else ()) + (
            ("fluidity",) if self.law == "power_law_rheology" else ())

    # -- the law ---------------------------------------------------------------------------
    def _build(self, E, nu, W=0.0, fluidity=0.1):
        L = _laws
        if self.law == "power_law_rheology":
            return L.PowerLawRheology(self.radius, E, fluidity, self.speed, nu, self.reference_time)
        if self.law == "hertz":
            return L.HertzParaboloid(self.radius, E, nu)
        if self.law == "sneddon_sphere":
            return L.SneddonSphere(self.radius, E, nu)
        if self.law == "cone":
            return L.Cone(self.half_angle, E, nu)
        if self.law == "pyramid":
            return L.Pyramid(self.half_angle, E, nu)
        if self.law == "jkr":
            return L.JKR(self.radius, E, W, nu)
        if self.law == "dmt":
            return L.DMT(self.radius, E, W, nu)
        if self.law == "exact_layer":
            from ...solvers.layer_indentation import ExactLayerIndentation

            return ExactLayerIndentation(self.radius, E, self.thickness, nu)
        return L.Dimitriadis(self.radius, E, self.thickness, nu, self.bonded)

    def law_at(self, values: dict):
        """The physics law at parameter ``values`` (E, nu, W)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trial values of the minimiser: the unit checks are for users
            return self._build(values["E"], values["nu"], values.get("W", 0.0), values.get("fluidity", 0.1))

    # -- data ------------------------------------------------------------------------------
    def check_data(self, data):
        if not isinstance(data, IndentationData):
            raise TypeError(f"the 'indentation' model fits IndentationData (analysis.indentation.indentation_data), "
                            f"got {type(data).__name__}")
        if self.fit_range is None:
            return data
        est = estimate_contact_point(data, self.contact_method, exponent=INDENTATION_MODEL_LAWS[self.law][1])
        delta = data.indentation(est.contact_point)
        m = (delta >= self.fit_range[0]) & (delta <= self.fit_range[1])
        if m.sum() < 8:
            raise ValueError(f"curve {data.curve}: only {int(m.sum())} samples within fit_range = {self.fit_range!r} m "
                             f"of indentation about the estimated contact point {est.contact_point:.6g} m (the "
                             f"{data.segment} reaches {float(delta.max()):.3g} m of indentation); need >= 8")
        return data.window(m, start=est)

    # -- evaluation ------------------------------------------------------------------------
    def _unit_law(self, nu):
        # the non-adhesive laws are proportional to E: one law of E = 1 Pa per nu, reused at every evaluation
        cache = self.__dict__.setdefault("_units", {})
        law = cache.get(nu)
        if law is None:
            if len(cache) > 64:
                cache.clear()
            law = cache[nu] = self.law_at({"E": 1.0, "nu": nu})
        return law

    def predict(self, values: dict, data: IndentationData) -> np.ndarray:
        """Model force [N] at the data's tip positions."""
        E = float(values["E"])
        if self.law in _NONLINEAR or not (E > 0 and math.isfinite(E)):
            law, scale = self.law_at(values), 1.0  # the checks raise for E <= 0 (penalised by the fit)
        else:
            law, scale = self._unit_law(float(values["nu"])), E
        delta = float(values["contact_point"]) - data.tip_position
        lower = law.min_indentation() if (self.law == "jkr" and data.segment == "retract") else 0.0
        inside = delta > lower
        out = np.full(delta.shape, float(values["baseline"]))
        if np.any(inside):
            d = delta[inside]
            if self.law == "sneddon_sphere" and float(d.max()) >= law.radius:
                law.force(d)  # raises: the exact sphere ends at delta = R (the fit penalises such trial values)
            if self.law == "exact_layer" and float(d.max()) >= law.max_indentation():
                law.force(d)  # raises: through the layer, or beyond the exact layer's table
            out[inside] += scale * law.force_unchecked(d)  # finite and past the law's lower end, by the mask
        return out

    def residual(self, values: dict, data: IndentationData) -> np.ndarray:
        return (self.predict(values, data) - data.force) / data.force_se

    # -- starting values -------------------------------------------------------------------
    def guess(self, data: IndentationData, known: dict) -> dict:
        """contact point and baseline from the contact-point estimator; E by linear least squares at that contact
        point (the force is proportional to E for the non-adhesive laws); nu 0.5; W 0 (DMT) or from the
        deepest dip below the baseline (JKR, DMT)."""
        est = data.start if data.start is not None else estimate_contact_point(
            data, self.contact_method, exponent=INDENTATION_MODEL_LAWS[self.law][1])
        cp = float(known.get("contact_point", est.contact_point))
        base = float(known.get("baseline", est.baseline))
        nu = float(known.get("nu", 0.5))
        out = {"contact_point": cp, "baseline": base, "nu": nu}
        if self.law == "power_law_rheology":
            out["fluidity"] = float(known.get("fluidity", 0.1))
        W = 0.0
        if self.law in _ADHESIVE:
            dip = max(base - float(np.min(data.force)), 0.0)
            W = float(known.get("W", dip / ((1.5 if self.law == "jkr" else 2.0) * math.pi * self.radius)))
            out["W"] = W if W > 0 else 1e-6
        if "E" not in known:
            delta = cp - data.tip_position
            m = delta > 0
            if m.sum() < 3:
                out["E"] = 1e4
            else:
                unit = self.law_at({"E": 1.0, "nu": nu, "fluidity": out.get("fluidity", 0.1)}).force(delta[m])
                y = data.force[m] - base
                E = float(np.dot(unit, y) / np.dot(unit, unit)) if np.dot(unit, unit) > 0 else 1e4
                out["E"] = E if E > 10.0 else 1e3
        return out

    def bounds(self, data) -> dict:
        """The contact point within the segment's tip positions (+- their span); E and W bounded below only.

        One-sided bounds for E and W, not the table's (10, 1e12) Pa: across a range 11 decades wide
        lmfit's sine transform of a two-sided bound makes its covariance, hence the standard error of E,
        10 % low on real curves (201.6 Pa from the central-difference Jacobian and from nanite, 179 Pa
        with the two-sided bound; docs/indentation.md).
        """
        x = data.tip_position
        span = float(np.ptp(x))
        out = {"contact_point": (float(x.min()) - span, float(x.max()) + span), "E": (0.0, math.inf)}
        if self.law in _ADHESIVE:
            out["W"] = (0.0, math.inf)
        if self.law == "power_law_rheology":
            out["fluidity"] = (0.0, 0.95)
        return out

    # -- plotting --------------------------------------------------------------------------
    def plot(self, axes, data, values, label=""):
        """Force against indentation (data, model) and normalised residuals."""
        top, bottom = axes
        delta = data.indentation(values["contact_point"])
        o = np.argsort(delta)
        model = self.predict(values, data)
        top.plot(delta[o], data.force[o], ".", ms=2, color="C0", alpha=0.6, label="data")
        top.plot(delta[o], model[o], "-", color="C3", lw=1.2, label=f"{self.law} fit")
        top.axvline(0.0, color="k", lw=0.5)
        top.set_ylabel("force F [N]")
        top.set_title(label or f"{data.curve} ({data.segment})", fontsize=8)
        top.legend(fontsize=7)
        bottom.plot(delta[o], ((model - data.force) / data.force_se)[o], ".", ms=2, color="C0")
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xlabel("indentation delta [m]")
        bottom.set_ylabel("(model - data) / error")
