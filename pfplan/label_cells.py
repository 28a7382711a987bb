"""Run-time one-point SP labels by grid cell (:meth:`pfplan.contact_space.ContactSpace.label_margin`), exact.

A label's contact bit ``j`` at ``x = q / U`` is whether some sample ``p`` of hypothesis ``j`` has
``max_i |p_i - x_i| <= 1`` (the floats :meth:`~pfplan.contact_space.ContactSpace._contact_bits` compares:
its bounding-box test only rules out points no sample is that near, by the monotonicity of rounding).
The executor asks this once for a point every decision or few, a fraction of a unit from the last, and
returns to the same places trial after trial. So the space of ``x`` is cut into cubes of side ``2 w``
(:data:`HALF`), and for each cube met, once, per hypothesis, with ``c`` its centre and ``d_c`` the least
Chebyshev distance from ``c`` to a sample:

* a bit that no point of the cube can change is kept: none when every sample lies beyond ``1 + w`` of
  ``c`` (or the samples' bounding box beyond it), set when ``d_c + w < 1``;
* otherwise the samples within ``1 + w`` of ``c`` are kept: any sample within 1 of a point of the cube
  is among them, so the bit at ``x`` is the same ``any(max_i |p_i - x_i| <= 1)`` over far fewer samples.

Both distances are 1-Lipschitz in ``x`` (``max`` norm), which gives each bit a certified radius at ``x``
(:data:`~pfplan.contact_space.MARGIN_SAFETY` kept off every comparison for rounding). Labels are bit for bit
the full computation's; margins are certified but not the full one's (they may be smaller or larger).
"""

from __future__ import annotations

import math
from bisect import bisect_left

import numpy as np

#: half the side of a cell, in units of U
HALF = 0.125
#: cells kept before the table starts afresh (a long run in new places; an open cell keeps ~100 samples)
MAX_CELLS = 20_000
#: at most this many kept samples are compared in Python numbers, more with numpy
PYTHON_SAMPLES = 24


class CellLabels:
    """The cell table of one :class:`~pfplan.contact_space.ContactSpace` (module doc)."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, samples_by_first: tuple, safety: float,
                 half: float = HALF):
        self._lo_array, self._hi_array = lo, hi  #: (H, n) the samples' bounding boxes, in ``q / U``
        self._firsts = [f.tolist() for f, _ in samples_by_first]  #: per hypothesis its sorted first coordinates
        #: per hypothesis its samples (sorted by the first) as n contiguous columns
        self._cols = [[np.ascontiguousarray(p[:, i]) for i in range(p.shape[1])] for _, p in samples_by_first]
        self._safety = float(safety)
        self._half = float(half)
        self._side = 2.0 * self._half
        self._cells: dict = {}  #: cell index tuple -> its entry (:meth:`_cell`)

    def label_margin_of(self, xl: list) -> tuple[int, float] | None:
        """The contact bits of the label at ``xl`` (``q / U`` as a list of floats) and a certified radius
        (:data:`~pfplan.contact_space.MARGIN_SAFETY` taken off; the caller takes it off once more); None when
        ``x`` is not finite or rounding put it on its cell's edge (the caller's full computation then answers)."""
        if not all(map(math.isfinite, xl)):
            return None
        side = self._side
        key = tuple([math.floor(a / side) for a in xl])
        cell = self._cells.get(key)
        if cell is None:
            if len(self._cells) >= MAX_CELLS:
                self._cells.clear()
            cell = self._cells[key] = self._cell(key)
        centre, out, radius, open_ = cell
        from_centre = max([abs(a - b) for a, b in zip(xl, centre)])
        if not from_centre <= self._half - self._safety:
            return None
        least = radius - from_centre
        for j, kept in open_:
            d = _least(kept, xl)
            if d <= 1.0:
                out |= 1 << j
                left = 1.0 - d
            else:  # the samples not kept lie beyond 1 + half of the centre, so beyond 1 + half - from_centre of x
                left = min(d, 1.0 + self._half - from_centre, 1.5) - 1.0
            if left < least:
                least = left
        return out, min(least, 0.5) - self._safety

    def _cell(self, key: tuple) -> tuple:
        """A new cell's entry (index ``key``): its centre, the bits no point of it changes, the least radius
        those keep at the centre, and (hypothesis, kept samples) of the rest."""
        centre = [(k + 0.5) * self._side for k in key]
        reach = 1.0 + self._half + self._safety
        c = np.array(centre)
        gaps = np.maximum(self._lo_array - c, c - self._hi_array).max(axis=1).tolist()  # inf for no samples
        out, radius, open_ = 0, math.inf, []
        for j, g in enumerate(gaps):
            # the samples' bounding box beyond reach of the centre: unset in the whole cell
            kind, value = (0, g - 1.0) if g > reach else self._entry(j, centre)
            if kind == 2:
                open_.append((j, value))
            else:
                out |= (kind << j)
                radius = min(radius, value)
        return centre, out, radius, tuple(open_)

    def _entry(self, j: int, centre: list) -> tuple:
        """Hypothesis ``j``'s part of a new cell's entry (the cell's centre): (kind, value), kind 0 the bit
        unset in the whole cell, 1 set, value the bit's radius at the centre; kind 2 open, value the samples
        within ``1 + half`` of the centre (a list of points for a few, else n numpy columns)."""
        w, eps = self._half, self._safety
        reach = 1.0 + w + eps
        firsts = self._firsts[j]
        a, b = bisect_left(firsts, centre[0] - reach), bisect_left(firsts, centre[0] + reach)
        if a == b:  # no sample within reach along the first dof
            return 0, reach - 1.0
        cols = [c[a:b] for c in self._cols[j]]
        dist = _distances(cols, centre)
        nearest = float(dist.min())
        if nearest > reach:  # every sample beyond reach of the centre (those outside the window too)
            return 0, reach - 1.0
        if nearest + w < 1.0 - eps:
            return 1, 1.0 - nearest
        keep = dist <= reach
        kept = [c[keep] for c in cols]
        return 2, (list(zip(*[k.tolist() for k in kept])) if len(kept[0]) <= PYTHON_SAMPLES else kept)


def _distances(columns: list, xl: list) -> np.ndarray:
    """``np.abs(points - x).max(axis=1)`` of the samples given as columns (n of (k,)): the same floats."""
    m = np.abs(columns[0] - xl[0])
    for c, a in zip(columns[1:], xl[1:]):
        t = c - a
        np.abs(t, out=t)
        np.maximum(m, t, out=m)
    return m


def _least(kept, xl: list) -> float:
    """The least Chebyshev distance from ``xl`` to the kept samples: a list of points (tuples of floats)
    or n numpy columns."""
    if isinstance(kept, list) and kept and isinstance(kept[0], tuple):
        return min([max([abs(p - a) for p, a in zip(pt, xl)]) for pt in kept])
    return float(_distances(kept, xl).min())
