"""The ``"force_curve"`` fit model: approach/retract curves against :func:`afm_ehd.simulate` on the measured trajectory.

Each evaluation runs the time-domain model on the recorded samples
(:class:`~afm_ehd.MeasuredMotion`: base heights with a cantilever, apex
heights without), so model and data line up sample by sample, and compares
the cantilever deflection (or the force) with the measurement.

What is reused between evaluations (the model runs tens of times per fit):
the grid and the wall operator come from an
:class:`~afm_ehd.analysis.fitting.OperatorCache`, handed to the solver
through its discretisation memo (:func:`afm_ehd.solvers._setup.reuse_discretisations`):
a change of E only rescales the cached operator (exactly 1/E at fixed nu
and L), a change of the surface-force parameters, the spring constant or
the viscosity rebuilds no operator (a new viscosity builds the Reynolds
matrices only), and a new offset keeps the grid while the gaps stay inside
the range it was designed for.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ...physics import _checks
from ...physics.constants import ROOM_TEMPERATURE, WATER_DENSITY, WATER_PERMITTIVITY
from ...scene.bodies import Fluid, Sphere
from ...scene.cantilever import Cantilever
from ...scene.measured import MeasuredMotion
from ...scene.scene import Scene
from ...scene.walls import ElasticHalfSpace, ElasticLayer, RigidWall
from ...solvers._setup import WallOperatorCache, reuse_discretisations
from ...solvers.accuracy import controls as _controls
from ...solvers.sensitivity import LawParameter, simulate_sensitivities
from ...solvers.time_domain import simulate
from .cache import OperatorCache, serial_section
from .curvedata import CurveData
from .gstar import WALL_KINDS, wall_at
from .laws import SurfaceTerms
from .models import FitModel, register_model

__all__ = ["ForceCurveModel", "CURVE_MIN_GAP_MARGIN", "CURVE_REACH_MARGIN"]

#: Grid design margins of the force-curve cache: narrower than the G* model's, because a
#: time step's cost grows with the node count while offsets move the gaps by little.
CURVE_MIN_GAP_MARGIN = 0.8
CURVE_REACH_MARGIN = 1.5
#: Relative step of the (forward) pointwise difference of the surface-force laws in the model's Jacobian
#: (truncation ~1e-6 of a derivative, round-off ~1e-10).
LAW_STEP = 1e-6
#: Runs of :meth:`ForceCurveModel.predict` after a Jacobian that carry the sensitivities: Levenberg-Marquardt
#: asks for the Jacobian at the trial point it accepts, the first or (after a rejected one) a later one;
#: beyond these a prediction is taken to be outside the minimiser (a profile, the analysis) and runs without.
TRIAL_PREDICTIONS = 2


class _CacheMemo:
    """The solver's discretisation memo, answered from an OperatorCache.

    ``discretise(probe, fluid, wall, min_gap, max_gap, resolution, domain, ...)``
    looks its arguments up here; requests on the cache's own resolution and
    domain are served by :meth:`OperatorCache.discretisation` (a grid
    resolving at least ``min_gap`` and reaching at least ``max_gap``, so the
    solver's accuracy is kept), anything else is built and memoised as usual.
    """

    def __init__(self, cache, resolution, domain):
        self.cache, self.resolution, self.domain = cache, resolution, domain
        self._other = {}
        self.last = None  # the arguments of the last request the cache served (for operator derivatives)

    def _parse(self, key):
        # the solver's key: (probe, fluid, wall, min_gap, max_gap, resolution, domain, refine[, slip lengths]);
        # the cache serves the plain case only: paraboloid, no short-range grid refinement, no slip
        try:
            probe, fluid, wall, min_gap, max_gap, resolution, domain, refine = key
        except (TypeError, ValueError):
            return None
        if resolution != self.resolution or domain != self.domain or refine is not None:
            return None
        if not getattr(probe, "is_paraboloid", False):
            return None
        if not isinstance(wall, (RigidWall, ElasticHalfSpace, ElasticLayer)):
            return None
        return probe, fluid, wall, float(min_gap), float(max_gap)

    def __contains__(self, key):
        return self._parse(key) is not None or key in self._other

    def __getitem__(self, key):
        parsed = self._parse(key)
        if parsed is None:
            return self._other[key]
        probe, fluid, wall, min_gap, max_gap = parsed
        self.last = (probe.radius, fluid.viscosity, wall, min_gap, max_gap)
        return self.cache.discretisation(*self.last)

    def operator_derivative(self, name):
        """``dK/d name`` on the grid of the last request (the run being set up), from the cache."""
        def get(disc):
            if self.last is None:
                raise ValueError(f"no cached discretisation to differentiate in {name!r}")
            ops = self.cache.deflection_derivatives(*self.last, names=(name,))
            if ops[name].shape != disc.K.shape:
                raise ValueError(f"the run's grid is not the cache's: no derivative in {name!r}")
            return ops[name]
        return get

    def __setitem__(self, key, value):
        self._other[key] = value


@register_model("force_curve")
class ForceCurveModel(FitModel):
    """Approach/retract force curves from :func:`afm_ehd.simulate` on the measured trajectory.

    Parameters
    ----------
    radius : float
        Sphere radius R [m] (known).
    wall : {"half_space", "layer", "rigid"}
        Wall type; reads E [Pa], nu and, for a layer, L [m].
    surface_forces : sequence of str
        Registered surface-force law names (see :mod:`afm_ehd.analysis.fitting.laws`).
    cantilever : bool
        The curves are recorded on a cantilever (data: base height and
        deflection; parameter ``spring_constant`` [N/m]); False: prescribed
        apex height and measured force (SFA-like).
    screening, two_potentials, temperature, relative_permittivity, law_options
        Surface-force settings, as for :class:`~afm_ehd.analysis.fitting.laws.SurfaceTerms`.
    density : float
        Liquid density [kg/m^3] (validity checks only).
    preset : {"fast", "default", "accurate"}
        Solver tolerance preset (default: 1e-3 on force and deflection).
    tolerance : float, optional
        Overrides ``preset``, as in :func:`afm_ehd.simulate`.

    Notes
    -----
    Parameters read: ``viscosity`` [Pa s], the wall's, the laws', with a
    cantilever ``spring_constant`` [N/m] (bounded by ``guess_parameters``
    to three calibration errors about the nominal value), and the nuisance
    ``offset`` [m] (true height = recorded height + offset; with a
    cantilever it is the cantilever's rest offset). Residuals are
    ``(model - signal) / error`` at every sample.

    A trial parameter set at which the model leaves its range raises the
    solver's :class:`~afm_ehd.OutsideModelError` (``SnapInError`` with
    jump-to-contact, ``GapClosedError``, ``ConvergenceError``) or a
    ``ValueError`` for an impossible scene (an offset that puts the apex
    below the wall); :func:`~afm_ehd.analysis.fitting.fit` turns these into
    :class:`~afm_ehd.analysis.fitting.FitModelError` or a documented
    penalty residual (``on_model_error``). No NaN leaves the model.
    """

    nuisance = ("offset",)

    def __init__(self, radius: float, wall: str = "half_space", surface_forces=(), *, cantilever: bool = True,
                 screening: str = "debye_length", two_potentials: bool = False, temperature: float = ROOM_TEMPERATURE,
                 relative_permittivity: float = WATER_PERMITTIVITY, law_options=None, density: float = WATER_DENSITY,
                 preset: str = "default", tolerance: float | None = None):
        self.radius = _checks.positive("radius", radius, "m")
        if wall not in WALL_KINDS:
            raise ValueError(f"wall must be one of {sorted(WALL_KINDS)}, got {wall!r}")
        self.wall = wall
        self.terms = SurfaceTerms(surface_forces, screening=screening, two_potentials=two_potentials,
                                  temperature=temperature, relative_permittivity=relative_permittivity,
                                  law_options=law_options)
        if not isinstance(cantilever, bool):
            raise TypeError(f"cantilever must be True or False, got {cantilever!r}")
        self.cantilever = cantilever
        self.density = _checks.positive("density", density, "kg/m^3")
        ctrl = _controls(preset, tolerance)
        self.preset, self.tolerance, self._tolerance = preset, ctrl.tolerance, tolerance
        self.cache = OperatorCache(ctrl.resolution, ctrl.domain, min_gap_margin=CURVE_MIN_GAP_MARGIN,
                                   reach_margin=CURVE_REACH_MARGIN)
        self._memo = _CacheMemo(self.cache, ctrl.resolution, ctrl.domain)
        self._operators = WallOperatorCache()  # what the cache does not serve (refined grids, slip, profiles): E rescales
        self.evaluations = 0
        self.model_seconds = 0.0
        # set by jacobian(): the next TRIAL_PREDICTIONS runs of predict() integrate the sensitivities with the
        # state and keep them, which the minimiser's Jacobian call at the same point takes (see jacobian)
        self._tangent_names = None
        self._trials_left = 0
        self._last_jacobian = None  # ((key, names), data, J) of the last run with sensitivities
        self._last_output = None  # (key, data, prediction) of the last run

    def __repr__(self):
        return (f"ForceCurveModel(radius={self.radius!r}, wall={self.wall!r}, surface_forces={self.terms.names!r}, "
                f"cantilever={self.cantilever!r}, tolerance={self.tolerance!r})")

    @property
    def surface_forces(self):
        return self.terms.names

    @property
    def sign_symmetric(self) -> tuple:
        """As the surface-force laws say (:attr:`SurfaceTerms.sign_symmetric`): none with an asymmetric electrolyte."""
        return self.terms.sign_symmetric

    def parameter_names(self) -> tuple:
        names = ["viscosity", *WALL_KINDS[self.wall], *self.terms.parameter_names()]
        if self.cantilever:
            names.append("spring_constant")
        return (*names, *self.nuisance)

    # -- data ------------------------------------------------------------------------
    def check_data(self, data):
        if not isinstance(data, CurveData):
            raise TypeError(f"the 'force_curve' model fits CurveData (see CurveData.from_force_curve), got "
                            f"{type(data).__name__}")
        if data.has_cantilever != self.cantilever:
            raise ValueError(f"curve {data.name!r} {'has' if data.has_cantilever else 'has no'} cantilever "
                             f"(spring_constant = {data.spring_constant!r}) but the model was built with "
                             f"cantilever={self.cantilever}")
        return data

    def bounds(self, data) -> dict:
        if not self.cantilever:
            return {}
        k, s = data.spring_constant, data.spring_constant_rel_se
        return {"spring_constant": (k * (1.0 - 3.0 * s), k * (1.0 + 3.0 * s))}

    def scene(self, values: dict, time, height):
        """The Scene of one run at parameter ``values`` [SI] on samples (time [s], recorded height [m])."""
        probe = Sphere(self.radius)
        fluid = Fluid(values["viscosity"], self.density)
        wall = wall_at(self.wall, values)
        forces = self.terms.build(values)
        offset = float(values.get("offset", 0.0))
        if self.cantilever:
            return Scene(probe, fluid, wall, MeasuredMotion(time, height), forces,
                         cantilever=Cantilever(values["spring_constant"], offset))
        return Scene(probe, fluid, wall, MeasuredMotion(time, np.asarray(height) + offset), forces)

    # -- evaluation ------------------------------------------------------------------
    def predict(self, values: dict, data: CurveData) -> np.ndarray:
        """Model signal at the samples of ``data`` (inside its pieces; elsewhere 0): deflection [m] or force [N].

        Raises
        ------
        OutsideModelError
            SnapInError, GapClosedError or ConvergenceError of the solver.
        ValueError
            For a scene the parameters make impossible (apex below the wall).
        """
        key = self._key(values)
        last = self._last_output
        if last is not None and last[0] == key and last[1] is data:
            return last[2].copy()  # the minimiser asks again for the point whose Jacobian it just took
        names = self._tangent_names
        if names is not None and self._trials_left > 0:
            self._trials_left -= 1
            out, J = self._run(values, data, names)
            self._last_jacobian = ((key, names), data, J)
        else:
            out, _ = self._run(values, data, None)
        self._last_output = (key, data, out)
        return out.copy()

    def _run(self, values, data, names):
        """(prediction, d prediction / d theta or None) at ``values`` (``names``: the parameters to differentiate)."""
        import time as _time

        t0 = _time.perf_counter()
        out = np.zeros(data.size)
        J = None if names is None else np.zeros((data.size, len(names)))
        with warnings.catch_warnings():
            # trial parameter sets repeat the scene's plausibility and validity notes at every evaluation
            warnings.simplefilter("ignore")
            with serial_section(), reuse_discretisations(self._memo, self._operators):
                for a, b in data.pieces:
                    sc = self.scene(values, data.time[a:b], data.height[a:b])
                    if names is None:
                        res = simulate(sc, preset=self.preset, tolerance=self._tolerance)
                    else:
                        specs, ops = self._tangent_specs(values, names)
                        res, sens = simulate_sensitivities(sc, specs, operator_derivatives=ops, preset=self.preset,
                                                           tolerance=self._tolerance)
                        d = sens.cantilever_deflection if self.cantilever else sens.force
                        for j, n in enumerate(names):
                            J[a:b, j] = d[n]
                    out[a:b] = res.cantilever_deflection if self.cantilever else res.force
        self.evaluations += 1
        self.model_seconds += _time.perf_counter() - t0
        return out, J

    @staticmethod
    def _key(values):
        return tuple(sorted((k, float(v)) for k, v in values.items()))

    def _tangent_specs(self, values, names):
        """The solver's parameter specs (:func:`~afm_ehd.solvers.sensitivity.simulate_sensitivities`) for ``names``."""
        specs, ops = {}, {}
        probe = self.terms.defaults()
        for n in names:
            if n in self.terms.parameter_names():
                v = float(values[n])
                h = LAW_STEP * (abs(v) if v != 0.0 else abs(float(probe.get(n, 1.0))))
                # one-sided (the run's own laws as the minus side: one law evaluation per step, not two)
                specs[n] = LawParameter(self.terms.build({**values, n: v + h}), self.terms.build(values), 0.5 * h)
            else:
                specs[n] = None
                if self.wall == "layer" and n in ("nu", "L"):
                    ops[n] = self._memo.operator_derivative(n)
        return specs, ops

    def jacobian(self, values: dict, data: CurveData, names) -> np.ndarray:
        """``d(weighted residual) / d theta`` [1 / parameter unit], shape ``(n_used, len(names))``.

        The forward sensitivities of the run (:mod:`afm_ehd.solvers.sensitivity`), integrated with the
        state on the run's own steps: the derivative of the discrete model :meth:`predict` evaluates, not a
        difference of runs. E, nu (a half-space's), the viscosity, the offset and the spring constant in
        closed form; a layer's nu and L through the cached operator derivatives
        (:meth:`OperatorCache.deflection_derivatives`, ~1e-10); surface-force parameters through the laws
        differenced pointwise (forward) at a relative step :data:`LAW_STEP`; the initial (quasi-steady) state
        with its rate (see the solver's notes).

        A run with sensitivities costs more than one without (bench_sensitivity.py): once this was called, the next
        :data:`TRIAL_PREDICTIONS` runs of :meth:`predict` integrate the sensitivities of these ``names`` with
        the state and keep the last, so the minimiser's Jacobian at a point it has just evaluated costs no run;
        later predictions (a profile, the identifiability analysis) run without them until the next call.
        """
        names = tuple(names)
        if any(n not in self.parameter_names() for n in names):
            return None
        self._tangent_names = names
        self._trials_left = TRIAL_PREDICTIONS
        key = (self._key(values), names)
        last = self._last_jacobian
        if last is not None and last[0] == key and last[1] is data:
            J = last[2]
        else:
            out, J = self._run(values, data, names)
            self._last_jacobian = (key, data, J)
            self._last_output = (key[0], data, out)
        idx = data.used
        return J[idx] / data.error[idx][:, None]

    def residual(self, values: dict, data: CurveData) -> np.ndarray:
        idx = data.used
        return (self.predict(values, data)[idx] - data.signal[idx]) / data.error[idx]

    # -- starting values -------------------------------------------------------------
    def guess(self, data: CurveData, known: dict) -> dict:
        """Starting values from the data for the parameters not in ``known``.

        * ``viscosity`` from the far part of the curve (heights above three
          times the smallest), where the force is the rigid-wall drag
          ``-6 pi mu R^2 Z' / Z``: least squares of the signal on it;
        * ``spring_constant`` the nominal value, ``offset`` 0;
        * ``E`` 1 MPa, ``nu`` 0.45 (nominal: a force curve gives no closed-form
          estimate; pass a better start when known); surface-force
          parameters as :meth:`SurfaceTerms.defaults`.
        """
        out = {}
        if "viscosity" not in known:
            h, t = data.height, data.time
            v = np.gradient(h, t)
            far = h > 3.0 * h.min()
            g = -6.0 * math.pi * self.radius**2 * v / h
            if self.cantilever:
                g = g / data.spring_constant
            g, y = g[far], data.signal[far]
            mu = float(g @ y / (g @ g)) if np.any(far) and g @ g > 0 else -1.0
            if not mu > 0:
                raise ValueError("the viscosity cannot be guessed from this curve (no drag seen where the curve is "
                                 "far from the wall); pass values={'viscosity': ...} [Pa s]")
            out["viscosity"] = mu
        defaults = {"offset": 0.0, "E": 1e6, "nu": 0.45, **self.terms.defaults()}
        if self.cantilever:
            defaults["spring_constant"] = data.spring_constant
        for name in self.parameter_names():
            if name not in known and name in defaults:
                out[name] = defaults[name]
        if self.wall == "layer" and "L" not in known:
            raise ValueError("the coating thickness L needs a starting value (it cannot be guessed from a force curve)")
        return out

    # -- plotting --------------------------------------------------------------------
    def plot(self, axes, data, values, label=""):
        """Signal against recorded height, approach and retract (data dots, model lines), and residuals."""
        top, bottom = axes
        model = self.predict(values, data)
        unit = "deflection [m]" if self.cantilever else "force [N]"
        seg = data.segment if data.segment is not None else np.zeros(data.size, dtype=int)
        names = {0: "approach", 1: "dwell", 2: "retract"}
        labelled = set()
        for a, b in data.pieces:
            for code in np.unique(seg[a:b]):
                m = np.arange(a, b)[seg[a:b] == code]
                c = f"C{int(code)}"
                lab = None if code in labelled else names.get(int(code), str(code))
                labelled.add(code)
                top.plot(data.height[m], data.signal[m], ".", ms=2, color=c, alpha=0.5, label=lab)
                top.plot(data.height[m], model[m], "-", color=c, lw=1.0)
                bottom.plot(data.height[m], (model[m] - data.signal[m]) / data.error[m], ".", ms=2, color=c)
        top.set_xscale("log")
        bottom.set_xscale("log")
        top.axhline(0.0, color="k", lw=0.5)
        top.set_ylabel(f"{unit}  (model: lines)")
        top.set_title(label or data.name)
        top.legend(fontsize=7)
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_xlabel("recorded height [m]" + (" (base above contact)" if self.cantilever else ""))
        bottom.set_ylabel("(model - data) / error")
