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

#: slack (m) of the clipping and of the box tests
TOL = 1e-10
#: axes per piece in the padded arrays (3 box axes, a normal, 3 per edge of up to 8 edges)
MAX_AXES = 28


def clip(piece: np.ndarray, n: np.ndarray, d: float, outside: bool) -> np.ndarray:
    """The part of ``piece`` (k, 3) with ``n . x + d <= 0`` (``outside``: ``>= 0``), within :data:`TOL`;
    (0, 3) when nothing is left."""
    s = -1.0 if outside else 1.0
    v = s * (piece @ n + d)
    if np.all(v <= TOL):
        return piece
    if np.all(v > TOL):
        return piece[:0]
    k = len(piece)
    if k == 1:
        return piece[:0]
    if k == 2:
        a, b = piece
        x = a + (v[0] / (v[0] - v[1])) * (b - a)
        return np.vstack([a if v[0] <= TOL else b, x])
    out = []
    for i in range(k):
        j = (i + 1) % k
        if v[i] <= TOL:
            out.append(piece[i])
        if (v[i] <= TOL) != (v[j] <= TOL) and abs(v[i] - v[j]) > 0:
            x = piece[i] + (v[i] / (v[i] - v[j])) * (piece[j] - piece[i])
            if v[i] < -TOL or v[j] < -TOL:
                out.append(x)
    out = np.asarray(out)
    return _dedupe(out)


def clip_to_box(piece: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The part of ``piece`` (k, 3) inside the box ``[lo, hi]`` (3,), within :data:`TOL`; (0, 3) when
    nothing is left."""
    eye = np.eye(3)
    for i in range(3):
        if len(piece):
            piece = clip(piece, eye[i], -hi[i], outside=False)
        if len(piece):
            piece = clip(piece, -eye[i], lo[i], outside=False)
    return piece


def _dedupe(points: np.ndarray) -> np.ndarray:
    """Consecutive repeats (within :data:`TOL`) removed from a loop of corners."""
    if len(points) <= 1:
        return points
    keep = [0]
    for i in range(1, len(points)):
        if np.max(np.abs(points[i] - points[keep[-1]])) > TOL:
            keep.append(i)
    if len(keep) > 1 and np.max(np.abs(points[keep[-1]] - points[keep[0]])) <= TOL:
        keep.pop()
    out = points[keep]
    if len(out) >= 3:
        rel = out[1:] - out[0]
        area = 0.5 * np.linalg.norm(np.cross(rel[:-1], rel[1:]).sum(axis=0))
        if area <= TOL * np.max(np.ptp(out, axis=0)):  # collinear: the segment of its extremes
            d = out[np.argmax(np.linalg.norm(out - out[0], axis=1))] - out[0]
            s = (out - out[0]) @ d
            out = out[[int(np.argmin(s)), int(np.argmax(s))]]
    return out


def subtract(pieces: list[np.ndarray], normals: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    """``pieces`` minus the open convex set ``{normals @ x + offsets < 0}`` (f, 3), (f,): convex pieces."""
    out = []
    for piece in pieces:
        g = piece @ normals.T + offsets  # (k, f)
        if np.any(np.all(g >= -TOL, axis=0)):
            out.append(piece)  # apart from it, or on its boundary
            continue
        rest = piece
        for j in np.flatnonzero(np.any(g > TOL, axis=0)):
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
    if np.all(v > TOL) or np.all(v < -TOL):
        return polygon[:0]
    pts = [polygon[i] for i in np.flatnonzero(np.abs(v) <= TOL)]
    k = len(polygon)
    for i in range(k):
        j = (i + 1) % k
        if (v[i] < -TOL and v[j] > TOL) or (v[i] > TOL and v[j] < -TOL):
            pts.append(polygon[i] + (v[i] / (v[i] - v[j])) * (polygon[j] - polygon[i]))
    pts = np.asarray(pts)
    if len(pts) == 1:
        return pts
    far = np.argmax(np.linalg.norm(pts - pts[0], axis=1))
    dirn = pts[far] - pts[0]
    s = (pts - pts[0]) @ dirn
    seg = pts[[int(np.argmin(s)), int(np.argmax(s))]]
    return seg[:1] if np.max(np.abs(seg[1] - seg[0])) <= TOL else seg


def axes_and_extents(piece: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The separating axes of a piece against axis-aligned boxes, padded to :data:`MAX_AXES` (unused
    rows 0 with infinite extents): axes (A, 3), and the piece's least and greatest projection (A,)."""
    eye = np.eye(3)
    rows = [eye]
    if len(piece) >= 2:
        edges = np.roll(piece, -1, axis=0) - piece if len(piece) > 2 else piece[1:] - piece[:1]
        if len(piece) > 2:
            n = np.cross(piece[1] - piece[0], piece[2] - piece[0])
            rows.append(n[None] / max(np.linalg.norm(n), 1e-300))
        rows.append(np.cross(edges[:, None, :], eye[None]).reshape(-1, 3))
    ax = np.vstack(rows)
    norm = np.linalg.norm(ax, axis=1)
    ax = ax[norm > 1e-12] / norm[norm > 1e-12, None]
    if len(ax) > MAX_AXES:  # a polygon of many corners: keep the box axes, its normal, and its first edges
        ax = ax[:MAX_AXES]
    proj = piece @ ax.T
    axes = np.zeros((MAX_AXES, 3))
    lo, hi = np.full(MAX_AXES, -np.inf), np.full(MAX_AXES, np.inf)
    axes[:len(ax)], lo[:len(ax)], hi[:len(ax)] = ax, proj.min(axis=0), proj.max(axis=0)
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
