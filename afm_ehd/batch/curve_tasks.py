"""Task kinds for force curves: the static force law (``force_law``), its DLVO fit (``dlvo_fit``) and the
indentation fit (``indentation_fit``) of every curve.

:func:`force_map_tasks` makes one task per curve of a
:class:`~afm_ehd.measurements.ForceMap`, a list of
:class:`~afm_ehd.measurements.ForceCurve` or curve files (a folder of them
too). Each task runs, on a worker,

    preprocess -> remove_drag -> static_law (-> fit_dlvo)

of :mod:`afm_ehd.analysis.forcecurves` with the options given, and stores the
law's arrays and the figures of each step; ``dlvo_fit`` also stores the best
values, standard errors, correlations and the fit's warnings. The curve's grid
position (``grid_x``, ``grid_y``, -1 when unknown), lateral position (``x``,
``y`` [m], NaN when unknown), index and name are task parameters, i.e. columns
of ``store.table()``; :func:`afm_ehd.batch.map_grid` turns a column into a 2-D
array over the grid.

:func:`indentation_tasks` makes one :func:`~afm_ehd.analysis.indentation.fit_indentation`
task per curve (E, contact point, baseline of a Hertz, JKR, ... law), taking
curves in the same forms.

A curve that cannot be analysed (no contact point, a file with NaNs, a fit
that fails) is a failed task with its error; the batch goes on.
"""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .tasks import TASK_KINDS, Task, TaskKind, _bound_options, _file_sha256

__all__ = ["force_map_tasks", "indentation_tasks", "LawFit"]

#: task kinds :func:`force_map_tasks` makes
CURVE_KINDS = ("force_law", "dlvo_fit")


class LawFit(NamedTuple):
    """What ``BatchStore.load`` returns for a ``dlvo_fit`` task: the static law and its fit (a ``FitSummary``)."""

    law: object
    fit: object


# -- on the worker -----------------------------------------------------------------------------------------------
@lru_cache(maxsize=2)
def _read_file(path, sha256, size, mtime_ns):
    # a force map is one file of many curves: a worker reads it once for all its curves, not once per curve
    from ..io import read_curves

    if _file_sha256(path) != sha256:
        raise ValueError(f"curve file {path!r} changed since the batch was set up (SHA-256 differs)")
    # lazy: a task reads its own curve, not the whole map (a 500 MB QI map stays on disk); formats that cannot
    # be read curve by curve are read whole, as before
    return read_curves(path, lazy=True)


def _curve(inputs):
    from ..measurements import ForceCurve

    if "path" in inputs:
        path = inputs["path"]
        st = os.stat(path)
        curves = _read_file(path, inputs["sha256"], st.st_size, st.st_mtime_ns)
        i = inputs["index"]
        if i == -1 and curves.lazy:
            for _ in curves:  # the task of a file no curve of which could be read: the first curve's error
                pass
        if not 0 <= i < len(curves):
            raise ValueError(f"curve file {path!r} holds {len(curves)} curves, asked for index {i}")
        return curves[i]
    return ForceCurve.from_info(inputs["info"], inputs["columns"])


def _law(curve, options):
    from ..analysis.forcecurves import DragModel, preprocess, remove_drag, static_law

    from ..measurements import CurveDataError

    pre = preprocess(curve, **options["preprocess"])
    done = remove_drag(pre, DragModel(**options["drag"]))
    law = static_law(done, options["segment"])
    if len(law) == 0:  # a failed task, not a stored law of no point
        raise CurveDataError(curve.name, "segment", f"no point left for the static law ({law.excluded} samples left "
                                                    "out as contact or jumps; see DragModel.min_separation)",
                             segment=options["segment"])
    return done, law


def _law_record(curve, law) -> dict:
    z = curve.last_step("zero_separation").parameters
    noise = curve.last_step("subtract_baseline").parameters["noise"]
    rec = {"separation": law.separation, "force": law.force, "force_se": law.force_se,
           "segment": law.segment, "radius": law.radius, "correlation_length": law.correlation_length,
           "separation_se": law.separation_se, "zero": law.zero, "excluded": law.excluded, "curve": law.curve,
           "contact": z["contact"], "contact_se": z["contact_se"], "compliance_slope": z.get("slope"),
           "noise_sigma": noise["sigma"], "noise_correlation_length": noise["correlation_length"]}
    if law.random_se is not None:
        rec["random_se"] = law.random_se
    if law.systematic is not None:
        rec["systematic"] = np.ascontiguousarray(law.systematic)
    speed = [s for s in curve.history if s.name == "estimate_speed"]
    if speed:
        rec["speed"] = {k: v for k, v in speed[-1].parameters.items()}
    return rec


def _force_law_run(inputs, options):
    curve, law = _law(_curve(inputs), options)
    return _law_record(curve, law)


def _dlvo_run(inputs, options):
    from ..analysis.forcecurves import fit_dlvo

    curve, law = _law(_curve(inputs), options)
    fit = fit_dlvo(law, **options["fit"])
    rec = _law_record(curve, law)
    rec["fit"] = fit.summary().to_record()
    return rec


# -- reloading and the summary table -----------------------------------------------------------------------------
def _law_load(rec):
    from ..measurements import StaticForceLaw

    return StaticForceLaw(np.asarray(rec["separation"]), np.asarray(rec["force"]), np.asarray(rec["force_se"]),
                          rec["segment"], rec["radius"], rec["correlation_length"], rec["separation_se"],
                          rec["zero"], rec["excluded"], rec["curve"], rec.get("random_se"), rec.get("systematic"))


def _dlvo_load(rec):
    from ..analysis.fitting import FitSummary

    return LawFit(_law_load(rec), FitSummary.from_record(rec["fit"]))


def _law_row(rec):
    return {"points": int(np.size(rec["separation"])), "separation_min": float(np.min(rec["separation"])),
            "separation_max": float(np.max(rec["separation"])), "excluded": rec["excluded"],
            "contact": rec["contact"], "contact_se": rec["contact_se"], "compliance_slope": rec["compliance_slope"],
            "noise_sigma": rec["noise_sigma"]}


def _dlvo_row(rec):
    row = _law_row(rec)
    fit = rec["fit"]
    for k, v in fit["values"].items():
        row[k] = v
        row[f"{k}_se"] = fit["stderr"].get(k)
    row.update({"redchi": fit["redchi"], "fit_warnings": len(fit["warnings"])})
    return row


def _indentation_run(inputs, options):
    from ..analysis.indentation import fit_indentation

    res = fit_indentation(_curve(inputs), options["model"], **options["fit"])
    return {"fit": res.summary().to_record(), "timing": {"seconds": res.seconds}}


def _indentation_load(rec):
    from ..analysis.fitting import FitSummary

    return FitSummary.from_record(rec["fit"])


def _indentation_row(rec):
    fit = rec["fit"]
    row = {}
    for k, v in fit["values"].items():
        row[k] = v
        if k in fit["stderr"]:
            row[f"{k}_se"] = fit["stderr"][k]
    row.update({"redchi": fit["redchi"], "nfev": fit["nfev"], "fit_warnings": len(fit["warnings"])})
    return row


TASK_KINDS["force_law"] = TaskKind("force_law", _force_law_run, _law_load, _law_row)
TASK_KINDS["dlvo_fit"] = TaskKind("dlvo_fit", _dlvo_run, _dlvo_load, _dlvo_row)
TASK_KINDS["indentation_fit"] = TaskKind("indentation_fit", _indentation_run, _indentation_load, _indentation_row)


# -- building the tasks ------------------------------------------------------------------------------------------
def _drag_options(drag) -> dict:
    from ..analysis.forcecurves import DragModel

    if isinstance(drag, DragModel):
        model = drag
    elif isinstance(drag, Mapping):
        names = {f.name for f in dataclasses.fields(DragModel)}
        bad = sorted(set(drag) - names)
        if bad:
            raise ValueError(f"unknown drag option(s) {bad}; DragModel accepts {sorted(names)}")
        if "viscosity" not in drag:
            raise ValueError("drag needs the liquid's viscosity [Pa s]: drag={'viscosity': 1e-3, ...} or "
                             "drag=DragModel(viscosity=...)")
        model = DragModel(**drag)   # checks every value here, before any task runs
    else:
        raise TypeError(f"drag must be a DragModel or a mapping of its fields, got {type(drag).__name__}")
    # all fields, defaults included, so an implicit and an explicit default give one key
    return {f.name: getattr(model, f.name) for f in dataclasses.fields(DragModel)}


def _options(kind, preprocess, drag, segment, fit) -> dict:
    from ..analysis.forcecurves import fit_dlvo, zero_separation
    from ..analysis.forcecurves import preprocess as _preprocess

    if kind not in CURVE_KINDS:
        raise ValueError(f"kind must be one of {CURVE_KINDS}, got {kind!r}")
    if segment not in ("approach", "retract"):
        raise ValueError(f"segment must be 'approach' or 'retract', got {segment!r}")
    pre = dict(preprocess or {})
    accepted = {"degree", "far", "virtual_deflection", "contact", "segment", "fraction", "min_points",
                "slope_tolerance"}
    if set(pre) - accepted:
        raise ValueError(f"unknown preprocess option(s) {sorted(set(pre) - accepted)}; accepted (of preprocess and "
                         f"zero_separation): {sorted(accepted)}")
    contact_opts = {k: pre.pop(k) for k in list(pre) if k in ("segment", "fraction", "min_points", "slope_tolerance")}
    pre = _bound_options(_preprocess, pre, (), skip=1)
    pre.update(_bound_options(zero_separation, contact_opts, ("contact",), skip=2))
    opts = {"preprocess": pre, "drag": _drag_options(drag), "segment": segment}
    if kind == "dlvo_fit":
        f = dict(fit or {})
        if "fix" in f:
            f["fix"] = sorted(f["fix"])
        if f.get("separation_range") is not None:
            f["separation_range"] = tuple(float(v) for v in f["separation_range"])
        opts["fit"] = _bound_options(fit_dlvo, f, (), skip=1)
        opts["fit"]["fix"] = sorted(opts["fit"]["fix"])
    elif fit:
        raise ValueError("fit options are for kind='dlvo_fit'; kind='force_law' stops at the static law")
    return opts


def _curve_params(curve, index, grid_shape) -> dict:
    m = curve.metadata
    gi = m.grid_index or (-1, -1)
    pos = m.position or (math.nan, math.nan)
    nx, ny = grid_shape or (-1, -1)
    return {"index": int(index), "name": curve.name, "grid_x": int(gi[0]), "grid_y": int(gi[1]),
            "x": float(pos[0]), "y": float(pos[1]), "grid_nx": int(nx), "grid_ny": int(ny)}


def _expand_paths(items) -> list[str]:
    from ..io.registry import CURVE_FORMATS, curve_suffix

    suffixes = tuple(sorted({s for f in CURVE_FORMATS.values() for s in f.suffixes}))
    out = []
    for p in items:
        p = os.path.abspath(os.fspath(p))
        if os.path.isdir(p):
            # curve_suffix maps NanoScope's numbered captures (.001, .002, ...) onto the registered .000
            found = sorted(os.path.join(p, n) for n in os.listdir(p) if curve_suffix(n) in suffixes
                           and os.path.isfile(os.path.join(p, n)))
            if not found:
                raise FileNotFoundError(f"no force-curve files (suffixes {list(suffixes)}) in folder {p!r}")
            out += found
        elif os.path.isfile(p):
            out.append(p)
        else:
            raise FileNotFoundError(f"no such force-curve file or folder: {p!r}")
    return out


def force_map_tasks(curves, kind: str = "dlvo_fit", *, drag, preprocess=None, segment: str = "approach",
                    fit=None) -> list[Task]:
    """One force-law (and DLVO fit) task per force curve.

    Parameters
    ----------
    curves : ForceMap, list of ForceCurve, or path(s)
        In memory (each curve is shipped to the worker), or curve files and
        folders of them in any format :func:`afm_ehd.io.read_curves` detects
        (read by the worker, so on a cluster the paths must be visible there;
        the file's SHA-256 and the curve's index are the key, and a file
        changed since is a failed task). The files are also read here, once,
        for the curves' number and grid positions.
    kind : {"dlvo_fit", "force_law"}
        ``force_law``: preprocess, drag removal and static law;
        ``dlvo_fit``: the same and :func:`fit_dlvo`.
    drag : DragModel or mapping
        The drag model (a mapping holds :class:`DragModel` fields; viscosity
        [Pa s] is required).
    preprocess : mapping, optional
        Keyword options of :func:`preprocess` (``degree``, ``far``,
        ``virtual_deflection``, ``contact``) and of :func:`zero_separation`
        (``segment``, ``fraction``, ``min_points``, ``slope_tolerance``).
    segment : {"approach", "retract"}
        Segment of :func:`static_law`.
    fit : mapping, optional
        Keyword options of :func:`fit_dlvo` (``separation_range``, ``fix``,
        starting values, ``concentration``, ...), for ``dlvo_fit``.

    Returns
    -------
    list of Task
        Parameters ``index``, ``name``, ``grid_x``, ``grid_y`` (-1 if
        unknown), ``x``, ``y`` [m] (NaN if unknown), ``grid_nx``, ``grid_ny``
        (the map's shape, -1 if none), which become table columns.

    Raises
    ------
    ValueError
        An unknown kind, segment or option (naming the accepted ones), a
        drag model without viscosity or with a bad value (DragModel's message).
    TypeError
        ``curves`` of another type, or an entry that is neither a ForceCurve nor a path.
    FileNotFoundError
        A path that does not exist, a folder without curve files.

    Notes
    -----
    A file that cannot be read here (damaged, NaNs) becomes one task for the
    whole file, which fails on the worker with the reader's error, so the
    batch records it and goes on. Files are read with ``lazy=True``
    (:func:`afm_ehd.io.read_curves`): JPK maps curve by curve, here and on
    the workers (each task reads its own curve), so a map bigger than memory
    can be analysed, and one damaged curve of a JPK map is one failed task,
    the others go on.
    """
    return _curve_tasks(curves, kind, _options(kind, preprocess, drag, segment, fit))


def indentation_tasks(curves, model: str = "hertz", **options) -> list[Task]:
    """One :func:`~afm_ehd.analysis.indentation.fit_indentation` task per force curve.

    Parameters
    ----------
    curves : ForceMap, list of ForceCurve, or path(s)
        As for :func:`force_map_tasks` (in memory, shipped to the workers, or
        curve files and folders read by the workers).
    model : str
        Indentation law (``hertz``, ``sneddon_sphere``, ``cone``, ``pyramid``,
        ``jkr``, ``dmt``, ``dimitriadis``, ``exact_layer``,
        ``power_law_rheology`` or an alias of :data:`MODEL_ALIASES`).
    **options
        Keyword options of :func:`fit_indentation` (``radius`` [m], ``nu``,
        ``fit_range`` [m], ``segment``, ``values``, ...; not ``data``).

    Returns
    -------
    list of Task
        Kind ``indentation_fit``, with the parameters of :func:`force_map_tasks`.
        A stored record loads as a :class:`~afm_ehd.analysis.fitting.FitSummary`;
        the table has the fitted values, their ``_se``, ``redchi`` and ``nfev``.

    Raises
    ------
    ValueError
        An unknown model or option (naming the accepted ones).
    TypeError, FileNotFoundError
        As :func:`force_map_tasks`.
    """
    from ..analysis.indentation import MODEL_ALIASES, fit_indentation
    from ..physics.indentation import INDENTATION_LAWS

    known = sorted(set(INDENTATION_LAWS) | set(MODEL_ALIASES))
    if not isinstance(model, str) or model not in known:
        raise ValueError(f"model must be one of {known}, got {model!r}")
    fit = _bound_options(fit_indentation, options, ("data",), skip=2)
    if fit.get("fit_range") is not None:
        fit["fit_range"] = tuple(float(v) for v in fit["fit_range"])
    return _curve_tasks(curves, "indentation_fit", {"model": model, "fit": fit})


def _curve_tasks(curves, kind, opts) -> list[Task]:
    from ..measurements import ForceCurve, ForceMap

    if isinstance(curves, (str, os.PathLike, ForceCurve)):
        curves = [curves]
    if isinstance(curves, ForceMap):
        shape, items = curves.shape, list(curves)
    elif isinstance(curves, (list, tuple)):
        shape, items = None, list(curves)
    else:
        raise TypeError(f"curves must be a ForceMap, a list of ForceCurve or file paths, got {type(curves).__name__}")
    tasks = []
    if all(isinstance(c, ForceCurve) for c in items):
        for i, c in enumerate(items):
            inputs = {"info": c.info(), "columns": {k: c[k] for k in c.columns}}
            tasks.append(Task(kind, inputs, opts, c.name, _curve_params(c, i, shape)))
        return tasks
    for i, c in enumerate(items):
        if not isinstance(c, (str, os.PathLike)):
            raise TypeError(f"curves[{i}] must be a ForceCurve or a path, got {type(c).__name__} (do not mix the two)")
    from ..io import read_curves

    for path in _expand_paths(items):
        sha = _file_sha256(path)
        try:
            fmap = read_curves(path, lazy=True)  # a curve at a time in memory: only its grid position is kept
        except Exception:  # the worker reads it again and records the error
            params = {"index": -1, "name": os.path.basename(path), "grid_x": -1, "grid_y": -1, "x": math.nan,
                      "y": math.nan, "grid_nx": -1, "grid_ny": -1, "file": path}
            tasks.append(Task(kind, {"path": path, "sha256": sha, "index": -1}, opts, os.path.basename(path),
                              params))
            continue
        mine, readable = [], 0
        for i in range(len(fmap)):
            name = f"{os.path.basename(path)}[{i}]"
            try:
                params = {**_curve_params(fmap[i], i, fmap.shape), "file": path}
                readable += 1
            except Exception:  # a curve of a lazy map that cannot be read: its task fails on the worker, alone
                nx, ny = fmap.shape or (-1, -1)
                params = {"index": i, "name": name, "grid_x": -1, "grid_y": -1, "x": math.nan, "y": math.nan,
                          "grid_nx": nx, "grid_ny": ny, "file": path}
            mine.append(Task(kind, {"path": path, "sha256": sha, "index": i}, opts, name, params))
        if readable == 0:  # no curve readable (a one-curve file with a broken curve): one task, as an eager read
            params = {"index": -1, "name": os.path.basename(path), "grid_x": -1, "grid_y": -1, "x": math.nan,
                      "y": math.nan, "grid_nx": -1, "grid_ny": -1, "file": path}
            mine = [Task(kind, {"path": path, "sha256": sha, "index": -1}, opts, os.path.basename(path), params)]
        tasks += mine
    return tasks
