"""Contact space (DESIGN.md §3): C-surfaces, contact formations and generalized normals.

The C-obstacle boundary is found by sampling with the contact oracle (:mod:`pfplan.oracle`;
FCL for a task), never by signed distance:

1. a grid of true configurations (spacing ``g``) covering the measured-configuration
   domain widened by the position uncertainty is classified colliding/free, part by part,
   only where the part can be reached (a bound from bounding boxes or spheres); with a
   rotational dof coarse to fine, whole blocks settled by certified separating-axis
   clearances (:func:`_classify_grid`, :mod:`pfplan.separation`), the same classification;
2. every grid edge whose ends differ is bisected with ``collide`` to a boundary point;
3. at each boundary point the FCL contact normal ``n_W`` and point ``p_W`` give the
   generalized normal ``J(q)^T n_W`` (scaled, DESIGN.md §2), and the point is kept only
   if no other part is penetrated there (it lies on the boundary of the union);
4. each boundary point is named by the features that touch there (:mod:`pfplan.features`:
   the support features of the two parts along the contact normal, exact for convex
   polytopes); the points of one part with the same feature pair form one C-surface, a
   basic contact (its normal is the first point's; under translations C-surfaces are flat
   and the normal is the same at every point). C-surfaces are lettered ``a, b, c, …``
   in the order of the environment parts in the task file, then, within a part, by the
   lexicographic order of the mean configuration of their samples (first dof first);
5. two C-surfaces whose samples come within a grid step meet in a contact formation
   (:mod:`pfplan.formations`: an edge or vertex of the C-obstacle, concave or convex).
"""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from pfplan.dofs import world_axis
from pfplan.errors import GeometryError
from pfplan.features import MOVING, BasicContact
from pfplan.formations import find_formations
from pfplan.fcl_scene import Scene
from pfplan.geometry import dof_scales, part_vertices
from pfplan.kinematics import full_configurations, rotations_rpy
from pfplan.oracle import ContactOracle
from pfplan.spec import Task

FREE = "free"

#: digits to which normals spanning a cone over a region are rounded (about 0.06 degrees)
NORMAL_DIGITS = 3
#: kept off a label's certified margin (:meth:`ContactSpace.label_margin`, in units of U) for the
#: rounding of the distances it rests on (about 1e-14 at the workspace's scale)
MARGIN_SAFETY = 1e-9


@dataclass(frozen=True)
class Surface:
    """One C-surface: a basic contact between the moving part and one environment part."""

    letter: str  #: its name: a, b, c, ...
    part: int  #: index of the environment part in the task file
    part_name: str  #: that part's name
    normal: np.ndarray  #: unit generalized normal in scaled coordinates, shape (n,)
    points: np.ndarray  #: sampled configurations on it (dof units), shape (k, n)
    contact_W: np.ndarray  #: world normal of the touching faces (from the environment), shape (3,)
    contact: BasicContact  #: the feature pair that touches on it, with its constraint and normal


@dataclass(frozen=True)
class Hypothesis:
    """A contact hypothesis: ``free``, one C-surface, or a contact formation of several."""

    name: str  #: ``free``, a surface letter, or the sorted letters of a formation
    surfaces: tuple[int, ...]  #: indices into :attr:`ContactSpace.surfaces` (empty for free)
    points: np.ndarray  #: sampled configurations of C_h (dof units), shape (k, n); empty for free
    normals: np.ndarray  #: generalized normals sampled on its surfaces (scaled, unit), shape (m, n)
    convex: bool = False  #: formations: the free space near it is the union of half-spaces
    parts: frozenset = frozenset()  #: names of the environment parts it touches
    contacts: tuple[BasicContact, ...] = ()  #: its basic contacts, one per surface
    rotates: bool = False  #: the task has rotational dofs (normals vary along C-surfaces)

    @property
    def is_free(self) -> bool:
        return not self.surfaces

    def normals_at(self, q: np.ndarray) -> np.ndarray:
        """Generalized normals ``J(q)^T n_W`` of its basic contacts at configuration ``q`` (dof units).

        Returns (m, n) unit vectors in scaled coordinates, one per surface. With translations
        only, ``J`` and ``n_W`` are constant along each C-surface, so the normals sampled on
        the surfaces (:attr:`normals`) are the value at every ``q`` and are returned as such.
        """
        if not self.rotates or not self.contacts:
            return self.normals
        return np.stack([c.normal_at(q) for c in self.contacts])


@dataclass(frozen=True)
class ContactSpace:
    """C-surfaces and hypotheses of a task, with the label query of DESIGN.md §3."""

    dofs: tuple[str, ...]
    scales: np.ndarray  #: dof units -> scaled coordinates, shape (n,)
    U: np.ndarray  #: position uncertainty half-widths (dof units), shape (n,)
    domain: np.ndarray  #: sampled true-configuration box (dof units), shape (n, 2)
    surfaces: tuple[Surface, ...]
    hypotheses: tuple[Hypothesis, ...]  #: free first, then surfaces, then formations
    step: np.ndarray  #: sampling grid step (dof units), shape (n,)
    trees: tuple = field(repr=False, compare=False)  #: per hypothesis: k-d tree of ``points / U`` (None: free)
    oracle: ContactOracle | None = field(default=None, repr=False, compare=False)  #: for free-space queries
    fcl_queries: int = 0

    def index(self, name: str) -> int:
        """Index of the hypothesis called ``name``."""
        return [h.name for h in self.hypotheses].index(name)

    def box_distance(self, q_hat: np.ndarray, h: int, bound: float = 1.5) -> np.ndarray:
        """For points ``q_hat`` (k, n): the smallest ``max_i |q_i - p_i| / U_i`` over p in C_h.

        A value <= 1 means the uncertainty box of ``q_hat`` meets C_h; values beyond
        ``bound`` are returned as ``inf`` (the query is much faster with a bound).
        """
        tree = self._distance_trees[h]
        q_hat = np.atleast_2d(q_hat)
        if tree is None:
            return np.zeros(len(q_hat))
        d, _ = tree.query(q_hat / self.U, p=np.inf, distance_upper_bound=bound)
        return d

    def labels(self, q_hat: np.ndarray, free_mask: np.ndarray | None = None) -> np.ndarray:
        """SP labels of measured configurations, as bit masks (bit j: hypothesis j).

        ``P(q_hat) = {h : (q_hat ± U) meets C_h}``; ``free`` is in it when the box meets any
        C-surface (it then touches free space) or ``q_hat`` itself is free.

        Parameters
        ----------
        q_hat : (k, n) array of measured configurations (dof units).
        free_mask : (k,) bool array, optional
            Whether each ``q_hat`` is collision-free; asked of the oracle when omitted.
        """
        q_hat = np.atleast_2d(np.asarray(q_hat, dtype=float))
        out = np.zeros(len(q_hat), dtype=np.int64)
        # a hypothesis is queried only for the points whose box meets its samples' bounding box
        lo, hi = self._sample_bounds
        x = q_hat / self.U
        near = np.max(np.maximum(lo[None] - x[:, None], x[:, None] - hi[None]), axis=2) <= 1.0  # (k, H)
        bound = 1.0 + 1e-9  # only "within 1" is asked (the tree keeps distances below its bound)
        for j in np.flatnonzero(near.any(axis=0)):
            rows = near[:, j]
            if rows.all():
                out |= (self.box_distance(q_hat, j, bound) <= 1.0).astype(np.int64) << j
            else:
                out[rows] |= (self.box_distance(q_hat[rows], j, bound) <= 1.0).astype(np.int64) << j
        if free_mask is None:
            # only points with no contact bit need the oracle (the others have free anyway)
            free_mask = np.zeros(len(q_hat), bool)
            unknown = out == 0
            if self.oracle and unknown.any():
                free_mask[unknown] = ~self.oracle.colliding_many(q_hat[unknown])
        out |= ((out != 0) | free_mask).astype(np.int64)  # bit 0: free
        return out

    def label_margin(self, q_hat: np.ndarray) -> tuple[int, float]:
        """The label of one measured configuration ``q_hat`` (n,), as :meth:`labels` gives it, and a
        margin: every configuration ``q`` with ``max_i |q_i - q_hat_i| / U_i < margin`` has the
        same label. The margin is 0 (nothing certified) when the label has no contact bit (free
        space is then asked of the oracle) or a box meets a C-surface exactly at its edge.

        Each contact bit compares a Chebyshev distance in ``q / U`` with 1 (the box distance to the
        hypothesis's samples, or to their bounding box when that is already beyond 1), and such a
        distance moves by at most the step: the margin is the least ``|distance - 1|``, less
        :data:`MARGIN_SAFETY` for rounding (distances beyond ``box_distance``'s bound count as 1.5).
        """
        q_hat = np.asarray(q_hat, dtype=float).reshape(1, -1)
        lo, hi = self._sample_bounds
        x = q_hat / self.U
        gap = np.maximum(lo - x, x - hi).max(axis=1)  # (H,), as labels() computes it
        out, margin = 0, np.inf
        for j, g in enumerate(gap.tolist()):
            if g > 1.0:  # not near: the samples' bounding box is beyond the box (inf for none)
                margin = min(margin, g - 1.0)
                continue
            d = self._chebyshev(x[0], j)
            if d <= 1.0:
                out |= 1 << j
            margin = min(margin, 0.5 if d == np.inf else abs(d - 1.0))
        if out == 0:
            free = not bool(self.oracle.colliding_many(q_hat)[0]) if self.oracle else False
            return int(free), 0.0
        return out | 1, max(margin - MARGIN_SAFETY, 0.0)

    def _chebyshev(self, x: np.ndarray, h: int, bound: float = 1.5) -> float:
        """:meth:`box_distance` of one point ``x`` (n,), already in ``q / U``: the least
        ``max_i |x_i - p_i|`` over the samples p of ``h`` (the same values the k-d tree compares),
        ``inf`` beyond ``bound``; by brute force over the samples within ``bound`` along the first
        dof (faster than the tree for one point)."""
        first, points = self._samples_by_first[h]
        a, b = np.searchsorted(first, (x[0] - bound, x[0] + bound)).tolist()
        if a == b:
            return np.inf
        d = float(np.abs(points[a:b] - x).max(axis=1).min())
        return d if d <= bound else np.inf

    @cached_property
    def _samples_by_first(self) -> tuple:
        """Per hypothesis its samples in ``q / U`` sorted by the first dof, and that column: (k,), (k, n)."""
        out = []
        for h in self.hypotheses:
            scaled = h.points / self.U if len(h.points) else np.zeros((0, len(self.U)))
            order = np.argsort(scaled[:, 0], kind="stable")
            out.append((np.ascontiguousarray(scaled[order, 0]), scaled[order]))
        return tuple(out)

    @cached_property
    def _distance_trees(self) -> tuple:
        """Per hypothesis a k-d tree of ``points / U`` with large leaves, for :meth:`box_distance`.

        A Chebyshev nearest-sample query on a densified surface meets many near-ties, and
        :attr:`trees` (small leaves) visits many nodes for them; leaves of 256 points answer
        about twice as fast with the same distances. :attr:`trees` stays for the nearest
        sample's index (:meth:`normals_near`), where a tie could pick another sample.
        """
        return tuple(None if t is None else cKDTree(h.points / self.U, leafsize=256)
                     for h, t in zip(self.hypotheses, self.trees))

    @cached_property
    def _sample_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of each hypothesis's samples in ``points / U``: lo, hi of shape (H, n);
        empty for ``free`` and hypotheses without samples (lo = inf, hi = -inf: never near)."""
        H, n = len(self.hypotheses), len(self.U)
        lo, hi = np.full((H, n), np.inf), np.full((H, n), -np.inf)
        for j, h in enumerate(self.hypotheses):
            if j > 0 and len(h.points):
                scaled = h.points / self.U
                lo[j], hi[j] = scaled.min(axis=0), scaled.max(axis=0)
        return lo, hi

    @cached_property
    def _by_first_dof(self) -> tuple:
        """Per hypothesis its samples' order along the first dof and their sorted first coordinates
        (for :meth:`normals_over`'s box test)."""
        out = []
        for h in self.hypotheses:
            order = np.argsort(h.points[:, 0], kind="stable")
            out.append((order, h.points[order, 0]))
        return tuple(out)

    def normals_near(self, h: int, q_hat: np.ndarray) -> np.ndarray:
        """(m, n) generalized normals of hypothesis ``h`` at its sample nearest ``q_hat`` (dof units).

        DESIGN.md §3: a hypothesis's normal cone is taken near the measured configuration.
        With translations only the normals are the same everywhere on C_h and no search is made.
        """
        hyp = self.hypotheses[h]
        if not hyp.rotates or hyp.is_free:
            return hyp.normals
        _, k = self.trees[h].query(np.asarray(q_hat, dtype=float) / self.U, p=np.inf)
        return hyp.normals_at(hyp.points[k])

    def normals_over(self, h: int, q_hats: np.ndarray, cell: np.ndarray) -> np.ndarray:
        """(m, n) generalized normals spanning hypothesis ``h``'s cone over a region of measured configurations.

        DESIGN.md §3: with rotations the normal cone of ``C_h`` is taken near the measured
        boxes. The region is the union of the cells centred at ``q_hats`` (k, n), each of size
        ``cell``, widened by U; the normals are those of ``h``'s contacts at its samples in it
        that lie farthest along each dof and at the one nearest the region's middle (the
        normal ``J(q)^T n`` varies smoothly, so these span its range), rounded to
        :data:`NORMAL_DIGITS` digits and deduplicated so that neighbouring SPs share their
        cones. With translations only the normals are constant and are returned as such.
        """
        hyp = self.hypotheses[h]
        if not hyp.rotates or hyp.is_free:
            return hyp.normals
        q_hats = np.atleast_2d(q_hats)
        lo = q_hats.min(axis=0) - 0.5 * cell - self.U
        hi = q_hats.max(axis=0) + 0.5 * cell + self.U
        # the samples in the box [lo, hi], in their order: those within it along the first dof
        # (a slice of the samples sorted by it), then the rest of the test
        order, first = self._by_first_dof[h]
        rows = np.sort(order[np.searchsorted(first, lo[0], "left"):np.searchsorted(first, hi[0], "right")])
        cand = hyp.points[rows]
        pts = cand[np.all((cand >= lo) & (cand <= hi), axis=1)]
        if len(pts):  # of those in the bounding box, the ones whose box meets a cell's
            half = 0.5 * cell + self.U
            tree = cKDTree(q_hats / half)
            d, _ = tree.query(pts / half, p=np.inf, distance_upper_bound=1.0 + 1e-9)
            pts = pts[d <= 1.0 + 1e-9]
        if len(pts) == 0:
            return self.normals_near(h, q_hats.mean(axis=0))
        mid = q_hats.mean(axis=0)
        picks = {int(np.argmin(np.max(np.abs(pts - mid) / self.U, axis=1)))}
        for i in range(pts.shape[1]):
            picks |= {int(np.argmin(pts[:, i])), int(np.argmax(pts[:, i]))}
        G = np.vstack([hyp.normals_at(pts[k]) for k in sorted(picks)])
        G = np.round(G, NORMAL_DIGITS)
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        return np.unique(G, axis=0)

    def hypotheses_of(self, mask: int) -> list[int]:
        """Indices of the hypotheses in a label bit mask."""
        return [j for j in range(len(self.hypotheses)) if mask >> j & 1]


# --------------------------------------------------------------------------- sampling


def _reach_box(task: Task, part: int, domain: np.ndarray) -> np.ndarray | None:
    """Configurations (n, 2) outside which the moving part cannot touch environment part ``part``."""
    env = part_vertices(task.environment[part])
    env_lo, env_hi = env.min(axis=0), env.max(axis=0)
    box = domain.copy()
    if not any(task.rotational):
        mov = part_vertices(task.moving)  # moving shape in its frame; translations only
        lo, hi = env_lo - mov.max(axis=0), env_hi - mov.min(axis=0)
    else:
        r = np.max(np.linalg.norm(part_vertices(task.moving), axis=1))
        lo, hi = env_lo - r, env_hi + r
    for i, d in enumerate(task.dofs):
        if d in ("x", "y", "z"):
            k = world_axis(d)
            box[i, 0], box[i, 1] = max(box[i, 0], lo[k]), min(box[i, 1], hi[k])
    if np.any(box[:, 0] > box[:, 1]):
        return None
    return box


def _jacobian(task: Task, q: np.ndarray, p_W: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    """``J = dp_W/dq`` (3, n) of a point fixed in the moving frame, by central differences.

    :func:`pfplan.kinematics.point_jacobian` is the exact one (the basic contacts use it).
    The sampled surface normals still come from this one because the shipped plan files
    carry its rounding: the hybrid specs' force bases are written unrounded, and the
    chamfer task's differ by up to 1e-12 with the exact Jacobian.
    """
    n = len(q)
    step = np.eye(n) * eps
    # the poses at q, q + eps e_i and q - eps e_i, as 4x4 matrices (the rotations of all at once)
    full = full_configurations(task.dofs, np.vstack([q[None], q + step, q - step]))
    X = np.zeros((2 * n + 1, 4, 4))
    X[:, :3, :3] = rotations_rpy(full[:, 3:])
    X[:, :3, 3] = full[:, :3]
    X[:, 3, 3] = 1.0
    p_M = X[0, :3, :3].T @ (p_W - X[0, :3, 3])
    J = np.zeros((3, n))
    for i in range(n):
        Xp, Xm = X[1 + i], X[1 + n + i]
        J[:, i] = ((Xp[:3, :3] @ p_M + Xp[:3, 3]) - (Xm[:3, :3] @ p_M + Xm[:3, 3])) / (2 * eps)
    return J


def generalized_normal(task: Task, q: np.ndarray, p_W: np.ndarray, n_W: np.ndarray, scales: np.ndarray):
    """Unit generalized normal ``J^T n`` in scaled coordinates (DESIGN.md §2)."""
    g = _jacobian(task, q, p_W).T @ n_W / scales
    norm = np.linalg.norm(g)
    return g / norm if norm > 1e-12 else g


def _bisect(oracle: ContactOracle, part: int, q_free: np.ndarray, q_in: np.ndarray, iters: int) -> tuple:
    """Bisect segments (k, n) from free ends ``q_free`` to colliding ends ``q_in``, all at once.

    Each row is halved ``iters`` times exactly as one segment alone would be; returns the
    final (free, colliding) ends.
    """
    q_free, q_in = np.array(q_free, dtype=float), np.array(q_in, dtype=float)
    for _ in range(iters):
        mid = 0.5 * (q_free + q_in)
        hit = oracle.colliding_many(mid, part)
        q_in[hit] = mid[hit]
        q_free[~hit] = mid[~hit]
    return q_free, q_in


def _classify_grid(oracle: ContactOracle, part: int, axes: list[np.ndarray], rotational: tuple[bool, ...],
                   block: int = 16) -> np.ndarray:
    """Whether the moving part overlaps environment part ``part`` at each point of a grid.

    The grid is the product of ``axes`` (each evenly spaced); returns a bool array of its
    shape, equal to ``oracle.colliding_many`` at every point. With an oracle that offers
    ``clearance_many`` and ``motion_radius`` (:class:`~pfplan.fcl_scene.Scene`), the grid is
    classified coarse to fine: a block of points is asked once, at its centre, and is
    settled when the certified clearance there exceeds how far any point of the moving part
    moves between the centre and the block's corners (``|dq_translations| + radius *
    sum |dq_rotations|``); blocks not settled are split in two along every dof, and blocks
    of two points or fewer a side are asked point by point. Otherwise every point is asked.
    """
    shape = tuple(len(a) for a in axes)
    n = len(shape)
    clearance = getattr(oracle, "clearance_many", None)
    if clearance is None or not any(rotational):
        grids = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([g.ravel() for g in grids], axis=1)
        return oracle.colliding_many(pts, part).reshape(shape)
    start = np.array([a[0] for a in axes])
    step = np.array([a[1] - a[0] if len(a) > 1 else 0.0 for a in axes])
    rot = np.asarray(rotational, dtype=bool)
    radius = oracle.motion_radius
    out = np.zeros(shape, dtype=bool)
    lo = np.stack(np.meshgrid(*[np.arange(0, s, block) for s in shape], indexing="ij"), axis=-1).reshape(-1, n)
    size = block
    while len(lo) and size > 2:
        hi = np.minimum(lo + size, shape) - 1  # last index of each block, inclusive
        centre = start + 0.5 * (lo + hi) * step
        half = 0.5 * (hi - lo) * step
        reach = np.linalg.norm(half[:, ~rot], axis=1) + radius * half[:, rot].sum(axis=1)
        c = clearance(centre, part)
        inside = -c > reach
        settled = inside | (c > reach)
        for b in np.flatnonzero(inside):
            out[tuple(slice(lo[b, i], hi[b, i] + 1) for i in range(n))] = True
        lo, hi = lo[~settled], hi[~settled]
        size //= 2
        offsets = np.stack(np.meshgrid(*[[0, size]] * n, indexing="ij"), axis=-1).reshape(-1, n)
        children = (lo[:, None, :] + offsets[None]).reshape(-1, n)
        parent_hi = np.repeat(hi, len(offsets), axis=0)
        lo = children[np.all(children <= parent_hi, axis=1)]
    if len(lo):  # the remaining blocks, point by point
        hi = np.minimum(lo + size, shape)
        idx = np.concatenate([np.stack(np.meshgrid(*[np.arange(lo[b, i], hi[b, i]) for i in range(n)],
                                                    indexing="ij"), axis=-1).reshape(-1, n) for b in range(len(lo))])
        pts = np.stack([axes[i][idx[:, i]] for i in range(n)], axis=1)
        out[tuple(idx.T)] = oracle.colliding_many(pts, part)
    return out


def build_contact_space(task: Task, resolution: float | None = None,
                        oracle: ContactOracle | None = None) -> ContactSpace:
    """Sample the C-obstacle boundary of a task and identify its surfaces and formations.

    Parameters
    ----------
    task : the validated task.
    resolution : float, optional
        Grid cell of measured configurations as a fraction of U (default: the task's
        ``planning.resolution``); the sampling grid's step is ``planning.surface_step``
        of it (default a half).
    oracle : the collision queries (default: the task's FCL :class:`~pfplan.fcl_scene.Scene`).

    Raises
    ------
    GeometryError
        No C-surface lies within reach of the workspace.
    """
    oracle = oracle or Scene.from_task(task)
    res = resolution if resolution is not None else task.planning.resolution
    n = task.n
    U = np.asarray(task.uncertainty.position)
    scales = dof_scales(task)
    ws = np.asarray(task.workspace, dtype=float)
    domain = np.c_[ws[:, 0] - 1.5 * U, ws[:, 1] + 1.5 * U]
    step = task.planning.surface_step * res * U
    iters = int(np.ceil(np.log2(np.max(step / (1e-4 * res * U)))))

    samples: list[tuple] = []  # part, q, g (scaled), n_W, (moving, environment) features
    for part in range(len(task.environment)):
        box = _reach_box(task, part, domain)
        if box is None:
            continue
        axes = [np.arange(lo - step[i], hi + 2 * step[i], step[i]) for i, (lo, hi) in enumerate(box)]
        grids = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([g.ravel() for g in grids], axis=1)
        inside = _classify_grid(oracle, part, axes, task.rotational)
        flat = np.arange(inside.size).reshape(inside.shape)
        j0s, j1s = [], []
        for ax in range(n):  # every grid edge whose ends differ, axis by axis, in grid order
            a = np.moveaxis(inside, ax, 0)
            f = np.moveaxis(flat, ax, 0)
            change = a[1:] != a[:-1]
            j0s.append(f[:-1][change])
            j1s.append(f[1:][change])
        j0, j1 = np.concatenate(j0s), np.concatenate(j1s)
        first_in = inside.flat[j0]
        q_free0 = np.where(first_in[:, None], pts[j1], pts[j0])
        q_in0 = np.where(first_in[:, None], pts[j0], pts[j1])
        q_free, q_in = _bisect(oracle, part, q_free0, q_in0, iters)
        keep = ~(np.any(q_free < domain[:, 0], axis=1) | np.any(q_free > domain[:, 1], axis=1))
        # the point must lie on the boundary of the union: no other part penetrated
        for other in range(len(task.environment)):
            if other != part and keep.any():
                rows = np.flatnonzero(keep)
                keep[rows[oracle.colliding_many(q_free[rows], other)]] = False
        for k in np.flatnonzero(keep):
            probe = q_free[k] + 4.0 * (q_in[k] - q_free[k])
            contacts = oracle.contacts(probe, part)
            # one basic contact: every contact point named by the same, identified, feature pair
            pairs = {c.features for c in contacts}
            if len(pairs) != 1 or None in pairs:
                continue
            n_W = np.mean([c.n_W for c in contacts], axis=0)
            if np.linalg.norm(n_W) < 1e-9:
                continue
            p_W = np.mean([c.p_W for c in contacts], axis=0)
            n_W /= np.linalg.norm(n_W)
            g = generalized_normal(task, q_free[k], p_W, n_W, scales)
            samples.append((part, q_free[k], g, n_W, pairs.pop()))

    if not samples:
        raise GeometryError("no C-surface within reach of the workspace: the moving part never touches the "
                            "environment there; widen workspace or move the parts")
    surfaces = _cluster_surfaces(task, oracle, samples, scales)
    formations = find_formations(task, oracle, surfaces, step, scales)
    rotates = any(task.rotational)
    hyps = [Hypothesis(name=FREE, surfaces=(), points=np.zeros((0, n)), normals=np.zeros((0, n)))]
    for i, s in enumerate(surfaces):
        extra = [f[1] for f in formations if i in f[0]]
        pts = np.vstack([_densify(s.points, step)] + extra) if extra else _densify(s.points, step)
        hyps.append(Hypothesis(name=s.letter, surfaces=(i,), points=pts, normals=s.normal[None, :],
                               parts=frozenset({s.part_name}), contacts=(s.contact,), rotates=rotates))
    for members, pts, convex in formations:
        name = "".join(sorted(surfaces[i].letter for i in members))
        # a formation's set is closed: it holds the vertices where it meets a third surface
        ends = [f[1] for f in formations if set(members) < set(f[0])]
        pts = np.vstack([pts] + ends) if ends else pts
        hyps.append(Hypothesis(name=name, surfaces=tuple(members), points=pts,
                               normals=np.stack([surfaces[i].normal for i in members]), convex=convex,
                               parts=frozenset(surfaces[i].part_name for i in members),
                               contacts=tuple(surfaces[i].contact for i in members), rotates=rotates))
    trees = tuple(None if h.is_free else cKDTree(h.points / U) for h in hyps)
    return ContactSpace(dofs=task.dofs, scales=scales, U=U, domain=domain, surfaces=tuple(surfaces),
                        hypotheses=tuple(hyps), step=step, trees=trees, oracle=oracle, fcl_queries=oracle.queries)


def _cluster_surfaces(task: Task, oracle: ContactOracle, samples, scales) -> list[Surface]:
    """Group boundary samples into C-surfaces by part and touching feature pair."""
    groups: dict[tuple, dict] = {}
    for part, q, g, n_W, pair in samples:
        grp = groups.setdefault((part, pair), {"part": part, "pair": pair, "g": g, "q": [], "n_W": []})
        grp["q"].append(q)
        grp["n_W"].append(n_W)
    # samples at C-obstacle edges can carry a stray normal: keep groups that form a surface
    kept = []
    for grp in groups.values():
        if len(grp["q"]) < 3:
            continue
        try:
            grp["contact"] = BasicContact.from_features(task.dofs, scales, oracle.polytope(MOVING),
                                                        oracle.polytope(part=grp["part"]), grp["pair"], grp["q"][0])
        except ValueError:  # lower-dimensional features (vertex-vertex, ...): where surfaces meet
            continue
        kept.append(grp)
    kept.sort(key=lambda grp: (grp["part"], *np.mean(grp["q"], axis=0)))
    out = []
    letters = string.ascii_lowercase
    if len(kept) > len(letters):
        raise GeometryError(f"{len(kept)} C-surfaces found; at most {len(letters)} are supported")
    for i, grp in enumerate(kept):
        pts = np.asarray(grp["q"])
        # the normal of the group's first sample: on a flat C-surface every sample has it
        out.append(Surface(letter=letters[i], part=grp["part"], part_name=task.environment[grp["part"]].name,
                           normal=grp["g"], points=pts, contact_W=np.mean(grp["n_W"], axis=0), contact=grp["contact"]))
    return out


def _densify(points: np.ndarray, step: np.ndarray, k: int = 8) -> np.ndarray:
    """Add points along segments between neighbouring samples of a surface (k per pair)."""
    if len(points) < 2:
        return points
    tree = cKDTree(points / step)
    pairs = np.array(sorted(tree.query_pairs(r=1.6)))
    if len(pairs) == 0:
        return points
    t = (np.arange(1, k) / k)[:, None, None]
    a, b = points[pairs[:, 0]], points[pairs[:, 1]]
    mids = (a[None] + t * (b - a)[None]).reshape(-1, points.shape[1])
    return np.vstack([points, mids])
