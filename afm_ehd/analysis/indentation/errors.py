"""Named errors of the indentation analysis (catalogue in docs/errors.md and docs/indentation.md)."""
from __future__ import annotations

from ...measurements.errors import CurveDataError

__all__ = ["NoContactError"]


class NoContactError(CurveDataError):
    """The segment never reaches contact: its force never leaves the baseline noise for good.

    Raised by the contact-point estimators when the force at the end of the
    approach is not above the baseline by the chosen number of standard
    deviations, or when too few samples lie beyond the estimated contact
    point to fit an indentation law. Attributes as :class:`CurveDataError`,
    plus ``rise`` (how far the end of the segment lies above the baseline
    [N]) and ``noise`` (the baseline's standard deviation [N]).
    """

    def __init__(self, curve, message, rise=None, noise=None):
        super().__init__(curve, "contact_point", message)
        self.rise = rise
        self.noise = noise
