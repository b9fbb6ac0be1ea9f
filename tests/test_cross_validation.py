"""The time-domain solver, the linear-response solver and the modulus analysis agree.

Small-amplitude oscillation (h0/D = 0.01) on the paper's high-frequency
scenes: the G', G'' fitted by :func:`afm_ehd.analysis.complex_modulus` to the
simulated force, after its start-up transient, equal the frequency-domain
linear response within 1 %.
"""
import pytest

import afm_ehd as ae
from afm_ehd.analysis import complex_modulus
from afm_ehd.solvers import linear_response
from afm_ehd.solvers.time_domain import simulate

PROBE, FLUID, WALL = ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6)


# noise-free records: the fit's standard errors (~1e-7 of |G*|) are far below the solver's tolerance (it is off by
# ~1e-4), so the settling test sees the solver's cycle-to-cycle error (chi^2 = 11 at 20 nm, 10 kHz; 14 and 16 with
# 16 and 24 cycles, so not a start-up transient); agreement within 1 % is what is checked
@pytest.mark.filterwarnings("ignore::afm_ehd.errors.TransientWarning")
@pytest.mark.parametrize("gap, frequency", [(5e-9, 1e3), (20e-9, 1e4), (50e-9, 10.0), (10e-9, 100.0)])
def test_time_domain_modulus_matches_linear_response(gap, frequency):
    scene = ae.Scene(PROBE, FLUID, WALL, ae.Oscillation(gap, 0.01 * gap, frequency, cycles=12))
    res = simulate(scene, samples=64)
    fit = complex_modulus(res, frequency=frequency, discard_transient=True)
    lin = linear_response(PROBE, FLUID, WALL, [gap], [frequency]).iloc[0]
    mag = abs(complex(lin.G_storage, lin.G_loss))
    assert abs(fit.G_storage - lin.G_storage) < 1e-2 * mag
    assert abs(fit.G_loss - lin.G_loss) < 1e-2 * mag
    assert fit.cycles_used >= 4
