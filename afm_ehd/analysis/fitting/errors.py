"""Warnings and errors of the fitting layer (see docs/errors.md)."""
from __future__ import annotations

__all__ = ["IdentifiabilityWarning", "ImplausibleUnitsWarning", "UnconstrainedParameterWarning",
           "ImplausibleResultWarning", "FitModelError"]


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


class UnconstrainedParameterWarning(UserWarning):
    """A fitted parameter the data do not constrain: its standard error is large, or it trades off with another.

    Issued by the models that know which of their parameters trade off (the
    ``"dlvo"`` and ``"force_law"`` models: a standard error above half the
    value, a correlation beyond 0.995) after
    :func:`~afm_ehd.analysis.fitting.fit`; the messages are also kept in
    :attr:`FitResult.warnings`.

    Attributes
    ----------
    parameter : str
        The parameter (a fit name, e.g. ``A``, ``psi``, ``debye_length``,
        ``offset``; ``"a/b"`` for a pair).
    """

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter


class ImplausibleResultWarning(UserWarning):
    """A fitted value the physics of the system makes implausible, although the fit converged.

    Issued by :func:`~afm_ehd.analysis.fitting.fit` when a free parameter
    ends on one of its bounds (the minimiser was stopped there, so its
    standard error means nothing), and by models that know the system:
    the ``"dlvo"`` model warns about a negative Hamaker constant across one
    liquid between like surfaces (a short-range repulsion the weak-overlap
    double layer misses is absorbed as A < 0) and about a Debye length far
    from the one the stated salt gives. Kept in :attr:`FitResult.warnings`.

    Attributes
    ----------
    parameter : str
        The parameter the warning is about.
    """

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter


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
