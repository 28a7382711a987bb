"""Which of many points lie in an axis-aligned box, asked for many boxes: points bucketed on a grid.

:class:`BoxIndex` keeps the points sorted by the grid bucket they fall in (bucket ``floor((p - low) /
width)`` per dof, rounded as numpy rounds it); a box's points are among those of the buckets from
the box's low corner's to its high corner's (the rounded quotient never decreases as ``p`` grows),
and the box test on those candidates is the same comparison as on all the points, so the answer is
the same set (:meth:`BoxIndex.rows_in`).
"""

from __future__ import annotations

import itertools

import numpy as np


class BoxIndex:
    """Points ``(k, n)`` bucketed on a grid of bucket size ``width`` ``(n,)``, for box queries.

    >>> idx = BoxIndex(np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 2.0]]), np.array([1.0, 1.0]))
    >>> idx.rows_in(np.array([0.0, 0.0]), np.array([1.0, 1.5])).tolist()
    [0, 1]
    """

    def __init__(self, points: np.ndarray, width: np.ndarray):
        self.points = np.asarray(points, dtype=float)
        k, n = self.points.shape
        self.width = np.asarray(width, dtype=float)
        self.low = self.points.min(axis=0) if k else np.zeros(n)
        bucket = self._bucket(self.points)
        self.size = bucket.max(axis=0) + 1 if k else np.ones(n, dtype=np.int64)
        key = np.ravel_multi_index(tuple(bucket.T), tuple(self.size)) if k else np.zeros(0, dtype=np.int64)
        self.order = np.argsort(key, kind="stable")  #: the points' rows, by bucket
        self.keys = key[self.order]

    def _bucket(self, p: np.ndarray) -> np.ndarray:
        return np.floor((p - self.low) / self.width).astype(np.int64)

    def rows_in(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Rows (ascending) of the points with ``lo <= p <= hi`` on every dof, as
        ``np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))``."""
        n = len(self.size)
        if len(self.keys) == 0:
            return np.zeros(0, dtype=np.int64)
        b_lo = np.maximum(self._bucket(np.asarray(lo, dtype=float)[None])[0], 0)
        b_hi = np.minimum(self._bucket(np.asarray(hi, dtype=float)[None])[0], self.size - 1)
        if np.any(b_lo > b_hi):
            return np.zeros(0, dtype=np.int64)
        # the buckets of the box: for every bucket of the first n - 1 dofs, a run of the last dof's
        heads = (np.array(list(itertools.product(*[range(a, b + 1) for a, b in zip(b_lo[:-1], b_hi[:-1])])),
                          dtype=np.int64) if n > 1 else np.zeros((1, 0), dtype=np.int64))
        first = np.c_[heads, np.full(len(heads), b_lo[-1])]
        last = np.c_[heads, np.full(len(heads), b_hi[-1])]
        size = tuple(self.size)
        starts = np.searchsorted(self.keys, np.ravel_multi_index(tuple(first.T), size), side="left")
        ends = np.searchsorted(self.keys, np.ravel_multi_index(tuple(last.T), size), side="right")
        cand = np.concatenate([self.order[a:b] for a, b in zip(starts.tolist(), ends.tolist())])
        p = self.points[cand]
        return np.sort(cand[np.all((p >= lo) & (p <= hi), axis=1)])
