"""Is an elastic indentation law adequate for this curve? Approach against retract, shallow against deep, drag.

An elastic, rate-independent sample indented by the right tip shape gives one
modulus however the curve is cut. :func:`indentation_checks` fits the same law
three ways and reports what differs:

* ``E_retract / E_approach``: the retract fitted like the approach. A
  viscoelastic sample relaxes while held, so its retract is softer or stiffer
  than its approach (hysteresis); plastic deformation and adhesion also
  separate them.
* ``E_shallow / E_approach``: E and the contact point fitted on the approach
  only down to half its deepest indentation (the baseline fixed at the whole
  approach's), and ``contact_shift``, how far that contact point lies from the
  whole fit's (positive: farther from the sample). A ratio off 1 means E depends on depth: a layer on a
  stiffer substrate (E rises with depth: use ``dimitriadis`` or
  ``exact_layer``), a wrong tip shape (a cone read as a sphere), a surface
  brush, or a rate effect (the tip moves faster or slower as it goes).
* ``drag``: half the difference between the retract's and the approach's
  fitted baselines [N] (the viscous force on the moving cantilever and probe
  reverses with the motion, pushing the tip away on approach: viscous drag
  makes it negative; drift adds to it), and its ratio to the largest contact
  force. A large value means the contact force carries a viscous part
  too (``afm-ehd forcelaw`` / ``remove_drag`` model it).

Each ratio comes with ``z`` = (ratio - 1) / its standard error (the fits'
standard errors combined as if independent: the shallow window is part of
the whole approach, so that ``z`` is an upper bound) and a flag when ``z``
exceeds 3 and the ratio differs from 1 by more than ``tolerance``.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["IndentationChecks", "indentation_checks"]


@dataclass(frozen=True)
class IndentationChecks:
    """Outcome of :func:`indentation_checks` (module notes). Ratios are NaN where a fit failed.

    Attributes
    ----------
    E_approach, E_approach_se : float
        The approach's fit [Pa].
    E_retract, E_retract_se, E_shallow, E_shallow_se : float
        The retract's, and the approach's down to half its depth [Pa].
    max_indentation : float
        Deepest indentation of the approach [m].
    retract_ratio, retract_z, depth_ratio, depth_z : float
    contact_shift : float
        Shallow-window contact point minus the whole approach's [m].
    drag : float
        Half the retract-minus-approach baseline [N].
    drag_ratio : float
        ``|drag|`` over the largest contact force of the approach.
    speed : float
        Approach speed [m/s] (the metadata's, else from the time column; NaN if neither).
    flags : tuple of str
        ``"hysteresis"``, ``"depth-dependent"``, ``"drag"``, and ``"<part>: <error>"`` for a failed fit.
    """

    E_approach: float
    E_approach_se: float
    E_retract: float
    E_retract_se: float
    E_shallow: float
    E_shallow_se: float
    max_indentation: float
    retract_ratio: float
    retract_z: float
    depth_ratio: float
    depth_z: float
    contact_shift: float
    drag: float
    drag_ratio: float
    speed: float
    flags: tuple

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["flags"] = "; ".join(self.flags)
        return d


def _ratio(a, a_se, b, b_se):
    if not all(math.isfinite(v) for v in (a, b)) or b == 0:
        return math.nan, math.nan
    r = a / b
    se = abs(r) * math.hypot(a_se / a if a else math.inf, b_se / b)
    return r, ((r - 1.0) / se if se > 0 else math.inf)


def _speed(curve) -> float:
    from .fit import approach_speed

    return approach_speed(curve)


def indentation_checks(curve, model: str = "hertz", *, tolerance: float = 0.1, drag_tolerance: float = 0.05,
                       **options) -> IndentationChecks:
    """Fit ``model`` to the approach, the retract and the approach's shallow half; compare (module notes).

    Parameters
    ----------
    curve : ForceCurve
        With an approach (and a retract for the hysteresis and drag checks).
    model : str
        Indentation law (:func:`fit_indentation`); non-adhesive laws are the
        meaningful ones for the retract.
    tolerance : float
        Relative difference of E flagged (with z > 3); default 0.1.
    drag_tolerance : float
        ``drag_ratio`` flagged; default 0.05.
    **options
        Passed to every :func:`fit_indentation` (``radius``, ``nu``, ...; not
        ``fit_range`` or ``segment``, which the checks set).

    Raises
    ------
    ValueError
        ``fit_range`` or ``segment`` in ``options``, a tolerance <= 0.
    NoContactError
        The approach never reaches contact (the other fits' errors become flags).
    """
    from .data import indentation_data
    from .fit import fit_indentation

    for bad in ("fit_range", "segment"):
        if bad in options:
            raise ValueError(f"{bad} is set by indentation_checks (it fits the approach, the retract and the "
                             f"approach's shallow half); got {bad}={options[bad]!r}")
    for name, v in (("tolerance", tolerance), ("drag_tolerance", drag_tolerance)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a number > 0 (a relative difference), got {v!r}")
    options.setdefault("identifiability", False)
    flags = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        app = fit_indentation(curve, model, **options)
        E, E_se = app.values["E"], app.stderr.get("E", math.nan)
        data = indentation_data(curve, "approach")
        depth = float(np.max(data.indentation(app.values["contact_point"])))
        force_max = float(np.max(data.force) - app.values["baseline"])
        E_r = E_r_se = E_s = E_s_se = shift = math.nan
        drag = math.nan
        if "retract" in curve.segment_slices():
            try:
                ret = fit_indentation(curve, model, segment="retract", **options)
                E_r, E_r_se = ret.values["E"], ret.stderr.get("E", math.nan)
                drag = 0.5 * (ret.values["baseline"] - app.values["baseline"])
            except Exception as exc:  # a retract that cannot be fitted is a finding, not the end of the checks
                flags.append(f"retract: {type(exc).__name__}: {exc}")
        try:
            # baseline fixed at the whole approach's, E and the contact point free on the samples down to half the
            # depth: a law that does not fit moves the contact point as well as E (fixing it there would hide a
            # layer's stiffening, which the whole fit has already absorbed into a shifted contact point)
            fixed = {"baseline": {"value": app.values["baseline"], "vary": False}}
            if "W" in app.values:
                fixed["W"] = {"value": app.values["W"], "vary": False}
            from .contact import ContactPointEstimate

            cp = app.values["contact_point"]
            start = ContactPointEstimate(cp, int(np.argmin(np.abs(data.tip_position - cp))), "fit",
                                         app.values["baseline"], 0.0, data.force_se, force_max, None, None)
            shallow = data.window(data.indentation(cp) <= 0.5 * depth, start=start)
            sh = fit_indentation(curve, model, values=fixed, data=shallow, **options)
            E_s, E_s_se = sh.values["E"], sh.stderr.get("E", math.nan)
            shift = sh.values["contact_point"] - app.values["contact_point"]
        except Exception as exc:
            flags.append(f"shallow: {type(exc).__name__}: {exc}")
    rr, rz = _ratio(E_r, E_r_se, E, E_se)
    dr, dz = _ratio(E_s, E_s_se, E, E_se)
    drag_ratio = abs(drag) / force_max if math.isfinite(drag) and force_max > 0 else math.nan
    if math.isfinite(rr) and abs(rz) > 3 and abs(rr - 1) > tolerance:
        flags.insert(0, "hysteresis")
    if math.isfinite(dr) and abs(dz) > 3 and abs(dr - 1) > tolerance:
        flags.insert(0, "depth-dependent")
    if math.isfinite(drag_ratio) and drag_ratio > drag_tolerance:
        flags.append("drag")
    return IndentationChecks(E, E_se, E_r, E_r_se, E_s, E_s_se, depth, rr, rz, dr, dz, shift, drag, drag_ratio,
                             _speed(curve), tuple(flags))
