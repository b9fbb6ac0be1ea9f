"""Result types of the modulus analysis (frozen dataclasses, SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._core.deprecation import deprecated_name
from ._basis import design_matrix

_AUTO_HARMONICS = 3
_CYCLE_EPS = 1e-9  # tolerance (in cycles) when counting whole cycles
_METHODS = ("least_squares", "lockin")


def _deprecated(old: str, new: str) -> None:
    deprecated_name(old, new, stacklevel=4)  # the line that read the old name, past this and the property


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
    drift_order : int
        Degree of the drift polynomial used (chosen from the data unless given).
    white_covariance : ndarray, shape (2 n_harmonics, 2 n_harmonics)
        The white-noise covariance :math:`s^2 (X^TX)^{-1}` (equal to
        ``harmonics_covariance`` when ``se_method == "white"``).
    se_method : str
        How ``harmonics_covariance`` was obtained: ``"white"`` (residual
        variance; chosen when the residual spectrum near the fundamental is
        flat), ``"local_psd"`` (noise level from the residual spectrum at
        :math:`f \pm k/T`, :math:`k = 2..k_{max}`; used when the flatness test
        fails) or ``"white_untested"`` (record too short to test).
    noise_ratio : float
        Residual power spectral density near the fundamental over the mean
        residual power (1 for white noise; ``nan`` if untested).
    se_dof : float
        Degrees of freedom of the noise level behind the standard errors.
    sideband_ratio : float
        Residual power at :math:`f \pm 1/T` over the local noise level
        (about 1 or below for a correct model; large when the frequency is off
        or the amplitude changes during the record; ``nan`` if untested).
    sideband_pvalue : float
        Probability of a ``sideband_ratio`` at least this large for a correct
        model and locally white noise (``nan`` if untested).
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
    drift_order: int = 0
    white_covariance: np.ndarray | None = None
    se_method: str = "white"
    noise_ratio: float = math.nan
    se_dof: float = math.nan
    sideband_ratio: float = math.nan
    sideband_pvalue: float = math.nan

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
    def amplitude_se(self) -> float:
        """Standard error of :attr:`amplitude` [signal units]."""
        return float(np.sqrt(self.amplitude_phase_covariance[0, 0]))

    @property
    def phase_se(self) -> float:
        """Standard error of :attr:`phase` [rad]."""
        return float(np.sqrt(self.amplitude_phase_covariance[1, 1]))

    @property
    def amplitude_err(self) -> float:
        """Deprecated name of :attr:`amplitude_se` (standard errors end in ``_se``)."""
        _deprecated("HarmonicFit.amplitude_err", "amplitude_se")
        return self.amplitude_se

    @property
    def phase_err(self) -> float:
        """Deprecated name of :attr:`phase_se` (standard errors end in ``_se``)."""
        _deprecated("HarmonicFit.phase_err", "phase_se")
        return self.phase_se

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
        x = design_matrix(t, self.frequency, self.n_harmonics,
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
    frequency_se : float
        Standard error from the linearised nonlinear least-squares fit [Hz]
        (``frequency_err``: its deprecated name).
    coarse_frequency : float
        FFT-peak estimate with parabolic interpolation, before refinement [Hz].
    method : str
        Description of the estimator.
    """

    frequency: float
    frequency_se: float
    coarse_frequency: float
    method: str

    @property
    def frequency_err(self) -> float:
        """Deprecated name of :attr:`frequency_se` (standard errors end in ``_se``)."""
        _deprecated("FrequencyEstimate.frequency_err", "frequency_se")
        return self.frequency_se


@dataclass(frozen=True, eq=False)
class TransientAnalysis:
    r"""Cycle-by-cycle complex stiffness and start-up transient detection.

    Attributes
    ----------
    cycle_start_times : ndarray, shape (K,)
        Start time of each whole cycle [s].
    moduli : ndarray of complex, shape (K,)
        :math:`G^*_k` of each whole cycle [N/m].
    moduli_se : ndarray, shape (K,)
        Standard error of each :math:`G^*_k`,
        :math:`\sqrt{\mathrm{var}\,G'_k + \mathrm{var}\,G''_k}` [N/m]
        (``moduli_err``: its deprecated name).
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
    cycle_numbers : ndarray of int, shape (K,)
        Whole-cycle number of each entry (cycles without enough samples, e.g.
        in a dropout, are left out); ``first_settled_cycle`` is such a number.
    """

    cycle_start_times: np.ndarray
    moduli: np.ndarray
    moduli_se: np.ndarray
    first_settled_cycle: int
    reference: complex
    rtol: float
    noise_sigmas: float
    cycle_numbers: np.ndarray | None = None

    @property
    def moduli_err(self) -> np.ndarray:
        """Deprecated name of :attr:`moduli_se` (standard errors end in ``_se``)."""
        _deprecated("TransientAnalysis.moduli_err", "moduli_se")
        return self.moduli_se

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
        Delta-method covariance of ``(G', G'')`` [(N/m)^2], the drive and
        force fits treated as independent; each fit's noise level comes from
        its residual spectrum near the drive frequency when that is not flat
        (see :attr:`HarmonicFit.se_method`), and an estimated frequency's
        uncertainty is folded in.
    frequency : float
        Drive frequency used [Hz].
    frequency_se : float
        Standard error of an estimated frequency [Hz] (``nan`` if given;
        ``frequency_err``: its deprecated name).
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
    frequency_source : str
        ``"given"``, ``"metadata"`` (carried by the recording) or ``"estimated"``.
    clipped_fraction : float
        Fraction of samples excluded as clipped (detector saturation), with
        those within 3 residual RMS of the clip level; with
        ``clipping="keep"`` the fraction at the clip level (none excluded).
    settling_chi2 : float
        Squared Mahalanobis distance between :math:`G^*` of the samples used
        and of their second half (about 2 on average for a stationary
        record; ``nan`` when fewer than four whole cycles).
    samples_omitted : int
        Samples dropped as non-finite (``nan_policy="omit"``) or clipped.
    """

    G: complex
    covariance: np.ndarray
    frequency: float
    frequency_se: float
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
    frequency_source: str = "given"
    clipped_fraction: float = 0.0
    settling_chi2: float = math.nan
    samples_omitted: int = 0

    @property
    def G_storage(self) -> float:
        """Storage stiffness :math:`G' = \\mathrm{Re}\\,G^*` [N/m]."""
        return float(self.G.real)

    @property
    def G_loss(self) -> float:
        """Loss stiffness :math:`G'' = \\mathrm{Im}\\,G^*` [N/m]."""
        return float(self.G.imag)

    @property
    def G_storage_se(self) -> float:
        """Standard error of :math:`G'` [N/m]."""
        return float(np.sqrt(self.covariance[0, 0]))

    @property
    def G_loss_se(self) -> float:
        """Standard error of :math:`G''` [N/m]."""
        return float(np.sqrt(self.covariance[1, 1]))

    @property
    def frequency_err(self) -> float:
        """Deprecated name of :attr:`frequency_se` (standard errors end in ``_se``)."""
        _deprecated("ComplexModulus.frequency_err", "frequency_se")
        return self.frequency_se

    @property
    def G_storage_err(self) -> float:
        """Deprecated name of :attr:`G_storage_se` (standard errors end in ``_se``)."""
        _deprecated("ComplexModulus.G_storage_err", "G_storage_se")
        return self.G_storage_se

    @property
    def G_loss_err(self) -> float:
        """Deprecated name of :attr:`G_loss_se` (standard errors end in ``_se``)."""
        _deprecated("ComplexModulus.G_loss_err", "G_loss_se")
        return self.G_loss_se

    @property
    def loss_tangent(self) -> float:
        """:math:`G''/G'` (dimensionless; ``inf`` if :math:`G' = 0`)."""
        return float(self.G_loss / self.G_storage) if self.G_storage != 0 else math.inf

    def __repr__(self) -> str:
        # the scalars a reader wants; the covariance and the two fits stay attributes
        return (f"ComplexModulus(G' = {self.G_storage:.5g} +- {self.G_storage_se:.2g} N/m, "
                f"G'' = {self.G_loss:.5g} +- {self.G_loss_se:.2g} N/m, frequency = {self.frequency:.6g} Hz, "
                f"mean_gap = {self.mean_gap:.4g} m, thd = {self.thd:.3g}, "
                f"cycles_used = {self.cycles_used:.3g} of {self.cycles_total:.3g}, method = {self.method!r})")

    def to_dict(self) -> dict[str, Any]:
        """Flat dictionary of scalars (one row of :func:`modulus_table`).

        Returns
        -------
        dict
            Keys ``mean_gap`` [m], ``mean_force`` [N], ``frequency`` [Hz],
            ``frequency_se`` [Hz], ``G_storage``, ``G_loss``,
            ``G_storage_se``, ``G_loss_se``, ``G_cov`` [N/m, (N/m)^2],
            ``drive_amplitude`` [m], ``force_amplitude`` [N], ``thd``,
            ``drive_thd``, ``cycles_total``, ``cycles_used``,
            ``cycles_dropped``, ``first_settled_cycle``, ``method``,
            ``drift_order``, ``n_harmonics``, ``se_method`` (of the force fit),
            ``noise_ratio``, ``frequency_source``, ``clipped_fraction``,
            ``settling_chi2``.
        """
        return {
            "mean_gap": self.mean_gap,
            "mean_force": self.mean_force,
            "frequency": self.frequency,
            "frequency_se": self.frequency_se,
            "G_storage": self.G_storage,
            "G_loss": self.G_loss,
            "G_storage_se": self.G_storage_se,
            "G_loss_se": self.G_loss_se,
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
            "drift_order": self.force_fit.drift_order,
            "n_harmonics": self.force_fit.n_harmonics,
            "se_method": self.force_fit.se_method,
            "noise_ratio": self.force_fit.noise_ratio,
            "frequency_source": self.frequency_source,
            "clipped_fraction": self.clipped_fraction,
            "settling_chi2": self.settling_chi2,
        }

