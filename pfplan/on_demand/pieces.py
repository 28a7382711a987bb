"""Convex pieces in translation space (m): clipping by half-spaces, subtracting open convex obstacles,
and the box test (DESIGN.md §11), for :mod:`pfplan.on_demand.rotation_slices`.

A piece is a point (1, 3), a segment (2, 3) or a planar convex polygon (k, 3) with its corners in
order. A box ``t ± U`` meets a convex piece exactly when no separating axis parts them: the box's
axes, the polygon's normal and the cross products of the piece's edges with the box's axes (the
separating axis theorem; these are the face normals of the piece grown by the box, so this is the
grown-set half-space test). :func:`axes_and_extents` turns a piece into those axes and its extent
along each, and :func:`boxes_meet` tests many (box, piece) pairs at once.
"""

from __future__ import annotations

import numpy as np

from pfplan.arrays import norm as vector_norm

#: slack (m) of the clipping and of the box tests
TOL = 1e-10
#: axes per piece in the padded arrays (3 box axes, a normal, 3 per edge of up to 8 edges)
MAX_AXES = 28
_EYE = np.eye(3)
_MINUS_EYE = -np.eye(3)


def clip(piece: np.ndarray, n: np.ndarray, d: float, outside: bool) -> np.ndarray:
    """The part of ``piece`` (k, 3) with ``n . x + d <= 0`` (``outside``: ``>= 0``), within :data:`TOL`;
    (0, 3) when nothing is left."""
    s = -1.0 if outside else 1.0
    # the corners' values as Python floats: the same numbers and tests, without numpy's reductions on a few values
    vl = (s * (piece @ n + d)).tolist()
    if all(x <= TOL for x in vl):
        return piece
    if all(x > TOL for x in vl):
        return piece[:0]
    k = len(piece)
    if k == 1:
        return piece[:0]
    if k == 2:
        a, b = piece
        x = a + (vl[0] / (vl[0] - vl[1])) * (b - a)
        return np.vstack([a if vl[0] <= TOL else b, x])
    rows = piece.tolist()  # the corners and the crossings in Python floats: the same operations, the same bits
    out = []
    for i in range(k):
        j = (i + 1) % k
        vi, vj = vl[i], vl[j]
        if vi <= TOL:
            out.append(rows[i])
        if (vi <= TOL) != (vj <= TOL) and abs(vi - vj) > 0 and (vi < -TOL or vj < -TOL):
            t = vi / (vi - vj)
            out.append([a + t * (b - a) for a, b in zip(rows[i], rows[j])])
    return _dedupe(np.asarray(out), out)


def clip_to_box(piece: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The part of ``piece`` (k, 3) inside the box ``[lo, hi]`` (3,), within :data:`TOL`; (0, 3) when
    nothing is left."""
    for i in range(3):
        if len(piece):
            piece = clip(piece, _EYE[i], -hi[i], outside=False)
        if len(piece):
            piece = clip(piece, _MINUS_EYE[i], lo[i], outside=False)
    return piece


def _dedupe(points: np.ndarray, rows: list | None = None) -> np.ndarray:
    """Consecutive repeats (within :data:`TOL`) removed from a loop of corners (``rows``: ``points.tolist()``
    when the caller has it)."""
    if len(points) <= 1:
        return points
    rows = points.tolist() if rows is None else rows
    keep = [0]
    for i in range(1, len(rows)):
        if _chebyshev(rows[i], rows[keep[-1]]) > TOL:
            keep.append(i)
    if len(keep) > 1 and _chebyshev(rows[keep[-1]], rows[keep[0]]) <= TOL:
        keep.pop()
    out = points[keep]
    if len(out) >= 3:
        rel = out[1:] - out[0]
        area = 0.5 * vector_norm(cross_rows(rel[:-1], rel[1:]).sum(axis=0))
        if area <= TOL * (out.max(axis=0) - out.min(axis=0)).max():  # collinear: the segment of its extremes
            d = out[np.argmax(np.linalg.norm(out - out[0], axis=1))] - out[0]
            s = (out - out[0]) @ d
            out = out[[int(np.argmin(s)), int(np.argmax(s))]]
    return out


def _chebyshev(a: list, b: list) -> float:
    """``np.max(np.abs(a - b))`` of two corners given as lists (the same number)."""
    return max(abs(x - y) for x, y in zip(a, b))


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) arrays (broadcast), by the same products and differences in the same order
    (the same bits), without its axis handling: asked for every corner loop of every slice.

    >>> cross_rows(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])).tolist()
    [0.0, 0.0, 1.0]
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def subtract(pieces: list[np.ndarray], normals: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    """``pieces`` minus the open convex set ``{normals @ x + offsets < 0}`` (f, 3), (f,): convex pieces."""
    out = []
    for piece in pieces:
        g = piece @ normals.T + offsets  # (k, f)
        if (g >= -TOL).all(axis=0).any():
            out.append(piece)  # apart from it, or on its boundary
            continue
        rest = piece
        for j in np.flatnonzero((g > TOL).any(axis=0)):
            part = clip(rest, normals[j], offsets[j], outside=True)
            if len(part):
                out.append(part)
            rest = clip(rest, normals[j], offsets[j], outside=False)
            if not len(rest):
                break
    return out


def segment_on_plane(polygon: np.ndarray, n: np.ndarray, d: float) -> np.ndarray:
    """Where a convex polygon (k, 3) crosses the plane ``n . x + d = 0``: a segment (2, 3), a point
    (1, 3) or nothing (0, 3)."""
    v = polygon @ n + d
    if (v > TOL).all() or (v < -TOL).all():
        return polygon[:0]
    vl = v.tolist()
    pts = [polygon[i] for i, x in enumerate(vl) if abs(x) <= TOL]
    k = len(polygon)
    for i in range(k):
        j = (i + 1) % k
        vi, vj = vl[i], vl[j]
        if (vi < -TOL and vj > TOL) or (vi > TOL and vj < -TOL):
            pts.append(polygon[i] + (vi / (vi - vj)) * (polygon[j] - polygon[i]))
    pts = np.asarray(pts)
    if len(pts) == 1:
        return pts
    far = np.argmax(np.linalg.norm(pts - pts[0], axis=1))
    dirn = pts[far] - pts[0]
    s = (pts - pts[0]) @ dirn
    seg = pts[[int(np.argmin(s)), int(np.argmax(s))]]
    return seg[:1] if _chebyshev(seg[1].tolist(), seg[0].tolist()) <= TOL else seg


def axes_and_extents(piece: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The separating axes of a piece against axis-aligned boxes, padded to :data:`MAX_AXES` (unused
    rows 0 with infinite extents): axes (A, 3), and the piece's least and greatest projection (A,)."""
    axes, lo, hi = axes_and_extents_many([piece])
    return axes[0], lo[0], hi[0]


def axes_and_extents_many(pieces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`axes_and_extents` of every piece: (p, A, 3), (p, A), (p, A).

    The cross products and lengths of the pieces with the same number of corners are taken together (the
    same operations element by element); each piece's unit axes and its projections on them are then made
    one piece at a time as one piece alone would make them (a product of the same shapes and layout: BLAS
    may sum in another order in a larger one).
    """
    axes = np.zeros((len(pieces), MAX_AXES, 3))
    lo, hi = np.full((len(pieces), MAX_AXES), -np.inf), np.full((len(pieces), MAX_AXES), np.inf)
    by_size: dict[int, list[int]] = {}
    for i, piece in enumerate(pieces):
        by_size.setdefault(len(piece), []).append(i)
    for k, rows in by_size.items():
        P = np.stack([pieces[i] for i in rows])  # (m, k, 3)
        parts = [np.broadcast_to(_EYE, (len(rows), 3, 3))]
        if k >= 2:
            edges = np.roll(P, -1, axis=1) - P if k > 2 else P[:, 1:] - P[:, :1]
            if k > 2:
                n = cross_rows(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])  # (m, 3)
                parts.append(np.stack([v[None] / max(vector_norm(v), 1e-300) for v in n]))
            parts.append(cross_rows(edges[:, :, None, :], _EYE[None, None]).reshape(len(rows), -1, 3))
        ax_all = np.concatenate(parts, axis=1)  # (m, rows, 3)
        norm_all = np.linalg.norm(ax_all, axis=2)
        for r, i in enumerate(rows):
            keep = norm_all[r] > 1e-12
            ax = ax_all[r][keep] / norm_all[r][keep, None]
            if len(ax) > MAX_AXES:  # a polygon of many corners: keep the box axes, its normal, and its first edges
                ax = ax[:MAX_AXES]
            proj = pieces[i] @ ax.T
            axes[i, :len(ax)], lo[i, :len(ax)], hi[i, :len(ax)] = ax, proj.min(axis=0), proj.max(axis=0)
    return axes, lo, hi


def boxes_meet(T: np.ndarray, U: np.ndarray, axes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(m,) whether each box ``T[i] ± U`` (T (m, 3)) meets its piece, given as the piece's axes (m, A, 3)
    and extents (m, A) (:func:`axes_and_extents`, one row per pair).

    >>> a, l, h = axes_and_extents(np.array([[0.0, 0.0, 0.0], [2.0, 2.0, 0.0]]))
    >>> boxes_meet(np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), np.full(3, 0.5), np.stack([a, a]),
    ...            np.stack([l, l]), np.stack([h, h])).tolist()
    [True, False]
    """
    c = np.einsum("mi,mai->ma", T, axes)
    r = np.abs(axes) @ U
    return np.all((c + r >= lo - TOL) & (c - r <= hi + TOL), axis=1)
