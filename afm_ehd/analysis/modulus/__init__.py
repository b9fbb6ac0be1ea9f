r"""Complex stiffness :math:`G^* = G' + iG''` from recorded drive and force signals.

This package turns a recording of the sphere's apex height above the wall
:math:`h(t)` [m] (the *drive*) and the measured force :math:`F(t)` [N]
(positive = repulsive) into the complex stiffness of the contact at the drive
frequency, with standard errors that hold for white and coloured noise, and
named warnings for every cause of bias it can detect.

Convention
----------
The drive and the force are written, at the drive angular frequency
:math:`\omega = 2\pi f`, as

.. math::

    h(t) = \bar h + \mathrm{Re}\left(\hat h\, e^{i\omega t}\right), \qquad
    F(t) = \bar F + \mathrm{Re}\left(\hat F\, e^{i\omega t}\right),

and the complex stiffness is :math:`G^* = -\hat F / \hat h` [N/m].  The phase
reference is the absolute time origin :math:`t = 0` of the ``time`` array; it
cancels in :math:`G^*`.  Check: for a rigid wall in a Newtonian liquid the
Reynolds force is :math:`F = -(6\pi\mu R^2/D)\,\dot h`, so :math:`G' = 0` and
:math:`G'' = 6\pi\mu R^2\omega/D > 0`: a dissipative response has positive
loss stiffness, an elastic repulsive one positive storage stiffness.

Modules by role
---------------
* :mod:`.harmonic_lstsq` -- harmonic least squares (:func:`fit_harmonics`),
  drive and force from one set of normal equations, model chosen by BIC.
* :mod:`.lockin` -- lock-in demodulation (:func:`demodulate`).
* :mod:`.frequency` -- :func:`estimate_frequency`.
* :mod:`.transients` -- :func:`detect_transient`, the settling test,
  :func:`find_segments` for long recordings.
* :mod:`.stiffness`, :mod:`.table` -- :func:`complex_modulus`,
  :func:`modulus_table`, :func:`segment_table`.
* :mod:`.plots` -- :func:`plot_modulus`, :func:`plot_ellipse`.
* :mod:`.diagnostics` -- the named warnings and residual-spectrum tests;
  :mod:`.recording` -- input formats and instrument coordinates.

All quantities are SI: seconds, hertz, metres, newtons, N/m.
"""

from ._checks import MIN_SAMPLES_PER_CYCLE
from .diagnostics import (AnalysisWarning, ClippingWarning, DriftWarning, FrequencyMismatchWarning,
                          HarmonicsWarning, NonstationaryWarning, PassivityWarning, TransientWarning)
from .frequency import estimate_frequency
from .harmonic_lstsq import fit_harmonics
from .lockin import demodulate
from .plots import plot_ellipse, plot_modulus
from .recording import DEFAULT_COLUMNS
from .results import ComplexModulus, FrequencyEstimate, HarmonicFit, TransientAnalysis
from .stiffness import complex_modulus
from .table import modulus_table, segment_table
from .transients import Segment, detect_transient, find_segments

__all__ = [
    "MIN_SAMPLES_PER_CYCLE",
    "DEFAULT_COLUMNS",
    "HarmonicFit",
    "FrequencyEstimate",
    "TransientAnalysis",
    "ComplexModulus",
    "Segment",
    "fit_harmonics",
    "demodulate",
    "estimate_frequency",
    "detect_transient",
    "find_segments",
    "complex_modulus",
    "modulus_table",
    "segment_table",
    "plot_modulus",
    "plot_ellipse",
    "AnalysisWarning",
    "DriftWarning",
    "HarmonicsWarning",
    "ClippingWarning",
    "FrequencyMismatchWarning",
    "NonstationaryWarning",
    "TransientWarning",
    "PassivityWarning",
]
