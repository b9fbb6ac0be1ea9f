"""Adhesion from the retract: pull-off force, its position and the work of separation."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...measurements import ForceCurve
from .data import far_region, indentation_data, robust_sigma

__all__ = ["Adhesion", "adhesion"]


@dataclass(frozen=True)
class Adhesion:
    """What the retract tells about adhesion.

    Attributes
    ----------
    pull_off_force : float
        Depth of the force minimum below the retract's baseline [N] (>= 0;
        the tip pulls off the sample at ``-pull_off_force``).
    pull_off_position : float
        Tip position at the minimum [m].
    work : float
        Work of separation [J]: the area between the baseline and the force
        where the force is below it, integrated over the tip position from
        the deepest point of the retract to the end of the adhesive region.
    baseline : float
        The retract's far baseline [N] at the pull-off position.
    noise : float
        Standard deviation of the baseline noise [N].
    significant : bool
        Whether the pull-off force exceeds 5 noise standard deviations.
    """

    pull_off_force: float
    pull_off_position: float
    work: float
    baseline: float
    noise: float
    significant: bool

    def work_of_adhesion(self, radius: float, theory: str = "jkr") -> float:
        """W [J/m^2] from the pull-off force: ``F / (3/2 pi R)`` (JKR, load control) or ``F / (2 pi R)`` (DMT)."""
        r = float(radius)
        if not (r > 0 and math.isfinite(r)):
            raise ValueError(f"radius must be finite and > 0 m, got {radius!r}")
        if theory not in ("jkr", "dmt"):
            raise ValueError(f"theory must be 'jkr' or 'dmt', got {theory!r}")
        return self.pull_off_force / ((1.5 if theory == "jkr" else 2.0) * math.pi * r)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def adhesion(curve: ForceCurve, *, baseline_fraction: float = 0.3) -> Adhesion:
    """Pull-off force and work of separation from the retract segment of ``curve``.

    The baseline is a straight line in tip position fitted to the
    ``baseline_fraction`` of the retract farthest from the sample.

    Raises
    ------
    CurveDataError
        No retract segment, or a missing calibration.
    """
    data = indentation_data(curve, "retract", baseline_fraction=baseline_fraction)
    x, F, z = data.tip_position, data.force, data.base_height
    far = far_region(z, baseline_fraction)
    coef = np.polyfit(x[far], F[far], 1)
    r = F - np.polyval(coef, x)
    sigma = robust_sigma(r[far]) or float(np.std(r[far]))
    i = int(np.argmin(r))
    depth = float(-r[i])
    if depth <= 0:
        depth = 0.0
    # work: from the deepest indentation (start of the retract) outwards, area where the force is below the baseline
    start = int(np.argmin(z))
    seg = slice(start, None)
    neg = np.minimum(r[seg], 0.0)
    xs = x[seg]
    work = float(-np.sum(0.5 * (neg[1:] + neg[:-1]) * np.diff(xs))) if xs.size > 1 else 0.0
    return Adhesion(depth, float(x[i]), max(work, 0.0), float(np.polyval(coef, x[i])), float(sigma),
                    bool(depth > 5.0 * sigma))

