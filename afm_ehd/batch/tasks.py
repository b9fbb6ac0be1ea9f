"""Tasks of a batch and the registry of task kinds.

A :class:`Task` is one unit of work: the name of a task kind, its inputs and
its options. Its :attr:`Task.key` is a hash of those three in a canonical
form (floats exactly, arrays by content, scenes by ``to_dict``), so the same
computation gets the same key in every run and a store can tell what is done.

A task kind (:class:`TaskKind`, registered by name in :data:`TASK_KINDS`) is a
function ``run(inputs, options) -> record`` executed on a worker. A record is a
flat mapping of names to values: numpy arrays (one dimension or more) are
stored raw, under the record's SHA-256; numbers, strings, ``None``, lists and dicts are
stored as JSON; a ``"timing"`` entry (a dict of wall-clock figures) is stored
apart because it is the only part that may differ between two runs of the
same task. ``load(record)`` turns a stored record back into what the user
would have got from the direct call, and ``row(record)`` gives the scalar
columns of the batch summary table.

New kinds (force curves of a map, fits) are one registered function each::

    @task_kind("my_kind")
    def my_kind(inputs, options):
        return {"value": np.array([...]), "note": "..."}
"""
from __future__ import annotations

import hashlib
import inspect
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Task", "TaskKind", "TASK_KINDS", "task_kind", "canonical", "task_key", "simulate_tasks",
           "linear_response_tasks", "modulus_tasks"]

#: Task kinds by name; :func:`task_kind` adds to it.
TASK_KINDS: dict[str, "TaskKind"] = {}


@dataclass(frozen=True)
class TaskKind:
    """How to run, reload and summarise one kind of task.

    Parameters
    ----------
    name : str
        Registry name, stored with every record.
    run : callable
        ``run(inputs, options) -> record`` (see the module docstring); runs on
        a worker, so it must be importable or picklable.
    load : callable, optional
        ``load(record) -> object`` rebuilding the direct call's result
        (default: the record itself).
    row : callable, optional
        ``row(record) -> dict`` of scalars for the summary table (default: the
        record's scalar entries).
    version : int
        Part of every key: raise it when the kind's output changes so old
        records are not taken for new ones.
    """

    name: str
    run: Callable
    load: Callable | None = None
    row: Callable | None = None
    version: int = 1


def task_kind(name: str, *, load=None, row=None, version: int = 1):
    """Decorator registering ``run(inputs, options) -> record`` as the task kind ``name``."""
    if not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"task kind name must be a non-empty string without '/', got {name!r}")

    def register(run):
        TASK_KINDS[name] = TaskKind(name, run, load, row, version)
        return run

    return register


# -- canonical form and keys ---------------------------------------------------------------------------------------
def canonical(value):
    """JSON-ready canonical form of task inputs and options.

    Scene objects (anything with ``to_dict``) by their dict and class name,
    numpy arrays by dtype, shape and the SHA-256 of their bytes, numpy
    scalars as Python numbers, tuples as lists, mappings with string keys in
    sorted order. Raises TypeError for anything else, naming its type.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, np.bool_):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        if a.dtype.kind not in "biufcSU":
            raise TypeError(f"arrays in task inputs must be numeric or strings, got dtype {a.dtype}")
        a = a.astype(a.dtype.newbyteorder("<")) if a.dtype.byteorder == ">" else a
        return {"__array__": hashlib.sha256(a.tobytes()).hexdigest(), "dtype": a.dtype.str, "shape": list(a.shape)}
    if hasattr(value, "to_dict") and callable(value.to_dict) and not isinstance(value, Mapping):
        return {"__type__": type(value).__name__, **canonical(value.to_dict())}
    if isinstance(value, Mapping):
        out = {}
        for k in value:
            if not isinstance(k, str):
                raise TypeError(f"mapping keys in task inputs must be strings, got {k!r}")
            out[k] = canonical(value[k])
        return dict(sorted(out.items()))
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    raise TypeError(f"cannot use a {type(value).__name__} in task inputs or options (need numbers, strings, arrays, "
                    "scene objects, lists or mappings)")


def _dumps(value) -> str:
    # repr of a float is its shortest exact form, so equal doubles give equal text
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def task_key(kind: str, inputs, options, version: int = 1) -> str:
    """Stable key (32 hex digits) of a task: SHA-256 of its canonical kind, version, inputs and options."""
    text = _dumps([kind, int(version), canonical(inputs), canonical(options)])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


@dataclass(frozen=True, eq=False)
class Task:
    """One unit of work of a batch.

    Parameters
    ----------
    kind : str
        Name of a registered :class:`TaskKind`.
    inputs : mapping
        What the task works on (a scene, a recording, gaps...).
    options : mapping
        Keyword options of the underlying call.
    label : str
        Human-readable name, stored with the record (not part of the key).
    params : mapping
        Scalar parameters the task stands for (e.g. the swept values); they
        become columns of the summary table (not part of the key).
    """

    kind: str
    inputs: Mapping
    options: Mapping = field(default_factory=dict)
    label: str = ""
    params: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in TASK_KINDS:
            raise ValueError(f"unknown task kind {self.kind!r}; registered kinds: {sorted(TASK_KINDS)}")
        for name in ("inputs", "options", "params"):
            if not isinstance(getattr(self, name), Mapping):
                raise TypeError(f"Task {name} must be a mapping, got {type(getattr(self, name)).__name__}")
        if not isinstance(self.label, str):
            raise TypeError(f"Task label must be a string, got {self.label!r}")
        for k, v in self.params.items():
            if not isinstance(k, str) or not (v is None or isinstance(v, (str, bool, int, float, np.number))):
                raise TypeError(f"Task params must map names to scalars, got {k!r}: {v!r}")
        object.__setattr__(self, "key", task_key(self.kind, self.inputs, self.options, TASK_KINDS[self.kind].version))

    @property
    def spec(self) -> TaskKind:
        return TASK_KINDS[self.kind]


def _bound_options(fn, options: Mapping, forbidden: tuple, skip: int) -> dict:
    """``options`` completed with ``fn``'s defaults, so that implicit and explicit defaults give one key."""
    params = list(inspect.signature(fn).parameters.values())[skip:]
    known = {p.name: p.default for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
    bad = sorted(set(options) - set(known) - set(forbidden))
    if bad:
        raise ValueError(f"unknown option(s) {bad} for {fn.__name__}; accepted: {sorted(set(known) - set(forbidden))}")
    clash = sorted(set(options) & set(forbidden))
    if clash:
        raise ValueError(f"option(s) {clash} cannot be used in a batch (the batch store is the output and the "
                         "batch shows the progress)")
    out = {k: v for k, v in known.items() if k not in forbidden}
    out.update(options)
    return out


def _tuple_or_dict(value):
    return dict(value) if isinstance(value, Mapping) else value


# -- simulate -------------------------------------------------------------------------------------------------------
def _simulate_run(inputs, options):
    from ..solvers.time_domain import simulate
    from ..scene import Scene

    result = simulate(Scene.from_dict(inputs["scene"]) if isinstance(inputs["scene"], Mapping) else inputs["scene"],
                      **options)
    return _result_record(result)


def _result_record(result) -> dict:
    rec = {name: np.asarray(getattr(result, name)) for name in ("time", "apex_height", "gap", "deflection", "force")}
    for name, a in result.force_components.items():
        rec[f"force.{name}"] = np.asarray(a)
    for name, a in result.pressure_components.items():
        rec[f"pressure.{name}"] = np.asarray(a)
    rec["regime"] = np.asarray(result.regime, dtype=str)
    if result.profiles is not None:
        for name, a in result.profiles.items():
            rec[f"profiles.{name}"] = np.asarray(a)
    stats = result.stats.to_dict()
    rec["timing"] = {"wall_time": stats.pop("wall_time")}
    rec["stats"] = stats
    rec["scene"] = result.scene.to_dict()
    rec["components"] = list(result.force_components)
    return rec


def _simulate_load(rec):
    from ..results import Result, SolverStats
    from ..scene import Scene

    names = rec["components"]
    profiles = None
    if "profiles.time" in rec:
        profiles = {k: rec[f"profiles.{k}"] for k in ("time", "r", "pressure", "deflection", "gap")}
    stats = SolverStats(wall_time=rec.get("timing", {}).get("wall_time", math.nan), **rec["stats"])
    return Result(Scene.from_dict(rec["scene"]), rec["time"], rec["apex_height"], rec["gap"], rec["deflection"],
                  rec["force"], {n: rec[f"force.{n}"] for n in names}, {n: rec[f"pressure.{n}"] for n in names},
                  rec["regime"], profiles, stats)


def _simulate_row(rec):
    s = _simulate_load(rec).summary()
    s["regimes_used"] = ",".join(s["regimes_used"])
    s.pop("wall_time")
    return s


TASK_KINDS["simulate"] = TaskKind("simulate", _simulate_run, _simulate_load, _simulate_row)


def simulate_tasks(scenes, **options) -> list[Task]:
    """One :func:`afm_ehd.simulate` task per scene.

    Parameters
    ----------
    scenes : iterable of Scene, or of (params, Scene) pairs
        E.g. the output of :func:`afm_ehd.batch.scene_grid`; ``params`` (a
        mapping of scalars) label the task and become table columns.
    **options
        Keyword options of :func:`afm_ehd.simulate` (not ``output``,
        ``overwrite`` or ``progress``).
    """
    from ..solvers.time_domain import simulate
    from ..scene import Scene

    # the options of afm_ehd.simulate: its output file (the solver's sink) and progress are the batch's own
    opts = _bound_options(simulate, options, ("output", "overwrite", "sink", "progress"), skip=1)
    tasks = []
    for i, (params, scene) in enumerate(_pairs(scenes, Scene, "scenes")):
        tasks.append(Task("simulate", {"scene": scene}, opts, _label(params, i), params))
    return tasks


def _pairs(items, cls, what):
    if isinstance(items, (str, bytes, Mapping)) or not hasattr(items, "__iter__"):
        raise TypeError(f"{what} must be an iterable of {cls.__name__} or (params, {cls.__name__}) pairs, "
                        f"got {type(items).__name__}")
    out = []
    for i, item in enumerate(items):
        params, obj = ({}, item) if isinstance(item, cls) else (item if isinstance(item, tuple) and len(item) == 2
                                                               else (None, item))
        if not isinstance(obj, cls) or not isinstance(params, Mapping):
            raise TypeError(f"{what}[{i}] must be a {cls.__name__} or a (params mapping, {cls.__name__}) pair, "
                            f"got {type(item).__name__}")
        out.append((dict(params), obj))
    return out


def _label(params, i) -> str:
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items()) or f"#{i}"


# -- linear_response ------------------------------------------------------------------------------------------------
def _linear_response_run(inputs, options):
    from ..solvers import linear_response

    df = linear_response(inputs["probe"], inputs["fluid"], inputs["wall"], inputs["gaps"], inputs["frequencies"],
                         tuple(inputs["surface_forces"]), **options)
    rec = {c: df[c].to_numpy() for c in df.columns}
    attrs = dict(df.attrs)
    rec["timing"] = {k: attrs.pop(k) for k in ("setup_seconds", "total_seconds") if k in attrs}
    rec["attrs"] = attrs
    rec["columns"] = list(df.columns)
    return rec


def _linear_response_load(rec):
    import pandas as pd

    df = pd.DataFrame({c: rec[c] for c in rec["columns"]})
    df.attrs.update(rec["attrs"])
    df.attrs.update(rec.get("timing", {}))
    return df


def _linear_response_row(rec):
    gs, gl = rec["G_storage"], rec["G_loss"]
    return {"points": int(gs.size), "G_storage_min": float(gs.min()), "G_storage_max": float(gs.max()),
            "G_loss_min": float(gl.min()), "G_loss_max": float(gl.max()),
            "snap_in_gaps": len(rec["attrs"].get("snap_in_gaps", []))}


TASK_KINDS["linear_response"] = TaskKind("linear_response", _linear_response_run, _linear_response_load,
                                         _linear_response_row)


def linear_response_tasks(scenes, gaps, frequencies, **options) -> list[Task]:
    """One :func:`afm_ehd.linear_response` table per scene (its probe, fluid, wall and surface forces).

    The scene's motion is not used (and not part of the key). ``gaps`` [m] and
    ``frequencies`` [Hz] are shared by all tasks; ``options`` are those of
    :func:`afm_ehd.linear_response`.
    """
    from ..scene import Scene
    from ..solvers import linear_response

    opts = _bound_options(linear_response, options, (), skip=6)
    g = np.array(gaps, dtype=float).ravel()
    f = np.array(frequencies, dtype=float).ravel()
    tasks = []
    for i, (params, scene) in enumerate(_pairs(scenes, Scene, "scenes")):
        inputs = {"probe": scene.probe, "fluid": scene.fluid, "wall": scene.wall,
                  "surface_forces": tuple(scene.surface_forces), "gaps": g, "frequencies": f}
        tasks.append(Task("linear_response", inputs, opts, _label(params, i), params))
    return tasks


# -- complex modulus of recordings -------------------------------------------------------------------------------
def _read_recording(path):
    if str(path).lower().endswith((".h5", ".hdf5")):
        from ..io import read_result

        return read_result(path)
    from ..io.checksums import read_table

    return read_table(path)   # a table afm_ehd wrote is checked against its checksum


def _file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _modulus_run(inputs, options):
    from ..analysis import complex_modulus

    if "path" in inputs:
        if _file_sha256(inputs["path"]) != inputs["sha256"]:
            raise ValueError(f"recording {inputs['path']!r} changed since the batch was set up (SHA-256 differs)")
        rec = _read_recording(inputs["path"])
    else:
        rec = (inputs["time"], inputs["apex_height"], inputs["force"])
    fit = complex_modulus(rec, **options)
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in fit.to_dict().items()}


TASK_KINDS["complex_modulus"] = TaskKind("complex_modulus", _modulus_run, None, None)


def modulus_tasks(recordings, **options) -> list[Task]:
    """One :func:`afm_ehd.analysis.complex_modulus` task per recording.

    Parameters
    ----------
    recordings : mapping label -> recording, or iterable of recordings
        A recording is a path to a CSV file (columns ``time``,
        ``apex_height``, ``force``) or an afm_ehd HDF5 result (read on the
        worker, so the path must be visible there; its content hash is part
        of the key), or in memory: a DataFrame, a ``Result`` or a
        ``(time, apex_height, force)`` tuple (shipped to the worker).
    **options
        Keyword options of :func:`complex_modulus` (``frequency``, ``method``,
        ``discard_transient``, ...).
    """
    import pandas as pd

    from ..analysis import complex_modulus

    opts = _bound_options(complex_modulus, options, ("columns",), skip=3)
    if isinstance(recordings, (str, bytes, pd.DataFrame)) or not hasattr(recordings, "__iter__"):
        raise TypeError(f"recordings must be a mapping or an iterable of recordings, got {type(recordings).__name__}")
    items = recordings.items() if isinstance(recordings, Mapping) else enumerate(recordings)
    tasks = []
    for label, rec in items:
        if isinstance(rec, (str, os.PathLike)):
            path = os.path.abspath(os.fspath(rec))
            if not os.path.isfile(path):
                raise FileNotFoundError(f"recording {label!r}: no such file {path!r}")
            inputs = {"path": path, "sha256": _file_sha256(path)}
        else:
            if isinstance(rec, tuple) and len(rec) == 3:
                t, h, f = rec
            elif isinstance(rec, pd.DataFrame):
                t, h, f = (rec[c] for c in ("time", "apex_height", "force"))
            elif all(hasattr(rec, c) for c in ("time", "apex_height", "force")):
                t, h, f = rec.time, rec.apex_height, rec.force
            else:
                raise TypeError(f"recording {label!r} must be a path, a DataFrame, a Result or a "
                                f"(time, apex_height, force) tuple, got {type(rec).__name__}")
            inputs = {k: np.array(v, dtype=float) for k, v in zip(("time", "apex_height", "force"), (t, h, f))}
        tasks.append(Task("complex_modulus", inputs, opts, str(label), {"recording": str(label)}))
    return tasks
