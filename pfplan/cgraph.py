"""Contiguity of PF-states (DESIGN.md §3): the CGraph, and the SP frontiers it rests on.

Two PF-states are contiguous when their common frontier in PF-space has dimension 2n-1:

* same SP: the null state with each force state; two force states whose direction
  regions share a boundary on the sphere of directions (``Partition.force_contiguous``,
  from :mod:`pfplan.force_regions`: an arc in 3 dof, a common end in 2 dof);
* SPs sharing a frontier of dimension n-1 (on the grid: at least ``MIN_FACES`` shared cell
  faces, so SPs meeting at a corner point are not contiguous, or every face an SP of fewer
  cells can share: a one-cell SP, whose every frontier is one face): null with null, and force
  with force when their direction regions share directions (a non-empty interior).

The frontier normals ``n_sc`` the operator rules need are estimated at each shared cell
face from the gradient of the box distance of the hypotheses that enter or leave the
label there (in scaled coordinates, pointing from ``s`` into ``c``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from pfplan.pfstates import Partition

#: shared cell faces needed for two SPs to have a frontier of dimension n-1
MIN_FACES = 2


@dataclass
class Frontiers:
    """SP adjacency with the outward frontier normals of each ordered pair."""

    faces: dict[tuple[int, int], int]  #: (p, c) with p < c -> number of shared cell faces
    normals: dict[tuple[int, int], np.ndarray]  #: (p, c) ordered -> (k, n) unit normals from p into c
    #: SP -> its number of grid cells, for the SPs of fewer than ``MIN_FACES`` cells (the rest: none given)
    small: dict[int, int] = field(default_factory=dict)
    #: shared cell faces that make a frontier (``MIN_FACES``; six dofs: one, :mod:`pfplan.on_demand.six_dof`)
    min_faces: int = MIN_FACES

    def adjacent(self, p: int, c: int) -> bool:
        """Whether SPs ``p`` and ``c`` share a frontier of dimension n-1: at least ``MIN_FACES`` cell faces, or
        at least as many as the smaller one has cells. A one-cell SP shares one face with each neighbour, so
        the ``MIN_FACES`` rule alone left it no neighbour: an island whose states lead only to each other
        (peg-rz-002 and peg-ry-000 of the seed-1 rotating family: the one-cell SPs ``cdel`` and ``cdk``
        within the start region, so no plan from their null states ``cdelO`` and ``cdkO_2``)."""
        need = min(self.min_faces, self.small.get(p, MIN_FACES), self.small.get(c, MIN_FACES))
        return self.faces.get((min(p, c), max(p, c)), 0) >= need


def sp_faces(grid: np.ndarray):
    """Per axis ``ax`` with a face between two SPs: ``(ax, lo, hi, diff)``, the SP grid moved to put
    ``ax`` first, its cells below and above each face along it, and where the two are different SPs."""
    for ax in range(grid.ndim):
        a = np.moveaxis(grid, ax, 0)
        lo, hi = a[:-1], a[1:]
        diff = (lo != hi) & (lo >= 0) & (hi >= 0)
        if diff.any():
            yield ax, lo, hi, diff


def frontiers(part: Partition) -> Frontiers:
    """Find which SPs share a frontier and its normals."""
    cs = part.cs
    grid = part.sp_grid
    n = grid.ndim
    faces: dict[tuple[int, int], int] = {}
    raw: dict[tuple[int, int], list] = {}
    for ax, lo, hi, diff in sp_faces(grid):
        where = np.argwhere(diff)
        sp_lo, sp_hi = lo[diff], hi[diff]  # the SPs on either side of each face, in `where` order
        # face midpoints: the lower cell's index (back in dof order) plus half a cell along ax
        orig = np.empty_like(where)
        orig[:, ax] = where[:, 0]
        orig[:, [i for i in range(n) if i != ax]] = where[:, 1:]
        lo_pts = part.origin + orig * part.cell
        hi_pts = lo_pts + part.cell * np.eye(n)[ax]
        z = _bisect_label(part, lo_pts, hi_pts, part.label_grid[tuple(orig.T)])
        for k in range(len(z)):
            p, c = int(sp_lo[k]), int(sp_hi[k])
            key = (min(p, c), max(p, c))
            faces[key] = faces.get(key, 0) + 1
            raw.setdefault(key, []).append((z[k], (1 if p < c else -1) * np.eye(n)[ax]))
    normals = {}
    for (p, c), lst in raw.items():
        zs = np.asarray([z for z, _ in lst]) * cs.scales
        axis = np.asarray([e for _, e in lst])
        nr = _fit_normals(zs, axis, radius=2.5 * float(np.max(part.cell * cs.scales)))
        nr = np.unique(np.round(nr[np.all(np.isfinite(nr), axis=1)], 2), axis=0)
        nr = nr[np.linalg.norm(nr, axis=1) > 0.5]
        nr /= np.linalg.norm(nr, axis=1, keepdims=True)
        normals[(p, c)] = nr
        normals[(c, p)] = -nr
    return Frontiers(faces=faces, normals=normals, small=small_sps(grid))


def small_sps(grid: np.ndarray) -> dict[int, int]:
    """SP -> its number of cells in the SP grid (-1: no SP), for the SPs of fewer than ``MIN_FACES`` cells."""
    counts = np.bincount(grid[grid >= 0].ravel())
    return {int(p): int(k) for p, k in enumerate(counts) if 0 < k < MIN_FACES}


def _bisect_label(part: Partition, a: np.ndarray, b: np.ndarray, label_a: np.ndarray, iters: int = 20):
    """Points between ``a`` and ``b`` (k, n) where the SP label stops being ``label_a``.

    The same bisection as asking :meth:`ContactSpace.labels` at every step, with fewer
    queries: the box distance to a hypothesis changes by at most ``max_i |x_i - y_i| / U_i``
    between two points (it is a distance in that norm), so a hypothesis whose distance is
    farther from 1 than the rest of the bisection can move keeps its bit until the end and
    is not asked again for that segment. Between queries the same bound answers too: a
    distance asked at ``t_q`` decides the bit at a later ``t`` when it is farther from 1 than
    the segment moves from ``t_q`` to ``t``, and so does the sample found nearest there when
    its own distance from the new point is within 1 (the box distance is the least over the
    samples, and this is the value the tree computes for that sample); the tree is asked only
    where neither decides.
    """
    cs = part.cs
    k = len(a)
    lo, hi = np.zeros(k), np.ones(k)
    if k == 0:
        return a.copy()
    reach = np.max(np.abs(b - a) / cs.U, axis=1)  # (k,) how far the whole segment moves
    want = np.asarray(label_a, dtype=np.int64) & ~np.int64(1)
    fixed_ok = np.ones(k, bool)  # the hypotheses settled so far agree with label_a
    open_: dict[int, np.ndarray] = {}  # hypothesis -> rows where its bit may still change
    x_lo, x_hi = np.minimum(a, b) / cs.U, np.maximum(a, b) / cs.U
    for j in range(1, len(cs.hypotheses)):
        pts = cs.hypotheses[j].points / cs.U
        if len(pts) == 0:
            rows = np.zeros(0, int)
        else:  # the segments whose boxes may meet the hypothesis's samples
            near = np.all((x_hi + 1.0 + 1e-9 >= pts.min(axis=0)) & (x_lo - 1.0 - 1e-9 <= pts.max(axis=0)), axis=1)
            rows = np.flatnonzero(near)
        bit = ((want >> j) & 1).astype(bool)
        fixed_ok[bit & ~np.isin(np.arange(k), rows)] = False  # out of reach, but in label_a
        if len(rows):
            open_[j] = rows
    # hypothesis -> per row the last distance asked, the t it was asked at, and the nearest sample found
    # there (in q / U; inf where none within the bound): (k,), (k,), (k, n)
    asked: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for _ in range(iters):
        t = 0.5 * (lo + hi)
        x = a + t[:, None] * (b - a)
        left = 0.5 * (hi - lo) * reach + 1e-9  # how far the bisection can still move from x
        # compare contact bits only (free is not a C-surface and has no frontier of its own)
        same = fixed_ok.copy()
        for j, rows in list(open_.items()):
            rows = rows[fixed_ok[rows]]
            if len(rows):
                d_at, t_at, p_at = asked.setdefault(j, (np.full(k, np.inf), np.full(k, np.nan),
                                                        np.full((k, x.shape[1]), np.inf)))
                moved = np.abs(t[rows] - t_at[rows]) * reach[rows] + 1e-9  # from where it was asked (nan: never)
                inside = np.abs(x[rows] / cs.U - p_at[rows]).max(axis=1) <= 1.0  # the nearest sample found
                known = inside | (np.abs(d_at[rows] - 1.0) > moved)
                ask = rows[~known]
                if len(ask):
                    # a distance beyond 1 + left settles its row out of the label: the query needs no
                    # farther bound (a tighter bound prunes the k-d tree search; the answers within it
                    # are the same)
                    d_at[ask], idx = cs.box_nearest(x[ask], j, bound=min(1.5, 1.0 + float(left[ask].max()) + 1e-6))
                    pts = cs.hypotheses[j].points
                    found = idx < len(pts)
                    p_at[ask[found]] = pts[idx[found]] / cs.U
                    p_at[ask[~found]] = np.inf
                    t_at[ask] = t[ask]
                    moved[~known] = 1e-9
                d = d_at[rows]
                inb = np.where(inside, True, d <= 1.0)
                agree = inb == (((want[rows] >> j) & 1) == 1)
                same[rows] &= agree
                settled = np.abs(d - 1.0) > left[rows] + moved
                fixed_ok[rows[settled & ~agree]] = False
                rows = rows[~settled]
            open_[j] = rows
        lo = np.where(same, t, lo)
        hi = np.where(same, hi, t)
    t = 0.5 * (lo + hi)
    return a + t[:, None] * (b - a)


def _fit_normals(z: np.ndarray, axis: np.ndarray, radius: float) -> np.ndarray:
    """Unit normals of a frontier from its points (k, n), oriented like ``axis`` (k, n)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(z)
    out = []
    n = z.shape[1]
    for k, nb in enumerate(tree.query_ball_point(z, r=radius)):
        normal = axis[k]
        if len(nb) >= n:
            pts = z[nb] - z[nb].mean(axis=0)
            _, sv, vt = np.linalg.svd(pts, full_matrices=True)
            if len(sv) == n and sv[-1] < 0.3 * sv[0]:  # a clear hyperplane, not a corner blob
                normal = vt[-1]
        out.append(normal if normal @ axis[k] >= 0 else -normal)
    return np.asarray(out)
def build_cgraph(part: Partition, fr: Frontiers | None = None) -> nx.Graph:
    """The CGraph: nodes are state names (with attribute ``state``), edges the contiguous pairs."""
    fr = fr or frontiers(part)
    g = nx.Graph()
    for s in part.states:
        g.add_node(s.name, state=s)
    member = {s.index: np.isin(np.arange(len(part.dirs)), s.directions) for s in part.states}
    states = part.states
    for i, s in enumerate(states):
        for t in states[i + 1:]:
            if s.sp == t.sp:
                if s.null_force or t.null_force:
                    ok = s.null_force != t.null_force
                else:
                    ok = (s.index, t.index) in part.force_contiguous
            elif fr.adjacent(s.sp, t.sp):
                if s.null_force and t.null_force:
                    ok = True
                elif not s.null_force and not t.null_force:
                    ok = bool(np.any(member[s.index] & member[t.index]))
                else:
                    ok = False
            else:
                ok = False
            if ok:
                g.add_edge(s.name, t.name)
    return g
