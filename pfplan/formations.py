"""Contact formations (DESIGN.md §3): where sampled C-surfaces meet.

Two C-surfaces whose samples come within a grid step meet in a contact formation (an edge
or vertex of the C-obstacle); its points are the samples projected onto both surfaces (the
planes of the sampled normals through the median of each surface's samples); in 3 dof,
three surfaces that meet pairwise may also meet at a vertex. A formation is *concave* when
the free space near it is the intersection of the surfaces' free half-spaces (a corner the
part can sit in), *convex* otherwise. Every point is checked with the contact oracle to
touch without penetrating.
"""

from __future__ import annotations

from itertools import combinations
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from pfplan.oracle import ContactOracle
from pfplan.spec import Task

if TYPE_CHECKING:
    from pfplan.contact_space import Surface


def find_formations(task: Task, oracle: ContactOracle, surfaces: list[Surface], step, scales) -> list[tuple]:
    """Pairs (and, in 3 dof, triples) of C-surfaces that meet: ``(members, points (k, n), convex)``."""
    out = []
    for i, j in combinations(range(len(surfaces)), 2):
        si, sj = surfaces[i], surfaces[j]
        if abs(np.dot(si.normal, sj.normal)) > 1 - 1e-6:
            continue  # parallel surfaces do not meet in a formation
        ti = cKDTree(si.points / step)
        near = ti.query_ball_point(sj.points / step, r=2.5)
        cand = [sj.points[k] for k, lst in enumerate(near) if lst]
        if not cand:
            continue
        # project onto both (locally flat) surfaces in scaled coordinates
        N = np.stack([si.normal, sj.normal])
        ci = np.median(si.points * scales @ si.normal)
        cj = np.median(sj.points * scales @ sj.normal)
        pts = []
        for q in cand:
            x = q * scales
            # minimal-norm correction with N x = c
            r = np.array([ci - si.normal @ x, cj - sj.normal @ x])
            x = x + N.T @ np.linalg.solve(N @ N.T, r)
            pts.append(x / scales)
        pts = np.unique(np.round(np.asarray(pts) / (1e-6 * step), 0), axis=0) * (1e-6 * step)
        # keep only points on the C-obstacle boundary (touching, not penetrating) that lie on
        # both sampled surfaces: within 1.5 grid steps of each (two surfaces whose planes cross
        # where neither reaches, e.g. across a narrow slot, do not form a formation)
        tol = 1e-3 * float(np.min(step))
        tj = cKDTree(sj.points / step)

        def touches_both(p):
            if np.max(oracle.penetration_many(p[None])) > tol:
                return False
            return ti.query(p / step, p=np.inf)[0] <= 1.5 and tj.query(p / step, p=np.inf)[0] <= 1.5

        pts = np.asarray([p for p in pts if touches_both(p)]).reshape(-1, len(scales))
        if len(pts) == 0:
            continue
        # convex or concave: a point on the free side of i only
        t = (si.normal - sj.normal) / scales
        t /= np.linalg.norm(t)
        eps = float(np.min(step))
        v = pts[len(pts) // 2]
        convex = not oracle.colliding_many((v + eps * t)[None])[0]
        out.append(((i, j), pts, convex))
    if task.n >= 3:
        out += _vertices(oracle, surfaces, out, step, scales)
    return out


def _vertices(oracle: ContactOracle, surfaces: list[Surface], pairs, step, scales):
    """Three C-surfaces meeting at a point (3 dof): where each two of them meet already.

    The point solves the three (flat) surfaces' equations; it must touch without
    penetrating and lie on all three sampled surfaces. It is concave when all three edges
    are, convex otherwise (an approximation: mixed vertices are treated as convex).
    """
    edges = {members: (pts, convex) for members, pts, convex in pairs}
    out = []
    tol = 1e-3 * float(np.min(step))
    for i, j, k in combinations(range(len(surfaces)), 3):
        if not all(e in edges for e in ((i, j), (i, k), (j, k))):
            continue
        N = np.stack([surfaces[m].normal for m in (i, j, k)])
        if abs(np.linalg.det(N)) < 1e-6:
            continue
        c = np.array([np.median(surfaces[m].points * scales @ surfaces[m].normal) for m in (i, j, k)])
        p = np.linalg.solve(N, c) / scales
        trees = [cKDTree(surfaces[m].points / step) for m in (i, j, k)]
        if np.max(oracle.penetration_many(p[None])) > tol or any(t.query(p / step, p=np.inf)[0] > 1.5 for t in trees):
            continue
        convex = any(edges[e][1] for e in ((i, j), (i, k), (j, k)))
        out.append(((i, j, k), p[None, :], convex))
    return out
