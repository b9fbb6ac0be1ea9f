"""Parameters in SI for the user, of order one for the minimiser.

lmfit works on SI values badly: it zeroes internal values below 1e-15 (a
Hamaker constant of 1e-20 J starts at 0), takes bounds closer than 1e-13
for equal ("min == max"), and its one-sided bound transforms and
finite-difference steps have absolute offsets of order one. So
:func:`~afm_ehd.analysis.fitting.fit` minimises over scaled copies
``theta / s`` -- ``s`` the starting value's magnitude, or the parameter's
typical size (:data:`TYPICAL`) when it starts at 0 -- and converts the
result back: values, standard errors, correlations, covariance and the
tied (``expr``) parameters, whose errors are propagated by lmfit in SI.
"""
from __future__ import annotations

import copy

import lmfit
import numpy as np

from .parameters import _base_name

__all__ = ["Scaling", "TYPICAL"]

#: Typical magnitude of each parameter [its unit], used as scale when it starts at 0.
TYPICAL = {"E": 1e6, "nu": 1.0, "L": 1e-6, "viscosity": 1e-3, "A": 1e-20, "psi": 0.01, "psi_probe": 0.01,
           "psi_wall": 0.01, "debye_length": 1e-8, "concentration": 1e-3, "offset": 1e-9,
           "spring_constant": 0.1, "slip_length": 1e-9,
           "contact_point": 1e-6, "baseline": 1e-10, "W": 1e-3,
           "fluidity": 0.1}


class Scaling:
    """Map between the user's SI Parameters and the minimiser's scaled ones.

    Parameters
    ----------
    params : lmfit.Parameters
        The user's parameters (not modified).
    """

    def __init__(self, params: lmfit.Parameters):
        # A copy, so that neither the evaluations (which write values into it when parameters are tied)
        # nor a user changing their Parameters after the fit reach the results built from it.
        self.user = copy.deepcopy(params)
        # Tied parameters need lmfit's expression evaluator on every evaluation; without them the SI
        # values are plain arithmetic (see to_si).
        self._tied = any(p.expr is not None for p in params.values())
        self._bounds = {name: (p.min, p.max) for name, p in self.user.items() if p.expr is None}
        self.scales = {}
        self.internal = lmfit.Parameters()
        for name, p in params.items():
            if p.expr is not None:
                continue
            base = _base_name(name)
            # nu and other O(1) parameters keep their units (their bounds are meaningful as given)
            s = 1.0 if base == "nu" else (abs(p.value) if p.value != 0 else TYPICAL.get(base, 1.0))
            self.scales[name] = s
            self.internal.add(name, value=p.value / s, vary=p.vary, min=p.min / s, max=p.max / s)

    def to_si(self, internal_values: dict) -> dict:
        """SI values of every parameter (tied ones evaluated) for internal values."""
        if self._tied:
            for name, s in self.scales.items():
                self.user[name].value = internal_values[name] * s
            return dict(self.user.valuesdict())
        # Called on every model evaluation: the floating-point operations of the branch above (lmfit's
        # value setter clips to the bounds, valuesdict() converts to float), without setting attributes
        # of Parameter objects and reading them back. Same keys in the same order (every parameter is
        # scaled when none is tied).
        out = {}
        bounds = self._bounds
        for name, s in self.scales.items():
            v = internal_values[name] * s
            lo, hi = bounds[name]
            if v > hi:
                v = hi
            elif v < lo:
                v = lo
            out[name] = float(v)
        return out

    def si_result(self, result):
        """lmfit's MinimizerResult converted to SI in place (values, stderr, correl, covar, init values).

        Each converted attribute is rebound to a new object, none is written into, so a shallow copy of
        a result can be converted without changing the original.
        """
        params = copy.deepcopy(self.user)
        ip = result.params
        for name, s in self.scales.items():
            params[name].value = ip[name].value * s
            params[name].init_value = self.user[name].value if ip[name].init_value is None else ip[name].init_value * s
            params[name].stderr = None if ip[name].stderr is None else ip[name].stderr * s
            params[name].correl = None if ip[name].correl is None else dict(ip[name].correl)
        for p in params.values():
            if p.expr is not None:
                p.stderr = None
        names = list(result.var_names)
        sv = np.array([self.scales[n] for n in names])
        if getattr(result, "covar", None) is not None:
            result.covar = result.covar * np.outer(sv, sv)
            if result.errorbars:
                result.uvars = params.create_uvars(covar=result.covar)  # propagates errors to expr parameters
        result.init_vals = [v * s for v, s in zip(result.init_vals, sv)]
        result.init_values = {n: v * self.scales.get(n, 1.0) for n, v in (result.init_values or {}).items()}
        result.params = params
        return result

    def to_internal(self, values: dict) -> dict:
        """Internal values for SI ``values`` of the free parameters."""
        return {n: values[n] / s for n, s in self.scales.items() if n in values}

    def scale_of(self, name: str) -> float:
        return self.scales.get(name, 1.0)
