"""Preprocessing of force curves: each step optional, each recorded in the curve's history.

Order: :func:`to_deflection` -> :func:`subtract_baseline` ->
:func:`zero_separation` (-> :func:`estimate_speed`), or all at once with
:func:`preprocess`. Sign conventions are those of
:mod:`afm_ehd.measurements.curve`: deflection and force repulsive positive,
separation ``D = base_height - Z_contact + deflection``.

Columns added: ``deflection`` (when the raw signal is a force or a
voltage), ``baseline``, ``baseline_se``, ``deflection_corrected`` [m],
``separation`` [m], ``force_corrected`` = ``k * deflection_corrected`` [N].
"""
from __future__ import annotations

import math

import numpy as np

from ...measurements import CurveDataError, ForceCurve
from .errors import ContactPointError
from ...measurements.noise import NoiseEstimate, estimate_noise

__all__ = ["to_deflection", "subtract_baseline", "baseline_design", "baseline_noise", "zero_separation",
           "estimate_speed", "preprocess"]


def to_deflection(curve: ForceCurve) -> ForceCurve:
    """Add a ``deflection`` column [m] from the raw signal (no-op when the curve holds one).

    ``deflection_voltage`` [V] is multiplied by the sensitivity [m/V];
    ``force`` [N] is divided by the spring constant [N/m]. A missing
    calibration raises :class:`CurveDataError` naming the curve and field.
    """
    if "deflection" in curve:
        return curve
    if "deflection_voltage" in curve:
        s = curve.require("sensitivity", "to convert the deflection from volts to metres")
        return curve.with_columns("to_deflection", {"source": "deflection_voltage", "sensitivity": s},
                                  deflection=curve["deflection_voltage"] * s)
    k = curve.require("spring_constant", "to convert the force to a deflection")
    return curve.with_columns("to_deflection", {"source": "force", "spring_constant": k}, deflection=curve["force"] / k)


def _far_masks(curve, far):
    z = curve["base_height"]
    mask = np.zeros(len(curve), dtype=bool)
    bounds = {}
    for seg, sl in curve.segment_slices().items():
        if seg == "dwell":
            continue
        zs = z[sl]
        lo, hi = float(zs.min()), float(zs.max())
        cut = hi - far * (hi - lo)
        mask[sl] = zs >= cut
        bounds[seg] = [cut, hi]
    return mask, bounds


def baseline_design(curve: ForceCurve, degree: int, far: float, virtual_deflection: bool):
    """Design matrix of the baseline model and the mask of the far (fitting) region.

    With ``virtual_deflection`` the polynomial terms of degree >= 1 in the
    base height are common to approach and retract (optical and body-drag
    slopes do not change sign with the direction) and each segment keeps its
    own offset (the cantilever-body drag does); otherwise each segment has
    its own polynomial. The dwell segment uses the approach's offset.
    """
    z = curve["base_height"]
    slices = curve.segment_slices()
    mask, bounds = _far_masks(curve, far)
    mid = 0.5 * (z.max() + z.min())
    half = max(0.5 * float(np.ptp(z)), 1e-300)
    x = (z - mid) / half
    moving = [s for s in slices if s != "dwell"]
    cols = []
    for seg in moving:
        ind = np.zeros(len(curve))
        ind[slices[seg]] = 1.0
        if seg == "approach" and "dwell" in slices:
            ind[slices["dwell"]] = 1.0
        cols.append(ind)
        if not virtual_deflection:
            cols.extend(ind * x ** j for j in range(1, degree + 1))
    if virtual_deflection:
        cols.extend(x ** j for j in range(1, degree + 1))
    return np.column_stack(cols), mask, bounds


def subtract_baseline(curve: ForceCurve, degree: int = 1, far: float = 0.5, virtual_deflection: bool = True,
                      ) -> ForceCurve:
    """Fit and subtract the non-interacting baseline of the deflection.

    Parameters
    ----------
    curve : ForceCurve
        Must hold ``deflection`` (see :func:`to_deflection`).
    degree : {0, 1, 2}
        Polynomial degree in the base height.
    far : float
        Fraction (0, 1) of each segment's base-height travel, farthest from
        the wall, that is fitted. The region must be free of surface forces;
        the sphere's drag there is accounted for by the drag removal, which
        applies the same fit to its model force.
    virtual_deflection : bool
        Slope terms common to approach and retract (see :func:`baseline_design`).

    Returns
    -------
    ForceCurve
        With ``baseline``, ``baseline_se`` (its standard error from the fit,
        coloured-noise corrected) and ``deflection_corrected`` [m]; the step
        records coefficients and the noise estimate (:mod:`.noise`).
    """
    if degree not in (0, 1, 2):
        raise ValueError(f"degree must be 0, 1 or 2, got {degree!r}")
    if not (isinstance(far, (int, float)) and 0.0 < far < 1.0):
        raise ValueError(f"far must be a fraction in (0, 1), got {far!r}")
    if "deflection" not in curve:
        curve = to_deflection(curve)
    d = curve["deflection"]
    X, mask, bounds = baseline_design(curve, degree, far, virtual_deflection)
    if mask.sum() < X.shape[1] + 16:
        raise CurveDataError(curve.name, "base_height", f"only {int(mask.sum())} samples in the far {far:.0%} of the "
                                                        "travel: too few to fit the baseline")
    coef, *_ = np.linalg.lstsq(X[mask], d[mask], rcond=None)
    base = X @ coef
    noise = _segment_noise(curve, d - base, mask)
    # parameter covariance of the least-squares fit, inflated by the noise correlation length
    xtx_inv = np.linalg.pinv(X[mask].T @ X[mask])
    cov = xtx_inv * noise.sigma ** 2 * noise.correlation_length
    base_se = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", X, cov, X), 0.0))
    params = {"degree": degree, "far": far, "virtual_deflection": virtual_deflection,
              "coefficients": coef, "covariance": cov, "far_region": bounds, "noise": noise.to_dict()}
    return curve.with_columns("subtract_baseline", params, baseline=base, baseline_se=base_se,
                              deflection_corrected=d - base)


def _segment_noise(curve, resid, mask) -> NoiseEstimate:
    """Noise pooled over the far residuals of the moving segments (each piece contiguous in time)."""
    pieces = [resid[sl][mask[sl]] for seg, sl in curve.segment_slices().items() if seg != "dwell"]
    return estimate_noise([p for p in pieces if p.size >= 4])


def baseline_noise(curve: ForceCurve) -> NoiseEstimate:
    """The deflection noise recorded by the last :func:`subtract_baseline` [m]."""
    n = curve.last_step("subtract_baseline").parameters["noise"]
    return NoiseEstimate(n["sigma"], n["correlation_length"], tuple(n["autocorrelation"]), n["samples"], n["method"])


def _compliance_fit(curve, segment, fraction, min_points):
    seg = curve.segment(segment)
    z, d = seg["base_height"], seg["deflection_corrected"]
    top = float(d.max())
    noise = baseline_noise(curve)
    if top < 20.0 * noise.sigma:
        raise ContactPointError(curve.name, f"the {segment} never deflects beyond 20 x the noise ({top:.3g} m vs "
                                            f"sigma {noise.sigma:.3g} m): no hard contact. Give contact=<Z_contact "
                                            "in m> or contact='free'")
    sel = d >= (1.0 - fraction) * top
    if sel.sum() < min_points:
        raise ContactPointError(curve.name, f"only {int(sel.sum())} samples in the top {fraction:.0%} of the "
                                            f"{segment} deflection (need {min_points}): no constant-compliance region "
                                            "to fit. Give contact=<Z_contact in m> or contact='free'")
    A = np.column_stack([np.ones(sel.sum()), z[sel]])
    coef, *_ = np.linalg.lstsq(A, d[sel], rcond=None)
    resid = d[sel] - A @ coef
    dof = max(int(sel.sum()) - 2, 1)
    s2 = max(float(resid @ resid) / dof, noise.sigma ** 2) * noise.correlation_length
    cov = s2 * np.linalg.inv(A.T @ A)
    return coef, cov, int(sel.sum())


def zero_separation(curve: ForceCurve, contact="constant_compliance", *, segment: str = "approach",
                    fraction: float = 0.3, min_points: int = 10, slope_tolerance: float = 0.1) -> ForceCurve:
    """Add ``separation`` [m] and ``force_corrected`` [N].

    ``D = base_height - Z_contact + deflection_corrected``, ``F = k d``.

    Parameters
    ----------
    curve : ForceCurve
        After :func:`subtract_baseline`.
    contact : "constant_compliance", float or "free"
        ``"constant_compliance"``: fit a line to the top ``fraction`` of the
        ``segment``'s deflection, where the tip is in hard contact; its slope
        must be -1 within ``slope_tolerance`` (else :class:`ContactPointError`:
        soft coatings have no sharp contact point, and the package does not
        guess one). ``Z_contact`` is where that line crosses zero deflection.
        A float is a user-given ``Z_contact`` [m]. ``"free"``: the zero is
        put at the closest approach of the tip and flagged, so force-law fits
        (:func:`fit_dlvo`) must fit a separation offset.
    segment : str
        Segment holding the contact region.
    fraction, min_points, slope_tolerance
        Constant-compliance settings (fraction of the peak deflection,
        samples needed, allowed deviation of the slope from -1).

    Returns
    -------
    ForceCurve
        The step records ``zero`` (how it was set), ``contact`` [m], its
        standard error ``contact_se`` [m] and the compliance slope.
    """
    if "deflection_corrected" not in curve:
        raise CurveDataError(curve.name, "deflection_corrected", "run subtract_baseline first")
    k = curve.require("spring_constant", "to turn deflection into force")
    z, d = curve["base_height"], curve["deflection_corrected"]
    params = {"segment": segment}
    if isinstance(contact, str) and contact == "constant_compliance":
        coef, cov, n = _compliance_fit(curve, segment, fraction, min_points)
        a, b = coef
        if abs(b + 1.0) > slope_tolerance:
            raise ContactPointError(curve.name, f"the top {fraction:.0%} of the {segment} deflection rises with slope "
                                                f"{-b:.3g} per unit base travel; hard contact gives 1 (within "
                                                f"{slope_tolerance}). A soft coating has no sharp contact point: give "
                                                "contact=<Z_contact in m> or contact='free'", slope=float(b))
        zc = -a / b
        grad = np.array([-1.0 / b, a / b ** 2])
        zc_se = math.sqrt(max(float(grad @ cov @ grad), 0.0))
        params.update(zero="constant_compliance", slope=float(b), points=n, fraction=fraction)
    elif isinstance(contact, str) and contact == "free":
        tip = z + d
        sl = curve.segment_slices().get(segment)
        if sl is None:
            raise CurveDataError(curve.name, "segment", f"no {segment!r} segment for contact='free'")
        zc, zc_se = float(tip[sl].min()), 0.0
        params.update(zero="free: closest tip approach; a separation offset must be fitted")
    elif isinstance(contact, (int, float)) and not isinstance(contact, bool) and math.isfinite(contact):
        zc, zc_se = float(contact), 0.0
        params.update(zero="given")
    else:
        raise ValueError(f"contact must be 'constant_compliance', 'free' or a finite base height [m], got {contact!r}")
    params.update(contact=zc, contact_se=zc_se, spring_constant=k)
    return curve.with_columns("zero_separation", params, separation=z - zc + d, force_corrected=k * d)


def estimate_speed(curve: ForceCurve) -> ForceCurve:
    """Piezo speed per segment [m/s] from a straight-line fit of base height against time.

    Records ``{segment: speed}`` and the standard errors (from the fit
    residual, coloured noise ignored: the speed is a ramp parameter, not a
    noise-limited figure) in the history; no column is added. Needs ``time``.
    """
    if "time" not in curve:
        raise CurveDataError(curve.name, "time", "the curve has no time column, so the speed cannot be measured; "
                                                 "use metadata.approach_speed / retract_speed")
    t, z = curve["time"], curve["base_height"]
    out = {}
    for seg, sl in curve.segment_slices().items():
        if seg == "dwell" or sl.stop - sl.start < 3:
            continue
        ts, zs = t[sl], z[sl]
        A = np.column_stack([np.ones(ts.size), ts - ts.mean()])
        coef, *_ = np.linalg.lstsq(A, zs, rcond=None)
        r = zs - A @ coef
        se = math.sqrt(float(r @ r) / max(ts.size - 2, 1) / float(np.sum((ts - ts.mean()) ** 2)))
        out[seg] = abs(float(coef[1]))
        out[seg + "_se"] = se
    return curve.with_step("estimate_speed", out)


def preprocess(curve: ForceCurve, *, degree: int = 1, far: float = 0.5, virtual_deflection: bool = True,
               contact="constant_compliance", **contact_options) -> ForceCurve:
    """:func:`to_deflection`, :func:`subtract_baseline`, :func:`zero_separation` and, with times, :func:`estimate_speed`."""
    curve = subtract_baseline(to_deflection(curve), degree, far, virtual_deflection)
    curve = zero_separation(curve, contact, **contact_options)
    return estimate_speed(curve) if "time" in curve else curve
