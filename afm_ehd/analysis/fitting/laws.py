"""Surface-force laws as fit terms: which parameters a law reads and how it is built from them.

The fit models that carry surface forces (``"force_curve"``, ``"force_law"``)
name the laws by their registry names (:data:`afm_ehd.physics.surface_forces.SURFACE_FORCES`)
and read their parameters under these names:

* ``"van_der_waals"``: ``A`` [J];
* ``"double_layer"``: ``psi`` [V] (one potential for both surfaces) or
  ``psi_probe`` and ``psi_wall`` with ``two_potentials=True``, and
  ``debye_length`` [m] or ``concentration`` [mol/L] with
  ``screening="concentration"``; temperature and permittivity are settings;
* ``"retarded_van_der_waals"``: ``A`` [J] (Gregory's wavelength and ``b``
  are settings, ``law_options``);
* ``"poisson_boltzmann"``: as the double layer, the isolated-surface
  potentials ``psi`` (or ``psi_probe``, ``psi_wall``) -- or with
  ``charge="charge"`` the charge densities ``sigma`` (``sigma_probe``,
  ``sigma_wall``) [C/m^2] -- the regulation parameter ``regulation`` (or
  ``regulation_probe``, ``regulation_wall`` with ``two_regulations=True``)
  in [0, 1], and the screening parameter; ``valence`` is a setting;
* ``"poisson_boltzmann_electrolyte"`` (an asymmetric salt or a mixture,
  :class:`~afm_ehd.PoissonBoltzmannElectrolyte`): the same potential or
  charge and regulation parameters, and ``debye_length`` [m]; the ions are a
  setting, ``law_options={"poisson_boltzmann_electrolyte": {"ions": ((2,
  1e-3), (-1, 2e-3))}}``, whose composition is kept while ``debye_length``
  scales all their concentrations together (the ions' own Debye length is
  its start). ``screening="concentration"`` is refused (a mixture has no
  one concentration). The sign of ``psi`` is measured here (an asymmetric
  salt screens the two signs differently): it is not folded
  (:attr:`SurfaceTerms.sign_symmetric`);
* any other registered law (hydration, solvation, brush, ... as they are
  added to the registry): each of its dataclass fields *without a default*
  is a parameter named ``<law>_<field>`` (e.g. ``hydration_amplitude``),
  in the law's own units; fields with a default are settings, changed with
  ``law_options={"<law>": {"<field>": value}}``.

A law whose pressure has no finite Derjaguin force on a sphere (the
small-gap double layer, ``p ~ 1/h``) cannot be used by a sphere model and is
refused when the terms are built.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from collections import OrderedDict

from ...physics.constants import ROOM_TEMPERATURE, WATER_PERMITTIVITY
from ...physics.surface_forces import (SURFACE_FORCES, DoubleLayer, PoissonBoltzmann, PoissonBoltzmannElectrolyte,
                                      RetardedVanDerWaals, VanDerWaals)

__all__ = ["SurfaceTerms", "law_parameter_spec", "GENERIC_SEPARATOR"]

#: Between a law's registry name and its field in a generic parameter name.
GENERIC_SEPARATOR = "_"
_PBE = "poisson_boltzmann_electrolyte"
_SPECIAL = ("van_der_waals", "double_layer", "retarded_van_der_waals", "poisson_boltzmann", _PBE)
#: Law pairs that would read the same parameters (one of each pair per model).
_EXCLUSIVE = (("van_der_waals", "retarded_van_der_waals"), ("double_layer", "poisson_boltzmann"),
              ("double_layer", _PBE), ("poisson_boltzmann", _PBE))
#: Parameters that enter a symmetric law only through an even function (see ``fit.fold_sign_symmetric``).
_EVEN = ("psi", "sigma")


def _required_fields(cls):
    return [f.name for f in dataclasses.fields(cls)
            if f.init and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]


def law_parameter_spec(name: str):
    """(law name, field) if ``name`` is a generic law parameter ``<law>_<field>``, else None."""
    for law, cls in SURFACE_FORCES.items():
        if law in _SPECIAL or not name.startswith(law + GENERIC_SEPARATOR):
            continue
        fld = name[len(law) + len(GENERIC_SEPARATOR):]
        if dataclasses.is_dataclass(cls) and fld in _required_fields(cls):
            return law, fld
    return None


def _checked_settings(names, screening, temperature, relative_permittivity, charge, valence):
    """:class:`SurfaceTerms`'s law names as a tuple, after the checks of its settings (ValueError)."""
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    bad = [n for n in names if n not in SURFACE_FORCES]
    if bad or len(set(names)) != len(names):
        raise ValueError(f"surface_forces must be distinct registered law names (from {sorted(SURFACE_FORCES)}), "
                         f"got {names!r}")
    for a, b in _EXCLUSIVE:
        if a in names and b in names:
            raise ValueError(f"surface_forces holds both {a!r} and {b!r}, which read the same parameters; "
                             "use one of them")
    if charge not in ("potential", "charge"):
        raise ValueError(f"charge must be 'potential' (fit psi) or 'charge' (fit sigma), got {charge!r}")
    if isinstance(valence, bool) or not isinstance(valence, int) or not 1 <= valence <= 4:
        raise ValueError(f"valence must be an integer 1 to 4 (the z of a z:z electrolyte), got {valence!r}")
    if screening not in ("debye_length", "concentration"):
        raise ValueError(f"screening must be 'debye_length' or 'concentration', got {screening!r}")
    for what, v in (("temperature", temperature), ("relative_permittivity", relative_permittivity)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{what} must be a finite number > 0, got {v!r}")
    return names


class SurfaceTerms:
    """The surface-force laws of a fit model and the parameters they read.

    Parameters
    ----------
    names : sequence of str
        Registered law names (:data:`~afm_ehd.physics.surface_forces.SURFACE_FORCES`), distinct.
    screening : {"debye_length", "concentration"}
        What the double layer's screening parameter is.
    two_potentials : bool
        Separate probe and wall potentials for the double layer.
    temperature, relative_permittivity : float
        Double-layer settings [K, -].
    law_options : mapping, optional
        ``{law name: {field: value}}``: fixed settings of generic laws (and
        ``wavelength``, ``b`` of the retarded van der Waals law).
    charge : {"potential", "charge"}
        What the Poisson-Boltzmann law's surfaces are fitted by: ``psi`` [V] or ``sigma`` [C/m^2].
    two_regulations : bool
        Separate regulation parameters of probe and wall for the Poisson-Boltzmann law.
    valence : int
        ``z`` of the z:z electrolyte of the Poisson-Boltzmann law (1 to 4).

    Raises
    ------
    ValueError
        For an unknown or repeated name, a bad option, or a law with no
        finite Derjaguin force.
    """

    def __init__(self, names=(), *, screening="debye_length", two_potentials=False, temperature=ROOM_TEMPERATURE,
                 relative_permittivity=WATER_PERMITTIVITY, law_options=None, charge="potential", two_regulations=False,
                 valence=1):
        names = _checked_settings(names, screening, temperature, relative_permittivity, charge, valence)
        options = {k: dict(v) for k, v in dict(law_options or {}).items()}
        unknown = sorted(set(options) - set(names))
        if unknown:
            raise ValueError(f"law_options name laws {unknown} that are not among surface_forces {list(names)}")
        self.names = names
        self.screening = screening
        self.two_potentials = bool(two_potentials)
        self.temperature = float(temperature)
        self.relative_permittivity = float(relative_permittivity)
        self.options = options
        self.charge = charge
        self.two_regulations = bool(two_regulations)
        self.valence = valence
        self._recent = _RecentLaws()
        self._params = {}
        for n in names:
            self._params[n] = self._law_parameters(n)
        self._check_finite_forces()

    def _law_parameters(self, n):
        """The fit parameters law ``n`` reads (its options checked; the electrolyte law's ions kept)."""
        cls = SURFACE_FORCES[n]
        options, screening = self.options, self.screening
        if n == "van_der_waals":
            return ("A",)
        if n == "double_layer":
            return (("psi_probe", "psi_wall") if self.two_potentials else ("psi",)) + (screening,)
        if n == "retarded_van_der_waals":
            extra = sorted(set(options.get(n, {})) - {"wavelength", "b"})
            if extra:
                raise ValueError(f"law_options[{n!r}] holds {extra}; its settings are 'wavelength' and 'b'")
            return ("A",)
        if n == "poisson_boltzmann":
            if options.get(n):
                raise ValueError(f"law_options[{n!r}] is not used: its settings are the model's temperature, "
                                 "relative_permittivity and valence")
            return self._surface_parameters() + (screening,)
        if n == _PBE:
            extra = sorted(set(options.get(n, {})) - {"ions"})
            if extra or "ions" not in options.get(n, {}):
                raise ValueError(f"law_options[{n!r}] must hold 'ions' ((valence, concentration [mol/L]) pairs) "
                                 f"and nothing else (its other settings are the model's temperature and "
                                 f"relative_permittivity), got {sorted(options.get(n, {}))}")
            if screening != "debye_length":
                raise ValueError(f"the {n!r} law is screened by 'debye_length' (a mixture of ions has no one "
                                 f"concentration), got screening={screening!r}")
            # the ions as given, at their own Debye length: a fitted Debye length scales them together
            self._electrolyte = PoissonBoltzmannElectrolyte(
                ions=options[n]["ions"], potential=0.0, temperature=self.temperature,
                relative_permittivity=self.relative_permittivity)
            return self._surface_parameters() + ("debye_length",)
        if not dataclasses.is_dataclass(cls):
            raise ValueError(f"surface force {n!r} is not a dataclass: its parameters cannot be named")
        req = _required_fields(cls)
        settable = {f.name for f in dataclasses.fields(cls) if f.init} - set(req)
        extra = sorted(set(options.get(n, {})) - settable)
        if extra:
            raise ValueError(f"law_options[{n!r}] holds {extra}, not settings of {cls.__name__} "
                             f"(settings: {sorted(settable)}; its parameters {req} are fit parameters)")
        return tuple(f"{n}{GENERIC_SEPARATOR}{f}" for f in req)

    def _surface_parameters(self):
        """The Poisson-Boltzmann laws' surface parameters: potentials or charges, then regulations."""
        sym = "psi" if self.charge == "potential" else "sigma"
        pots = (f"{sym}_probe", f"{sym}_wall") if self.two_potentials else (sym,)
        regs = ("regulation_probe", "regulation_wall") if self.two_regulations else ("regulation",)
        return pots + regs

    def _check_finite_forces(self):
        """Raise if a generic law has no finite Derjaguin force on a sphere (tried at trial values of 1)."""
        for n in self.names:
            if n in _SPECIAL:
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    probe = self.build_one(n, {p: 1.0 for p in self._params[n]})
                except Exception:  # noqa: BLE001 -- trial values outside a generic law's range: judged at fit time
                    continue
                try:
                    probe.derjaguin_force(1e-8, 1e-6)
                except ValueError:
                    raise ValueError(f"surface force {n!r} has no finite Derjaguin force on a sphere (its pressure "
                                     "decays too slowly); a sphere model cannot use it") from None

    def parameter_names(self) -> tuple:
        """Fit parameters the laws read, in law order."""
        return tuple(p for n in self.names for p in self._params[n])

    @property
    def electrolyte_debye_length(self):
        """The Debye length [m] of the ``"poisson_boltzmann_electrolyte"`` law's ions as given, or None."""
        return self._electrolyte.debye_length if _PBE in self.names else None

    @property
    def sign_symmetric(self) -> tuple:
        """The parameters the laws are even in (``psi``, ``sigma`` of one value for both surfaces), which a fit
        may fold back to their starting sign; none with an asymmetric electrolyte, whose sign is measured."""
        return () if _PBE in self.names else _EVEN

    def build_one(self, name, values):
        cls = SURFACE_FORCES[name]
        if name == "van_der_waals":
            return VanDerWaals(values["A"])
        if name == "double_layer":
            pot = (values["psi_probe"], values["psi_wall"]) if self.two_potentials else values["psi"]
            return DoubleLayer(pot, **{self.screening: values[self.screening]}, temperature=self.temperature,
                               relative_permittivity=self.relative_permittivity)
        if name == "retarded_van_der_waals":
            return RetardedVanDerWaals(values["A"], **self.options.get(name, {}))
        if name == "poisson_boltzmann":
            sym = "psi" if self.charge == "potential" else "sigma"
            pot = (values[f"{sym}_probe"], values[f"{sym}_wall"]) if self.two_potentials else values[sym]
            reg = ((values["regulation_probe"], values["regulation_wall"]) if self.two_regulations
                   else values["regulation"])
            law = PoissonBoltzmann(**{"potential" if sym == "psi" else "surface_charge": pot}, regulation=reg,
                                   **{self.screening: values[self.screening]}, valence=self.valence,
                                   temperature=self.temperature, relative_permittivity=self.relative_permittivity)
            return self._recent.reuse(law)
        if name == _PBE:
            sym = "psi" if self.charge == "potential" else "sigma"
            pot = (values[f"{sym}_probe"], values[f"{sym}_wall"]) if self.two_potentials else values[sym]
            reg = ((values["regulation_probe"], values["regulation_wall"]) if self.two_regulations
                   else values["regulation"])
            lam = float(values["debye_length"])
            if not (math.isfinite(lam) and lam > 0):
                raise ValueError(f"debye_length must be > 0 m, got {lam!r}")
            scale = (self._electrolyte.debye_length / lam) ** 2   # lambda ~ (sum z^2 c)^-1/2
            ions = tuple((z, c * scale) for z, c in self._electrolyte.ions)
            law = PoissonBoltzmannElectrolyte(ions=ions, **{"potential" if sym == "psi" else "surface_charge": pot},
                                              regulation=reg, temperature=self.temperature,
                                              relative_permittivity=self.relative_permittivity)
            return self._recent.reuse(law)
        kwargs = {p[len(name) + len(GENERIC_SEPARATOR):]: values[p] for p in self._params[name]}
        return cls(**kwargs, **self.options.get(name, {}))

    def build(self, values: dict) -> tuple:
        """The law objects at parameter ``values`` [SI]."""
        return tuple(self.build_one(n, values) for n in self.names)

    def defaults(self) -> dict:
        """Starting values of the law parameters (A 1e-20 J, potentials 50 mV, Debye length 10 nm, 1 mM; generic 1)."""
        out = {p: _PROBE_VALUES.get(p, 1.0) for p in self.parameter_names()}
        if _PBE in self.names:
            out["debye_length"] = self._electrolyte.debye_length
        return out

    def __repr__(self):
        return f"SurfaceTerms({self.names!r})"


class _RecentLaws:
    """The last few Poisson-Boltzmann laws a model built, by reduced problem: what their solves are reused by.

    A fit's evaluations differ in one parameter at a time (the minimiser's forward differences): those in
    ``A`` or the offset (and, with potentials given, the Debye length) pose the same reduced problem as an
    evaluation before, whose solved table :meth:`~afm_ehd.PoissonBoltzmann.reusing` hands on (the two-potential
    DLVO fit of ``benchmarks/bench_poisson_boltzmann.py`` solves 79 of its 115 evaluations' laws), and the
    others a nearby one, from whose solutions their solves start. Held by the model (:class:`SurfaceTerms`),
    not by the physics; a copy (pickled model, batch worker) starts empty.

    Parameters
    ----------
    size : int
        Laws kept (the oldest dropped first): the minimiser's base point and the columns since.
    """

    def __init__(self, size: int = 8):
        self.size = int(size)
        self._laws = OrderedDict()

    def __getstate__(self):
        return {"size": self.size}

    def __setstate__(self, state):
        self.__init__(state["size"])

    def __len__(self):
        return len(self._laws)

    def reuse(self, law):
        """``law``, sharing the solves of a kept law with the same reduced problem, or else starting its solves
        from the last law kept (a warm start, see :meth:`~afm_ehd.PoissonBoltzmann.reusing`); ``law`` is then
        kept."""
        key = (type(law), law.reduced_problem if isinstance(law, PoissonBoltzmannElectrolyte)
               else (law.reduced_potentials, law.regulation))
        previous = self._laws.get(key)
        if previous is None and self._laws:
            previous = next(reversed(self._laws.values()))
            if type(previous) is not type(law):
                previous = None
        if previous is not None:
            law.reusing(previous)
        self._laws[key] = law
        self._laws.move_to_end(key)
        while len(self._laws) > self.size:
            self._laws.popitem(last=False)
        return law


_PROBE_VALUES = {"A": 1e-20, "psi": 0.05, "psi_probe": 0.05, "psi_wall": 0.05, "debye_length": 1e-8,
                 "concentration": 1e-3, "sigma": 0.005, "sigma_probe": 0.005, "sigma_wall": 0.005,
                 "regulation": 0.5, "regulation_probe": 0.5, "regulation_wall": 0.5}
