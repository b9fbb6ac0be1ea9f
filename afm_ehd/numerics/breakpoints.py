"""Where a sampled pressure is not smooth: edges of its support, jumps and kinks.

Panel quadrature converges spectrally only where the integrand is smooth on
every panel. A uniform disc load (a jump at its edge) or a Hertz pressure (a
square-root edge) left inside a panel costs 1-2 % of the deflection at the
default grid, so :meth:`~afm_ehd.scene.ElasticHalfSpace.deflection` looks for
such points in the callable it is given and puts panel edges there.

Detection works on two uniform samples (linear in ``r`` and in ``log r``),
each smooth in its own variable for a smooth pressure: an edge of the
support is a change between exact zero and non-zero; a jump is a first
difference far larger than both neighbours; a kink is a change of slope far
larger than both neighbours. Each candidate is then located by bisection to
about 1e-13 of its radius.
"""
from __future__ import annotations

import numpy as np

__all__ = ["find_breakpoints"]

_SAMPLES = 2049
_ANOMALY = 8.0  # how much larger than both neighbours a difference must be to count
_BISECTIONS = 60
_MERGE = 5e-3  # candidates closer than this (relative) are one breakpoint


def _values(pressure, r) -> np.ndarray:
    return np.asarray(pressure(np.asarray(r, dtype=float)), dtype=float)


def _bisect_edge(pressure, a: float, b: float) -> float:
    """The point in [a, b] where ``pressure`` changes between zero and non-zero."""
    za = _values(pressure, [a])[0] != 0.0
    for _ in range(_BISECTIONS):
        m = 0.5 * (a + b)
        if m <= a or m >= b:
            break
        if (_values(pressure, [m])[0] != 0.0) == za:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def _bisect_jump(pressure, a: float, b: float) -> float:
    """Keep the half of [a, b] across which ``pressure`` changes most."""
    pa, pb = _values(pressure, [a, b])
    for _ in range(_BISECTIONS):
        m = 0.5 * (a + b)
        if m <= a or m >= b:
            break
        pm = _values(pressure, [m])[0]
        if abs(pm - pa) >= abs(pb - pm):
            b, pb = m, pm
        else:
            a, pa = m, pm
    return 0.5 * (a + b)


def _bisect_kink(pressure, a: float, b: float) -> float:
    """Keep the half of [a, b] whose midpoint departs most from the chord (a slope change)."""
    for _ in range(_BISECTIONS):
        m = 0.5 * (a + b)
        if m <= a or m >= b:
            break
        q1, q3 = 0.5 * (a + m), 0.5 * (m + b)
        pa, p1, pm, p3, pb = _values(pressure, [a, q1, m, q3, b])
        if abs(p1 - 0.5 * (pa + pm)) >= abs(p3 - 0.5 * (pm + pb)):
            b = m
        else:
            a = m
    return 0.5 * (a + b)


def _anomalies(d: np.ndarray, floor: float, gap: int = 1) -> np.ndarray:
    """Indices where |d| exceeds ``floor`` and ``_ANOMALY`` times both neighbours ``gap`` away.

    (A kink between two samples shows in two neighbouring second differences,
    so those are compared with the ones two places away.)
    """
    a = np.abs(d)
    if a.size <= 2 * gap:
        return np.array([], dtype=int)
    pad = np.full(gap, np.inf)
    left = np.concatenate([pad, a[:-gap]])
    right = np.concatenate([a[gap:], pad])
    # an end of the sample has one neighbour only
    left[:gap], right[-gap:] = right[:gap], left[-gap:]
    hit = (a > floor) & (a > _ANOMALY * np.maximum(left, right))
    hit[:gap + 1] = hit[-gap - 1:] = False  # the ends have too few neighbours to judge
    return np.flatnonzero(hit)


def _scan(pressure, x: np.ndarray, to_r) -> list[tuple[int, float]]:
    """Candidates ``(kind, radius)`` from one uniform sample ``x`` (``r = to_r(x)``); kind 0 edge, 1 jump, 2 kink."""
    r = to_r(x)
    v = _values(pressure, r)
    scale = float(np.abs(v).max())
    if scale == 0.0:
        return []
    found = []
    nz = v != 0.0
    for i in np.flatnonzero(nz[:-1] != nz[1:]):
        if max(abs(v[i]), abs(v[i + 1])) > 1e-10 * scale:  # not a tail underflowing to zero
            found.append((0, _bisect_edge(pressure, r[i], r[i + 1])))
    dv = np.diff(v)
    for i in _anomalies(dv, 1e-6 * scale):
        found.append((1, _bisect_jump(pressure, r[i], r[i + 1])))
    d2 = np.diff(dv)  # slope change at sample i + 1 (uniform spacing in x)
    for i in _anomalies(d2, 1e-6 * scale, gap=2):
        found.append((2, _bisect_kink(pressure, r[max(i - 1, 0)], r[min(i + 3, r.size - 1)])))
    return found


def find_breakpoints(pressure, r_min: float, r_max: float, max_points: int = 16) -> tuple:
    """Radii in (0, r_max) where ``pressure(r)`` jumps, has a kink, or its support ends.

    Parameters
    ----------
    pressure : callable
        Vectorised ``p(r)`` [Pa].
    r_min, r_max : float
        The range searched [m]: linearly over [0, r_max] and logarithmically
        over [r_min, r_max].
    max_points : int
        At most this many breakpoints are returned (the first ones in
        radius); a pressure with more is treated as rough everywhere.

    Returns
    -------
    tuple of float
        Sorted radii [m] in (r_min, r_max); candidates closer than 0.5 % of
        their radius count once (an edge of the support before a jump
        before a kink).
    """
    lin = _scan(pressure, np.linspace(0.0, r_max, _SAMPLES), lambda x: x)
    log = _scan(pressure, np.linspace(np.log(r_min), np.log(r_max), _SAMPLES), np.exp)
    # the steep flank of an edge looks like a jump or kink one sample away: an edge wins over
    # a jump, a jump over a kink, within _MERGE of its radius
    accepted = []
    for _, b in sorted(c for c in lin + log if r_min < c[1] < r_max * (1 - 1e-9)):
        if not any(abs(b - c) <= _MERGE * c for c in accepted):
            accepted.append(b)
    return tuple(float(b) for b in sorted(accepted)[:max_points])
