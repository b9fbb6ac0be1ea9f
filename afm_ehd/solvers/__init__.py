"""Solvers: time domain (:func:`simulate`), linear response (:func:`linear_response`), static contact (:func:`contact_curve`)."""
from .asymptotes import approach_force_first_order
from .contact import ContactCurve, ContactState, ContactStats, PullOff, contact_curve, contact_state
from .contact_time import ContactEvent, ContactRun, simulate_contact
from .layer_indentation import ExactLayerIndentation  # also registers INDENTATION_LAWS["exact_layer"]
from ._setup import WallOperatorCache
from .errors import ConvergenceError, GapClosedError, OutsideModelError, SnapInError, SnapOffError
from .linear_response import (characteristic_distance, linear_response, master_curves, weak_coupling_distance,
                              weak_coupling_storage)

__all__ = ["linear_response", "characteristic_distance", "master_curves", "weak_coupling_storage",
           "weak_coupling_distance", "approach_force_first_order",
           "contact_curve", "contact_state", "ContactCurve", "ContactState", "ContactStats", "PullOff",
           "simulate_contact", "ContactRun", "ContactEvent", "ExactLayerIndentation",
           "WallOperatorCache", "OutsideModelError", "SnapInError", "SnapOffError", "GapClosedError", "ConvergenceError"]
