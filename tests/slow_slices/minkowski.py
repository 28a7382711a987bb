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

from pfplan.features import MOVING, Polytope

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
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    flat = np.c_[points @ u, points @ v]
    if len(points) == 3:
        idx = np.arange(3)
        if np.cross(flat[1] - flat[0], flat[2] - flat[0]) < 0:
            idx = idx[::-1]
        return points[idx]
    return points[ConvexHull(flat).vertices]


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
    facets: list[Facet] = []
    seen: list[np.ndarray] = []
    for eq in hull.equations:
        n = eq[:3] / np.linalg.norm(eq[:3])
        if any(float(n @ m) > 1.0 - 1e-12 for m in seen):
            continue
        seen.append(n)
        h = pts @ n
        top = h >= h.max() - tol
        d = -float(h.max())
        env_ids = set(np.flatnonzero(E @ n >= float(np.max(E @ n)) - tol).tolist())
        mov_ids = set(np.flatnonzero(RM @ n <= float(np.min(RM @ n)) + tol).tolist())
        f_env, f_mov = env.feature_with_vertices(env_ids, part), moving.feature_with_vertices(mov_ids, MOVING)
        if f_env is None or f_mov is None:
            continue  # cannot happen for convex polytopes (kept for safety: no name, no contact)
        facets.append(Facet(part=part, normal=n, offset=d, polygon=_ordered(pts[top], n), key=(part, f_mov, f_env)))
    return facets
