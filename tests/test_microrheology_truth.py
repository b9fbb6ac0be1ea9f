"""Microrheology against truth: the whole pipeline on synthetic recordings, and PyFMRheo's transfer-function method.

The synthetic recordings are the linearised viscoelastic contact (afm_ehd.analysis.microrheology.synthetic):
a PowerLaw or Zener sample, an unknown piezo lag measured on a (noisy) hard reference, a drag coefficient, noise
on approach and modulation. The slow test runs 60 maps' worth of curves; the fast one in
test_microrheology.py 5 curves.
"""
import math
import warnings

import numpy as np
import pytest

from afm_ehd.analysis.microrheology import (DragCorrection, Indenter, analyse_curve, piezo_lag_from_reference,
                                            stiffness_to_modulus, synthetic_curve)
from afm_ehd.physics.viscoelasticity import PowerLaw, Zener

SPHERE = Indenter("paraboloid", radius=5e-6)
FREQS = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0)


def _lag(f):
    return 1.01 * np.exp(-1j * math.radians(0.05 * f))  # 15 degrees at 300 Hz


def _trial(modulus, seed, drag=5e-7):
    """(z-scores of E', E'' at every frequency) of one curve through the whole pipeline."""
    rng = np.random.default_rng(seed)
    # the reference pressed 10 pm into its 1e12 Pa (1.3 um of deflection; 100 nm took 1.3 m, a UnitWarning)
    ref = synthetic_curve(Zener(1e12, 2e12, 1e-3), SPHERE, frequencies=FREQS, indentation=10e-12,
                          piezo=_lag, deflection_noise=0.02e-9, seed=rng)
    c = synthetic_curve(modulus, SPHERE, frequencies=FREQS, indentation=250e-9, piezo=_lag, drag=drag,
                        deflection_noise=0.1e-9, seed=rng)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        piezo = piezo_lag_from_reference(ref)
        res = analyse_curve(c, SPHERE, 0.5, contact_point_height=1e-6, piezo=piezo,
                            drag=DragCorrection(drag))
    z = []
    for r in res:
        Et = complex(modulus.complex_modulus(2 * math.pi * r.frequency))
        z += list(np.array([(r.E - Et).real, (r.E - Et).imag]) / np.sqrt(np.diag(r.E_cov)))
    return z


@pytest.mark.slow
@pytest.mark.parametrize("modulus", [PowerLaw(3e3, 0.1, 1.0), PowerLaw(500.0, 0.3, 1.0),
                                     Zener(1e3, 8e3, 0.005), Zener(2e3, 4e3, 0.05)])
def test_recovery_of_E_star_within_2_se_in_90_percent_of_trials(modulus):
    """>= 90 % of E', E'' within 2 SE over 30 curves x 6 frequencies, with piezo lag and drag corrected."""
    z = np.array([_trial(modulus, s) for s in range(30)])
    frac = float(np.mean(np.abs(z) <= 2))
    assert frac >= 0.9, frac
    # and no frequency is biased: the mean z-score at each stays within 4 SE of the mean (1/sqrt(30))
    assert np.all(np.abs(z.mean(axis=0)) < 4 / math.sqrt(30)), z.mean(axis=0)


def test_recovery_whole_pipeline_fast():
    modulus = PowerLaw(3e3, 0.1, 1.0)
    z = np.array([_trial(modulus, s) for s in range(3)])
    assert float(np.mean(np.abs(z) <= 2)) >= 0.9 * (1 - 1 / 36)  # 36 z-scores: one outlier allowed


def _transfer_function(t, z, d, k, f):
    """PyFMRheo's method, written anew: FFT of force k d and indentation -(z + d) at the frequency's bin,
    after removing the mean (PyFMRheo detrends with a rolling average; whole cycles make this equivalent)."""
    n = t.size
    dt = t[1] - t[0]
    idx = int(round(f * n * dt))
    ind = -(z + d)
    F = k * d
    Fh = np.fft.fft(F - F.mean())[idx]
    ih = np.fft.fft(ind - ind.mean())[idx]
    return Fh / ih


def test_agrees_with_pyfmrheo_transfer_function_under_the_same_corrections():
    """Same recording, same corrections (drag b; no piezo lag: PyFMRheo's e^{-i phi} is only first order):
    the transfer function and this package's estimator agree within the estimator's SE, and PyFMRheo's
    paraboloid conversion (1 - nu) / (4 sqrt(R wc)) equals G* = E*/(2(1+nu)) here."""
    from afm_ehd.io.jpk_modulation import modulation_segments

    modulus = Zener(1e3, 8e3, 0.005)
    b = 5e-7
    c = synthetic_curve(modulus, SPHERE, frequencies=FREQS, indentation=250e-9, drag=b, deflection_noise=0.1e-9,
                        seed=11)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = analyse_curve(c, SPHERE, 0.5, indentation=250e-9, drag=DragCorrection(b))
    k = c.metadata.spring_constant
    zs = []
    for r, m in zip(res, modulation_segments(c)):
        sl = m.samples
        G_tf = _transfer_function(c["time"][sl], c["base_height"][sl], c["deflection"][sl], k, m.frequency)
        wc, nu, R = 250e-9, 0.5, SPHERE.radius
        coeff = (1 - nu) / (4 * math.sqrt(R * wc))
        Gp = G_tf * coeff - coeff * 2j * math.pi * m.frequency * b  # PyFMRheo's model_paraboloid with fi = 0
        se = np.sqrt(np.diag(r.G_cov))
        zs += [(Gp - r.G).real / se[0], (Gp - r.G).imag / se[1]]
        E, _, G, _, _, _ = stiffness_to_modulus(G_tf - 2j * math.pi * m.frequency * b, np.zeros((2, 2)), SPHERE,
                                                wc, nu)
        assert G == pytest.approx(Gp, rel=1e-12)
    zs = np.abs(np.array(zs))
    # whole cycles and no drift: the FFT bin is the least-squares fundamental (orthogonal basis), so the two agree
    # to rounding (measured: 7e-12 SE at most)
    assert np.all(zs < 1e-6), zs


def test_drift_biases_the_transfer_function_not_the_estimator():
    """A creeping deflection (linear drift of 2 nm over each segment, as on a cell after the approach) leaks
    into the FFT bin; the estimator fits the drift: E* within 2 SE where the transfer function is >5 % off."""
    from afm_ehd.io.jpk_modulation import modulation_segments
    from afm_ehd.measurements import ForceCurve

    modulus = PowerLaw(3e3, 0.1, 1.0)
    c = synthetic_curve(modulus, SPHERE, frequencies=(1.0, 3.0), indentation=250e-9, deflection_noise=0.1e-9,
                        seed=12)
    d = np.array(c["deflection"])
    for m in modulation_segments(c):
        sl = m.samples
        d[sl] += np.linspace(0.0, 2e-9, sl.stop - sl.start)
    cols = {k: c[k] for k in c.columns}
    cols["deflection"] = d
    cols["force"] = c.metadata.spring_constant * d
    drifting = ForceCurve(cols, c.metadata)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = analyse_curve(drifting, SPHERE, 0.5, indentation=250e-9)
    k = c.metadata.spring_constant
    for r, m in zip(res, modulation_segments(drifting)):
        Et = complex(modulus.complex_modulus(2 * math.pi * r.frequency))
        z = np.array([(r.E - Et).real, (r.E - Et).imag]) / np.sqrt(np.diag(r.E_cov))
        assert np.all(np.abs(z) <= 2), z
        sl = m.samples
        k_tf = _transfer_function(drifting["time"][sl], drifting["base_height"][sl], d[sl], k, m.frequency)
        E_tf = stiffness_to_modulus(k_tf, np.zeros((2, 2)), SPHERE, 250e-9, 0.5)[0]
        assert abs(E_tf - Et) > 0.05 * abs(Et)
