"""Fit the parameters of any surface-force law(s) to a static force law (Derjaguin, sphere on a plane).

A thin wrapper over :func:`afm_ehd.analysis.fitting.fit` with the
``"force_law"`` model (:class:`~afm_ehd.analysis.fitting.ForceLawModel`):
the model is the sum of the laws' closed-form Derjaguin forces at the gap
``D + offset``,

    F(D) = sum_i law_i.derjaguin_force(D + offset, R),

so every law registered in :data:`afm_ehd.physics.surface_forces.SURFACE_FORCES`
(van der Waals, double layer, hydration, solvation, polymer brush) can be
fitted, alone or combined. The laws are given as a template: their current
values are the starting values and hold the parameters that are not
varied; ``vary`` names what is fitted, by the law's field names
(``"hydration.decay_length"``, or ``"decay_length"`` with a single law) or
by fit names (``"hydration_decay_length"``, ``"A"``; see
:data:`~afm_ehd.analysis.fitting.ALIASES`). Standard errors follow the
law's error model, as for :func:`~afm_ehd.analysis.forcecurves.fit_dlvo`.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ...physics import _checks
from ...physics._checks import shown as _shown
from ...physics.constants import ROOM_TEMPERATURE, WATER_PERMITTIVITY
from ...physics.surface_forces import DoubleLayer, VanDerWaals, validate_surface_forces
from ..fitting import ForceLawModel, fit, fit_name, guess_parameters
from ..fitting.laws import GENERIC_SEPARATOR
from .laws import StaticForceLaw

__all__ = ["fit_force_law", "force_law_force", "fitted_laws"]


def force_law_force(laws, separation, radius, offset=0.0):
    """Sum of the laws' Derjaguin forces [N] at separations [m] (gap ``D + offset`` must be > 0)."""
    gap = np.asarray(separation, dtype=float) + offset
    return sum(np.asarray(f.derjaguin_force(gap, radius), dtype=float) for f in validate_surface_forces(laws, "laws"))


def fitted_laws(result, dataset=0) -> tuple:
    """The surface-force law objects at the best fit of a force-law fit (:func:`fit_force_law`, ``fit_dlvo``).

    Parameters
    ----------
    result : FitResult
    dataset : int
        Which data set of a global fit.
    """
    ds = result.datasets[dataset]
    if not isinstance(ds.model, ForceLawModel):
        raise TypeError(f"data set {dataset} was fitted with {ds.model!r}, not a force-law model")
    values = {b: result.values[g] for b, g in ds.mapping().items()}
    return ds.model.terms.build(values)


def _template_values(laws):
    """(model options, {fit name: start value}, {alias: fit name}) of a template of laws."""
    names, values, choices, options = [], {}, {}, {}
    screening, two, temperature, permittivity = "debye_length", False, ROOM_TEMPERATURE, WATER_PERMITTIVITY
    for f in laws:
        names.append(f.name)
        if isinstance(f, DoubleLayer):
            screening = f._given if f._given in ("debye_length", "concentration") else "debye_length"
            two = isinstance(f.potential, tuple)
            temperature, permittivity = f.temperature, f.relative_permittivity
            if two:
                values["psi_probe"], values["psi_wall"] = (float(p) for p in f.potential)
                choices.update({"double_layer.probe_potential": "psi_probe", "double_layer.wall_potential": "psi_wall"})
            else:
                values["psi"] = float(f.potential)
                choices["double_layer.potential"] = "psi"
            values[screening] = float(getattr(f, screening))
            choices[f"double_layer.{screening}"] = screening
            continue
        if isinstance(f, VanDerWaals):  # (not the retarded law: its fit names are generic)
            values["A"] = float(f.hamaker)
            choices["van_der_waals.hamaker"] = "A"
            continue
        settings = {}
        for fld in dataclasses.fields(f):
            if not fld.init:
                continue
            v = getattr(f, fld.name)
            if fld.default is dataclasses.MISSING and fld.default_factory is dataclasses.MISSING:
                key = f"{f.name}{GENERIC_SEPARATOR}{fld.name}"
                values[key] = float(v)
                choices[f"{f.name}.{fld.name}"] = key
            else:
                settings[fld.name] = v
        if settings:
            options[f.name] = settings
    if len(laws) == 1:
        choices.update({k.partition(".")[2]: v for k, v in list(choices.items())})
    opts = dict(surface_forces=tuple(names), screening=screening, two_potentials=two, temperature=temperature,
                relative_permittivity=permittivity, law_options=options or None)
    return opts, values, choices


def _accepts(model, key, values) -> bool:
    """Whether the model's laws accept the parameter ``key`` at minus its starting value."""
    trial = {**values, key: -values[key]}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.terms.build(trial)
        return True
    except (TypeError, ValueError):
        return False


def fit_force_law(template, law: StaticForceLaw, vary, *, offset: float = 0.0, separation_range=None,
                  errors: str = "model", warn: bool = True):
    """Fit chosen parameters of surface-force law(s) to a static force law.

    Parameters
    ----------
    template : surface-force law or sequence of laws
        E.g. ``Hydration(1e7, 0.3e-9)`` or ``(VanDerWaals(1e-20),
        Solvation(1e7, 0.4e-9, 0.5e-9))``; their values are the starting
        values and hold every parameter not varied.
    law : StaticForceLaw
        The measured static force law (:func:`static_law`, binned, ...).
    vary : str or iterable of str
        Parameters to fit: ``"law.parameter"`` (``"hydration.decay_length"``),
        with a single law the bare field name (``"decay_length"``), or the
        fit name (``"hydration_decay_length"``, ``"A"``, ``"psi"``);
        ``"offset"`` fits the zero of separation. A law whose zero was left
        free must vary ``"offset"`` (ValueError otherwise). Fields with a
        default (temperature, the number of brushes) are settings and are
        not fitted.
    offset : float
        Starting (or fixed) zero shift [m]: the gap is ``D + offset``.
    separation_range : (float, float), optional
        Fit only D in this range [m].
    errors : {"model", "independent"}
        See :func:`~afm_ehd.analysis.fitting.fit`.
    warn : bool
        Issue the fit's warnings (:class:`UnconstrainedParameterWarning` for
        parameters whose standard error exceeds half their value -- the
        offset: half the smallest fitted separation -- or that correlate
        beyond 0.995); they are kept in ``result.warnings`` either way.

    Returns
    -------
    FitResult
        Under the fit names (``hydration_decay_length``, ``A``, ...).

    Raises
    ------
    TypeError
        ``law`` is not a StaticForceLaw, or the template holds no surface-force laws.
    ValueError
        An unknown parameter in ``vary`` (listing the allowed ones), nothing
        to vary, fewer than 3 points, or a non-positive ``force_se``.
    """
    if not isinstance(law, StaticForceLaw):
        raise TypeError(f"law must be a StaticForceLaw, got {type(law).__name__}")
    laws = validate_surface_forces(template, "template")
    if not laws:
        raise ValueError("template must hold at least one surface-force law")
    offset = _checks.real_number("offset", offset)
    opts, values, choices = _template_values(laws)
    if isinstance(vary, str):
        vary = (vary,)
    free = set()
    allowed = sorted(set(choices) | set(values) | {"offset"})
    for name in vary:
        if name == "offset" or name in values:
            free.add(name)
            continue
        if isinstance(name, str) and name in choices:
            free.add(choices[name])
            continue
        try:
            fn = fit_name(name) if isinstance(name, str) else None
        except ValueError:
            fn = None
        if fn not in values:
            raise ValueError(f"vary holds {_shown(name)}, not a parameter of these laws; allowed: {allowed}")
        free.add(fn)
    if not free:
        raise ValueError("vary is empty: name at least one parameter to fit")
    if law.zero.startswith("free") and "offset" not in free:
        raise ValueError(f"curve {law.curve}: its zero of separation was left free, so the offset must be fitted; "
                         "add 'offset' to vary")
    D = law.separation
    if separation_range is not None:
        D = D[(D >= separation_range[0]) & (D <= separation_range[1])]
    if D.size and not np.all(D + offset > 0):
        raise ValueError(f"offset = {_shown(offset)} m makes the gap D + offset <= 0 at D = {float(D.min()):.3g} m")
    model = ForceLawModel(**opts, separation_range=separation_range)
    specs = {k: {"value": v, "vary": k in free} for k, v in values.items()}
    for k, spec in specs.items():
        # a law parameter the law refuses below zero (a decay length, a pressure amplitude) is bounded there, so
        # the minimiser never steps into values the law rejects
        if spec["value"] > 0 and not _accepts(model, k, values):
            spec["min"] = 0.0
    specs["offset"] = {"value": offset, "vary": "offset" in free}
    params = guess_parameters(law, model=model, vary=(), values=specs)
    with warnings.catch_warnings():
        if not warn:
            warnings.simplefilter("ignore")
        # identifiability=False: the model's own UnconstrainedParameterWarnings say what the data leave open
        return fit(law, params, model=model, errors=errors, on_model_error="penalise",
                   identifiability=False)
