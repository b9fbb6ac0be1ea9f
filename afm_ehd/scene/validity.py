"""The warning class for legal scenes that stretch the model's assumptions."""

__all__ = ["ModelValidityWarning"]


class ModelValidityWarning(UserWarning):
    """A legal scene that stretches an assumption of the model.

    The computation goes on and its result is what the model predicts; the
    warning says which assumption is doubtful and by how much (the message
    carries the offending figure). Issued by

    * :class:`~afm_ehd.Scene` and :func:`~afm_ehd.linear_response` when the
      largest gap over the sphere radius exceeds 0.1 (lubrication) or the
      Womersley number ``rho omega D^2 / mu`` exceeds 0.1 (liquid inertia);
    * :func:`~afm_ehd.simulate` when the peak deflection exceeds 0.1 of the
      contact radius ``sqrt(2 R h_min)`` (or of a layer's thickness, if
      smaller): small strain;
    * a wall's ``deflection`` method when the pressure callable peaks off the
      axis and no ``length_scale`` was given (the estimated grid may miss it).

    Turn it into an error with ``warnings.simplefilter("error",
    ModelValidityWarning)``; see ``docs/errors.md``.
    """
