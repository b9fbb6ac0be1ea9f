"""Fit material and surface parameters to measurements with lmfit.

Models are registered by name (:data:`MODELS`; ``"gstar"``: G*(D, f) tables
against :func:`afm_ehd.linear_response`; ``"force_curve"``: approach/retract
curves against :func:`afm_ehd.simulate` on the measured trajectory;
``"force_law"``: static force laws F_s(D) against the registered
surface-force laws; ``"dlvo"``: the same with van der Waals and the double
layer, and its physical checks; ``"slip"``: drag forces against the Navier
slip law; ``"indentation"``: force vs tip position against the closed-form
indentation laws, contact point free; ``"viscoelastic"``: storage and loss moduli spectra against the
power law or the Zener solid). This is the one place that fits: ``analysis.forcecurves``'
``fit_dlvo``, ``fit_force_law`` and ``fit_slip`` and ``analysis.indentation``'s
``fit_indentation`` are thin wrappers over :func:`fit` that return the same :class:`FitResult`. Parameters are lmfit
``Parameters`` named as in :data:`PARAMETERS` (E [Pa], nu, L [m],
viscosity [Pa s], A [J], psi [V], debye_length [m] / concentration [mol/L],
offset [m]). :func:`fit` fits one data set or several sharing parameters
(global fits; per-set offsets are named ``offset_<set>``) and returns a
:class:`FitResult` that keeps lmfit's MinimizerResult and adds plots,
identifiability (which combination of E and nu the data determine) and
optional posterior sampling (``[mcmc]`` extra).

Example
-------
>>> from afm_ehd.analysis.fitting import GStarData, GStarModel, fit, guess_parameters
>>> data = GStarData.from_frame(table)                          # doctest: +SKIP
>>> model = GStarModel(radius=10e-6, wall="half_space")         # doctest: +SKIP
>>> params = guess_parameters(data, model=model, vary=("E", "offset"),
...                           values={"nu": 0.5, "viscosity": 0.1})  # doctest: +SKIP
>>> res = fit(data, params, model=model)                        # doctest: +SKIP
>>> print(res.fit_report())                                     # doctest: +SKIP
"""
from .cache import OperatorCache, sizing_distance
from .curvedata import CurveData
from .data import GStarData
from .dlvo import DLVOModel
from .error_model import CorrelatedErrors
from .errors import (FitModelError, IdentifiabilityWarning, ImplausibleResultWarning, ImplausibleUnitsWarning,
                     UnconstrainedParameterWarning)
from .fit import Dataset, fit, guess_parameters
from .forcecurve import ForceCurveModel
from .forcelaw import ForceLawModel
from .gstar import GStarModel
from .indentation import IndentationModel
from .laws import SurfaceTerms
from .identifiability import Identifiability
from .models import MODELS, FitModel, get_model, register_model
from .parameters import (ALIASES, COMBINATIONS, PARAMETERS, check_parameters, combination_value, fit_name,
                         make_parameters)
from .slip import DragData, SlipModel
from .viscoelastic import ModulusSpectrum, ViscoelasticModel
from .result import FitResult, FitSummary, load_fit

__all__ = [
    "GStarData", "GStarModel", "CurveData", "ForceCurveModel", "ForceLawModel", "DLVOModel", "IndentationModel", "DragData",
    "SlipModel", "SurfaceTerms", "Dataset", "fit", "guess_parameters", "FitResult", "FitSummary", "load_fit",
    "make_parameters", "check_parameters", "PARAMETERS", "COMBINATIONS", "combination_value", "ALIASES", "fit_name",
    "MODELS", "FitModel", "register_model", "get_model", "Identifiability", "CorrelatedErrors",
    "IdentifiabilityWarning", "ImplausibleUnitsWarning", "ImplausibleResultWarning", "UnconstrainedParameterWarning",
    "FitModelError", "OperatorCache", "sizing_distance", "ModulusSpectrum", "ViscoelasticModel",
]
