"""Batches on many cores: sweeps of scenes and analysis of many recordings, resumable.

:func:`run_batch` runs a list of :class:`Task` on a dask.distributed cluster
(the ``parallel`` extra; a ``Client`` you pass, or a ``LocalCluster`` it
starts) or serially, writing every finished task to one append-only, checksummed
:class:`BatchStore` keyed by a hash of the task's inputs, so a killed run
resumes where it stopped. Task kinds are registered by name in
:data:`TASK_KINDS` (``simulate``, ``linear_response``, ``complex_modulus``,
and for force curves ``force_law`` and ``dlvo_fit``, see :func:`force_map_tasks`, and ``indentation_fit``,
see :func:`indentation_tasks`);
:func:`task_kind` adds one. :func:`map_grid` and :func:`plot_map` show a
force map's fitted parameter over its grid.
"""
from .curve_tasks import LawFit, force_map_tasks, indentation_tasks
from .maps import map_grid, plot_map
from .runner import BatchSummary, ClusterLostError, TaskTimeoutError, execute, local_cluster, run_batch
from .store import BatchStore, Damage, SalvageReport, StoreError, TaskRecord
from .sweep import replace_path, scene_grid
from .tasks import (TASK_KINDS, Task, TaskKind, canonical, linear_response_tasks, modulus_tasks, simulate_tasks,
                    task_key, task_kind)

__all__ = ["run_batch", "BatchSummary", "execute", "local_cluster", "BatchStore", "StoreError", "TaskRecord", "Damage",
           "SalvageReport", "TaskTimeoutError", "ClusterLostError", "scene_grid",
           "replace_path", "Task", "TaskKind", "TASK_KINDS", "task_kind", "task_key", "canonical",
           "simulate_tasks", "linear_response_tasks", "modulus_tasks", "force_map_tasks", "indentation_tasks", "LawFit",
           "map_grid", "plot_map"]
