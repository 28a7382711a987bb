"""The planner's pipeline in one call: task -> contact space -> PF-states -> CGraph -> plan.

``analyse`` builds everything up to the transition model; ``solve`` plans on it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import networkx as nx

import numpy as np

from pfplan.cgraph import Frontiers, build_cgraph, frontiers
from pfplan.contact_sampling import build_contact_space
from pfplan.contact_space import ContactSpace
from pfplan.errors import UnknownStateError, UnsupportedTaskError
from pfplan.fcl_scene import Scene, check_start
from pfplan.operators import TransitionModel, build_transitions
from pfplan.partition_build import build_partition
from pfplan.pfstates import Partition
from pfplan.planner import plan
from pfplan.solution import Solution
from pfplan.spec import Task
from pfplan.state_space import DenseStateSpace, StateSpace


@dataclass
class Analysis:
    """Everything the planner knows about a task."""

    task: Task
    cs: ContactSpace
    partition: Partition
    frontiers: Frontiers
    cgraph: nx.Graph
    model: TransitionModel
    space: StateSpace  #: what the planner and the executor see of the states above
    timings: dict[str, float] = field(default_factory=dict)  #: seconds per stage
    method: str = "dense"  #: how the PF-states were found: ``dense`` or ``on-demand`` (DESIGN.md §11)
    #: on-demand: what the exploration cost (:class:`pfplan.on_demand.exploration.ExplorationStats`)
    explored: dict | None = None


#: the dense method refuses grids of more measured-configuration cells than this
MAX_CELLS = 2_000_000


def _grid_cells(task: Task, resolution: float | None) -> int:
    res = resolution if resolution is not None else task.planning.resolution
    span = np.array([hi - lo for lo, hi in task.workspace])
    return int(np.prod(np.ceil(span / (res * np.asarray(task.uncertainty.position)))))


def planning_method(task: Task, resolution: float | None = None) -> str:
    """The method ``planning.method`` chooses: ``dense`` or ``on-demand`` (``auto``: dense up to
    3 dofs where the grid has at most :data:`MAX_CELLS` cells, on-demand beyond)."""
    method = task.planning.method
    if method != "auto":
        return method
    return "dense" if task.n <= 3 and _grid_cells(task, resolution) <= MAX_CELLS else "on-demand"


def check_supported(task: Task, resolution: float | None = None) -> None:
    """Refuse, with the reason, a task the chosen method cannot handle.

    Raises
    ------
    UnsupportedTaskError
        Dense: more than 3 dofs, or a grid too large. On-demand: rotational dofs other than
        two translations and one turn (:mod:`pfplan.on_demand.slices`) or all six
        (:mod:`pfplan.on_demand.six_dof`), a mesh or cylinder part (a C-obstacle that
        is not one convex polytope per part), or a grid too large (the explored cells are kept
        on the dense method's grid; in six dofs a grid of cell 2 U).
    """
    if planning_method(task, resolution) == "on-demand" and task.n == 6:
        from pfplan.on_demand.six_dof import CELL_IN_U, check_six_dof

        check_six_dof(task)
        cells = _grid_cells(task, CELL_IN_U)
        if cells > MAX_CELLS:
            raise UnsupportedTaskError(f"workspace: the six-dof grid (cell {CELL_IN_U} U) has {cells:,} cells (at most "
                                       f"{MAX_CELLS:,}); use a smaller workspace")
        return
    if planning_method(task, resolution) == "on-demand":
        if any(task.rotational) and (task.n != 3 or sum(task.rotational) != 1):
            raise UnsupportedTaskError(f"dofs: {task.n} dofs ({', '.join(task.dofs)}) with a rotation; on-demand "
                                       "(DESIGN.md section 11) handles "
                                       "rotations as two translations and one turn, or all six dofs, only so far "
                                       "(pfplan/on_demand/slices.py, pfplan/on_demand/six_dof.py)")
        curved = [p.name for p in (task.moving, *task.environment) if p.shape not in ("box", "convex")]
        if curved:
            raise UnsupportedTaskError(f"planning.method: on-demand handles box and convex parts only so far "
                                       f"({', '.join(curved)}: a mesh or cylinder); use dense")
    elif task.n > 3:
        raise UnsupportedTaskError(f"dofs: {task.n} dofs; the dense partition (planning.method: dense) handles "
                                   "up to 3")
    res = resolution if resolution is not None else task.planning.resolution
    cells = _grid_cells(task, resolution)
    if cells > MAX_CELLS:
        raise UnsupportedTaskError(f"planning.resolution: {res} gives a grid of {cells:,} cells (at most "
                                   f"{MAX_CELLS:,}); use a coarser resolution or a smaller workspace")


def analyse(task: Task, resolution: float | None = None, *,
            on_stage: Callable[[str], None] | None = None) -> Analysis:
    """Build the contact space, the PF-states, the CGraph and the transition model.

    By the method of ``planning.method`` (:func:`planning_method`): dense here, on-demand in
    :func:`pfplan.on_demand.space.analyse_on_demand`.

    ``on_stage(name)`` is called as each stage starts (``contact space``, ``partition``,
    ``cgraph``, ``operators``) and with ``done`` at the end, for a progress display.
    :func:`pfplan.cache.analyse_cached` is the same through the on-disk cache.

    Raises
    ------
    UnsupportedTaskError
        See :func:`check_supported`.
    GeometryError
        The start is inside an obstacle, or nothing can be touched in the workspace.
    """
    check_supported(task, resolution)
    if planning_method(task, resolution) == "on-demand" and task.n == 6:
        from pfplan.on_demand.six_dof import analyse_six_dof

        return analyse_six_dof(task, on_stage=on_stage)
    if planning_method(task, resolution) == "on-demand":
        from pfplan.on_demand.space import analyse_on_demand

        return analyse_on_demand(task, resolution, on_stage=on_stage)
    stage = on_stage or (lambda name: None)
    t = {}
    t0 = time.perf_counter()
    stage("contact space")
    scene = Scene.from_task(task)
    check_start(task, scene)
    cs = build_contact_space(task, resolution, scene)
    t1 = time.perf_counter()
    stage("partition")
    part = build_partition(task, cs, resolution)
    t2 = time.perf_counter()
    fr, cg, model, graph_times = graph_stages(part, stage)
    t.update(contact_space=t1 - t0, partition=t2 - t1, **graph_times)
    return Analysis(task=task, cs=cs, partition=part, frontiers=fr, cgraph=cg, model=model,
                    space=DenseStateSpace(part, cg, fr, model), timings=t)


def graph_stages(part: Partition, stage: Callable[[str], None], *, frontiers_of: Callable = frontiers,
                 exits_of: Callable | None = None) -> tuple:
    """The stages after the partition, the same for every method: the frontiers and the CGraph, then
    the operators' transition model; returns ``(frontiers, cgraph, model, timings)``.

    ``frontiers_of(part)`` finds the frontiers (default :func:`pfplan.cgraph.frontiers`);
    ``exits_of(part)``, when given, the workspace faces each SP may leave by
    (:func:`pfplan.operators.build_transitions`'s ``boundary``; default every face it touches)."""
    t0 = time.perf_counter()
    stage("cgraph")
    fr = frontiers_of(part)
    cg = build_cgraph(part, fr)
    t1 = time.perf_counter()
    stage("operators")
    model = build_transitions(part, cg, fr, boundary=None if exits_of is None else exits_of(part))
    t2 = time.perf_counter()
    stage("done")
    return fr, cg, model, dict(cgraph=t1 - t0, operators=t2 - t1)


def solve(an: Analysis, from_state: str | None = None, forbid: dict | None = None) -> Solution:
    """Plan on an analysis, from the task's start or from one named state.

    ``forbid`` maps states to directions (``(M,)`` bool) their operators may not hold (the
    executor's escape from a loop met at run time).

    Raises
    ------
    UnknownStateError
        ``from_state`` is not a PF-state of the task.
    NoPlanError
        No plan exists.
    """
    initial = None
    if from_state is not None:
        names = [s.name for s in an.space.states]
        if from_state not in names:
            raise UnknownStateError(f"--from: unknown PF-state {from_state!r}; states: {' '.join(names)}")
        initial = [from_state]
    t0 = time.perf_counter()
    sol = plan(an.space, initial, forbid=forbid)
    an.timings["plan"] = time.perf_counter() - t0
    return sol
