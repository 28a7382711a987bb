"""The planner's pipeline in one call: task -> contact space -> PF-states -> CGraph -> plan.

``analyse`` builds everything up to the transition model; ``solve`` plans on it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import networkx as nx

from pfplan.cgraph import Frontiers, build_cgraph, frontiers
from pfplan.contact_space import ContactSpace, build_contact_space
from pfplan.errors import UnknownStateError
from pfplan.geometry import Scene, check_start
from pfplan.operators import TransitionModel, build_transitions
from pfplan.pfstates import Partition, build_partition
from pfplan.planner import Solution, plan
from pfplan.spec import Task


@dataclass
class Analysis:
    """Everything the planner knows about a task."""

    task: Task
    cs: ContactSpace
    partition: Partition
    frontiers: Frontiers
    cgraph: nx.Graph
    model: TransitionModel
    timings: dict[str, float] = field(default_factory=dict)  #: seconds per stage


def analyse(task: Task, resolution: float | None = None) -> Analysis:
    """Build the contact space, the PF-states, the CGraph and the transition model.

    Raises
    ------
    GeometryError
        The start is inside an obstacle, or nothing can be touched in the workspace.
    """
    t = {}
    t0 = time.perf_counter()
    scene = Scene.from_task(task)
    check_start(task, scene)
    cs = build_contact_space(task, resolution, scene)
    t1 = time.perf_counter()
    part = build_partition(task, cs, resolution)
    t2 = time.perf_counter()
    fr = frontiers(part)
    cg = build_cgraph(part, fr)
    t3 = time.perf_counter()
    model = build_transitions(part, cg, fr)
    t4 = time.perf_counter()
    t.update(contact_space=t1 - t0, partition=t2 - t1, cgraph=t3 - t2, operators=t4 - t3)
    return Analysis(task=task, cs=cs, partition=part, frontiers=fr, cgraph=cg, model=model, timings=t)


def solve(an: Analysis, from_state: str | None = None) -> Solution:
    """Plan on an analysis, from the task's start or from one named state.

    Raises
    ------
    UnknownStateError
        ``from_state`` is not a PF-state of the task.
    NoPlanError
        No plan exists.
    """
    initial = None
    if from_state is not None:
        names = an.partition.names
        if from_state not in names:
            raise UnknownStateError(f"--from: unknown PF-state {from_state!r}; states: {' '.join(names)}")
        initial = [from_state]
    t0 = time.perf_counter()
    sol = plan(an.model, initial)
    an.timings["plan"] = time.perf_counter() - t0
    return sol
