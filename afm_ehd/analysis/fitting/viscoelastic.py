r"""The ``"viscoelastic"`` fit model: a measured complex modulus spectrum against the physics' models.

Data: storage and loss moduli [Pa] with standard errors at a set of
frequencies (:class:`ModulusSpectrum`, e.g. a microrheology master curve
or one curve's spectrum, see :mod:`afm_ehd.analysis.microrheology.maps`).
Models (:data:`LAWS`), from :mod:`afm_ehd.physics.viscoelasticity`:

* ``"power_law"`` -- structural damping, :math:`M^* = M_0 (i\omega\tau_0)^\alpha`
  (:class:`~afm_ehd.physics.viscoelasticity.PowerLaw`); parameters ``E0`` [Pa]
  (the modulus at :math:`\omega = 1/\tau_0`) and ``alpha``; :math:`\tau_0`
  is fixed (``time_scale``, default 1 s);
* ``"zener"`` -- the standard linear solid
  (:class:`~afm_ehd.physics.viscoelasticity.Zener`); parameters
  ``E_rubbery``, ``E_glassy`` [Pa] and ``tau`` [s].

The same parameter names serve for a shear spectrum (``quantity="G"``): they
then hold shear moduli. Residuals are ``(model - data) / se`` of the storage
and the loss parts, stacked. Trial values the physics rejects (``E_glassy
<= E_rubbery``) raise ``ValueError``, so fit with ``on_model_error =
"penalise"`` (what :func:`afm_ehd.analysis.microrheology.fit_spectrum` does).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics.viscoelasticity import PowerLaw, Zener
from .models import FitModel, register_model

__all__ = ["ModulusSpectrum", "ViscoelasticModel", "LAWS"]

#: Laws of the model and the parameters each reads.
LAWS = {"power_law": ("E0", "alpha"), "zener": ("E_rubbery", "E_glassy", "tau")}


@dataclass(frozen=True)
class ModulusSpectrum:
    """Complex modulus at several frequencies.

    Attributes
    ----------
    frequency : ndarray
        [Hz], > 0.
    storage, loss : ndarray
        M', M'' [Pa].
    storage_se, loss_se : ndarray
        Their standard errors [Pa], > 0.
    quantity : {"E", "G"}
        Young's or shear modulus (labels only).
    """

    frequency: np.ndarray
    storage: np.ndarray
    loss: np.ndarray
    storage_se: np.ndarray
    loss_se: np.ndarray
    quantity: str = "E"

    def __post_init__(self):
        arrays = {k: np.asarray(getattr(self, k), dtype=float).ravel()
                  for k in ("frequency", "storage", "loss", "storage_se", "loss_se")}
        sizes = {k: a.size for k, a in arrays.items()}
        if len(set(sizes.values())) != 1:
            raise ValueError(f"frequency, storage, loss, storage_se and loss_se must have equal lengths, got {sizes}")
        for k, a in arrays.items():
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{k} must be finite; non-finite value at index {int(np.argmin(np.isfinite(a)))}")
            object.__setattr__(self, k, a)
        if np.any(arrays["frequency"] <= 0):
            raise ValueError(f"frequency must be > 0 Hz, found {float(arrays['frequency'].min())!r}")
        for k in ("storage_se", "loss_se"):
            if np.any(arrays[k] <= 0):
                raise ValueError(f"{k} must be > 0 Pa, found {float(arrays[k].min())!r}")
        if self.quantity not in ("E", "G"):
            raise ValueError(f"quantity must be 'E' or 'G', got {self.quantity!r}")


@register_model("viscoelastic")
class ViscoelasticModel(FitModel):
    """M'(f), M''(f) against a power law or a Zener solid (module notes).

    Parameters
    ----------
    law : {"power_law", "zener"}
    time_scale : float
        tau0 [s] of the power law (fixed), > 0.
    """

    nuisance = ()

    def __init__(self, law: str = "power_law", time_scale: float = 1.0):
        if law not in LAWS:
            raise ValueError(f"law must be one of {sorted(LAWS)}, got {law!r}")
        if not (isinstance(time_scale, (int, float)) and math.isfinite(time_scale) and time_scale > 0):
            raise ValueError(f"time_scale must be finite and > 0 s, got {time_scale!r}")
        self.law = law
        self.time_scale = float(time_scale)

    def __repr__(self):
        return f"ViscoelasticModel(law={self.law!r}, time_scale={self.time_scale!r})"

    def parameter_names(self) -> tuple:
        return LAWS[self.law]

    def check_data(self, data):
        if not isinstance(data, ModulusSpectrum):
            raise TypeError(f"the 'viscoelastic' model fits a ModulusSpectrum, got {type(data).__name__}")
        return data

    def physics(self, values: dict):
        """The physics modulus model at ``values``."""
        if self.law == "power_law":
            return PowerLaw(values["E0"], values["alpha"], self.time_scale)
        return Zener(values["E_rubbery"], values["E_glassy"], values["tau"])

    def predict(self, values: dict, data: ModulusSpectrum, frequency=None) -> np.ndarray:
        """Complex modulus [Pa] at the data's frequencies (or ``frequency`` [Hz])."""
        f = data.frequency if frequency is None else np.asarray(frequency, dtype=float)
        return np.asarray(self.physics(values).complex_modulus(2.0 * math.pi * f))

    def residual(self, values: dict, data: ModulusSpectrum) -> np.ndarray:
        m = self.predict(values, data)
        return np.concatenate([(m.real - data.storage) / data.storage_se, (m.imag - data.loss) / data.loss_se])

    def guess(self, data: ModulusSpectrum, known: dict) -> dict:
        """Power law: alpha from the median loss tangent, E0 from |M*| at the frequency nearest 1/(2 pi tau0).
        Zener: E_rubbery and E_glassy from the smallest and largest storage moduli, tau from the loss peak."""
        mag = np.hypot(data.storage, data.loss)
        w = 2.0 * math.pi * data.frequency
        if self.law == "power_law":
            tan = np.median(np.clip(data.loss / np.where(data.storage > 0, data.storage, np.nan), 1e-3, 1e3))
            alpha = float(np.clip(2.0 / math.pi * math.atan(tan if np.isfinite(tan) else 0.2), 0.02, 0.98))
            i = int(np.argmin(np.abs(np.log(w * self.time_scale))))
            E0 = float(mag[i] / (w[i] * self.time_scale) ** alpha)
            return {"E0": max(E0, 1e-3), "alpha": alpha}
        er = float(max(np.min(data.storage), 1e-3 * np.max(mag)))
        eg = float(max(np.max(data.storage) * 1.5, 2.0 * er))
        tau = float(1.0 / w[int(np.argmax(data.loss))])
        return {"E_rubbery": er, "E_glassy": eg, "tau": tau}

    def bounds(self, data) -> dict:
        return {"alpha": (1e-6, 1.0 - 1e-6)} if self.law == "power_law" else {}

    def check_result(self, values, stderr, correlations, data) -> list:
        out = []
        if self.law == "zener":
            wmin, wmax = 2 * math.pi * float(data.frequency.min()), 2 * math.pi * float(data.frequency.max())
            tau = values["tau"]
            if not (0.1 / wmax <= tau <= 10.0 / wmin):
                out.append(UserWarning(f"tau = {tau:.3g} s lies outside the measured band (1/omega from "
                                       f"{1 / wmax:.3g} to {1 / wmin:.3g} s) by more than a decade: the loss peak is "
                                       "not in the data and E_glassy or E_rubbery is an extrapolation"))
        return out

    def plot(self, axes, data, values, label=""):
        """Storage and loss with error bars and the fitted law; normalised residuals below."""
        top, bottom = axes
        f = np.geomspace(data.frequency.min(), data.frequency.max(), 200)
        m = self.predict(values, data, f)
        q = data.quantity
        top.errorbar(data.frequency, data.storage, data.storage_se, fmt="o", color="C0", label=f"{q}'")
        top.errorbar(data.frequency, data.loss, data.loss_se, fmt="s", color="C3", label=f"{q}''")
        top.plot(f, m.real, "-", color="C0")
        top.plot(f, m.imag, "-", color="C3")
        top.set_xscale("log")
        top.set_yscale("log")
        top.set_ylabel(f"{q}', {q}'' [Pa]")
        top.set_title(label or f"{self.law.replace('_', ' ')} fit")
        top.legend(fontsize=7)
        r = self.residual(values, data)
        n = data.frequency.size
        bottom.plot(data.frequency, r[:n], "o", color="C0")
        bottom.plot(data.frequency, r[n:], "s", color="C3")
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xscale("log")
        bottom.set_xlabel("frequency [Hz]")
        bottom.set_ylabel("(model - data) / error")
