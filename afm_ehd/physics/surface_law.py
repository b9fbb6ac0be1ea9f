"""What every surface-force law answers: :class:`SurfaceForceLaw`, the base of the laws in
:data:`~afm_ehd.physics.surface_forces.SURFACE_FORCES`.

The solvers and :meth:`Scene.describe` ask a law how finely a grid must resolve
it, how large it can be, what it is called in the paper's dimensionless groups
and which of its methods have unchecked fast paths. Each law answers with a
value -- the defaults below are those of a long-range law of the DLVO kind,
smooth on the hydrodynamic scale -- so callers branch on values, never on
whether an attribute exists (issue 32). The base holds no dataclass fields:
the laws' constructors, equality and file layout are those of their own fields.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np

__all__ = ["SurfaceForceLaw"]


class SurfaceForceLaw:
    """Base of the surface-force laws: the questions callers ask, with documented defaults.

    A law also has ``name`` (its registry key and force-component name),
    ``pressure(h)`` [Pa], ``dpressure_dgap(h)`` [Pa/m], ``derjaguin_force(gap,
    radius)`` [N] and ``to_dict()``.

    Attributes
    ----------
    gap_scales : tuple
        ``(gap over which the pressure changes, gap beyond the apex past which
        it is negligible)`` [m] that a grid must resolve; ``()`` (default) for a
        law smooth on the hydrodynamic scale (the DLVO laws), which asks for no
        refinement.
    is_oscillating : bool
        The pressure changes sign with the gap (oscillatory solvation), so its
        local value may sit at a node: sizes are judged by :meth:`envelope`.
        Default False.
    characteristic_length : float or None
        The length [m] the minimum gap is quoted against in
        :meth:`Scene.describe` (a decay length, a molecular diameter, a brush's
        onset gap), with ``characteristic_label`` = ``(symbol, meaning)``;
        None (default) for none.
    pressure_group : tuple or None
        ``(symbol, what)`` of the paper's dimensionless group for this law's
        pressure over the viscous pressure (``("script-H", "|vdW pressure|")``
        for van der Waals); None (default): the group is named after the law.
    unchecked_methods : frozenset of str
        The methods among ``"pressure"``, ``"dpressure_dgap"``,
        ``"energy_per_area"`` and ``"derjaguin_force"`` that have an unchecked
        fast path ``<method>_unchecked`` (same values bitwise, no input checks:
        the caller has checked the gaps); empty by default.
    """

    name: ClassVar[str]
    gap_scales: ClassVar[tuple] = ()
    is_oscillating: ClassVar[bool] = False
    characteristic_length: ClassVar[float | None] = None
    characteristic_label: ClassVar[tuple | None] = None
    pressure_group: ClassVar[tuple | None] = None
    unchecked_methods: ClassVar[frozenset] = frozenset()

    def envelope(self, h):
        """The size of the pressure at gap ``h`` [m]: ``|p(h)|`` [Pa]; an oscillating law's amplitude."""
        return np.abs(self.pressure(h))

    def fast_path(self, method: str):
        """The unchecked fast path of ``method`` (a bound method), or None if the law has none."""
        return getattr(self, method + "_unchecked") if method in self.unchecked_methods else None
