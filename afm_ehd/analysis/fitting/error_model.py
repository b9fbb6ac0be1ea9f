"""Error models: how far the per-point standard errors of a data set are from independent.

Least squares weighted by per-point standard errors ``s_i`` assumes the
errors independent. Two things in measured force laws break that, and a
model declares them with :meth:`FitModel.errors` (the ``"force_law"`` and
``"dlvo"`` models do):

* **correlated noise**: neighbouring samples of a force curve share their
  noise over a correlation length ``tau`` [samples] (the integrated
  autocorrelation time, :func:`afm_ehd.measurements.noise.estimate_noise`),
  so the data hold about ``n / tau`` independent values and lmfit's
  covariance is too small by about ``tau``;
* **systematic errors** shared by every point (the baseline coefficients,
  the viscosity and radius of the drag model, the zero of separation): a
  one-SE change of source ``k`` moves point ``i`` by ``G_ik``; they do not
  average out over points.

With ``fit(..., errors="model")`` (the default) the covariance of the free
parameters is then the sandwich

    C = f (J^T J)^-1 J^T T J (J^T J)^-1 + P P^T,   P = (J^T J)^-1 J^T G_w,

``J`` the Jacobian of the weighted residuals, ``T`` the diagonal of each
point's correlation length (the larger of the declared one and the fit
residual's own: a fit absorbs the slow part of coloured noise, so its
residual alone understates it), ``G_w`` the systematic columns divided by
``s_i`` and ``f`` the reduced chi-square when errors are scaled
(``scale_covar=True``, lmfit's default) or 1 when they are taken as
absolute. For one set with a single ``tau`` the first term is lmfit's
covariance times ``tau``. ``errors="independent"`` keeps lmfit's covariance.
The profile intervals of :meth:`FitResult.conf_interval` and the posterior
of :meth:`FitResult.sample` use the plain chi-square (independent errors).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...measurements.noise import integrated_correlation_length

__all__ = ["CorrelatedErrors", "ERROR_MODELS", "sandwich_covariance"]

#: The ``errors=`` options of :func:`~afm_ehd.analysis.fitting.fit`.
ERROR_MODELS = ("model", "independent")

#: Fewer residuals than this give no correlation estimate of their own (the declared length is used).
MIN_RESIDUALS_FOR_TAU = 16


@dataclass(frozen=True)
class CorrelatedErrors:
    """The error model a fit model declares for one data set.

    Attributes
    ----------
    correlation_length : float
        The data's own correlation length of the errors [samples], >= 1
        (e.g. from the baseline of the curve; 1 for binned laws).
    systematic : numpy.ndarray or None
        ``(n, m)`` change of each weighted residual for a one-SE change of
        each of ``m`` shared error sources, i.e. the systematic force
        columns divided by the points' standard errors [-]; None: none.
    """

    correlation_length: float = 1.0
    systematic: np.ndarray | None = None

    def __post_init__(self):
        tau = float(self.correlation_length)
        if not (math.isfinite(tau) and tau >= 1.0):
            raise ValueError(f"correlation_length must be a finite number >= 1 (samples), got {tau!r}")
        object.__setattr__(self, "correlation_length", tau)
        if self.systematic is not None:
            g = np.asarray(self.systematic, dtype=float)
            if g.ndim != 2 or not np.all(np.isfinite(g)):
                raise ValueError(f"systematic must be a finite (n, m) array, got shape {g.shape}")
            object.__setattr__(self, "systematic", g if g.shape[1] else None)

    def effective_length(self, residual) -> float:
        """The correlation length used: the larger of the declared one and the residual's own [samples]."""
        r = np.asarray(residual, dtype=float)
        own = integrated_correlation_length(r) if r.size >= MIN_RESIDUALS_FOR_TAU else 1.0
        return max(own, self.correlation_length)


def sandwich_covariance(jacobian, lengths, systematic, factor: float):
    """Covariance of the parameters for correlated and systematic errors (module notes).

    Parameters
    ----------
    jacobian : (n, p) array
        d(weighted residual) / d(parameter), in the parameters' units.
    lengths : (n,) array
        Correlation length [samples] at each residual (1 = independent).
    systematic : (n, m) array or None
        Weighted systematic columns.
    factor : float
        Reduced chi-square (errors scaled) or 1 (absolute errors).

    Returns
    -------
    numpy.ndarray or None
        ``(p, p)`` covariance; None when ``J^T J`` is singular.
    """
    J = np.asarray(jacobian, dtype=float)
    JtJ = J.T @ J
    try:
        A = np.linalg.inv(JtJ)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(A)) or np.linalg.cond(JtJ) > 1e15:
        return None
    B = A @ J.T
    cov = factor * (B * np.asarray(lengths, dtype=float)) @ B.T
    if systematic is not None:
        P = B @ systematic
        cov = cov + P @ P.T
    return 0.5 * (cov + cov.T)
