r"""Model columns of the harmonic fit: Legendre drift and cos/sin harmonics.

Column order of a design matrix with drift order :math:`d` and :math:`N`
harmonics: :math:`P_0(\tau), \dots, P_d(\tau)`, then
:math:`\cos n\omega t, -\sin n\omega t` for :math:`n = 1..N`, so that the
coefficients of harmonic :math:`n` are :math:`(\mathrm{Re}A_n, \mathrm{Im}A_n)`
since :math:`\mathrm{Re}(A e^{in\omega t}) = \mathrm{Re}A\cos - \mathrm{Im}A\sin`.
"""

from __future__ import annotations

import numpy as np

#: Samples per block when columns are generated on the fly (bounds memory to
#: a few MB whatever the record length).
CHUNK = 1 << 15


def scaled_time(t: np.ndarray, span: tuple[float, float]) -> np.ndarray:
    """Time mapped linearly from ``span`` [s] onto [-1, 1] (dimensionless)."""
    t0, t1 = span
    half = 0.5 * (t1 - t0)
    if half <= 0:
        return np.zeros_like(t)
    return (t - 0.5 * (t0 + t1)) / half


def fundamental(t: np.ndarray, f: float) -> tuple[np.ndarray, np.ndarray]:
    """``cos(2 pi f t), sin(2 pi f t)``: computed once per record and reused by every pass."""
    phase = 2.0 * np.pi * f * t
    return np.cos(phase), np.sin(phase)


def _legendre(tau: np.ndarray, order: int, out: np.ndarray) -> None:
    # Bonnet's recursion straight into the output columns (no temporaries).
    out[:, 0] = 1.0
    if order >= 1:
        out[:, 1] = tau
    for k in range(1, order):
        out[:, k + 1] = ((2 * k + 1) * tau * out[:, k] - k * out[:, k - 1]) / (k + 1)


def design_matrix(t: np.ndarray, f: float, n_harmonics: int, drift_order: int,
                  span: tuple[float, float], trig: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Design matrix for times ``t`` [s] at frequency ``f`` [Hz] (see module doc).

    ``trig`` optionally holds :func:`fundamental` of ``t`` already computed.
    """
    tau = scaled_time(t, span)
    # column-major: every column below is written contiguously
    out = np.empty((t.size, drift_order + 1 + 2 * n_harmonics), order="F")
    _legendre(tau, drift_order, out)
    if n_harmonics:
        c1, s1 = fundamental(t, f) if trig is None else trig
        c, s = c1, s1
        p = drift_order + 1
        for n in range(n_harmonics):
            if n:
                # angle addition instead of n more cos/sin evaluations (error ~ n eps)
                c, s = c * c1 - s * s1, s * c1 + c * s1
            out[:, p + 2 * n] = c
            out[:, p + 2 * n + 1] = -s
    return out


def column_index(drift_order: int, n_harmonics: int, d_max: int) -> np.ndarray:
    """Indices of the (drift_order, n_harmonics) sub-model in a (d_max, .) design."""
    return np.concatenate([np.arange(drift_order + 1),
                           d_max + 1 + np.arange(2 * n_harmonics)]).astype(int)
