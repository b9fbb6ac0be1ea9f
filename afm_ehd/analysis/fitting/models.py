"""Fit models registered by name, like the surface-force laws.

A fit model turns parameter values into predictions for one kind of data
and weighted residuals against it. Register a new kind with
:func:`register_model`; :func:`~afm_ehd.analysis.fitting.fit` then accepts
its name. A model class implements :class:`FitModel`:

* ``parameter_names(self)`` -- the base names (keys of
  :data:`~afm_ehd.analysis.fitting.parameters.PARAMETERS`) it reads;
* ``nuisance`` -- the names that belong to each data set (``("offset",)``),
  suffixed with the data set's name in a global fit;
* ``check_data(self, data)`` -- validate/convert the data (raise on bad input);
* ``residual(self, values, data)`` -- weighted residuals ``(model - data) /
  error`` as one 1-D array, ``values`` a dict of base name -> value [SI];
* ``guess(self, data, known)`` -- starting values from the data;
* ``bounds(self, data)`` -- default bounds derived from the data (optional:
  ``{base name: (min, max)}``, e.g. a spring constant within its calibration);
* ``plot(self, axes, data, values)`` -- data, model and residuals on two axes.

Optional hooks (the defaults do nothing):

* ``errors(self, data)`` -- a
  :class:`~afm_ehd.analysis.fitting.error_model.CorrelatedErrors` when the
  data's errors are correlated or carry systematic parts (see
  :mod:`~afm_ehd.analysis.fitting.error_model`); None: independent;
* ``check_result(self, values, stderr, correlations, data)`` -- warnings
  (``UserWarning`` instances naming the parameter) about a converged fit
  whose values the physics of the system makes implausible or the data do
  not constrain; :func:`~afm_ehd.analysis.fitting.fit` issues them and keeps
  their messages in ``FitResult.warnings``.
"""
from __future__ import annotations

__all__ = ["FitModel", "MODELS", "register_model", "get_model"]


class FitModel:
    """Base class of the registered fit models (see module notes)."""

    name = "base"
    nuisance: tuple = ("offset",)
    #: Parameters the model is even in, folded back to their starting sign after a fit (``fit.fold_sign_symmetric``).
    sign_symmetric: tuple = ("psi", "sigma")

    def parameter_names(self) -> tuple:
        raise NotImplementedError

    def check_data(self, data):
        return data

    def residual(self, values: dict, data):
        raise NotImplementedError

    def guess(self, data, known: dict) -> dict:
        return {}

    def bounds(self, data) -> dict:
        return {}

    def plot(self, axes, data, values: dict, label: str = ""):
        raise NotImplementedError

    def errors(self, data):
        return None

    def check_result(self, values: dict, stderr: dict, correlations: dict, data) -> list:
        return []


#: Registered model classes by name.
MODELS: dict[str, type] = {}


def register_model(name: str):
    """Class decorator registering a :class:`FitModel` subclass under ``name``."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"model name must be an identifier string, got {name!r}")

    def deco(cls):
        if not (isinstance(cls, type) and issubclass(cls, FitModel)):
            raise TypeError(f"only FitModel subclasses can be registered, got {cls!r}")
        if name in MODELS and MODELS[name] is not cls:
            raise ValueError(f"a fit model named {name!r} is already registered ({MODELS[name].__name__})")
        cls.name = name
        MODELS[name] = cls
        return cls

    return deco


def get_model(model, **options) -> FitModel:
    """A model instance: ``model`` itself, or the registered class of that name built with ``options``."""
    if isinstance(model, FitModel):
        if options:
            raise TypeError("model options are only accepted with a model name, not with a model instance")
        return model
    if isinstance(model, str):
        if model not in MODELS:
            raise ValueError(f"unknown fit model {model!r}; registered: {sorted(MODELS)}")
        return MODELS[model](**options)
    raise TypeError(f"model must be a FitModel or a registered name, got {type(model).__name__}")
