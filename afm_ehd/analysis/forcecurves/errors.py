"""Named errors and warnings of the force-curve analysis (catalogue in docs/errors.md)."""
from __future__ import annotations

from ...measurements.errors import CurveDataError
from ..fitting.errors import UnconstrainedParameterWarning  # noqa: F401 -- raised by the fits of this package

__all__ = ["ContactPointError", "UnconstrainedParameterWarning", "HysteresisWarning"]


class ContactPointError(CurveDataError):
    """No constant-compliance (hard-contact) region: the zero of separation cannot be read off the curve.

    Soft coatings, polymer brushes and gels have no sharp contact point.
    Give the contact base height yourself (``contact=<Z_contact in m>``) or
    leave the zero free (``contact="free"``) so that a force-law fit carries
    a separation offset. Attributes as :class:`CurveDataError`, plus
    ``slope`` (the fitted d(deflection)/d(base height), -1 in hard contact;
    None when there were too few points).
    """

    def __init__(self, curve, message, slope=None):
        super().__init__(curve, "contact", message)
        self.slope = slope


class HysteresisWarning(UserWarning):
    """Approach and retract static force laws still differ after drag removal: the difference is not hydrodynamic."""
