"""One recorded curve cut into its non-contact (EHD) and contact parts for :func:`modulus_cross_check`.

* :func:`contact_data` -- the contact part's data free of the drag: the mean
  of approach and retract at equal tip position;
* :func:`split_at_contact` -- the cut at a fitted contact point: a
  non-contact window of approach and retract (one simulated run each) as
  ``CurveData``, everything else as ``IndentationData``;
* :func:`drag_modulus_resolution` -- how well the drag of a window can
  determine E (the criterion of when the cross-check is worth running);
* :func:`one_curve_cross_check` -- the three steps and the cross-check.

Why approach *and* retract (docs/indentation.md, "One recorded curve"): E
enters the drag through its elastic correction, which is even in the
velocity, while the rigid drag and the effect of an error in the heights are
odd; and the drag, odd, cancels in the mean the indentation law is fitted to.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from .cross_check import ModulusCrossCheck, modulus_cross_check

__all__ = ["split_at_contact", "contact_data", "drag_modulus_resolution", "one_curve_cross_check"]


def _runs(mask):
    """Runs of consecutive true entries of ``mask`` as (start, stop) index pairs."""
    idx = np.nonzero(mask)[0]
    if idx.size == 0:
        return []
    breaks = np.nonzero(np.diff(idx) > 1)[0] + 1
    return [(int(r[0]), int(r[-1]) + 1) for r in np.split(idx, breaks)]


def split_at_contact(curve, contact_fit, *, min_separation: float, max_separation=None,
                     segments=("approach", "retract"), cantilever: bool = False, retract_min_separation=None):
    """One measured curve cut at its fitted contact point: the non-contact window as ``CurveData``, the rest.

    The two parts of the *same* recording for :func:`modulus_cross_check`: in
    each of ``segments``, the samples whose tip lies more than
    ``min_separation`` (and at most ``max_separation``) above the contact
    point of an indentation fit (``contact_fit``) become one piece of the
    :class:`~afm_ehd.analysis.fitting.CurveData` of the ``force_curve`` model
    (approach and retract are simulated as separate runs); all other samples
    of those segments (the far baseline, the last ``min_separation`` before
    contact, the contact) are the :class:`IndentationData` of the indentation
    law. No sample is in both, so a joint fit counts each once. The fitted
    baseline is taken off the force of the non-contact part (the force-curve
    model has no force offset); the curve itself is not modified.

    Approach and retract both (the default) are what make E of the drag
    identifiable: the rigid drag and the error of the heights (the model's
    ``offset``) change sign with the velocity, the elastic correction does not
    (docs/indentation.md, "One recorded curve").

    Parameters
    ----------
    curve : ForceCurve
        With ``time``, ``base_height``, force or deflection and the spring constant.
    contact_fit : FitResult
        Its indentation fit: ``values["contact_point"]`` (tip position [m]) and ``values["baseline"]`` [N].
    min_separation : float
        Tip height above the contact point [m] below which samples go to the contact part, > 0.
    max_separation : float, optional
        Samples farther than this [m] go to the contact part too (its baseline;
        only the rigid drag acts there, and the runs are cheaper).
    segments : sequence of {"approach", "retract"}
        The segments both parts come from.
    cantilever : bool
        False (default): the tip height above contact ``x - x_c`` as the
        prescribed apex height and the force as the signal (a model without
        cantilever). True: the base height above contact and the deflection,
        with the spring constant (a model with one).
    retract_min_separation : float, optional
        The retract's own ``min_separation`` [m] (>= ``min_separation``,
        default the same): the film after pull-off is not the quasi-steady
        film the model starts its runs with, so the retract's window may
        start higher.

    Returns
    -------
    (CurveData, IndentationData)
        With both segments the indentation part is their drag-free mean
        (:func:`contact_data`) at the approach's tip positions outside the
        approach's window (its samples' retract partners are outside the
        retract's window); with one, that segment's samples outside its window.

    Raises
    ------
    ValueError
        ``min_separation`` not > 0, ``max_separation`` not above it, a fit
        without a contact point, an unknown segment, or fewer samples in a
        part than it needs (naming how many there are).
    """
    from ..fitting import CurveData
    from .contact import estimate_contact_point
    from .data import IndentationData, indentation_data, tip_position

    ms, mr, xc, F0 = _split_inputs(curve, contact_fit, min_separation, max_separation, segments,
                                   retract_min_separation)
    slices = curve.segment_slices()
    first = indentation_data(curve, segments[0])  # its force_se: the far baseline's noise
    x_all, F_all = tip_position(curve)
    t_all = np.asarray(curve["time"], dtype=float)
    seg_all = np.asarray(curve["segment"]) if "segment" in curve else None
    far_idx, near_idx, pieces = [], [], []
    for s in segments:
        sl = slices[s]
        idx = np.arange(len(curve))[sl]
        h = x_all[idx] - xc
        far = h > (mr if s == "retract" else ms)
        if max_separation is not None:
            far &= h <= float(max_separation)
        # every run of the window is simulated on its own; runs too short to simulate go to the contact part
        for a, b in _runs(far):
            if b - a >= 8:
                n0 = sum(len(p) for p in far_idx)
                pieces.append((n0, n0 + b - a))
                far_idx.append(idx[a:b])
            else:
                far[a:b] = False
        near_idx.append(idx[~far])
    far_idx = np.concatenate(far_idx) if far_idx else np.zeros(0, dtype=int)
    near_idx = np.concatenate(near_idx)
    if far_idx.size < 8 or near_idx.size < 8:
        raise ValueError(f"curve {curve.name}: {int(far_idx.size)} samples lie more than min_separation = {ms:g} m "
                         f"above the contact point {xc:.6g} m (within max_separation) and {int(near_idx.size)} "
                         "outside that window; each part needs >= 8")
    x, F, t = x_all[far_idx], F_all[far_idx], t_all[far_idx]
    seg = None if seg_all is None else seg_all[far_idx]
    name = f"{curve.name} (non-contact)"
    if cantilever:
        k = curve.require("spring_constant", "for the cantilever of the force-curve model")
        d = (F - F0) / k
        ehd = CurveData(t, x - xc - d, d, first.force_se / k, spring_constant=k, segment=seg, pieces=pieces,
                        name=name)
    else:
        ehd = CurveData(t, x - xc, F - F0, first.force_se, segment=seg, pieces=pieces, name=name)
    # the fits of the contact part start from the first segment's estimate, moved to the fit's contact point
    from dataclasses import replace

    start = replace(estimate_contact_point(first, "piecewise"), contact_point=xc, baseline=F0)
    if tuple(segments) == ("approach", "retract"):
        # the drag-free mean of the two (contact_data), outside the approach's window; the retract's window starts at
        # or above the approach's, so the retract samples the mean interpolates are outside it too
        mean = contact_data(curve)
        h = mean.tip_position - xc
        out = h <= ms
        if max_separation is not None:
            out |= h > float(max_separation)
        if out.sum() < 8:
            raise ValueError(f"curve {curve.name}: {int(out.sum())} samples of the approach-retract mean lie outside "
                             "the non-contact window; the contact part needs >= 8")
        return ehd, mean.window(out, start=start)
    z = np.asarray(curve["base_height"], dtype=float)[near_idx]
    contact = IndentationData(x_all[near_idx], F_all[near_idx], first.force_se, curve.name, "+".join(segments), z,
                              start)
    return ehd, contact


def _split_inputs(curve, contact_fit, min_separation, max_separation, segments, retract_min_separation):
    """The checked separations [m] (approach, retract), the fitted contact point [m] and baseline [N]."""
    ms = float(min_separation)
    if not (math.isfinite(ms) and ms > 0):
        raise ValueError(f"min_separation must be a finite separation > 0 m, got {min_separation!r}")
    if max_separation is not None and not float(max_separation) > ms:
        raise ValueError(f"max_separation = {max_separation!r} m must exceed min_separation = {ms:g} m")
    mr = ms if retract_min_separation is None else float(retract_min_separation)
    if not (math.isfinite(mr) and mr >= ms):
        raise ValueError(f"retract_min_separation must be a finite separation >= min_separation = {ms:g} m, got "
                         f"{retract_min_separation!r}")
    if isinstance(segments, str) or not segments or any(s not in ("approach", "retract") for s in segments):
        raise ValueError(f"segments must be a sequence of 'approach' and/or 'retract', got {segments!r}")
    values = getattr(contact_fit, "values", None) or {}
    if "contact_point" not in values or "baseline" not in values:
        raise ValueError("contact_fit must be an indentation fit (fit_indentation) with a contact_point and a "
                         f"baseline, got {type(contact_fit).__name__} with {sorted(values)}")
    xc, F0 = float(values["contact_point"]), float(values["baseline"])
    if "time" not in curve:
        raise ValueError(f"curve {curve.name}: no time column; the force-curve model runs on the measured trajectory")
    slices = curve.segment_slices()
    for s in segments:
        if s not in slices:
            raise ValueError(f"curve {curve.name} has no {s!r} segment; it has {sorted(slices)}")
    return ms, mr, xc, F0


def contact_data(curve, segments=("approach", "retract")):
    """The contact part's data of one curve, free of the drag: the mean of approach and retract at equal tip position.

    The film's drag (far from, near and in contact) changes sign with the
    velocity; an elastic, non-adhesive contact force does not. The mean of
    the approach's force and the retract's (interpolated linearly to the
    approach's tip positions, within the range both cover) is therefore the
    static force wherever the two segments mirror each other (same speed),
    and an indentation law fitted to it is not moved by the drag. On the
    approach alone a drag of 1 nN mimics the Hertz force of ~8 nm of
    indentation on a 0.3 MPa sample (10 um sphere); the forward model's drag
    *in* contact (:func:`afm_ehd.solvers.simulate_contact`, 1 nm film
    cutoff) is 20-50 nN at 5 um/s there, and a Hertz fit to the approach
    alone lands 50 nm off the contact point and 5 % low in E (the retract
    alone: 13 % high); on the mean both are within their (white-noise)
    errors. Hysteresis that is not drag (viscoelasticity, adhesion, plastic
    indentation) does not cancel: fit such curves segment by segment.

    Parameters
    ----------
    curve : ForceCurve
        A measured curve with the segments.
    segments : sequence of str
        ``("approach", "retract")`` (default): the mean; one segment: that
        segment as :func:`indentation_data` gives it.

    Returns
    -------
    IndentationData
        At the approach's tip positions (its ``segment`` "approach+retract"),
        ``force_se`` the robust noise of the mean's far baseline; fits start
        from the contact-point estimate on the mean.
    """
    from .contact import estimate_contact_point
    from .data import IndentationData, far_region, indentation_data, robust_sigma

    segments = tuple(segments)
    if segments in (("approach",), ("retract",)):
        return indentation_data(curve, segments[0])
    if segments != ("approach", "retract"):
        raise ValueError(f"segments must be ('approach', 'retract'), ('approach',) or ('retract',), got {segments!r}")
    a, r = indentation_data(curve, "approach"), indentation_data(curve, "retract")
    o = np.argsort(r.tip_position, kind="stable")
    xr, Fr = r.tip_position[o], r.force[o]
    inside = (a.tip_position >= xr[0]) & (a.tip_position <= xr[-1])
    if inside.sum() < 8:
        raise ValueError(f"curve {curve.name}: approach and retract share {int(inside.sum())} tip positions; the "
                         "mean of the two needs >= 8")
    x, z = a.tip_position[inside], a.base_height[inside]
    F = 0.5 * (a.force[inside] + np.interp(x, xr, Fr))
    far = far_region(z, 0.3)
    resid = F[far] - np.polyval(np.polyfit(x[far], F[far], 1), x[far]) if far.sum() >= 8 else np.zeros(1)
    se = robust_sigma(resid) or float(np.std(resid))
    if not se > 0:  # too few far samples or no noise: the two segments' own estimate, halved in variance
        se = math.hypot(a.force_se, r.force_se) / 2.0
    mean = IndentationData(x, F, se, a.curve, "approach", z)  # in the approach's order, as the estimators read it
    return IndentationData(x, F, se, a.curve, "approach+retract", z, estimate_contact_point(mean, "piecewise"))


def drag_modulus_resolution(data, model, values, *, offset_free: bool = True, first_order: bool = False) -> float:
    """Expected relative standard error of E from the drag of ``data`` (white noise of its ``error``).

    The criterion of when the drag carries enough information for a
    cross-check: ``sqrt(C_EE)`` of the inverse Fisher matrix ``C = (J^T J)^-1``
    of the weighted model, ``J`` its derivatives by ``ln E`` (and by the
    heights' ``offset`` with ``offset_free``), by central differences of the
    model itself (four runs; E is changed by 5 %, the offset by 1 % of the
    smallest height). This is the error the fit will report before its
    covariance is scaled by the reduced chi-square. Pass ``data`` with
    ``signal`` zero to plan a measurement (only heights, times and errors
    enter).

    Its closed-form scaling (``first_order=True``): the drag's elastic part
    is, to first order, ``F1 ~ 1/E`` (:func:`afm_ehd.solvers.approach_force_first_order`),
    for a half-space ``F1 = -8.89 * 6 pi mu^2 V^2 R^3.5 / (E* h^3.5)`` with
    ``E* = E / (1 - nu^2)``, so ``1 / sqrt(sum_i (F1_i / sigma_i)^2)`` (E
    alone; the offset not free) grows as ``h_min^3 sigma E* / (mu^2 V^2
    R^3.5)``: the information sits in the samples nearest the wall. It
    overstates the information where ``F1 / F0`` is not small (0.37 at
    10 nm for 0.3 MPa, 5 um/s, 1 mPa s, 10 um, where the elastic part
    saturates): a lower bound on the error there.

    The offset's effect on the rigid drag is odd in the velocity, F1 even:
    with approach and retract in ``data`` the two separate; on an approach
    alone they are nearly degenerate and ``offset_free`` raises the error
    several fold.

    Parameters
    ----------
    data : CurveData
        The non-contact part (heights [m], times [s], errors, pieces).
    model : ForceCurveModel
        Its model (radius, wall kind, cantilever).
    values : dict
        The model's parameter values at which to evaluate: ``viscosity``
        [Pa s], ``E`` [Pa], ``nu`` (``L`` [m] for a layer), ``offset`` [m]
        (default 0), surface forces.
    offset_free : bool
        Marginalise over the offset (default; the fit frees it).
    first_order : bool
        The closed-form estimate instead of the model's derivatives (cheap; E alone).

    Returns
    -------
    float
        The relative error (inf when the drag holds no information, e.g. a rigid wall).
    """
    if "E" not in model.parameter_names():
        return math.inf
    vals = dict(values)
    vals.setdefault("offset", 0.0)
    idx = data.used
    if first_order:
        from ...scene.bodies import Fluid, Sphere
        from ...solvers import approach_force_first_order
        from ..fitting.gstar import wall_at

        probe, fluid = Sphere(model.radius), Fluid(vals["viscosity"])
        wall = wall_at(model.wall, vals)
        h = data.height + float(vals["offset"])
        err = data.error * (data.spring_constant if data.has_cantilever else 1.0)
        info = 0.0
        for a, b in data.pieces:
            v = -np.gradient(h[a:b], data.time[a:b])  # approach speed; the deflection's share is neglected
            for i in range(b - a):
                if v[i] != 0 and h[a + i] > 0:
                    f1 = approach_force_first_order(probe, fluid, wall, float(h[a + i]), float(v[i]))[1]
                    info += (f1 / err[a + i]) ** 2
        return 1.0 / math.sqrt(info) if info > 0 else math.inf

    def weighted(**change):
        return model.predict({**vals, **change}, data)[idx] / data.error[idx]

    E, f = float(vals["E"]), 1.05
    cols = [(weighted(E=E * f) - weighted(E=E / f)) / (2.0 * math.log(f))]
    if offset_free:
        dh = 0.01 * float(np.min(data.height + vals["offset"]))
        o = float(vals["offset"])
        cols.append((weighted(offset=o + dh) - weighted(offset=o - dh)) / (2.0 * dh))
    J = np.column_stack(cols)
    try:
        cov = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        return math.inf
    var = float(cov[0, 0])
    return math.sqrt(var) if var > 0 and math.isfinite(var) else math.inf


def one_curve_cross_check(curve, ehd_model, *, values, law: str = "hertz", radius=None,
                          min_separation: float = 10e-9, margin: float = 3.0, max_separation: float | None = 200e-9,
                          retract_start: float = 2.0, segments=("approach", "retract"),
                          identifiability: bool = False, **indentation_options) -> ModulusCrossCheck:
    """E from the drag and from the indentation of ONE recorded curve, separately and jointly.

    1. The indentation law is fitted to approach and retract together
       (:func:`contact_data`: the drag cancels between them), giving the
       contact point ``x_c`` and its standard error ``s_c``.
    2. The curve is cut (:func:`split_at_contact`): the samples of each
       segment whose tip lies between ``h_min = min_separation + margin *
       s_c`` (on the retract ``retract_start * h_min``) and
       ``max_separation`` above ``x_c`` are the non-contact (EHD) part, all
       others the contact part.
    3. :func:`modulus_cross_check` fits E (and the heights' ``offset``) to
       the EHD part, E, contact point and baseline to the contact part, and
       both jointly sharing E.

    Which part determines E: the joint fit's E is the indentation's (on the
    test curve of docs/indentation.md its error is 9 Pa against the drag's
    3.2e4 Pa); the drag's E is the independent check, and its error sets
    what the cross-check can detect.

    The drag determines E through its elastic correction, which is even in
    the velocity, while the rigid drag and the effect of an error in the
    heights are odd: with approach and retract both in the window, E and the
    offset separate; on an approach alone they are nearly degenerate (the
    offset error makes the rigid drag rise like the elastic correction).
    The contact point enters only the cut, never the EHD heights' zero (the
    offset is fitted). Whether the drag carries enough information is
    ``drag_resolution`` of the result (:func:`drag_modulus_resolution`):
    the expected relative error of E from the drag at the fitted values,
    scaling as ``h_min^3 sigma E* / (mu^2 V^2 R^3.5)`` for a half-space; a
    cross-check needs it well below the relative difference it should detect.

    Parameters
    ----------
    curve : ForceCurve
        One recorded curve with ``time``, approach and retract.
    ehd_model : ForceCurveModel
        The model of its non-contact part (elastic wall; ``cantilever`` as
        the window's data, see :func:`split_at_contact`).
    values : dict
        Values (or specs) of the EHD model's other parameters: ``viscosity``
        [Pa s], ``nu`` (shared with the indentation law), surface forces.
    law : str
        The indentation law (as for :func:`modulus_cross_check`).
    radius : float, optional
        Tip radius [m]; default the EHD model's.
    min_separation, margin : float
        The window starts ``min_separation`` [m] (> 0) plus ``margin``
        (>= 0) standard errors of the contact point above it: below, the
        indentation would enter (and the EHD model, which has no contact, fail).
    retract_start : float
        The retract's window starts this factor (>= 1) higher: the film right
        after pull-off is not the quasi-steady film the model starts its runs
        with, and the difference decays over a travel of about the height
        (a run started from rest at 10 nm differs from the quasi-steady one by
        70 noise SD at 12.5 nm, 0.4 at 20 nm in the test of
        tests/test_indentation_cross_check.py).
    max_separation : float, optional
        The window's top [m] (default 200 nm; the samples above it carry only
        the rigid drag and go to the contact part's baseline).
    segments : sequence of str
        Default approach and retract; ``("approach",)`` leaves E nearly
        degenerate with the offset (see above).
    identifiability : bool
        Run the Jacobian analysis of each fit.
    **indentation_options
        ``thickness``, ``fit_range``, ... (as for :func:`modulus_cross_check`).

    Returns
    -------
    ModulusCrossCheck
        With ``min_separation`` (the window's start [m]) and ``drag_resolution``.

    Raises
    ------
    ValueError
        ``min_separation`` not > 0, ``margin`` not >= 0, ``retract_start``
        not >= 1, too few samples in a part.
    """
    from dataclasses import replace

    from .fit import fit_indentation

    ms, mg = float(min_separation), float(margin)
    if not (math.isfinite(ms) and ms > 0):
        raise ValueError(f"min_separation must be a finite separation > 0 m, got {min_separation!r}")
    if not (math.isfinite(mg) and mg >= 0):
        raise ValueError(f"margin must be a finite number >= 0 (standard errors of the contact point), got {margin!r}")
    rs = float(retract_start)
    if not (math.isfinite(rs) and rs >= 1):
        raise ValueError(f"retract_start must be a finite factor >= 1, got {retract_start!r}")
    values = dict(values)
    nu_spec = values.get("nu", 0.5)
    nu = float(nu_spec["value"] if isinstance(nu_spec, dict) else nu_spec)
    radius = float(ehd_model.radius if radius is None else radius)
    geometry = {k: indentation_options[k] for k in ("half_angle", "thickness", "bonded") if k in indentation_options}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fits' own warnings are in their results
        first = fit_indentation(curve, law, radius=radius, nu=nu, data=contact_data(curve, tuple(segments)),
                                identifiability=False, **geometry)
    se_c = float(first.stderr.get("contact_point", math.nan))
    if not math.isfinite(se_c):
        if mg > 0:
            raise ValueError(f"curve {curve.name}: the indentation fit gives no standard error of the contact point; "
                             "pass margin=0 and a min_separation that covers its uncertainty")
        se_c = 0.0
    cut = ms + mg * se_c
    ehd, contact = split_at_contact(curve, first, min_separation=cut, max_separation=max_separation,
                                    segments=tuple(segments), cantilever=ehd_model.cantilever,
                                    retract_min_separation=rs * cut)
    cc = modulus_cross_check(ehd, ehd_model, contact, vary=("E", "offset"), values=values, law=law, radius=radius,
                             identifiability=identifiability, **indentation_options)
    # the EHD fit's values at its data set's names ("offset_ehd"), back to the model's
    at = {**{k: (v["value"] if isinstance(v, dict) else v) for k, v in values.items()},
          **{k.removesuffix("_ehd"): v for k, v in cc.ehd.values.items()}}
    return replace(cc, min_separation=cut, drag_resolution=drag_modulus_resolution(ehd, ehd_model, at))
