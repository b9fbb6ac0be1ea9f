"""Regenerate example_data/synthetic_dlvo_curve.h5: one synthetic colloidal-probe force curve (run from anywhere).

The curve comes from the test suite's independent model
(``tests/reference_curves.py``, nothing of the package's analysis in it) at
its default truth -- sphere R = 2.5 um on a k = 0.1 N/m cantilever, 5 um/s
approach then retract over 400 nm above and 40 nm below contact, in water
(1 mPa s), DLVO with A = 1e-20 J, psi = 40 mV, Debye length 10 nm
(eps_r = 78.5, T = 298.15 K), a hard core (1e3 N/m) at 1 nm, sampled at
50 kHz (4400 samples per segment) -- measured with its default noise model:
white (0.05 nm) plus AR(1) coloured (0.05 nm, lag-1 correlation 0.9)
deflection noise, baseline tilt 0.02 and offset 5 nm, cantilever-body drag
offset +-0.3 nm on approach/retract, contact at base height 3.7 um, the
deflection stored in volts (50 nm/V); random numbers from
``numpy.random.default_rng(0)``. Written with ``afm_ehd.io.write_curves``;
the result is byte-identical to the committed file on the same versions.
"""
import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from reference_curves import Truth, noisy_curve  # noqa: E402

from afm_ehd.io import write_curves  # noqa: E402

SEED = 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(HERE / "synthetic_dlvo_curve.h5"), help="file to write")
    args = parser.parse_args(argv)
    curve, _ = noisy_curve(Truth(), seed=SEED)
    write_curves([curve], args.output, overwrite=True)
    print(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
