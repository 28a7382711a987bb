"""Exploration of the SPs outward from the start (DESIGN.md §11), and their PF-states.

The measured configurations live on the dense method's grid (:func:`pfplan.partition_build.measurement_grid`),
but only the cells the exploration reaches are labelled: starting from the cells of the
start region widened by U (where the initial states are), each wave labels the face
neighbours of the cells labelled so far with a non-empty label (:mod:`pfplan.on_demand.labelling`,
after :mod:`pfplan.on_demand.discovery` has sampled the blocks within 2 U of them). So the
exploration stops at the empty labels (measurements that cannot happen, deep in an
obstacle) and at the workspace's faces, and every SP it meets is explored whole: what it
returns is the set of SPs connected to the start, each with all its cells.

The PF-states of those SPs come from :func:`pfplan.partition_build.partition_from_labels` (force
states from the hypotheses' normal cones, by the exact regions of :mod:`pfplan.force_regions`),
over a :class:`~pfplan.contact_space.ContactSpace` built from what discovery found and
whose label query is the exact one (:class:`OnDemandContactSpace`); cells not explored have
no SP. The CGraph, frontiers and transitions are then the dense method's own functions on it.
"""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from itertools import product

import numpy as np
from scipy.spatial import cKDTree

from pfplan.contact_space import FREE, ContactSpace, Hypothesis, Surface
from pfplan.directions import candidate_directions
from pfplan.errors import GeometryError, UnsupportedTaskError
from pfplan.fcl_scene import Scene
from pfplan.on_demand.discovery import Discovery, require_contacts
from pfplan.on_demand.labelling import ContactModel
from pfplan.on_demand.slices import SliceModel
from pfplan.oracle import ContactOracle
from pfplan.partition_build import measurement_grid, partition_from_labels
from pfplan.pfstates import Partition
from pfplan.spec import Task

#: a label is asked only where discovery has sampled this far round its box (in U)
COVER = 2.0


@dataclass(frozen=True)
class OnDemandContactSpace(ContactSpace):
    """A :class:`ContactSpace` from discovery, whose SP labels are decided from the constraints."""

    model: ContactModel | None = field(default=None, repr=False, compare=False)

    def labels(self, q_hat: np.ndarray, free_mask: np.ndarray | None = None) -> np.ndarray:
        """As :meth:`ContactSpace.labels`, exactly (:meth:`ContactModel.labels`); meant for
        configurations the exploration reached (its discovery sampled their surroundings)."""
        q_hat = np.atleast_2d(np.asarray(q_hat, dtype=float))
        hit = self.model.labels(q_hat)
        out = np.zeros(len(q_hat), dtype=np.int64)
        for h in range(hit.shape[1]):
            out |= hit[:, h].astype(np.int64) << (h + 1)
        if free_mask is None:
            free_mask = ~self.oracle.colliding_many(q_hat)
        out |= ((out != 0) | free_mask).astype(np.int64)
        return out


def start_cells(task: Task, origin: np.ndarray, cell: np.ndarray, shape: tuple) -> np.ndarray:
    """(k, n) grid indices of the cells of the start region widened by U (the grid of ``origin``,
    ``cell``, ``shape``: :func:`pfplan.partition_build.measurement_grid`)."""
    c = np.asarray(task.start.configuration, dtype=float)
    half = np.asarray(task.start.spread) + np.asarray(task.uncertainty.position, dtype=float)
    top = np.array(shape) - 1
    lo = np.clip(np.floor((c - half - origin) / cell).astype(int), 0, top)
    hi = np.clip(np.ceil((c + half - origin) / cell).astype(int), 0, top)
    return np.array(list(product(*[range(a, b + 1) for a, b in zip(lo, hi)])))


def next_wave(grid: np.ndarray, grow: np.ndarray) -> np.ndarray:
    """The face neighbours (k, n) of the cells ``grow`` that are in the grid and not labelled yet
    (``grid`` < 0), each once."""
    shape = np.array(grid.shape)
    steps = np.vstack([np.eye(len(shape), dtype=int), -np.eye(len(shape), dtype=int)])
    nb = (grow[:, None, :] + steps[None]).reshape(-1, len(shape))
    nb = nb[np.all((nb >= 0) & (nb < shape), axis=1)]
    if not len(nb):
        return nb
    nb = np.unique(nb, axis=0)
    return nb[grid[tuple(nb.T)] < 0]


@dataclass
class ExplorationStats:
    """What the exploration cost."""

    cells: int = 0  #: grid cells labelled
    grid_cells: int = 0  #: cells of the whole grid (what the dense method labels)
    waves: int = 0
    blocks: int = 0  #: discovery blocks sampled
    fcl_queries: int = 0
    lp_solves: int = 0


class Exploration:
    """Label the SPs reachable from the start, on demand.

    Parameters
    ----------
    task : a task (translational dofs, or two translations and one turn).
    oracle : the collision queries (default the task's FCL scene).
    resolution : grid cell as a fraction of U (default ``task.planning.resolution``).

    With a rotational dof (two translations and one turn) the labels come from the constraints
    slice by slice in the turn (:class:`~pfplan.on_demand.slices.SliceModel`), otherwise from the affine ones
    (:class:`~pfplan.on_demand.labelling.ContactModel`).
    """

    def __init__(self, task: Task, oracle: ContactOracle | None = None, resolution: float | None = None):
        self.task = task
        self.oracle = oracle or Scene.from_task(task)
        self.resolution = resolution if resolution is not None else task.planning.resolution
        self.origin, self.cell, self.shape = measurement_grid(task, self.resolution)
        self.U = np.asarray(task.uncertainty.position, dtype=float)
        ws = np.asarray(task.workspace, dtype=float)
        self.discovery = Discovery(task, self.oracle)
        domain = np.c_[ws[:, 0] - 1.5 * self.U, ws[:, 1] + 1.5 * self.U]
        self.rotates = any(task.rotational)
        if self.rotates:
            self.model = SliceModel(self.discovery, domain, self.origin, self.cell)
        else:
            self.model = ContactModel(self.discovery, domain)
        self._bit: dict[tuple, int] = {}  # hypothesis (its contact keys) -> bit of the labels below
        self.stats = ExplorationStats(grid_cells=int(np.prod(self.shape)))

    def start_cells(self) -> np.ndarray:
        """(k, n) grid indices of the cells of the start region widened by U."""
        return start_cells(self.task, self.origin, self.cell, self.shape)

    def _cover(self, Q: np.ndarray) -> None:
        d = self.discovery
        lo, hi = d.block_of(Q - COVER * self.U), d.block_of(Q + COVER * self.U)
        blocks = set()
        for off in product(*[(0, 1)] * len(self.U)):
            b = np.minimum(lo + np.array(off), hi)
            blocks |= set(map(tuple, b.tolist()))
        for b in sorted(blocks):
            d.cover_block(b)

    def _label(self, Q: np.ndarray) -> np.ndarray:
        """Labels (k,) of measured configurations over the stable bits (bit 0: free)."""
        self._cover(Q)
        self.model.refresh()
        hit = self.model.labels(Q)
        out = np.zeros(len(Q), dtype=np.int64)
        for h, hyp in enumerate(self.model.hypotheses):
            if not hit[:, h].any():
                continue  # only hypotheses in a label get a bit (one far off may still change)
            if hyp.keys not in self._bit:
                if len(self._bit) == 62:
                    raise UnsupportedTaskError("more than 62 contact hypotheses near the start; at most 62 "
                                               "are supported")
                self._bit[hyp.keys] = len(self._bit) + 1
            out |= hit[:, h].astype(np.int64) << self._bit[hyp.keys]
        none = out == 0
        if none.any():
            out[none] = (~self.oracle.colliding_many(Q[none])).astype(np.int64)
        out[~none] |= 1
        return out

    def explore(self) -> np.ndarray:
        """The label grid (stable bits) of the cells reachable from the start; -1 where not labelled."""
        grid = -np.ones(self.shape, dtype=np.int64)
        wave = np.unique(self.start_cells(), axis=0)
        while len(wave):
            self.stats.waves += 1
            lab = self._label(self.origin + wave * self.cell)
            grid[tuple(wave.T)] = lab
            wave = next_wave(grid, wave[lab != 0])
        self.stats.cells = int(np.sum(grid >= 0))
        return grid

    # ---------------------------------------------------------------- the contact space

    def contact_space(self) -> OnDemandContactSpace:
        """The C-surfaces and hypotheses found, as a :class:`ContactSpace` (lettered as the dense
        method letters them) with the exact label query."""
        require_contacts(self.discovery)
        model = self.model
        model.refresh()
        if self.rotates:
            model.finish(self.discovery.step)
        task, U = self.task, self.U
        every = model.surfaces
        letters = string.ascii_lowercase
        index = {k: i for i, k in enumerate(model.order)}
        surfaces = []
        for i, k in enumerate(model.order):
            c = every[k]
            q0 = np.asarray(c.samples[0])
            surfaces.append(Surface(letter=letters[i], part=c.part, part_name=task.environment[c.part].name,
                                    normal=c.contact.normal_at(q0), points=np.asarray(c.samples),
                                    contact_W=_world_normal(c.contact), contact=c.contact))
        hyps = [Hypothesis(name=FREE, surfaces=(), points=np.zeros((0, task.n)), normals=np.zeros((0, task.n)))]
        convex_pairs = {}
        for hm in model.hypotheses:
            members = tuple(index[k] for k in hm.surfaces)
            if self.rotates:
                pts = np.asarray(hm.points)
            else:
                pts = np.vstack([_points(piece.vertices) for piece in hm.pieces])
            if len(members) == 1:
                if not self.rotates:
                    pts = np.vstack([surfaces[members[0]].points, pts])
                convex = False
            elif len(members) == 2:
                if self.rotates:  # the normals where the formation is, not at the surfaces' first samples
                    n_i, n_j = (surfaces[m].contact.normal_at(hm.middle) for m in members)
                else:
                    n_i, n_j = surfaces[members[0]].normal, surfaces[members[1]].normal
                convex = self._convex(n_i, n_j, hm.middle)
                convex_pairs[frozenset(members)] = convex
            else:
                convex = any(convex_pairs.get(frozenset(p), False)
                             for p in ((members[0], members[1]), (members[0], members[2]), (members[1], members[2])))
            hyps.append(Hypothesis(name="".join(sorted(surfaces[m].letter for m in members)), surfaces=members,
                                   points=pts, normals=np.stack([surfaces[m].normal for m in members]),
                                   convex=convex, parts=frozenset(surfaces[m].part_name for m in members),
                                   contacts=tuple(surfaces[m].contact for m in members),
                                   rotates=self.rotates))
        trees = tuple(None if h.is_free else cKDTree(h.points / U) for h in hyps)
        ws = np.asarray(task.workspace, dtype=float)
        return OnDemandContactSpace(dofs=task.dofs, scales=self.discovery.scales, U=U,
                                    domain=np.c_[ws[:, 0] - 1.5 * U, ws[:, 1] + 1.5 * U], surfaces=tuple(surfaces),
                                    hypotheses=tuple(hyps), step=self.discovery.step, trees=trees,
                                    oracle=self.oracle, fcl_queries=self.oracle.queries, model=model)

    def _convex(self, n_i: np.ndarray, n_j: np.ndarray, v: np.ndarray) -> bool:
        """A formation is convex when a point just off it (at ``v``, (n,)) on the free side of one
        surface only is free (the dense method's test, :mod:`pfplan.formations`)."""
        t = (n_i - n_j) / self.discovery.scales
        t /= np.linalg.norm(t)
        return not bool(self.oracle.colliding_many((v + float(np.min(self.discovery.step)) * t)[None])[0])

    def partition(self, grid: np.ndarray | None = None) -> Partition:
        """The PF-states of what was explored (``grid``: :meth:`explore`'s result; explored now
        when omitted)."""
        grid = self.explore() if grid is None else grid
        cs = self.contact_space()
        final = {keys: h + 1 for h, keys in enumerate(hm.keys for hm in self.model.hypotheses)}
        remap = np.zeros(64, dtype=np.int64)
        remap[0] = 0
        for keys, bit in self._bit.items():
            if keys not in final:  # discovery's later contacts removed a hypothesis a label holds
                raise GeometryError(f"on-demand labelling: a contact hypothesis ({len(keys)} surfaces) vanished "
                                    "as discovery went on; the sampling step planning.surface_step is too coarse")
            remap[bit] = final[keys]
        label = np.zeros(self.shape, dtype=np.int64)
        seen = grid > 0
        for bit in range(1, len(self._bit) + 1):
            on = seen & ((grid >> bit) & 1).astype(bool)
            label[on] |= np.int64(1) << remap[bit]
        label[seen] |= 1
        self.stats.blocks = len(self.discovery.blocks)
        self.stats.fcl_queries = self.oracle.queries
        self.stats.lp_solves = self.model.lp_solves
        dirs = candidate_directions(self.task.n, self.task.planning.directions)
        return partition_from_labels(self.task, cs, label, self.origin, self.cell, dirs)


def _world_normal(contact) -> np.ndarray:
    """World contact normal (out of the environment) of a basic contact, translational dofs."""
    if contact.kind == "face-env":
        return np.asarray(contact.axis_E, dtype=float)
    if contact.kind == "face-moving":
        return -np.asarray(contact.axis_M, dtype=float)
    n = np.cross(contact.axis_M, contact.axis_E) * contact.sign
    return n / np.linalg.norm(n)


def _points(vertices: np.ndarray, k: int = 8) -> np.ndarray:
    """A convex piece's vertices and points along the segments between them (k per pair; inside
    the piece, as it is convex)."""
    if len(vertices) < 2:
        return vertices
    t = (np.arange(1, k) / k)[:, None, None]
    i, j = np.triu_indices(len(vertices), 1)
    a, b = vertices[i], vertices[j]
    return np.vstack([vertices, (a[None] + t * (b - a)[None]).reshape(-1, vertices.shape[1])])
