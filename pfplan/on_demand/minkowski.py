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

Hull facets whose normals are parallel to within about 1.4e-6 rad (:data:`_SAME_FACE`; linked in chains)
are one face: the triangles qhull makes of a flat face, and, at a turn of 1e-9 to 1e-6 rad, the nearly
coplanar faces a flush pair splits into. The face is named, and its plane taken, by the first of them in
qhull's order (the support plane along that normal: no hull point outside it); its polygon has the corners
of all of them, up to about 1e-7 m inside that plane (tests/test_minkowski.py). Where the merged facets
do not make a convex region, the polygon (their corners' 2-D hull) overlaps nearly coplanar neighbours by up
to the same distance off the hull.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from pfplan.arrays import norm
from pfplan.features import MOVING, Feature, Polytope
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


def _parallel_pairs(normals: np.ndarray) -> np.ndarray:
    """The pairs ``(i, j)``, ``j < i``, of unit normals (f, 3) with ``float(normals[i] @ normals[j]) > _SAME_FACE``
    ((pairs, 2) indices): all dot products in one product, whose last bits may differ from the one-by-one
    products; those within :data:`_NEAR_SAME` of the threshold are taken one by one (only they can be decided
    otherwise), so the answer is the same."""
    dots = normals @ normals.T
    above = dots > _SAME_FACE
    for i, j in zip(*np.nonzero(np.abs(dots - _SAME_FACE) <= _NEAR_SAME)):
        above[i, j] = float(normals[i] @ normals[j]) > _SAME_FACE
    return np.argwhere(np.tril(above, -1))


def _faces(hull: ConvexHull) -> tuple[np.ndarray, list[np.ndarray]]:
    """The hull's facets grouped into faces: (f, 3) unit normals, each the first of its group's facets in
    qhull's order, and per face the point indices (sorted) of the corners of every facet in the group.

    Two facets are one face's when their normals are parallel (:data:`_SAME_FACE`), and so, by a chain of
    such facets, are all the facets linked to them: a facet parallel to two faces' facets joins the two. (A
    facet joining only the first face with a facet parallel to it, a 1e-6 rad turn about y split the peg's
    wall's underside, three facets 1.0e-12 apart in their normals' dot product, into overlapping faces.)
    """
    normals = np.empty((len(hull.equations), 3))
    for i, eq in enumerate(hull.equations):
        normals[i] = eq[:3] / norm(eq[:3])
    # the groups are the connected components of the parallel pairs, each labelled by its first facet
    # (union-find, the smaller root kept)
    root = list(range(len(normals)))

    def find(x: int) -> int:
        while root[x] != x:
            root[x] = root[root[x]]
            x = root[x]
        return x

    for i, j in _parallel_pairs(normals).tolist():
        a, b = find(i), find(j)
        if a != b:
            root[max(a, b)] = min(a, b)
    group = np.array([find(i) for i in range(len(normals))], dtype=int)
    firsts = np.unique(group)  # a group's label is its first facet's index
    return normals[firsts], [np.unique(hull.simplices[group == g]) for g in firsts]


def _feature_holding(poly: Polytope, ids: set, part: int) -> Feature | None:
    """The feature whose vertices are exactly ``ids``, else the smallest edge or face holding them all (first
    in the polytope's order), else None. A support set within the tolerance can be part of a face: a face
    tilted by a few nanoradians has its corners within ``tol`` of the support and one just past it."""
    found = poly.feature_with_vertices(ids, part)
    if found is not None:
        return found
    holding = [(len(vs), kind, i) for kind, features in (("edge", poly.edges), ("face", poly.faces))
               for i, vs in enumerate(features) if ids <= set(vs)]
    return Feature(part, *min(holding, key=lambda c: c[0])[1:]) if holding else None


#: (m) how far beyond a plane of ``outside``'s box every corner of a face must lie for it to be skipped: far
#: more than the clipping's tolerance and the rounding of its interpolated corners
OUTSIDE_MARGIN = 1e-9


def obstacle_facets(env: Polytope, moving: Polytope, part: int, R: np.ndarray,
                    outside: np.ndarray | None = None) -> list[Facet]:
    """The faces of environment part ``part``'s C-obstacle at rotation ``R`` (3, 3), exactly.

    ``env`` is the part's polytope (world), ``moving`` the moving part's (frame M). ``outside`` (3, 2), a box
    of translations (m): faces whose corners all lie more than :data:`OUTSIDE_MARGIN` beyond one of its
    planes are left out before they are ordered and named (clipped to the box they would be nothing; most
    faces of a large part's C-obstacle are such).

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
    if outside is not None:
        lo, hi = np.asarray(outside, float)[:, 0] - OUTSIDE_MARGIN, np.asarray(outside, float)[:, 1] + OUTSIDE_MARGIN
    for n, own in zip(normals, corners):
        if outside is not None and ((pts[own].min(axis=0) > hi) | (pts[own].max(axis=0) < lo)).any():
            continue  # wholly beyond one plane of the box
        # the face's polygon: the corners of all its hull facets (nearly coplanar ones included, up to 7e-8 m
        # inside the first one's plane, left where they are: on their neighbouring faces' planes); points near
        # the plane but not on these facets are on neighbouring faces (or inside this one) and are left out
        d = -float((pts @ n).max())  # the support plane: no hull point outside it
        e_n, m_n = E @ n, RM @ n
        env_ids = set(np.flatnonzero(e_n >= float(e_n.max()) - tol).tolist())
        mov_ids = set(np.flatnonzero(m_n <= float(m_n.min()) + tol).tolist())
        f_env, f_mov = _feature_holding(env, env_ids, part), _feature_holding(moving, mov_ids, MOVING)
        if f_env is None or f_mov is None:
            continue  # cannot happen for convex polytopes (kept for safety: no name, no contact)
        facets.append(Facet(part=part, normal=n, offset=d, polygon=_ordered(pts[own], n), key=(part, f_mov, f_env)))
    return facets
