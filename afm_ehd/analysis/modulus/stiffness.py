r"""Complex stiffness :math:`G^* = -\hat F/\hat h` of one recording, with every bias check."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ...physics._checks import shown as _shown

from . import diagnostics as dg
from ._checks import (_CYCLE_EPS, _check_choice, _check_frequency, _check_int, _check_nonneg_real, _check_sampling,
                      _max_harmonic, _resolve_drift_order, _resolve_harmonics)
from .frequency import _estimate_frequency
from .harmonic_lstsq import DEFAULT_THD_HARMONICS, column_index, fit_signals, harmonics_of, solve
from .harmonic_lstsq import warn_model
from .lockin import choose_lockin_model, fit_lockin
from .recording import carried_frequency, get_recording
from .results import ComplexModulus, HarmonicFit, _frozen_array
from ._basis import fundamental
from .clipping import exclude_clipped
from .transients import SETTLED_CHI2, SETTLING_CHI2, settling_chi2, settling_chi2_from, transient

METHODS = ("least_squares", "lockin")
CLIPPING = ("exclude", "keep")


def modulus_from_fits(h: HarmonicFit, F: HarmonicFit) -> tuple[complex, np.ndarray]:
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
            f"(|h^| = {_shown(h.amplitude)} m); a non-zero drive amplitude is required"
        )
    if h.amplitude <= 1e-12 * scale:
        # not zero: too small against the offset it rides on for double precision to resolve
        raise ValueError(
            f"drive (apex_height) oscillation amplitude |h^| = {float(h.amplitude):.3g} m is only "
            f"{float(h.amplitude) / scale:.2g} of its offset (max |apex_height| = {scale:.3g} m); below 1e-12 of "
            "it double precision resolves too few levels of the oscillation. Pass the drive relative to a nearby "
            "reference (e.g. apex_height - its mean)"
        )


class _Fitter:
    """Fits drive and force on subsets of one record with one set of options."""

    def __init__(self, t, h, F, f, method, d, n, n_thd, spc, trig=None):
        self.t, self.y, self.f, self.method = t, np.column_stack([h, F]), f, method
        self.d, self.n, self.n_thd, self.spc = d, n, n_thd, spc
        self.trig = fundamental(t, f) if trig is None else trig
        self.nrm = None
        self.choices = None

    def __call__(self, mask=None, fixed=None, f=None, split=None):
        t = self.t if mask is None else self.t[mask]
        y = self.y if mask is None else self.y[mask]
        trig = None
        if f is None:
            trig = self.trig if mask is None else (self.trig[0][mask], self.trig[1][mask])
        f = self.f if f is None else f
        if self.method == "least_squares":
            fits, nrm, choices = fit_signals(t, y, f, self.d, self.n, self.n_thd, _max_harmonic(self.spc), fixed,
                                             trig, split)
        else:
            models = fixed or choose_lockin_model(t, y, f, self.d, self.n, self.n_thd, self.spc)
            fits = [fit_lockin(t, y[:, j], f, models[j][1], models[j][0], self.n_thd) for j in range(2)]
            nrm, choices = None, [m + m for m in models]
        if fixed is None:
            self.nrm, self.choices = nrm, choices
        return fits

    def modulus(self, mask=None, f=None) -> tuple[complex, np.ndarray]:
        fixed = [c[:2] for c in self.choices]
        fh, fF = self(mask, fixed, f)
        return modulus_from_fits(fh, fF)


def complex_modulus(time: Any, drive: Any = None, force: Any = None,
                    frequency: float | None = None, *, method: str = "least_squares",
                    n_harmonics: int | None = None, drift_order: int | None = None,
                    thd_harmonics: int = DEFAULT_THD_HARMONICS,
                    discard_transient: bool = False, rtol: float = 1e-2,
                    noise_sigmas: float = 3.0,
                    columns: Mapping[str, str] | None = None, nan_policy: str = "raise",
                    drive_coordinate: str = "apex_height", gap_offset: float = 0.0,
                    spring_constant: float | None = None, invols: float | None = None,
                    clipping: str = "exclude", passive: bool = True) -> ComplexModulus:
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
        Apex height above the wall :math:`h(t)` [m] (or see ``drive_coordinate``).
    force : array_like, optional
        Force on the sphere :math:`F(t)` [N], positive = repulsive (or the
        deflection, see ``spring_constant``).
    frequency : float, optional
        Drive frequency [Hz].  If omitted: the one the recording carries
        (``Result.scene.motion.frequency``, ``DataFrame.attrs["frequency"]``,
        a ``frequency`` attribute or ``metadata["frequency"]``), else
        estimated from the drive with :func:`estimate_frequency`, whose
        uncertainty is then folded into the covariance.
    method : {"least_squares", "lockin"}
        Estimator of the complex amplitudes (:func:`fit_harmonics` or
        :func:`demodulate`).
    n_harmonics : int, optional
        Harmonics in the model; default chosen from the data (BIC, up to 5).
    drift_order : int, optional
        Polynomial drift degree; default chosen from the data (BIC, up to 5).
    thd_harmonics : int, default 5
        Highest harmonic in the THD.
    discard_transient : bool, default False
        If True, drop the whole cycles before ``first_settled_cycle`` (see
        :func:`detect_transient`); if that found a transient, or G* of the
        samples left differs from G* of their second half (chi^2 above
        9.21), drop more cycles
        until that difference is below one standard error (chi^2 < 1), then
        as many again (a decaying transient's remaining bias shrinks by the
        same factor once more), at most half the record.
    rtol, noise_sigmas : float
        Per-cycle settling criterion, see :func:`detect_transient`.
    columns : mapping, optional
        Column/attribute names, e.g. ``{"time": "t", "apex_height": "h",
        "force": "F"}``; keys default to :data:`DEFAULT_COLUMNS`.
    nan_policy : {"raise", "omit"}, default "raise"
        Non-finite samples raise, or are left out (the fit needs no uniform
        sampling).
    drive_coordinate : {"apex_height", "piezo_extension", "base_height"}
        What the drive channel holds; see :mod:`.recording`.
    gap_offset : float, default 0
        :math:`h_0` [m] in :math:`h = h_0 - z` (piezo extension) or added to
        the base height.
    spring_constant : float, optional
        Cantilever spring constant :math:`k` [N/m]; the force channel then
        holds the deflection (m, or V with ``invols``).
    invols : float, optional
        Inverse optical lever sensitivity [m/V].
    clipping : {"exclude", "keep"}, default "exclude"
        Samples where a signal is held flat at its extreme (saturation, see
        :mod:`.clipping`) are excluded from the fit together with those
        within 3 residual RMS of the clip level (``"keep"``: kept); a
        :class:`ClippingWarning` is issued either way, at any clipped
        fraction.  With ``"exclude"`` a record left with fewer than 8
        samples per cycle is refused.
    passive : bool, default True
        The drive is the apex height (or converted to it) of a passive
        contact, so :math:`G'' \ge 0`: a :math:`G''` more than 3 standard
        errors below zero issues a :class:`PassivityWarning`.  False skips
        that test, for a drive whose phase is corrected afterwards (e.g. a
        cantilever base height before a piezo-lag correction).

    Returns
    -------
    ComplexModulus
        :math:`G^*` with delta-method standard errors that hold for white or
        coloured noise (see :class:`HarmonicFit` ``se_method``), the force
        THD, cycles used/dropped and the frequency used.

    Warns
    -----
    ClippingWarning, DriftWarning, HarmonicsWarning, FrequencyMismatchWarning,
    NonstationaryWarning, TransientWarning, PassivityWarning
        See ``docs/errors.md``; each message gives the figure.
        ``PassivityWarning``: G'' more than 3 standard errors below zero (a
        flipped force sign, a piezo extension passed as apex height, or
        drive and force swapped).

    Raises
    ------
    ValueError
        Mismatched lengths, non-finite or non-increasing time, NaN/inf in a
        signal (``nan_policy="raise"``), fewer than 8 samples per cycle, less
        than one full cycle, non-positive frequency, zero drive amplitude,
        unknown ``method``; fewer than 8 samples per cycle left once the
        clipped ones are excluded (``clipping="exclude"``).
    TypeError
        Non-numeric inputs or unsupported recording types.
    """
    _check_options(method, clipping, discard_transient, passive)
    t, h, F, omitted = get_recording(time, drive, force, columns, nan_policy=nan_policy,
                                     drive_coordinate=drive_coordinate, gap_offset=gap_offset,
                                     spring_constant=spring_constant, invols=invols)
    d = _resolve_drift_order(drift_order, t.size)
    n_thd_req = _check_int(thd_harmonics, "thd_harmonics", 1)
    rtol = _check_nonneg_real(rtol, "rtol")
    nsig = _check_nonneg_real(noise_sigmas, "noise_sigmas")
    f, f_se, source = _drive_frequency(time, drive, force, frequency, t, h, d)
    spc, cycles_total = _check_sampling(t, f)
    n = _resolve_harmonics(n_harmonics, spc)
    n_thd = min(n_thd_req, _max_harmonic(spc))

    keep, clipped_fraction = exclude_clipped(
        t, h, F, cycles_total, clipping, lambda: _Fitter(t, h, F, f, "least_squares", d, n, n_thd, spc))
    if keep is not None:
        t, h, F = t[keep], h[keep], F[keep]
        omitted += int((~keep).sum())

    fitter = _Fitter(t, h, F, f, method, d, n, n_thd, spc)
    first = _first_settled_cycle(t, h, F, fitter, cycles_total, 1 if d is None else d, rtol, nsig)
    est = _settle(fitter, cycles_total, first, discard_transient)
    cov = est.cov
    if source == "estimated" and math.isfinite(f_se):
        cov, f_se = _fold_frequency_error(fitter, est, f_se)
    _diagnose(fitter, est, cov, d, n, source, passive)
    fh, fF = est.fits
    return ComplexModulus(
        G=complex(est.g), covariance=_frozen_array(cov), frequency=f, frequency_se=f_se,
        frequency_estimated=source == "estimated", mean_gap=fh.offset, mean_force=fF.offset, thd=fF.thd,
        drive_thd=fh.thd, cycles_total=cycles_total, cycles_used=fF.cycles,
        cycles_dropped=int(est.dropped), first_settled_cycle=first, method=method,
        drive_fit=fh, force_fit=fF, frequency_source=source, clipped_fraction=clipped_fraction,
        settling_chi2=est.chi2, samples_omitted=omitted,
    )


def _check_options(method: Any, clipping: Any, discard_transient: Any, passive: Any) -> None:
    """Check the option strings and flags of :func:`complex_modulus` before any work.

    Parameters
    ----------
    method, clipping : str
        Must be one of :data:`METHODS` and :data:`CLIPPING`.
    discard_transient, passive : bool

    Raises
    ------
    ValueError
        An unknown ``method`` or ``clipping``.
    TypeError
        ``discard_transient`` or ``passive`` is not a bool.
    """
    _check_choice(method, "method", METHODS)
    _check_choice(clipping, "clipping", CLIPPING)
    for name, flag in (("discard_transient", discard_transient), ("passive", passive)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool; got {_shown(flag)}")


def _drive_frequency(rec: Any, drive: Any, force: Any, frequency: Any, t: np.ndarray, h: np.ndarray,
                     d: int | None) -> tuple[float, float, str]:
    """The drive frequency: given, carried by the recording, or estimated from the drive.

    Parameters
    ----------
    rec : object
        The ``time`` argument of :func:`complex_modulus` (a recording when
        ``drive`` and ``force`` are None).
    drive, force : object
        As passed to :func:`complex_modulus` (only tested for None).
    frequency : float or None
        The frequency passed [Hz].
    t, h : ndarray
        Sample times [s] and drive [m] in analysis coordinates.
    d : int or None
        Drift order (None: chosen from the data; the estimator then uses 1).

    Returns
    -------
    f : float
        Frequency [Hz].
    f_se : float
        Its standard error [Hz] (NaN unless estimated).
    source : {"given", "metadata", "estimated"}
    """
    if np.ptp(h) == 0:
        raise ValueError("drive (apex_height) has zero amplitude (constant signal); "
                         "a non-zero drive amplitude is required")
    if frequency is None and drive is None and force is None:
        carried = carried_frequency(rec)
        if carried is not None:
            return carried, math.nan, "metadata"
    if frequency is None:
        est = _estimate_frequency(t, h, 1 if d is None else d, "drive")
        return est.frequency, est.frequency_se, "estimated"
    return _check_frequency(frequency), math.nan, "given"


@dataclass(frozen=True, eq=False)
class _Estimate:
    """G* of the samples from cycle ``dropped`` on (``mask``; None = all) with the fits behind it."""

    mask: np.ndarray | None
    fits: tuple[HarmonicFit, HarmonicFit]
    g: complex
    cov: np.ndarray
    dropped: int
    chi2: float = math.nan
    transient_warned: bool = False


def _first_settled_cycle(t: np.ndarray, h: np.ndarray, F: np.ndarray, fitter: _Fitter, cycles_total: float,
                         d_tr: int, rtol: float, nsig: float) -> int | None:
    """First settled cycle of the per-cycle test (:func:`detect_transient`), None below 2 whole cycles.

    Parameters
    ----------
    t, h, F : ndarray
        Samples used (after clipping): time [s], drive [m], force [N].
    fitter : _Fitter
        Their fitter (frequency [Hz] and the fundamental's basis).
    cycles_total : float
        Cycles spanned by the record.
    d_tr : int
        Drift order of the per-cycle fits.
    rtol, noise_sigmas : float
        Settling criterion, see :func:`detect_transient`.
    """
    if math.floor(cycles_total + _CYCLE_EPS) < 2:
        return None
    return transient(t, h, F, fitter.f, d_tr, rtol, nsig, fitter.trig).first_settled_cycle


def _fit_from(fitter: _Fitter, cyc: np.ndarray, k: int) -> _Estimate:
    """G* from the samples of cycles ``>= k`` (``cyc``: time in cycles from the first sample)."""
    mask = cyc >= k - _CYCLE_EPS if k else None
    fits = fitter(mask)
    g, cov = modulus_from_fits(*fits)
    return _Estimate(mask, tuple(fits), g, cov, k)


def _settle(fitter: _Fitter, cycles_total: float, first: int | None, discard_transient: bool) -> _Estimate:
    """Settling step: the final fit, the settling test on it and (if asked) the cycles dropped.

    The per-cycle test's ``first`` settled cycle is dropped when
    ``discard_transient``; then the settling test of the final estimate (G* of
    the second half of the samples used against all of them) decides on more,
    see :func:`complex_modulus`.  Issues :class:`TransientWarning` when the
    test fails at the end.

    Parameters
    ----------
    fitter : _Fitter
        Samples and model options.
    cycles_total : float
        Cycles spanned by the record.
    first : int or None
        First settled cycle of the per-cycle test.
    discard_transient : bool
        Drop unsettled cycles.

    Returns
    -------
    _Estimate
    """
    cyc = (fitter.t - fitter.t[0]) * fitter.f
    dropped = first if (discard_transient and first) else 0
    if dropped == 0 and fitter.method == "least_squares" and cyc[-1] >= 4.0:
        # the later half's normal equations come with the main pass
        fits = fitter(split=int(np.searchsorted(cyc, 0.5 * cyc[-1])))
        est = _Estimate(None, tuple(fits), *modulus_from_fits(*fits), 0)
    else:
        est = _fit_from(fitter, cyc, dropped)
    _check_drive_amplitude(est.fits[0], fitter.y[:, 0])
    if float(cyc[-1] - dropped) < 4.0:
        return est
    if est.mask is None and fitter.nrm is not None and fitter.nrm.late is not None:
        chi2 = settling_chi2_from(*_late_modulus(fitter, est.fits), est.g, est.cov)
    else:
        chi2 = _settling_chi2(fitter, cyc, est)
    est = replace(est, chi2=chi2)
    if discard_transient and (chi2 > SETTLING_CHI2 or dropped > 0):
        est = _discard_unsettled(fitter, cyc, cycles_total, first, est)
    if est.chi2 > SETTLING_CHI2:
        dg.warn(dg.TransientWarning,
                f"G* of the second half of the samples used differs from G* of all of them by "
                f"chi^2 = {est.chi2:.3g} (2 degrees of freedom, threshold {SETTLING_CHI2}): a start-up "
                "transient or a G* that changes during the record"
                + ("" if discard_transient else "; pass discard_transient=True"))
        est = replace(est, transient_warned=True)
    return est


def _settling_chi2(fitter: _Fitter, cyc: np.ndarray, est: _Estimate) -> float:
    """Settling statistic of ``est``: G* of the later half of its samples against G* of all of them."""
    mask = est.mask

    def sub_fit(m):
        return fitter.modulus(m if mask is None else _embed(mask, m))

    return settling_chi2(sub_fit, cyc if mask is None else cyc[mask], float(est.dropped), est.g, est.cov)


def _discard_unsettled(fitter: _Fitter, cyc: np.ndarray, cycles_total: float, first: int | None,
                       est: _Estimate) -> _Estimate:
    """Drop cycles until the settling statistic is below 1, then as many again (at most half the record).

    A transient is there (either test): cycles are dropped until the
    estimated remaining bias (later half minus all) is below one standard
    error.  One pass of chi^2 < 1 still leaves ~1 SE of bias half of the
    time; a decaying transient is e-fold smaller again after as many cycles,
    so the stretch dropped by this test is doubled.
    """
    dropped = est.dropped
    while est.chi2 > SETTLED_CHI2 and dropped + 1 <= 0.5 * cycles_total and cycles_total - dropped - 1 >= 4:
        dropped += max(1, int((cycles_total - dropped) // 20))
        est = _fit_from(fitter, cyc, dropped)
        est = replace(est, chi2=_settling_chi2(fitter, cyc, est))
    extra = min(dropped - (first or 0), int(0.5 * cycles_total) - dropped, int(cycles_total - dropped - 4))
    if extra > 0:
        est = _fit_from(fitter, cyc, dropped + extra)
        est = replace(est, chi2=_settling_chi2(fitter, cyc, est))
    return est


def _diagnose(fitter: _Fitter, est: _Estimate, cov: np.ndarray, d: int | None, n: int | None,
              source: str, passive: bool) -> None:
    """Diagnostics step: warn about a model fixed too small, power next to the drive frequency, G'' < 0.

    Parameters
    ----------
    fitter : _Fitter
        The fitter of the final estimate.
    est : _Estimate
        The final estimate.
    cov : ndarray, shape (2, 2)
        Its covariance with the frequency's uncertainty folded in [(N/m)^2].
    d, n : int or None
        Drift order and harmonics as passed (None: chosen from the data).
    source : str
        Where the frequency came from (a given one can be off).
    passive : bool
        Test G'' >= 0 (:func:`~.diagnostics.check_passivity`).
    """
    fh, fF = est.fits
    # Model fixed by the user but the data need more: warn with the change of G*.
    if fitter.nrm is not None and (d is not None or n is not None):
        _warn_model_choice(fitter, est.g, est.cov)
    if source != "estimated" and fh.sideband_pvalue < dg.SIDEBAND_ALPHA:
        dg.warn(dg.FrequencyMismatchWarning,
                f"the drive's residual has {fh.sideband_ratio:.3g} times the neighbouring noise power at "
                f"frequency +- 1/T (p = {fh.sideband_pvalue:.2g}): frequency = {_shown(fitter.f)} Hz is probably "
                "off; leave frequency=None to estimate it")
    elif fF.sideband_pvalue < dg.SIDEBAND_ALPHA and not est.transient_warned:
        dg.warn(dg.NonstationaryWarning,
                f"the force's residual has {fF.sideband_ratio:.3g} times the neighbouring noise power at "
                f"frequency +- 1/T (p = {fF.sideband_pvalue:.2g}) while the drive's has not: the force's "
                "amplitude or phase changes during the record")
    if passive:
        dg.check_passivity(complex(est.g), cov)


def _fold_frequency_error(fitter: _Fitter, est: _Estimate, f_se: float) -> tuple[np.ndarray, float]:
    """Covariance of G* with the estimated frequency's uncertainty folded in (delta method).

    Under coloured noise (``local_psd`` errors) the frequency's standard
    error ``f_se`` [Hz] is first scaled by the same noise ratio as the
    drive's amplitudes.

    Returns
    -------
    cov : ndarray, shape (2, 2)
        Covariance of (G', G'') [(N/m)^2].
    f_se : float
        The frequency's standard error used [Hz].
    """
    fh = est.fits[0]
    f = fitter.f
    if fh.se_method == "local_psd":
        f_se *= math.sqrt(fh.se_dof / (fh.se_dof - 2) * fh.noise_ratio) if fh.se_dof > 2 else 1.0
    delta = max(f_se, 1e-9 * f)
    gp = fitter.modulus(est.mask, f + delta)[0]
    gm = fitter.modulus(est.mask, f - delta)[0]
    jac = np.array([(gp - gm).real, (gp - gm).imag]) / (2 * delta)
    return est.cov + f_se**2 * np.outer(jac, jac), f_se


def _embed(outer: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """Mask over the full record of the ``inner`` selection within ``outer``."""
    full = np.zeros(outer.size, dtype=bool)
    full[np.flatnonzero(outer)[inner]] = True
    return full


def _g_cov(amp_h: complex, amp_F: complex, cov_h: np.ndarray, cov_F: np.ndarray) -> tuple[complex, np.ndarray]:
    """G = -F/h and its delta-method covariance from the two fundamentals' 2x2 covariances."""
    def real_jac(c: complex) -> np.ndarray:
        return np.array([[c.real, -c.imag], [c.imag, c.real]])

    jf, jh = real_jac(-1.0 / amp_h), real_jac(amp_F / amp_h**2)
    return -amp_F / amp_h, jf @ cov_F @ jf.T + jh @ cov_h @ jh.T


def _late_modulus(fitter: _Fitter, fits) -> tuple[complex, np.ndarray]:
    """G* and covariance of the later half from its normal equations (same models, same noise scale)."""
    late = fitter.nrm.late
    amps, covs = [], []
    for j, (d, nh) in enumerate(c[:2] for c in fitter.choices):
        coef, rss, ginv = solve(late, column_index(d, nh, late.d_max))
        amps.append(harmonics_of(coef[:, j], d)[0])
        p = d + 1 + 2 * nh
        w = fits[j].white_covariance
        scale = fits[j].harmonics_covariance[0, 0] / w[0, 0] if w[0, 0] > 0 else 1.0
        covs.append(scale * rss[j] / (late.n - p) * ginv[d + 1:d + 3, d + 1:d + 3])
    return _g_cov(amps[0], amps[1], covs[0], covs[1])


def _warn_model_choice(fitter: _Fitter, g: complex, cov: np.ndarray) -> None:
    """Warn when the BIC prefers a larger model than the one fixed and G* moves by > 2 SE.

    The change is measured in standard errors of the larger model: those of
    the fixed one are inflated by the very misfit that biases it.
    """
    nrm = fitter.nrm
    (dh, nh, dhb, nhb), (dF, nF, dFb, nFb) = fitter.choices
    if not (dhb > dh or nhb > nh or dFb > dF or nFb > nF):
        return
    amps, covs = [], []
    for j, (d0, n0, d1, n1) in enumerate(fitter.choices):
        d_alt, n_alt = max(d0, d1), max(n0, n1)
        coef, rss, ginv = solve(nrm, column_index(d_alt, n_alt, nrm.d_max))
        amps.append(harmonics_of(coef[:, j], d_alt)[0])
        p = d_alt + 1 + 2 * n_alt
        covs.append(rss[j] / (nrm.n - p) * ginv[d_alt + 1:d_alt + 3, d_alt + 1:d_alt + 3])
    g_alt, cov_alt = _g_cov(amps[0], amps[1], covs[0], covs[1])
    if abs(g_alt - g) <= 1e-9 * abs(g):
        return
    delta = np.array([(g_alt - g).real, (g_alt - g).imag])
    try:
        chi2 = float(delta @ np.linalg.solve(cov_alt, delta))
    except np.linalg.LinAlgError:
        chi2 = math.inf
    combined = (max(dh, dF), max(nh, nF), max(dhb, dFb), max(nhb, nFb))
    warn_model(combined, chi2, "G*")
