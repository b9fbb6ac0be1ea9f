"""Microrheology against the package's forward model through contact (issue 27's "checked against truth").

The recordings are made by :func:`afm_ehd.simulate_contact` (the quasi-static run; on a viscoelastic wall
Lee and Radok's hereditary force on the wall's Prony form, integrated as internal variables) driven by an
:class:`~afm_ehd.scene.IndentationModulation`: a smooth ramp from 10 nm above the wall to a working
indentation of 250 nm, a hold (the indentation relaxes), then a sine of amplitude ``A`` about it.
The apex is prescribed (no cantilever) and the recorded force is the contact's (``run.static_force``:
the film's squeeze drag, which ``run.force`` adds, is a separate correction of the pipeline,
:class:`~afm_ehd.analysis.microrheology.DragCorrection`). The package's estimator
(:func:`~afm_ehd.analysis.modulus.complex_modulus`, drift and start-up transient handled) gives the contact
stiffness k*, :func:`~afm_ehd.analysis.microrheology.stiffness_to_modulus` (paraboloid, the run's working
indentation) E*(omega), compared with the wall's.

Noise-free the only error is the linearisation: the first harmonic of a Hertz force ``C delta^(3/2)``
driven by ``delta0 + A sin`` is ``C' A (1 - (A / delta0)^2 / 32 + ...)``, so E* comes out low by
``(A / delta0)^2 / 32`` (1.25e-5 at A = 5 nm; measured 1.25e-5-1.27e-5 at 1-100 Hz on the Zener wall,
2.8e-6-3.3e-6 at A = 2.5 nm: the ratio is 4). A power-law wall is integrated as its Prony form fitted two
decades either side of the modulation frequency, which differs from the exact E*(omega) by 1.9e-3 there
(within its tolerance POWER_LAW_RTOL = 1e-2): against that Prony form the recovery is again at the
linearisation error.
"""
import math
import warnings

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.microrheology import Indenter, stiffness_to_modulus
from afm_ehd.analysis.modulus import complex_modulus
from afm_ehd.physics.viscoelasticity import POWER_LAW_RTOL, PowerLaw, Zener
from afm_ehd.scene import IndentationModulation
from afm_ehd.solvers.contact_creep import relaxation_of

R, NU, DEPTH = 5e-6, 0.5, 250e-9
PARABOLOID = Indenter("paraboloid", radius=R)
ZENER = Zener(1e3, 8e3, 1.0 / (2.0 * math.pi * 10.0))  # E'' peaks at 10 Hz
POWER = PowerLaw(2e3, 0.2, 1.0)
FREQS = (1.0, 3.0, 10.0, 30.0, 100.0)
#: force noise [N]: 0.1 nm of deflection on a 0.1 N/m cantilever
FORCE_NOISE = 1e-11


def _recording(modulus, f, amplitude=5e-9, cycles=8):
    """(time, apex height, contact force, working indentation, motion) of the last ``cycles`` of the modulation.

    The modulation's start-up transient (the hereditary force of a sine switched on at a settled indentation;
    on the Zener wall about 0.6 of the signal, decaying over tau = 16 ms) is left out with lead-in cycles
    covering 0.2 s (12.6 tau) and at least 2 cycles: analysed from the switch-on, 12 cycles at 10 Hz gave E''
    1.7 % low noise-free, and with noise ``discard_transient`` did not detect it (mean z-score of E'' -1.2 over
    20 seeds)."""
    lead = max(2, math.ceil(0.2 * f))
    m = IndentationModulation(DEPTH, amplitude, f, cycles=lead + cycles, approach_time=0.1, hold_time=0.2)
    scene = ae.Scene(ae.Sphere(R), ae.Fluid(1e-3), ae.ViscoelasticHalfSpace(modulus, NU), m)
    with warnings.catch_warnings():
        # the contact radius shrinks on every down-stroke: the run keeps Lee-Radok's force (Ting's correction is
        # not applied) and says so; its linearisation is the k* = 2 a0 E* / (1 - nu^2) the conversion assumes
        warnings.simplefilter("ignore", ae.AccuracyWarning)
        run = ae.simulate_contact(scene, samples=int(math.ceil(m.duration * f * 64)))
    assert [e.kind for e in run.events] == ["contact"]  # the contact never opens during the modulation
    t = np.asarray(run.time)
    sel = t >= m.modulation_start + lead / f - 1e-9 / f
    return t[sel], np.asarray(run.apex_height)[sel], np.asarray(run.static_force)[sel], \
        float(np.mean(np.asarray(run.indentation)[sel])), m


def _modulus(t, z, force, f, indentation, drift_order=None):
    """E* [Pa] and its (Re, Im) covariance from one recording."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # noise-free: the THD / settling notes of an exact recording
        k = complex_modulus(t, z, force, frequency=f, discard_transient=True, drift_order=drift_order)
    E, cov, *_ = stiffness_to_modulus(k.G, k.covariance, PARABOLOID, indentation, NU)
    return E, cov


def _relative_error(modulus, f, amplitude, truth=None, drift_order=None):
    t, z, F, wi, m = _recording(modulus, f, amplitude)
    assert wi == pytest.approx(DEPTH, rel=1e-12)
    E, _ = _modulus(t, z, F, f, wi, drift_order)
    Et = complex(truth if truth is not None else modulus.complex_modulus(2.0 * math.pi * f))
    return (E - Et) / abs(Et)


def test_zener_recovered_from_the_forward_model_to_the_linearisation_error():
    """10 Hz (omega tau = 1), A / delta0 = 0.02: E* low by (A / delta0)^2 / 32 = 1.25e-5 (measured 1.27e-5)."""
    err = _relative_error(ZENER, 10.0, 5e-9)
    lin = (5e-9 / DEPTH) ** 2 / 32.0
    assert abs(err) < 1.5 * lin, err
    assert -1.5 * lin < err.real < -0.5 * lin  # low, by about that: the linearisation, not something else


@pytest.mark.slow
@pytest.mark.parametrize("f", FREQS)
def test_linearisation_error_scales_with_the_amplitude_squared(f):
    """Zener, 1-100 Hz: the error is (A / delta0)^2 / 32 to a factor 1.5, and quarters when A halves."""
    e1, e2 = (_relative_error(ZENER, f, A) for A in (5e-9, 2.5e-9))
    for A, e in ((5e-9, e1), (2.5e-9, e2)):
        assert abs(e) < 1.5 * (A / DEPTH) ** 2 / 32.0, (A, e)
    assert 3.0 < abs(e1) / abs(e2) < 5.0, (e1, e2)


@pytest.mark.slow
@pytest.mark.parametrize("f", FREQS)
def test_power_law_recovered_to_its_prony_form(f):
    """The run's wall is the Prony form fitted about f. The force drifts by about 5 modulation amplitudes over
    the record (the indentation's power-law relaxation, not a polynomial): with a quintic drift the recovery is
    at the linearisation error (1.2e-5 measured); with the drift degree BIC picks noise-free, 1.4e-5-1.2e-4
    (largest at 1 Hz). Against the exact power law: within the fit's own tolerance (1.9e-3 measured)."""
    m = IndentationModulation(DEPTH, 5e-9, f)
    prony = relaxation_of(ae.ViscoelasticHalfSpace(POWER, NU), m).complex_modulus(2.0 * math.pi * f)
    err = _relative_error(POWER, f, 5e-9, truth=prony, drift_order=5)
    assert abs(err) < 1.5 * (5e-9 / DEPTH) ** 2 / 32.0, err
    assert abs(_relative_error(POWER, f, 5e-9, truth=prony)) < 2e-4
    assert abs(_relative_error(POWER, f, 5e-9)) < POWER_LAW_RTOL


@pytest.mark.slow
@pytest.mark.parametrize("modulus", [ZENER, POWER], ids=["zener", "power_law"])
def test_noisy_forward_recordings_within_2_se_in_90_percent(modulus):
    """White force noise (1e-11 N) on the forward model's recordings, 20 seeds x 5 frequencies: E', E'' against
    the wall's exact E*(omega) within 2 SE in >= 90 % of the 200 components, no frequency biased (mean z-score
    within 4 / sqrt(20)), and the SE a fair one (RMS z-score 0.7-1.3)."""
    z = []
    for f in FREQS:
        t, zh, F, wi, _ = _recording(modulus, f)
        Et = complex(modulus.complex_modulus(2.0 * math.pi * f))
        zf = []
        for seed in range(20):
            rng = np.random.default_rng(1000 * int(f) + seed)
            E, cov = _modulus(t, zh, F + rng.normal(0.0, FORCE_NOISE, F.size), f, wi)
            zf.append(np.array([(E - Et).real, (E - Et).imag]) / np.sqrt(np.diag(cov)))
        z.append(zf)
    z = np.array(z)  # (frequency, seed, component)
    frac = float(np.mean(np.abs(z) <= 2.0))
    assert frac >= 0.9, frac
    assert np.all(np.abs(z.mean(axis=1)) < 4.0 / math.sqrt(20)), z.mean(axis=1)
    rms = float(np.sqrt(np.mean(z**2)))
    assert 0.7 < rms < 1.3, rms


def test_indentation_modulation_motion():
    """Z(t): 10 nm above the wall at t = 0, -depth (at rest) at the end of the ramp and through the hold, then
    the sine; the velocity is dZ/dt (central differences); a contact that would open is refused by name."""
    m = IndentationModulation(DEPTH, 5e-9, 10.0, cycles=3, approach_time=0.1, hold_time=0.2)
    assert float(m.apex_height(0.0)) == 10e-9 and m.duration == pytest.approx(0.6, rel=1e-15)
    assert float(m.apex_height(0.1)) == pytest.approx(-DEPTH, rel=1e-15) and float(m.apex_velocity(0.1)) == 0.0
    t = np.linspace(0.0, m.duration, 2001)[1:-1]
    t = t[np.min(np.abs(t[:, None] - np.array([0.1, 0.3])[None, :]), axis=1) > 1e-4]  # the kinks of the velocity
    h = 1e-7
    fd = (m.apex_height(t + h) - m.apex_height(t - h)) / (2 * h)
    np.testing.assert_allclose(m.apex_velocity(t), fd, rtol=0, atol=1e-6 * m.max_speed)
    np.testing.assert_allclose(m.apex_height(0.3 + np.array([0.025, 0.075])), [-DEPTH + 5e-9, -DEPTH - 5e-9],
                               rtol=0, atol=1e-20)
    assert m.min_gap == -(DEPTH + 5e-9) and m.characteristic_frequency == 10.0
    with pytest.raises(ValueError, match="amplitude must be < depth"):
        IndentationModulation(5e-9, 5e-9, 10.0)
    with pytest.raises(ValueError, match="hold_time"):
        IndentationModulation(DEPTH, 5e-9, 10.0, hold_time=-1.0)
