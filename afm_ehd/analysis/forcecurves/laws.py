"""Approach against retract static force laws: hysteresis left after drag removal.

The static law itself (:class:`~afm_ehd.measurements.StaticForceLaw`) is measured data and lives in
:mod:`afm_ehd.measurements.force_law`.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ...measurements.force_law import StaticForceLaw
from .errors import HysteresisWarning

__all__ = ["Hysteresis", "compare_segments"]


@dataclass(frozen=True)
class Hysteresis:
    """Approach minus retract static force on common separation bins.

    Attributes
    ----------
    separation, difference, difference_se : ndarray
        Bin centres [m], F_approach - F_retract [N] and its SE [N].
    chi2 : float
        Sum of (difference / SE)^2.
    dof : int
        Number of bins.
    significant : bool
        True when chi2 exceeds the 0.1 % tail of the chi-square law: the
        difference is not noise and, after drag removal, not hydrodynamic.
    """

    separation: np.ndarray
    difference: np.ndarray
    difference_se: np.ndarray
    chi2: float
    dof: int
    significant: bool

    @property
    def max_difference(self) -> float:
        """Largest |difference| [N]."""
        return float(np.max(np.abs(self.difference))) if self.difference.size else 0.0


def compare_segments(approach: StaticForceLaw, retract: StaticForceLaw, width: float, *, warn: bool = True
                     ) -> Hysteresis:
    """Compare approach and retract static laws on bins of ``width`` [m] both cover.

    Issues :class:`HysteresisWarning` (if ``warn``) when the difference is
    significant: hysteresis left after drag removal is not hydrodynamic
    (adhesion, slow relaxation of the coating, a wrong drag model).
    """
    from scipy.stats import chi2 as chi2_law

    lo = max(approach.separation.min(), retract.separation.min())
    hi = min(approach.separation.max(), retract.separation.max())
    if not hi > lo + width:
        raise ValueError(f"approach and retract share no separation range wider than {width!r} m "
                         f"(common range [{lo!r}, {hi!r}] m)")
    a = approach.binned(width, minimum=lo, maximum=hi)
    r = retract.binned(width, minimum=lo, maximum=hi)
    ea = np.floor((a.separation - lo) / width).astype(int)
    er = np.floor((r.separation - lo) / width).astype(int)
    common, ia, ir = np.intersect1d(ea, er, return_indices=True)
    diff = a.force[ia] - r.force[ir]
    se = np.hypot(a.force_se[ia], r.force_se[ir])
    x2 = float(np.sum((diff / se) ** 2))
    dof = int(common.size)
    sig = bool(x2 > chi2_law.ppf(0.999, dof))
    out = Hysteresis(lo + (common + 0.5) * width, diff, se, x2, dof, sig)
    if sig and warn:
        j = int(np.argmax(np.abs(diff / se)))
        warnings.warn(HysteresisWarning(
            f"curve {approach.curve}: approach and retract static forces differ (chi2 = {x2:.3g} over {dof} bins); "
            f"largest at D = {out.separation[j]:.3g} m: {diff[j]:.3g} N ({abs(diff[j] / se[j]):.1f} SE). After drag "
            "removal this is not hydrodynamic: adhesion, coating relaxation or a wrong drag model"), stacklevel=2)
    return out
