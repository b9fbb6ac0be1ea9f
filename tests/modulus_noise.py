"""Synthetic oscillation recordings with white and coloured noise (tests and benchmarks/coverage_modulus.py).

Noise kinds, all scaled to a standard deviation ``sigma`` except the random walk:

* ``white``: independent Gaussian samples;
* ``ar0.9``, ``ar0.99``: AR(1), ``x_i = rho x_{i-1} + e_i`` (stationary start);
* ``1/f``: power spectral density proportional to 1/f (FFT-shaped);
* ``randomwalk``: white noise plus a random-walk baseline with steps of
  ``0.1 sigma`` per sample.
"""
from __future__ import annotations

import numpy as np

NOISES = ("white", "ar0.9", "ar0.99", "1/f", "randomwalk")


def noise(rng: np.random.Generator, kind: str, n: int, sigma: float) -> np.ndarray:
    if kind == "white":
        return rng.normal(0, sigma, n)
    if kind.startswith("ar"):
        rho = float(kind[2:])
        e = rng.normal(0, sigma * np.sqrt(1 - rho**2), n)
        x = np.empty(n)
        x[0] = rng.normal(0, sigma)
        # lfilter-free recursion in blocks would be faster; n is small here
        from scipy.signal import lfilter

        x[1:] = lfilter([1.0], [1.0, -rho], e[1:], zi=[rho * x[0]])[0]
        return x
    if kind == "1/f":
        m = 2 * n
        spec = rng.normal(size=m // 2 + 1) + 1j * rng.normal(size=m // 2 + 1)
        fr = np.arange(m // 2 + 1)
        spec[0] = 0
        spec[1:] /= np.sqrt(fr[1:])
        x = np.fft.irfft(spec, m)[:n]
        return sigma * x / x.std()
    if kind == "randomwalk":
        return rng.normal(0, sigma, n) + np.cumsum(rng.normal(0, 0.1 * sigma, n))
    raise ValueError(kind)


def recording(rng: np.random.Generator, *, kind: str = "white", where: str = "force", cycles: float = 20.0,
              snr: float = 10.0, G: complex | None = None):
    """(t, h, F, f, G): drive and force with F^ = -G h^, noise of ``kind`` in ``where``."""
    if G is None:
        G = 10 ** rng.uniform(-3, 1) * complex(rng.uniform(-1, 1), rng.uniform(0.05, 1))
    spc = rng.uniform(20, 60)
    f = rng.uniform(10, 1000)
    n = int(round(cycles * spc))
    t = 0.0123 + np.arange(n) / (spc * f)
    h_hat = 1e-9 * np.exp(1j * rng.uniform(0, 2 * np.pi))
    e = np.exp(2j * np.pi * f * t)
    h = 2e-7 + (h_hat * e).real
    F = 1e-10 + (-G * h_hat * e).real
    if where == "force":
        F = F + noise(rng, kind, n, abs(G * h_hat) / snr)
    else:
        h = h + noise(rng, kind, n, abs(h_hat) / snr)
    return t, h, F, f, G


def coverage(kind: str, where: str, trials: int, seed: int, **fit_kwargs):
    """|error| / SE of (G', G'') over ``trials`` seeded recordings, and the SE methods used."""
    import warnings

    from afm_ehd.analysis import complex_modulus

    rng = np.random.default_rng(seed)
    z, methods = [], []
    for _ in range(trials):
        t, h, F, f, G = recording(rng, kind=kind, where=where)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            r = complex_modulus(t, h, F, f, **fit_kwargs)
        z.append(((r.G_storage - G.real) / r.G_storage_se, (r.G_loss - G.imag) / r.G_loss_se))
        methods.append((r.drive_fit if where == "drive" else r.force_fit).se_method)
    return np.abs(np.array(z)), methods
