r"""Complex stiffness :math:`G^* = G' + iG''` from recorded drive and force signals.

This module turns a recording of the sphere's apex height above the wall
:math:`h(t)` [m] (the *drive*) and the measured force :math:`F(t)` [N]
(positive = repulsive) into the complex stiffness of the contact at the drive
frequency, with standard errors that are honest for white measurement noise.

Convention
----------
The drive and the force are written, at the drive angular frequency
:math:`\omega = 2\pi f`, as

.. math::

    h(t) = \bar h + \mathrm{Re}\left(\hat h\, e^{i\omega t}\right), \qquad
    F(t) = \bar F + \mathrm{Re}\left(\hat F\, e^{i\omega t}\right),

and the complex stiffness is :math:`G^* = -\hat F / \hat h` [N/m].  The phase
reference is the absolute time origin :math:`t = 0` of the ``time`` array; it
cancels in :math:`G^*`.  Check: for a rigid wall in a Newtonian liquid the
Reynolds force is :math:`F = -(6\pi\mu R^2/D)\,\dot h`, i.e.
:math:`\hat F = -i\omega (6\pi\mu R^2/D)\hat h`, so :math:`G' = 0` and
:math:`G'' = 6\pi\mu R^2\omega/D > 0`: a purely viscous (dissipative)
response has positive loss stiffness :math:`G''`, a purely elastic repulsive
one (force grows when the gap closes) has positive storage stiffness
:math:`G'`.

Estimators
----------
* :func:`fit_harmonics` -- linear least squares on a design matrix with a
  Legendre-polynomial drift (in a time variable scaled to [-1, 1]) and
  cos/sin columns at the fundamental and its harmonics.  Covariances are
  :math:`s^2 (X^T X)^{-1}` with :math:`s^2` the residual variance, i.e. they
  assume white noise of unknown variance.
* :func:`demodulate` -- lock-in style demodulation (reference multiplication
  and boxcar low-pass filtering over an integer number of cycles).
* :func:`estimate_frequency` -- FFT peak + parabolic interpolation, refined by
  nonlinear least squares.
* :func:`complex_modulus` -- :math:`G^*` with delta-method standard errors,
  optional start-up transient removal (:func:`detect_transient`).
* :func:`modulus_table` -- batch evaluation into a tidy :class:`pandas.DataFrame`.
* :func:`plot_modulus`, :func:`plot_ellipse` -- matplotlib figures.

All quantities are SI: seconds, hertz, metres, newtons, N/m.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.linalg
import scipy.optimize
from matplotlib.figure import Figure
from ..physics import _checks

__all__ = [
    "MIN_SAMPLES_PER_CYCLE",
    "DEFAULT_COLUMNS",
    "HarmonicFit",
    "FrequencyEstimate",
    "TransientAnalysis",
    "ComplexModulus",
    "fit_harmonics",
    "demodulate",
    "estimate_frequency",
    "detect_transient",
    "complex_modulus",
    "modulus_table",
    "plot_modulus",
    "plot_ellipse",
]

#: Minimum number of samples per drive cycle accepted by every estimator.
MIN_SAMPLES_PER_CYCLE = 8

#: Default column / attribute names of a recording.
DEFAULT_COLUMNS: Mapping[str, str] = {
    "time": "time",
    "apex_height": "apex_height",
    "force": "force",
}

_DEFAULT_THD_HARMONICS = 5
_AUTO_HARMONICS = 3
_CYCLE_EPS = 1e-9  # tolerance (in cycles) when counting whole cycles
_METHODS = ("least_squares", "lockin")


# --------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------
def _frozen_array(x: Any, dtype: Any = float) -> np.ndarray:
    arr = np.array(x, dtype=dtype, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class HarmonicFit:
    r"""Harmonic content of one signal at a known frequency.

    The signal is modelled as
    :math:`y(t) = P(\tau) + \sum_n \mathrm{Re}(A_n e^{i n\omega t})` with
    :math:`P` a Legendre series in the scaled time
    :math:`\tau = (2t - t_0 - t_1)/(t_1 - t_0) \in [-1, 1]`.

    Attributes
    ----------
    frequency : float
        Fundamental frequency used [Hz].
    harmonics : ndarray of complex, shape (n_harmonics,)
        Complex amplitudes :math:`A_1, A_2, \dots` [signal units]; index 0 is
        the fundamental.  Phases refer to :math:`t = 0`.
    harmonics_covariance : ndarray, shape (2 n_harmonics, 2 n_harmonics)
        Covariance of ``(Re A_1, Im A_1, Re A_2, Im A_2, ...)`` [signal units^2].
    drift_coefficients : ndarray, shape (drift_order + 1,)
        Legendre coefficients of the drift polynomial [signal units].
    time_span : tuple of float
        ``(t_0, t_1)`` [s] used to scale time for the drift polynomial.
    offset : float
        Mean level: the average of the drift polynomial over ``time_span``
        (the Legendre :math:`P_0` coefficient) [signal units].
    thd : float
        Total harmonic distortion
        :math:`\sqrt{\sum_{n\ge 2}|A_n|^2}/|A_1|` over harmonics
        ``2..thd_harmonics`` (dimensionless).  Noise biases it upwards by
        roughly :math:`\sqrt{(n_{THD}-1)\,2 s^2/N}/|A_1|`.  ``nan`` if no
        harmonic fits below the Nyquist frequency.
    thd_harmonics : int
        Highest harmonic included in ``thd``.  The THD is always computed
        from a fit including harmonics up to ``thd_harmonics`` even when the
        fundamental was estimated with fewer harmonics (an auxiliary fit).
    residual_rms : float
        Root-mean-square residual of the fit [signal units].
    dof : int
        Residual degrees of freedom (samples minus parameters).
    n_samples : int
        Number of samples fitted.
    cycles : float
        Number of drive cycles spanned by the samples fitted.
    method : str
        ``"least_squares"`` or ``"lockin"``.
    """

    frequency: float
    harmonics: np.ndarray
    harmonics_covariance: np.ndarray
    drift_coefficients: np.ndarray
    time_span: tuple[float, float]
    offset: float
    thd: float
    thd_harmonics: int
    residual_rms: float
    dof: int
    n_samples: int
    cycles: float
    method: str

    @property
    def n_harmonics(self) -> int:
        """Number of harmonics reported in :attr:`harmonics`."""
        return int(self.harmonics.size)

    @property
    def fundamental(self) -> complex:
        """Complex amplitude :math:`A_1` of the fundamental [signal units]."""
        return complex(self.harmonics[0])

    @property
    def fundamental_covariance(self) -> np.ndarray:
        """2x2 covariance of ``(Re A_1, Im A_1)`` [signal units^2]."""
        return np.array(self.harmonics_covariance[:2, :2])

    @property
    def amplitude(self) -> float:
        """Amplitude :math:`|A_1|` of the fundamental [signal units]."""
        return float(abs(self.harmonics[0]))

    @property
    def phase(self) -> float:
        """Phase :math:`\\arg A_1` of the fundamental [rad], relative to t = 0."""
        return float(np.angle(self.harmonics[0]))

    @property
    def amplitude_phase_covariance(self) -> np.ndarray:
        """2x2 delta-method covariance of ``(amplitude, phase)`` [units^2, rad^2]."""
        x, y = self.harmonics[0].real, self.harmonics[0].imag
        a = math.hypot(x, y)
        if a == 0.0:
            return np.full((2, 2), np.inf)
        jac = np.array([[x / a, y / a], [-y / a**2, x / a**2]])
        return jac @ self.fundamental_covariance @ jac.T

    @property
    def amplitude_err(self) -> float:
        """Standard error of :attr:`amplitude` [signal units]."""
        return float(np.sqrt(self.amplitude_phase_covariance[0, 0]))

    @property
    def phase_err(self) -> float:
        """Standard error of :attr:`phase` [rad]."""
        return float(np.sqrt(self.amplitude_phase_covariance[1, 1]))

    def evaluate(self, time: Any) -> np.ndarray:
        """Evaluate the fitted model (drift + reported harmonics) at ``time`` [s].

        Parameters
        ----------
        time : array_like
            Times [s].

        Returns
        -------
        ndarray
            Model values [signal units].
        """
        t = np.asarray(time, dtype=float)
        x = _design_matrix(t, self.frequency, self.n_harmonics,
                           self.drift_coefficients.size - 1, self.time_span)
        coef = np.concatenate([
            self.drift_coefficients,
            np.column_stack([self.harmonics.real, self.harmonics.imag]).ravel(),
        ])
        return x @ coef


@dataclass(frozen=True, eq=False)
class FrequencyEstimate:
    """Drive frequency estimated from a signal.

    Attributes
    ----------
    frequency : float
        Refined frequency [Hz].
    frequency_err : float
        Standard error from the linearised nonlinear least-squares fit [Hz].
    coarse_frequency : float
        FFT-peak estimate with parabolic interpolation, before refinement [Hz].
    method : str
        Description of the estimator.
    """

    frequency: float
    frequency_err: float
    coarse_frequency: float
    method: str


@dataclass(frozen=True, eq=False)
class TransientAnalysis:
    r"""Cycle-by-cycle complex stiffness and start-up transient detection.

    Attributes
    ----------
    cycle_start_times : ndarray, shape (K,)
        Start time of each whole cycle [s].
    moduli : ndarray of complex, shape (K,)
        :math:`G^*_k` of each whole cycle [N/m].
    moduli_err : ndarray, shape (K,)
        :math:`\sqrt{\mathrm{var}\,G'_k + \mathrm{var}\,G''_k}` [N/m].
    first_settled_cycle : int
        First cycle index :math:`k` such that every later cycle
        :math:`j \ge k` satisfies
        :math:`|G^*_j - \bar G_k| \le r_{tol}|\bar G_k| + n_\sigma\,\sigma_j`,
        with :math:`\bar G_k` the mean of :math:`G^*_j` over :math:`j \ge k`.
    reference : complex
        :math:`\bar G` over the settled cycles [N/m].
    rtol : float
        Relative tolerance used.
    noise_sigmas : float
        Noise allowance :math:`n_\sigma` used.
    """

    cycle_start_times: np.ndarray
    moduli: np.ndarray
    moduli_err: np.ndarray
    first_settled_cycle: int
    reference: complex
    rtol: float
    noise_sigmas: float

    @property
    def n_cycles(self) -> int:
        """Number of whole cycles analysed."""
        return int(self.moduli.size)


@dataclass(frozen=True, eq=False)
class ComplexModulus:
    r"""Complex stiffness :math:`G^* = -\hat F/\hat h` of one recording.

    Attributes
    ----------
    G : complex
        :math:`G^* = G' + iG''` [N/m].
    covariance : ndarray, shape (2, 2)
        Delta-method covariance of ``(G', G'')`` [(N/m)^2], treating the drive
        and force fits as independent and the frequency as exact.
    frequency : float
        Drive frequency used [Hz].
    frequency_err : float
        Standard error of an estimated frequency [Hz] (``nan`` if given).
    frequency_estimated : bool
        Whether the frequency was estimated from the drive.
    mean_gap : float
        Mean apex height :math:`\bar h` [m] (offset of the drive fit).
    mean_force : float
        Mean force :math:`\bar F` [N] (offset of the force fit).
    thd : float
        Total harmonic distortion of the force (dimensionless).
    drive_thd : float
        Total harmonic distortion of the drive (dimensionless).
    cycles_total : float
        Cycles spanned by the full record.
    cycles_used : float
        Cycles spanned by the samples used for :math:`G^*`.
    cycles_dropped : int
        Whole start-up cycles discarded as transient.
    first_settled_cycle : int or None
        Result of :func:`detect_transient` (``None`` if not evaluated, e.g.
        fewer than two whole cycles).
    method : str
        ``"least_squares"`` or ``"lockin"``.
    drive_fit, force_fit : HarmonicFit
        The underlying fits.
    """

    G: complex
    covariance: np.ndarray
    frequency: float
    frequency_err: float
    frequency_estimated: bool
    mean_gap: float
    mean_force: float
    thd: float
    drive_thd: float
    cycles_total: float
    cycles_used: float
    cycles_dropped: int
    first_settled_cycle: int | None
    method: str
    drive_fit: HarmonicFit
    force_fit: HarmonicFit

    @property
    def G_storage(self) -> float:
        """Storage stiffness :math:`G' = \\mathrm{Re}\\,G^*` [N/m]."""
        return float(self.G.real)

    @property
    def G_loss(self) -> float:
        """Loss stiffness :math:`G'' = \\mathrm{Im}\\,G^*` [N/m]."""
        return float(self.G.imag)

    @property
    def G_storage_err(self) -> float:
        """Standard error of :math:`G'` [N/m]."""
        return float(np.sqrt(self.covariance[0, 0]))

    @property
    def G_loss_err(self) -> float:
        """Standard error of :math:`G''` [N/m]."""
        return float(np.sqrt(self.covariance[1, 1]))

    @property
    def loss_tangent(self) -> float:
        """:math:`G''/G'` (dimensionless; ``inf`` if :math:`G' = 0`)."""
        return float(self.G_loss / self.G_storage) if self.G_storage != 0 else math.inf

    def __repr__(self) -> str:
        # the scalars a reader wants; the covariance and the two fits stay attributes
        return (f"ComplexModulus(G' = {self.G_storage:.5g} +- {self.G_storage_err:.2g} N/m, "
                f"G'' = {self.G_loss:.5g} +- {self.G_loss_err:.2g} N/m, frequency = {self.frequency:.6g} Hz, "
                f"mean_gap = {self.mean_gap:.4g} m, thd = {self.thd:.3g}, "
                f"cycles_used = {self.cycles_used:.3g} of {self.cycles_total:.3g}, method = {self.method!r})")

    def to_dict(self) -> dict[str, Any]:
        """Flat dictionary of scalars (one row of :func:`modulus_table`).

        Returns
        -------
        dict
            Keys ``mean_gap`` [m], ``mean_force`` [N], ``frequency`` [Hz],
            ``frequency_err`` [Hz], ``G_storage``, ``G_loss``,
            ``G_storage_err``, ``G_loss_err``, ``G_cov`` [N/m, (N/m)^2],
            ``drive_amplitude`` [m], ``force_amplitude`` [N], ``thd``,
            ``drive_thd``, ``cycles_total``, ``cycles_used``,
            ``cycles_dropped``, ``first_settled_cycle``, ``method``.
        """
        return {
            "mean_gap": self.mean_gap,
            "mean_force": self.mean_force,
            "frequency": self.frequency,
            "frequency_err": self.frequency_err,
            "G_storage": self.G_storage,
            "G_loss": self.G_loss,
            "G_storage_err": self.G_storage_err,
            "G_loss_err": self.G_loss_err,
            "G_cov": float(self.covariance[0, 1]),
            "drive_amplitude": self.drive_fit.amplitude,
            "force_amplitude": self.force_fit.amplitude,
            "thd": self.thd,
            "drive_thd": self.drive_thd,
            "cycles_total": self.cycles_total,
            "cycles_used": self.cycles_used,
            "cycles_dropped": self.cycles_dropped,
            "first_settled_cycle": self.first_settled_cycle,
            "method": self.method,
        }


# --------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------
def _as_signal(x: Any, name: str) -> np.ndarray:
    """Return a fresh 1-D float64 copy of ``x`` (never a view of the input)."""
    if x is None or isinstance(x, (str, bytes, Mapping)):
        raise TypeError(f"{name} must be a 1-D array of real numbers; got {type(x).__name__}")
    try:
        probe = np.asarray(x)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise TypeError(f"{name} must be a 1-D array of real numbers; got {type(x).__name__}") from exc
    if probe.dtype.kind == "c":
        raise TypeError(f"{name} must be real-valued; got complex dtype {probe.dtype}")
    if probe.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a 1-D array of real numbers; got dtype {probe.dtype}")
    arr = np.array(probe, dtype=float, copy=True)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional; got shape {arr.shape}")
    return arr


def _check_time(t: np.ndarray) -> None:
    if t.size < 2:
        raise ValueError(f"time must have at least 2 samples; got {t.size}")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"time must be finite; time[{i}] = {_checks.shown(t[i])}")
    dt = np.diff(t)
    if not (dt > 0).all():
        i = int(np.flatnonzero(~(dt > 0))[0])
        raise ValueError(
            "time must be strictly increasing; "
            f"time[{i}] = {_checks.shown(t[i])} >= time[{i + 1}] = {_checks.shown(t[i + 1])}"
        )


#: Signals must stay within these magnitudes so that their squares (variances,
#: covariances) are representable in double precision; rescale units otherwise.
SIGNAL_RANGE = (1e-150, 1e150)


def _check_signal(y: np.ndarray, name: str, n: int) -> None:
    if y.size != n:
        raise ValueError(f"{name} has length {y.size} but time has length {n}; they must match")
    bad = ~np.isfinite(y)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} must be finite (no NaN/inf); {name}[{i}] = {float(y[i])!r}")
    peak = float(np.max(np.abs(y))) if y.size else 0.0
    lo, hi = SIGNAL_RANGE
    if peak > hi or 0.0 < peak < lo:
        raise ValueError(f"{name} has largest magnitude {_checks.shown(peak)}; values must lie within {lo:g}..{hi:g} (or be "
                         "zero) so that variances stay representable in double precision; rescale the unit")


def _check_drift_order(d: int, n: int) -> int:
    if d >= n:
        raise ValueError(f"drift_order = {d} needs more than the {n} samples given (drift_order + 1 + "
                         "2 n_harmonics fit parameters); use a lower drift_order")
    return d


def _check_frequency(frequency: Any, name: str = "frequency") -> float:
    if isinstance(frequency, np.ndarray) and frequency.ndim == 0 and frequency.dtype.kind in "iuf":
        frequency = frequency[()]
    if isinstance(frequency, (bool, np.bool_)) or not isinstance(frequency, numbers.Real):
        raise TypeError(f"{name} must be a real number in Hz; got {_checks.shown(frequency)} ({type(frequency).__name__})")
    f = float(frequency)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"{name} must be finite and > 0 Hz; got {_checks.shown(frequency)}")
    return f


def _check_int(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer >= {minimum}; got {_checks.shown(value)}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {_checks.shown(value)}")
    return int(value)


def _check_nonneg_real(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number >= 0; got {_checks.shown(value)}")
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} must be a finite real number >= 0; got {_checks.shown(value)}")
    return v


def _median_dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t)))


def _record_cycles(t: np.ndarray, f: float) -> float:
    """Cycles spanned by samples ``t`` (each sample covers one median interval)."""
    return float((t[-1] - t[0] + _median_dt(t)) * f)


def _samples_per_cycle(t: np.ndarray, f: float) -> float:
    return 1.0 / (f * _median_dt(t))


def _check_sampling(t: np.ndarray, f: float) -> tuple[float, float]:
    """Validate samples per cycle and record length; return (spc, cycles)."""
    spc = _samples_per_cycle(t, f)
    if spc < MIN_SAMPLES_PER_CYCLE:
        raise ValueError(
            f"frequency = {_checks.shown(f)} Hz gives {spc:.3g} samples per cycle with the given time "
            f"sampling; at least {MIN_SAMPLES_PER_CYCLE} samples per cycle are required"
        )
    cycles = _record_cycles(t, f)
    if cycles < 1.0 - _CYCLE_EPS:
        raise ValueError(
            f"time spans only {cycles:.3g} cycles at frequency = {_checks.shown(f)} Hz; "
            "at least one full cycle is required"
        )
    return spc, cycles


def _max_harmonic(spc: float) -> int:
    """Highest harmonic strictly below the Nyquist frequency."""
    return max(1, int(math.ceil(spc / 2.0)) - 1)


def _resolve_harmonics(n_harmonics: Any, spc: float) -> int:
    n_max = _max_harmonic(spc)
    if n_harmonics is None:
        return min(_AUTO_HARMONICS, n_max)
    n = _check_int(n_harmonics, "n_harmonics", 1)
    if n > n_max:
        raise ValueError(
            f"n_harmonics = {n} exceeds the highest harmonic below the Nyquist frequency "
            f"({n_max} at {spc:.3g} samples per cycle)"
        )
    return n


# --------------------------------------------------------------------------
# Least-squares core
# --------------------------------------------------------------------------
def _scaled_time(t: np.ndarray, span: tuple[float, float]) -> np.ndarray:
    t0, t1 = span
    half = 0.5 * (t1 - t0)
    if half <= 0:
        return np.zeros_like(t)
    return (t - 0.5 * (t0 + t1)) / half


def _design_matrix(t: np.ndarray, f: float, n_harmonics: int, drift_order: int,
                   span: tuple[float, float]) -> np.ndarray:
    """Columns: Legendre P_0..P_d(tau), then (cos n w t, -sin n w t) for n = 1..N.

    With this column order the coefficients of harmonic ``n`` are
    ``(Re A_n, Im A_n)`` since ``Re(A e^{i n w t}) = Re A cos - Im A sin``.
    """
    tau = _scaled_time(t, span)
    poly = np.polynomial.legendre.legvander(tau, drift_order)
    phase = 2.0 * np.pi * f * t
    n = np.arange(1, n_harmonics + 1)
    arg = np.outer(phase, n)
    trig = np.empty((t.size, 2 * n_harmonics))
    trig[:, 0::2] = np.cos(arg)
    trig[:, 1::2] = -np.sin(arg)
    return np.hstack([poly, trig])


@dataclass(frozen=True, eq=False)
class _Lstsq:
    coef: np.ndarray
    cov: np.ndarray
    rss: float
    dof: int


def _solve(x: np.ndarray, y: np.ndarray) -> _Lstsq:
    n, p = x.shape
    if n <= p:
        raise ValueError(
            f"too few samples ({n}) for {p} fit parameters; reduce n_harmonics or drift_order "
            "or supply a longer record"
        )
    # Column equilibration, then QR: well conditioned for Legendre + trig columns.
    norms = np.sqrt(np.einsum("ij,ij->j", x, x))
    if not (norms > 0).all():
        raise ValueError("design matrix has an all-zero column; reduce n_harmonics")
    xs = x / norms
    q, r = np.linalg.qr(xs, mode="reduced")
    diag = np.abs(np.diag(r))
    if diag.min() <= 1e-10 * diag.max():
        raise ValueError(
            "design matrix is rank deficient (harmonic at the Nyquist frequency or too short "
            "a record for the drift order); reduce n_harmonics or drift_order"
        )
    qty = q.T @ y
    coef_s = scipy.linalg.solve_triangular(r, qty)
    resid = y - xs @ coef_s
    rss = float(resid @ resid)
    dof = n - p
    rinv = scipy.linalg.solve_triangular(r, np.eye(p))
    cov_s = (rinv @ rinv.T) * (rss / dof)
    coef = coef_s / norms
    cov = cov_s / np.outer(norms, norms)
    return _Lstsq(coef=coef, cov=cov, rss=rss, dof=dof)


def _thd(harmonics: np.ndarray) -> float:
    if harmonics.size < 2:
        return math.nan
    a1 = abs(harmonics[0])
    if a1 == 0:
        return math.inf
    return float(np.sqrt(np.sum(np.abs(harmonics[1:]) ** 2)) / a1)


def _fit_lstsq(t: np.ndarray, y: np.ndarray, f: float, n_harmonics: int, drift_order: int,
               n_thd: int) -> HarmonicFit:
    span = (float(t[0]), float(t[-1]))
    p0 = drift_order + 1
    sol = _solve(_design_matrix(t, f, n_harmonics, drift_order, span), y)
    harm = sol.coef[p0::2] + 1j * sol.coef[p0 + 1::2]
    if n_thd > n_harmonics:
        aux = _solve(_design_matrix(t, f, n_thd, drift_order, span), y)
        thd = _thd(aux.coef[p0::2] + 1j * aux.coef[p0 + 1::2])
    else:
        thd = _thd(harm[:n_thd])
    return HarmonicFit(
        frequency=f,
        harmonics=_frozen_array(harm, complex),
        harmonics_covariance=_frozen_array(sol.cov[p0:, p0:]),
        drift_coefficients=_frozen_array(sol.coef[:p0]),
        time_span=span,
        offset=float(sol.coef[0]),
        thd=thd,
        thd_harmonics=n_thd,
        residual_rms=math.sqrt(sol.rss / t.size),
        dof=sol.dof,
        n_samples=int(t.size),
        cycles=_record_cycles(t, f),
        method="least_squares",
    )


def _prepare_single(time: Any, signal: Any, frequency: Any, drift_order: Any,
                    signal_name: str) -> tuple[np.ndarray, np.ndarray, float, float, int]:
    t = _as_signal(time, "time")
    _check_time(t)
    y = _as_signal(signal, signal_name)
    _check_signal(y, signal_name, t.size)
    f = _check_frequency(frequency)
    spc, _ = _check_sampling(t, f)
    d = _check_drift_order(_check_int(drift_order, "drift_order", 0), t.size)
    return t, y, f, spc, d


def fit_harmonics(time: Any, signal: Any, frequency: float, *, n_harmonics: int | None = None,
                  drift_order: int = 1,
                  thd_harmonics: int = _DEFAULT_THD_HARMONICS) -> HarmonicFit:
    r"""Least-squares harmonic fit of one signal at a known frequency.

    Model: :math:`y(t) = \sum_{k=0}^{d} c_k P_k(\tau) +
    \sum_{n=1}^{N}\mathrm{Re}(A_n e^{i 2\pi n f t})`, with :math:`P_k` the
    Legendre polynomials and :math:`\tau\in[-1,1]` the scaled time (keeps the
    design matrix well conditioned for any time offset or drift order).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times [s]; finite and strictly increasing (need not be uniform).
    signal : array_like, shape (N,)
        Signal samples [any unit, e.g. m or N].
    frequency : float
        Fundamental frequency [Hz], > 0.
    n_harmonics : int, optional
        Number of harmonics (including the fundamental) in the model.  Default
        ``None`` means ``min(3, highest harmonic below Nyquist)``.  Fitting the
        harmonics that are present keeps the fundamental unbiased for a
        non-integer number of cycles and the residual white.
    drift_order : int, default 1
        Degree of the polynomial drift (0 = constant offset only).
    thd_harmonics : int, default 5
        Highest harmonic included in the THD (clipped below Nyquist).  If it
        exceeds ``n_harmonics`` an auxiliary fit with more harmonics is made
        *only* for the THD; the fundamental always comes from the main fit.
        If it is smaller, the THD uses harmonics ``2..thd_harmonics`` of the
        main fit.

    Returns
    -------
    HarmonicFit
        Complex amplitudes with covariance :math:`s^2 (X^TX)^{-1}`, where
        :math:`s^2 = \mathrm{RSS}/(N - p)`; these standard errors are honest
        for white noise (of unknown variance) and a correct model.

    Raises
    ------
    ValueError, TypeError
        On invalid input (see module documentation).
    """
    t, y, f, spc, d = _prepare_single(time, signal, frequency, drift_order, "signal")
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(_check_int(thd_harmonics, "thd_harmonics", 1), _max_harmonic(spc))
    return _fit_lstsq(t, y, f, n, d, n_thd)


# --------------------------------------------------------------------------
# Lock-in demodulation
# --------------------------------------------------------------------------
def _cycle_means(t: np.ndarray, y: np.ndarray, f: float, k_whole: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxcar means of ``y`` over exact cycles ``[t0 + k/f, t0 + (k+1)/f]``.

    Trapezoidal integration of the linear interpolant between cycle
    boundaries, so a non-integer number of samples per cycle does not leak
    the oscillation into the means (residual leakage ~ (2 pi / spc)^2 / spc).
    """
    cum = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (y[1:] + y[:-1]))])

    def integral(tau: np.ndarray) -> np.ndarray:  # int_{t0}^{tau} y dt, tau clipped to record
        tau = np.clip(tau, t[0], t[-1])
        j = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 1)
        return cum[j] + 0.5 * (tau - t[j]) * (y[j] + np.interp(tau, t, y))

    b = t[0] + np.arange(k_whole + 1) / f
    ib = integral(b)
    if b[-1] > t[-1]:
        # The last boundary lies up to one sample interval past the record:
        # close the gap with the trapezoid to the periodic extension
        # y(b) ~ y(b - 1/f).
        y_end = float(np.interp(b[-1] - 1.0 / f, t, y))
        ib[-1] = cum[-1] + 0.5 * (b[-1] - t[-1]) * (y[-1] + y_end)
    return np.diff(ib) * f, 0.5 * (b[1:] + b[:-1])


def _window_weights(t: np.ndarray, f: float, k_whole: int) -> np.ndarray:
    """Quadrature weights for the integral over exactly ``[t0, t0 + k_whole/f]``.

    Trapezoidal rule on the linear interpolant of the samples; the window end
    is generally between two samples (non-integer samples per cycle), and if it
    lies past the last sample (by less than one sample interval) the missing
    piece is closed with the periodic extension ``y(b) ~ y(b - 1/f)``.  This
    makes the boxcar filter integrate whole periods, so the harmonics do not
    leak into each other (residual leakage ~ (2 pi n / spc)^2 / spc per cycle
    end instead of ~1/N for a plain sample sum).
    """
    n = t.size
    b = t[0] + k_whole / f
    w = np.zeros(n)
    m = int(np.searchsorted(t, b, side="right") - 1)  # last sample <= b
    dt = np.diff(t[: m + 1])
    w[:m] += 0.5 * dt
    w[1:m + 1] += 0.5 * dt
    gap = b - t[m]
    if gap > 0:
        if m + 1 < n:
            lam = gap / (t[m + 1] - t[m])
            w[m] += 0.5 * gap * (2.0 - lam)
            w[m + 1] += 0.5 * gap * lam
        else:
            back = b - 1.0 / f
            j = int(np.clip(np.searchsorted(t, back, side="right") - 1, 0, n - 2))
            lam = float(np.clip((back - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0))
            w[m] += 0.5 * gap
            w[j] += 0.5 * gap * (1.0 - lam)
            w[j + 1] += 0.5 * gap * lam
    return w


def _fit_lockin(t: np.ndarray, y: np.ndarray, f: float, n_harmonics: int, drift_order: int,
                n_thd: int) -> HarmonicFit:
    k_whole = int(math.floor(_record_cycles(t, f) + _CYCLE_EPS))
    w_all = _window_weights(t, f, k_whole)
    sel = w_all > 0
    ts, ys, w = t[sel], y[sel], w_all[sel]
    span = (float(t[0]), float(t[0] + k_whole / f))
    # Drift: one-cycle boxcar averages reject the oscillation; fit a
    # polynomial through the cycle means at the cycle mid times and subtract.
    means, tmeans = _cycle_means(t, y, f, k_whole)
    d = min(drift_order, k_whole - 1)
    drift_coef = np.polynomial.legendre.legfit(_scaled_time(tmeans, span), means, d)
    drift = np.polynomial.legendre.legval(_scaled_time(ts, span), drift_coef)
    yd = ys - drift
    # Reference multiplication and boxcar averaging over the whole cycles.
    n_all = max(n_harmonics, n_thd)
    phase = 2.0 * np.pi * f * ts
    harm = np.empty(n_all, dtype=complex)
    model = np.zeros_like(ys)
    sandwich = np.empty((n_all, 2, 2))
    for n in range(1, n_all + 1):
        ref = np.vstack([np.cos(n * phase), -np.sin(n * phase)])  # (2, samples)
        # Mixer outputs int y*cos, int y*(-sin) and the 2x2 normalisation
        # (T/2 * identity for exact integration; corrects residual cross-talk).
        mix = ref @ (w * yd)
        gi = np.linalg.inv((ref * w) @ ref.T)
        a, b = gi @ mix
        harm[n - 1] = a + 1j * b
        sandwich[n - 1] = gi @ ((ref * w**2) @ ref.T) @ gi
        model += a * ref[0] + b * ref[1]
    resid = yd - model
    p = d + 1 + 2 * n_all
    dof = ys.size - p
    if dof < 1:
        raise ValueError(f"too few samples ({ys.size}) for lock-in demodulation with {p} parameters")
    s2 = float(resid @ resid) / dof
    nh = n_harmonics
    cov = scipy.linalg.block_diag(*(sandwich[:nh] * s2))
    return HarmonicFit(
        frequency=f,
        harmonics=_frozen_array(harm[:nh], complex),
        harmonics_covariance=_frozen_array(cov),
        drift_coefficients=_frozen_array(drift_coef),
        time_span=span,
        offset=float(drift_coef[0]),
        thd=_thd(harm[:n_thd]),
        thd_harmonics=n_thd,
        residual_rms=math.sqrt(float(resid @ resid) / ys.size),
        dof=dof,
        n_samples=int(ys.size),
        cycles=float(k_whole),
        method="lockin",
    )


def demodulate(time: Any, signal: Any, frequency: float, *, n_harmonics: int | None = None,
               drift_order: int = 1,
               thd_harmonics: int = _DEFAULT_THD_HARMONICS) -> HarmonicFit:
    r"""Lock-in style demodulation of one signal at a known frequency.

    The largest whole number of cycles from the first sample is used.  Drift
    is removed by fitting a polynomial of degree ``drift_order`` through the
    one-cycle boxcar averages (exact for drift up to quadratic).  The
    detrended signal is multiplied by the references :math:`\cos n\omega t`
    and :math:`-\sin n\omega t` and integrated (trapezoidal weights
    :math:`w_i`) over exactly the whole cycles, a boxcar low-pass filter with
    zeros at every harmonic: :math:`(\mathrm{Re}A_n, \mathrm{Im}A_n) =
    M^{-1}\sum_i w_i y_i r_i` with :math:`M = \sum_i w_i r_i r_i^T \approx
    (T/2) I` (the exact :math:`M` removes the residual cos/sin cross-talk).
    The covariance is :math:`s^2 M^{-1}(\sum_i w_i^2 r_i r_i^T)M^{-1}` with
    :math:`s^2` the residual variance (white noise).  A trailing partial
    cycle is not used.  Accuracy for noise-free data: exact to rounding for an
    integer number of samples per cycle; otherwise limited by the
    quadrature (relative errors ~1e-8 for the fundamental, ~1e-3 for weak
    harmonics next to a strong fundamental at ~60 samples per cycle) and by
    non-uniform sampling.  Prefer :func:`fit_harmonics` for accuracy.

    Parameters
    ----------
    time, signal, frequency, n_harmonics, drift_order, thd_harmonics
        As in :func:`fit_harmonics`.

    Returns
    -------
    HarmonicFit
        With ``method == "lockin"``.
    """
    t, y, f, spc, d = _prepare_single(time, signal, frequency, drift_order, "signal")
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(_check_int(thd_harmonics, "thd_harmonics", 1), _max_harmonic(spc))
    return _fit_lockin(t, y, f, n, d, n_thd)


# --------------------------------------------------------------------------
# Frequency estimation
# --------------------------------------------------------------------------
def _coarse_frequency(t: np.ndarray, y: np.ndarray) -> float:
    n = t.size
    tg = np.linspace(t[0], t[-1], n)
    yg = np.interp(tg, t, y)
    yg = yg - np.polyval(np.polyfit(tg - tg.mean(), yg, 1), tg - tg.mean())
    dt = (t[-1] - t[0]) / (n - 1)
    nfft = 1 << int(math.ceil(math.log2(8 * n)))
    spec = np.abs(np.fft.rfft(yg * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    duration = n * dt
    valid = freqs > 0.75 / duration
    valid[-1] = False
    if not valid.any() or not (spec[valid] > 0).any():
        raise ValueError("drive has no oscillation from which a frequency can be estimated")
    k = int(np.flatnonzero(valid)[np.argmax(spec[valid])])
    f_peak = freqs[k]
    if 0 < k < spec.size - 1 and min(spec[k - 1], spec[k], spec[k + 1]) > 0:
        la, lb, lc = np.log(spec[k - 1:k + 2])
        den = la - 2 * lb + lc
        if den < 0:
            f_peak = freqs[k] + 0.5 * (la - lc) / den * (freqs[1] - freqs[0])
    return float(f_peak)


def _rss_at(t: np.ndarray, y: np.ndarray, f: float, drift_order: int) -> float:
    x = _design_matrix(t, f, 1, drift_order, (t[0], t[-1]))
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    r = y - x @ coef
    return float(r @ r)


def estimate_frequency(time: Any, signal: Any, *, drift_order: int = 1) -> FrequencyEstimate:
    r"""Estimate the fundamental frequency of a (drive) signal.

    1. Coarse: Hann-windowed, 8x zero-padded FFT of the linearly detrended
       signal (interpolated onto a uniform grid if needed), peak refined by
       parabolic interpolation of the log magnitude.
    2. Bounded Brent minimisation of the residual sum of squares of a
       one-harmonic + polynomial-drift fit over :math:`\pm 1/(2T)` around the
       coarse value (:math:`T` = record duration).
    3. Gauss--Newton polishing with the analytic frequency derivative.

    Accuracy: the estimator is the nonlinear least-squares (maximum
    likelihood for white noise) estimate; for noise-free data it is exact to
    rounding (relative error ~1e-12 on a 20-cycle record), and with noise it
    attains the Cramér--Rao bound
    :math:`\sigma_f \approx \sqrt{6}/(\pi\,\mathrm{SNR}\sqrt{N}\,T)`
    (SNR = amplitude / noise std per sample, :math:`N` samples).  The
    linearised standard error is returned as ``frequency_err``.  Requires a
    record of at least about two cycles for a reliable coarse estimate.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times [s].
    signal : array_like, shape (N,)
        Signal samples (usually the apex height [m]).
    drift_order : int, default 1
        Polynomial drift degree in the refinement fit.

    Returns
    -------
    FrequencyEstimate
    """
    t = _as_signal(time, "time")
    _check_time(t)
    y = _as_signal(signal, "signal")
    _check_signal(y, "signal", t.size)
    d = _check_drift_order(_check_int(drift_order, "drift_order", 0), t.size)
    return _estimate_frequency(t, y, d, "signal")


def _estimate_frequency(t: np.ndarray, y: np.ndarray, d: int, name: str) -> FrequencyEstimate:
    if t.size < 2 * MIN_SAMPLES_PER_CYCLE:
        raise ValueError(f"{name}: too few samples ({t.size}) to estimate a frequency")
    if np.ptp(y) == 0:
        raise ValueError(f"{name} has zero amplitude (constant signal); cannot estimate a frequency")
    f_c = _coarse_frequency(t, y)
    duration = t[-1] - t[0] + _median_dt(t)
    lo = max(f_c - 0.5 / duration, 0.25 * f_c)
    hi = f_c + 0.5 / duration
    opt = scipy.optimize.minimize_scalar(lambda f: _rss_at(t, y, f, d), bounds=(lo, hi),
                                         method="bounded",
                                         options={"xatol": 1e-3 / duration})
    f = float(opt.x)
    # Gauss-Newton polishing; time measured from the record centre.
    tm = 0.5 * (t[0] + t[-1])
    half = 0.5 * (t[-1] - t[0])
    u = t - tm
    span = (float(t[0]), float(t[-1]))
    err = math.nan
    for _ in range(20):
        w = 2 * np.pi * f
        x = _design_matrix(u, f, 1, 0, span)[:, 1:]  # cos(w u), -sin(w u)
        poly = np.polynomial.legendre.legvander(_scaled_time(t, span), d)
        base = np.hstack([poly, x])
        coef, *_ = np.linalg.lstsq(base, y, rcond=None)
        a, b = coef[d + 1], coef[d + 2]
        deriv = -(u / half) * (a * np.sin(w * u) + b * np.cos(w * u))
        sol = _solve(np.hstack([base, deriv[:, None]]), y)
        dw = sol.coef[-1] / half
        err = math.sqrt(sol.cov[-1, -1]) / half / (2 * np.pi)
        f_new = f + dw / (2 * np.pi)
        if not (lo <= f_new <= hi):
            break
        step = abs(f_new - f)
        f = f_new
        if step <= 1e-15 * f:
            break
    return FrequencyEstimate(frequency=float(f), frequency_err=float(err), coarse_frequency=float(f_c),
                             method="fft-peak + parabolic interpolation + nonlinear least squares")


# --------------------------------------------------------------------------
# Modulus and transient
# --------------------------------------------------------------------------
def _modulus_from_fits(h: HarmonicFit, F: HarmonicFit) -> tuple[complex, np.ndarray]:
    r"""Delta method for :math:`G = -F/h`, fits treated as independent."""
    hh, ff = h.fundamental, F.fundamental
    g = -ff / hh

    def real_jac(c: complex) -> np.ndarray:
        # Holomorphic map: d(Re, Im)/d(Re z, Im z) = [[Re c, -Im c], [Im c, Re c]].
        return np.array([[c.real, -c.imag], [c.imag, c.real]])

    jf = real_jac(-1.0 / hh)
    jh = real_jac(ff / hh**2)
    cov = jf @ F.fundamental_covariance @ jf.T + jh @ h.fundamental_covariance @ jh.T
    return g, 0.5 * (cov + cov.T)


def _check_drive_amplitude(h: HarmonicFit, drive: np.ndarray) -> None:
    scale = float(np.max(np.abs(drive)))
    if h.amplitude == 0.0 or np.ptp(drive) == 0:
        raise ValueError(
            f"drive (apex_height) has zero oscillation amplitude at the drive frequency "
            f"(|h^| = {_checks.shown(h.amplitude)} m); a non-zero drive amplitude is required"
        )
    if h.amplitude <= 1e-12 * scale:
        # not zero: too small against the offset it rides on for double precision to resolve
        raise ValueError(
            f"drive (apex_height) oscillation amplitude |h^| = {float(h.amplitude):.3g} m is only "
            f"{float(h.amplitude) / scale:.2g} of its offset (max |apex_height| = {scale:.3g} m); below 1e-12 of "
            "it double precision resolves too few levels of the oscillation. Pass the drive relative to a nearby "
            "reference (e.g. apex_height - its mean)"
        )


def _cycle_moduli(t: np.ndarray, h: np.ndarray, F: np.ndarray, f: float,
                  drift_order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-cycle least-squares fits (vectorised over cycles).

    Each whole cycle is fitted with ``[P_0, P_1(tau_k)] + [cos, -sin]`` (or
    without ``P_1`` if ``drift_order == 0``), ``tau_k`` the time scaled to
    the cycle; returns cycle start times, ``G_k`` and
    ``sqrt(var G'_k + var G''_k)``.
    """
    cyc = (t - t[0]) * f
    k_whole = int(math.floor(_record_cycles(t, f) + _CYCLE_EPS))
    idx = np.floor(cyc + _CYCLE_EPS).astype(int)
    keep = idx < k_whole
    idx, t, h, F, cyc = idx[keep], t[keep], h[keep], F[keep], cyc[keep]
    starts = t[0] + np.arange(k_whole) / f
    bounds = np.searchsorted(idx, np.arange(k_whole + 1), side="left")
    counts = np.diff(bounds)
    d = min(drift_order, 1)
    p = d + 3
    if counts.min() < 2 * p:
        k = int(np.argmin(counts))
        raise ValueError(
            f"time: cycle {k} (starting at {_checks.shown(starts[k])} s) has only {counts[k]} samples; "
            "gaps in time leave too few samples for a cycle-by-cycle fit"
        )
    phase = 2.0 * np.pi * f * t
    cols = [np.ones_like(t)]
    if d:
        cols.append(2.0 * (cyc - idx) - 1.0)
    cols += [np.cos(phase), -np.sin(phase)]
    x = np.column_stack(cols)  # (n, p)
    gram = np.add.reduceat(x[:, :, None] * x[:, None, :], bounds[:-1], axis=0)  # (K, p, p)
    y = np.column_stack([h, F])  # (n, 2)
    xty = np.add.reduceat(x[:, :, None] * y[:, None, :], bounds[:-1], axis=0)  # (K, p, 2)
    coef = np.linalg.solve(gram, xty)  # (K, p, 2)
    resid = y - np.einsum("ip,ipj->ij", x, coef[idx])
    s2 = np.add.reduceat(resid**2, bounds[:-1], axis=0) / (counts - p)[:, None]  # (K, 2)
    ginv = np.linalg.inv(gram)
    tr = ginv[:, p - 2, p - 2] + ginv[:, p - 1, p - 1]  # trace of the cos/sin block
    hh = coef[:, p - 2, 0] + 1j * coef[:, p - 1, 0]
    ff = coef[:, p - 2, 1] + 1j * coef[:, p - 1, 1]
    if np.any(hh == 0):
        k = int(np.flatnonzero(hh == 0)[0])
        raise ValueError(f"drive (apex_height) has zero oscillation amplitude in cycle {k}")
    g = -ff / hh
    # |dG/dF|^2 tr(cov F) + |dG/dh|^2 tr(cov h): the real Jacobian of a
    # holomorphic map is |c| times a rotation.
    var = (s2[:, 1] + s2[:, 0] * np.abs(g) ** 2) * tr / np.abs(hh) ** 2
    return starts, g, np.sqrt(var)


def _first_settled(g: np.ndarray, err: np.ndarray, rtol: float, nsig: float) -> tuple[int, complex]:
    k_tot = g.size
    tail_sum = np.cumsum(g[::-1])[::-1]
    for k in range(k_tot):
        ref = tail_sum[k] / (k_tot - k)
        dev = np.abs(g[k:] - ref)
        if (dev <= rtol * abs(ref) + nsig * err[k:]).all():
            return k, complex(ref)
    return k_tot - 1, complex(g[-1])  # pragma: no cover - last cycle always passes


def _transient(t, h, F, f, drift_order, rtol, nsig) -> TransientAnalysis:
    starts, g, err = _cycle_moduli(t, h, F, f, drift_order)
    k, ref = _first_settled(g, err, rtol, nsig)
    return TransientAnalysis(
        cycle_start_times=_frozen_array(starts), moduli=_frozen_array(g, complex),
        moduli_err=_frozen_array(err), first_settled_cycle=k, reference=ref,
        rtol=rtol, noise_sigmas=nsig,
    )


def _get_recording(time: Any, drive: Any, force: Any,
                   columns: Mapping[str, str] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Accept arrays, a DataFrame or an object with time/apex_height/force."""
    names = dict(DEFAULT_COLUMNS)
    if columns is not None:
        if not isinstance(columns, Mapping):
            raise TypeError(f"columns must be a mapping like {dict(DEFAULT_COLUMNS)}; got {_checks.shown(columns)}")
        unknown = set(columns) - set(DEFAULT_COLUMNS)
        if unknown:
            raise ValueError(f"columns has unknown keys {sorted(unknown)}; allowed: {sorted(DEFAULT_COLUMNS)}")
        names.update(columns)
    if drive is None and force is None:
        rec = time
        if isinstance(rec, pd.DataFrame):
            missing = [c for c in names.values() if c not in rec.columns]
            if missing:
                raise ValueError(
                    f"recording DataFrame lacks columns {missing}; has {list(rec.columns)} "
                    "(set columns= to map time/apex_height/force)"
                )
            raw = [rec[names[k]].to_numpy() for k in ("time", "apex_height", "force")]
        elif isinstance(rec, tuple) and len(rec) == 3:
            raw = list(rec)
        elif all(hasattr(rec, names[k]) for k in ("time", "apex_height", "force")):
            raw = [getattr(rec, names[k]) for k in ("time", "apex_height", "force")]
        else:
            raise TypeError(
                "recording must be a DataFrame with columns "
                f"{list(names.values())}, an object with attributes {list(names.values())}, "
                f"a (time, drive, force) tuple, or time/drive/force arrays; got {type(rec).__name__}"
            )
    else:
        if drive is None or force is None:
            raise TypeError("pass both drive and force arrays (or a single recording as time)")
        raw = [time, drive, force]
    t = _as_signal(raw[0], "time")
    _check_time(t)
    h = _as_signal(raw[1], "drive")
    _check_signal(h, "drive", t.size)
    F = _as_signal(raw[2], "force")
    _check_signal(F, "force", t.size)
    return t, h, F


def _resolve_frequency(t, h, frequency, drift_order) -> tuple[float, float, bool]:
    if frequency is None:
        est = _estimate_frequency(t, h, drift_order, "drive")
        return est.frequency, est.frequency_err, True
    return _check_frequency(frequency), math.nan, False


def detect_transient(time: Any, drive: Any = None, force: Any = None,
                     frequency: float | None = None, *, drift_order: int = 1,
                     rtol: float = 1e-2, noise_sigmas: float = 3.0,
                     columns: Mapping[str, str] | None = None) -> TransientAnalysis:
    r"""Cycle-by-cycle :math:`G^*` and the first settled cycle.

    Each whole cycle :math:`k` (from ``time[0] + k/f`` to
    ``time[0] + (k+1)/f``) is fitted separately (fundamental plus a constant,
    or linear drift if ``drift_order >= 1``), giving :math:`G^*_k` and
    :math:`\sigma_k = \sqrt{\mathrm{var}G'_k + \mathrm{var}G''_k}`.  The first
    settled cycle is the smallest :math:`k` such that for all :math:`j\ge k`

    .. math:: |G^*_j - \bar G_k| \le r_{tol}\,|\bar G_k| + n_\sigma \sigma_j,

    where :math:`\bar G_k` is the mean of :math:`G^*_j` over :math:`j \ge k`.
    The noise allowance :math:`n_\sigma\sigma_j` stops measurement noise from
    being mistaken for a transient (set ``noise_sigmas=0`` for a purely
    relative criterion on noise-free data).

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus`.
    frequency : float, optional
        Drive frequency [Hz]; estimated from the drive if omitted.
    drift_order : int, default 1
        Per-cycle fits use ``min(drift_order, 1)``.
    rtol : float, default 1e-2
        Relative tolerance.
    noise_sigmas : float, default 3
        Noise allowance in standard errors.
    columns : mapping, optional
        Column/attribute names, see :func:`complex_modulus`.

    Returns
    -------
    TransientAnalysis
    """
    t, h, F = _get_recording(time, drive, force, columns)
    d = _check_drift_order(_check_int(drift_order, "drift_order", 0), t.size)
    rtol = _check_nonneg_real(rtol, "rtol")
    nsig = _check_nonneg_real(noise_sigmas, "noise_sigmas")
    f, _, _ = _resolve_frequency(t, h, frequency, d)
    _check_sampling(t, f)
    return _transient(t, h, F, f, d, rtol, nsig)


def complex_modulus(time: Any, drive: Any = None, force: Any = None,
                    frequency: float | None = None, *, method: str = "least_squares",
                    n_harmonics: int | None = None, drift_order: int = 1,
                    thd_harmonics: int = _DEFAULT_THD_HARMONICS,
                    discard_transient: bool = False, rtol: float = 1e-2,
                    noise_sigmas: float = 3.0,
                    columns: Mapping[str, str] | None = None) -> ComplexModulus:
    r"""Complex stiffness :math:`G^* = -\hat F/\hat h` of a recording.

    Convention: :math:`h(t) = \bar h + \mathrm{Re}(\hat h e^{i\omega t})`,
    :math:`F(t) = \bar F + \mathrm{Re}(\hat F e^{i\omega t})`; :math:`G'' > 0`
    for a dissipative (viscous) response.

    Parameters
    ----------
    time : array_like, DataFrame or recording object
        Sample times [s].  Alternatively (with ``drive`` and ``force``
        omitted) a :class:`pandas.DataFrame` with columns ``time`` [s],
        ``apex_height`` [m] and ``force`` [N], any object with attributes of
        those names (e.g. a simulation ``Result``), or a
        ``(time, drive, force)`` tuple.  Inputs are copied, never modified.
    drive : array_like, optional
        Apex height above the wall :math:`h(t)` [m].
    force : array_like, optional
        Force on the sphere :math:`F(t)` [N], positive = repulsive.
    frequency : float, optional
        Drive frequency [Hz]; if omitted it is estimated from the drive with
        :func:`estimate_frequency`.  Standard errors are conditional on it.
    method : {"least_squares", "lockin"}
        Estimator of the complex amplitudes (:func:`fit_harmonics` or
        :func:`demodulate`).
    n_harmonics : int, optional
        Harmonics in the model (default ``min(3, Nyquist limit)``).
    drift_order : int, default 1
        Polynomial drift degree.
    thd_harmonics : int, default 5
        Highest harmonic in the THD.
    discard_transient : bool, default False
        If True, drop the whole cycles before ``first_settled_cycle`` (see
        :func:`detect_transient`) and use the rest of the record.
    rtol, noise_sigmas : float
        Settling criterion, see :func:`detect_transient`.
    columns : mapping, optional
        Column/attribute names, e.g. ``{"time": "t", "apex_height": "h",
        "force": "F"}``; keys default to :data:`DEFAULT_COLUMNS`.

    Returns
    -------
    ComplexModulus
        :math:`G^*` with delta-method standard errors (force and drive fits
        treated as independent, first order in the noise), the force THD,
        cycles used/dropped and the frequency used.  The transient analysis
        is evaluated whenever the record has at least two whole cycles.

    Raises
    ------
    ValueError
        Mismatched lengths, non-finite or non-increasing time, NaN/inf in a
        signal, fewer than 8 samples per cycle, less than one full cycle,
        non-positive frequency, zero drive amplitude, unknown ``method``.
    TypeError
        Non-numeric inputs or unsupported recording types.
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}; got {_checks.shown(method)}")
    if not isinstance(discard_transient, (bool, np.bool_)):
        raise TypeError(f"discard_transient must be a bool; got {_checks.shown(discard_transient)}")
    t, h, F = _get_recording(time, drive, force, columns)
    d = _check_drift_order(_check_int(drift_order, "drift_order", 0), t.size)
    n_thd_req = _check_int(thd_harmonics, "thd_harmonics", 1)
    rtol = _check_nonneg_real(rtol, "rtol")
    nsig = _check_nonneg_real(noise_sigmas, "noise_sigmas")
    if np.ptp(h) == 0:
        raise ValueError("drive (apex_height) has zero amplitude (constant signal); "
                         "a non-zero drive amplitude is required")
    f, f_err, f_est = _resolve_frequency(t, h, frequency, d)
    spc, cycles_total = _check_sampling(t, f)
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(n_thd_req, _max_harmonic(spc))

    first_settled: int | None = None
    if math.floor(cycles_total + _CYCLE_EPS) >= 2:
        first_settled = _transient(t, h, F, f, d, rtol, nsig).first_settled_cycle
    dropped = 0
    if discard_transient and first_settled:
        dropped = first_settled
        keep = (t - t[0]) * f >= dropped - _CYCLE_EPS
        t, h, F = t[keep], h[keep], F[keep]

    fitter = _fit_lstsq if method == "least_squares" else _fit_lockin
    fh = fitter(t, h, f, n, d, n_thd)
    _check_drive_amplitude(fh, h)
    fF = fitter(t, F, f, n, d, n_thd)
    g, cov = _modulus_from_fits(fh, fF)
    return ComplexModulus(
        G=complex(g), covariance=_frozen_array(cov), frequency=f, frequency_err=f_err,
        frequency_estimated=f_est, mean_gap=fh.offset, mean_force=fF.offset, thd=fF.thd,
        drive_thd=fh.thd, cycles_total=cycles_total, cycles_used=fF.cycles,
        cycles_dropped=dropped, first_settled_cycle=first_settled, method=method,
        drive_fit=fh, force_fit=fF,
    )


def modulus_table(recordings: Iterable[Any] | Mapping[Any, Any], *, key_name: str = "label",
                  **kwargs: Any) -> pd.DataFrame:
    """Complex stiffness of many recordings as a tidy DataFrame.

    Parameters
    ----------
    recordings : mapping or iterable
        Recordings accepted by :func:`complex_modulus` as a single argument
        (DataFrame, object with ``time``/``apex_height``/``force``, or a
        ``(time, drive, force)`` tuple).  For a mapping, the keys are stored
        in column ``key_name``; for an iterable, the position is.
    key_name : str, default "label"
        Name of the key column.
    **kwargs
        Passed to :func:`complex_modulus` (``frequency``, ``method``, ...).

    Returns
    -------
    pandas.DataFrame
        One row per recording with ``key_name`` and the columns of
        :meth:`ComplexModulus.to_dict` (``mean_gap`` [m], ``frequency`` [Hz],
        ``G_storage``, ``G_loss``, ``G_storage_err``, ``G_loss_err`` [N/m],
        ``thd``, ``cycles_used``, ``first_settled_cycle`` (nullable integer),
        ...), in input order.
    """
    if isinstance(recordings, (str, bytes, pd.DataFrame)) or not isinstance(recordings, Iterable):
        raise TypeError(
            "recordings must be a mapping or an iterable of recordings; "
            f"got {type(recordings).__name__}"
        )
    if not isinstance(key_name, str):
        raise TypeError(f"key_name must be a str; got {_checks.shown(key_name)}")
    if key_name in _ROW_COLUMNS:
        raise ValueError(f"key_name = {_checks.shown(key_name)} would overwrite a result column; choose a name not in "
                         f"{list(_ROW_COLUMNS)}")
    items = recordings.items() if isinstance(recordings, Mapping) else enumerate(recordings)
    rows = []
    for key, rec in items:
        try:
            res = complex_modulus(rec, **kwargs)
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"recording {_checks.shown(key)}: {exc}") from exc
        rows.append({key_name: key, **res.to_dict()})
    columns = [key_name] + list(_ROW_COLUMNS)
    table = pd.DataFrame(rows, columns=columns)
    table["first_settled_cycle"] = table["first_settled_cycle"].astype("Int64")
    table["cycles_dropped"] = table["cycles_dropped"].astype("int64")
    return table


_ROW_COLUMNS = (
    "mean_gap", "mean_force", "frequency", "frequency_err", "G_storage", "G_loss",
    "G_storage_err", "G_loss_err", "G_cov", "drive_amplitude", "force_amplitude", "thd",
    "drive_thd", "cycles_total", "cycles_used", "cycles_dropped", "first_settled_cycle",
    "method",
)


# --------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------
def _new_axes(ax: Any) -> tuple[Figure, Any]:
    if ax is None:
        fig = Figure(figsize=(5.0, 4.0), layout="constrained")
        return fig, fig.add_subplot()
    from matplotlib.axes import Axes

    if not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None; got {type(ax).__name__}")
    return ax.figure, ax


def plot_modulus(table: pd.DataFrame, *, ax: Any = None, x: str = "mean_gap") -> Figure:
    """Plot :math:`G'` and :math:`G''` against the mean gap on log-log axes.

    Negative :math:`G'` values are plotted as :math:`|G'|` with open markers,
    and the legend says so.  Lower error bars are clipped at 99.9 % of the
    value so they stay on the log axis.  Uses :class:`matplotlib.figure.Figure`
    directly (no pyplot state, safe with the Agg backend); never shows.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`modulus_table` (columns ``x``, ``G_storage``,
        ``G_loss``, ``G_storage_err``, ``G_loss_err``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; a new Figure is created if omitted.
    x : str, default "mean_gap"
        Column for the abscissa [m].

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"table must be a pandas DataFrame from modulus_table; got {type(table).__name__}")
    need = [x, "G_storage", "G_loss", "G_storage_err", "G_loss_err"]
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks columns {missing}; needs {need}")
    nonnumeric = [c for c in need if not pd.api.types.is_numeric_dtype(table[c])]
    if nonnumeric:
        raise TypeError(f"table columns {nonnumeric} must be numeric; got dtypes "
                        f"{[str(table[c].dtype) for c in nonnumeric]}")
    fig, ax = _new_axes(ax)
    xv = table[x].to_numpy(dtype=float)
    any_negative = bool((table["G_storage"].to_numpy(dtype=float) < 0).any())
    for col, label, color in (("G_storage", "G'", "C0"), ("G_loss", "G''", "C1")):
        val = table[col].to_numpy(dtype=float)
        err = table[col + "_err"].to_numpy(dtype=float)
        mag = np.abs(val)
        ok = (mag > 0) & np.isfinite(mag) & (xv > 0)
        lower = np.minimum(err, 0.999 * mag)
        neg = ok & (val < 0)
        pos = ok & ~(val < 0)
        if col == "G_storage" and any_negative:
            label = "|G'| (open: G' < 0)"
        if pos.any():
            ax.errorbar(xv[pos], mag[pos], yerr=[lower[pos], err[pos]], fmt="o", color=color,
                        label=label, capsize=2)
        if neg.any():
            ax.errorbar(xv[neg], mag[neg], yerr=[lower[neg], err[neg]], fmt="o", color=color,
                        mfc="none", label=None if pos.any() else label, capsize=2)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("mean gap $\\bar h$ [m]")
    ax.set_ylabel("stiffness [N/m]")
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    return fig


def plot_ellipse(time: Any, drive: Any = None, force: Any = None, *,
                 frequency: float | None = None, show_fit: bool = True, ax: Any = None,
                 columns: Mapping[str, str] | None = None, **fit_kwargs: Any) -> Figure:
    """Force against gap (phase plot / Lissajous ellipse).

    Parameters
    ----------
    time, drive, force : array_like or recording
        As in :func:`complex_modulus`.
    frequency : float, optional
        Drive frequency [Hz] for the fitted ellipse (estimated if omitted).
    show_fit : bool, default True
        Overlay the fundamental-only ellipse
        :math:`(\\bar h + \\mathrm{Re}\\,\\hat h e^{i\\phi},
        \\bar F + \\mathrm{Re}\\,\\hat F e^{i\\phi})`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.
    columns : mapping, optional
        Column/attribute names.
    **fit_kwargs
        Passed to :func:`complex_modulus` for the overlay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, h, F = _get_recording(time, drive, force, columns)
    if not isinstance(show_fit, (bool, np.bool_)):
        raise TypeError(f"show_fit must be a bool; got {_checks.shown(show_fit)}")
    fig, ax = _new_axes(ax)
    ax.plot(h, F, ".", ms=2, color="0.4", label="data")
    if show_fit:
        res = complex_modulus(t, h, F, frequency, **fit_kwargs)
        phi = np.linspace(0, 2 * np.pi, 361)
        e = np.exp(1j * phi)
        ax.plot(res.mean_gap + (res.drive_fit.fundamental * e).real,
                res.mean_force + (res.force_fit.fundamental * e).real, "-", color="C3",
                label=f"fundamental: G' = {res.G_storage:.3g}, G'' = {res.G_loss:.3g} N/m")
        ax.legend(fontsize="small")
    ax.set_xlabel("apex height $h$ [m]")
    ax.set_ylabel("force $F$ [N] (repulsive > 0)")
    return fig
