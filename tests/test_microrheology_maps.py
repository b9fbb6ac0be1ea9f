"""Microrheology per map: master curves, power-law and Zener fits through analysis.fitting, parameter maps."""
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from afm_ehd.analysis.fitting import MODELS, ModulusSpectrum, ViscoelasticModel
from afm_ehd.analysis.microrheology import (Indenter, analyse_map, fit_spectrum, master_curve, parameter_maps,
                                            spectrum, synthetic_curve)
from afm_ehd.measurements import ForceMap
from afm_ehd.physics.viscoelasticity import PowerLaw, Zener

SPHERE = Indenter("paraboloid", radius=10e-6)
F = np.array([1.0, 3.0, 10.0, 30.0, 100.0, 300.0])


def _spectrum(model, rel=1e-3, seed=None, quantity="E"):
    E = np.asarray(model.complex_modulus(2 * np.pi * F))
    se_s, se_l = rel * np.abs(E), rel * np.abs(E)
    rng = np.random.default_rng(seed)
    noise = (rng.normal(0, 1, F.size), rng.normal(0, 1, F.size)) if seed is not None else (0.0, 0.0)
    return ModulusSpectrum(F, E.real + se_s * noise[0], E.imag + se_l * noise[1], se_s, se_l, quantity)


def test_model_registered_and_checks_input():
    assert MODELS["viscoelastic"] is ViscoelasticModel
    with pytest.raises(ValueError, match="law must be one of"):
        ViscoelasticModel("maxwell")
    with pytest.raises(ValueError, match="storage_se must be > 0 Pa"):
        ModulusSpectrum([1.0], [1.0], [1.0], [0.0], [1.0])
    with pytest.raises(ValueError, match="equal lengths"):
        ModulusSpectrum([1.0, 2.0], [1.0], [1.0], [1.0], [1.0])


@pytest.mark.parametrize("law,truth", [("power_law", PowerLaw(1.5e3, 0.2, 1.0)),
                                       ("zener", Zener(800.0, 6e3, 0.004))])
def test_noise_free_spectrum_gives_the_parameters(law, truth):
    res = fit_spectrum(_spectrum(truth), law)
    want = {"E0": truth.modulus, "alpha": truth.exponent} if law == "power_law" else \
        {"E_rubbery": truth.rubbery_modulus, "E_glassy": truth.glassy_modulus, "tau": truth.relaxation_time}
    for k, v in want.items():
        assert res.params[k].value == pytest.approx(v, rel=1e-4)  # leastsq stops at ~1e-5 here


def test_power_law_fit_errors_are_calibrated():
    truth = PowerLaw(1.5e3, 0.2, 1.0)
    z = []
    for seed in range(40):
        res = fit_spectrum(_spectrum(truth, 0.02, seed), "power_law", scale_covar=False)  # errors known
        z.append([(res.params["E0"].value - truth.modulus) / res.params["E0"].stderr,
                  (res.params["alpha"].value - truth.exponent) / res.params["alpha"].stderr])
    z = np.abs(np.array(z))
    assert np.mean(z <= 2) >= 0.9


def test_master_curve_means_and_error_bars():
    rows = []
    for c, (gs, gl) in enumerate([(100.0, 10.0), (110.0, 12.0), (90.0, 14.0)]):
        rows.append({"curve": f"c{c}", "ix": c, "iy": 0, "frequency": 10.0, "G_storage": gs, "G_loss": gl,
                     "G_storage_se": 1.0, "G_loss_se": 2.0})
    m = master_curve(pd.DataFrame(rows), "G")
    assert m["n"][0] == 3
    assert m["G_storage"][0] == pytest.approx(100.0)
    assert m["G_storage_se"][0] == pytest.approx(10.0 / math.sqrt(3))  # sample SD 10, n = 3
    assert m["G_loss_se"][0] == pytest.approx(2.0 / math.sqrt(3))
    assert m["G_storage_se_within"][0] == pytest.approx(1.0 / math.sqrt(3))
    with pytest.raises(ValueError, match="quantity must be"):
        master_curve(pd.DataFrame(rows), "K")


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_map_master_curve_fit_and_parameter_maps():
    truth = Zener(1e3, 8e3, 0.005)
    curves = [synthetic_curve(truth, SPHERE, indentation=300e-9, seed=i, index=i, grid_index=(i % 2, i // 2),
                              frequencies=(3.0, 10.0, 30.0, 100.0, 300.0)) for i in range(4)]
    tab = analyse_map(ForceMap(curves, (2, 2)), SPHERE, 0.5, contact_point_height=1e-6)
    assert len(tab.frame) == 20 and not tab.failed
    m = master_curve(tab, "E")
    res = fit_spectrum(spectrum(m, "E", "se_within"), "zener")
    for k, v in {"E_rubbery": 1e3, "E_glassy": 8e3, "tau": 0.005}.items():
        p = res.params[k]
        assert abs(p.value - v) <= 4 * p.stderr, (k, p.value, p.stderr)
    pm = parameter_maps(tab, "zener", "E")
    assert pm["tau"].shape == (2, 2) and not np.ma.is_masked(pm["tau"])
    np.testing.assert_allclose(pm["tau"], 0.005, rtol=0.05)
    # G = E / 3 for nu = 0.5
    g = master_curve(tab, "G")
    np.testing.assert_allclose(g["G_storage"], m["E_storage"] / 3.0, rtol=1e-12)


def test_failing_curve_is_recorded_not_fatal():
    truth = PowerLaw(2e3, 0.15)
    good = synthetic_curve(truth, SPHERE, frequencies=(10.0,), indentation=300e-9, seed=1)
    bad = good.with_metadata(extra={})  # no modulation segments
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tab = analyse_map([good, bad], SPHERE, 0.5, contact_point_height=1e-6)
    assert len(tab.frame) == 1 and len(tab.failed) == 1 and "no modulation segment" in tab.failed[0][1]
