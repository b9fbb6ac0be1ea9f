"""Regenerate the oscillation recordings in this folder and their truth record (run from the project root).

Eighteen dynamic-SFA style recordings: a sphere R = 10 um in a liquid of
viscosity 0.1 Pa s oscillating with amplitude h0 = 0.5 nm near an elastic
half-space (E = 1 MPa, nu = 0.45), at six mean gaps (10 - 300 nm) and three
frequencies (100 Hz, 1 kHz, 10 kHz); 20 cycles of 32 samples each.

Truth: the complex stiffness G* = G' + i G'' of each (gap, frequency) from
``afm_ehd.linear_response`` at the "accurate" preset (relative error 1e-5),
so the force is the steady small-amplitude response
``F(t) = F0 - Re(G* h0 e^{i omega t})`` (no start-up transient). Added, as
instruments add them:

* drift: the drive drifts linearly by 0.2 nm over the record, the force
  baseline by 1 % of |G*| h0;
* harmonics: 2nd and 3rd harmonics of the force, 1 % and 0.3 % of the
  fundamental, random phases;
* coloured noise: AR(1) noise ``n_k = 0.8 n_{k-1} + e_k`` on the force with a
  standard deviation of 2 % of the force amplitude, and white noise of
  0.005 nm on the drive.

All random numbers come from ``numpy.random.default_rng(SEED)``. The
parameters, the noise model and the true G', G'' of every file are written
to ``truth.json``.
"""
import json
import math
from pathlib import Path

import numpy as np

import afm_ehd as ae

HERE = Path(__file__).resolve().parent
SEED = 20261214
RADIUS, VISCOSITY, YOUNG, POISSON = 10e-6, 0.1, 1e6, 0.45
AMPLITUDE = 0.5e-9
GAPS = [10e-9, 20e-9, 40e-9, 80e-9, 160e-9, 300e-9]
FREQUENCIES = [100.0, 1e3, 1e4]
CYCLES, PER_CYCLE = 20, 32
NOISE = {"force_ar1_coefficient": 0.8, "force_noise_over_amplitude": 0.02, "drive_noise_m": 0.005e-9,
         "harmonic_2_over_fundamental": 0.01, "harmonic_3_over_fundamental": 0.003,
         "drive_drift_m": 0.2e-9, "force_drift_over_amplitude": 0.01}


def ar1(rng, n, phi, sigma):
    e = rng.normal(0.0, sigma * math.sqrt(1.0 - phi * phi), n)
    out = np.empty(n)
    out[0] = rng.normal(0.0, sigma)
    for k in range(1, n):
        out[k] = phi * out[k - 1] + e[k]
    return out


def main():
    rng = np.random.default_rng(SEED)
    probe, fluid, wall = ae.Sphere(RADIUS), ae.Fluid(VISCOSITY), ae.ElasticHalfSpace(YOUNG, POISSON)
    table = ae.linear_response(probe, fluid, wall, GAPS, FREQUENCIES, preset="accurate")
    files = []
    for row in table.itertuples():
        f, D = float(row.frequency), float(row.gap)
        G = complex(row.G_storage, row.G_loss)
        n = CYCLES * PER_CYCLE
        t = np.arange(n) / (PER_CYCLE * f)
        span = t[-1]
        amp_F = abs(G) * AMPLITUDE
        phase = np.exp(1j * 2 * np.pi * f * t)
        drive = D + AMPLITUDE * phase.real + NOISE["drive_drift_m"] * t / span
        drive += rng.normal(0.0, NOISE["drive_noise_m"], n)
        force = -(G * AMPLITUDE * phase).real
        for k, key in ((2, "harmonic_2_over_fundamental"), (3, "harmonic_3_over_fundamental")):
            force += NOISE[key] * amp_F * np.cos(k * 2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
        force += NOISE["force_drift_over_amplitude"] * amp_F * t / span
        force += ar1(rng, n, NOISE["force_ar1_coefficient"], NOISE["force_noise_over_amplitude"] * amp_F)
        name = f"gap{D * 1e9:05.0f}nm_f{f:06.0f}Hz.csv"
        with open(HERE / name, "w") as fh:
            fh.write(f"# simulated recording: gap {D:.6g} m, frequency {f:g} Hz; see truth.json\n")
            fh.write("time,apex_height,force\n")
            for a, b, c in zip(t, drive, force):
                fh.write(f"{a:.10g},{b:.10g},{c:.10g}\n")
        files.append({"file": name, "gap": D, "frequency": f, "G_storage": float(row.G_storage),
                      "G_loss": float(row.G_loss), "G_loss_rigid": float(row.G_loss_rigid)})
    truth = {
        "description": __doc__.strip().splitlines()[0],
        "model": {"radius_m": RADIUS, "viscosity_Pa_s": VISCOSITY, "wall": "elastic_half_space",
                  "youngs_modulus_Pa": YOUNG, "poisson_ratio": POISSON, "surface_forces": "none",
                  "truth_from": "afm_ehd.linear_response, preset 'accurate' (relative error 1e-5)"},
        "drive": {"amplitude_m": AMPLITUDE, "cycles": CYCLES, "samples_per_cycle": PER_CYCLE},
        "noise": NOISE, "seed": SEED, "afm_ehd_version": ae.__version__, "files": files,
    }
    (HERE / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    print(f"{len(files)} recordings written to {HERE}")


if __name__ == "__main__":
    main()
