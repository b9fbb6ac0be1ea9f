r"""Per modulation segment: complex stiffness, corrections, E*(omega) and G*(omega) in pascals.

For each modulation segment of a curve (:func:`afm_ehd.measurements.modulation.modulation_segments`)
:func:`analyse_curve`

1. estimates :math:`G_{zd} = -k\hat d/\hat z` [N/m] from the base height
   :math:`z` and the deflection :math:`d` with the package's estimator
   (:func:`afm_ehd.analysis.modulus.complex_modulus`, drive :math:`z`, force
   :math:`kd`: two signals with independent noise, as the estimator's
   covariance assumes -- the apex height :math:`z + d` would share the
   deflection's noise with the force);
2. forms the contact stiffness :math:`k^* = F^*/\delta^*` with
   :math:`\hat\delta = -(r\hat z + \hat d)`, i.e.
   :math:`k^* = G_{zd}/(r - G_{zd}/k)`, exact for the piezo ratio :math:`r`
   (1 without calibration, :class:`~.corrections.PiezoLag`), then removes the
   drag, :math:`k^* - i\omega b`
   (:class:`~.corrections.DragCorrection`), propagating the covariances
   (delta method; fits of drive and force independent, as in the estimator);
3. converts to :math:`E^*` and :math:`G^*` [Pa] at the working indentation
   :math:`\delta_0` (:mod:`afm_ehd.analysis.microrheology.contact`), with the bottom-effect correction when
   the sample thickness is given;
4. warns where the result is an artefact: :class:`NegativeStorageWarning`
   (:math:`E' < 0`), :class:`PhaseRangeWarning` (loss angle below 0, i.e.
   :math:`E'' < 0`: no passive material gives it), :class:`IndentationRangeWarning`
   (no contact, oscillation amplitude above a quarter of :math:`\delta_0`,
   paraboloid beyond :math:`\delta_0 = 0.1R` -- contact radius above
   :math:`0.3R` --, sphere beyond :math:`0.5R`, bottom-effect series beyond
   :math:`\chi = 1`). Each message gives the figure.

The working indentation's uncertainty (from the contact point) is common to
all frequencies of a curve; it is reported as ``modulus_rel_se_indentation``
(:math:`\tfrac12\sigma_\delta/\delta_0` for the paraboloid,
:math:`\sigma_\delta/\delta_0` for cone and pyramid) and not folded into the
per-frequency covariances.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...measurements import CurveDataError, ForceCurve, ForceMap
from ...measurements.modulation import modulation_segments
from ..modulus import complex_modulus
from ..modulus.diagnostics import AnalysisWarning
from .contact import BOTTOM_MAX_CHI, Indenter, stiffness_to_modulus
from .corrections import DragCorrection, PiezoLag, complex_jacobian
from .indentation import contact_point

__all__ = ["SegmentModulus", "analyse_curve", "MicrorheologyWarning", "NegativeStorageWarning",
           "PhaseRangeWarning", "IndentationRangeWarning", "MAX_AMPLITUDE_RATIO"]

#: Largest oscillation amplitude over working indentation without an IndentationRangeWarning.
MAX_AMPLITUDE_RATIO = 0.25
_MAX_DEPTH = {"paraboloid": 0.1, "sphere": 0.5}


class MicrorheologyWarning(AnalysisWarning):
    """Base class: a modulation segment gives a modulus that is probably an artefact."""


class NegativeStorageWarning(MicrorheologyWarning):
    """E' < 0 after the corrections (over-corrected drag or lag, or loss of contact)."""


class PhaseRangeWarning(MicrorheologyWarning):
    """The loss angle arg E* lies below 0 (E'' < 0): no passive material has it."""


class IndentationRangeWarning(MicrorheologyWarning):
    """The working indentation or the oscillation lies outside the contact model's range."""


@dataclass(frozen=True, eq=False)
class SegmentModulus:
    """Result of one modulation segment (SI units).

    Attributes
    ----------
    curve : str
        Curve name.
    index : int
        Modulation index in the curve.
    frequency : float
        [Hz].
    stiffness_raw, stiffness_raw_cov
        k* before corrections [N/m] and covariance of (Re, Im) [(N/m)^2].
    stiffness, stiffness_cov
        k* after piezo and drag corrections.
    E, E_cov
        Young's complex modulus E* = E' + i E'' [Pa] and covariance [Pa^2].
    G, G_cov
        Shear complex modulus G* = E*/(2(1+nu)) [Pa] and covariance.
    indentation, indentation_se : float
        Working indentation delta_0 [m] and its SE.
    amplitude : float
        Indentation oscillation amplitude |delta^| [m].
    modulus_rel_se_indentation : float
        Relative SE of E*, G* from delta_0 (common to the curve's frequencies).
    piezo_ratio : complex
        r used (1 without calibration).
    drag_coefficient : float
        b used [N s/m] (0 without).
    chi : float
        sqrt(R delta_0)/h of the bottom effect (nan without).
    warnings : tuple of str
        Messages of the warnings issued for this segment.
    estimate : ComplexModulus
        The estimator's result for the raw stiffness.
    """

    curve: str
    index: int
    frequency: float
    stiffness_raw: complex
    stiffness_raw_cov: np.ndarray
    stiffness: complex
    stiffness_cov: np.ndarray
    E: complex
    E_cov: np.ndarray
    G: complex
    G_cov: np.ndarray
    indentation: float
    indentation_se: float
    amplitude: float
    modulus_rel_se_indentation: float
    piezo_ratio: complex = 1.0
    drag_coefficient: float = 0.0
    chi: float = math.nan
    warnings: tuple = ()
    estimate: object = field(default=None, repr=False)
    grid_index: tuple | None = None

    @property
    def loss_tangent(self) -> float:
        """E''/E' [-]."""
        return self.E.imag / self.E.real if self.E.real != 0 else math.nan

    def row(self) -> dict:
        """Flat, JSON/CSV-friendly record."""
        se = np.sqrt(np.diag(self.E_cov))
        gse = np.sqrt(np.diag(self.G_cov))
        kse = np.sqrt(np.diag(self.stiffness_cov))
        gi = self.grid_index or (None, None)
        return {"curve": self.curve, "ix": gi[0], "iy": gi[1], "index": self.index, "frequency": self.frequency,
                "k_storage": self.stiffness.real, "k_loss": self.stiffness.imag,
                "k_storage_se": kse[0], "k_loss_se": kse[1],
                "k_storage_raw": self.stiffness_raw.real, "k_loss_raw": self.stiffness_raw.imag,
                "E_storage": self.E.real, "E_loss": self.E.imag, "E_storage_se": se[0], "E_loss_se": se[1],
                "G_storage": self.G.real, "G_loss": self.G.imag, "G_storage_se": gse[0], "G_loss_se": gse[1],
                "loss_tangent": self.loss_tangent, "indentation": self.indentation,
                "indentation_se": self.indentation_se, "amplitude": self.amplitude,
                "modulus_rel_se_indentation": self.modulus_rel_se_indentation,
                "piezo_phase_deg": math.degrees(np.angle(self.piezo_ratio)), "piezo_gain": abs(self.piezo_ratio),
                "drag_coefficient": self.drag_coefficient, "chi": self.chi, "warnings": " | ".join(self.warnings)}


def _as_curves(curves) -> list:
    if isinstance(curves, ForceCurve):
        return [curves]
    if isinstance(curves, ForceMap):
        return list(curves)
    out = list(curves)
    for i, c in enumerate(out):
        if not isinstance(c, ForceCurve):
            raise TypeError(f"curves[{i}] must be a ForceCurve, got {type(c).__name__}")
    return out


def _modulations(curve):
    mods = modulation_segments(curve)
    if not mods:
        raise CurveDataError(curve.name, "segment", "no modulation segment (metadata.extra['modulation'] is empty); "
                                                    "read microrheology files with afm_ehd.io.read_curves")
    return mods


def _segment_fits(curve, options, baseline=0.0):
    """(ModulationInfo, ComplexModulus) per modulation segment: G_zd = -k d^/z^ from the base height and the
    deflection, fitted independently (their noises are independent; the apex height z + d is not independent of
    the force k d, so the estimator is not given that)."""
    k = curve.require("spring_constant", "to turn the deflection into force")
    t, z, d = curve["time"], curve["base_height"], curve["deflection"]
    out = []
    for info in _modulations(curve):
        sl = info.samples
        # the fit runs against the base height before the piezo-lag correction: its G'' may be negative, and the
        # passivity check belongs to the corrected modulus
        opts = {"frequency": info.frequency, "passive": False, **options}
        cm = complex_modulus(t[sl], z[sl], k * (d[sl] - baseline), **opts)
        out.append((info, cm))
    return out


def _baseline(curve, fraction=0.3):
    """Mean deflection of the first ``fraction`` of the approach [m]."""
    d = curve.segment("approach")["deflection"]
    return float(np.mean(d[:max(3, int(fraction * d.size))]))


def _warn(cls, msg, bucket, stacklevel=3):
    """Issue the warning at the caller of analyse_curve (``stacklevel`` frames up) and keep it in ``bucket``."""
    bucket.append(f"{cls.__name__}: {msg}")
    warnings.warn(msg, cls, stacklevel=stacklevel)


def _correct(cm, k, piezo, drag, f):
    """Stiffness k* = G_zd/(r - G_zd/k) (piezo ratio r), minus i omega b (drag); covariance; r; b."""
    G = complex(cm.G)
    cG = np.asarray(cm.covariance)
    r, cr = (1.0 + 0j, np.zeros((2, 2))) if piezo is None else piezo.at(f)
    den = r - G / k
    g = G / den
    jG = complex_jacobian(r / den ** 2)
    jr = complex_jacobian(-G / den ** 2)
    cov = jG @ cG @ jG.T + jr @ cr @ jr.T
    b = 0.0
    if drag is not None:
        w = 2.0 * math.pi * f
        b = drag.coefficient
        g = g - 1j * w * b
        cov = cov + np.diag([0.0, (w * drag.coefficient_se) ** 2])
    return complex(g), 0.5 * (cov + cov.T), complex(r), b


def _raw(cm, k):
    G = complex(cm.G)
    j = complex_jacobian(1.0 / (1.0 - G / k) ** 2)
    return G / (1.0 - G / k), j @ np.asarray(cm.covariance) @ j.T


def analyse_curve(curve: ForceCurve, indenter: Indenter, poisson_ratio: float = 0.5, *,
                  indentation: float | None = None, contact_point_height: float | None = None,
                  piezo: PiezoLag | None = None, drag: DragCorrection | None = None,
                  thickness: float | None = None, bonded: bool = True, bottom_model: str = "garcia",
                  **estimator_options) -> list:
    """E*(omega), G*(omega) of every modulation segment of one curve (module notes).

    Parameters
    ----------
    curve : ForceCurve
        With ``time``, ``base_height``, ``deflection`` and modulation segments; ``metadata.spring_constant``.
    indenter : Indenter
    poisson_ratio : float
        nu of the sample in [0, 0.5] (default 0.5).
    indentation : float, optional
        Working indentation delta_0 [m] of every segment; default: from the approach's contact point.
    contact_point_height : float, optional
        Contact point z_c [m] (base height); default: from the approach.
    piezo : PiezoLag, optional
        Piezo ratio r(f) from a hard reference.
    drag : DragCorrection, optional
        Drag coefficient at contact.
    thickness : float, optional
        Sample thickness [m] for the bottom-effect correction.
    bonded : bool
        Sample bonded to the substrate (bottom effect).
    bottom_model : {"garcia", "dimitriadis", "layer"}
        Bottom-effect model (:func:`~.contact.bottom_effect`); ``"layer"`` is exact, at 0.1-0.4 s per
        working indentation.
    **estimator_options
        Passed to :func:`afm_ehd.analysis.modulus.complex_modulus` (``method``, ``drift_order``, ...).

    Returns
    -------
    list of SegmentModulus
        In the order of the segments.
    """
    if not isinstance(indenter, Indenter):
        raise TypeError(f"indenter must be an Indenter, got {type(indenter).__name__}")
    if piezo is not None and not isinstance(piezo, PiezoLag):
        raise TypeError(f"piezo must be a PiezoLag or None, got {type(piezo).__name__}")
    if drag is not None and not isinstance(drag, DragCorrection):
        raise TypeError(f"drag must be a DragCorrection or None, got {type(drag).__name__}")
    k = curve.require("spring_constant", "to turn the deflection into force")
    n = indenter.hertz_exponent
    zc, zc_se, d0 = _working_point(curve, n, indentation, contact_point_height)
    out = []
    depth_warned = False
    layer_cache: dict = {}
    for info, cm in _segment_fits(curve, estimator_options, d0):
        bucket: list = []
        f = cm.frequency
        # mean tip position z + d_r (drive offset + mean force / k) below the contact point
        delta0 = float(indentation) if indentation is not None else zc - float(cm.mean_gap) - float(cm.mean_force) / k
        g, cov, r, b = _correct(cm, k, piezo, drag, f)
        amp = abs(r * cm.drive_fit.fundamental + cm.force_fit.fundamental / k)
        g_raw, raw_cov = _raw(cm, k)
        if not delta0 > 0:
            _warn(IndentationRangeWarning, f"curve {curve.name}, {f:.4g} Hz: working indentation "
                  f"{delta0:.3g} m <= 0: the tip is not in contact; E*, G* are not computed", bucket)
            nan = complex(math.nan, math.nan)
            out.append(SegmentModulus(curve.name, info.index, f, g_raw, raw_cov, g, cov, nan,
                                      np.full((2, 2), math.nan), nan, np.full((2, 2), math.nan), delta0, zc_se,
                                      amp, math.nan, r, b, math.nan, tuple(bucket), cm, curve.metadata.grid_index))
            continue
        if amp > MAX_AMPLITUDE_RATIO * delta0:
            _warn(IndentationRangeWarning, f"curve {curve.name}, {f:.4g} Hz: oscillation amplitude {amp:.3g} m is "
                  f"{amp / delta0:.2g} of the working indentation {delta0:.3g} m (> {MAX_AMPLITUDE_RATIO}): the "
                  "contact is not linear over the cycle", bucket)
        lim = _MAX_DEPTH.get(indenter.shape)
        if lim is not None and delta0 > lim * indenter.radius:
            msg = (f"curve {curve.name}: working indentation {delta0:.3g} m is {delta0 / indenter.radius:.3g} R "
                   f"(> {lim} R for the {indenter.shape} model)")
            if not depth_warned:
                _warn(IndentationRangeWarning, msg, bucket)
                depth_warned = True
            else:
                bucket.append(f"IndentationRangeWarning: {msg}")
        E, cE, G, cG, chi = _moduli(g, cov, indenter, delta0, poisson_ratio, thickness, bonded, bottom_model,
                                    layer_cache)
        _artefact_warnings(curve, f, E, cE, r, b, chi, bottom_model, bucket)
        rel = (0.5 if n == 1.5 else 1.0) * zc_se / delta0
        out.append(SegmentModulus(curve.name, info.index, f, g_raw, raw_cov, g, cov, E, cE, G, cG, delta0,
                                  zc_se, amp, rel, r, b, chi, tuple(bucket), cm, curve.metadata.grid_index))
    return out


def _working_point(curve, n, indentation, contact_point_height):
    """Contact base height z_c [m], its SE and the baseline deflection d_0 [m] the working indentation is
    measured from (zeros when the indentation is given)."""
    if indentation is None:
        if contact_point_height is None:
            cp = contact_point(curve, n)
            zc, zc_se, d0 = cp.base_height, cp.base_height_se, cp.baseline
        else:
            zc, zc_se, d0 = float(contact_point_height), 0.0, _baseline(curve)
    else:
        zc, zc_se, d0 = 0.0, 0.0, 0.0
    return zc, zc_se, d0


def _moduli(g, cov, indenter, delta0, poisson_ratio, thickness, bonded, bottom_model, layer_cache):
    """E*, its covariance, G*, its covariance [Pa, Pa^2] and chi of the corrected stiffness ``g``; the exact
    layer's factor computed once per working indentation (``layer_cache``)."""
    if thickness is not None and bottom_model == "layer":
        key = round(delta0, 12)
        if key not in layer_cache:  # 0.1-0.4 s: once per working indentation
            layer_cache[key] = stiffness_to_modulus(1.0, np.zeros((2, 2)), indenter, delta0, poisson_ratio,
                                                    thickness, bonded, bottom_model)[4:]
        fac, chi = layer_cache[key]
        E, cE = g * fac, cov * fac ** 2
        G, cG = E / (2 * (1 + poisson_ratio)), cE / (2 * (1 + poisson_ratio)) ** 2
    else:
        E, cE, G, cG, _, chi = stiffness_to_modulus(g, cov, indenter, delta0, poisson_ratio, thickness, bonded,
                                                    bottom_model)
    return E, cE, G, cG, chi


def _artefact_warnings(curve, f, E, cE, r, b, chi, bottom_model, bucket):
    """The warnings of a result that is an artefact: the bottom-effect series beyond its range, E' < 0, a loss
    angle below 0 (issued at the caller of analyse_curve, kept in ``bucket``)."""
    if math.isfinite(chi) and chi > BOTTOM_MAX_CHI[bottom_model]:
        _warn(IndentationRangeWarning, f"curve {curve.name}: bottom effect chi = sqrt(R delta)/h = {chi:.3g} "
              f"> {BOTTOM_MAX_CHI[bottom_model]}, where the {bottom_model} series is more than 0.5 % off the "
              "exact bonded layer; use bottom_model='layer'", bucket, 4)
    se = np.sqrt(np.diag(cE))
    if E.real < 0:
        _warn(NegativeStorageWarning, f"curve {curve.name}, {f:.4g} Hz: E' = {E.real:.4g} Pa < 0 "
              f"({-E.real / se[0] if se[0] > 0 else math.inf:.2g} SE below 0) after the corrections "
              f"(piezo phase {math.degrees(np.angle(r)):.3g} deg, drag i omega b = {2 * math.pi * f * b:.3g} N/m)",
              bucket, 4)
    if E.imag < 0:
        _warn(PhaseRangeWarning, f"curve {curve.name}, {f:.4g} Hz: loss angle "
              f"{math.degrees(math.atan2(E.imag, E.real)):.3g} deg < 0 (E'' = {E.imag:.4g} Pa, "
              f"{-E.imag / se[1] if se[1] > 0 else math.inf:.2g} SE below 0): no passive material gives it; "
              "check the piezo calibration", bucket, 4)
