"""The outcome of a time-domain run: :class:`Result` and its :class:`SolverStats`.

A :class:`Result` holds the time series a solver produces for one
:class:`~afm_ehd.scene.Scene` -- apex height, axis gap and deflection, total
force and its components, axis pressures by component, the coupling regime
used at each step -- plus optional radial profiles at selected times. All
arrays are read-only float64 copies; SI units throughout (s, m, N, Pa).

This package knows nothing of files: :mod:`afm_ehd.io` writes and reads
them (``afm_ehd.write_result(result, path)``, ``afm_ehd.read_result(path)``,
and :class:`afm_ehd.io.ResultWriter` for long runs written as they go).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import numpy as np

from ..scene import Scene
from ..physics import _checks

__all__ = ["Result", "SolverStats", "REGIMES", "PROFILE_KEYS", "UNITS", "CANTILEVER_SERIES"]

#: Coupling regimes a run (or a single step) may use.
REGIMES = ("rigid", "one-way", "two-way")
#: Keys of :attr:`Result.profiles`, in storage order.
PROFILE_KEYS = ("time", "r", "pressure", "deflection", "gap")
#: Units of the time series (components take the unit of their kind).
UNITS = {"time": "s", "apex_height": "m", "gap": "m", "deflection": "m", "force": "N", "pressure": "Pa",
         "regime": ""}
PROFILE_UNITS = {"time": "s", "r": "m", "pressure": "Pa", "deflection": "m", "gap": "m"}
#: The scalar time series of a result, in column order.
SERIES = ("time", "apex_height", "gap", "deflection", "force")
#: The extra series of a run with a cantilever (present exactly when the scene has one).
CANTILEVER_SERIES = ("base_height", "cantilever_deflection")
UNITS.update({"base_height": "m", "cantilever_deflection": "m"})


# -- validation helpers (shared with afm_ehd.io) -------------------------------------------------
def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _float_array(name: str, value, ndim: int, *, finite: bool = True) -> np.ndarray:
    """A float64 copy of ``value`` with ``ndim`` dimensions.

    TypeError naming ``name`` for None, strings and other non-numeric input;
    ValueError for the wrong number of dimensions or (``finite``) NaN/inf.
    """
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__} {_checks.shown(value)}")
    try:
        a = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}: {exc}") from None
    if a.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        i = np.argwhere(~np.isfinite(a))[0]
        where = f"[{', '.join(str(int(j)) for j in i)}]"
        raise ValueError(f"{name} must contain only finite values, found {name}{where} = {float(a[tuple(i)])!r}")
    return a


def _increasing(name: str, a: np.ndarray, after: float | None = None) -> np.ndarray:
    """``a`` itself if strictly increasing (and above ``after``); ValueError naming the first offender."""
    bad = np.flatnonzero(~(np.diff(a) > 0))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name} must be strictly increasing, got {name}[{i}] = {float(a[i])!r} >= "
                         f"{name}[{i + 1}] = {float(a[i + 1])!r}")
    if after is not None and a.size and not a[0] > after:
        raise ValueError(f"{name} must continue after the last value already written ({_checks.shown(after)}), "
                         f"got {name}[0] = {float(a[0])!r}")
    return a


def _series(name: str, value, n: int) -> np.ndarray:
    a = _float_array(name, value, 1)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) like time, got {a.shape}")
    return a


def check_component_name(where: str, name) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}: component names must be non-empty strings, got {_checks.shown(name)}")
    if "/" in name or name in (".", ".."):
        raise ValueError(f"{where}: component name {_checks.shown(name)} may not contain '/' or be '.' or '..'")
    return name


def check_components(field: str, comps, n: int, names=None) -> dict:
    """Validate a ``name -> (n,) array`` mapping; ``names`` (if given) fixes the keys and their order."""
    if not hasattr(comps, "keys") or not hasattr(comps, "__getitem__"):
        raise ValueError(f"{field} must be a dict name -> array, got {type(comps).__name__}")
    keys = list(comps.keys())
    for k in keys:
        check_component_name(field, k)
    if names is not None:
        if set(keys) != set(names) or len(keys) != len(names):
            missing = [k for k in names if k not in comps]
            extra = [k for k in keys if k not in names]
            raise ValueError(f"{field} must have the components {list(names)}; missing {missing}, unexpected {extra}")
        keys = list(names)
    return {k: _series(f"{field}[{_checks.shown(k)}]", comps[k], n) for k in keys}


def check_regime(field: str, value, n: int) -> np.ndarray:
    """Per-sample regime strings as a numpy unicode array; a single string is broadcast to ``n``."""
    if isinstance(value, str):
        value = [value] * n
    try:
        a = np.array(value, dtype=object)
    except (TypeError, ValueError) as exc:  # pragma: no cover - ragged input
        raise ValueError(f"{field} must be a 1-D array of strings: {exc}") from None
    if a.shape != (n,):
        raise ValueError(f"{field} must have shape ({n},) like time, got {a.shape}")
    bad = sorted({repr(v) for v in a if not (isinstance(v, str) and v in REGIMES)})
    if bad:
        raise ValueError(f"{field} values must be one of {list(REGIMES)}, got {', '.join(bad[:5])}")
    if n == 0:
        return np.array([], dtype="<U1")
    return np.array(a.tolist(), dtype=str)


def check_profiles(profiles) -> dict | None:
    if profiles is None:
        return None
    if not hasattr(profiles, "keys"):
        raise ValueError(f"profiles must be None or a dict with keys {list(PROFILE_KEYS)}, "
                         f"got {type(profiles).__name__}")
    if set(profiles.keys()) != set(PROFILE_KEYS):
        missing = [k for k in PROFILE_KEYS if k not in profiles]
        extra = [k for k in profiles.keys() if k not in PROFILE_KEYS]
        raise ValueError(f"profiles must have exactly the keys {list(PROFILE_KEYS)}; missing {missing}, "
                         f"unexpected {extra}")
    t = _increasing("profiles['time']", _float_array("profiles['time']", profiles["time"], 1))
    r = _increasing("profiles['r']", _float_array("profiles['r']", profiles["r"], 1))
    if r.size == 0:
        raise ValueError("profiles['r'] must hold at least one radius")
    if r[0] < 0:
        raise ValueError(f"profiles['r'] must be >= 0 m, got profiles['r'][0] = {float(r[0])!r}")
    out = {"time": t, "r": r}
    for k in ("pressure", "deflection", "gap"):
        a = _float_array(f"profiles[{_checks.shown(k)}]", profiles[k], 2)
        if a.shape != (t.size, r.size):
            raise ValueError(f"profiles[{_checks.shown(k)}] must have shape (len(time), len(r)) = ({t.size}, {r.size}), "
                             f"got {a.shape}")
        out[k] = a
    return out


def _count(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a non-negative integer, got {type(value).__name__} {_checks.shown(value)}")
    if value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {_checks.shown(value)}")
    return int(value)


def _nonneg_or_nan(name: str, value, unit: str = "", strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number{' [' + unit + ']' if unit else ''}, got "
                        f"{type(value).__name__} {_checks.shown(value)}")
    v = float(value)
    if not math.isnan(v) and (v < 0 or (strict and v == 0) or math.isinf(v)):
        raise ValueError(f"{name} must be {'positive' if strict else 'non-negative'} and finite "
                         f"(or nan if unknown), got {_checks.shown(value)}")
    return v


# -- solver statistics --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SolverStats:
    """How a run went.

    Parameters
    ----------
    steps, rejected_steps, newton_iterations, jacobian_evaluations : int
        Accepted and rejected time steps, Newton iterations, Jacobian evaluations.
    wall_time : float
        Wall-clock time of the run [s] (nan if unknown).
    regime : str
        Coupling the run used: ``"rigid"``, ``"one-way"`` or ``"two-way"``.
    tolerance : float
        Relative tolerance asked for (nan if unknown).
    message : str
        e.g. ``"completed"`` or why the run stopped; ``"incomplete"`` for a
        file read with ``allow_incomplete=True`` whose writer never closed.

    Notes
    -----
    Two SolverStats are equal when every field is (nan equal to nan), so
    stats read back from a file compare equal to the run's.
    """

    steps: int
    rejected_steps: int
    newton_iterations: int
    jacobian_evaluations: int
    wall_time: float
    regime: str
    tolerance: float
    message: str = ""

    def __post_init__(self):
        for name in ("steps", "rejected_steps", "newton_iterations", "jacobian_evaluations"):
            object.__setattr__(self, name, _count(name, getattr(self, name)))
        object.__setattr__(self, "wall_time", _nonneg_or_nan("wall_time", self.wall_time, "s"))
        object.__setattr__(self, "tolerance", _nonneg_or_nan("tolerance", self.tolerance, strict=True))
        if not isinstance(self.regime, str) or self.regime not in REGIMES:
            raise ValueError(f"regime must be one of {list(REGIMES)}, got {_checks.shown(self.regime)}")
        if not isinstance(self.message, str):
            raise TypeError(f"message must be a string, got {type(self.message).__name__} {_checks.shown(self.message)}")

    def _key(self) -> tuple:
        # nan (unknown) equals nan here: stats read back from a file compare equal to the originals
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in self.to_dict().values())

    def __eq__(self, other):
        if not isinstance(other, SolverStats):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def to_dict(self) -> dict:
        return {"steps": self.steps, "rejected_steps": self.rejected_steps,
                "newton_iterations": self.newton_iterations, "jacobian_evaluations": self.jacobian_evaluations,
                "wall_time": self.wall_time, "regime": self.regime, "tolerance": self.tolerance,
                "message": self.message}

    @classmethod
    def from_dict(cls, data: dict) -> "SolverStats":
        """Rebuild from :meth:`to_dict` output (TypeError / ValueError naming bad or missing keys)."""
        from ..physics import _checks

        return _checks.from_mapping(cls, data, "SolverStats")


# -- result ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Result:
    """Time series of one time-domain run (SI units).

    Parameters
    ----------
    scene : Scene
        What was simulated.
    time : (n,) array
        Sample times [s].
    apex_height : (n,) array
        Apex height Z(t) above the undeformed wall [m].
    gap : (n,) array
        Gap on the axis h(0, t) [m].
    deflection : (n,) array
        Axis deflection w(0, t) [m].
    force : (n,) array
        Total force on the sphere [N], positive repulsive.
    force_components : dict name -> (n,) array
        Force by component [N], e.g. ``"hydrodynamic"``, ``"van_der_waals"``, ``"double_layer"``.
    pressure_components : dict name -> (n,) array
        Axis pressure by component [Pa]; the same keys as ``force_components``
        (stored in that order).
    regime : (n,) array of str
        Coupling used at each sample (``"rigid"``, ``"one-way"``, ``"two-way"``);
        a single string applies to every sample.
    profiles : dict or None
        Radial profiles at selected times: ``{"time": (m,), "r": (nr,),
        "pressure": (m, nr), "deflection": (m, nr), "gap": (m, nr)}``.
    stats : SolverStats
        How the run went.
    base_height : (n,) array or None
        With a cantilever (and only then): the base (piezo) height [m], the
        prescribed motion; ``apex_height`` is then the computed apex height.
    cantilever_deflection : (n,) array or None
        With a cantilever (and only then): ``d = Z - Z_base - offset`` [m]
        (``force = k d``; see :mod:`afm_ehd.scene.cantilever`).

    Raises
    ------
    TypeError
        For a non-numeric array, a scene that is not a Scene or stats that
        are not SolverStats (naming the field).
    ValueError
        For a wrongly shaped input, NaN or infinity in any array, a time (or
        profile time or radius) that is not strictly increasing, negative
        profile radii, or an unknown regime (naming the field and value).

    Notes
    -----
    Arrays are stored as read-only float64 copies; the component and profile
    dicts are read-only mappings (``types.MappingProxyType``) keeping their
    order.
    """

    scene: Scene
    time: np.ndarray
    apex_height: np.ndarray
    gap: np.ndarray
    deflection: np.ndarray
    force: np.ndarray
    force_components: dict
    pressure_components: dict
    regime: np.ndarray
    profiles: dict | None
    stats: SolverStats
    base_height: np.ndarray | None = None
    cantilever_deflection: np.ndarray | None = None

    def __post_init__(self):
        if not isinstance(self.scene, Scene):
            raise TypeError(f"scene must be a Scene, got {type(self.scene).__name__}")
        if not isinstance(self.stats, SolverStats):
            raise TypeError(f"stats must be a SolverStats, got {type(self.stats).__name__}")
        t = _increasing("time", _float_array("time", self.time, 1))
        n = t.size
        values = {"time": t}
        for name in SERIES[1:]:
            values[name] = _series(name, getattr(self, name), n)
        fc = check_components("force_components", self.force_components, n)
        pc = check_components("pressure_components", self.pressure_components, n, names=list(fc))
        values["regime"] = check_regime("regime", self.regime, n)
        has = self.scene.cantilever is not None
        for name in CANTILEVER_SERIES:
            value = getattr(self, name)
            if has and value is None:
                raise ValueError(f"{name} is required: the scene has a cantilever")
            if not has and value is not None:
                raise ValueError(f"{name} must be None: the scene has no cantilever")
            if has:
                values[name] = _series(name, value, n)
        prof = check_profiles(self.profiles)
        for name, a in values.items():
            object.__setattr__(self, name, _readonly(a))
        object.__setattr__(self, "force_components", MappingProxyType({k: _readonly(a) for k, a in fc.items()}))
        object.__setattr__(self, "pressure_components", MappingProxyType({k: _readonly(a) for k, a in pc.items()}))
        if prof is not None:
            prof = MappingProxyType({k: _readonly(prof[k]) for k in PROFILE_KEYS})
        object.__setattr__(self, "profiles", prof)

    # -- derived quantities ----------------------------------------------------------------------------------
    def __len__(self) -> int:
        return self.time.size

    @property
    def n_samples(self) -> int:
        return self.time.size

    @property
    def component_names(self) -> tuple:
        return tuple(self.force_components)

    @cached_property
    def pressure(self) -> np.ndarray:
        """Total axis pressure p(0, t) [Pa]: the sum of :attr:`pressure_components` (read-only)."""
        total = np.zeros(self.time.size)
        for a in self.pressure_components.values():
            total = total + a
        return _readonly(total)

    @property
    def normalised_time(self) -> np.ndarray:
        """``t / scene.motion.time_scale`` (``omega t`` for an oscillation, ``V t / h0`` for a ramp)."""
        return self.time / self.scene.motion.time_scale

    # -- tabular form ------------------------------------------------------------------------------------------------
    @property
    def series_names(self) -> tuple:
        """The scalar series of this result: :data:`SERIES`, plus :data:`CANTILEVER_SERIES` with a cantilever."""
        return SERIES + (CANTILEVER_SERIES if self.scene.cantilever is not None else ())

    def units(self) -> dict:
        """Column name -> unit of :meth:`to_dataframe`."""
        u = {k: UNITS[k] for k in self.series_names}
        u.update({f"force_{k}": "N" for k in self.force_components})
        u.update({f"pressure_{k}": "Pa" for k in self.pressure_components})
        u["pressure"] = "Pa"
        u["regime"] = ""
        return u

    def to_dataframe(self):
        """One row per time sample.

        Columns: ``time, apex_height, gap, deflection, force`` (with a
        cantilever also ``base_height, cantilever_deflection``), ``force_<name>``
        and ``pressure_<name>`` for each component, ``pressure`` (total) and
        ``regime``. ``df.attrs["units"]`` maps column -> unit,
        ``df.attrs["scene"]`` is ``scene.to_dict()`` and ``df.attrs["stats"]``
        is ``stats.to_dict()``. The frame holds (writeable) copies.
        """
        import pandas as pd

        cols = {k: np.array(getattr(self, k)) for k in self.series_names}
        cols.update({f"force_{k}": np.array(a) for k, a in self.force_components.items()})
        cols.update({f"pressure_{k}": np.array(a) for k, a in self.pressure_components.items()})
        cols["pressure"] = np.array(self.pressure)
        cols["regime"] = self.regime.tolist()
        df = pd.DataFrame(cols)
        df.attrs["units"] = self.units()
        df.attrs["scene"] = self.scene.to_dict()
        df.attrs["stats"] = self.stats.to_dict()
        return df

    # -- summary -----------------------------------------------------------------------------------------------------
    def summary(self) -> dict:
        """Key numbers of the run.

        ``peak_repulsive_force`` is the largest positive force (0 if none),
        ``peak_attractive_force`` the most negative force (<= 0, 0 if none);
        lengths in m, forces in N, wall time in s. nan entries for an empty result.
        """
        n = self.time.size
        f = self.force

        def peak(fn, a):
            return float(fn(a)) if n else math.nan

        regimes = list(dict.fromkeys(self.regime.tolist()))
        return {
            "regime": self.stats.regime,
            "regimes_used": regimes,
            "n_samples": n,
            "duration": float(self.time[-1] - self.time[0]) if n else math.nan,
            "peak_repulsive_force": max(peak(np.max, f), 0.0) if n else math.nan,
            "peak_attractive_force": min(peak(np.min, f), 0.0) if n else math.nan,
            "peak_abs_deflection": peak(np.max, np.abs(self.deflection)),
            "min_gap": peak(np.min, self.gap),
            "steps": self.stats.steps,
            "rejected_steps": self.stats.rejected_steps,
            "wall_time": self.stats.wall_time,
            "message": self.stats.message,
        }

    def __str__(self) -> str:
        s = self.summary()
        used = ", ".join(s["regimes_used"]) or "-"
        lines = [
            f"Result: {self.scene.motion.name}, {s['n_samples']} samples over {s['duration']:.4g} s"
            + (f" ({self.stats.message})" if self.stats.message else ""),
            f"  regime                {s['regime']} (samples: {used})",
            f"  peak repulsive force  {s['peak_repulsive_force']:.4g} N",
            f"  peak attractive force {s['peak_attractive_force']:.4g} N",
            f"  peak |deflection|     {s['peak_abs_deflection']:.4g} m",
            f"  min gap               {s['min_gap']:.4g} m",
            f"  steps                 {s['steps']} accepted, {s['rejected_steps']} rejected",
            f"  wall time             {s['wall_time']:.4g} s",
        ]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"Result({self.scene.motion.name}, n={self.time.size}, components={list(self.force_components)}, "
                f"profiles={'none' if self.profiles is None else self.profiles['time'].size}, "
                f"regime={_checks.shown(self.stats.regime)}, message={_checks.shown(self.stats.message)})")

    # -- plotting ----------------------------------------------------------------------------------------------------
    def plot(self, path=None):
        """The paper-style panels as a matplotlib Figure (never shown).

        (a) axis pressure components and total against normalised time,
        (b) axis deflection against normalised time, (c) force against axis
        gap (hysteresis loop / force law), (d) force against time. If
        ``path`` is given the figure is also saved there.
        """
        from matplotlib.figure import Figure

        fig = Figure(figsize=(10, 7.5), layout="constrained")
        axs = fig.subplots(2, 2)
        tau = self.normalised_time
        tlabel = r"$\omega t$" if self.scene.motion.period is not None else r"$V t / h_0$"

        ax = axs[0, 0]
        sp, up = _prefix(self.pressure, list(self.pressure_components.values()))
        for k, a in self.pressure_components.items():
            ax.plot(tau, a / sp, label=k.replace("_", " "))
        ax.plot(tau, self.pressure / sp, "k-", lw=1.5, label="total")
        ax.set(xlabel=tlabel, ylabel=f"axis pressure $p(0,t)$ [{up}Pa]", title="(a) axis pressure")
        ax.legend(fontsize="small")

        ax = axs[0, 1]
        sw, uw = _prefix(self.deflection)
        ax.plot(tau, self.deflection / sw, "C0")
        ax.set(xlabel=tlabel, ylabel=f"axis deflection $w(0,t)$ [{uw}m]", title="(b) axis deflection")

        ax = axs[1, 0]
        sf, uf = _prefix(self.force)
        sg, ug = _prefix(self.gap)
        _plot_branches(ax, self.apex_height, self.gap / sg, self.force / sf)
        ax.set(xlabel=f"axis gap $h(0,t)$ [{ug}m]", ylabel=f"force $F$ [{uf}N]", title="(c) force against gap")

        ax = axs[1, 1]
        st, ut = _prefix(self.time)
        ax.plot(self.time / st, self.force / sf, "C3")
        ax.set(xlabel=f"time $t$ [{ut}s]", ylabel=f"force $F$ [{uf}N]", title="(d) force against time")
        for ax in axs.flat:
            ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        fig.suptitle(f"{self.scene.motion.name}: {self.scene.probe.describe_line()}, "
                     f"{type(self.scene.wall).__name__}, regime {self.stats.regime}", fontsize="medium")
        if path is not None:
            fig.savefig(path)
        return fig


_BRANCH_STYLE = {-1: ("C3", "approach (gap closing)"), 1: ("C0", "retract (gap opening)")}


def _plot_branches(ax, apex_height, x, y) -> None:
    """Force-gap curve with approach and retract drawn and labelled apart, arrows giving the sense of travel.

    A loop drawn in one colour hides which branch is which, and the sense of
    the hysteresis (dissipation versus storage) is read from exactly that.
    """
    z = np.asarray(apex_height, dtype=float)
    if z.size < 2:
        ax.plot(x, y, "C3")
        return
    sense = np.sign(np.diff(z))
    for i in range(1, sense.size):  # a sample at rest keeps the sense before it
        if sense[i] == 0:
            sense[i] = sense[i - 1]
    sense[sense == 0] = -1 if z[-1] <= z[0] else 1
    labelled = set()
    start = 0
    for stop in [*np.nonzero(sense[1:] != sense[:-1])[0] + 1, sense.size]:
        d = int(sense[start])
        colour, label = _BRANCH_STYLE[d]
        xs, ys = x[start:stop + 1], y[start:stop + 1]
        ax.plot(xs, ys, color=colour, label=None if d in labelled else label)
        labelled.add(d)
        if xs.size >= 3:
            k = xs.size // 2
            ax.annotate("", xy=(xs[k + 1], ys[k + 1]), xytext=(xs[k - 1], ys[k - 1]),
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
        start = stop
    ax.legend(fontsize="small")


_PREFIXES = ((1e-15, "f"), (1e-12, "p"), (1e-9, "n"), (1e-6, "\u00b5"), (1e-3, "m"), (1.0, ""), (1e3, "k"),
             (1e6, "M"), (1e9, "G"))


def _prefix(a, more=()) -> tuple[float, str]:
    """(scale, SI prefix) so that ``a / scale`` is of order 1..1000."""
    vals = [np.abs(np.asarray(x)) for x in (a, *more)]
    vals = [v[np.isfinite(v)] for v in vals]
    m = max((float(v.max()) for v in vals if v.size), default=0.0)
    if m == 0.0:
        return 1.0, ""
    scale, prefix = _PREFIXES[0]
    for s, p in _PREFIXES:
        if m >= s:
            scale, prefix = s, p
    return scale, prefix
