r"""Microrheology in contact: G'(f), G''(f) and E'(f), E''(f) in pascals from modulation recordings.

A probe indents the sample to a working indentation and the base is then
modulated sinusoidally at a series of frequencies (JPK "microrheology"
force maps; read them with :func:`afm_ehd.io.read_curves`, which gives
:class:`~afm_ehd.measurements.ForceCurve` segments of kind ``modulation``).
This package turns each modulation segment into the complex contact
stiffness [N/m] with the package's estimator
(:func:`afm_ehd.analysis.modulus.complex_modulus`), corrects it for the
piezo's lag (measured on a hard reference) and the hydrodynamic drag
(measured b(h) or the sphere-wall drag model), converts it to Young's and
shear complex moduli in Pa for paraboloid, sphere, cone and pyramid
contacts (Alcaraz et al. 2003) with the bottom-effect correction
(Dimitriadis et al. 2002), and warns where a result is an artefact.
Per map it builds master curves with error bars and fits power-law and
Zener models through :mod:`afm_ehd.analysis.fitting` (model
``"viscoelastic"``), with maps of the fitted parameters.

Modules by role
---------------
* :mod:`.segment` -- :func:`analyse_curve`, :class:`SegmentModulus`, the warnings;
* :mod:`.corrections` -- :class:`PiezoLag`, :func:`piezo_lag_from_reference`, :class:`DragCorrection`;
* :mod:`.contact` -- :class:`Indenter`, :func:`stiffness_to_modulus`, :func:`bottom_effect`;
* :mod:`.indentation` -- :func:`contact_point` (working indentation from the approach);
* :mod:`.maps` -- :func:`analyse_map`, :func:`master_curve`, :func:`fit_spectrum`, :func:`parameter_maps`;
* :mod:`.synthetic` -- :func:`synthetic_curve` (the linearised contact, for tests).
"""
from .contact import SHAPES, Indenter, bottom_effect, contact_radius, stiffness_to_modulus
from .corrections import DragCorrection, PiezoLag, piezo_lag_from_reference
from .indentation import ContactPoint, contact_point
from .segment import (IndentationRangeWarning, MicrorheologyWarning, NegativeStorageWarning, PhaseRangeWarning,
                      SegmentModulus, analyse_curve)
from .maps import MicrorheologyTable, analyse_map, fit_spectrum, master_curve, parameter_maps, plot_master, spectrum
from .synthetic import contact_stiffness, synthetic_curve

__all__ = ["SHAPES", "Indenter", "bottom_effect", "contact_radius", "stiffness_to_modulus", "DragCorrection",
           "PiezoLag", "piezo_lag_from_reference", "ContactPoint", "contact_point", "SegmentModulus",
           "analyse_curve", "MicrorheologyWarning", "NegativeStorageWarning", "PhaseRangeWarning",
           "IndentationRangeWarning", "contact_stiffness", "synthetic_curve", "MicrorheologyTable", "analyse_map",
           "fit_spectrum", "master_curve", "parameter_maps", "plot_master", "spectrum"]
