"""The planner's state space over the on-demand partition (DESIGN.md §11).

:func:`analyse_on_demand` is :func:`pfplan.pipeline.analyse` by the on-demand method: the
SPs reachable from the start are explored (:class:`~pfplan.on_demand.exploration.Exploration`),
and the CGraph, frontiers and transitions are the dense method's functions over them, so
the planner, the executor and the plan file see a :class:`~pfplan.state_space.StateSpace` as
always. Its ``states`` are those explored: the SPs connected to the start region (through
cells of non-empty label), each whole; a state the start cannot lead to is not among them.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from typing import Callable

from pfplan.fcl_scene import Scene, check_start
from pfplan.on_demand.exploration import Exploration, ExplorationStats
from pfplan.spec import Task
from pfplan.state_space import DenseStateSpace


class OnDemandStateSpace(DenseStateSpace):
    """:class:`~pfplan.state_space.DenseStateSpace`'s queries over the explored partition, with
    what the exploration cost (``stats``)."""

    def __init__(self, part, cgraph, fr, model, stats: ExplorationStats):
        super().__init__(part, cgraph, fr, model)
        self.stats = stats


def analyse_on_demand(task: Task, resolution: float | None = None, *,
                      on_stage: Callable[[str], None] | None = None):
    """The :class:`~pfplan.pipeline.Analysis` of a task by the on-demand method.

    Stages for ``on_stage``: ``contact space`` (discovery and exploration together: discovery
    samples as the exploration asks), ``partition`` (the PF-states), ``cgraph``, ``operators``,
    ``done``.

    Raises
    ------
    UnsupportedTaskError
        A rotational dof.
    GeometryError
        The start is inside an obstacle, or nothing can be touched near it.
    """
    from pfplan.pipeline import Analysis, graph_stages

    stage = on_stage or (lambda name: None)
    t0 = time.perf_counter()
    stage("contact space")
    scene = Scene.from_task(task)
    check_start(task, scene)
    ex = Exploration(task, scene, resolution)
    grid = ex.explore()
    t1 = time.perf_counter()
    stage("partition")
    part = ex.partition(grid)
    t2 = time.perf_counter()
    fr, cg, model, graph_times = graph_stages(part, stage)
    ex.stats.fcl_queries = scene.queries
    timings = dict(contact_space=t1 - t0, partition=t2 - t1, **graph_times)
    return Analysis(task=task, cs=part.cs, partition=part, frontiers=fr, cgraph=cg, model=model,
                    space=OnDemandStateSpace(part, cg, fr, model, ex.stats), timings=timings, method="on-demand",
                    explored=asdict(ex.stats))
