"""Building the contact space (DESIGN.md §3): C-surfaces, contact formations and generalized normals.

The C-obstacle boundary is found by sampling with the contact oracle (:mod:`pfplan.oracle`;
FCL for a task), never by signed distance:

1. a grid of true configurations (spacing ``g``) covering the measured-configuration
   domain widened by the position uncertainty is classified colliding/free, part by part,
   only where the part can be reached (a bound from bounding boxes or spheres); with a
   rotational dof coarse to fine, whole blocks settled by certified separating-axis
   clearances (:func:`pfplan.boundary_search.classify_grid`, :mod:`pfplan.separation`), the same classification;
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

Steps 1–2 are :mod:`pfplan.boundary_search`; the result is a :class:`~pfplan.contact_space.ContactSpace`.
"""

from __future__ import annotations

import string

import numpy as np
from scipy.spatial import cKDTree

from pfplan.arrays import norm
from pfplan.boundary_search import bisect_segments, classify_grid, reach_box
from pfplan.contact_space import FREE, ContactSpace, Hypothesis, Surface
from pfplan.errors import GeometryError
from pfplan.fcl_scene import Scene
from pfplan.features import MOVING, BasicContact
from pfplan.formations import find_formations
from pfplan.geometry import dof_scales
from pfplan.kinematics import full_configurations, rotations_rpy
from pfplan.oracle import ContactOracle
from pfplan.spec import Task


def generalized_normals(task: Task, Q: np.ndarray, P_W: np.ndarray, N_W: np.ndarray, scales: np.ndarray,
                        eps: float = 1e-7) -> np.ndarray:
    """Unit generalized normals ``J^T n`` in scaled coordinates (DESIGN.md §2) of boundary samples:
    rows ``Q`` (k, n), contact points ``P_W`` and world normals ``N_W`` (k, 3) -> (k, n).

    ``J = dp_W/dq`` of the contact point fixed in the moving frame is taken by central differences
    (step ``eps``). :func:`pfplan.kinematics.point_jacobian` is the exact one (the basic contacts use
    it); the sampled surface normals still come from these differences because the shipped plan
    files carry their rounding: the hybrid specs' force bases are written unrounded, and the chamfer
    task's differ by up to 1e-12 with the exact Jacobian. The numbers are those of one sample at a
    time bit for bit (numpy's stacked ``matmul`` multiplies each matrix of the stack as it would
    alone; tests/test_contact_sampling.py keeps the per-sample computation as the reference).
    """
    Q, P_W, N_W = (np.asarray(a, dtype=float) for a in (Q, P_W, N_W))
    k, n = Q.shape
    if k == 0:
        return np.zeros((0, n))
    step = np.eye(n) * eps
    rows = np.concatenate([Q[:, None], Q[:, None] + step[None], Q[:, None] - step[None]], axis=1)  # (k, 2n+1, n)
    full = full_configurations(task.dofs, rows.reshape(-1, n))
    X = np.zeros((k * (2 * n + 1), 4, 4))
    X[:, :3, :3] = rotations_rpy(full[:, 3:])
    X[:, :3, 3] = full[:, :3]
    X[:, 3, 3] = 1.0
    X = X.reshape(k, 2 * n + 1, 4, 4)
    R0 = X[:, 0, :3, :3].transpose(0, 2, 1)  # the transposed view the per-sample computation multiplies by
    p_M = np.matmul(R0, (P_W - X[:, 0, :3, 3])[:, :, None])  # (k, 3, 1)
    J = np.zeros((k, 3, n))
    for i in range(n):
        Xp, Xm = X[:, 1 + i], X[:, 1 + n + i]
        J[:, :, i] = ((np.matmul(Xp[:, :3, :3], p_M)[:, :, 0] + Xp[:, :3, 3])
                      - (np.matmul(Xm[:, :3, :3], p_M)[:, :, 0] + Xm[:, :3, 3])) / (2 * eps)
    g = np.matmul(J.transpose(0, 2, 1), N_W[:, :, None])[:, :, 0] / scales
    norm = np.sqrt(np.matmul(g[:, None, :], g[:, :, None])[:, 0, 0])
    return np.where((norm > 1e-12)[:, None], g / np.where(norm > 1e-12, norm, 1.0)[:, None], g)



def mean_rows(rows: list[np.ndarray]) -> np.ndarray:
    """``np.mean(rows, axis=0)`` of a list of vectors, bit for bit (numpy's mean is this sum over the
    first axis divided by the count), without its wrappers.

    >>> mean_rows([np.array([1.0, 2.0]), np.array([2.0, 4.0])]).tolist()
    [1.5, 3.0]
    """
    return np.add.reduce(np.array(rows), axis=0) / len(rows)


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
        box = reach_box(task, part, domain)
        if box is None:
            continue
        axes = [np.arange(lo - step[i], hi + 2 * step[i], step[i]) for i, (lo, hi) in enumerate(box)]
        grids = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([g.ravel() for g in grids], axis=1)
        inside = classify_grid(oracle, part, axes, task.rotational)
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
        q_free, q_in = bisect_segments(oracle, part, q_free0, q_in0, iters)
        keep = ~(np.any(q_free < domain[:, 0], axis=1) | np.any(q_free > domain[:, 1], axis=1))
        # the point must lie on the boundary of the union: no other part penetrated
        for other in range(len(task.environment)):
            if other != part and keep.any():
                rows = np.flatnonzero(keep)
                keep[rows[oracle.colliding_many(q_free[rows], other)]] = False
        found = []  # (k, p_W, n_W, feature pair) of the boundary points kept
        for k in np.flatnonzero(keep):
            probe = q_free[k] + 4.0 * (q_in[k] - q_free[k])
            contacts = oracle.contacts(probe, part)
            # one basic contact: every contact point named by the same, identified, feature pair
            pairs = {c.features for c in contacts}
            if len(pairs) != 1 or None in pairs:
                continue
            n_W = mean_rows([c.n_W for c in contacts])
            size = norm(n_W)
            if size < 1e-9:
                continue
            p_W = mean_rows([c.p_W for c in contacts])
            n_W /= size
            found.append((k, p_W, n_W, pairs.pop()))
        if found:
            rows = [f[0] for f in found]
            G = generalized_normals(task, q_free[rows], np.array([f[1] for f in found]),
                                    np.array([f[2] for f in found]), scales)
            samples.extend((part, q_free[k], g, n_W, pair) for (k, _, n_W, pair), g in zip(found, G))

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
