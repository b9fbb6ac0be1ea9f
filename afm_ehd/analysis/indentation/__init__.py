"""Indentation analysis of measured force curves: force vs indentation, contact point, E, adhesion.

From a :class:`~afm_ehd.measurements.ForceCurve` (as read, e.g. from a JPK
or Igor file) to force against tip position (:mod:`.data`), contact-point
estimates for soft samples (:mod:`.contact`), fits of the closed-form laws
of :mod:`afm_ehd.physics.indentation` through :func:`afm_ehd.analysis.fitting.fit`
with the contact point as a fit parameter (:func:`fit_indentation`), and
pull-off force and work of separation from the retract (:mod:`.adhesion`), and
force maps of E, height and adhesion (:mod:`.maps`), and checks of whether an
elastic law fits (approach vs retract, shallow vs deep, drag: :mod:`.checks`), and
E from the non-contact EHD part against E from the indentation (:mod:`.cross_check`).
Sign conventions: :mod:`afm_ehd.measurements.curve`; the indentation is
``delta = contact_point - tip_position``. See docs/indentation.md.
"""
from .adhesion import Adhesion, adhesion
from .contact import CONTACT_METHODS, ContactPointEstimate, estimate_contact_point
from .data import IndentationData, indentation_data, tip_position
from .errors import NoContactError
from .fit import MODEL_ALIASES, approach_speed, fit_indentation, fit_indentation_table, force_indentation
from .maps import IndentationMap, fit_indentation_map
from .checks import IndentationChecks, indentation_checks
from .cross_check import ModulusCrossCheck, modulus_cross_check
from .one_curve import contact_data, drag_modulus_resolution, one_curve_cross_check, split_at_contact

__all__ = ["IndentationData", "indentation_data", "tip_position", "ContactPointEstimate", "estimate_contact_point",
           "CONTACT_METHODS", "Adhesion", "adhesion", "NoContactError", "fit_indentation", "fit_indentation_table",
           "force_indentation", "MODEL_ALIASES", "approach_speed", "IndentationMap", "fit_indentation_map",
           "IndentationChecks", "indentation_checks", "ModulusCrossCheck", "modulus_cross_check",
           "split_at_contact", "one_curve_cross_check", "contact_data", "drag_modulus_resolution"]
