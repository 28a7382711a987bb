"""The pieces of many rotation slices in one set of arrays, with a bucket grid over the translations.

:meth:`pfplan.on_demand.rotation_slices.RotationSlices.labels` asks, for each measured box ``T ± U`` and
each lattice slice inside its rotations, which pieces of that slice the box meets. A slice has a few hundred
pieces spread over the workspace, and a box of ``± U`` is near only a few of them. So every slice's pieces
are kept end to end (each array grown by doubling), and each piece is listed in the cells of a grid over the
translations (cell ``2 U`` plus a margin per axis: a box spans at most two cells per axis) that its bounding
box, widened by the box test's tolerance, overlaps. A box's candidates are the pieces listed in the cells of
its slices that it overlaps; they are tested exactly as before (:meth:`PieceIndex.pairs`).

Nothing is lost by the grid: when the widened bounding box ``[lo - TOL, hi + TOL]`` and the box
``[T - U, T + U]`` overlap on an axis, the larger of their lower ends lies in both, and its cell (a
non-decreasing function of the coordinate, in floating point too) is one of each's cells.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from pfplan.on_demand.pieces import TOL


class PieceIndex:
    """Pieces of slices, end to end, listed by (slice, grid cell).

    Parameters
    ----------
    U : (3,) the translational half-widths of the boxes asked (m).
    bound : (3, 2) the translations pieces lie in (:attr:`RotationSlices.bound`).
    """

    #: the arrays kept per piece, as a :class:`~pfplan.on_demand.rotation_slices.Slice` has them
    FIELDS = ("box_lo", "box_hi", "axes", "lo", "hi", "hyp")

    def __init__(self, U: np.ndarray, bound: np.ndarray):
        self.size = 2.0 * np.asarray(U, dtype=float) * (1.0 + 1e-6) + 4.0 * TOL  #: (3,) grid cell (m)
        self.origin = np.asarray(bound, dtype=float)[:, 0] - self.size  #: (3,) corner of grid cell 0
        top = np.asarray(bound, dtype=float)[:, 1] + self.size
        self.cells = (np.floor((top - self.origin) / self.size).astype(np.int64) + 1)  #: (3,) cells per axis
        self.serial: dict[tuple, int] = {}  #: slice index k -> its number here, in the order kept
        self.n = 0  #: pieces kept
        self._buf: dict[str, np.ndarray] = {}
        self._keys = np.zeros(0, dtype=np.int64)  #: (slice, cell) key of each listing, sorted
        self._pieces = np.zeros(0, dtype=np.int64)  #: the piece of each listing

    def __len__(self) -> int:
        return len(self.serial)

    def rows(self, name: str) -> np.ndarray:
        """The kept rows of field ``name`` (one of :attr:`FIELDS`)."""
        return self._buf[name][:self.n]

    def _cell(self, x: np.ndarray) -> np.ndarray:
        """(…, 3) grid cells of translations ``x``, clipped to the grid."""
        return np.clip(np.floor((x - self.origin) / self.size).astype(np.int64), 0, self.cells - 1)

    def _key(self, serial: np.ndarray, cell: np.ndarray) -> np.ndarray:
        nx, ny, nz = (int(v) for v in self.cells)
        return ((serial * nx + cell[..., 0]) * ny + cell[..., 1]) * nz + cell[..., 2]

    def extend(self, slices: list) -> None:
        """Keep the pieces of ``slices`` ((k, Slice) pairs not kept yet), numbered after those kept."""
        keys, pieces = [self._keys], [self._pieces]
        for k, sl in slices:
            serial = len(self.serial)
            self.serial[k] = serial
            m = len(sl.hyp)
            if not m:
                continue
            for name in self.FIELDS:
                a = getattr(sl, name)
                buf = self._buf.get(name)
                if buf is None or len(buf) < self.n + m:
                    grown = np.empty((max(2 * (self.n + m), 1024),) + a.shape[1:], dtype=a.dtype)
                    if buf is not None:
                        grown[:self.n] = buf[:self.n]
                    self._buf[name] = buf = grown
                buf[self.n:self.n + m] = a
            c_lo, c_hi = self._cell(sl.box_lo - TOL), self._cell(sl.box_hi + TOL)
            span = c_hi - c_lo + 1  # (m, 3) cells per axis of each piece
            count = np.prod(span, axis=1)
            piece = np.repeat(np.arange(m), count)
            j = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)  # within its piece
            sy, sz = span[piece, 1], span[piece, 2]
            cell = c_lo[piece] + np.stack([j // (sy * sz), (j // sz) % sy, j % sz], axis=1)
            key = self._key(np.int64(serial), cell)
            order = np.argsort(key, kind="stable")  # the slice's keys after every kept slice's: the whole stays sorted
            keys.append(key[order])
            pieces.append(self.n + piece[order])
            self.n += m
        self._keys, self._pieces = np.concatenate(keys), np.concatenate(pieces)

    def pairs(self, serials: np.ndarray, rows: np.ndarray, T: np.ndarray, Ut: np.ndarray):
        """The candidate (row, piece) pairs of boxes ``T[rows] ± Ut`` in kept slices ``serials`` (one pair of
        ``serials`` and ``rows`` per box and slice): every piece listed in a cell the box overlaps (a piece
        listed in two such cells comes twice), as two arrays."""
        c_lo, c_hi = self._cell(T[rows] - Ut), self._cell(T[rows] + Ut)
        span = int(np.max(c_hi - c_lo)) + 1 if len(rows) else 0
        off = np.array(list(product(range(span), repeat=3)), dtype=np.int64).reshape(-1, 3)
        cell = c_lo[:, None, :] + off[None]
        ok = np.all(cell <= c_hi[:, None, :], axis=2)
        which = np.broadcast_to(np.arange(len(rows))[:, None], ok.shape)[ok]
        key = self._key(serials[which], cell[ok])
        a, b = np.searchsorted(self._keys, key, side="left"), np.searchsorted(self._keys, key, side="right")
        count = b - a
        at = np.repeat(a - (np.cumsum(count) - count), count) + np.arange(int(count.sum()))
        return rows[np.repeat(which, count)], self._pieces[at]
