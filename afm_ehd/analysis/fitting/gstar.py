"""The ``"gstar"`` fit model: G*(D, f) tables against :func:`afm_ehd.linear_response`."""
from __future__ import annotations

import math
import warnings
import weakref

import numpy as np

from ...physics.constants import ROOM_TEMPERATURE, WATER_DENSITY, WATER_PERMITTIVITY
from ...physics.surface_forces import DoubleLayer, VanDerWaals
from ...physics.units import UnitWarning
from ...scene.bodies import Fluid, Sphere
from ...scene.scene import LUBRICATION_LIMIT
from ...scene.validity import ModelValidityWarning
from ...scene.walls import ElasticHalfSpace, ElasticLayer, RigidWall
from ...solvers.accuracy import controls as _controls
from ...solvers.errors import GapClosedError
from ...solvers.linear_response import GAP_GROUP_RATIO, linear_response_on
from ...solvers.linear_response_tangent import linear_response_tangent_on
from ...physics import _checks
from .cache import OperatorCache, serial_section, sizing_distance
from .data import GStarData
from .models import FitModel, register_model

__all__ = ["GStarModel", "WALL_KINDS", "wall_at"]

#: Wall kinds of the G* model and the elastic parameters each reads.
WALL_KINDS = {"rigid": (), "half_space": ("E", "nu"), "layer": ("E", "nu", "L")}
_WALL_CLASSES = {"rigid": RigidWall, "half_space": ElasticHalfSpace, "layer": ElasticLayer}


def wall_at(kind: str, values: dict):
    """The wall of ``kind`` (a key of :data:`WALL_KINDS`) at parameter ``values`` [SI]: E [Pa], nu, L [m]."""
    return _WALL_CLASSES[kind](*(values[name] for name in WALL_KINDS[kind]))
_FORCES = ("van_der_waals", "double_layer")
#: Grid of the G* model unless a tolerance is asked for: coarser than the solver's "fast"
#: grid, with a measured error <= 1.3e-4 of |G*| on four scenes (half-space, 1 um, 50 nm,
#: 30 nm incompressible layers; see benchmarks/bench_fitting.py) -- far below measurement
#: noise -- at a third of the cost.
FIT_RESOLUTION = {"order": 6, "core_panel": 0.75, "growth": 2.0}
#: Domain factor with FIT_RESOLUTION (the solver's smallest; its error is ~4e-5 there).
FIT_DOMAIN = 0.5


@register_model("gstar")
class GStarModel(FitModel):
    """G', G'' of a sphere oscillating near a wall, from :func:`afm_ehd.linear_response`.

    Parameters
    ----------
    radius : float
        Sphere radius R [m] (known; not a fit parameter).
    wall : {"half_space", "layer", "rigid"}
        Wall type; reads E [Pa], nu and, for a layer, L [m].
    surface_forces : sequence of {"van_der_waals", "double_layer"}
        DLVO laws: van der Waals reads A [J]; the double layer reads ``psi``
        [V] (or ``psi_probe`` and ``psi_wall`` with ``two_potentials``) and
        ``debye_length`` [m] (or ``concentration`` [mol/L] with
        ``screening="concentration"``).
    screening : {"debye_length", "concentration"}
    two_potentials : bool
        Separate probe and wall potentials instead of one ``psi``.
    temperature : float
        [K], for the double layer.
    relative_permittivity : float
        [-], for the double layer.
    density : float
        Liquid density [kg/m^3] (only for the validity check).
    tolerance : float, optional
        Relative error of the model's G', G'' (over |G*|) that the grids
        are sized for, as in :func:`afm_ehd.linear_response`. By default
        the fit grid :data:`FIT_RESOLUTION` is used: measured error <=
        1.3e-4 of |G*|, far below measurement noise, at a third of the cost
        of the solver's coarsest preset.
    resolution, domain : optional
        Expert overrides of the grid, as in :func:`afm_ehd.linear_response`.

    Notes
    -----
    Parameters read: ``viscosity`` [Pa s] always, the wall's and the laws'
    as above, and the nuisance ``offset`` [m] (true gap = recorded gap +
    offset). Grids and operators are cached across evaluations (see
    :mod:`afm_ehd.analysis.fitting.cache`): a change of E alone rescales the
    deflection operator, a change of surface-force parameters rebuilds
    nothing.
    """

    nuisance = ("offset",)

    def __init__(self, radius: float, wall: str = "half_space", surface_forces=(), *,
                 screening: str = "debye_length", two_potentials: bool = False, temperature: float = ROOM_TEMPERATURE,
                 relative_permittivity: float = WATER_PERMITTIVITY, density: float = WATER_DENSITY,
                 tolerance: float | None = None,
                 resolution=None, domain=None):
        self.radius = _checks.positive("radius", radius, "m")
        if wall not in WALL_KINDS:
            raise ValueError(f"wall must be one of {sorted(WALL_KINDS)}, got {wall!r}")
        self.wall = wall
        if isinstance(surface_forces, str):
            surface_forces = (surface_forces,)
        forces = tuple(surface_forces)
        bad = [f for f in forces if f not in _FORCES]
        if bad or len(set(forces)) != len(forces):
            raise ValueError(f"surface_forces must be distinct names from {list(_FORCES)}, got {forces!r}")
        self.surface_forces = forces
        if screening not in ("debye_length", "concentration"):
            raise ValueError(f"screening must be 'debye_length' or 'concentration', got {screening!r}")
        self.screening = screening
        self.two_potentials = bool(two_potentials)
        self.temperature = _checks.positive("temperature", temperature, "K")
        self.relative_permittivity = _checks.positive("relative_permittivity", relative_permittivity)
        self.density = _checks.positive("density", density, "kg/m^3")
        if tolerance is None and resolution is None and domain is None:
            resolution, domain = FIT_RESOLUTION, FIT_DOMAIN
        ctrl = _controls("default", tolerance, resolution=resolution, domain=domain)
        self.tolerance = ctrl.tolerance
        self.resolution, self.domain = ctrl.resolution, ctrl.domain
        self.cache = OperatorCache(ctrl.resolution, ctrl.domain)
        self._plans = weakref.WeakKeyDictionary()
        self._plan_serial = 0
        # (key, {slot: [GapSystem]}) of the last prediction without surface forces: the factorised per-gap systems
        # the Jacobian at the same parameter vector and data reuses (see _kept_systems); one entry, per model
        self._kept = None
        self.evaluations = 0

    def __repr__(self):
        return (f"GStarModel(radius={self.radius!r}, wall={self.wall!r}, surface_forces={self.surface_forces!r}, "
                f"tolerance={self.tolerance!r})")

    # -- parameters ------------------------------------------------------------------
    def parameter_names(self) -> tuple:
        names = ["viscosity", *WALL_KINDS[self.wall]]
        if "van_der_waals" in self.surface_forces:
            names.append("A")
        if "double_layer" in self.surface_forces:
            names += ["psi_probe", "psi_wall"] if self.two_potentials else ["psi"]
            names.append(self.screening)
        return (*names, *self.nuisance)

    def scene(self, values: dict):
        """(probe, fluid, wall, surface forces) at parameter ``values`` [SI]."""
        probe = Sphere(self.radius)
        fluid = Fluid(values["viscosity"], self.density)
        wall = wall_at(self.wall, values)
        forces = []
        if "van_der_waals" in self.surface_forces:
            forces.append(VanDerWaals(values["A"]))
        if "double_layer" in self.surface_forces:
            pot = (values["psi_probe"], values["psi_wall"]) if self.two_potentials else values["psi"]
            forces.append(DoubleLayer(pot, **{self.screening: values[self.screening]},
                                      temperature=self.temperature,
                                      relative_permittivity=self.relative_permittivity))
        return probe, fluid, wall, tuple(forces)

    def _trial_scene(self, values: dict):
        """:meth:`scene` at the minimiser's (or the guess's) trial values, without their unit checks."""
        with warnings.catch_warnings():
            # the unit checks are for the user's values, not the minimiser's (as in the other models): a trial
            # E of 50 Pa warned, and under simplefilter("error", AfmEhdWarning) the starting-value guess took the
            # warning for a failed prediction and stopped
            warnings.simplefilter("ignore", UnitWarning)
            return self.scene(values)

    # -- data ------------------------------------------------------------------------
    def check_data(self, data):
        if not isinstance(data, GStarData):
            raise TypeError(f"the 'gstar' model fits GStarData (see GStarData.from_frame), got {type(data).__name__}")
        if float(data.gap.max()) / self.radius > LUBRICATION_LIMIT:
            warnings.warn(ModelValidityWarning(
                f"largest recorded gap / radius = {float(data.gap.max()) / self.radius:.3g} > {LUBRICATION_LIMIT}: "
                "the lubrication (small-gap) approximation is doubtful"), stacklevel=4)
        return data

    def _plan(self, data):
        """Gap groups (each with its own grid) and the row order of the solver's output, per data set."""
        plan = self._plans.get(data)
        if plan is not None:
            return plan
        order = np.argsort(-data.gap, kind="stable")
        groups, start = [], 0
        g = data.gap[order]
        for i in range(1, g.size + 1):
            if i == g.size or g[start] / g[i] > GAP_GROUP_RATIO:
                groups.append(order[start:i])
                start = i
        calls = []
        for rows in groups:
            ug, ig = np.unique(data.gap[rows], return_inverse=True)
            uf, jf = np.unique(data.frequency[rows], return_inverse=True)
            if ug.size * uf.size <= 1.5 * rows.size:
                calls.append((rows, ug, uf, ig * uf.size + jf))
            else:
                for j, f in enumerate(uf):
                    sub = rows[jf == j]
                    ugs, igs = np.unique(data.gap[sub], return_inverse=True)
                    calls.append((sub, ugs, np.array([f]), igs))
        self._plan_serial += 1  # not len(self._plans): entries of collected data sets vanish
        plan = (self._plan_serial, calls)
        self._plans[data] = plan
        return plan

    # -- evaluation ------------------------------------------------------------------
    def predict(self, values: dict, data: GStarData) -> tuple[np.ndarray, np.ndarray]:
        """Model G', G'' [N/m] at the rows of ``data`` for parameter ``values`` [SI].

        Raises
        ------
        GapClosedError
            If ``gap + offset`` is <= 0 somewhere.
        SnapInError
            Where no stable static state exists (surface forces).
        """
        plan_id, calls = self._plan(data)
        probe, fluid, wall, forces = self._trial_scene(values)
        offset = float(values.get("offset", 0.0))
        if float(data.gap.min()) + offset <= 0.0:
            raise GapClosedError(f"offset = {offset:.4g} m closes the gap (smallest recorded gap "
                                 f"{float(data.gap.min()):.4g} m)", gap=float(data.gap.min()) + offset)
        d_c = sizing_distance(self.radius, fluid.viscosity, wall, float(data.frequency.max()))
        gs, gl = np.empty(data.size), np.empty(data.size)
        kept = None if forces else {}
        self._kept = None
        with self._blas():
            self._solve(calls, plan_id, probe, fluid, wall, forces, offset, d_c, gs, gl, kept)
        if kept is not None:
            self._kept = (_point_key(plan_id, self.parameter_names(), values), kept)
        self.evaluations += 1
        return gs, gl

    def _kept_systems(self, plan_id, values):
        """``{slot: [GapSystem]}`` the last prediction kept if it was at ``values`` on plan ``plan_id``, else None."""
        if self._kept is not None and self._kept[0] == _point_key(plan_id, self.parameter_names(), values):
            return self._kept[1]
        return None

    def _blas(self):
        # fit() enters it once for the whole fit (then this is a no-op); a lone predict() enters it here
        return serial_section()

    def _solve(self, calls, plan_id, probe, fluid, wall, forces, offset, d_c, gs, gl, kept=None):
        for slot, (rows, gaps, freqs, index) in enumerate(calls):
            g = gaps + offset
            disc = self.cache.discretisation(self.radius, fluid.viscosity, wall, float(g.min()),
                                             max(float(g.max()), d_c), slot=(plan_id, slot))
            keep = None
            if kept is not None:
                keep = []
                kept[slot] = (disc.grid, keep)
            storage, loss = linear_response_on(disc, probe, fluid, wall, g, freqs, forces, frame=False, keep=keep)
            gs[rows] = storage[index]
            gl[rows] = loss[index]

    def jacobian(self, values: dict, data: GStarData, names) -> np.ndarray | None:
        """Exact ``d(weighted residual) / d theta`` [1 / parameter unit], shape ``(2 n_rows, len(names))``.

        The tangent of the discrete model (:mod:`afm_ehd.solvers.linear_response_tangent`)
        on the grids :meth:`predict` uses at ``values``: the viscosity and the
        offset through the Reynolds matrices and the closed-form edge terms,
        E, nu and L through the derivative of the deflection operator (exact
        for E and a half-space's nu; a fourth-order difference of operators on
        the fixed grid for a layer's nu and L, ~1e-10: see
        :meth:`OperatorCache.deflection_derivatives`). Rows as :meth:`residual`.
        After a :meth:`predict` at the same parameter values and data (as
        Levenberg-Marquardt asks: the Jacobian at the point it has just
        accepted) the tangent reuses the LU factors that prediction kept
        (``linear_response_on(..., keep=)``): triangular solves only, the
        same derivatives.

        Returns None where it has no exact derivative -- with surface forces
        (their static deformation is not differentiated) or for a parameter
        it does not read -- and :func:`~afm_ehd.analysis.fitting.fit` then
        uses finite differences.
        """
        names = tuple(names)
        if self.surface_forces or any(n not in self.parameter_names() for n in names):
            return None
        plan_id, calls = self._plan(data)
        probe, fluid, wall, _ = self._trial_scene(values)
        offset = float(values.get("offset", 0.0))
        if float(data.gap.min()) + offset <= 0.0:
            raise GapClosedError(f"offset = {offset:.4g} m closes the gap (smallest recorded gap "
                                 f"{float(data.gap.min()):.4g} m)", gap=float(data.gap.min()) + offset)
        d_c = sizing_distance(self.radius, fluid.viscosity, wall, float(data.frequency.max()))
        wall_names = [n for n in names if n in WALL_KINDS[self.wall]]
        n = data.size
        J = np.zeros((2 * n, len(names)))
        # a prediction at this point kept its factorised systems: the tangent then needs only triangular solves
        kept = self._kept_systems(plan_id, values)
        with self._blas():
            for slot, (rows, gaps, freqs, index) in enumerate(calls):
                g = gaps + offset
                args = (self.radius, fluid.viscosity, wall, float(g.min()), max(float(g.max()), d_c))
                disc = self.cache.discretisation(*args, slot=(plan_id, slot))
                ops = self.cache.deflection_derivatives(*args, slot=(plan_id, slot), names=wall_names)
                systems = None
                if kept is not None and slot in kept and kept[slot][0] is disc.grid:
                    systems = kept[slot][1]
                _, _, der = linear_response_tangent_on(disc, probe, fluid, g, freqs, ops,
                                                       viscosity="viscosity" in names, offset="offset" in names,
                                                       systems=systems)
                for j, name in enumerate(names):
                    J[rows, j] = der[name][0][index]
                    J[n + rows, j] = der[name][1][index]
        J[:n] /= data.G_storage_se[:, None]
        J[n:] /= data.G_loss_se[:, None]
        return J

    def residual(self, values: dict, data: GStarData) -> np.ndarray:
        gs, gl = self.predict(values, data)
        return np.concatenate([(gs - data.G_storage) / data.G_storage_se, (gl - data.G_loss) / data.G_loss_se])

    # -- starting values -------------------------------------------------------------
    def guess(self, data: GStarData, known: dict) -> dict:
        """Starting values from the data for the parameters not in ``known``.

        * ``viscosity`` from the rigid-wall limit ``G'' = 6 pi mu R^2 omega / D``
          at the rows where ``G' < 0.1 G''`` (weak elastic coupling);
        * ``offset`` 0;
        * ``E`` from the G' = G'' crossover D_c: the model's D_c at a trial
          modulus is found on a gap scan (the inverse of
          :func:`afm_ehd.characteristic_distance`) and the modulus rescaled
          by ``(D_c,model / D_c,data)^(3/2)`` (exact for a half-space), twice;
          without a crossover from the weak-coupling rows, where ``G'`` is
          proportional to 1/E;
        * ``nu`` 0.45, ``A`` 1e-20 J, potentials 0.05 V, ``debye_length``
          10 nm, ``concentration`` 1 mM.
        """
        out = {}
        ratio = data.G_storage / data.G_loss
        omega = 2.0 * math.pi * data.frequency
        weak = ratio < 0.1
        if "viscosity" not in known:
            if not np.any(weak):
                raise ValueError("the viscosity cannot be guessed from these data: no row has weak elastic coupling "
                                 "(G' < 0.1 G''), where G'' = 6 pi mu R^2 omega / D; pass values={'viscosity': ...} "
                                 "[Pa s]")
            out["viscosity"] = float(np.median(data.G_loss[weak] * data.gap[weak]
                                               / (6.0 * math.pi * self.radius**2 * omega[weak])))
        defaults = {"offset": 0.0, "nu": 0.45, "A": 1e-20, "psi": 0.05, "psi_probe": 0.05, "psi_wall": 0.05,
                    "debye_length": 1e-8, "concentration": 1e-3}
        for name in self.parameter_names():
            if name not in known and name in defaults:
                out[name] = defaults[name]
        if "E" in self.parameter_names() and "E" not in known:
            trial = {**known, **out}
            if self.wall == "layer" and "L" not in trial:
                raise ValueError("the coating thickness L needs a starting value (it cannot be guessed from G*)")
            out["E"] = self._guess_modulus(data, trial, ratio)
        return out

    def _guess_modulus(self, data, trial, ratio):
        E = 1e6
        f_dc, d_meas = _crossover(data, ratio)
        if d_meas is not None:
            # one scan table for all iterations, so its grids are reused
            scan = np.geomspace(d_meas / 30.0, d_meas * 30.0, 25)
            probe = GStarData(scan, np.full(scan.size, f_dc), np.ones(scan.size), np.ones(scan.size),
                              np.ones(scan.size), np.ones(scan.size))
        for _ in range(3):
            values = {**trial, "E": E, "offset": 0.0}
            if d_meas is not None:
                try:
                    gs, gl = self.predict(values, probe)
                except Exception:  # noqa: BLE001 -- a trial modulus off in the weeds: keep the last one
                    break
                d_model = _crossing(scan, gs / gl)
                if d_model is None:
                    E *= 10.0 if np.all(gs > gl) else 0.1
                    continue
                E *= (d_model / d_meas) ** 1.5
            else:
                weak = (ratio > 0) & (ratio < 0.5)
                if not np.any(weak):
                    break
                try:
                    gs, _ = self.predict(values, data)
                except Exception:  # noqa: BLE001
                    break
                E *= float(np.median(gs[weak] / data.G_storage[weak]))
            E = min(max(E, 1e1), 1e12)
        return float(E)

    # -- plotting --------------------------------------------------------------------
    def plot(self, axes, data, values, label=""):
        """G', G'' against gap (data with error bars, model lines) and normalised residuals."""
        top, bottom = axes
        gs, gl = self.predict(values, data)
        colours = iter(["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"] * 100)
        for f, m in data.frequency_groups():
            c = next(colours)
            o = np.argsort(data.gap[m])
            d = data.gap[m][o]
            top.errorbar(d, data.G_storage[m][o], data.G_storage_se[m][o], fmt="o", ms=3, color=c,
                         label=f"G' {f:.3g} Hz")
            top.errorbar(d, data.G_loss[m][o], data.G_loss_se[m][o], fmt="s", ms=3, mfc="none", color=c,
                         label=f"G'' {f:.3g} Hz")
            top.plot(d, gs[m][o], "-", color=c, lw=1)
            top.plot(d, gl[m][o], "--", color=c, lw=1)
            bottom.plot(d, ((gs - data.G_storage) / data.G_storage_se)[m][o], "o", ms=3, color=c)
            bottom.plot(d, ((gl - data.G_loss) / data.G_loss_se)[m][o], "s", ms=3, mfc="none", color=c)
        top.set_xscale("log")
        bottom.set_xscale("log")
        if np.all(data.G_storage > 0) and np.all(gs > 0):
            top.set_yscale("log")
        top.set_ylabel("G', G'' [N/m]  (model: lines)")
        top.set_title(label or "G* table")
        top.legend(fontsize=6, ncol=2)
        from matplotlib.ticker import NullFormatter
        bottom.xaxis.set_minor_formatter(NullFormatter())  # minor labels of a one-decade axis overlap
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xlabel("recorded gap D [m]")
        bottom.set_ylabel("(model - data) / error")


def _point_key(plan_id, names, values):
    """What identifies a prediction: the data set's plan and the value of every parameter the model reads (exact)."""
    return plan_id, tuple((n, values.get(n)) for n in names)


def _crossing(gaps, ratio):
    """Largest gap [m] where ``ratio`` = G'/G'' crosses 1 (log-interpolated), or None."""
    o = np.argsort(gaps)
    g, r = gaps[o], ratio[o]
    ok = r > 0
    g, r = g[ok], r[ok]
    if g.size < 2:
        return None
    x = np.log(r)
    change = np.nonzero(np.sign(x[:-1]) != np.sign(x[1:]))[0]
    if change.size == 0:
        return None
    j = change[-1]
    lg = np.log(g)
    return float(np.exp(lg[j] + (lg[j + 1] - lg[j]) * x[j] / (x[j] - x[j + 1])))


def _crossover(data, ratio):
    """(frequency [Hz], measured D_c [m]) of the first frequency whose rows cross G' = G'', or (None, None)."""
    for f, m in data.frequency_groups():
        d = _crossing(data.gap[m], ratio[m])
        if d is not None:
            return float(f), d
    return None, None
