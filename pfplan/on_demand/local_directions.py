"""Candidate directions past 3 dofs from the hypotheses at hand (DESIGN.md §11), not a dense sphere.

The set holds, in scaled coordinates (unit vectors, antipodally symmetric): every generalized normal
given, the sum of each formation's normals, the tangent directions of each formation (an orthonormal
basis of the directions orthogonal to all its normals), the direction towards the goal, and a coarse
sphere (:func:`pfplan.directions.sphere`); each with its negation, repeats (within ``1e-9`` rad)
dropped. A few hundred directions instead of the dense sphere's 40,000 in 6 dof.
"""

from __future__ import annotations

import numpy as np

from pfplan.directions import Directions, from_half, sphere


def _unit_rows(v: np.ndarray) -> np.ndarray:
    v = np.atleast_2d(np.asarray(v, dtype=float))
    norm = np.linalg.norm(v, axis=1)
    return v[norm > 1e-12] / norm[norm > 1e-12, None]


def formation_tangents(normals: np.ndarray) -> np.ndarray:
    """(k, n) an orthonormal basis of the directions orthogonal to every row of ``normals`` (m, n).

    >>> formation_tangents(np.array([[1.0, 0.0, 0.0]])).round(12).tolist()
    [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    N = np.atleast_2d(np.asarray(normals, dtype=float))
    _, s, Vt = np.linalg.svd(N, full_matrices=True)
    rank = int(np.sum(s > 1e-9 * max(s.max(), 1e-300)))
    T = Vt[rank:]
    for i in range(len(T)):  # a fixed sign: the largest component positive
        T[i] *= np.sign(T[i][np.argmax(np.abs(T[i]))])
    return T


def local_directions(formations: list[np.ndarray], goal: np.ndarray | None = None, coarse: int = 64) -> Directions:
    """The candidate directions of DESIGN.md §11 (module docstring).

    Parameters
    ----------
    formations : per hypothesis, its generalized normals (m, n) (one row for a single surface).
    goal : (n,) the direction towards the goal region, scaled coordinates; optional.
    coarse : about how many directions the coarse sphere has.
    """
    n = int(np.asarray(formations[0]).shape[-1]) if formations else len(goal)
    rows = [sphere(n, coarse).vectors]
    for N in formations:
        N = _unit_rows(N)
        if not len(N):
            continue
        rows.append(N)
        if len(N) > 1:
            rows.append(_unit_rows(N.sum(axis=0)))
        rows.append(formation_tangents(N))
    if goal is not None:
        rows.append(_unit_rows(goal))
    v = np.vstack([r for r in rows if len(r)])
    half = []
    for x in v:  # one of each antipodal pair: the one whose largest component is positive
        x = x * np.sign(x[np.argmax(np.abs(x))])
        half.append(x)
    half = np.unique(np.round(np.asarray(half), 12), axis=0)
    keep = [0]
    for i in range(1, len(half)):
        if np.min(np.linalg.norm(half[keep] - half[i], axis=1)) > 1e-9:
            keep.append(i)
    return from_half(half[keep])
