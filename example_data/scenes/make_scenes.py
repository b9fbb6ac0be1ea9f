"""Regenerate the scene files in this folder from the paper's figure captions (run from the project root).

Each scene is the parameter set of one of the paper's results figures
(Karan, Chakraborty & Chakraborty). The paper gives the salt concentration
nowhere; 1 mM (the authors' code default) is used, as everywhere in afm_ehd.
Approach and recession use the paper's speed V = omega h0 over D + h0 -> D - h0.
"""
import math
import sys
from pathlib import Path

import afm_ehd as ae
from afm_ehd.io.scene_toml import write_scene

HERE = Path(__file__).resolve().parent
TWO_PI = 2 * math.pi


def scenes():
    water, probe = ae.Fluid(1e-3), ae.Sphere(1e-3)
    layer = ae.ElasticLayer(17.5e6, 0.45, 5e-6)
    moderate = (ae.VanDerWaals(1e-21), ae.DoubleLayer(0.1, concentration=1e-3))
    strong = (ae.VanDerWaals(1e-20), ae.DoubleLayer(2.5, concentration=1e-3))
    yield ("representative", "Representative oscillation (paper's figure 'osc'): R = 1 mm, D = 50 nm, h0 = 45 nm,\n"
           "omega = 2 pi rad/s, 5 um layer, E = 17.5 MPa, nu = 0.45, A = 1e-20 J, 100 mV. Two-way coupled.",
           ae.Scene(probe, water, layer, ae.Oscillation.from_paper(50e-9, 45e-9, TWO_PI),
                    (ae.VanDerWaals(1e-20), ae.DoubleLayer(0.1, concentration=1e-3))))
    yield ("approach_strong_coupling", "Representative approach (paper's figure 'app'): omega = 2 pi 1e-2 rad/s,\n"
           "V = omega h0, A = 1e-21 J, 100 mV; the deflection nears D - h0 (strong two-way coupling).",
           ae.Scene(probe, water, layer, ae.Approach(95e-9, 5e-9, TWO_PI * 1e-2 * 45e-9), moderate))
    yield ("recession_strong_coupling", "Representative recession (paper's figure 'rec'): as the approach, reversed.",
           ae.Scene(probe, water, layer, ae.Recession(5e-9, 95e-9, TWO_PI * 1e-2 * 45e-9), moderate))
    yield ("approach_strong_dlvo", "Approach with the paper's 'strong DLVO' (figure 'V_apprec_dlvo'): A = 1e-20 J,\n"
           "psi = 2500 mV (tanh saturates: no longer linear in the potential), omega-hat = 1e-2 Hz.",
           ae.Scene(probe, water, layer, ae.Approach(95e-9, 5e-9, TWO_PI * 1e-2 * 45e-9), strong))
    yield ("high_frequency", "High-frequency low-amplitude oscillation (paper's figure 'hf'): R = 10 um, D = 10 nm,\n"
           "h0 = 1 nm, 1 kHz, 1 um layer, E = 1 MPa, nu = 0.45, mu = 0.1 Pa s, no DLVO, 20 cycles\n"
           "(the start-up transient settles within them).",
           ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                    ae.Oscillation(10e-9, 1e-9, 1e3, cycles=20)))
    yield ("high_frequency_large_amplitude", "High frequency and large amplitude (paper's quasi-steady figures):\n"
           "R = 10 um, D = 50 nm, h0 = 35 nm, 1 kHz, 1 um layer, E = 1 MPa, mu = 0.1 Pa s, 10 cycles.",
           ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6),
                    ae.Oscillation(50e-9, 35e-9, 1e3, cycles=10)))
    yield ("one_way_limit", "The paper's one-way limiting case (figure 'limit'): E = 17.5 GPa keeps the coupling\n"
           "number at 6.6e-3 (<< 1, one-way by the paper's criterion; integrated two-way, as the default preset's limit is 1e-4);\n"
           "semi-infinite (L = 0.5 mm) layer, nu = 0.45, A = 1e-20 J, 2500 mV.",
           ae.Scene(probe, water, ae.ElasticLayer(17.5e9, 0.45, 0.5e-3),
                    ae.Oscillation.from_paper(50e-9, 45e-9, TWO_PI), strong))


if __name__ == "__main__":
    for name, comment, scene in scenes():
        write_scene(scene, HERE / f"{name}.toml", overwrite=True, comment=comment)
        print(f"{name}.toml")
    sys.exit(0)
