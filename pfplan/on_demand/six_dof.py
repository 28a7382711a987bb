"""PF-states of a six-dof task on demand (DESIGN.md §3, §11): merged labels, cones from the contacts met.

The stages, each the existing one where it can be:

1. **Labels.** :func:`pfplan.on_demand.rotation_explore.explore` labels the cells reachable from the
   start by rotation slices (feature-pair hypotheses, labels as sets), and
   :func:`pfplan.on_demand.merged_labels.merge` re-labels them at :data:`LEVEL` (``parts``: a
   hypothesis is the set of environment parts touched). With three walls (the cube in the corner)
   that is at most 7 contact hypotheses, so the labels fit the dense pipeline's bit masks.
2. **Contacts of a hypothesis.** Its basic contacts are the vertex contacts
   (:func:`~pfplan.on_demand.merged_labels.vertex_contacts`) of every feature-pair hypothesis it merges,
   over the explored grid: the *surfaces* of the :class:`~pfplan.contact_space.ContactSpace` (named by
   :func:`~pfplan.on_demand.merged_labels.surface_name`, beyond 26 if need be). A hypothesis is then the
   formation of all its contacts: its normals at ``q`` (one row per contact, ``J(q)^T n`` scaled by
   ``scale_length``) span the cone of every wrench its contacts can give, and the damper motion of the
   operators (:mod:`pfplan.operators`) keeps all of them (the part flush on each part it touches: the
   method's approximation of a single corner's contact, which could also turn).
3. **Force states.** An SP's cone of hypothesis ``h`` (:meth:`~pfplan.on_demand.six_dof_space.SixDofContactSpace.normals_over`) is spanned
   by the normals, at the corners of the SP's cells' bounding box widened by U, of the contacts of
   ``h`` that the SP's own feature-pair labels hold. The candidate directions are those of
   :func:`pfplan.on_demand.local_directions.local_directions` (normals, sums, tangents, the goal
   direction, a coarse sphere), not a dense 5-sphere; force regions are the connected runs of one force
   label over them (:func:`pfplan.force_regions.force_regions`, sampled).
4. **CGraph and operators**: the dense method's (:func:`pfplan.pipeline.graph_stages`). The hypotheses
   carry no configuration samples, so the frontier bisection keeps each frontier point at the lower
   cell's centre and the frontier normals are fitted to those (:mod:`pfplan.cgraph`).

Goals by ``goal.contacts`` and ``goal.region``: a region is decided on the hypotheses' pieces in the
rotation slices of each SP's cells (:mod:`pfplan.on_demand.six_dof_goals`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields
from typing import Callable

import networkx as nx
import numpy as np

from pfplan.cgraph import Frontiers, small_sps, sp_faces
from pfplan.errors import UnsupportedTaskError
from pfplan.fcl_scene import Scene, check_start
from pfplan.nominal import toward_goal_parts
from pfplan.on_demand.local_directions import local_directions
from pfplan.on_demand.merged_labels import merge
from pfplan.on_demand.rotation_explore import LabelGrid, explore
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.on_demand.six_dof_goals import six_dof_goal_rule
from pfplan.on_demand.six_dof_space import SixDofPartition, contact_space, label_grid, named_by_parts
from pfplan.partition_build import measurement_grid, partition_from_labels
from pfplan.pfstates import Partition
from pfplan.spec import Task
from pfplan.state_space import start_sps

#: the merge level the planner works at (:data:`pfplan.on_demand.merged_labels.LEVELS`)
LEVEL = "parts"
#: the grid cell of the six-dof method in every dof, in U (``planning.resolution`` is not used: at
#: the dense method's fractions of U a six-dof grid has 10^7-10^9 cells, and the exploration labels
#: free space too)
CELL_IN_U = 2.0
#: shared cell faces that make two SPs contiguous when the usual two (:data:`pfplan.cgraph.MIN_FACES`) leave
#: no goal state in the start's CGraph component: where the free space is one 2 U cell across (a hole of
#: 0.17 mm clearance under U = 0.5 mm) the SPs down the hole meet one face at a time, and square-peg-005 of
#: the six-dof family (seed 1, an unchamfered hole) had its mouth and its hole in two components and was
#: refused. Not for every task: with one face everywhere square-peg-001's hybrid trials fell from 14 to 7 of
#: 15 (left the workspace from the rim states), so a task whose start already meets its goal keeps two.
FRONTIER_FACES = 1
#: slices per grid cell along each rotation dof (at 2 U a cell, slices U apart: 3 per dof in a box)
SUB = 2
#: about how many directions the coarse sphere of the candidate set has
COARSE = 256


@dataclass
class SixDofStats:
    """What the six-dof exploration cost and found."""

    cells: int = 0  #: grid cells labelled
    grid_cells: int = 0
    waves: int = 0
    slices: int = 0  #: rotation slices built
    pair_hypotheses: int = 0  #: feature-pair hypotheses met
    pair_labels: int = 0  #: distinct feature-pair labels
    hypotheses: int = 0  #: merged hypotheses met (free not counted)
    surfaces: int = 0  #: basic (vertex) contacts of the merged hypotheses
    merged_labels: int = 0
    directions: int = 0  #: candidate directions
    fcl_queries: int = 0
    lp_solves: int = 0
    blocks: int = 0


def check_six_dof(task: Task) -> None:
    """Refuse what this method cannot do yet.

    Raises
    ------
    UnsupportedTaskError
        Not all six dofs, or a part other than a box or a convex polytope.
    """
    if task.n != 6:
        raise UnsupportedTaskError(f"dofs: {list(task.dofs)}; the six-dof method needs all six")
    curved = [p.name for p in (task.moving, *task.environment) if p.shape not in ("box", "convex")]
    if curved:
        raise UnsupportedTaskError(f"planning.method: on-demand in six dofs handles box and convex parts only "
                                   f"({', '.join(curved)})")


def goal_direction(task: Task) -> np.ndarray:
    """(6,) scaled unit direction from the start towards the goal parts (their nearest points, translations
    only: :func:`pfplan.nominal.toward_goal_parts`); straight down when the start lies in every goal part's box."""
    d = toward_goal_parts(task)
    return d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.r_[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]


def explore_six_dof(task: Task, scene: Scene, resolution: float = CELL_IN_U, sub: int = SUB) -> tuple:
    """Label the cells reachable from the start by rotation slices: ``(slices, pairs, origin, cell)``
    (the model, the feature-pair :class:`LabelGrid`, the grid's cell 0 centre and cell size).

    Raises
    ------
    UnsupportedTaskError
        :func:`check_six_dof`.
    """
    check_six_dof(task)
    origin, cell, shape = measurement_grid(task, resolution)
    slices = RotationSlices(task, scene.polytopes, origin, cell, sub=sub)
    pairs = explore(slices, scene, origin, cell, shape)
    return slices, pairs, origin, cell


def partition_six_dof(task: Task, scene: Scene, slices: RotationSlices, pairs: LabelGrid, origin: np.ndarray,
                      cell: np.ndarray, level: str = LEVEL) -> tuple[Partition, SixDofStats]:
    """Merge explored labels at ``level`` and build their PF-states (module docstring, stages 1-3).

    Raises
    ------
    UnsupportedTaskError
        More merged hypotheses than the partition's 62-bit labels hold.
    """
    merged = merge(pairs, slices.keys, level, slices.moving, slices.env)
    used = {j for lab in merged.grid.labels[1:] for j in lab}
    if len(used) > 62:
        raise UnsupportedTaskError(f"planning.method: on-demand met {len(used)} contact hypotheses at merge level "
                                   f"{level!r} in six dofs; the partition's labels hold at most 62")
    cs = contact_space(task, scene, slices, pairs, merged, origin, cell)
    label = label_grid(merged, cs)
    forms = [h.normals for h in cs.hypotheses[1:]]
    dirs = local_directions(forms, goal_direction(task), coarse=COARSE)
    dense = named_by_parts(partition_from_labels(task, cs, label, origin, cell, dirs, goal_rule_of=six_dof_goal_rule))
    part = SixDofPartition(**{f.name: getattr(dense, f.name) for f in fields(dense) if f.init})
    stats = SixDofStats(cells=int(np.sum(pairs.ids >= 0)), grid_cells=int(pairs.ids.size), waves=pairs.waves,
                        slices=slices.slices_built, pair_hypotheses=len(slices.keys), pair_labels=len(pairs.labels) - 1,
                        hypotheses=len(used), surfaces=len(cs.surfaces), merged_labels=len(merged.grid.labels) - 1,
                        directions=len(part.dirs), fcl_queries=scene.queries)
    return part, stats


def frontiers_on_faces(part: Partition) -> Frontiers:
    """The SP frontiers of a six-dof partition from the grid alone: which SPs share cell faces, and as the
    frontier normals of each pair the distinct axis directions (scaled, from ``p`` into ``c``) of their
    shared faces. The dense method's fit of a hyperplane to the frontier points
    (:func:`pfplan.cgraph.frontiers`) needs a neighbourhood search and an SVD per face, too slow for the
    tens of thousands of faces of a six-dof grid; the axis normals are coarser (more normals, so the
    rules that ask for some normal with ``delta . n >= 0`` admit more successors, never fewer). One shared
    face makes a frontier when two leave the start apart from the goal (:data:`FRONTIER_FACES`), and, as on
    the dense grids (:func:`pfplan.cgraph.small_sps`), next to an SP of one cell: it shares one face with each
    neighbour, so asked two it was an island whose states lead only to each other (seed 2 of the six-dof
    family: square-peg-006 refused from such a start state, ``acdO_5``; square-peg-005's ``abcdO_14`` and
    square-peg-007's ``abcdC`` met at run time and not re-planned, ``replan failed``)."""
    grid = part.sp_grid
    n = grid.ndim
    faces: dict = {}
    axes: dict = {}
    for ax, lo, hi, diff in sp_faces(grid):
        pairs, counts = np.unique(np.stack([lo[diff], hi[diff]], axis=1), axis=0, return_counts=True)
        for (p, c), k in zip(pairs.tolist(), counts.tolist()):
            key = (min(p, c), max(p, c))
            faces[key] = faces.get(key, 0) + k
            e = np.eye(n)[ax] * (1.0 if p < c else -1.0)  # from the lower index into the higher
            axes.setdefault(key, set()).add(tuple(e))
    normals = {}
    for (p, c), es in axes.items():
        nr = np.array(sorted(es))
        normals[(p, c)], normals[(c, p)] = nr, -nr
    fr = Frontiers(faces=faces, normals=normals, small=small_sps(grid))
    if not start_meets_goal(part, fr):
        fr.min_faces = FRONTIER_FACES
    return fr


def start_meets_goal(part: Partition, fr: Frontiers) -> bool:
    """Whether an SP holding a goal state is in the start SPs' component of the SP adjacency ``fr``
    (the CGraph's components: an SP's states are contiguous with its null state, and the null states
    of adjacent SPs with each other)."""
    adjacency = nx.Graph(pc for pc in fr.faces if fr.adjacent(*pc))
    adjacency.add_nodes_from(start_sps(part))
    reached = set().union(*(nx.node_connected_component(adjacency, p) for p in start_sps(part)))
    return any(s.goal and s.sp in reached for s in part.states)


def exit_normals(part: Partition, oracle) -> dict[int, np.ndarray]:
    """Per SP the outward normals of the workspace faces it may leave by: a face of the grid it touches
    where some of its cells on that face, moved just past the face, is in free space (FCL). A face
    behind which lies only the C-obstacle (the grid's first layer at the corner's walls, where a coarse
    cell's box still reaches the contact) cannot be crossed, so it is no exit."""
    ws = np.asarray(part.task.workspace, dtype=float)
    g = part.sp_grid
    n = g.ndim
    out: dict[int, list] = {}
    for ax in range(n):
        for side, layer in ((-1, 0), (1, g.shape[ax] - 1)):
            face = np.take(g, layer, axis=ax)
            for sp in np.unique(face[face >= 0]):
                idx = np.argwhere(face == sp)
                full = np.insert(idx, ax, layer, axis=1)
                Q = part.origin + full * part.cell
                Q[:, ax] = ws[ax, 0 if side < 0 else 1] + side * 1e-6
                if not np.all(oracle.colliding_many(Q)):
                    e = np.zeros(n)
                    e[ax] = side
                    out.setdefault(int(sp), []).append(e)
    return {k: np.asarray(v) for k, v in out.items()}


def graph_stages_six_dof(part: Partition, stage: Callable[[str], None]) -> tuple:
    """:func:`pfplan.pipeline.graph_stages` with the frontiers of :func:`frontiers_on_faces` and the
    workspace exits of :func:`exit_normals`."""
    from pfplan.pipeline import graph_stages

    return graph_stages(part, stage, frontiers_of=frontiers_on_faces,
                        exits_of=lambda p: exit_normals(p, p.cs.oracle))


def analyse_six_dof(task: Task, resolution: float = CELL_IN_U, *, on_stage: Callable[[str], None] | None = None):
    """The :class:`~pfplan.pipeline.Analysis` of a six-dof task by the on-demand method (module docstring);
    ``resolution``: the grid cell in U (:data:`CELL_IN_U`)."""
    from dataclasses import asdict

    from pfplan.on_demand.space import OnDemandStateSpace
    from pfplan.pipeline import Analysis

    stage = on_stage or (lambda name: None)
    t0 = time.perf_counter()
    stage("contact space")
    scene = Scene.from_task(task)
    check_start(task, scene)
    slices, pairs, origin, cell = explore_six_dof(task, scene, resolution)
    part, stats = partition_six_dof(task, scene, slices, pairs, origin, cell)
    t1 = time.perf_counter()
    stage("partition")
    fr, cg, model, graph_times = graph_stages_six_dof(part, stage)
    stats.fcl_queries = scene.queries
    timings = dict(contact_space=t1 - t0, partition=0.0, **graph_times)
    return Analysis(task=task, cs=part.cs, partition=part, frontiers=fr, cgraph=cg, model=model,
                    space=OnDemandStateSpace(part, cg, fr, model, stats), timings=timings, method="on-demand",
                    explored=asdict(stats))
