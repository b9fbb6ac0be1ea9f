"""The ``"dlvo"`` fit model: a static force law as van der Waals plus the weak-overlap double layer.

The force on a sphere of radius R at the true gap ``g = D + offset``
(Derjaguin; :class:`~afm_ehd.VanDerWaals` and :class:`~afm_ehd.DoubleLayer`)

    F = -A R / (6 g^2) + 2 pi R lambda 64 c0 kT tanh(e psi1/4kT) tanh(e psi2/4kT) exp(-g / lambda),

``c0`` tied to the Debye length ``lambda`` (1:1 electrolyte). It is the
``"force_law"`` model with these two laws, plus what a DLVO fit should
say about its result:

* what the data cannot tell apart: only the product of the two tanh factors
  enters, so a symmetric potential's sign is not determined (|psi| is
  reported) and asymmetric potentials need one of them fixed; the offset
  shifts ``exp(-g/lambda)`` exactly as the potential factor does, so with a
  free zero the two are tied through the van der Waals part alone; A needs
  data within a few Debye lengths of contact. Each of these is explained
  in its :class:`~afm_ehd.analysis.fitting.UnconstrainedParameterWarning`;
* what the physics makes implausible
  (:class:`~afm_ehd.analysis.fitting.ImplausibleResultWarning`): a Hamaker
  constant below zero by more than two standard errors with one potential
  for both surfaces (like surfaces across one liquid attract: a negative A
  is a short-range repulsion the weak-overlap law misses -- hydration,
  steric, or the double layers' overlap near contact -- absorbed by the van
  der Waals term), and a fitted Debye length (or concentration) that
  contradicts the salt the user states (``salt=``).

With ``double_layer="poisson_boltzmann"`` the double layer is the exact
nonlinear Poisson-Boltzmann law (:class:`~afm_ehd.PoissonBoltzmann`), which
adds the charge-regulation parameter ``regulation`` (0 constant potential,
1 constant charge) and can fit the surfaces by charge density (``sigma``,
``charge="charge"``). The boundary condition matters only where the double
layers overlap: a free regulation parameter with no data below
:data:`REGULATION_RANGE` Debye lengths is flagged, whatever its standard
error says. ``double_layer="poisson_boltzmann_electrolyte"`` with
``ions=`` is the same law for an asymmetric salt or a mixture of ions
(:class:`~afm_ehd.PoissonBoltzmannElectrolyte`; its ``psi`` keeps its
measured sign, ``debye_length`` scales the ions together and the ions' own
Debye length is the stated salt's). ``van_der_waals="retarded"`` uses Gregory's retarded law
(:class:`~afm_ehd.RetardedVanDerWaals`) for the ``A`` term.
"""
from __future__ import annotations

import math

import numpy as np

from ...physics.constants import ROOM_TEMPERATURE, WATER_PERMITTIVITY
from ...physics.surface_forces import DoubleLayer, PoissonBoltzmann
from .errors import ImplausibleResultWarning, UnconstrainedParameterWarning
from .forcelaw import ForceLawModel
from .models import register_model

__all__ = ["DLVOModel", "SALT_TOLERANCE", "REGULATION_RANGE"]

#: A Debye length off the stated salt's by more than this fraction (and 3 SE) is flagged.
SALT_TOLERANCE = 0.2
#: The regulation parameter is seen only at true gaps below this many Debye lengths (where CP and CC differ).
REGULATION_RANGE = 2.0
_DOUBLE_LAYERS = {"weak_overlap": "double_layer", "poisson_boltzmann": "poisson_boltzmann",
                  "poisson_boltzmann_electrolyte": "poisson_boltzmann_electrolyte"}
_VAN_DER_WAALS = {"non_retarded": "van_der_waals", "retarded": "retarded_van_der_waals"}

_WHY = {
    "A": "van der Waals is below the noise over the fitted range (it matters only within a few Debye lengths "
         "of contact)",
    "debye_length": "the fitted range is too short or too noisy to see the exponential decay",
    "concentration": "the fitted range is too short or too noisy to see the exponential decay",
    "psi": "the double-layer force is below the noise over the fitted range",
    "psi_probe": "the double-layer force is below the noise over the fitted range",
    "psi_wall": "the double-layer force is below the noise over the fitted range",
    "offset": "the zero of separation is not pinned by the data",
    "sigma": "the double-layer force is below the noise over the fitted range",
    "sigma_probe": "the double-layer force is below the noise over the fitted range",
    "sigma_wall": "the double-layer force is below the noise over the fitted range",
    "regulation": "the boundary condition shows only where the double layers overlap (gaps below ~2 Debye lengths)",
    "regulation_probe": "the boundary condition shows only where the double layers overlap (gaps below ~2 Debye "
                        "lengths)",
    "regulation_wall": "the boundary condition shows only where the double layers overlap (gaps below ~2 Debye "
                       "lengths)",
}
_REGULATIONS = ("regulation", "regulation_probe", "regulation_wall")


@register_model("dlvo")
class DLVOModel(ForceLawModel):
    """DLVO static force law: van der Waals (``A``) plus the weak-overlap double layer (``psi``, ``debye_length``).

    Parameters
    ----------
    screening : {"debye_length", "concentration"}
        Fit the Debye length [m] or the 1:1 salt concentration [mol/L].
    two_potentials : bool
        Separate probe and wall potentials ``psi_probe``, ``psi_wall`` [V]
        (fix one of them: the data constrain only their product).
    salt : float, optional
        The 1:1 salt concentration the user prepared [mol/L]: a fitted
        Debye length (or concentration) off the one it gives by more than
        20 % and 3 standard errors is flagged. Not a constraint: to fix the
        Debye length from the salt, fix ``debye_length`` (or use
        ``screening="concentration"`` with ``concentration`` fixed).
    temperature, relative_permittivity : float
        Of the liquid [K, -].
    separation_range : (float, float), optional
        Fit only separations in this range [m].
    double_layer : {"weak_overlap", "poisson_boltzmann", "poisson_boltzmann_electrolyte"}
        The weak-overlap law (default) or the exact Poisson-Boltzmann law,
        which adds ``regulation`` [-] in [0, 1]; for an asymmetric salt or a
        mixture (``ions``) the last.
    charge : {"potential", "charge"}
        Poisson-Boltzmann only: fit the isolated-surface potentials ``psi``
        [V] or the charge densities ``sigma`` [C/m^2].
    two_regulations : bool
        Poisson-Boltzmann only: ``regulation_probe`` and ``regulation_wall``.
    valence : int
        Poisson-Boltzmann only: ``z`` of the z:z salt (1 to 4); ``salt`` and
        ``concentration`` are then of that salt.
    van_der_waals : {"non_retarded", "retarded"}
        ``A / (6 pi h^3)`` (default) or Gregory's retarded law.
    ions : sequence of (int, float), optional
        ``double_layer="poisson_boltzmann_electrolyte"`` only, and needed there: the ``(valence,
        concentration [mol/L])`` pairs of the electrolyte (``valence`` and ``salt`` do not apply; the
        ions' Debye length is the stated one for the salt check).
    """

    def __init__(self, *, screening: str = "debye_length", two_potentials: bool = False, salt=None,
                 temperature: float = ROOM_TEMPERATURE, relative_permittivity: float = WATER_PERMITTIVITY, separation_range=None,
                 double_layer: str = "weak_overlap", charge: str = "potential", two_regulations: bool = False,
                 valence: int = 1, van_der_waals: str = "non_retarded", ions=None):
        if double_layer not in _DOUBLE_LAYERS:
            raise ValueError(f"double_layer must be one of {sorted(_DOUBLE_LAYERS)}, got {double_layer!r}")
        if van_der_waals not in _VAN_DER_WAALS:
            raise ValueError(f"van_der_waals must be one of {sorted(_VAN_DER_WAALS)}, got {van_der_waals!r}")
        if double_layer == "weak_overlap" and (charge != "potential" or two_regulations or valence != 1):
            raise ValueError("charge, two_regulations and valence apply to double_layer='poisson_boltzmann' only, got "
                             f"charge={charge!r}, two_regulations={two_regulations!r}, valence={valence!r}")
        electrolyte = double_layer == "poisson_boltzmann_electrolyte"
        if electrolyte and (ions is None or valence != 1 or salt is not None):
            raise ValueError("double_layer='poisson_boltzmann_electrolyte' needs ions= ((valence, concentration "
                             f"[mol/L]) pairs) and takes no valence or salt, got ions={ions!r}, valence={valence!r}, "
                             f"salt={salt!r}")
        if not electrolyte and ions is not None:
            raise ValueError(f"ions apply to double_layer='poisson_boltzmann_electrolyte' only, got "
                             f"double_layer={double_layer!r}")
        super().__init__((_VAN_DER_WAALS[van_der_waals], _DOUBLE_LAYERS[double_layer]), screening=screening,
                         two_potentials=two_potentials, temperature=temperature,
                         relative_permittivity=relative_permittivity, separation_range=separation_range,
                         charge=charge, two_regulations=two_regulations, valence=valence,
                         law_options={_DOUBLE_LAYERS[double_layer]: {"ions": ions}} if electrolyte else None)
        self.double_layer = double_layer
        self.van_der_waals = van_der_waals
        if salt is not None:
            salt = float(salt)
            if not (math.isfinite(salt) and salt > 0):
                raise ValueError(f"salt must be a concentration > 0 mol/L, got {salt!r}")
        self.salt = salt

    def __repr__(self):
        extra = "" if self.double_layer == "weak_overlap" else (
            f", double_layer={self.double_layer!r}, charge={self.terms.charge!r}, "
            f"two_regulations={self.terms.two_regulations!r}, valence={self.terms.valence!r}")
        if self.double_layer == "poisson_boltzmann_electrolyte":
            extra += f", ions={self.terms.options['poisson_boltzmann_electrolyte']['ions']!r}"
        if self.van_der_waals != "non_retarded":
            extra += f", van_der_waals={self.van_der_waals!r}"
        return (f"DLVOModel(screening={self.terms.screening!r}, two_potentials={self.terms.two_potentials!r}, "
                f"salt={self.salt!r}, separation_range={self.separation_range!r}{extra})")

    def salt_debye_length(self) -> float | None:
        """Debye length [m] of the stated salt, or None."""
        if self.double_layer == "poisson_boltzmann_electrolyte":
            return self.terms.electrolyte_debye_length
        if self.salt is None:
            return None
        return self._lambda_of(self.salt)

    def _lambda_of(self, concentration) -> float:
        if self.double_layer == "poisson_boltzmann":
            return PoissonBoltzmann(potential=0.0, concentration=concentration, valence=self.terms.valence,
                                    temperature=self.terms.temperature,
                                    relative_permittivity=self.terms.relative_permittivity).debye_length
        return DoubleLayer(0.0, concentration=concentration, temperature=self.terms.temperature,
                           relative_permittivity=self.terms.relative_permittivity).debye_length

    # -- after the fit ---------------------------------------------------------------
    def _reference(self, name, values, data):
        if name == "offset":
            lam = self._debye_length(values)
            return 0.5 * lam, f"half a Debye length ({0.5 * lam:.3g} m)"
        if name in _REGULATIONS:
            return 0.25, "a quarter of the range from constant potential (0) to constant charge (1)"
        if name in ("sigma", "sigma_probe", "sigma_wall") and float(values[name]) == 0.0:
            return 0.005, "0.005 C/m^2"
        return super()._reference(name, values, data)

    def _why(self, name) -> str:
        return _WHY.get(name, super()._why(name))

    def _trade_off(self, a, b) -> str:
        if {a, b} & {"psi", "psi_probe", "psi_wall"} and "offset" in (a, b):
            return " (offset and potential trade off exactly in the double-layer term)"
        return ""

    def _debye_length(self, values) -> float:
        if self.terms.screening == "debye_length":
            return float(values["debye_length"])
        return self._lambda_of(float(values["concentration"]))

    def check_result(self, values, stderr, correlations, data) -> list:
        out = super().check_result(values, stderr, correlations, data)
        free_regs = [n for n in _REGULATIONS if stderr.get(n) is not None]
        if free_regs:
            lam = self._debye_length(values)
            closest = float(np.min(np.asarray(data.separation, dtype=float))) + float(values.get("offset", 0.0))
            if closest > REGULATION_RANGE * lam:
                for n in free_regs:
                    out.append(UnconstrainedParameterWarning(
                        n, f"the closest fitted gap is {closest / lam:.2g} Debye lengths ({closest:.3g} m): constant "
                           f"potential and constant charge differ only below ~{REGULATION_RANGE:g} Debye lengths, so "
                           "the data cannot see the boundary condition; fix the regulation parameter or fit data "
                           "closer to contact"))
        A, se_A = float(values["A"]), stderr.get("A")
        if not self.terms.two_potentials and A < 0 and (se_A is None or not math.isfinite(se_A) or A + 2 * se_A < 0):
            shown = f"{A:.3g} J" + ("" if se_A is None else f" +/- {se_A:.2g}")
            out.append(ImplausibleResultWarning(
                "A", f"A = {shown} < 0, but like surfaces across one liquid attract (A > 0): a short-range repulsion "
                     + ("the weak-overlap double layer misses (hydration, steric, the double layers' overlap near "
                        "contact)" if self.double_layer == "weak_overlap" else
                        "the Poisson-Boltzmann law misses (hydration, steric, a boundary condition closer to constant "
                        "charge than fitted)")
                     + " has been absorbed by the van der Waals term. Fit from farther out "
                     "(separation_range), add a short-range law (the 'force_law' model), or fix A"
                     + ("; or use the exact double layer (double_layer='poisson_boltzmann')"
                        if self.double_layer == "weak_overlap" else "")))
        elif not self.terms.two_potentials and A < 0 and se_A is not None:
            # negative within 2 SE: the large-error warning alone blamed the noise ("van der Waals is below the
            # noise"), but an exact Poisson-Boltzmann law at 0.1 mM (constant charge, -100 mV, offset fixed)
            # fitted with the weak-overlap law gave A = -8.3e-21 +/- 5.2e-21 J at a reduced chi-square of 16
            for k, w in enumerate(out):
                if isinstance(w, UnconstrainedParameterWarning) and w.parameter == "A":
                    out[k] = UnconstrainedParameterWarning(
                        "A", str(w).split(": ", 1)[1] + f"; it also came out negative (A = {A:.3g} J +/- {se_A:.2g}, "
                        "within 2 standard errors of 0), which like surfaces across one liquid never have: if the "
                        "fit is poor (a reduced chi-square well above 1 with the law's own errors), a short-range "
                        "repulsion the law misses has been absorbed by the van der Waals term -- fit from farther "
                        "out, fix A, or use a law with that repulsion")
        lam_salt = self.salt_debye_length()
        free = self.terms.screening
        if lam_salt is not None and stderr.get(free) is not None:
            lam = self._debye_length(values)
            se = stderr[free]
            if free == "concentration":  # lambda ~ c^-1/2
                se = 0.5 * lam * se / float(values["concentration"])
            if math.isfinite(se) and abs(lam - lam_salt) > max(SALT_TOLERANCE * lam_salt, 3.0 * se):
                stated = (f"{self.salt:.3g} mol/L" if self.salt is not None else
                          f"ions {self.terms.options['poisson_boltzmann_electrolyte']['ions']}")
                out.append(ImplausibleResultWarning(
                    free, f"the fitted Debye length {lam:.3g} m (+/- {se:.2g}) contradicts the stated salt "
                          f"{stated}, whose Debye length is {lam_salt:.3g} m: other ions (buffer, "
                          "dissolved CO2, a multivalent salt), a wrong zero of separation, or a law beyond weak "
                          "overlap"))
        return out
