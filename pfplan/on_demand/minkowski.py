"""A convex part's C-obstacle at a fixed rotation, exactly: a Minkowski difference (DESIGN.md §3, §11).

With the moving part's rotation ``R = R_WM`` held fixed, a point ``m`` of it (frame M) is at
``R m + t`` in the world, ``t`` the frame's origin (the configuration's translations). The part
overlaps the convex environment part ``P`` exactly when ``t`` lies in ``conv{e - R m}`` over ``P``'s
vertices ``e`` and the moving part's vertices ``m``. Each face of that hull is one basic contact: its
outward unit normal ``n`` (world) and offset give ``g(t) = n . t + d`` (m, 0 on the C-surface, > 0
apart, the same number as :meth:`pfplan.features.BasicContact.g` at that rotation), and its feature
pair is named by the support features along ``n`` (environment) and ``-R^T n`` (moving): one moving
vertex and an environment face (vertex-face), a moving face and one environment vertex (face-vertex),
two edges (edge-edge); more vertices on both sides where faces are flush. Pure numpy and qhull.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from pfplan.arrays import norm
from pfplan.features import MOVING, Polytope
from pfplan.on_demand.pieces import cross_rows

#: relative slack (of the hull's size) within which points lie on a face and faces are one
REL_TOL = 1e-9


@dataclass(frozen=True)
class Facet:
    """One face of a C-obstacle at a fixed rotation: a basic contact's C-surface in that slice."""

    part: int  #: environment part index
    normal: np.ndarray  #: (3,) outward unit normal in translation space (world)
    offset: float  #: ``g(t) = normal . t + offset`` (m)
    polygon: np.ndarray  #: (k, 3) the face's corners in order round it (m)
    key: tuple  #: (part, moving feature, environment feature): the contact's name, stable across rotations


def _ordered(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The corners of coplanar points (k, 3) in order round them (their 2-D convex hull)."""
    u = cross_rows(normal, _X if abs(normal[0]) < 0.9 else _Y)
    u /= norm(u)
    v = cross_rows(normal, u)
    flat = np.empty((len(points), 2))
    flat[:, 0], flat[:, 1] = points @ u, points @ v
    if len(points) == 3:
        (x0, y0), (x1, y1), (x2, y2) = flat.tolist()
        idx = np.arange(3)
        if (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) < 0:  # np.cross of the 2-D edges, the same number
            idx = idx[::-1]
        return points[idx]
    return points[ConvexHull(flat).vertices]


_X, _Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


#: two unit normals with a dot product above this are one face's
_SAME_FACE = 1.0 - 1e-12
#: dot products this near :data:`_SAME_FACE` are decided one by one, as ``float(n @ m)``
_NEAR_SAME = 1e-9


def _parallel_to_one(n: np.ndarray, seen: np.ndarray) -> int | None:
    """The first row ``m`` of ``seen`` (k, 3) with ``float(n @ m) > _SAME_FACE``, or None: all rows in one
    product, whose last bits may differ from the one-by-one products; where one lies within
    :data:`_NEAR_SAME` of the threshold they are taken one by one, so the answer is the same."""
    dots = seen @ n
    if (np.abs(dots - _SAME_FACE) <= _NEAR_SAME).any():
        return next((j for j, m in enumerate(seen) if float(n @ m) > _SAME_FACE), None)
    hits = np.flatnonzero(dots > _SAME_FACE)
    return int(hits[0]) if len(hits) else None


def _faces(hull: ConvexHull) -> tuple[np.ndarray, list[np.ndarray]]:
    """The hull's facets grouped into faces: (f, 3) unit normals, each the first of its group's facets in
    qhull's order, and per face the point indices of the corners of every facet in the group (a facet joins
    the first kept face whose normal it is parallel to, :data:`_SAME_FACE`)."""
    seen = np.empty((len(hull.equations), 3))  # the unit normals kept so far, ``seen[:count]``
    corners: list[list] = []
    count = 0
    for eq, simplex in zip(hull.equations, hull.simplices):
        n = eq[:3] / norm(eq[:3])
        j = _parallel_to_one(n, seen[:count]) if count else None
        if j is None:
            seen[count], j = n, count
            count += 1
            corners.append([])
        corners[j].extend(simplex.tolist())
    return seen[:count], [np.unique(c) for c in corners]


def obstacle_facets(env: Polytope, moving: Polytope, part: int, R: np.ndarray) -> list[Facet]:
    """The faces of environment part ``part``'s C-obstacle at rotation ``R`` (3, 3), exactly.

    ``env`` is the part's polytope (world), ``moving`` the moving part's (frame M).

    >>> from pfplan.features import Polytope
    >>> cube = Polytope.from_points(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float))
    >>> fs = obstacle_facets(cube, cube, 0, np.eye(3))  # two unit cubes: a cube of side 2, flush faces
    >>> len(fs), sorted({round(f.offset, 9) for f in fs})
    (6, [-1.0])
    """
    E, M = np.asarray(env.vertices, float), np.asarray(moving.vertices, float)
    RM = M @ R.T
    pts = (E[:, None, :] - RM[None, :, :]).reshape(-1, 3)
    hull = ConvexHull(pts)
    size = float(np.max(np.ptp(pts, axis=0)))
    tol = REL_TOL * size
    normals, corners = _faces(hull)
    facets: list[Facet] = []
    for n, own in zip(normals, corners):
        h = pts @ n
        top_h = h.max()
        top = h >= top_h - tol
        # nearly coplanar facets (normals within 1.4e-6 rad: a part tilted by 1e-9 to 1e-6 rad) are one face;
        # its polygon has the corners of all of them, not only those within ``tol`` of the first one's plane,
        # left where they are (up to 7e-8 m inside that plane, on their neighbouring faces' planes)
        top[own] = True
        d = -float(top_h)
        e_n, m_n = E @ n, RM @ n
        env_ids = set(np.flatnonzero(e_n >= float(e_n.max()) - tol).tolist())
        mov_ids = set(np.flatnonzero(m_n <= float(m_n.min()) + tol).tolist())
        f_env, f_mov = env.feature_with_vertices(env_ids, part), moving.feature_with_vertices(mov_ids, MOVING)
        if f_env is None or f_mov is None:
            continue  # cannot happen for convex polytopes (kept for safety: no name, no contact)
        facets.append(Facet(part=part, normal=n, offset=d, polygon=_ordered(pts[top], n), key=(part, f_mov, f_env)))
    return facets
