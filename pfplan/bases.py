"""Orthonormal bases (Gram–Schmidt) and convex hulls as outward-wound triangles."""

from __future__ import annotations

import numpy as np

from pfplan.arrays import norm


def orthonormal_basis(vectors, n: int, tol: float = 1e-6) -> np.ndarray:
    """Gram–Schmidt rows of ``vectors`` (shape (k, n)), in order, keeping their orientation.

    Each output row has a positive dot product with its input vector (the sign matters:
    the force along it is regulated to a positive ``F_d``); vectors dependent on the
    previous ones are dropped. Returns shape (m, n), m ≤ k; (0, n) when there are none.

    >>> orthonormal_basis([[0.0, 2.0], [1.0, 1.0], [3.0, 3.0]], 2).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    out: list[np.ndarray] = []
    for v in np.asarray(vectors, float).reshape(-1, n):
        w = v.copy()
        for b in out:  # modified Gram-Schmidt: one projection at a time
            w -= (w @ b) * b
        size = norm(w)  # np.linalg.norm's bits (pfplan.arrays.norm)
        if size > tol * max(norm(v), 1.0):
            out.append(w / size)
    return np.array(out).reshape(-1, n)


def hull_triangles(points: np.ndarray) -> np.ndarray:
    """The faces of the convex hull of ``points`` (k, 3), as vertex indices (m, 3) wound
    counter-clockwise seen from outside (right-hand normals point out; Qhull's facets).

    >>> hull_triangles(np.eye(3).tolist() + [[0.0, 0.0, 0.0]]).shape
    (4, 3)
    """
    from scipy.spatial import ConvexHull

    points = np.asarray(points, float)
    hull = ConvexHull(points)
    faces = []
    for simplex, eq in zip(hull.simplices, hull.equations):
        a, b, c = points[simplex]
        faces.append(simplex[[0, 2, 1]] if np.dot(np.cross(b - a, c - a), eq[:3]) < 0 else simplex)
    return np.array(faces, dtype=int).reshape(-1, 3)
