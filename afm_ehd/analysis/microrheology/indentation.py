r"""Working indentation from the approach: contact point by Hertz linearisation.

On the approach, with the deflection baseline :math:`d_0` removed
(:math:`d_r = d - d_0`), a contact :math:`F = C\delta^n` (:math:`n = 3/2`
paraboloid and sphere, 2 cone and pyramid) makes :math:`d_r^{1/n}` linear in
the tip position :math:`w = z + d_r`:
:math:`d_r^{1/n} = (C/k)^{1/n}(z_c - w)`. A straight line through the
samples with :math:`d_r` between ``force_range`` of its largest value
(default 10-90 %) gives the contact point :math:`z_c = -\alpha/\beta` and
its standard error (delta method, residual scatter). The baseline
:math:`d_0` is the mean deflection of the first ``baseline`` fraction of
the approach (default 30 %). The working indentation of a modulation
segment is then :math:`\delta_0 = z_c - \overline{(z + d_r)}`.

This is a closed-form linear regression, not a model fit; where the
approach has no clean baseline give ``indentation=`` (or
``contact_point=``) to :func:`~afm_ehd.analysis.microrheology.analyse_curve`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...measurements import CurveDataError, ForceCurve

__all__ = ["ContactPoint", "contact_point"]


@dataclass(frozen=True)
class ContactPoint:
    """Contact point of an approach.

    Attributes
    ----------
    base_height : float
        z_c [m]: base height at which the undeflected tip touches the sample.
    base_height_se : float
        Its standard error [m].
    baseline : float
        Deflection baseline d_0 [m].
    samples : int
        Samples in the regression.
    """

    base_height: float
    base_height_se: float
    baseline: float
    samples: int


def contact_point(curve: ForceCurve, exponent: float = 1.5, *, baseline: float = 0.3,
                  force_range: tuple = (0.1, 0.9)) -> ContactPoint:
    """Contact point z_c [m] of the curve's approach (module notes).

    Raises
    ------
    CurveDataError
        No approach, fewer than 5 samples in ``force_range``, or no deflection rise.
    """
    if not 0.0 < baseline < 1.0:
        raise ValueError(f"baseline must be a fraction in (0, 1), got {baseline!r}")
    lo, hi = force_range
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"force_range must be (lo, hi) with 0 <= lo < hi <= 1, got {force_range!r}")
    seg = curve.segment("approach")
    if "deflection" not in seg:
        raise CurveDataError(curve.name, "deflection", "the contact point needs the deflection column")
    z, d = seg["base_height"], seg["deflection"]
    nb = max(3, int(baseline * z.size))
    d0 = float(np.mean(d[:nb]))
    dr = d - d0
    top = float(dr.max())
    if not top > 0:
        raise CurveDataError(curve.name, "deflection", "the approach shows no deflection rise: no contact")
    sel = (dr >= lo * top) & (dr <= hi * top)
    sel[:nb] = False
    if sel.sum() < 5:
        raise CurveDataError(curve.name, "deflection", f"only {int(sel.sum())} approach samples between "
                                                       f"{lo:.0%} and {hi:.0%} of the largest deflection; "
                                                       "give indentation= or contact_point=")
    u = dr[sel] ** (1.0 / exponent)
    w = z[sel] + dr[sel]
    X = np.column_stack([np.ones_like(w), w - w.mean()])
    coef, res, *_ = np.linalg.lstsq(X, u, rcond=None)
    a, b = coef
    if not b < 0:
        raise CurveDataError(curve.name, "deflection", "the deflection does not grow as the tip moves into the "
                                                       "sample on the approach; give indentation=")
    n = u.size
    s2 = float(np.sum((u - X @ coef) ** 2)) / max(n - 2, 1)
    cov = s2 * np.linalg.inv(X.T @ X)
    zc = w.mean() - a / b
    g = np.array([-1.0 / b, a / b ** 2])
    se = math.sqrt(max(float(g @ cov @ g), 0.0))
    return ContactPoint(float(zc), se, d0, int(n))
