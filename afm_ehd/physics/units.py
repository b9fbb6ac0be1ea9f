"""Unit slips: SI values that no colloidal-probe or SFA experiment has, and the unit they were likely typed in.

Every parameter is in SI units. A value outside the range below is legal (the
computation goes on) but almost always a value typed in another unit -- a
potential of 100 meant as 100 mV, a modulus of 17.5 meant as 17.5 MPa -- so
its class warns with :class:`UnitWarning`, giving the figure, the range and
the SI value under the likely intended unit. The table is repeated in
``docs/units.md``; silence the warning with
``warnings.simplefilter("ignore", afm_ehd.UnitWarning)`` where a value really
is meant.
"""
from __future__ import annotations

import math
import os
import sys
import warnings

from .._core.errors import AfmEhdWarning

__all__ = ["UnitWarning", "PLAUSIBLE", "warn_if_implausible"]


class UnitWarning(AfmEhdWarning):
    """A parameter far outside what any experiment uses in SI units: probably typed in another unit.

    The message names the parameter, its value, the plausible SI range and
    what the value is in SI if it was meant in the likely unit (``mV`` for a
    potential, ``MPa`` or ``kPa`` for a modulus, ``nm`` for a gap, degrees
    Celsius for a temperature, ...). Nothing is changed: the computation uses
    the value as given. See ``docs/units.md`` for the ranges.
    """


def _scale(factor):
    return lambda v: v * factor


#: parameter -> (smallest, largest plausible |value| in SI, SI unit, ((unit typed, to SI), ...)).
#: The ranges are wide: they flag values off by the factor of a unit prefix, not unusual experiments.
PLAUSIBLE = {
    "radius": (1e-8, 0.1, "m", (("um", _scale(1e-6)), ("mm", _scale(1e-3)), ("nm", _scale(1e-9)))),
    "viscosity": (1e-5, 1e4, "Pa s", (("mPa s (cP)", _scale(1e-3)),)),
    "density": (100.0, 3e4, "kg/m^3", (("g/cm^3", _scale(1e3)),)),
    "youngs_modulus": (100.0, 1.2e12, "Pa", (("MPa", _scale(1e6)), ("kPa", _scale(1e3)), ("GPa", _scale(1e9)))),
    "thickness": (1e-10, 0.1, "m", (("nm", _scale(1e-9)), ("um", _scale(1e-6)), ("mm", _scale(1e-3)))),
    "gap": (1e-11, 1e-2, "m", (("nm", _scale(1e-9)), ("um", _scale(1e-6)))),
    "amplitude": (1e-13, 1e-2, "m", (("nm", _scale(1e-9)), ("um", _scale(1e-6)))),
    "frequency": (1e-6, 1e9, "Hz", (("kHz", _scale(1e3)),)),
    "speed": (1e-13, 0.1, "m/s", (("nm/s", _scale(1e-9)), ("um/s", _scale(1e-6)))),
    "hamaker": (1e-23, 1e-17, "J", (("zJ", _scale(1e-21)), ("x 1e-20 J", _scale(1e-20)))),
    "potential": (0.0, 3.0, "V", (("mV", _scale(1e-3)),)),
    "concentration": (1e-8, 10.0, "mol/L", (("mmol/L", _scale(1e-3)), ("mol/m^3 (= mmol/L)", _scale(1e-3)))),
    "debye_length": (1e-10, 1e-5, "m", (("nm", _scale(1e-9)),)),
    "temperature": (150.0, 600.0, "K", (("degrees Celsius", lambda v: v + 273.15),)),
    "surface_charge": (1e-6, 1.0, "C/m^2", (("uC/cm^2", _scale(1e-2)), ("mC/m^2", _scale(1e-3)))),
    "slip_length": (1e-12, 1e-3, "m", (("nm", _scale(1e-9)), ("um", _scale(1e-6)))),
    "spring_constant": (1e-4, 1e6, "N/m", (("mN/m", _scale(1e-3)),)),
    "sensitivity": (1e-10, 1e-5, "m/V", (("nm/V", _scale(1e-9)), ("um/V", _scale(1e-6)))),
    # forces of colloidal-probe AFM (pN) to SFA (up to ~10 mN); a force typed in nN reads as 0.1..1000 N
    "force": (1e-15, 0.1, "N", (("nN", _scale(1e-9)), ("pN", _scale(1e-12)), ("uN", _scale(1e-6)))),
    # the sampling interval of a force curve: 2 Hz to 1 GHz; time stamps in ms read as 1000x longer intervals
    "time_step": (1e-9, 0.5, "s", (("ms", _scale(1e-3)), ("us", _scale(1e-6)))),
}


def _outside_package() -> int:
    """stacklevel of the first caller outside afm_ehd (the user's line that passed the value)."""
    level, frame = 1, sys._getframe(1)
    while frame is not None and (frame.f_code.co_filename.startswith(_PACKAGE) or _generated_init(frame)):
        level, frame = level + 1, frame.f_back
    return level


def _generated_init(frame) -> bool:
    # a dataclass's generated __init__ of one of our classes (compiled from "<string>")
    owner = frame.f_locals.get("self") if frame.f_code.co_name == "__init__" else None
    return owner is not None and type(owner).__module__.startswith("afm_ehd.")


_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def warn_if_implausible(where: str, name: str, value: float, kind: str | None = None) -> None:
    """Warn (UnitWarning) if ``|value|`` lies outside the plausible SI range of ``kind`` (default ``name``).

    Zero is never flagged (it means "absent" for the laws that allow it). The
    warning points at the first caller outside afm_ehd.
    """
    lo, hi, unit, slips = PLAUSIBLE[kind or name]
    v = abs(float(value))
    if v == 0.0 or not math.isfinite(v) or lo <= v <= hi:
        return
    side = "large" if v > hi else "small"
    hints = [f"{value:g} {typed} = {to_si(value):.4g} {unit}" for typed, to_si in slips
             if lo <= abs(to_si(value)) <= hi]
    lower = f"{lo:g} to " if lo > 0 else "up to "
    msg = (f"{where}: {name} = {value:g} {unit} is implausibly {side} for SI input (expected {lower}{hi:g} {unit})"
           + (f"; if it was meant as {' or '.join(hints)}, pass that" if hints else "")
           + ". afm_ehd takes SI units only (docs/units.md)")
    warnings.warn(msg, UnitWarning, stacklevel=_outside_package())
