"""Scenes for a parameter sweep: a grid (or a list) of variations of one scene."""
from __future__ import annotations

import dataclasses
import itertools
import numbers
import warnings
from collections.abc import Mapping

import numpy as np

from ..physics._checks import shown as _shown
from ..scene import ModelValidityWarning, Scene

__all__ = ["scene_grid", "replace_path"]


def scene_grid(base: Scene, axes: Mapping, *, mode: str = "product", quiet: bool = False) -> list:
    """Variations of ``base``: one scene per point of a grid of parameter values.

    Parameters
    ----------
    base : Scene
        The scene whose parameters are varied.
    axes : mapping path -> sequence of values
        Dotted paths into the scene, e.g. ``"wall.youngs_modulus"`` [Pa],
        ``"motion.frequency"`` [Hz], ``"probe.radius"`` [m],
        ``"surface_forces.van_der_waals.hamaker"`` [J] (a law by its name), or
        a whole component (``"wall"`` with wall objects as values).
    mode : {"product", "zip"}
        Every combination of the axes' values, or the i-th values of all
        axes together (axes of equal length).
    quiet : bool
        Silence :class:`ModelValidityWarning` while the scenes are built.

    Returns
    -------
    list of (dict, Scene)
        The parameter values of each point (objects by their ``repr``) and
        its scene, in grid order (last axis fastest); the input of
        :func:`simulate_tasks` and :func:`linear_response_tasks`.

    Raises
    ------
    ValueError
        An unknown path or mode, unequal axes in ``"zip"`` mode, or a value
        the scene rejects (the scene's own message, prefixed by the path).
    """
    if not isinstance(base, Scene):
        raise TypeError(f"base must be a Scene, got {type(base).__name__}")
    if not isinstance(axes, Mapping) or not axes:
        raise ValueError(f"axes must be a non-empty mapping path -> values, got {_shown(axes)}")
    if mode not in ("product", "zip"):
        raise ValueError(f"mode must be 'product' or 'zip', got {_shown(mode)}")
    names = list(axes)
    values = []
    for name in names:
        v = axes[name]
        v = list(np.asarray(v).ravel()) if isinstance(v, np.ndarray) else list(v)
        if not v:
            raise ValueError(f"axis {_shown(name)} has no values")
        values.append(v)
    if mode == "zip":
        if len({len(v) for v in values}) != 1:
            raise ValueError(f"mode 'zip' needs axes of equal length, got {dict(zip(names, map(len, values)))}")
        points = list(zip(*values))
    else:
        points = list(itertools.product(*values))
    out = []
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore", ModelValidityWarning)
        for point in points:
            scene = base
            for name, value in zip(names, point):
                try:
                    scene = replace_path(scene, name, value)
                except (TypeError, ValueError) as exc:
                    raise type(exc)(f"{name} = {_shown(value)}: {exc}") from None
            out.append(({n: _scalar(v) for n, v in zip(names, point)}, scene))
    return out


def _scalar(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        return float(v)
    return v if isinstance(v, str) else repr(v)


def replace_path(obj, path: str, value):
    """``obj`` with the attribute at dotted ``path`` replaced (frozen dataclasses are rebuilt and re-validated).

    ``surface_forces.<law name>.<field>`` addresses a field of the scene's
    surface-force law of that name.
    """
    head, _, rest = path.partition(".")
    if head == "surface_forces" and rest and dataclasses.is_dataclass(obj):
        name, _, field_path = rest.partition(".")
        laws = list(obj.surface_forces)
        hits = [i for i, law in enumerate(laws) if law.name == name]
        if not hits:
            raise ValueError(f"sweep path {_shown(path)}: the scene has no surface force {_shown(name)} "
                             f"(it has {[law.name for law in laws]})")
        i = hits[0]
        laws[i] = replace_path(laws[i], field_path, value) if field_path else value
        return dataclasses.replace(obj, surface_forces=tuple(laws))
    if not dataclasses.is_dataclass(obj) or head not in {f.name for f in dataclasses.fields(obj)}:
        fields = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
        raise ValueError(f"sweep path {_shown(path)}: {type(obj).__name__} has no field {_shown(head)} (fields: {fields})")
    new = replace_path(getattr(obj, head), rest, value) if rest else value
    return dataclasses.replace(obj, **{head: new})
