"""Force against tip position from a measured curve: what the indentation fits and estimators work on.

Sign conventions (:mod:`afm_ehd.measurements.curve`): the base height Z
falls on approach, the deflection d is positive when the tip is pushed away
from the sample and the force ``F = k d`` is repulsive positive. The tip sits
at ``x = Z + d`` and the indentation is

    ``delta = x_c - x = (Z_c - Z) - (d - d_c)``,

the tip's travel past the contact point ``x_c`` (the tip position where it
touches the undeformed sample): the base's travel minus the cantilever's
bending. ``delta > 0`` in contact. A fitted contact point is a tip position
[m] in the curve's own height reference, like nanite's.

This module imports nothing of the fitting layer: the fit model
(:mod:`afm_ehd.analysis.fitting.indentation`) imports it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...measurements import CurveDataError, ForceCurve

__all__ = ["IndentationData", "indentation_data", "tip_position", "robust_sigma"]


def robust_sigma(r) -> float:
    """Standard deviation of Gaussian noise from the median absolute deviation (outliers do not count)."""
    r = np.asarray(r, dtype=float)
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


@dataclass(frozen=True, eq=False)
class IndentationData:
    """One segment of a force curve as force against tip position.

    Parameters
    ----------
    tip_position : array
        x = base height + deflection [m], in the order recorded.
    force : array
        F [N], repulsive positive (baseline not subtracted: the fits carry a
        ``baseline`` offset).
    force_se : float
        Standard error of one force sample [N] (the baseline's noise), > 0.
    curve : str
        Name of the curve.
    segment : str
        "approach" or "retract".
    base_height : array, optional
        Z [m], for plots.
    start : object, optional
        A contact-point estimate made on the whole segment before it was
        windowed (:class:`~afm_ehd.analysis.indentation.ContactPointEstimate`);
        the fits start from it, since a window may hold no baseline.
    """

    tip_position: np.ndarray
    force: np.ndarray
    force_se: float
    curve: str = "curve"
    segment: str = "approach"
    base_height: np.ndarray | None = None
    start: object = None

    def __post_init__(self):
        x = np.array(self.tip_position, dtype=float).ravel()
        F = np.array(self.force, dtype=float).ravel()
        if x.size != F.size:
            raise ValueError(f"curve {self.curve}: tip_position has {x.size} samples, force {F.size}")
        if x.size < 8:
            raise ValueError(f"curve {self.curve}: {x.size} samples in the {self.segment}; an indentation fit "
                             "needs >= 8")
        for name, arr in (("tip_position", x), ("force", F)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"curve {self.curve}: {name} holds non-finite values")
        se = float(self.force_se)
        if not (math.isfinite(se) and se > 0):
            raise ValueError(f"curve {self.curve}: force_se must be finite and > 0 N, got {self.force_se!r}")
        x.setflags(write=False)
        F.setflags(write=False)
        object.__setattr__(self, "tip_position", x)
        object.__setattr__(self, "force", F)
        object.__setattr__(self, "force_se", se)
        if self.base_height is not None:
            z = np.array(self.base_height, dtype=float).ravel()
            z.setflags(write=False)
            object.__setattr__(self, "base_height", z)

    @property
    def size(self) -> int:
        return int(self.force.size)

    def indentation(self, contact_point: float) -> np.ndarray:
        """delta = contact_point - x [m] (> 0 in contact)."""
        return float(contact_point) - self.tip_position

    def window(self, mask, start=None) -> "IndentationData":
        """The samples where ``mask`` is true (``start``: the whole segment's contact-point estimate)."""
        mask = np.asarray(mask, dtype=bool)
        return IndentationData(self.tip_position[mask], self.force[mask], self.force_se, self.curve, self.segment,
                               None if self.base_height is None else self.base_height[mask],
                               start if start is not None else self.start)


def tip_position(curve: ForceCurve) -> tuple[np.ndarray, np.ndarray]:
    """``(tip position x = Z + d [m], force F = k d [N])`` of every sample of ``curve``.

    The force is the raw ``force`` column when the curve has one, else
    ``k * deflection``; the deflection is ``force / k`` or the ``deflection``
    column (``deflection_voltage`` times the sensitivity). Raises
    :class:`CurveDataError` naming the missing calibration.
    """
    z = np.asarray(curve["base_height"], dtype=float)
    if "force" in curve:
        F = np.asarray(curve["force"], dtype=float)
        k = curve.require("spring_constant", "to turn the force into the cantilever deflection (tip position)")
        d = F / k
    else:
        if "deflection" in curve:
            d = np.asarray(curve["deflection"], dtype=float)
        else:
            s = curve.require("sensitivity", "to convert the deflection from volts to metres")
            d = np.asarray(curve["deflection_voltage"], dtype=float) * s
        k = curve.require("spring_constant", "to turn the deflection into a force")
        F = k * d
    return z + d, F


def indentation_data(curve: ForceCurve, segment: str = "approach", *, force_se: float | None = None,
                     baseline_fraction: float = 0.3) -> IndentationData:
    """One segment of ``curve`` as :class:`IndentationData`.

    Parameters
    ----------
    curve : ForceCurve
        A measured curve (raw columns as read; nothing needs preprocessing).
    segment : {"approach", "retract"}
    force_se : float, optional
        Standard error of a force sample [N]; default the robust standard
        deviation of the force about a straight line over the
        ``baseline_fraction`` of the segment farthest from the sample.
    baseline_fraction : float
        In (0, 1).

    Raises
    ------
    CurveDataError
        No such segment, a missing calibration, or a flat (noise-free) baseline.
    """
    if not isinstance(curve, ForceCurve):
        raise TypeError(f"curve must be a ForceCurve (afm_ehd.io.read_curves), got {type(curve).__name__}")
    if segment not in ("approach", "retract"):
        raise ValueError(f"segment must be 'approach' or 'retract', got {segment!r}")
    if not (isinstance(baseline_fraction, (int, float)) and 0.0 < baseline_fraction < 1.0):
        raise ValueError(f"baseline_fraction must be a fraction in (0, 1), got {baseline_fraction!r}")
    seg = curve.segment_slices()
    if segment not in seg:
        raise CurveDataError(curve.name, "segment", f"no {segment!r} segment (has {list(seg)})")
    x, F = tip_position(curve)
    sl = seg[segment]
    x, F, z = x[sl], F[sl], np.asarray(curve["base_height"], dtype=float)[sl]
    if force_se is None:
        far = far_region(z, baseline_fraction)
        if far.sum() < 8:
            raise CurveDataError(curve.name, "base_height", f"only {int(far.sum())} samples in the far "
                                                            f"{baseline_fraction:.0%} of the {segment}: too few for "
                                                            "a baseline")
        coef = np.polyfit(x[far], F[far], 1)
        force_se = robust_sigma(F[far] - np.polyval(coef, x[far]))
        if not force_se > 0:
            force_se = float(np.std(F[far] - np.polyval(coef, x[far])))
        if not force_se > 0:
            raise CurveDataError(curve.name, "force", f"the far {baseline_fraction:.0%} of the {segment} is exactly "
                                                      "a straight line (no noise): pass force_se= [N]")
    return IndentationData(x, F, force_se, curve.name, segment, z)


def far_region(z, fraction: float) -> np.ndarray:
    """Mask of the samples within the ``fraction`` of the base-height travel farthest from the sample."""
    z = np.asarray(z, dtype=float)
    lo, hi = float(z.min()), float(z.max())
    return z >= hi - fraction * (hi - lo)
