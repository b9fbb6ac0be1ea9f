"""Indentation law ``exact_layer``: a paraboloid on a bonded elastic layer of any thickness, from the contact solver.

The force on a rigid paraboloid (radius R) pressed a depth delta into a
linear-elastic layer (E, nu, thickness L) bonded to a rigid base,
frictionless on top, is exactly

    ``F = F_Hertz(delta) g(chi, nu)``,  ``chi = sqrt(R delta) / L``,
    ``F_Hertz = 4/3 E/(1 - nu^2) sqrt(R) delta^(3/2)``:

scaling lengths in the plane by L and depths by L^2 / R leaves no other
parameter (the paraboloid's gap is ``r^2 / 2R - delta``). ``g`` is the
correction Dimitriadis et al. (2002) approximate by a quartic in chi; here
it comes from :func:`afm_ehd.solvers.contact.contact_curve` on the exact
layer operator, tabulated once per Poisson ratio at 96 contact radii
(a / L = 1e-3 .. 8, i.e. chi up to 4.56) and interpolated by a cubic spline
in chi through g(0) = 1 (interpolation error below 2e-7, tests). The first
table of a process costs about 0.1 s of CPU (the contact bases at the 96
radii, :class:`_Family`); every further nu reuses those bases, since only the
layer's compliance depends on nu, and costs about 3 ms (the direct
``contact_curve`` 0.12 s; the two agree to rounding, tests). Tables are kept
for the process (per nu), so a fit of E and the contact point costs what a
closed-form fit does, and a fit that varies nu about 3 ms per trial nu.

The class is registered in :data:`afm_ehd.physics.indentation.INDENTATION_LAWS`
under ``"exact_layer"`` (physics cannot import the solver, so the entry is
added here, when :mod:`afm_ehd.solvers` is imported) and has the interface
of the other laws: ``force``, ``dforce_dindentation``, ``dforce_dmodulus``,
``contact_radius``, their unchecked twins, ``correction`` (g) and ``to_dict``.
"""
from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..physics import _checks
from ..physics import indentation as _laws
from ..physics.units import warn_if_implausible

__all__ = ["ExactLayerIndentation", "layer_correction_table"]

#: contact radii of the table, in layer thicknesses
_A_OVER_L = np.geomspace(1e-3, 8.0, 96)
#: the virtual geometry the universal table is computed on (R / L = 100: delta / L = chi^2 / 100 < 0.21)
_R_V, _L_V, _E_V = 100e-6, 1e-6, 1e4
_tables: dict = {}
_lock = threading.Lock()


class _Table:
    """g(chi) and a/L(chi) for one Poisson ratio, with derivatives (cubic splines through chi = 0).

    ``direct=True`` runs :func:`~afm_ehd.solvers.contact.contact_curve` (with its a posteriori checks in
    ``stats``); otherwise the same solves come from :class:`_Family` (``stats`` None), which falls back to the
    direct curve when its basis check fails.
    """

    def __init__(self, nu: float, direct: bool = False):
        from scipy.interpolate import CubicSpline

        solved = None if direct else _family().solve(nu)
        if solved is None:
            from .contact import contact_curve
            from ..scene import ElasticLayer, Sphere

            curve = contact_curve(Sphere(_R_V), ElasticLayer(_E_V, nu, _L_V), contact_radii=_A_OVER_L * _L_V)
            d, force, self.stats = np.asarray(curve.indentation, dtype=float), np.asarray(curve.force), curve.stats
        else:
            d, force = solved
            self.stats = None
        hertz = 4.0 / 3.0 * _E_V / (1.0 - nu ** 2) * math.sqrt(_R_V) * d ** 1.5
        chi = np.sqrt(_R_V * d) / _L_V
        if not np.all(np.diff(chi) > 0):
            raise RuntimeError(f"exact_layer table for nu = {nu!r}: the indentation does not grow with the "
                               "contact radius")  # pragma: no cover - a solver failure
        self.chi_max = float(chi[-1])
        self.g = CubicSpline(np.r_[0.0, chi], np.r_[1.0, force / hertz])
        self.dg = self.g.derivative()
        # a / sqrt(R delta) -> 1 (Hertz) at chi -> 0
        self.a_ratio = CubicSpline(np.r_[0.0, chi], np.r_[1.0, _A_OVER_L / chi])


class _Family:
    """The table's contact solves for any Poisson ratio, with what does not depend on it computed once.

    At each contact radius of the table the contact solver collocates the zero gap at ``modes`` radii and sets the
    edge's stress intensity to zero: ``(H + J diag(wk (k C E* - 2)) T) c / E* + apex = -shape`` and ``edge . c = 0``
    (:meth:`afm_ehd.numerics.contact_basis.EdgeBasis.inside_parts`). Only the layer's compliance ``C(k)`` on the
    remainder's wavenumbers and ``E*`` depend on nu, so a new nu costs one compliance evaluation per wavenumber
    rule and one small product and solve per radius (about 3 ms for the 96 radii against 0.12 s for
    ``contact_curve``), with the same bases, collocation radii, modes and linear algebra as the direct curve: the
    two agree to rounding (tests/test_indentation_exact_layer.py). The direct curve's basis check (the widest
    radius re-solved with twice the modes, :data:`~afm_ehd.solvers.contact.MODES_RTOL`) is repeated per nu; where
    it fails the table falls back to the direct curve, which refines the basis.
    """

    def __init__(self):
        from .contact import MAX_MODES, _Contact
        from ..scene import ElasticLayer, Sphere

        self.probe = Sphere(_R_V)
        # any nu: the parts kept do not depend on it (the wall's compliance enters only in solve)
        problem = _Contact(self.probe, ElasticLayer(_E_V, 0.5, _L_V), None, None)
        radii = _A_OVER_L * _L_V
        self.rows = [self._row(problem, float(a), problem.modes_for(float(a))) for a in radii]
        m = self.rows[-1][0]
        self.check = self._row(problem, float(radii[-1]), min(2 * m, MAX_MODES) if m < MAX_MODES else (3 * m) // 4)
        # all rows' wavenumbers in one array: the compliance is evaluated in one call per nu
        rows = self.rows + [self.check]
        self.k_all = np.concatenate([row[3] for row in rows])
        self.wk_all = np.concatenate([row[4] for row in rows])
        self.slices = np.cumsum([0] + [row[3].size for row in rows])
        # rows of one basis size solved as one stack (wavenumbers padded with a zero kernel)
        zero = self.k_all.size  # index of the appended zero
        self.groups = []
        for modes in sorted({row[0] for row in self.rows}):
            idx = [i for i, row in enumerate(self.rows) if row[0] == modes]
            nk = max(self.rows[i][3].size for i in idx)
            kidx = np.full((len(idx), nk), zero)
            J = np.zeros((len(idx), modes, nk))
            T = np.zeros((len(idx), nk, modes))
            for j, i in enumerate(idx):
                n = self.rows[i][3].size
                kidx[j, :n] = np.arange(self.slices[i], self.slices[i + 1])
                J[j, :, :n], T[j, :n] = self.rows[i][5], self.rows[i][6]
            mat = np.zeros((len(idx), modes + 1, modes + 1))
            mat[:, :modes, :modes] = [self.rows[i][2] for i in idx]
            mat[:, :modes, modes] = [[self.rows[i][1]] * modes for i in idx]
            mat[:, modes, :modes] = self.rows[idx[0]][7]
            rhs = np.zeros((len(idx), modes + 1))
            rhs[:, :modes] = [-self.rows[i][8] for i in idx]
            self.groups.append((np.array(idx), modes, kidx, J, T, mat, rhs))
        self.count = len(self.rows)
        self.widest = float(radii[-1])
        self.rows = None  # (their arrays live on in the groups)

    @staticmethod
    def _row(problem, a, modes):
        from ..numerics.contact_basis import edge_values

        basis, r_col, _, shape = problem._setup(a, modes)
        H, k, wk, J, T = basis.inside_parts(r_col)
        return modes, a, H, k, wk, J, T, edge_values(modes), np.asarray(shape, dtype=float)

    @staticmethod
    def _solve_row(row, kernel):
        modes, a, H, _, _, J, T, edge, shape = row
        mat = np.empty((modes + 1, modes + 1))
        mat[:modes, :modes] = H + J @ (kernel[:, None] * T)
        mat[:modes, modes] = a
        mat[modes, :modes] = edge
        mat[modes, modes] = 0.0
        sol = np.linalg.solve(mat, np.r_[-shape, 0.0])
        return -sol[modes] * a, 2.0 * math.pi * a * a * sol[0]  # indentation [m], force over E* [N/Pa]

    def solve(self, nu: float):
        """(indentation [m], force [N]) at the table's contact radii for ``nu``, or None if the basis check fails."""
        from .contact import MODES_RTOL
        from ..scene import ElasticLayer

        response = ElasticLayer(_E_V, nu, _L_V).response
        estar = float(response.plane_strain_modulus)
        k = self.k_all
        kernel = self.wk_all * (k * np.asarray(response.compliance(k), dtype=float) * estar - 2.0)
        sl = self.slices
        padded = np.r_[kernel, 0.0]
        d, force = np.empty(self.count), np.empty(self.count)
        a = _A_OVER_L * _L_V
        for idx, modes, kidx, J, T, mat0, rhs in self.groups:
            mat = mat0.copy()
            mat[:, :modes, :modes] += (J * padded[kidx][:, None, :]) @ T
            sol = np.linalg.solve(mat, rhs[..., None])[..., 0]
            d[idx] = -sol[:, modes] * a[idx]
            force[idx] = 2.0 * math.pi * a[idx] ** 2 * sol[:, 0] * estar
        d2, f2 = self._solve_row(self.check, kernel[sl[-2]:])
        f2 *= estar
        d_scale = max(abs(d[-1]), float(self.probe.height(self.widest)), 1e-300)
        err = max(abs(f2 - force[-1]) / max(float(np.abs(force).max()), 1e-300), abs(d2 - d[-1]) / d_scale)
        return (d, force) if err <= MODES_RTOL else None


_family_instance = []


def _family() -> _Family:
    if not _family_instance:
        _family_instance.append(_Family())
    return _family_instance[0]


def layer_correction_table(poisson_ratio: float) -> _Table:
    """The (cached) table of the correction g(chi) for one Poisson ratio (module notes)."""
    nu = _checks.poisson_ratio("poisson_ratio", poisson_ratio)
    key = round(float(nu), 12)
    table = _tables.get(key)
    if table is None:
        with _lock:
            table = _tables.get(key)
            if table is None:
                if len(_tables) > 256:
                    _tables.clear()
                table = _tables[key] = _Table(key)
    return table


@dataclass(frozen=True)
class ExactLayerIndentation:
    """Paraboloid on an elastic layer bonded to a rigid base, exact for any thickness (module notes).

    Parameters
    ----------
    radius : float
        Probe radius R [m], > 0.
    youngs_modulus : float
        Young's modulus E [Pa] of the layer, > 0.
    thickness : float
        Layer thickness L [m], > 0.
    poisson_ratio : float
        Poisson ratio in (-1, 0.5]; default 0.5.

    Notes
    -----
    Valid for indentations below the thickness and chi = sqrt(R delta) / L up
    to the table's end (about 4.5: a contact radius of 8 thicknesses); beyond
    either, ValueError naming the value.
    """

    radius: float
    youngs_modulus: float
    thickness: float
    poisson_ratio: float = 0.5
    name: ClassVar[str] = "exact_layer"

    def __post_init__(self):
        r = _checks.positive("radius", self.radius, "m")
        warn_if_implausible(type(self).__name__, "radius", r)
        object.__setattr__(self, "radius", r)
        E = _checks.positive("youngs_modulus", self.youngs_modulus, "Pa")
        warn_if_implausible(type(self).__name__, "youngs_modulus", E)
        object.__setattr__(self, "youngs_modulus", E)
        object.__setattr__(self, "poisson_ratio", _checks.poisson_ratio("poisson_ratio", self.poisson_ratio))
        h = _checks.positive("thickness", self.thickness, "m")
        warn_if_implausible(type(self).__name__, "thickness", h)
        object.__setattr__(self, "thickness", h)

    # -- shared ---------------------------------------------------------------------------
    @property
    def reduced_modulus(self) -> float:
        """E* = E / (1 - nu^2) [Pa]."""
        return self.youngs_modulus / (1.0 - self.poisson_ratio ** 2)

    @property
    def _table(self) -> _Table:
        return layer_correction_table(self.poisson_ratio)

    def min_indentation(self) -> float:
        return 0.0

    def max_indentation(self) -> float:
        """Deepest indentation [m] the law covers: below the thickness and the table's chi_max."""
        return min(self.thickness, (self._table.chi_max * self.thickness) ** 2 / self.radius)

    def _d(self, indentation):
        d = np.asarray(indentation, dtype=float) if not isinstance(indentation, (str, bytes)) else None
        if d is None or d.dtype.kind not in "fiu":
            raise TypeError(f"indentation must be a real number or array of real numbers [m], got "
                            f"{type(indentation).__name__} {_checks.shown(indentation)}")
        top = self.max_indentation()
        ok = (d >= 0.0) & (d < top)
        if not np.all(ok):
            bad = float(d[~ok].ravel()[0])
            raise ValueError(f"indentation must be finite, >= 0 m and < {top:.6g} m for exact_layer (layer "
                             f"thickness {self.thickness:g} m; chi = sqrt(R delta) / L up to "
                             f"{self._table.chi_max:.3g}, a contact radius of 8 thicknesses), got {bad!r}")
        return d

    def _chi(self, d):
        return np.sqrt(self.radius * d) / self.thickness

    def _hertz(self, d):
        return (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius) * d * np.sqrt(d)

    # -- the law ----------------------------------------------------------------------------
    def correction(self, indentation):
        """g = F / F_Hertz [-] at indentation [m] (Dimitriadis' ``1 + sum c_k chi^k``, exactly)."""
        return self._table.g(self._chi(self._d(indentation)))

    def force(self, indentation):
        """Force [N] at indentation [m]."""
        return self.force_unchecked(self._d(indentation))

    def force_unchecked(self, d):
        return self._hertz(d) * self._table.g(self._chi(d))

    def dforce_dindentation(self, indentation):
        """dF/d delta [N/m]."""
        return self.dforce_dindentation_unchecked(self._d(indentation))

    def dforce_dindentation_unchecked(self, d):
        # F = C d^(3/2) g(chi), d chi / d delta = chi / (2 delta)
        chi = self._chi(d)
        t = self._table
        c = (4.0 / 3.0) * self.reduced_modulus * math.sqrt(self.radius)
        return c * np.sqrt(d) * (1.5 * t.g(chi) + 0.5 * chi * t.dg(chi))

    def dforce_dmodulus(self, indentation):
        """dF/dE [N/Pa] at fixed nu and indentation (the force is proportional to E)."""
        return self.force(indentation) / self.youngs_modulus

    def dforce_dmodulus_unchecked(self, d):
        return self.force_unchecked(d) / self.youngs_modulus

    def contact_radius(self, indentation):
        """Contact radius a [m] at indentation [m] (Hertz's sqrt(R delta) for a thick layer)."""
        return self.contact_radius_unchecked(self._d(indentation))

    def contact_radius_unchecked(self, d):
        return np.sqrt(self.radius * d) * self._table.a_ratio(self._chi(d))

    def to_dict(self) -> dict:
        return {"law": self.name, **{f.name: getattr(self, f.name) for f in dataclasses.fields(self)}}


_laws.INDENTATION_LAWS.setdefault("exact_layer", ExactLayerIndentation)
