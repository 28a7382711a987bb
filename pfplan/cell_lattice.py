"""A regular grid's cells where a mask holds, counted in any box of cells (a summed-area table): which cell
centres lie near a point, for :meth:`pfplan.contact_space.ContactSpace.normals_over` under a turn."""

from __future__ import annotations

import numpy as np


class CellLattice:
    """The cells of a regular grid (centres ``origin + index * cell``) where ``mask`` holds, with
    the number of them in any box of cells (a summed-area table), for :meth:`ContactSpace.normals_over`."""

    def __init__(self, origin: np.ndarray, cell: np.ndarray, mask: np.ndarray):
        self.origin = np.asarray(origin, dtype=float)
        self.cell = np.asarray(cell, dtype=float)
        self.shape = np.array(mask.shape)
        sat = np.zeros(tuple(self.shape + 1), dtype=np.int64)
        sat[tuple(slice(1, None) for _ in mask.shape)] = mask
        for ax in range(mask.ndim):
            sat = np.cumsum(sat, axis=ax)
        self._sat = sat

    def count(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(k,) cells of the mask with index in ``[lo, hi]`` (k, n), inclusive; 0 for an empty box."""
        lo = np.clip(lo, 0, self.shape)
        end = np.clip(hi + 1, lo, self.shape)  # one past the box; end == lo: an empty box, counted 0
        n = len(self.shape)
        total = np.zeros(len(lo), dtype=np.int64)
        for corner in range(1 << n):  # inclusion-exclusion over the box's corners
            take_end = [(corner >> i) & 1 == 1 for i in range(n)]
            idx = tuple(end[:, i] if take_end[i] else lo[:, i] for i in range(n))
            total += (-1) ** (n - sum(take_end)) * self._sat[idx]
        return total

    def meets(self, x: np.ndarray, half: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """For points ``x`` (k, n) in units of ``half`` (n,): whether the centre ``c`` of some cell of the
        mask has ``max_i |x_i - c_i / half_i| < radius``, as ``(yes, undecided)``, two (k,) bool arrays;
        undecided where a cell lies within a millionth of a cell of that edge (the answer is then asked
        of the centres themselves)."""
        a = (half * (x - radius) - self.origin) / self.cell  # the cells' index range, unrounded
        b = (half * (x + radius) - self.origin) / self.cell
        yes = self.count(np.ceil(a + 1e-6).astype(np.int64), np.floor(b - 1e-6).astype(np.int64)) > 0
        undecided = np.zeros(len(x), bool)
        rest = np.flatnonzero(~yes)
        undecided[rest] = self.count(np.ceil(a[rest] - 1e-6).astype(np.int64),
                                     np.floor(b[rest] + 1e-6).astype(np.int64)) > 0
        return yes, undecided
