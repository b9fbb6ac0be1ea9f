"""Regenerate the force-curve example set: three colloidal-probe curves at three piezo speeds, and truth.json.

Run from anywhere: ``python example_data/force_curves/make_force_curves.py``.
The curves come from the independent synthetic model of the test suite
(``tests/reference_curves.py``: rigid sphere on a cantilever, rigid Reynolds
drag, closed-form DLVO, a stiff hard core at 1 nm, solved with scipy's Radau
at rtol 1e-10), then measured: white plus AR(1) coloured deflection noise, a
baseline tilt and offset, a cantilever-body drag offset of opposite sign on
approach and retract, the deflection recorded in volts.
"""
import dataclasses
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from reference_curves import Truth, noisy_curve  # noqa: E402

from afm_ehd.io import write_curves  # noqa: E402

SAMPLES_PER_SEGMENT = 1500
NOISE = {"white": 0.05e-9, "coloured": 0.05e-9, "rho": 0.9, "tilt": 0.02, "offset": 5e-9, "body_drag": 0.3e-9,
         "z_offset": 3.7e-6}
#: (file, piezo speed [m/s], seed): the fastest one in the package's CSV layout, to show both
CURVES = [("curve_2um_per_s.h5", 2e-6, 1), ("curve_5um_per_s.h5", 5e-6, 2), ("curve_20um_per_s.csv", 20e-6, 3)]


def main():
    record = {"model": "tests/reference_curves.py (independent of the package's analysis)",
              "noise": NOISE,
              "noise_meaning": {"white": "white deflection noise, standard deviation [m]",
                                "coloured": "AR(1) deflection noise, standard deviation [m]",
                                "rho": "lag-1 correlation of the AR(1) noise [-]", "tilt": "baseline slope [m/m]",
                                "offset": "baseline offset [m]",
                                "body_drag": "cantilever-body drag offset, + on approach, - on retract [m]",
                                "z_offset": "base height of contact, Z_contact [m]"},
              "samples_per_segment": SAMPLES_PER_SEGMENT, "curves": []}
    for name, speed, seed in CURVES:
        base = Truth()
        # keep the number of samples per segment fixed whatever the speed: rate = n v / travel
        rate = SAMPLES_PER_SEGMENT * speed / (base.far + base.push)
        truth = dataclasses.replace(base, speed=speed, rate=rate)
        curve, z_contact = noisy_curve(truth, seed=seed, **NOISE)
        curve = curve.with_metadata(source_file=name, approach_speed=speed, retract_speed=speed)
        path = HERE / name
        write_curves([curve], path, overwrite=True)
        record["curves"].append({"file": name, "seed": seed, "z_contact": z_contact,
                                 "truth": dataclasses.asdict(truth)})
    record["units"] = {"radius": "m", "spring_constant": "N/m", "viscosity": "Pa s", "speed": "m/s",
                       "hamaker": "J", "potential": "V", "debye_length": "m", "temperature": "K",
                       "permittivity": "-", "core": "m (hard-core separation)", "core_stiffness": "N/m",
                       "far": "m (base travel above contact)", "push": "m (base travel below contact)",
                       "rate": "Hz", "sensitivity": "m/V"}
    (HERE / "truth.json").write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
