"""Finding the C-obstacle boundary with yes/no collision queries (DESIGN.md §3, steps 1–2 of
:mod:`pfplan.contact_sampling`).

* :func:`reach_box`: the configurations outside which the moving part cannot touch an
  environment part (a bound from bounding boxes, or spheres with rotations);
* :func:`classify_grid`: colliding/free at every point of a grid of true configurations,
  coarse to fine with a rotational dof (whole blocks settled by certified separating-axis
  clearances, :mod:`pfplan.separation`), the same classification as point by point;
* :func:`bisect_segments`: grid edges whose ends differ, bisected with ``collide`` to the boundary.

Never by signed distance (shared/DEPENDENCIES.md: it can abort the process on touching shapes).
"""

from __future__ import annotations

import numpy as np

from pfplan.dofs import world_axis
from pfplan.geometry import part_vertices
from pfplan.oracle import ContactOracle
from pfplan.spec import Task


def reach_box(task: Task, part: int, domain: np.ndarray) -> np.ndarray | None:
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



def bisect_segments(oracle: ContactOracle, part: int, q_free: np.ndarray, q_in: np.ndarray, iters: int) -> tuple:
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



def classify_grid(oracle: ContactOracle, part: int, axes: list[np.ndarray], rotational: tuple[bool, ...],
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
        idx = block_points(lo, size, shape)
        pts = np.stack([axes[i][idx[:, i]] for i in range(n)], axis=1)
        out[tuple(idx.T)] = oracle.colliding_many(pts, part)
    return out


def block_points(lo: np.ndarray, size: int, shape: tuple[int, ...]) -> np.ndarray:
    """Grid indices (p, n) of the points of blocks with first corners ``lo`` (b, n) and ``size``
    points a side, clipped to the grid ``shape``: block by block, each in ``meshgrid(..., indexing="ij")``
    order (all blocks at once, through one array of the offsets of a whole block).

    >>> block_points(np.array([[0, 0], [2, 3]]), 2, (3, 4)).tolist()
    [[0, 0], [0, 1], [1, 0], [1, 1], [2, 3]]
    """
    n = len(shape)
    offsets = np.stack(np.meshgrid(*[np.arange(size)] * n, indexing="ij"), axis=-1).reshape(-1, n)
    cand = lo[:, None, :] + offsets[None]  # (b, size**n, n)
    inside = np.all(cand < np.minimum(lo + size, shape)[:, None, :], axis=2)
    return cand[inside]
