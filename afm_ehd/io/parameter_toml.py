"""Fit-parameter files: starting values, bounds and constraints of a fit, as TOML.

Schema (``schema = "afm_ehd.parameters"``, ``version = 1``): one table per
parameter under ``[parameters]``, with the fields of an
:class:`lmfit.Parameter`::

    schema = "afm_ehd.parameters"
    version = 1

    [parameters.youngs_modulus]
    value = 1e6          # starting value, in the parameter's SI unit (here Pa)
    vary = true          # optional, default true
    min = 1e3            # optional bounds, default unbounded
    max = 1e9

    [parameters.poisson_ratio]
    value = 0.45
    vary = false

    [parameters.shear_modulus]
    expr = "youngs_modulus / (2 * (1 + poisson_ratio))"   # derived: no value, not varied

A parameter needs a ``value`` unless it has an ``expr``; ``min <= value <=
max``. Errors are :class:`ParameterFileError` (a ``ValueError``) naming the
file, the key path (``parameters.youngs_modulus.min``) and what is allowed.
:func:`to_lmfit` turns the result into :class:`lmfit.Parameters`.
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from ._toml import TomlFileError, load_toml, read_text, toml_key, toml_value, write_text

__all__ = ["SCHEMA", "SCHEMA_VERSION", "FitParameter", "ParameterFileError", "read_parameters",
           "write_parameters", "parameters_from_toml", "parameters_to_toml", "to_lmfit", "from_lmfit"]

SCHEMA = "afm_ehd.parameters"
SCHEMA_VERSION = 1
_FIELDS = ("value", "vary", "min", "max", "expr")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")  # lmfit parameter names are Python identifiers


class ParameterFileError(TomlFileError):
    """A fit-parameter file with a wrong key, a bad value or bad TOML (``path``, ``key``, ``reason``)."""


@dataclass(frozen=True)
class FitParameter:
    """One fit parameter.

    Parameters
    ----------
    name : str
        A Python identifier (lmfit's rule).
    value : float or None
        Starting value, in the parameter's SI unit; None only with ``expr``.
    vary : bool
        Whether the fit varies it (default True; always False with ``expr``).
    min, max : float
        Bounds (default -inf, inf), ``min <= value <= max``.
    expr : str or None
        Constraint expression in the other parameters' names.
    """

    name: str
    value: float | None = None
    vary: bool = True
    min: float = -math.inf
    max: float = math.inf
    expr: str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"name must be a Python identifier (letters, digits, _), got {self.name!r}")
        if not isinstance(self.vary, bool):
            raise TypeError(f"vary must be true or false, got {self.vary!r}")
        for field in ("min", "max"):
            v = getattr(self, field)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
                raise TypeError(f"{field} must be a number (inf allowed), got {v!r}")
            object.__setattr__(self, field, float(v))
        if self.min > self.max:
            raise ValueError(f"min must be <= max = {self.max!r}, got {self.min!r}")
        if self.expr is not None:
            if not isinstance(self.expr, str) or not self.expr.strip():
                raise TypeError(f"expr must be a non-empty string, got {self.expr!r}")
            object.__setattr__(self, "vary", False)
        if self.value is None:
            if self.expr is None:
                raise ValueError("value is needed (a number) unless the parameter has an expr")
            return
        v = self.value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise TypeError(f"value must be a finite number, got {v!r}")
        object.__setattr__(self, "value", float(v))
        if not self.min <= self.value <= self.max:
            raise ValueError(f"value must lie in [min, max] = [{self.min!r}, {self.max!r}], got {self.value!r}")


def parameters_from_mapping(data: Mapping, source: str = "<mapping>") -> dict[str, FitParameter]:
    """``{name: FitParameter}`` from the parsed schema; ParameterFileError naming ``source`` and the key path."""
    if not isinstance(data, Mapping):
        raise ParameterFileError(source, "", f"must be a table, got {type(data).__name__}")
    unknown = sorted(set(data) - {"schema", "version", "parameters"})
    if unknown:
        raise ParameterFileError(source, unknown[0], "unknown key; a parameter file holds [parameters.<name>] "
                                                     "tables (and the header keys schema, version)")
    if "schema" in data and data["schema"] != SCHEMA:
        raise ParameterFileError(source, "schema", f"must be {SCHEMA!r}, got {data['schema']!r}")
    if "version" in data and (isinstance(data["version"], bool) or data["version"] != SCHEMA_VERSION):
        raise ParameterFileError(source, "version", f"this afm_ehd reads parameter schema version "
                                                    f"{SCHEMA_VERSION}, got {data['version']!r}")
    params = data.get("parameters")
    if not isinstance(params, Mapping) or not params:
        raise ParameterFileError(source, "parameters", "missing or empty; give one [parameters.<name>] table "
                                                       f"per parameter with the fields {list(_FIELDS)}")
    out = {}
    for name, table in params.items():
        where = f"parameters.{name}"
        if not isinstance(table, Mapping):
            raise ParameterFileError(source, where, f"must be a table with the fields {list(_FIELDS)}, "
                                                    f"got {table!r}")
        for key in table:
            if key not in _FIELDS:
                raise ParameterFileError(source, f"{where}.{key}", f"unknown field; allowed: {list(_FIELDS)}")
        for key in ("value", "min", "max"):
            if isinstance(table.get(key), str):
                raise ParameterFileError(source, f"{where}.{key}", f"a number in SI units is needed, got the "
                                                                   f"string {table[key]!r}")
        try:
            out[name] = FitParameter(name, **table)
        except (TypeError, ValueError) as exc:
            msg = str(exc)
            key = next((k for k in _FIELDS if msg.startswith(f"{k} ")), None)
            raise ParameterFileError(source, f"{where}.{key}" if key else where, msg) from None
    return out


def parameters_from_toml(text: str, source: str = "<string>") -> dict[str, FitParameter]:
    return parameters_from_mapping(load_toml(text, source, ParameterFileError), source)


def read_parameters(path) -> dict[str, FitParameter]:
    """Read a fit-parameter file (schema in the module docstring)."""
    text, name = read_text(path, ParameterFileError)
    return parameters_from_toml(text, name)


def parameters_to_toml(parameters) -> str:
    """TOML text of ``parameters`` (a mapping or sequence of :class:`FitParameter`)."""
    items = list(parameters.values()) if isinstance(parameters, Mapping) else list(parameters)
    for p in items:
        if not isinstance(p, FitParameter):
            raise TypeError(f"parameters must be FitParameter objects, got {type(p).__name__}")
    lines = ["# afm_ehd fit parameters: values and bounds in each parameter's SI unit.",
             f'schema = "{SCHEMA}"', f"version = {SCHEMA_VERSION}"]
    for p in items:
        lines += ["", f"[parameters.{toml_key(p.name)}]"]
        if p.value is not None:
            lines.append(f"value = {toml_value(p.value)}")
        if p.expr is not None:
            lines.append(f"expr = {toml_value(p.expr)}")
        else:
            lines.append(f"vary = {toml_value(p.vary)}")
        if p.min != -math.inf:
            lines.append(f"min = {toml_value(p.min)}")
        if p.max != math.inf:
            lines.append(f"max = {toml_value(p.max)}")
    return "\n".join(lines) + "\n"


def write_parameters(parameters, path, *, overwrite: bool = False) -> None:
    write_text(path, parameters_to_toml(parameters), overwrite)


def to_lmfit(parameters):
    """:class:`lmfit.Parameters` from ``{name: FitParameter}`` (constraints resolved by lmfit)."""
    import lmfit

    out = lmfit.Parameters()
    items = list(parameters.values()) if isinstance(parameters, Mapping) else list(parameters)
    for p in items:  # plain parameters first: an expr may name any of them
        if p.expr is None:
            out.add(p.name, value=p.value, vary=p.vary, min=p.min, max=p.max)
    for p in items:
        if p.expr is not None:
            out.add(p.name, value=p.value, min=p.min, max=p.max, expr=p.expr)
    return out


def from_lmfit(params) -> dict[str, FitParameter]:
    """``{name: FitParameter}`` from :class:`lmfit.Parameters` (their current values as starting values)."""
    out = {}
    for name, p in params.items():
        expr = p.expr or None
        value = None if expr is not None else float(p.value)
        out[name] = FitParameter(name, value, bool(p.vary) if expr is None else False, float(p.min),
                                 float(p.max), expr)
    return out
