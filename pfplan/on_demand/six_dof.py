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
3. **Force states.** An SP's cone of hypothesis ``h`` (:meth:`SixDofContactSpace.normals_over`) is spanned
   by the normals, at the corners of the SP's cells' bounding box widened by U, of the contacts of
   ``h`` that the SP's own feature-pair labels hold. The candidate directions are those of
   :func:`pfplan.on_demand.local_directions.local_directions` (normals, sums, tangents, the goal
   direction, a coarse sphere), not a dense 5-sphere; force regions are the connected runs of one force
   label over them (:func:`pfplan.force_regions.force_regions`, sampled).
4. **CGraph and operators**: the dense method's (:func:`pfplan.pipeline.graph_stages`). The hypotheses
   carry no configuration samples, so the frontier bisection keeps each frontier point at the lower
   cell's centre and the frontier normals are fitted to those (:mod:`pfplan.cgraph`).

Goals by ``goal.contacts`` only (a ``goal.region`` needs samples of ``C_h``: refused).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields, replace
from itertools import product
from typing import Callable

import numpy as np

from pfplan.cgraph import Frontiers, build_cgraph
from pfplan.arrays import getvector
from pfplan.cones import angle_to_cone, project_cone
from pfplan.contact_space import FREE, ContactSpace, Hypothesis, Surface
from pfplan.errors import UnsupportedTaskError
from pfplan.fcl_scene import Scene, check_start
from pfplan.features import MOVING, BasicContact
from pfplan.geometry import dof_scales
from pfplan.on_demand.local_directions import local_directions
from pfplan.on_demand.merged_labels import MergedLabels, merge, merged_contacts, surface_name, vertex_contacts
from pfplan.on_demand.rotation_explore import LabelGrid, explore
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.operators import build_transitions
from pfplan.naming import unique_names
from pfplan.pfstates import Partition, PFState, measurement_grid, partition_from_labels
from pfplan.spec import Task

#: the merge level the planner works at (:data:`pfplan.on_demand.merged_labels.LEVELS`)
LEVEL = "parts"
#: the grid cell of the six-dof method in every dof, in U (``planning.resolution`` is not used: at
#: the dense method's fractions of U a six-dof grid has 10^7-10^9 cells, and the exploration labels
#: free space too)
CELL_IN_U = 2.0
#: slices per grid cell along each rotation dof (at 2 U a cell, slices U apart: 3 per dof in a box)
SUB = 2
#: about how many directions the coarse sphere of the candidate set has
COARSE = 256


@dataclass(frozen=True)
class SixDofContactSpace(ContactSpace):
    """A :class:`ContactSpace` over merged six-dof labels (module docstring)."""

    slices: RotationSlices | None = field(default=None, repr=False, compare=False)
    merged: MergedLabels | None = field(default=None, repr=False, compare=False)
    #: merged hypothesis index -> its hypothesis index here (free is 0)
    index_of: dict = field(default_factory=dict, repr=False, compare=False)
    #: per hypothesis here: feature-pair hypothesis index -> positions (in its ``contacts``) of its vertex contacts
    rows_of_pair: tuple = field(default=(), repr=False, compare=False)
    pair_grid: np.ndarray | None = field(default=None, repr=False, compare=False)  #: feature-pair label ids per cell
    pair_labels: list = field(default_factory=list, repr=False, compare=False)
    origin: np.ndarray | None = field(default=None, repr=False, compare=False)
    cell: np.ndarray | None = field(default=None, repr=False, compare=False)

    def labels(self, q_hat: np.ndarray, free_mask: np.ndarray | None = None) -> np.ndarray:
        """SP label bit masks (bit 0 free, bit ``j`` hypothesis ``j``) of measured configurations (k, 6), from
        the slices (feature-pair hypotheses first met here, not merged into a hypothesis of the
        partition, are left out)."""
        q_hat = np.atleast_2d(np.asarray(q_hat, dtype=float))
        hit = self.slices.labels(q_hat)
        out = np.zeros(len(q_hat), dtype=np.int64)
        for h in np.flatnonzero(hit.any(axis=0)):
            name = merged_contacts(self.slices.keys[h], self.merged.level, self.slices.moving, self.slices.env)
            j = self._merged_index.get(name)
            if j is not None:
                out |= hit[:, h].astype(np.int64) << self.index_of[j]
        if free_mask is None:
            free_mask = ~self.oracle.colliding_many(q_hat)
        return out | ((out != 0) | free_mask).astype(np.int64)

    @property
    def _merged_index(self) -> dict:
        return {name: j for j, name in enumerate(self.merged.hypotheses)}

    def label_margin(self, q_hat: np.ndarray) -> tuple[int, float]:
        """:meth:`labels` of one configuration; no margin is certified (0)."""
        return int(self.labels(np.asarray(q_hat, dtype=float)[None])[0]), 0.0

    def normals_near(self, h: int, q_hat: np.ndarray) -> np.ndarray:
        """(m, 6) the normals of all of ``h``'s contacts at ``q_hat`` (one row per surface of ``h``)."""
        hyp = self.hypotheses[h]
        return hyp.normals if hyp.is_free else hyp.normals_at(np.asarray(q_hat, dtype=float))

    def normals_over(self, h: int, q_hats: np.ndarray, cell: np.ndarray, lattice=None) -> np.ndarray:
        """(m, 6) generators of ``h``'s cone over the cells centred at ``q_hats`` (module docstring, 3)."""
        hyp = self.hypotheses[h]
        if hyp.is_free:
            return hyp.normals
        q_hats = np.atleast_2d(np.asarray(q_hats, dtype=float))
        k = np.round((q_hats - self.origin) / self.cell).astype(int)
        ids = np.unique(self.pair_grid[tuple(k.T)])
        rows: set = set()
        for i in ids[ids > 0]:
            for p in self.pair_labels[i]:
                rows |= set(self.rows_of_pair[h].get(int(p), ()))
        if not rows:
            rows = set(range(len(hyp.contacts)))
        lo = q_hats.min(axis=0) - 0.5 * cell - self.U
        hi = q_hats.max(axis=0) + 0.5 * cell + self.U
        corners = np.array([np.where(c, hi, lo) for c in product((False, True), repeat=len(lo))])
        G = np.vstack([[hyp.contacts[r].normal_at(q) for r in sorted(rows)] for q in corners])
        G = np.round(G, 3)
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        return extreme_rays(np.unique(G, axis=0))


def extreme_rays(G: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """The rows of ``G`` (k, n) that are not in the cone of the others (the same cone, fewer generators).

    >>> extreme_rays(np.array([[1.0, 0.0], [0.0, 1.0], [0.6, 0.8]])).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    keep = np.ones(len(G), bool)
    for i in range(len(G)):
        others = G[keep & (np.arange(len(G)) != i)]
        if len(others) and np.linalg.norm(project_cone(G[i], others) - G[i]) <= tol:
            keep[i] = False
    return G[keep]


@dataclass
class SixDofPartition(Partition):
    """A :class:`~pfplan.pfstates.Partition` whose force states are told apart by the force label itself.

    The dense method takes the force state of the candidate direction nearest a measured force; with a
    few hundred directions on the 5-sphere the nearest may lie tens of degrees off and in another
    region. Here the force label of the measured direction is computed from the SP's cones (the
    generators its force regions were made of, :meth:`SixDofContactSpace.normals_over`), and the state
    is the SP's force state of that label (of several, the one holding the nearest candidate among
    theirs); a label no force state has falls back to the nearest candidate.
    """

    _cones: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def cones(self, sp: int) -> dict:
        """Hypothesis -> (k, 6) generators of its cone in SP ``sp`` (contact hypotheses of its label)."""
        if sp not in self._cones:
            q = self.sp_cells(sp)
            self._cones[sp] = {h: self.cs.normals_over(h, q, self.cell) for h in self.sps[sp].hypotheses if h != 0}
        return self._cones[sp]

    def classify(self, q_hat: np.ndarray, f_hat: np.ndarray, exact: bool = False) -> PFState | None:
        q_hat = getvector(q_hat, self.task.n, "measured configuration")
        f_hat = getvector(f_hat, self.task.n, "measured force")
        mag = float(np.linalg.norm(f_hat))
        if mag <= self.task.uncertainty.force_magnitude:
            return super().classify(q_hat, f_hat, exact)
        sp = None if exact else self._interior_sp(q_hat)
        if sp is None:
            sp = self.sp_of(q_hat)
        if sp is None:
            return None
        d = f_hat / mag
        mu_angle = float(np.arctan(self.task.friction))
        label = frozenset(h for h, g in self.cones(sp).items()
                          if max(0.0, float(angle_to_cone(d[None], g)[0]) - mu_angle) <= self.task.uncertainty.force_angle)
        same = [st for st in self.states if st.sp == sp and not st.null_force and frozenset(st.hypotheses) == label]
        if not same:
            return super().classify(q_hat, f_hat, exact)
        if len(same) == 1:
            return same[0]
        best = max(same, key=lambda st: float(np.max(self.dirs.vectors[st.directions] @ d)))
        return best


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
        Not all six dofs, a part other than a box or a convex polytope, or a ``goal.region``.
    """
    if task.n != 6:
        raise UnsupportedTaskError(f"dofs: {list(task.dofs)}; the six-dof method needs all six")
    curved = [p.name for p in (task.moving, *task.environment) if p.shape not in ("box", "convex")]
    if curved:
        raise UnsupportedTaskError(f"planning.method: on-demand in six dofs handles box and convex parts only "
                                   f"({', '.join(curved)})")
    if task.goal.region is not None:
        raise UnsupportedTaskError("goal.region: a goal region in six dofs is not supported yet (the merged "
                                   "hypotheses carry no samples of their sets); goal.contacts is")


def contact_space(task: Task, scene: Scene, slices: RotationSlices, pairs: LabelGrid, merged: MergedLabels,
                  origin: np.ndarray, cell: np.ndarray) -> SixDofContactSpace:
    """The :class:`SixDofContactSpace` of merged labels (the hypotheses met in a label, in order)."""
    used = sorted({j for lab in merged.grid.labels[1:] for j in lab})
    scales = dof_scales(task)
    q0 = np.asarray(task.start.configuration, dtype=float)
    q_mid = np.r_[q0[:3], np.zeros(3)]
    contacts: dict = {}  # vertex contact key -> surface index
    built: list = []
    hyps = [Hypothesis(name=FREE, surfaces=(), points=np.zeros((0, 6)), normals=np.zeros((0, 6)))]
    index_of, rows_of_pair = {}, [{}]
    for j in used:
        members = np.flatnonzero(merged.of_pair == j)
        keys, per_pair = [], {}
        for p in members:
            vk = sorted(vertex_contacts_of(slices, int(p)), key=repr)
            per_pair[int(p)] = vk
            keys += [k for k in vk if k not in keys]
        for key in keys:
            if key not in contacts:
                part, f_mov, f_env = key
                c = BasicContact.from_features(task.dofs, scales, slices.moving, slices.env[part], (f_mov, f_env), q_mid)
                contacts[key] = len(built)
                built.append((key, c))
        surf = tuple(contacts[k] for k in keys)
        position = {k: i for i, k in enumerate(keys)}
        rows_of_pair.append({p: tuple(position[k] for k in vk) for p, vk in per_pair.items()})
        cs_contacts = tuple(built[s][1] for s in surf)
        index_of[j] = len(hyps)
        hyps.append(Hypothesis(name="", surfaces=surf, points=witness_of(slices, pairs, origin, cell, members),
                               normals=np.stack([c.normal_at(q_mid) for c in cs_contacts]), convex=False,
                               parts=frozenset(task.environment[k[0]].name for k in keys), contacts=cs_contacts,
                               rotates=True))
    surfaces = []
    count: dict = {}
    for key, c in built:
        part = key[0]
        count[part] = count.get(part, 0) + 1
        n_W, _, _ = c._frame(q_mid)
        surfaces.append(Surface(letter=f"{surface_name(part)}{count[part]}", part=part, part_name=task.environment[part].name,
                                normal=c.normal_at(q_mid), points=np.zeros((0, 6)), contact_W=n_W, contact=c))
    named = [hyps[0]] + [Hypothesis(name=part_letters(task, h.parts), surfaces=h.surfaces,
                                    points=h.points, normals=h.normals, convex=h.convex, parts=h.parts,
                                    contacts=h.contacts, rotates=True) for h in hyps[1:]]
    U = np.asarray(task.uncertainty.position, dtype=float)
    ws = np.asarray(task.workspace, dtype=float)
    return SixDofContactSpace(dofs=task.dofs, scales=scales, U=U, domain=np.c_[ws[:, 0] - 1.5 * U, ws[:, 1] + 1.5 * U],
                              surfaces=tuple(surfaces), hypotheses=tuple(named), step=0.5 * U, trees=(None,) * len(named),
                              oracle=scene, fcl_queries=scene.queries, slices=slices, merged=merged, index_of=index_of,
                              rows_of_pair=tuple(rows_of_pair), pair_grid=pairs.ids, pair_labels=pairs.labels,
                              origin=origin, cell=cell)


def witness_of(slices: RotationSlices, pairs: LabelGrid, origin: np.ndarray, cell: np.ndarray,
               members: np.ndarray) -> np.ndarray:
    """(1, 6) a configuration of one of the feature-pair hypotheses ``members`` (indices), found in the
    first explored cell whose label holds one (:meth:`RotationSlices.witness`); (0, 6) if none is found."""
    members = set(int(m) for m in members)
    for k, lab in enumerate(pairs.labels):
        if k == 0 or not members & lab:
            continue
        where = np.argwhere(pairs.ids == k)
        if not len(where):
            continue
        q_hat = origin + where[0] * cell
        for h in sorted(members & lab):
            w = slices.witness(q_hat, h)
            if w is not None:
                return w[None]
    return np.zeros((0, 6))


def vertex_contacts_of(slices: RotationSlices, pair: int) -> frozenset:
    """The vertex contacts of feature-pair hypothesis ``pair`` (the union over its contact keys)."""
    return frozenset().union(*(vertex_contacts(k, slices.moving, slices.env) for k in slices.keys[pair]))


def label_grid(merged: MergedLabels, cs: SixDofContactSpace) -> np.ndarray:
    """The bit-mask label of every cell (0: not labelled or empty), for :func:`partition_from_labels`."""
    lut = np.zeros(len(merged.grid.labels), dtype=np.int64)
    for k, lab in enumerate(merged.grid.labels):
        if k == 0:
            continue
        mask = np.int64(1)  # free: every box of a contact label touches free space; a free cell is free
        for j in lab:
            mask |= np.int64(1) << cs.index_of[j]
        lut[k] = mask
    ids = merged.grid.ids
    return np.where(ids > 0, lut[np.maximum(ids, 0)], 0)


def goal_direction(task: Task) -> np.ndarray:
    """(6,) scaled unit direction from the start towards the goal parts (their nearest points, translations only)."""
    scene_free = np.asarray(task.start.configuration, dtype=float)
    goal = [p for p in task.environment if p.name in set(task.goal.contacts)]
    d = np.zeros(6)
    for p in goal:
        lo = np.asarray(p.position) - 0.5 * np.asarray(p.size) if p.shape == "box" else np.min(p.vertices, axis=0)
        hi = np.asarray(p.position) + 0.5 * np.asarray(p.size) if p.shape == "box" else np.max(p.vertices, axis=0)
        nearest = np.clip(scene_free[:3], lo, hi)
        v = nearest - scene_free[:3]
        if np.linalg.norm(v) > 0:
            d[:3] += v / np.linalg.norm(v)
    return d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.r_[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]


def part_letters(task: Task, parts) -> str:
    """The sorted letters (:func:`surface_name` of the part's index in the task) of environment parts, by name."""
    index = {p.name: i for i, p in enumerate(task.environment)}
    return "".join(surface_name(i) for i in sorted(index[p] for p in parts))


def named_by_parts(part: Partition) -> Partition:
    """The partition with its SPs and states named as the paper names them, by the environment parts touched:
    an SP by the letters of the parts of its label's hypotheses (``a`` the task's first environment part),
    a force state by the upper-case letters of the one-part hypotheses of its force label (when it has
    none, of its hypotheses touching fewest parts), a null state by ``O``; repeats get ``_2``, ``_3``."""
    task, cs = part.task, part.cs
    parts_of = [h.parts for h in cs.hypotheses]
    sp_names = [part_letters(task, set().union(*(parts_of[h] for h in sp.hypotheses))) for sp in part.sps]
    names = []
    for st in part.states:
        base = sp_names[st.sp] or "O"
        if st.null_force:
            names.append(base + "O")
            continue
        hyps = [h for h in st.hypotheses if parts_of[h]]
        singles = [h for h in hyps if len(parts_of[h]) == 1]
        if not singles:
            least = min(len(parts_of[h]) for h in hyps)
            singles = [h for h in hyps if len(parts_of[h]) == least]
        names.append(base + part_letters(task, set().union(*(parts_of[h] for h in singles))).upper())
    names = unique_names(names)
    sps = [replace(sp, name=name) for sp, name in zip(part.sps, sp_names)]
    states = [replace(st, name=name) for st, name in zip(part.states, names)]
    return replace(part, sps=sps, states=states)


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
    dense = named_by_parts(partition_from_labels(task, cs, label, origin, cell, dirs))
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
    rules that ask for some normal with ``delta . n >= 0`` admit more successors, never fewer)."""
    grid = part.sp_grid
    n = grid.ndim
    faces: dict = {}
    axes: dict = {}
    for ax in range(n):
        a = np.moveaxis(grid, ax, 0)
        lo, hi = a[:-1], a[1:]
        diff = (lo != hi) & (lo >= 0) & (hi >= 0)
        if not diff.any():
            continue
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
    return Frontiers(faces=faces, normals=normals)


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
    t0 = time.perf_counter()
    stage("cgraph")
    fr = frontiers_on_faces(part)
    cg = build_cgraph(part, fr)
    t1 = time.perf_counter()
    stage("operators")
    model = build_transitions(part, cg, fr, boundary=exit_normals(part, part.cs.oracle))
    t2 = time.perf_counter()
    stage("done")
    return fr, cg, model, dict(cgraph=t1 - t0, operators=t2 - t1)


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
