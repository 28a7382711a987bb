"""Certified clearances between convex polytopes, by separating axes (no FCL).

For two convex polytopes ``A`` and ``B`` and a unit axis ``n``, the gap between their
projections, ``gap(n) = max(min_B n.x - max_A n.x, min_A n.x - max_B n.x)``, is a lower
bound of their distance when positive (a slab of that width separates them). The axes
tried are the face normals of both and the cross products of their edge directions,
which hold every face normal of the Minkowski difference; so

* some ``gap(n) > 0``: the polytopes are apart, by at least ``max_n gap(n)``;
* every ``gap(n) <= 0``: they overlap, and ``min_n -gap(n)`` is exactly the penetration
  depth (the distance from the origin to the boundary of the Minkowski difference is
  reached along one of its face normals, and no other axis gives less).

The contact space uses these to settle blocks of its sampling grid without asking FCL
(:func:`pfplan.boundary_search.classify_grid`): FCL's unsigned ``distance`` between boxes
can overestimate the distance (a peg 2 mm from a rim's corner was reported 9.2 mm away,
its nearest points 9 mm apart along the boxes' common depth axis), and its penetration
depth is not exact for ``Convex``, so neither can certify a block.
"""

from __future__ import annotations

import numpy as np

from pfplan.features import Polytope


def edge_directions(poly: Polytope) -> np.ndarray:
    """(e, 3) the distinct unit edge directions of a polytope (one of each opposite pair)."""
    if not poly.edges:
        return np.zeros((0, 3))
    d = np.array([poly.vertices[b] - poly.vertices[a] for a, b in poly.edges], dtype=float)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # orient each so that its first non-zero coordinate is positive, then merge duplicates
    first = np.argmax(np.abs(d) > 1e-9, axis=1)
    d *= np.sign(d[np.arange(len(d)), first])[:, None]
    return np.unique(np.round(d, 12), axis=0)


def separation_many(moving: Polytope, R: np.ndarray, t: np.ndarray, env: Polytope,
                    chunk: int = 4096) -> np.ndarray:
    """Signed clearance (k,) of a moving polytope placed at poses ``(R, t)`` from a fixed one (m).

    Parameters
    ----------
    moving : the moving polytope, in its own frame.
    R, t : (k, 3, 3) rotations and (k, 3) translations placing it in the world.
    env : the fixed polytope, world frame.

    Returns
    -------
    (k,) array: ``> 0`` apart by at least that much; ``<= 0`` overlapping (or touching) by
    exactly minus that much (the penetration depth).

    >>> cube = Polytope.from_points(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float))
    >>> R = np.repeat(np.eye(3)[None], 3, axis=0)
    >>> t = np.array([[1.5, 0.0, 0.0], [0.75, 0.0, 0.0], [2.0, 2.0, 0.0]])
    >>> separation_many(cube, R, t, cube).round(6).tolist()
    [0.5, -0.25, 1.0]
    """
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    out = np.empty(len(t))
    nA, nB = moving.normals, env.normals
    eA, eB = edge_directions(moving), edge_directions(env)
    VB = env.vertices
    for s in range(0, len(t), chunk):
        Rk, tk = R[s:s + chunk], t[s:s + chunk]
        k = len(tk)
        VA = np.einsum("kij,pj->kpi", Rk, moving.vertices) + tk[:, None, :]  # (k, p, 3) world
        axes = [np.einsum("kij,fj->kfi", Rk, nA), np.broadcast_to(nB, (k,) + nB.shape)]
        if len(eA) and len(eB):
            dA = np.einsum("kij,ej->kei", Rk, eA)  # (k, eA, 3)
            cross = np.cross(dA[:, :, None, :], eB[None, None, :, :]).reshape(k, -1, 3)
            norm = np.linalg.norm(cross, axis=2, keepdims=True)
            # parallel edges give no axis of their own: replace by a face normal (harmless repeat)
            cross = np.where(norm > 1e-9, cross / np.maximum(norm, 1e-300), axes[1][:, :1, :])
            axes.append(cross)
        N = np.concatenate(axes, axis=1)  # (k, axes, 3)
        pA = np.einsum("kai,kpi->kap", N, VA)
        pB = np.einsum("kai,pi->kap", N, VB)
        gap = np.maximum(pB.min(axis=2) - pA.max(axis=2), pA.min(axis=2) - pB.max(axis=2))  # (k, axes)
        out[s:s + k] = gap.max(axis=1)
    return out
