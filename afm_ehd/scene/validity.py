"""Warning classes: legal scenes that stretch the model, tolerances the numerics cannot meet."""

from .._core.errors import AfmEhdWarning

__all__ = ["ModelValidityWarning", "AccuracyWarning"]


class ModelValidityWarning(AfmEhdWarning):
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


class AccuracyWarning(AfmEhdWarning):
    """A requested tolerance that the numerics cannot meet for this scene.

    The run goes on with the best controls available and its
    ``stats.tolerance`` records what is promised instead (the message names
    the wall parameters and the reachable accuracy). Issued by
    :func:`~afm_ehd.simulate` and :func:`~afm_ehd.linear_response` for thin,
    nearly incompressible layers (nu > 0.49, L < 0.1 sqrt(2 R D_min)) asked
    for better than 2e-4; see ``docs/errors.md``.
    """
