r"""Instrument corrections of a modulation measurement: the piezo's lag and the hydrodynamic drag.

Piezo lag (Alcaraz 2003)
------------------------
The recorded base height :math:`\hat z` (sensor or command) is not quite the
motion the cantilever base makes: at frequency :math:`f` the true motion is
:math:`r(f)\,\hat z` with a complex ratio :math:`r = A e^{i\varphi}`. On a
hard reference (glass) the tip cannot move, :math:`\hat z_\mathrm{true} +
\hat d = 0`, so :math:`r = -\hat d/\hat z` is measured there
(:func:`piezo_lag_from_reference`). On the sample the indentation is then
:math:`\hat\delta = -(r\hat z + \hat d)` and the stiffness
:math:`k^* = k\hat d/\hat\delta` -- the exact form; PyFMRheo multiplies
the uncorrected stiffness by :math:`e^{-i\varphi}` instead, which is the
same to first order in :math:`|k^*|/k`.

Hydrodynamic drag (Alcaraz et al. 2002, Langmuir 18, 716)
---------------------------------------------------------
The liquid drags on cantilever and probe with :math:`F_d = -b(h)\,\dot h`,
which adds :math:`i\omega b` to the measured stiffness; it is removed as
:math:`k^* - i\omega b(h_0)`. :class:`DragCorrection` takes ``b`` as a
number, from drag measurements above the sample (the coefficients
:math:`b(h_j)` at heights :math:`h_j`, extrapolated to contact with
:math:`b(h) = 6\pi\mu a_\mathrm{eff}^2/(h + h_\mathrm{eff})`, which is linear
in :math:`1/b` -- weighted least squares, no iteration), or for a spherical
probe from this package's sphere-wall drag
(:func:`afm_ehd.analysis.forcecurves.rigid_drag`, :math:`b =
6\pi\mu R^2/D`), with :math:`a_\mathrm{eff} = R` so that only the effective
gap at contact is measured (or given).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics import _checks

__all__ = ["PiezoLag", "DragCorrection", "piezo_lag_from_reference", "complex_jacobian"]


def complex_jacobian(c: complex) -> np.ndarray:
    """d(Re w, Im w)/d(Re z, Im z) of a holomorphic map with derivative ``c``."""
    return np.array([[c.real, -c.imag], [c.imag, c.real]])


@dataclass(frozen=True)
class PiezoLag:
    """Complex piezo transfer ratio r(f) = true / recorded base motion, measured on a hard reference.

    Parameters
    ----------
    frequency : sequence of float
        [Hz], > 0, strictly increasing.
    ratio : sequence of complex
        r(f) [-]; |r| the amplitude ratio, arg r the phase (positive: the
        true motion leads the recorded one).
    covariance : sequence of (2, 2) arrays, optional
        Covariance of (Re r, Im r) at each frequency; default zeros.
    """

    frequency: tuple
    ratio: tuple
    covariance: tuple = ()

    def __post_init__(self):
        f = tuple(_checks.positive(f"frequency[{i}]", v, "Hz") for i, v in enumerate(self.frequency))
        if not f:
            raise ValueError("PiezoLag needs at least one frequency")
        if any(b <= a for a, b in zip(f, f[1:])):
            raise ValueError(f"frequency must increase strictly, got {_checks.shown(f)}")
        r = tuple(complex(v) for v in self.ratio)
        if len(r) != len(f):
            raise ValueError(f"ratio has {len(r)} values, frequency {len(f)}")
        if not all(math.isfinite(abs(v)) and abs(v) > 0 for v in r):
            raise ValueError(f"ratio must be finite and non-zero, got {_checks.shown(r)}")
        cov = tuple(np.asarray(c, dtype=float).reshape(2, 2) for c in self.covariance) if self.covariance else \
            tuple(np.zeros((2, 2)) for _ in f)
        if len(cov) != len(f):
            raise ValueError(f"covariance has {len(cov)} entries, frequency {len(f)}")
        object.__setattr__(self, "frequency", f)
        object.__setattr__(self, "ratio", r)
        object.__setattr__(self, "covariance", cov)

    @property
    def phase_degrees(self) -> np.ndarray:
        """arg r(f) [degrees]."""
        return np.degrees(np.angle(np.array(self.ratio)))

    def at(self, frequency: float) -> tuple[complex, np.ndarray]:
        """r and its covariance at ``frequency`` [Hz]: the measured value (within 1e-6 relative), else log|r| and
        arg r interpolated linearly in log f with the nearer point's covariance.

        Raises
        ------
        ValueError
            Outside the measured frequencies (no extrapolation).
        """
        f = _checks.positive("frequency", frequency, "Hz")
        fs = np.array(self.frequency)
        i = int(np.argmin(np.abs(np.log(fs / f))))
        if abs(fs[i] - f) <= 1e-6 * f:
            return self.ratio[i], self.covariance[i]
        if not fs[0] <= f <= fs[-1]:
            raise ValueError(f"frequency = {_checks.shown(f)} Hz lies outside the piezo calibration "
                             f"({fs[0]:.4g} .. {fs[-1]:.4g} Hz); measure the hard reference at this frequency")
        j = int(np.searchsorted(fs, f))
        w = math.log(f / fs[j - 1]) / math.log(fs[j] / fs[j - 1])
        r0, r1 = self.ratio[j - 1], self.ratio[j]
        mag = math.exp((1 - w) * math.log(abs(r0)) + w * math.log(abs(r1)))
        ph0, ph1 = np.angle(r0), np.angle(r1)
        ph1 = ph0 + (ph1 - ph0 + math.pi) % (2 * math.pi) - math.pi
        return complex(mag * np.exp(1j * ((1 - w) * ph0 + w * ph1))), self.covariance[i]

    def to_dict(self) -> dict:
        return {"frequency": list(self.frequency), "ratio_real": [r.real for r in self.ratio],
                "ratio_imag": [r.imag for r in self.ratio], "covariance": [c.tolist() for c in self.covariance]}


def lag_ratio(G_zd: complex, cov: np.ndarray, spring_constant: float) -> tuple[complex, np.ndarray]:
    r"""r = -d^/z^ = G_zd/k from a hard-reference recording's G_zd = -k d^/z^ [N/m], with covariance."""
    k = float(spring_constant)
    return complex(G_zd) / k, np.asarray(cov) / k ** 2


def piezo_lag_from_reference(curves, **options) -> PiezoLag:
    """The piezo ratio r(f) from modulation segments recorded on a hard reference.

    Parameters
    ----------
    curves : ForceCurve, ForceMap or sequence of ForceCurve
        Curves with modulation segments (e.g. read by :func:`afm_ehd.io.jpk_modulation.read_jpk_modulation`)
        on glass or another sample far stiffer than the cantilever.
    **options
        Passed to :func:`afm_ehd.analysis.modulus.complex_modulus`.

    Returns
    -------
    PiezoLag
        One entry per distinct frequency: the inverse-variance weighted mean of the segments' r.
    """
    from .segment import _segment_fits, _as_curves

    by_f: dict = {}
    for curve in _as_curves(curves):
        k = curve.require("spring_constant", "for the piezo calibration")
        for info, cm in _segment_fits(curve, options):
            r, cov = lag_ratio(cm.G, cm.covariance, k)
            by_f.setdefault(round(info.frequency, 9), []).append((r, cov))
    if not by_f:
        raise ValueError("no modulation segment in the reference curves")
    freqs, ratios, covs = [], [], []
    for f in sorted(by_f):
        vals = by_f[f]
        ws = []
        for r, c in vals:
            try:
                ws.append(np.linalg.inv(c))
            except np.linalg.LinAlgError:
                ws.append(np.eye(2) * 1e30)
        W = sum(ws)
        cov = np.linalg.inv(W)
        mean = cov @ sum(w @ np.array([r.real, r.imag]) for w, (r, _) in zip(ws, vals))
        freqs.append(f)
        ratios.append(complex(mean[0], mean[1]))
        covs.append(cov)
    return PiezoLag(tuple(freqs), tuple(ratios), tuple(covs))


@dataclass(frozen=True)
class DragCorrection:
    """Drag coefficient b [N s/m] at the working point, removed as ``k* - i omega b``.

    Parameters
    ----------
    coefficient : float
        b [N s/m], >= 0.
    coefficient_se : float
        Its standard error [N s/m], >= 0.
    source : str
        How it was obtained (free text, reported).

    Use :meth:`from_measurements` (b(h) measured above the sample) or
    :meth:`sphere` (this package's sphere-wall drag) to build one.
    """

    coefficient: float
    coefficient_se: float = 0.0
    source: str = "given"

    def __post_init__(self):
        object.__setattr__(self, "coefficient", _checks.non_negative("coefficient", self.coefficient, "N s/m"))
        object.__setattr__(self, "coefficient_se",
                           _checks.non_negative("coefficient_se", self.coefficient_se, "N s/m"))

    @classmethod
    def from_measurements(cls, heights, coefficients, coefficient_se=None, *, viscosity: float | None = None,
                          radius: float | None = None, height: float = 0.0) -> "DragCorrection":
        r"""Extrapolate measured b(h) to ``height`` [m] with ``b = 6 pi mu a^2/(h + h_eff)``.

        Parameters
        ----------
        heights : sequence of float
            Probe-sample distances h_j [m] of the drag measurements, >= 0.
        coefficients : sequence of float
            b(h_j) [N s/m], > 0.
        coefficient_se : sequence of float, optional
            Their standard errors; default equal weights (1/b is fitted with weights b^2/se^2).
        viscosity, radius : float, optional
            With both given (a spherical probe), a_eff = R is fixed and only h_eff is
            determined (the package's sphere-wall law); otherwise a_eff and h_eff both.
        height : float
            Where to evaluate b [m] (0: contact).
        """
        h = np.asarray(heights, dtype=float)
        b = np.asarray(coefficients, dtype=float)
        if h.shape != b.shape or h.ndim != 1:
            raise ValueError(f"heights and coefficients must be 1-D of equal length, got {h.shape} and {b.shape}")
        if not (np.all(np.isfinite(h)) and np.all(h >= 0)):
            raise ValueError("heights must be finite and >= 0 m")
        if not (np.all(np.isfinite(b)) and np.all(b > 0)):
            raise ValueError("coefficients must be finite and > 0 N s/m")
        se = np.ones_like(b) * float(np.median(b)) * 1e-2 if coefficient_se is None else \
            np.asarray(coefficient_se, dtype=float)
        if se.shape != b.shape or not np.all(se > 0):
            raise ValueError("coefficient_se must be > 0 and as long as coefficients")
        y = 1.0 / b
        sy = se / b ** 2
        w = 1.0 / sy ** 2
        if viscosity is not None and radius is not None:
            mu = _checks.positive("viscosity", viscosity, "Pa s")
            R = _checks.positive("radius", radius, "m")
            slope = 1.0 / (6.0 * math.pi * mu * R * R)
            icpt = float(np.sum(w * (y - slope * h)) / np.sum(w))
            var_icpt = 1.0 / float(np.sum(w))
            yv = icpt + slope * height
            var = var_icpt
            src = f"sphere-wall drag 6 pi mu R^2/(h + h_eff), h_eff = {icpt / slope:.4g} m from {h.size} heights"
        else:
            if h.size < 2 or np.ptp(h) == 0:
                raise ValueError("extrapolating b(h) needs measurements at 2 or more distinct heights "
                                 "(or pass viscosity and radius for a spherical probe)")
            X = np.column_stack([np.ones_like(h), h])
            cov = np.linalg.inv(X.T @ (w[:, None] * X))
            coef = cov @ X.T @ (w * y)
            if h.size > 2:
                chi2 = float(np.sum(w * (y - X @ coef) ** 2)) / (h.size - 2)
                cov = cov * max(chi2, 1.0) if coefficient_se is None else cov
            g = np.array([1.0, height])
            yv = float(g @ coef)
            var = float(g @ cov @ g)
            src = f"b(h) = 6 pi mu a^2/(h + h_eff) through {h.size} heights, extrapolated to h = {height:.3g} m"
        if not yv > 0:
            raise ValueError(f"the extrapolated 1/b at h = {height:.3g} m is {yv:.3g} s m/N <= 0: the drag measurements "
                             "do not follow b = 6 pi mu a^2/(h + h_eff)")
        return cls(1.0 / yv, math.sqrt(var) / yv ** 2, src)

    @classmethod
    def sphere(cls, viscosity: float, radius: float, gap: float) -> "DragCorrection":
        """Sphere-wall lubrication drag b = 6 pi mu R^2 / D at effective gap D [m] (the package's rigid drag law)."""
        from ..forcecurves.drag import rigid_drag

        mu = _checks.positive("viscosity", viscosity, "Pa s")
        R = _checks.positive("radius", radius, "m")
        D = _checks.positive("gap", gap, "m")
        b = -float(rigid_drag(np.array([D]), np.array([1.0]), mu, R)[0])
        return cls(b, 0.0, f"sphere-wall drag 6 pi mu R^2/D at D = {D:.4g} m (mu = {mu:.4g} Pa s, R = {R:.4g} m)")
