"""Discovery of basic contacts by sampling the C-obstacle boundary, block by block (DESIGN.md §11).

The measured-configuration space is cut into blocks (cubes of ``BLOCK`` position
uncertainties, aligned to the workspace's lower corner). A block is sampled only when a
label near it is asked for (:meth:`Discovery.cover`): a lattice of true configurations of
spacing ``U / LATTICE`` over the block, classified colliding/free against each environment
part; every lattice edge whose ends differ is bisected with ``collide`` to a boundary point;
a point that penetrates no other part is named by the (moving, environment) support
features FCL reports at a probe just inside it (:mod:`pfplan.features`). The samples of one
feature pair form one :class:`~pfplan.features.BasicContact`, whose exact constraint ``g(q)``
(m, > 0 apart) the labelling works with; FCL finds and names, it never decides a label.

No grid over the workspace is built: the cost grows with the blocks the exploration reaches.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

import numpy as np

from pfplan.boundary_search import classify_grid  # the dense sampling's classification
from pfplan.errors import GeometryError
from pfplan.features import MOVING, BasicContact, Feature
from pfplan.dofs import world_axis
from pfplan.geometry import dof_scales, part_vertices
from pfplan.oracle import ContactOracle
from pfplan.spec import Task

#: block edge, in position uncertainties
BLOCK = 4.0
#: samples a feature pair needs to count as a C-surface (as the dense method's clustering)
MIN_SAMPLES = 3
#: bisection steps on a lattice edge (a step of U / 8 ends within U / 2048; the probe that
#: names the features lies 4 times deeper)
BISECT = 8


@dataclass
class Contact:
    """A basic contact found by discovery: its feature pair, constraint, and samples."""

    key: tuple[int, Feature, Feature]  #: (environment part, moving feature, environment feature)
    contact: BasicContact  #: the constraint g(q) and normal
    samples: list = field(default_factory=list)  #: boundary configurations (n,) on it (dof units)

    @property
    def part(self) -> int:
        return self.key[0]


class Discovery:
    """The basic contacts met so far, and which blocks have been sampled.

    Parameters
    ----------
    task : the task (translational or not; the lattice is in dof units).
    oracle : the collision queries (FCL :class:`~pfplan.fcl_scene.Scene` for a task).
    """

    def __init__(self, task: Task, oracle: ContactOracle):
        self.task = task
        self.oracle = oracle
        self.U = np.asarray(task.uncertainty.position, dtype=float)
        self.scales = dof_scales(task)
        self.origin = np.asarray(task.workspace, dtype=float)[:, 0]
        self.size = BLOCK * self.U
        self.step = task.planning.surface_step * task.planning.resolution * self.U  #: lattice step (dof units)
        self.blocks: set[tuple[int, ...]] = set()
        self.contacts: dict[tuple, Contact] = {}
        self.version = 0  #: bumped whenever a new C-surface is found (the labelling rebuilds then)

    def block_of(self, q: np.ndarray) -> np.ndarray:
        """(k, n) integer block indices of configurations (k, n)."""
        return np.floor((np.atleast_2d(q) - self.origin) / self.size).astype(int)

    def cover(self, lo: np.ndarray, hi: np.ndarray) -> int:
        """Sample every block meeting the box ``[lo, hi]`` (n,) not sampled yet; how many were new."""
        a, b = self.block_of(lo)[0], self.block_of(hi)[0]
        new = 0
        for idx in np.ndindex(*(b - a + 1)):
            new += self.cover_block(tuple(int(v) for v in a + np.array(idx)))
        return new

    def cover_block(self, key: tuple[int, ...]) -> int:
        """Sample block ``key`` (its integer index) unless it was; 1 if it was new, else 0."""
        if key in self.blocks:
            return 0
        self.blocks.add(key)
        self._sample(np.array(key))
        return 1

    def region(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounding box (lo, hi) of the sampled blocks (dof units)."""
        k = np.array(sorted(self.blocks))
        return self.origin + k.min(axis=0) * self.size, self.origin + (k.max(axis=0) + 1) * self.size

    def _sample(self, block: np.ndarray) -> None:
        n = self.task.n
        lo = self.origin + block * self.size
        step = self.step
        counts = np.ceil(self.size / step - 1e-9).astype(int) + 1
        axes = [lo[i] + step[i] * np.arange(counts[i]) for i in range(n)]
        grids = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([g.ravel() for g in grids], axis=1)
        flat = np.arange(len(pts)).reshape(grids[0].shape)
        parts = [p for p in range(len(self.task.environment)) if self._may_touch(lo, lo + self.size, p)]
        corners = lo + np.array(list(product(*[(0.0, 1.0)] * n))) * self.size
        for part in parts:
            if (self.task.environment[part].shape != "mesh" and not any(self.task.rotational)
                    and self.oracle.colliding_many(corners, part).all()):
                continue  # a convex part's C-obstacle is convex (translations only): the block lies inside it
            if any(self.task.rotational):  # coarse to fine, blocks settled by certified clearances
                inside = classify_grid(self.oracle, part, axes, self.task.rotational)
            else:
                inside = self.oracle.colliding_many(pts, part).reshape(grids[0].shape)
            if not inside.any():
                continue
            free_ends, in_ends = [], []
            for ax in range(n):
                a = np.moveaxis(inside, ax, 0)
                f = np.moveaxis(flat, ax, 0)
                change = a[1:] != a[:-1]
                j0, j1 = f[:-1][change], f[1:][change]
                first_in = inside.flat[j0]
                free_ends.append(np.where(first_in, j1, j0))
                in_ends.append(np.where(first_in, j0, j1))
            self._name(part, pts[np.concatenate(free_ends)], pts[np.concatenate(in_ends)])

    def _may_touch(self, lo: np.ndarray, hi: np.ndarray, part: int) -> bool:
        """Whether the moving part can touch environment part ``part`` for some ``q`` in the box
        ``[lo, hi]``: their bounding boxes (world, m) overlap somewhere (bounding spheres with a
        rotational dof)."""
        env = part_vertices(self.task.environment[part])
        mov = part_vertices(self.task.moving)
        t_lo, t_hi = np.zeros(3), np.zeros(3)
        for i, d in enumerate(self.task.dofs):
            if d in ("x", "y", "z"):
                t_lo[world_axis(d)], t_hi[world_axis(d)] = lo[i], hi[i]
        if any(self.task.rotational):
            r = float(np.max(np.linalg.norm(mov, axis=1)))
            m_lo, m_hi = t_lo - r, t_hi + r
        else:
            m_lo, m_hi = t_lo + mov.min(axis=0), t_hi + mov.max(axis=0)
        pad = 1e-9
        return bool(np.all(m_lo <= env.max(axis=0) + pad) and np.all(env.min(axis=0) <= m_hi + pad))

    def _name(self, part: int, q_free: np.ndarray, q_in: np.ndarray) -> None:
        """Bisect lattice edges (k, n) free/inside ``part`` to the boundary, and name each point."""
        for _ in range(BISECT):
            mid = 0.5 * (q_free + q_in)
            hit = self.oracle.colliding_many(mid, part)
            q_in = np.where(hit[:, None], mid, q_in)
            q_free = np.where(hit[:, None], q_free, mid)
        # on the boundary of the union: free of every part (it is free of ``part`` already)
        keep = ~self.oracle.colliding_many(q_free)
        for qf, qi in zip(q_free[keep], q_in[keep]):
            self._name_one(part, qf, qi)

    def _name_one(self, part: int, q_free: np.ndarray, q_in: np.ndarray) -> None:
        probe = q_free + 4.0 * (q_in - q_free)
        pairs = {c.features for c in self.oracle.contacts(probe, part)}
        if len(pairs) != 1 or None in pairs:
            return  # an edge or vertex of the C-obstacle: several features touch
        f_mov, f_env = pairs.pop()
        key = (part, f_mov, f_env)
        if key not in self.contacts:
            try:
                bc = BasicContact.from_features(self.task.dofs, self.scales, self.oracle.polytope(MOVING),
                                                self.oracle.polytope(part), (f_mov, f_env), q_free)
            except ValueError:
                return  # lower-dimensional features (vertex-vertex): where surfaces meet
            self.contacts[key] = Contact(key=key, contact=bc)
        samples = self.contacts[key].samples
        samples.append(q_free)
        if len(samples) == MIN_SAMPLES:
            self.version += 1  # a new surface: the labelling's constraints change

    def surfaces(self) -> list[Contact]:
        """The contacts with at least :data:`MIN_SAMPLES` samples (a stray normal at a C-obstacle
        edge gives one or two), in discovery order."""
        return [c for c in self.contacts.values() if len(c.samples) >= MIN_SAMPLES]


def require_contacts(disc: Discovery) -> None:
    """Raise when discovery found nothing to touch.

    Raises
    ------
    GeometryError
    """
    if not disc.surfaces():
        raise GeometryError("no C-surface found near the start: the moving part never touches the "
                            "environment there; widen workspace or move the parts")
