"""Run-time memo of one-point SP labels (:meth:`pfplan.contact_space.ContactSpace.label_margin`), exact.

The executor asks the label of one measured configuration 100 times a second, each a few micrometres
from the last. Each contact bit ``j`` of a label compares a Chebyshev distance in ``x = q / U`` with 1:
the distance ``g_j`` to the bounding box of ``j``'s samples when that is beyond 1, else the distance
``d_j`` to the samples themselves. Both are 1-Lipschitz in ``x`` (in the ``max`` norm), so

* **a bit is kept** from the last point ``x_c`` it was computed at while ``|x - x_c| < r_c`` (less
  :data:`~pfplan.contact_space.MARGIN_SAFETY` for rounding), ``r_c`` the distance's gap to 1 there
  (``0.5`` for a distance beyond the search bound 1.5, as the label's margin counts it); and
* **a distance is searched among the samples near the last point** it was searched at: the samples within
  ``R = d_c + 2 REACH`` of ``x_c`` (``R`` below the window 1.5 the full search uses). When the least
  distance ``d`` found among them satisfies ``d + |x - x_c| <= R`` (less the safety), every other
  sample lies farther from ``x``, so ``d`` is the full search's least distance, the same float (each
  sample's distance is the same operations on the same numbers).

Labels are therefore bit for bit those of the full computation; only the certified margins differ (they
may be smaller). ``RUNTIME_MEMO = False`` (:mod:`pfplan.contact_space`) keeps the full computation, for
tests that compare the two.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from operator import sub as minus

import numpy as np

#: the near-sample subset of a distance search covers queries within this distance (units of U) of where
#: it was taken
REACH = 0.25
#: the subset's radius stays this far inside the full search's window along the first dof (units of U),
#: so no sample within it lies outside that window by rounding
WINDOW_SLACK = 1e-6


class LabelMemo:
    """The memo of one :class:`~pfplan.contact_space.ContactSpace` (module doc): per hypothesis, the last
    bit with its point and certified radius, and the last distance search's point, radius and near samples."""

    def __init__(self, hypotheses: int, lo: np.ndarray, hi: np.ndarray, safety: float):
        #: per hypothesis the point its bit was last computed at (a list of n floats; None: none yet), the
        #: bit, and its certified radius r: Python numbers, for one point at a time (numpy's per-call cost on
        #: H numbers exceeded the work)
        self._at: list = [None] * hypotheses
        self._bit = [False] * hypotheses
        self._r = [-math.inf] * hypotheses
        self._near: list = [None] * hypotheses  #: per hypothesis: (x list, R, n columns of samples) or None
        self._lo, self._hi = lo.tolist(), hi.tolist()  #: (H, n) the samples' bounding boxes, in ``q / U``
        self._safety = float(safety)
        self._cols: dict = {}  #: hypothesis -> its sorted samples as columns (:meth:`_columns`)
        self._firsts: dict = {}  #: hypothesis -> its samples' sorted first coordinates as a list of floats

    def label_margin(self, x: np.ndarray, samples_by_first: tuple) -> tuple[int, float] | None:
        """The contact bits of the label at ``x`` (n,), ``q / U``, and the least certified gap of a bit's
        distance to 1 (before the safety is taken off); None when ``x`` is not finite (the caller's full
        computation then answers)."""
        return self.label_margin_of(x.tolist(), samples_by_first)

    def label_margin_of(self, xl: list, samples_by_first: tuple) -> tuple[int, float] | None:
        """:meth:`label_margin` of the point given as a list of floats."""
        if not all(map(math.isfinite, xl)):
            return None
        safety, at, bits, radii = self._safety, self._at, self._bit, self._r
        out, least = 0, math.inf
        for j, c in enumerate(at):
            # the move from the bit's point: max over dofs of |c_i - x_i| (x is finite, and so is c once set)
            step = max(map(abs, map(minus, c, xl))) if c is not None else math.nan
            if not step < radii[j] - safety:
                # as ContactSpace.labels computes it: max over dofs of max(lo - x, x - hi)
                g = max(max(a - b, b - c) for a, b, c in zip(self._lo[j], xl, self._hi[j]))
                if g > 1.0:  # not near: the samples' bounding box is beyond the box (inf for none)
                    bit, r = False, g - 1.0
                else:
                    d = self.chebyshev(None, xl, j, samples_by_first[j])
                    bit, r = d <= 1.0, (0.5 if d == math.inf else abs(d - 1.0))
                at[j], bits[j], radii[j], step = xl, bit, r, 0.0
            if bits[j]:
                out |= 1 << j
            left = radii[j] - step
            if left < least:
                least = left
        return out, float(least)

    def chebyshev(self, x: np.ndarray | None, xl: list, h: int, by_first: tuple, bound: float = 1.5) -> float:
        """:meth:`~pfplan.contact_space.ContactSpace._chebyshev` of ``x`` (n,) for hypothesis ``h`` (its
        samples sorted by the first dof, and that column), from the near samples when they certify it; ``xl``
        is ``x`` as a list of floats (all it reads; ``x`` may be None)."""
        entry = self._near[h]
        if entry is not None:
            xc, R, sub = entry
            s = max(map(abs, map(minus, xl, xc)))
            if s < R:
                d = _least_distance(sub, xl)
                if d + s <= R - self._safety:
                    return d  # d <= R < bound
        firsts = self._firsts.get(h)
        if firsts is None:
            firsts = self._firsts[h] = by_first[0].tolist()
        # np.searchsorted(first, ...) (side "left") on the same sorted floats, without numpy's per-call cost
        a, b = bisect_left(firsts, xl[0] - bound), bisect_left(firsts, xl[0] + bound)
        if a == b:
            self._near[h] = None
            return math.inf
        window = [c[a:b] for c in self._columns(h, by_first)]
        dist = _distances(window, xl)
        d = float(dist.min())
        R = min(d + 2.0 * REACH, bound - WINDOW_SLACK)
        if R > d:
            keep = dist <= R
            self._near[h] = (xl, R, [c[keep] for c in window])
        else:
            self._near[h] = None
        return d if d <= bound else math.inf

    def _columns(self, h: int, by_first: tuple) -> list:
        """Hypothesis ``h``'s sorted samples (k, n) as n contiguous columns, made once."""
        cols = self._cols.get(h)
        if cols is None:
            points = by_first[1]
            cols = self._cols[h] = [np.ascontiguousarray(points[:, i]) for i in range(points.shape[1])]
        return cols


def _distances(columns: list, xl: list) -> np.ndarray:
    """``np.abs(points - x).max(axis=1)`` of the samples given as columns (n of (k,)): the same floats
    (each ``|p_i - x_i|`` the same operations; a maximum is exact), column by column, which numpy does
    over ten times faster than a reduction along a row of two."""
    m = np.abs(columns[0] - xl[0])
    for c, a in zip(columns[1:], xl[1:]):
        t = c - a
        np.abs(t, out=t)
        np.maximum(m, t, out=m)
    return m


def _least_distance(columns: list, xl: list) -> float:
    """The least of :func:`_distances` (``inf`` for no samples)."""
    return float(_distances(columns, xl).min()) if len(columns[0]) else math.inf
