"""Candidate directions on the unit sphere of scaled coordinates, and their neighbours.

Operators and force regions are subsets of one fixed, antipodally symmetric set of unit
directions (DESIGN.md §4, implementation hint), so every rule is a vectorised test.
In 2 dof the set is a ring of ``M`` directions (spacing ``2*pi/M``); in more dof a
golden-spiral point set on the sphere with its nearest neighbours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

#: fraction of a spacing by which the ring is turned, so no direction falls on an axis
_TURN = 0.0173
#: :meth:`Directions.nearest_one` on a ring answers without numpy only when the best direction's dot product
#: (Python's) beats its four ring neighbours' by more than this, relative to ``|v|``: far beyond the last-bit
#: difference between Python's ``a*b + c*d`` and numpy's (BLAS, possibly fused) dot product of the same numbers
RING_GAP = 1e-12


@dataclass(frozen=True)
class Directions:
    """A set of unit directions with a neighbour graph."""

    vectors: np.ndarray  #: (M, n) unit vectors
    edges: np.ndarray  #: (E, 2) index pairs of neighbouring directions
    spacing: float  #: typical angle between neighbours (rad)
    antipode: np.ndarray  #: (M,) index of -v for each v

    @property
    def n(self) -> int:
        return self.vectors.shape[1]

    def __len__(self) -> int:
        return len(self.vectors)

    def nearest(self, v: np.ndarray) -> np.ndarray:
        """Index of the direction nearest to each row of ``v`` (any length, non-zero)."""
        v = v[None] if type(v) is np.ndarray and v.ndim == 1 else np.atleast_2d(v)
        return np.argmax(v @ self.vectors.T, axis=1)

    def nearest_one(self, v) -> int:
        """``int(self.nearest(v)[0])`` for one vector ``v`` (n,) or its list of floats: on a ring of :func:`ring`
        (two dofs), the direction at ``v``'s angle and its neighbours compared in Python numbers, which decides
        whenever the best beats its four nearest neighbours by more than :data:`RING_GAP` (every other direction
        then lies farther round the circle: the same index as numpy's ``argmax``); else, and off a ring, numpy's.
        A run-time shortcut (one reading a decision), where numpy's per-call cost exceeds the work."""
        ring_of = self._ring
        if ring_of is not None:
            x, y = v if type(v) is list else v.tolist()
            size = abs(x) + abs(y)
            if size > 0.0 and size < math.inf:
                m, per_turn, pairs = ring_of
                k = round(math.atan2(y, x) * per_turn - _TURN)
                s = [x * a + y * b for a, b in pairs[k - 2:k + 3]] if 2 <= k <= m - 3 else \
                    [x * a + y * b for a, b in (pairs[(k + i) % m] for i in (-2, -1, 0, 1, 2))]
                i = 1 if s[1] > s[2] else 2
                if s[3] > s[i]:
                    i = 3
                if s[i] - max(s[:i] + s[i + 1:]) > RING_GAP * size:
                    return (k + i - 2) % m
        return int(self.nearest(np.asarray(v, float))[0])

    @cached_property
    def _ring(self) -> tuple[int, float, list] | None:
        """``(m, m / 2π, vectors as a list of pairs)`` when these are exactly the directions of :func:`ring` (``m``), else None."""
        m = len(self.vectors)
        if self.vectors.shape != (m, 2) or m < 8 or m % 2:
            return None
        if not np.array_equal(self.vectors, ring(m).vectors):
            return None
        return m, m / (2.0 * math.pi), [tuple(p) for p in self.vectors.tolist()]

    def angles_deg(self) -> np.ndarray:
        """2 dof only: the polar angle of each direction, in degrees [0, 360)."""
        return np.degrees(np.arctan2(self.vectors[:, 1], self.vectors[:, 0])) % 360.0

    def extended(self, extra: np.ndarray) -> Directions:
        """These directions followed by ``extra`` (k, n) unit vectors and their negations.

        The existing directions keep their indices and neighbours; each new one is joined
        to its ``2n`` nearest directions. The set stays antipodally symmetric.
        """
        extra = np.asarray(extra, dtype=float).reshape(-1, self.n)
        if len(extra) == 0:
            return self
        extra = extra / np.linalg.norm(extra, axis=1, keepdims=True)
        m, k = len(self.vectors), len(extra)
        vec = np.vstack([self.vectors, extra, -extra])
        new = np.arange(m, m + 2 * k)
        _, nb = cKDTree(vec).query(vec[new], k=2 * self.n + 1)
        pairs = np.stack([np.repeat(new, 2 * self.n), nb[:, 1:].ravel()], axis=1)
        edges = np.unique(np.vstack([self.edges, np.sort(pairs, axis=1)]), axis=0)
        antipode = np.r_[self.antipode, np.arange(m + k, m + 2 * k), np.arange(m, m + k)]
        return Directions(vectors=vec, edges=edges, spacing=self.spacing, antipode=antipode)

    def components(self, mask: np.ndarray) -> list[np.ndarray]:
        """Connected components (index arrays) of the directions where ``mask`` holds."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            return []
        keep = mask[self.edges[:, 0]] & mask[self.edges[:, 1]]
        at = np.full(len(self.vectors), -1)
        at[idx] = np.arange(len(idx))  # the graph over the directions of the mask only
        e = at[self.edges[keep]]
        g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(idx), len(idx)))
        _, lab = connected_components(g, directed=False)
        order = np.argsort(lab, kind="stable")
        comps = np.split(idx[order], np.flatnonzero(np.diff(lab[order])) + 1)
        return sorted(comps, key=lambda c: c[0])


def ring(m: int) -> Directions:
    """``m`` (even) directions evenly spaced on the circle."""
    m += m % 2
    a = (np.arange(m) + _TURN) * 2 * np.pi / m
    vec = np.stack([np.cos(a), np.sin(a)], axis=1)
    i = np.arange(m)
    edges = np.stack([i, (i + 1) % m], axis=1)
    return Directions(vectors=vec, edges=edges, spacing=2 * np.pi / m, antipode=(i + m // 2) % m)


def sphere(n: int, count: int) -> Directions:
    """About ``count`` antipodally symmetric directions in ``n`` >= 3 dimensions."""
    half = max(count // 2, 8)
    rng = np.random.default_rng(12345)
    if n == 3:
        k = np.arange(half) + 0.5
        z = k / half  # upper hemisphere by a golden spiral
        phi = k * np.pi * (3 - np.sqrt(5))
        r = np.sqrt(1 - z**2)
        v = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    else:
        v = rng.normal(size=(half, n))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        v[v[:, -1] < 0] *= -1
    return from_half(v)


def from_half(v: np.ndarray) -> Directions:
    """The antipodally symmetric set ``v`` then ``-v`` ((h, n) unit vectors, one of each pair), each
    direction joined to its ``2n`` nearest (fewer when the set is smaller), and their median angle."""
    n = v.shape[1]
    half = len(v)
    vec = np.vstack([v, -v])
    m = len(vec)
    k = min(2 * n, m - 1)
    _, nb = cKDTree(vec).query(vec, k=k + 1)
    edges = np.unique(np.sort(np.stack([np.repeat(np.arange(m), k), nb[:, 1:].ravel()], axis=1), axis=1), axis=0)
    spacing = float(np.median(np.arccos(np.clip(np.sum(vec[edges[:, 0]] * vec[edges[:, 1]], axis=1), -1, 1))))
    antipode = np.r_[np.arange(half, m), np.arange(half)]
    return Directions(vectors=vec, edges=edges, spacing=spacing, antipode=antipode)


def candidate_directions(n: int, m: int) -> Directions:
    """The candidate set for ``n`` dof with ``m`` directions on a great circle."""
    if n == 2:
        return ring(m)
    step = 4 * 2 * np.pi / m  # coarser on spheres: about 2 degrees for m = 720
    count = int(min(40000, 4 * np.pi / step**2 * (n - 2)))
    return sphere(n, count)
