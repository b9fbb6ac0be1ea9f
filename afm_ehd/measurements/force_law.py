"""Static force laws F_s(D): the data a force curve reduces to once the drag is removed.

:class:`StaticForceLaw` is produced by
:func:`afm_ehd.analysis.forcecurves.static_law` (and binned, or a
velocity series), read and written by :mod:`afm_ehd.io.force_laws`, and
fitted by the ``"force_law"`` and ``"dlvo"`` models of
:mod:`afm_ehd.analysis.fitting`; it lives here, with the other measured
data, so that none of these needs another's package.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics._checks import shown
from ..physics.units import warn_if_implausible

__all__ = ["StaticForceLaw", "derjaguin_energy"]


@dataclass(frozen=True)
class StaticForceLaw:
    """A static force law F_s(D) with per-point standard errors.

    Attributes
    ----------
    separation : ndarray
        D [m], in the order measured.
    force : ndarray
        F_s [N], repulsive positive.
    force_se : ndarray
        Standard error of each F_s value [N] (noise, baseline and drag model).
    segment : str
        ``approach``, ``retract`` or ``binned``/``velocity series``.
    radius : float
        Probe radius R [m].
    correlation_length : float
        Correlation length of the errors [samples] (1 for binned laws).
    separation_se : float
        Standard error of the zero of separation [m] (0 when given or free).
    zero : str
        How the zero of separation was set (see ``zero_separation``).
    excluded : int
        Samples of the segment left out (gap below the drag model's minimum,
        i.e. contact), counted so nothing disappears silently.
    curve : str
        Name of the source curve.
    random_se : ndarray or None
        The part of ``force_se`` that varies from sample to sample [N]
        (None: all of it).
    systematic : ndarray or None
        (n, m) force changes [N] for a one-SE change of each of m error
        sources shared by all samples (baseline coefficients, viscosity,
        radius, zero, drag model); ``force_se**2 = random_se**2 +
        sum(systematic**2, axis=1)``. Fits propagate them with their
        correlation (:func:`~afm_ehd.analysis.fitting.fit`'s
        ``errors="model"``).
    """

    separation: np.ndarray
    force: np.ndarray
    force_se: np.ndarray
    segment: str
    radius: float
    correlation_length: float = 1.0
    separation_se: float = 0.0
    zero: str = "given"
    excluded: int = 0
    curve: str = ""
    random_se: np.ndarray | None = None
    systematic: np.ndarray | None = None

    def __post_init__(self):
        # SI plausibility as for curves and scenes (UnitWarning): separations typed in nm give a law over
        # 1..400 "m", forces typed in nN one of 1..1000 "N"; nothing else would say so. The radius is not
        # checked here: it comes from CurveMetadata, DragModel or a CLI option, which have warned already
        where = f"StaticForceLaw {self.curve}".rstrip()
        D, F = np.asarray(self.separation, dtype=float), np.asarray(self.force, dtype=float)
        if D.size and np.all(np.isfinite(D)):
            warn_if_implausible(where, "largest |separation|", float(np.max(np.abs(D))), kind="gap")
        if F.size and np.all(np.isfinite(F)):
            warn_if_implausible(where, "largest |force|", float(np.max(np.abs(F))), kind="force")

    def __len__(self) -> int:
        return self.separation.size

    def to_dataframe(self):
        """Columns ``separation, force, force_se, energy, energy_se`` (SI units)."""
        import pandas as pd

        w, w_se = derjaguin_energy(self)
        return pd.DataFrame({"separation": self.separation, "force": self.force, "force_se": self.force_se,
                             "energy": w, "energy_se": w_se})

    def binned(self, width: float, *, minimum: float | None = None, maximum: float | None = None) -> "StaticForceLaw":
        """Means over separation bins of ``width`` [m], with coloured-noise-aware standard errors.

        The random part of a bin's SE is ``sqrt(mean(random_se^2) / n_eff)``
        with ``n_eff = n / tau`` (at least 1), tau the correlation length;
        systematic parts are averaged, not reduced.
        Empty bins are left out.
        """
        if not (width > 0 and math.isfinite(width)):
            raise ValueError(f"width must be finite and > 0 m, got {shown(width)}")
        lo = self.separation.min() if minimum is None else minimum
        hi = self.separation.max() if maximum is None else maximum
        edges = np.arange(lo, hi + width, width)
        idx = np.digitize(self.separation, edges) - 1
        keep = (idx >= 0) & (idx < edges.size - 1)
        rnd = self.force_se if self.random_se is None else self.random_se
        D, F, S, R_, G = [], [], [], [], []
        for b in np.unique(idx[keep]):
            m = idx == b
            neff = max(1.0, int(m.sum()) / max(self.correlation_length, 1.0))
            D.append(self.separation[m].mean())
            F.append(self.force[m].mean())
            R_.append(math.sqrt(float(np.mean(rnd[m] ** 2)) / neff))
            # systematic errors do not average out: the bin keeps their mean
            g = self.systematic[m].mean(axis=0) if self.systematic is not None else np.zeros(0)
            G.append(g)
            S.append(math.sqrt(R_[-1] ** 2 + float(g @ g)))
        return StaticForceLaw(np.array(D), np.array(F), np.array(S), self.segment, self.radius, 1.0,
                              self.separation_se, self.zero, self.excluded, self.curve, np.array(R_),
                              np.array(G) if self.systematic is not None else None)


def derjaguin_energy(law: StaticForceLaw):
    """Interaction energy per area between flat plates, ``W(D) = F_s(D) / (2 pi R)`` [J/m^2], and its SE."""
    c = 1.0 / (2.0 * math.pi * law.radius)
    return law.force * c, law.force_se * c
