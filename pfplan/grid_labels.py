"""SP labels of a whole grid of measured configurations at once (DESIGN.md §3), by marking boxes.

:meth:`pfplan.contact_space.ContactSpace.labels` asks, for every measured configuration, a k-d tree
whether some sample ``p`` of a hypothesis lies within Chebyshev distance 1 of it in ``q / U``:
``|x_i - p_i| <= 1`` on every dof, each ``x_i - p_i`` one rounded subtraction (the test the tree
makes, ``max_i |x_i - p_i|`` compared with 1). On the partition's grid, whose centres are
``origin + index * cell``, the ``x_i`` along dof ``i`` depend on that dof's index alone and grow with
it, and a rounded difference ``x - p`` never decreases as ``x`` grows: so the grid points a sample
reaches form a box of indices, per dof a run ``lo <= k < hi`` found by a binary search and put
right by the same rounded test at its two ends. The union of the boxes of a hypothesis's samples
(a difference array summed along every dof) is the set of centres whose label has its bit:
:func:`grid_labels` gives the labels :meth:`~pfplan.contact_space.ContactSpace.labels` gives, bit for bit
(tests/test_grid_labels.py), without a tree query per centre.
"""

from __future__ import annotations

import numpy as np

from pfplan.contact_space import ContactSpace


def grid_labels(cs: ContactSpace, origin: np.ndarray, cell: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """The contact labels (bit masks, bit 0 free where any contact bit is set) of every centre of a
    grid, as ``cs.labels(centres, free_mask=zeros)`` for ``centres = origin + np.indices(shape) * cell``
    (rows in C order), shaped ``shape``.

    >>> from pfplan.contact_space import ContactSpace, Hypothesis
    >>> free = Hypothesis("free", (), np.zeros((0, 1)), np.zeros((0, 1)))
    >>> a = Hypothesis("a", (0,), np.array([[0.5]]), np.ones((1, 1)))
    >>> cs = ContactSpace(("x",), np.ones(1), np.ones(1), np.zeros((1, 2)), (), (free, a), np.ones(1), (None, None))
    >>> grid_labels(cs, np.array([-1.0]), np.array([1.0]), (4,)).tolist()
    [0, 3, 3, 0]
    """
    n = len(shape)
    origin, cell = np.asarray(origin, dtype=float), np.asarray(cell, dtype=float)
    # the centres' coordinates in q / U, dof by dof, computed as labels() computes them
    axes = [(origin[i] + np.arange(shape[i]) * cell[i]) / cs.U[i] for i in range(n)]
    out = np.zeros(shape, dtype=np.int64)
    for j, hyp in enumerate(cs.hypotheses):
        if j == 0 or len(hyp.points) == 0:  # free, and hypotheses without samples, are never near
            continue
        P = hyp.points / cs.U  # the k-d tree's points
        lo = np.stack([_first_within(axes[i], P[:, i]) for i in range(n)], axis=1)
        hi = np.stack([_end_within(axes[i], P[:, i]) for i in range(n)], axis=1)
        reach = np.all(lo < hi, axis=1)
        if reach.any():
            out[_union_of_boxes(lo[reach], hi[reach], shape)] |= np.int64(1) << j
    return out | (out != 0).astype(np.int64)


def _first_within(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Per value of ``p`` (m,), the number of ``x`` (sorted, (L,)) with ``x - p < -1`` (rounded): the first
    index where ``x - p >= -1``."""
    return _count_leading(x, p, np.searchsorted(x, p - 1.0, side="left"), lambda d: d < -1.0)


def _end_within(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Per value of ``p`` (m,), the number of ``x`` (sorted, (L,)) with ``x - p <= 1`` (rounded): one past
    the last index where it holds."""
    return _count_leading(x, p, np.searchsorted(x, p + 1.0, side="right"), lambda d: d <= 1.0)


def _count_leading(x: np.ndarray, p: np.ndarray, k: np.ndarray, holds) -> np.ndarray:
    """Per value of ``p``, the number of leading ``x`` for which ``holds(x - p)`` (rounded; it holds for
    a prefix of the sorted ``x``), from the guess ``k`` of a search on the unrounded bound: the search is
    off by rounding only (a step, or none), and each step moves towards the count."""
    last = len(x) - 1
    while True:
        down = (k > 0) & ~holds(x[np.maximum(k - 1, 0)] - p)
        up = (k <= last) & holds(x[np.minimum(k, last)] - p)
        if not (down.any() or up.any()):
            return k
        k = k - down + up


def _union_of_boxes(lo: np.ndarray, hi: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Bool array of ``shape``: the union of the index boxes ``lo <= k < hi`` (b, n), by a difference
    array (+1 or -1 at each box's corners) summed along every axis."""
    n = len(shape)
    ext = tuple(s + 1 for s in shape)
    diff = np.zeros(int(np.prod(ext)), dtype=np.int64)
    for corner in range(1 << n):
        picks = [(corner >> i) & 1 for i in range(n)]
        idx = tuple(hi[:, i] if picks[i] else lo[:, i] for i in range(n))
        sign = -1 if sum(picks) % 2 else 1
        diff += sign * np.bincount(np.ravel_multi_index(idx, ext), minlength=len(diff))
    diff = diff.reshape(ext)
    for ax in range(n):
        diff = np.cumsum(diff, axis=ax)
    return diff[tuple(slice(0, s) for s in shape)] > 0
