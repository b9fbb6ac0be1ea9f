"""Model-based removal of the hydrodynamic drag from measured force curves.

The sphere's drag follows from the measured trajectory ``D(t)`` of the gap
(``separation`` against ``time``):

* **rigid wall** (closed form, lubrication limit of the forward model):
  ``F_hd = -6 pi mu R^2 (dD/dt) / D``, repulsive on approach (dD/dt < 0);
  with Navier slip (``DragModel(slip=Slip(...))``) times Vinogradova's
  ``f*(D)`` (:func:`afm_ehd.physics.slip.drag_factor`);
* **soft wall** (``wall=`` an elastic half-space or layer): the forward
  model :func:`afm_ehd.simulate` is run on the measured trajectory
  (``MeasuredMotion``) with no surface forces, two-way coupled, and its
  force at the sample times is the drag. The model runs on a C2 spline
  through a subset of the smoothed samples (dense near contact) and its
  force is interpolated back; what the trajectory model and the
  interpolation cost is bounded per sample and reported in the model
  uncertainty (:mod:`.soft_drag` holds the error budget); the step record
  counts ``model_samples``, ``model_runs`` and the model's steps.

The baseline fit has already removed the part of the drag that lies in the
far region (a polynomial in base height), so the same fit is applied to the
model drag before subtracting it: ``F_s = F - (F_hd - B[F_hd])``. Without
this the far-field drag would leave an offset.

Uncertainty of F_s per sample (added in quadrature). Random, different
from sample to sample: the deflection noise, which enters the force and
the separation alike, so at a given D it counts ``|k - dF_s/dD| sigma``
(the slope estimated from the data), and the noise of dD/dt after
smoothing (propagated through the smoothing filter with the
noise's measured autocorrelation). Systematic, shared by all samples, kept
as separate columns ``force_static_sys_<j>`` (one per error source, the
force change for a one-SE change of it) so that fits propagate them with
their correlation: the baseline fit's coefficients; relative uncertainties
of viscosity and radius given by the user; the contact point's and the gap
offset's SE (through dF_hd/dD); and the lubrication model's own error,
taken as the size of the first neglected terms of the exact sphere-plane
result, ``(D/R) (1 + ln(R/D) / 5)`` times |F_hd| (rigid), or (soft) the
simulation tolerance times max |F_hd| plus the per-sample bounds of the
trajectory model and of the interpolation back (:mod:`.soft_drag`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

from ...physics._checks import shown as _shown
from ...physics.units import warn_if_implausible
from ...measurements import CurveDataError, ForceCurve
from ...measurements.force_law import StaticForceLaw
from ...measurements.noise import filtered_variance
from .preprocess import baseline_design, baseline_noise
from .soft_drag import rigid_closed, soft_drag

__all__ = ["DragModel", "rigid_drag", "remove_drag", "static_law", "tip_velocity"]


@dataclass(frozen=True)
class DragModel:
    """What the drag removal needs to know about the liquid and the probe.

    Parameters
    ----------
    viscosity : float
        Liquid viscosity mu [Pa s], > 0.
    radius : float, optional
        Probe radius R [m]; default: the curve's ``metadata.probe_radius``.
    viscosity_rel_se, radius_rel_se : float
        Relative standard errors of mu and R [-], >= 0 (default 0: exact).
    wall : RigidWall, ElasticHalfSpace or ElasticLayer, optional
        None (default) = rigid wall, closed form. A soft wall runs the
        forward model on the measured trajectory.
    tolerance : float
        Tolerance of the forward model for a soft wall.
    min_separation : float
        Samples with D below this [m] (contact) get no drag correction and
        are left out of the static law (counted in ``excluded``); default 0.5 nm.
    window : int
        Savitzky-Golay window [samples] (odd, >= 5) for dD/dt.
    gap_offset : float
        Hydrodynamic gap minus separation [m]: where the no-slip planes lie
        relative to the zero of separation (roughness or a hard-core layer
        put the contact zero above them; slip on both surfaces adds 2 b, see
        :func:`velocity_series`). Default 0. The drag uses ``D + gap_offset``.
    gap_offset_se : float
        Its standard error [m], >= 0.
    jump_factor : float
        Samples whose |dD/dt| exceeds this multiple of the segment's median
        speed (snap-in, pull-off) are left out like contact, since the
        smoothed derivative cannot follow a jump. So are the ``window // 2``
        samples beside any left-out sample (within its segment): their
        filter window reaches across the kink.
    slip : Slip, optional
        Navier slip lengths at the probe and the wall
        (:class:`afm_ehd.Slip`); default None: no slip. The rigid drag gains
        the factor ``f*(D + gap_offset)``; a soft wall's forward model runs
        with the slip.
    """

    viscosity: float
    radius: float | None = None
    viscosity_rel_se: float = 0.0
    radius_rel_se: float = 0.0
    wall: object = None
    tolerance: float = 1e-3
    min_separation: float = 0.5e-9
    window: int = 15
    gap_offset: float = 0.0
    gap_offset_se: float = 0.0
    jump_factor: float = 3.0
    slip: object = None

    def __post_init__(self):
        if self.slip is not None and type(self.slip).__name__ != "Slip":
            raise TypeError(f"slip must be an afm_ehd.Slip or None, got {type(self.slip).__name__} {_shown(self.slip)}")
        for name in ("viscosity", "min_separation", "tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {_shown(v)}")
        if self.radius is not None and not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"radius must be finite and > 0 m, got {_shown(self.radius)}")
        if not math.isfinite(self.gap_offset):
            raise ValueError(f"gap_offset must be finite [m], got {_shown(self.gap_offset)}")
        for name in ("viscosity_rel_se", "radius_rel_se", "gap_offset_se", "jump_factor"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {_shown(v)}")
        if not (isinstance(self.window, int) and self.window >= 5 and self.window % 2 == 1):
            raise ValueError(f"window must be an odd integer >= 5 samples, got {_shown(self.window)}")
        # SI plausibility as for Scene: a radius typed in um, a viscosity in mPa s, an offset in nm
        warn_if_implausible("DragModel", "viscosity", self.viscosity)
        if self.radius is not None:
            warn_if_implausible("DragModel", "radius", self.radius)
        for name in ("gap_offset", "gap_offset_se", "min_separation"):
            warn_if_implausible("DragModel", name, getattr(self, name), kind="gap")


def rigid_drag(separation, velocity, viscosity, radius, slip=None):
    """Lubrication drag on a sphere near a rigid plane, ``-6 pi mu R^2 (dD/dt) / D`` [N].

    With ``slip`` (an :class:`afm_ehd.Slip`) times Vinogradova's ``f*(D)``.

    Parameters
    ----------
    separation : array
        Gap D [m], > 0.
    velocity : array
        dD/dt [m/s] (negative on approach).
    viscosity : float
        mu [Pa s].
    radius : float
        R [m].
    slip : Slip, optional
        Slip lengths at probe and wall [m] (default None: no slip).
    """
    D = np.asarray(separation, dtype=float)
    if np.any(D <= 0):
        raise ValueError(f"separation must be > 0 m for the lubrication drag, found {_shown(float(D.min()))}")
    return rigid_closed(D, np.asarray(velocity, dtype=float), viscosity=viscosity, radius=radius, slip=slip)


def tip_velocity(curve: ForceCurve, window: int = 15):
    """dD/dt [m/s] per sample (Savitzky-Golay smoothed, per segment) and the filter weights used."""
    if "time" not in curve:
        raise CurveDataError(curve.name, "time", "the drag needs the trajectory D(t): the curve has no time column")
    if "separation" not in curve:
        raise CurveDataError(curve.name, "separation", "run zero_separation first")
    t, D = curve["time"], curve["separation"]
    v = np.zeros(len(curve))
    for seg, sl in _evenly_sampled_pieces(curve):
        n = sl.stop - sl.start
        w = min(window, n - (1 - n % 2))
        if w < 5:
            continue
        ts = t[sl]
        dt = np.diff(ts)
        if np.ptp(dt) > 1e-3 * np.mean(dt):
            raise CurveDataError(curve.name, "time", f"samples in the {seg} segment are not evenly spaced "
                                                     f"(steps {dt.min():.3g} to {dt.max():.3g} s)")
        v[sl] = savgol_filter(D[sl], w, 2, deriv=1, delta=float(np.mean(dt)), mode="interp")
    dt = float(np.mean(np.diff(t)))
    weights = savgol_coeffs(window, 2, deriv=1, delta=dt, use="dot")
    return v, weights


def _evenly_sampled_pieces(curve: ForceCurve):
    """(segment name, slice) of each piece sampled at one rate: the segments, except that a modulation
    segment splits into its modulations and the pauses between them (``modulation_index``), which an
    instrument samples at rates of their own (a JPK map: 30 kHz at 300 Hz, 200 Hz at 1 Hz)."""
    for seg, sl in curve.segment_slices().items():
        if seg != "modulation" or "modulation_index" not in curve:
            yield seg, sl
            continue
        index = curve["modulation_index"][sl]
        cuts = np.flatnonzero(np.diff(index) != 0) + 1
        bounds = np.r_[0, cuts, index.size] + sl.start
        for a, b in zip(bounds[:-1], bounds[1:]):
            yield seg, slice(int(a), int(b))


def remove_drag(curve: ForceCurve, model: DragModel) -> ForceCurve:
    """Subtract the model drag of the measured trajectory; add ``force_hydrodynamic``, ``force_static``, ``force_static_se``.

    Parameters
    ----------
    curve : ForceCurve
        After ``subtract_baseline`` and ``zero_separation``, with ``time``.
    model : DragModel
        Liquid, probe and wall.

    Returns
    -------
    ForceCurve
        Also adds ``drag_valid`` (1 where D >= ``min_separation`` and the
        sample is not in a jump nor within half a filter window of a sample
        in contact or in a jump, else 0: those samples keep F uncorrected
        and are left out of :func:`static_law`). The step records the model
        and the counts (``excluded`` in all, of them ``jump_samples`` and
        ``filter_edge_samples``).
    """
    if not isinstance(model, DragModel):
        raise TypeError(f"model must be a DragModel, got {type(model).__name__}")
    R = model.radius if model.radius is not None else curve.require("probe_radius", "for the drag model")
    k = curve.require("spring_constant", "for the drag removal")
    D = curve["separation"]
    zstep = curve.last_step("zero_separation").parameters
    bstep = curve.last_step("subtract_baseline").parameters
    v, weights = tip_velocity(curve, model.window)
    # jumps (snap-in, pull-off) move the tip much faster than the piezo: the smoothed dD/dt is wrong
    # there, so those samples are left out (and counted) like contact
    jump = np.zeros(len(curve), dtype=bool)
    slices = curve.segment_slices()
    for seg, sl in slices.items():
        if seg != "dwell":
            jump[sl] = np.abs(v[sl]) > model.jump_factor * float(np.median(np.abs(v[sl])))
    left_out = (D < model.min_separation) | (D + model.gap_offset <= 0) | jump
    # a sample whose filter window reaches a left-out one (contact, a jump) has a smoothed dD/dt that
    # averages across the kink there: measured on the reference curves, 25 % of such samples lay outside
    # 2 SE of the true static force (89 % just before the snap-in), so they are left out as well
    edge = _beside(left_out, slices.values(), model.window // 2) & ~left_out
    valid = ~left_out & ~edge
    noise = baseline_noise(curve)
    Dv = np.where(valid, D + model.gap_offset, 1.0)
    c = 6.0 * math.pi * model.viscosity * R ** 2
    if model.wall is None or type(model.wall).__name__ == "RigidWall":
        F_hd = np.where(valid, rigid_drag(Dv, v, model.viscosity, R, model.slip), 0.0)
        x = np.minimum(Dv / R, 1.0)
        model_rel = x * (1.0 + np.log(1.0 / x) / 5.0)
        model_se = np.abs(F_hd) * model_rel
        kind = "rigid lubrication, closed form"
        soft_stats = {}
    else:
        # noise of the smoothed separation and of its derivative: the trajectory model stops refining there
        smooth = savgol_coeffs(model.window, 2, use="dot")
        noise_se = (math.sqrt(filtered_variance(noise, smooth)), math.sqrt(filtered_variance(noise, weights)))
        F_soft, extra_se, soft_stats = soft_drag(curve, model, R, valid, noise_se)
        F_hd = np.where(valid, F_soft, 0.0)
        model_se = np.where(valid, model.tolerance * float(np.max(np.abs(F_hd))) + extra_se, 0.0)
        kind = f"forward model, {type(model.wall).__name__}, tolerance {model.tolerance}"
    # the baseline step already removed B[F_hd] from the data: remove only the rest
    X, mask, _ = baseline_design(curve, bstep["degree"], bstep["far"], bstep["virtual_deflection"])
    coef, *_ = np.linalg.lstsq(X[mask], F_hd[mask], rcond=None)
    F_hd_eff = F_hd - X @ coef
    # dD/dt noise: the deflection noise through the derivative filter (metres -> m/s)
    v_se = math.sqrt(filtered_variance(noise, weights))
    F_static = curve["force_corrected"] - F_hd_eff
    # the deflection noise moves the apparent separation too (D = Z - Z_c + d): at fixed D the force
    # error is (k - dF_s/dD) times it, twice k n where the double layer is as stiff as the cantilever
    slope = _force_gradient(curve, F_static, valid, 4 * model.window + 1)
    random_var = ((k - slope) * noise.sigma) ** 2 + (c / Dv * v_se) ** 2 * valid
    # errors shared by all samples (systematic): the baseline fit's coefficients, viscosity, radius, the
    # zero and gap offset, the lubrication approximation. One column each, so fits can propagate them
    # with their correlation instead of treating them as noise that averages out.
    cov_b = np.asarray(bstep["covariance"], dtype=float)
    w, U = np.linalg.eigh(cov_b)
    sys_cols = list((k * X @ (U * np.sqrt(np.maximum(w, 0.0)))).T)
    sys_cols += [F_hd * model.viscosity_rel_se, F_hd * 2.0 * model.radius_rel_se,
                 F_hd * math.hypot(zstep["contact_se"], model.gap_offset_se) / Dv, model_se]
    sys_cols = [col for col in sys_cols if np.any(col != 0.0)]
    var = random_var + sum(col ** 2 for col in sys_cols)
    params = {"model": kind, "viscosity": model.viscosity, "radius": R, "viscosity_rel_se": model.viscosity_rel_se,
              "radius_rel_se": model.radius_rel_se, "gap_offset": model.gap_offset,
              "gap_offset_se": model.gap_offset_se, "min_separation": model.min_separation, "window": model.window,
              "excluded": int((~valid).sum()), "jump_samples": int(jump.sum()),
              "filter_edge_samples": int(edge.sum()), "velocity_se": v_se,
              "systematic_columns": len(sys_cols), **soft_stats}
    if model.slip is not None:
        params["slip"] = model.slip.to_dict()
    systematic = {f"force_static_sys_{j}": col for j, col in enumerate(sys_cols)}
    return curve.with_columns("remove_drag", params, force_hydrodynamic=F_hd_eff,
                              force_static=F_static, force_static_se=np.sqrt(var),
                              force_static_random_se=np.sqrt(random_var), drag_valid=valid.astype(float),
                              **systematic)


def _beside(mask, slices, reach):
    """Samples within ``reach`` samples of a True one of ``mask``, not crossing segment boundaries."""
    out = np.zeros(mask.size, dtype=bool)
    for sl in slices:
        m = mask[sl]
        hits = np.flatnonzero(m)
        if hits.size == 0 or reach <= 0:
            continue
        near = np.zeros(m.size + 1, dtype=int)
        np.add.at(near, np.clip(hits - reach, 0, m.size), 1)
        np.add.at(near, np.clip(hits + reach + 1, 0, m.size), -1)
        out[sl] = np.cumsum(near[:-1]) > 0
    return out


def _force_gradient(curve, F, valid, window):
    """dF/dD per sample from Savitzky-Golay derivatives of F and D along each segment (0 where not valid)."""
    D = curve["separation"]
    out = np.zeros(len(curve))
    for seg, sl in curve.segment_slices().items():
        idx = np.arange(sl.start, sl.stop)[valid[sl]]
        if idx.size < 7:
            continue
        w = min(window, idx.size - (1 - idx.size % 2))
        dF = savgol_filter(F[idx], w, 2, deriv=1, mode="interp")
        dD = savgol_filter(D[idx], w, 2, deriv=1, mode="interp")
        ok = np.abs(dD) > 0
        out[idx[ok]] = dF[ok] / dD[ok]
    return out


def static_law(curve: ForceCurve, segment: str = "approach") -> StaticForceLaw:
    """The static force law of one segment of a drag-corrected curve (contact samples left out and counted)."""
    if "force_static" not in curve:
        raise CurveDataError(curve.name, "force_static", "run remove_drag first")
    seg = curve.segment(segment)
    ok = seg["drag_valid"] > 0.5
    z = curve.last_step("zero_separation").parameters
    R = curve.last_step("remove_drag").parameters["radius"]
    m = curve.last_step("remove_drag").parameters["systematic_columns"]
    sys = np.column_stack([seg[f"force_static_sys_{j}"][ok] for j in range(m)]) if m else None
    return StaticForceLaw(np.array(seg["separation"][ok]), np.array(seg["force_static"][ok]),
                          np.array(seg["force_static_se"][ok]), segment, R,
                          baseline_noise(curve).correlation_length, z["contact_se"], z["zero"],
                          int((~ok).sum()), curve.name, np.array(seg["force_static_random_se"][ok]), sys)
