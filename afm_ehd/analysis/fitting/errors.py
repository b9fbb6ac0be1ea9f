"""Warnings and errors of the fitting layer (see docs/errors.md)."""
from __future__ import annotations

__all__ = ["IdentifiabilityWarning", "ImplausibleUnitsWarning", "FitModelError"]


class IdentifiabilityWarning(UserWarning):
    """A free parameter the data cannot determine.

    Issued by :func:`~afm_ehd.analysis.fitting.fit` after the fit when the
    scaled Jacobian at the solution is rank-deficient or a free parameter's
    standard error exceeds its resolution scale (see
    :data:`~afm_ehd.analysis.fitting.parameters.PARAMETERS`). The message
    names the parameter and, where one is, the combination the data do
    determine (``E*``, the p-wave modulus ``M`` or ``G``); the result offers
    it with :meth:`FitResult.combination`. Fix the parameter or report the
    combination.
    """


class ImplausibleUnitsWarning(UserWarning):
    """Data whose magnitudes look like a unit slip (gaps in nm instead of m, ...).

    Issued when G* data are built; the fit goes on with the numbers as given.
    """


class FitModelError(RuntimeError):
    """The forward model failed at a parameter set during a fit.

    Raised (``on_model_error="raise"``, the default) when the model leaves
    its range mid-fit -- snap-in, a closed gap -- or at the best-fit values
    even with ``on_model_error="penalise"``.

    Attributes
    ----------
    values : dict
        Parameter values [SI] at which the model failed.
    dataset : str
        Name of the data set whose model failed.
    """

    def __init__(self, message: str, *, values=None, dataset=None):
        super().__init__(message)
        self.values = dict(values or {})
        self.dataset = dataset
