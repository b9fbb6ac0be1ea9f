"""Slip length from drag data (issue 16: "a fitted slip length from the velocity series").

* :func:`fit_slip` on synthetic drag forces at three speeds with known b and
  Gaussian noise: the estimate lies within 2 standard errors in about 95 %
  of the noise draws (the standard errors are calibrated), for equal slip
  and for one slipping surface;
* :func:`velocity_series` with the exact slip law on force curves from the
  independent generator (tests/reference_curves.py, drag times its own
  closed-form Vinogradova factor): b and mu recovered from noise-free curves
  (a bias check: before the far-speed correction b came out 33 % high), and
  with noise within 2 standard errors (which include each curve's
  contact-point error, correlated over the bins);
* :func:`rigid_drag` with slip against ``simulate`` on a rigid wall.
"""
import dataclasses
import math

import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.analysis.forcecurves import fit_slip, preprocess, rigid_drag, slip_drag, velocity_series
from reference_curves import Truth, noisy_curve, slip_factor

R, MU = 2.5e-6, 1e-3


def _drag_data(b, surfaces, seed, rel=0.02):
    D = np.geomspace(2e-9, 200e-9, 40)
    Dd = np.concatenate([D] * 3)
    v = np.repeat([-2e-6, -5e-6, -10e-6], D.size)
    # the truth from the generator's own closed form, not from the package
    fs = np.array([slip_factor(d, b, 2 if surfaces == "both" else 1) for d in Dd])
    F = -6 * math.pi * MU * R**2 * v * fs / Dd
    se = rel * np.abs(F) + 2e-13
    return Dd, v, F + np.random.default_rng(seed).normal(0.0, se), se


@pytest.mark.parametrize("b, surfaces", [(10e-9, "both"), (20e-9, "one"), (1e-9, "both")])
def test_fit_slip_recovers_b_within_two_standard_errors(b, surfaces):
    z_b, z_mu = [], []
    for seed in range(60):
        fit = fit_slip(*_drag_data(b, surfaces, seed), R, surfaces=surfaces)
        z_b.append((fit.values["slip_length"] - b) / fit.stderr["slip_length"])
        z_mu.append((fit.values["viscosity"] - MU) / fit.stderr["viscosity"])
    z_b, z_mu = np.array(z_b), np.array(z_mu)
    assert abs(z_b[0]) < 2 and abs(z_mu[0]) < 2
    assert np.mean(np.abs(z_b) < 2) >= 0.88 and np.mean(np.abs(z_mu) < 2) >= 0.88
    assert 0.7 < np.std(z_b) < 1.3  # standard errors neither too small nor too large
    # with the viscosity given, only b is fitted and its error shrinks
    fixed = fit_slip(*_drag_data(b, surfaces, 0), R, surfaces=surfaces, viscosity=MU)
    assert abs(fixed.values["slip_length"] - b) < 2 * fixed.stderr["slip_length"] < fit.stderr["slip_length"] * 2
    assert "viscosity" not in fixed.stderr and fixed.values["viscosity"] == MU
    # absolute errors by default (absolute_sigma=True): the data's errors are the errors
    assert fixed.error_model["scale_covar"] is False


def test_fit_slip_tells_one_surface_from_both():
    data = _drag_data(10e-9, "both", 1, rel=0.005)
    right = fit_slip(*data, R, surfaces="both")
    wrong = fit_slip(*data, R, surfaces="one")
    assert right.chisqr < 1.5 * right.result.nfree < wrong.chisqr


def test_fit_slip_and_slip_drag_validate_input():
    D, v, F, se = _drag_data(5e-9, "both", 0)
    with pytest.raises(ValueError, match="surfaces must be one of"):
        fit_slip(D, v, F, se, R, surfaces="wall")
    with pytest.raises(ValueError, match="force_se must be > 0 N"):
        fit_slip(D, v, F, 0 * se, R)
    with pytest.raises(ValueError, match="equal lengths"):
        fit_slip(D[:-1], v, F, se, R)
    with pytest.raises(ValueError, match=r"separation \+ gap_offset must be > 0 m"):
        fit_slip(D, v, F, se, R, gap_offset=-1e-8)
    with pytest.raises(ValueError, match="slip_length must be finite and >= 0 m, got -1e-09"):
        slip_drag(D, v, MU, R, -1e-9)
    with pytest.raises(ValueError, match="slip must be one of"):
        velocity_series([], 1e-9, slip="exact")


def test_rigid_drag_with_slip_matches_the_forward_model():
    V, b = 1e-6, ae.Slip(5e-9, 5e-9)
    res = ae.simulate(ae.Scene(ae.Sphere(10e-6), ae.Fluid(MU), ae.RigidWall(), ae.Approach(200e-9, 20e-9, V),
                               slip=b), tolerance=1e-4)
    F = rigid_drag(res.apex_height, -V, MU, 10e-6, slip=b)
    np.testing.assert_allclose(F, res.force, rtol=1e-4)
    assert np.all(F < rigid_drag(res.apex_height, -V, MU, 10e-6))


def _series(b, surfaces, seed, noise=1.0):
    curves = []
    for j, V in enumerate((2e-6, 5e-6, 10e-6)):
        truth = dataclasses.replace(Truth(), speed=V, viscosity=5e-3, rate=50e3 * V / 5e-6, slip=b,
                                    slip_surfaces=2 if surfaces == "both" else 1)
        c, _ = noisy_curve(truth, 10 * seed + j, white=0.05e-9 * noise, coloured=0.05e-9 * noise)
        curves.append(preprocess(c))
    # the generator's no-slip planes lie at its hard core, 1 nm below the contact zero
    return velocity_series(curves, 2e-9, separation_range=(10e-9, 250e-9), slip=surfaces, gap_offset=Truth().core)


@pytest.mark.parametrize("b, surfaces", [(10e-9, "both"), (20e-9, "one")])
def test_velocity_series_fits_the_slip_length(b, surfaces):
    clean = _series(b, surfaces, 0, noise=1e-4)
    assert clean.slip_model == surfaces
    # what is left (1 % for both, 12 % for one surface) comes from the zero of separation, which the
    # constant-compliance fit places 0.04-0.2 nm lower the faster the curve (a speed-correlated gap error)
    assert clean.slip_length == pytest.approx(b, rel=0.15)
    assert clean.viscosity == pytest.approx(5e-3, rel=0.03)
    noisy = _series(b, surfaces, 0)
    assert abs(noisy.slip_length - b) < 2 * noisy.slip_length_se
    assert abs(noisy.viscosity - 5e-3) < 2 * noisy.viscosity_se
    D = noisy.static.separation
    np.testing.assert_allclose(noisy.drag_slope(D), slip_drag(D, 1.0, noisy.viscosity, Truth().radius,
                                                              noisy.slip_length, surfaces, Truth().core))
