"""The warning class for legal scenes that stretch the model's assumptions."""

__all__ = ["ModelValidityWarning"]


class ModelValidityWarning(UserWarning):
    """A legal scene that stretches an assumption of the model.

    Raised (as a warning) when the gap is not small against the sphere radius
    (lubrication), when the Womersley number is not small (inertia), and by
    the solvers when deflections leave the small-strain range.
    """
