"""DLVO fit of a static force law: Hamaker constant, surface potential(s), Debye length, offset.

A thin wrapper over :func:`afm_ehd.analysis.fitting.fit` with the
``"dlvo"`` model (:class:`~afm_ehd.analysis.fitting.DLVOModel`, where the
model, what the data cannot tell apart and the physical checks are
described): it takes the starting values under the physics names
(``hamaker``, ``potential``, ...) and returns the fitting layer's
:class:`~afm_ehd.analysis.fitting.FitResult`, whose parameters carry the fit
names (``A``, ``psi``, ``debye_length``, ``offset``; see
:data:`~afm_ehd.analysis.fitting.ALIASES`) and a tied ``concentration``
[mol/L] with its propagated error.

Standard errors: the law's error model (``errors="model"``): lmfit's
covariance, scaled by the reduced chi-square, inflated by the noise
correlation length (the larger of the fit residual's and the law's own
baseline estimate), plus the propagated systematic errors the law carries
(baseline coefficients, viscosity, radius, zero, drag model), which do not
average out over points.
"""
from __future__ import annotations

import warnings

import numpy as np

from ...physics.constants import (AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, ROOM_TEMPERATURE, VACUUM_PERMITTIVITY,
                                  WATER_PERMITTIVITY)
from ...physics.surface_forces import DoubleLayer, VanDerWaals
from ..fitting import DLVOModel, fit, fit_name, guess_parameters
from .laws import StaticForceLaw

__all__ = ["fit_dlvo", "dlvo_force"]

_FIXABLE = ("A", "psi", "debye_length", "offset")


def dlvo_force(separation, radius, hamaker, potential, debye_length, offset=0.0, *, probe_potential=None,
               temperature=ROOM_TEMPERATURE, relative_permittivity=WATER_PERMITTIVITY):
    """DLVO force [N] of the model above at separations [m] (gap ``D + offset`` must be > 0)."""
    gap = np.asarray(separation, dtype=float) + offset
    psi = potential if probe_potential is None else (probe_potential, potential)
    edl = DoubleLayer(psi, debye_length=debye_length, temperature=temperature,
                      relative_permittivity=relative_permittivity)
    return VanDerWaals(hamaker).derjaguin_force(gap, radius) + edl.derjaguin_force(gap, radius)


def fit_dlvo(law: StaticForceLaw, *, hamaker: float = 1e-20, potential: float = 0.05, debye_length: float = 10e-9,
             offset: float = 0.0, concentration: float | None = None, probe_potential: float | None = None,
             salt: float | None = None, fix=(), separation_range=None, temperature: float = ROOM_TEMPERATURE,
             relative_permittivity: float = WATER_PERMITTIVITY, errors: str = "model", warn: bool = True):
    """Fit the DLVO model to a static force law.

    Parameters
    ----------
    law : StaticForceLaw
        From :func:`static_law` (or binned / a velocity series).
    hamaker, potential, debye_length, offset : float
        Starting values [J, V, m, m]. ``potential`` is the wall's (and, if
        symmetric, the probe's) surface potential.
    concentration : float, optional
        Salt concentration [mol/L]: fixes the Debye length from it.
    probe_potential : float, optional
        Asymmetric case: the probe's potential [V], held fixed (the data
        constrain only the product of the two tanh factors); the fitted
        wall potential is then ``psi_wall``.
    salt : float, optional
        The salt concentration the solution was made with [mol/L]: a free
        Debye length far from the one it gives is flagged
        (:class:`~afm_ehd.analysis.fitting.ImplausibleResultWarning`).
    fix : iterable of str
        Parameters held at their starting values, by fit name or physics
        name (``"A"``/``"hamaker"``, ``"psi"``/``"potential"``,
        ``"debye_length"``, ``"offset"``). A law whose zero was left free
        must not fix ``offset`` (ValueError).
    separation_range : (float, float), optional
        Fit only D in this range [m].
    temperature, relative_permittivity : float
        Of the liquid [K, -].
    errors : {"model", "independent"}
        See :func:`~afm_ehd.analysis.fitting.fit`.
    warn : bool
        Issue the fit's warnings (they are kept in ``result.warnings``
        either way).

    Returns
    -------
    FitResult
        Values and standard errors under ``A``, ``psi`` (or ``psi_wall``),
        ``debye_length``, ``offset``; ``result.params["concentration"]`` is
        the salt concentration the Debye length implies [mol/L].
    """
    if not isinstance(law, StaticForceLaw):
        raise TypeError(f"law must be a StaticForceLaw, got {type(law).__name__}")
    if isinstance(fix, str):
        fix = (fix,)
    fixed = set()
    for name in fix:
        try:
            fn = fit_name(name)
        except ValueError:
            fn = None
        if fn not in _FIXABLE:
            raise ValueError(f"fix holds {name!r}; allowed: hamaker (A), potential (psi), debye_length, offset")
        fixed.add(fn)
    if law.zero.startswith("free") and "offset" in fixed:
        raise ValueError(f"curve {law.curve}: its zero of separation was left free, so the offset must be fitted; "
                         "remove 'offset' from fix")
    if concentration is not None:
        debye_length = DoubleLayer(0.0, concentration=concentration, temperature=temperature,
                                   relative_permittivity=relative_permittivity).debye_length
        fixed.add("debye_length")
    two = probe_potential is not None
    model = DLVOModel(two_potentials=two, salt=salt, temperature=temperature,
                      relative_permittivity=relative_permittivity, separation_range=separation_range)
    psi_name = "psi_wall" if two else "psi"
    values = {"A": {"value": hamaker, "vary": "A" not in fixed},
              psi_name: {"value": potential, "vary": "psi" not in fixed},
              "debye_length": {"value": debye_length, "vary": "debye_length" not in fixed},
              "offset": {"value": offset, "vary": "offset" not in fixed}}
    if two:
        values["psi_probe"] = {"value": probe_potential, "vary": False}
    params = guess_parameters(law, model=model, vary=(), values=values)
    with warnings.catch_warnings():
        if not warn:
            warnings.simplefilter("ignore")
        # identifiability=False: the model's own UnconstrainedParameterWarnings say what the data leave open
        result = fit(law, params, model=model, errors=errors, identifiability=False)
    # the salt concentration the Debye length implies, added after the fit: a tied parameter inside it would
    # send every model evaluation through lmfit's expression evaluator (a third of the fit's time)
    k = relative_permittivity * VACUUM_PERMITTIVITY * BOLTZMANN * temperature / (
        2.0 * ELEMENTARY_CHARGE ** 2 * 1000.0 * AVOGADRO)
    lam = result.params["debye_length"]
    result.params.add("concentration", expr=f"{k!r} / debye_length**2")
    c = result.params["concentration"]
    c.stderr = 2.0 * c.value * lam.stderr / lam.value if lam.vary and lam.stderr is not None else None
    return result
