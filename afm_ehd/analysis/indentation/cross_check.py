"""E from the hydrodynamic (non-contact) approach and from the indentation of the same sample, and both together.

The elastohydrodynamic part of an approach (lubrication drag on a soft wall,
far from contact: the ``"force_curve"`` model, :func:`afm_ehd.simulate` on the
measured trajectory) and its contact part (an indentation law) both depend on
the sample's Young's modulus. :func:`modulus_cross_check` fits each alone and
then both in one global fit through :func:`afm_ehd.analysis.fitting.fit`,
sharing ``E`` and ``nu`` (the EHD set keeps its ``offset_ehd``, the contact set
its ``contact_point_contact`` and ``baseline_contact``). The two separate
moduli, their difference in combined standard errors (``z``) and the joint
fit are returned: ``|z| < 3`` is the cross-check passing. A non-contact E far
from the indentation E points at a wrong model of one part (slip, a surface
layer, the wrong thickness or tip radius, viscoelasticity: the drag probes the
sample at far higher frequencies than the indentation).

On ONE recorded curve, ``one_curve_cross_check`` (module
:mod:`~afm_ehd.analysis.indentation.one_curve`) cuts the curve itself: the
contact part is the mean of approach and retract (``contact_data``: the drag, odd in the velocity, cancels; on the
approach alone it moves the fitted contact point), the non-contact window
holds approach *and* retract (E enters the drag through its elastic
correction, even in the velocity; the error of the heights is odd: the two
separate only with both), and ``drag_modulus_resolution`` says how well
the drag can determine E (the criterion: docs/indentation.md).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

__all__ = ["ModulusCrossCheck", "modulus_cross_check"]


@dataclass(frozen=True)
class ModulusCrossCheck:
    """Outcome of :func:`modulus_cross_check`.

    Attributes
    ----------
    ehd, indentation, joint : FitResult
        The non-contact fit, the indentation fit, and the global fit sharing E (and nu).
    E_ehd, E_ehd_se, E_indentation, E_indentation_se : float
        The two separate moduli [Pa] and their standard errors.
    z : float
        ``(E_ehd - E_indentation) / sqrt(se_ehd^2 + se_indentation^2)``.
    min_separation : float
        :func:`one_curve_cross_check`: the tip height above the contact point
        [m] where the non-contact window starts (NaN otherwise).
    drag_resolution : float
        :func:`one_curve_cross_check`: the relative error of E the drag was
        expected to give (:func:`drag_modulus_resolution` at the fitted E;
        NaN otherwise).
    """

    ehd: object
    indentation: object
    joint: object
    E_ehd: float
    E_ehd_se: float
    E_indentation: float
    E_indentation_se: float
    z: float
    min_separation: float = math.nan
    drag_resolution: float = math.nan

    @property
    def consistent(self) -> bool:
        """The two moduli agree within 3 combined standard errors."""
        return math.isfinite(self.z) and abs(self.z) < 3.0

    def summary(self) -> str:
        j = self.joint
        return (f"E from the non-contact (EHD) part {self.E_ehd:.5g} +/- {self.E_ehd_se:.2g} Pa, from the indentation "
                f"{self.E_indentation:.5g} +/- {self.E_indentation_se:.2g} Pa: z = {self.z:+.2f} "
                f"({'consistent' if self.consistent else 'INCONSISTENT'}); joint E = {j.values['E']:.5g} +/- "
                f"{j.stderr.get('E', math.nan):.2g} Pa" + (
                    f"; drag window above {self.min_separation:.3g} m, expected relative error of E from the drag "
                    f"{self.drag_resolution:.2g}" if math.isfinite(self.min_separation) else ""))


def modulus_cross_check(ehd_data, ehd_model, curve, *, vary=("E", "offset"), values=None, law: str = "hertz",
                        radius=None, segment: str = "approach", identifiability: bool = False,
                        **indentation_options) -> ModulusCrossCheck:
    """Fit E to the non-contact part and to the indentation of one sample, separately and jointly (module notes).

    Parameters
    ----------
    ehd_data : CurveData
        The approach far from contact (:class:`afm_ehd.analysis.fitting.CurveData`).
    ehd_model : ForceCurveModel
        Its model, with an elastic wall (``"half_space"`` or ``"layer"``).
    curve : ForceCurve or IndentationData
        The contact part: a measured curve (its ``segment`` is used) or its
        force against tip position.
    vary : tuple of str
        Free parameters of the EHD part (``E`` must be one); ``nu`` free here
        is shared too.
    values : dict, optional
        Values (or specs) of the EHD model's other parameters (viscosity, nu,
        L, surface forces), as for :func:`~afm_ehd.analysis.fitting.guess_parameters`.
    law : str
        Indentation law (``hertz``, ``sneddon_sphere``, ``exact_layer`` for a
        layer: give ``thickness=`` in ``indentation_options``).
    radius : float, optional
        Tip radius [m]; default the EHD model's probe radius (one probe).
    identifiability : bool
        Run the Jacobian analysis of each fit.
    **indentation_options
        Passed to the indentation model (``thickness``, ``fit_range``, ...).

    Raises
    ------
    ValueError
        ``E`` not in ``vary``, or a wall without a modulus.
    """
    from ..fitting import Dataset, IndentationModel, fit, guess_parameters
    from .data import IndentationData, indentation_data
    from .fit import MODEL_ALIASES

    vary = tuple(vary)
    if "E" not in vary:
        raise ValueError(f"vary must include 'E' (the modulus both parts share), got {vary!r}")
    if "E" not in ehd_model.parameter_names():
        raise ValueError(f"the EHD model {ehd_model!r} reads no E (a rigid wall?): nothing to cross-check")
    values = dict(values or {})
    nu_spec = values.get("nu", 0.5)
    nu = float(nu_spec["value"] if isinstance(nu_spec, dict) else nu_spec)
    radius = float(ehd_model.radius if radius is None else radius)
    data = curve if isinstance(curve, IndentationData) else indentation_data(curve, segment)
    options = {k: v for k, v in indentation_options.items() if k in ("half_angle", "thickness", "bonded",
                                                                    "fit_range", "contact_method")}
    unknown = sorted(set(indentation_options) - set(options))
    if unknown:
        raise ValueError(f"unknown indentation options {unknown}; allowed: half_angle, thickness, bonded, "
                         "fit_range, contact_method")
    im = IndentationModel(MODEL_ALIASES.get(law, law), radius=radius, **options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fits' own warnings are in their results
        ind_set = Dataset(data, im, "contact")
        ind_vary = ("E", "contact_point", "baseline") + (("nu",) if "nu" in vary else ()) + (
            ("W",) if "W" in im.parameter_names() else ())
        ind_params = guess_parameters(Dataset(data, im), vary=ind_vary, values={"nu": {"value": nu,
                                                                                      "vary": "nu" in vary}})
        ind = fit(Dataset(data, im), ind_params, identifiability=identifiability, on_model_error="penalise")
        ehd_set = Dataset(ehd_data, ehd_model, "ehd")
        ehd_params = guess_parameters(ehd_set, vary=vary, values=values)
        ehd = fit(ehd_set, ehd_params, identifiability=identifiability)
        start = dict(values)
        start["E"] = {"value": ind.values["E"]}
        start["contact_point_contact"] = ind.values["contact_point"]
        start["baseline_contact"] = ind.values["baseline"]
        for name in ehd_params:
            if name not in start and name != "E" and ehd_params[name].expr is None:
                start[name] = {"value": ehd.values[name], "vary": bool(ehd_params[name].vary)}
        joint_vary = tuple(dict.fromkeys(vary + ("contact_point", "baseline")))
        joint_params = guess_parameters([ehd_set, ind_set], vary=joint_vary, values=start)
        joint = fit([ehd_set, ind_set], joint_params, identifiability=identifiability, on_model_error="penalise")
    e1, s1 = ehd.values["E"], ehd.stderr.get("E", math.nan)
    e2, s2 = ind.values["E"], ind.stderr.get("E", math.nan)
    se = math.hypot(s1, s2)
    z = (e1 - e2) / se if se > 0 else math.nan
    return ModulusCrossCheck(ehd, ind, joint, e1, s1, e2, s2, z)
