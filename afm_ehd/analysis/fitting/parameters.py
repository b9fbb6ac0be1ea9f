"""Fit parameters: names, units, default bounds and combinations.

Every fit is driven by an :class:`lmfit.Parameters` object; each parameter
can be free, fixed (``vary=False``), bounded (``min``, ``max``) or tied
(``expr``). The names are those of :data:`PARAMETERS`:

================  =====  ===========  ===========  ==========================================================
name              unit   default min  default max  meaning
================  =====  ===========  ===========  ==========================================================
E                 Pa     10           1e12         coating Young's modulus
nu                -      0            0.5          coating Poisson ratio (0.5 exact)
L                 m      1e-9         1e-2         coating thickness (bonded layer)
viscosity         Pa s   1e-5         1e3          liquid viscosity
A                 J      -inf         inf          Hamaker constant (> 0 attractive) [#]_
psi               V      -0.5         0.5          surface potential, both surfaces [#]_
psi_probe         V      -0.5         0.5          probe surface potential
psi_wall          V      -0.5         0.5          wall surface potential
debye_length      m      1e-10        1e-5         Debye screening length
concentration     mol/L  1e-9         5            1:1 salt concentration
offset            m      -0.9 D_min   D_max        gap offset: true gap = recorded gap + offset
spring_constant   N/m    k (1 - 3 s)  k (1 + 3 s)  cantilever spring constant (force curves) [#]_
slip_length       m      0            1e-5         Navier slip length (drag fits)
contact_point     m      -inf         inf          indentation: tip position at contact
baseline          N      -inf         inf          indentation: force baseline offset
W                 J/m^2  0            10           indentation: work of adhesion (JKR, DMT)
fluidity          -      0            0.95         indentation: power-law rheology exponent beta
E0                Pa     1e-3         1e12         power-law modulus at omega tau0 = 1 (viscoelastic)
alpha             -      0            1            power-law exponent (viscoelastic)
E_rubbery         Pa     1e-3         1e12         Zener relaxed modulus (viscoelastic)
E_glassy          Pa     1e-3         1e12         Zener instantaneous modulus (viscoelastic)
tau               s      1e-9         1e6          Zener relaxation time (viscoelastic)
sigma             C/m^2  -1           1            surface charge density, both surfaces (PB law)
sigma_probe       C/m^2  -1           1            probe surface charge density (PB law)
sigma_wall        C/m^2  -1           1            wall surface charge density (PB law)
regulation        -      0            1            charge regulation, 0 = const. potential, 1 = const. charge
regulation_probe  -      0            1            probe regulation parameter (PB law)
regulation_wall   -      0            1            wall regulation parameter (PB law)
================  =====  ===========  ===========  ==========================================================

.. [#] lmfit treats bounds less than 1e-13 apart as equal, so A [J] gets no
   default bounds; bound it only with ``expr`` tricks or rescaled units.
.. [#] One potential for both surfaces enters the double-layer force only
   through ``tanh(e psi / 4 kT)^2``: the data determine ``|psi|``, not its
   sign. :func:`~afm_ehd.analysis.fitting.fit` returns a free ``psi`` with
   the sign of its starting value (0 counts as positive), flipping the
   signs of its value and covariances if the minimiser crossed 0 (the same
   solution; see :func:`~afm_ehd.analysis.fitting.fit.fold_sign_symmetric`).
   ``psi_probe``/``psi_wall`` are not folded (their product's sign is measured).
.. [#] Bounded by :func:`~afm_ehd.analysis.fitting.guess_parameters` to three
   calibration standard errors ``s`` (relative) about the curve's nominal
   ``k`` (``CurveData.spring_constant_rel_se``, default 0.1); without data the
   bounds are (0, inf).

Surface-force laws other than van der Waals and the double layer (any law
registered in :data:`afm_ehd.physics.surface_forces.SURFACE_FORCES`) read
parameters named ``<law>_<field>`` after their dataclass fields without a
default (see :mod:`afm_ehd.analysis.fitting.laws`); they take no default
bounds and are judged determined by their relative error (0.5).

One name for each quantity: the physics objects name their fields in
words (``VanDerWaals.hamaker``, ``DoubleLayer.potential``,
``ElasticLayer.youngs_modulus``), the fits by the symbols above. The
table :data:`ALIASES` ties the two; every fit function accepts either
(:func:`fit_name` resolves them) and reports the fit names:

=================================================  =================
physics field (alias)                              fit name
=================================================  =================
``hamaker``, ``van_der_waals.hamaker``             ``A``
``potential``, ``double_layer.potential``          ``psi``
``probe_potential``                                ``psi_probe``
``wall_potential``                                 ``psi_wall``
``double_layer.debye_length``                      ``debye_length``
``double_layer.concentration``                     ``concentration``
``youngs_modulus``                                 ``E``
``poisson_ratio``                                  ``nu``
``thickness``                                      ``L``
``gap_offset``                                     ``offset``
``surface_charge``, ``<pb law>.surface_charge``    ``sigma``
``<pb law>.regulation``                            ``regulation``
``<pb law>.potential``, ``.debye_length``          ``psi``, ``debye_length``
``<law>.<field>`` (any other law)                  ``<law>_<field>``
=================================================  =================

``<pb law>`` is ``poisson_boltzmann`` or ``poisson_boltzmann_electrolyte``.

``D_min``, ``D_max`` are the smallest and largest recorded gaps of the
data set the offset belongs to (the true gaps must stay > 0). In a global
fit the nuisance parameters of each data set carry its name as a suffix
(``offset_spot2``).

Combinations the data may determine when E and nu are not separately
identifiable (:data:`COMBINATIONS`): ``E*`` = E / (1 - nu^2) (half-space),
``M`` = E (1 - nu) / ((1 + nu)(1 - 2 nu)) (p-wave modulus, thin compressible
layer) and ``G`` = E / (2 (1 + nu)) (thin incompressible layer).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import lmfit
import numpy as np

__all__ = ["ParameterSpec", "PARAMETERS", "parameter_spec", "COMBINATIONS", "make_parameters", "check_parameters",
           "combination_value", "ALIASES", "fit_name"]


@dataclass(frozen=True)
class ParameterSpec:
    """Name, unit and default range of a fit parameter.

    Attributes
    ----------
    name, unit, description : str
    min, max : float
        Default bounds [unit].
    scale : {"log", "linear"}
        How the parameter is judged determined: by its relative standard
        error (log) or its absolute one (linear).
    resolution : float
        A free parameter whose standard error exceeds this (relative for
        ``"log"``, in ``unit`` for ``"linear"``; ``nan`` means relative to
        the data, see :func:`resolution_of`) is reported undetermined.
    """

    name: str
    unit: str
    min: float
    max: float
    description: str
    scale: str = "log"
    resolution: float = 0.5


PARAMETERS: dict[str, ParameterSpec] = {s.name: s for s in (
    ParameterSpec("E", "Pa", 10.0, 1e12, "coating Young's modulus"),
    ParameterSpec("nu", "", 0.0, 0.5, "coating Poisson ratio", "linear", 0.1),
    ParameterSpec("L", "m", 1e-9, 1e-2, "coating thickness"),
    ParameterSpec("viscosity", "Pa s", 1e-5, 1e3, "liquid viscosity"),
    # lmfit takes bounds closer than 1e-13 for equal ("min == max"): no default bounds in J
    ParameterSpec("A", "J", -math.inf, math.inf, "Hamaker constant", "linear", 1e-20),
    ParameterSpec("psi", "V", -0.5, 0.5, "surface potential (both surfaces)", "linear", 0.05),
    ParameterSpec("psi_probe", "V", -0.5, 0.5, "probe surface potential", "linear", 0.05),
    ParameterSpec("psi_wall", "V", -0.5, 0.5, "wall surface potential", "linear", 0.05),
    ParameterSpec("debye_length", "m", 1e-10, 1e-5, "Debye length"),
    ParameterSpec("concentration", "mol/L", 1e-9, 5.0, "1:1 salt concentration"),
    ParameterSpec("offset", "m", -math.inf, math.inf, "gap offset (true = recorded + offset)", "linear",
                  math.nan),
    ParameterSpec("spring_constant", "N/m", 0.0, math.inf, "cantilever spring constant"),
    ParameterSpec("slip_length", "m", 0.0, 1e-5, "Navier slip length", "linear", 1e-9),
    # indentation fits (model "indentation", afm_ehd.analysis.fitting.indentation)
    ParameterSpec("contact_point", "m", -math.inf, math.inf, "contact point (tip position at contact)", "linear",
                  1e-7),
    ParameterSpec("baseline", "N", -math.inf, math.inf, "force baseline offset", "linear", 1e-9),
    ParameterSpec("W", "J/m^2", 0.0, 10.0, "work of adhesion"),
    ParameterSpec("fluidity", "", 0.0, 0.95, "power-law rheology exponent", "linear", 0.1),
    # the "viscoelastic" model (moduli spectra): shear or Young's moduli as the data are
    ParameterSpec("E0", "Pa", 1e-3, 1e12, "power-law modulus at omega tau0 = 1"),
    ParameterSpec("alpha", "", 0.0, 1.0, "power-law exponent", "linear", 0.05),
    ParameterSpec("E_rubbery", "Pa", 1e-3, 1e12, "Zener relaxed modulus"),
    ParameterSpec("E_glassy", "Pa", 1e-3, 1e12, "Zener instantaneous modulus"),
    ParameterSpec("tau", "s", 1e-9, 1e6, "Zener relaxation time"),
    # the exact Poisson-Boltzmann double layer (physics.poisson_boltzmann)
    ParameterSpec("sigma", "C/m^2", -1.0, 1.0, "surface charge density (both surfaces)", "linear", 0.005),
    ParameterSpec("sigma_probe", "C/m^2", -1.0, 1.0, "probe surface charge density", "linear", 0.005),
    ParameterSpec("sigma_wall", "C/m^2", -1.0, 1.0, "wall surface charge density", "linear", 0.005),
    ParameterSpec("regulation", "", 0.0, 1.0, "charge-regulation parameter (0 CP, 1 CC)", "linear", 0.25),
    ParameterSpec("regulation_probe", "", 0.0, 1.0, "probe charge-regulation parameter", "linear", 0.25),
    ParameterSpec("regulation_wall", "", 0.0, 1.0, "wall charge-regulation parameter", "linear", 0.25),
)}

#: Physics field name -> fit name (module notes). ``<law>.<field>`` of any other law maps to ``<law>_<field>``.
ALIASES: dict[str, str] = {
    "hamaker": "A", "van_der_waals.hamaker": "A",
    "potential": "psi", "double_layer.potential": "psi",
    "probe_potential": "psi_probe", "wall_potential": "psi_wall",
    "double_layer.debye_length": "debye_length", "double_layer.concentration": "concentration",
    "youngs_modulus": "E", "poisson_ratio": "nu", "thickness": "L", "gap_offset": "offset",
    "retarded_van_der_waals.hamaker": "A", "poisson_boltzmann.potential": "psi",
    "surface_charge": "sigma", "poisson_boltzmann.surface_charge": "sigma",
    "poisson_boltzmann.regulation": "regulation", "poisson_boltzmann.debye_length": "debye_length",
    "poisson_boltzmann.concentration": "concentration",
    "poisson_boltzmann_electrolyte.potential": "psi", "poisson_boltzmann_electrolyte.surface_charge": "sigma",
    "poisson_boltzmann_electrolyte.regulation": "regulation",
    "poisson_boltzmann_electrolyte.debye_length": "debye_length",
}


def fit_name(name: str) -> str:
    """The fit name of ``name``: itself if it is one, else its alias (:data:`ALIASES`, ``<law>.<field>``).

    Raises
    ------
    ValueError
        For a name that is neither (listing the fit names).
    """
    if not isinstance(name, str):
        raise ValueError(f"a parameter name must be a string, got {name!r}")
    if name in ALIASES:
        return ALIASES[name]
    if "." in name:
        law, _, fld = name.partition(".")
        name = f"{law}_{fld}"
    if parameter_spec(name) is None:
        raise ValueError(f"unknown parameter {name!r}; fit names: {sorted(PARAMETERS)} (or <law>_<field>), "
                         f"aliases: {sorted(ALIASES)}")
    return name


def parameter_spec(name: str) -> ParameterSpec | None:
    """Spec of base name ``name``: from :data:`PARAMETERS`, or derived for a generic law parameter, else None."""
    if name in PARAMETERS:
        return PARAMETERS[name]
    from .laws import law_parameter_spec

    found = law_parameter_spec(name)
    if found is None:
        return None
    law, fld = found
    return ParameterSpec(name, "", -math.inf, math.inf, f"{fld} of the {law} surface-force law")


def _estar(E, nu):
    return E / (1.0 - nu * nu)


def _pwave(E, nu):
    return E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) if nu < 0.5 else math.inf


def _shear(E, nu):
    return E / (2.0 * (1.0 + nu))


#: Elastic combinations [Pa] of (E, nu) that regimes determine when E and nu are not separable.
COMBINATIONS = {
    "E*": (_estar, "plane-strain modulus E/(1-nu^2): what a half-space (thick coating) sees"),
    "M": (_pwave, "p-wave modulus E(1-nu)/((1+nu)(1-2nu)): what a thin compressible coating sees"),
    "G": (_shear, "shear modulus E/(2(1+nu)): what a thin incompressible coating sees"),
    "E": (lambda E, nu: E, "Young's modulus"),
}


def combination_value(name: str, E: float, nu: float) -> float:
    """Value [Pa] of the elastic combination ``name`` (a key of :data:`COMBINATIONS`)."""
    if name not in COMBINATIONS:
        raise ValueError(f"combination must be one of {sorted(COMBINATIONS)}, got {name!r}")
    return float(COMBINATIONS[name][0](float(E), float(nu)))


#: per-data-set parameters of the registered models (``<name>_<set>`` in a global fit): the offset of every
#: model, the contact point and baseline of the indentation model
LOCAL_NAMES = ("offset", "contact_point", "baseline")


def _base_name(name: str, local: tuple = LOCAL_NAMES) -> str:
    for base in local:
        if name == base or name.startswith(base + "_"):
            return base
    return name


def make_parameters(values: dict | None = None, **kwargs) -> lmfit.Parameters:
    """lmfit Parameters with the package's default bounds.

    Parameters
    ----------
    values : dict, optional
        ``name -> value`` or ``name -> dict(value=..., vary=..., min=..., max=..., expr=...)``.
    **kwargs
        The same, as keywords (``E=1e6, nu=dict(value=0.45, vary=False)``).

    Returns
    -------
    lmfit.Parameters
        Known names (see :data:`PARAMETERS`; ``offset_<set>`` counts as
        ``offset``) get the default bounds unless given.

    Raises
    ------
    ValueError
        For a name not in :data:`PARAMETERS`, a spec with unknown keys,
        inverted bounds or a value outside the bounds (naming the parameter).
    """
    items = dict(values or {})
    items.update(kwargs)
    params = lmfit.Parameters()
    for name, spec in items.items():
        base = _base_name(name)
        default = parameter_spec(base)
        if default is None:
            raise ValueError(f"unknown fit parameter {name!r}; known: {sorted(PARAMETERS)} (and offset_<set>, "
                             "<law>_<field> of other registered surface-force laws)")
        opts = dict(spec) if isinstance(spec, dict) else {"value": spec}
        extra = set(opts) - {"value", "vary", "min", "max", "expr"}
        if extra:
            raise ValueError(f"parameter {name!r}: unknown keys {sorted(extra)}; allowed value, vary, min, max, expr")
        opts.setdefault("min", default.min)
        opts.setdefault("max", default.max)
        if opts["min"] is not None and opts["max"] is not None and opts["min"] > opts["max"]:
            raise ValueError(f"parameter {name!r}: inverted bounds min = {opts['min']!r} > max = {opts['max']!r}")
        if "value" in opts and opts["value"] is not None and not opts["min"] <= opts["value"] <= opts["max"]:
            raise ValueError(f"parameter {name!r}: value {opts['value']!r} {default.unit} is outside its bounds "
                             f"[{opts['min']!r}, {opts['max']!r}]")
        if "value" not in opts and opts.get("expr") is None:
            raise ValueError(f"parameter {name!r} needs a value (or an expr)")
        lo, hi = opts["min"], opts["max"]
        if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi) and hi - lo < 1e-13:
            raise ValueError(f"parameter {name!r}: bounds [{lo!r}, {hi!r}] {default.unit} are less than 1e-13 apart, "
                             "which lmfit takes for min == max; leave it unbounded (fits work on scaled values, "
                             "so SI magnitudes are fine) or fix it")
        params.add(name, **opts)
    return params


def check_parameters(params) -> lmfit.Parameters:
    """Validate a Parameters object before a fit; returns it.

    Raises
    ------
    TypeError
        If ``params`` is not an :class:`lmfit.Parameters`.
    ValueError
        With no free parameter or a non-finite starting value, naming the
        parameter. (lmfit itself swaps inverted bounds when a parameter is
        added; :func:`make_parameters` refuses them before that happens.)
    """
    if not isinstance(params, lmfit.Parameters):
        raise TypeError(f"params must be an lmfit.Parameters, got {type(params).__name__}")
    free = [p for p in params.values() if p.vary and p.expr is None]
    if not free:
        raise ValueError("no free parameter: every parameter has vary=False or an expr; free at least one "
                         f"(parameters: {list(params)})")
    for p in params.values():
        if p.expr is None and not np.isfinite(p.value):
            raise ValueError(f"parameter {p.name!r}: starting value {p.value!r} is not finite")
    return params
