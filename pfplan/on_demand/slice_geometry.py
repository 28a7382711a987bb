"""The geometry of one slice of the turn (:mod:`pfplan.on_demand.slices`): lines, segments, boxes.

At a fixed turn every contact's constraint is a line ``A . t + B = 0`` in the two translations (m); a
surface's piece is a segment of its line, a formation's a point where two lines cross (or a segment
where they are one line). These functions take the slice's arrays and return the pieces; they keep
no state.
"""

from __future__ import annotations

import numpy as np

#: slack (m) of the exact inequality checks in a slice
TOL = 1e-10
#: slack (in U) of the box tests
BOX_TOL = 1e-9


def segment_pieces(a, b, Ax, Bx, own, others, lo_b, hi_b, part_axes):
    """The pieces of the line ``a . t + b = 0`` in one slice: where the axes ``own`` of its parts have
    ``G <= 0`` (``Ax . t + Bx``, one row per axis), inside the bounds ``lo_b``, ``hi_b``, minus the open
    polygons of the parts ``others`` (``part_axes[p]``: their axes); (P0, P1) arrays (p, 2) of segment
    ends, or None."""
    na = float(np.linalg.norm(a))
    if na < 1e-12:
        return None
    t0 = -b * a / na ** 2
    d = np.array([-a[1], a[0]]) / na
    lo, hi = -np.inf, np.inf
    alpha = np.r_[Ax[own] @ d if own else np.zeros(0), d, -d]
    rhs = np.r_[-(Ax[own] @ t0 + Bx[own]) if own else np.zeros(0), hi_b - t0, t0 - lo_b]
    flat = np.abs(alpha) < 1e-12
    if np.any(rhs[flat] < -TOL):
        return None
    pos, neg = alpha > 1e-12, alpha < -1e-12
    if pos.any():
        hi = float(np.min((rhs[pos] + TOL) / alpha[pos]))
    if neg.any():
        lo = float(np.max((rhs[neg] + TOL) / alpha[neg]))
    if lo > hi:
        return None
    pieces = [(lo, hi)]
    for part in others:  # minus the part's open polygon
        ax = part_axes[part]
        al, rh = Ax[ax] @ d, -(Ax[ax] @ t0 + Bx[ax])
        fl = np.abs(al) < 1e-12
        if np.any(rh[fl] <= TOL):
            continue  # the line never enters it
        p, q = al > 1e-12, al < -1e-12
        olo = float(np.max((rh[q] - TOL) / al[q])) if q.any() else -np.inf
        ohi = float(np.min((rh[p] - TOL) / al[p])) if p.any() else np.inf
        if olo >= ohi:
            continue
        cut = []
        for u, v in pieces:
            if min(v, olo) >= u:
                cut.append((u, min(v, olo)))
            if v >= max(u, ohi):
                cut.append((max(u, ohi), v))
        pieces = cut
    if not pieces:
        return None
    s = np.asarray(pieces)
    return t0 + s[:, :1] * d, t0 + s[:, 1:] * d


def point_ok(t, Ax, Bx, own, others, lo_b, hi_b, part_axes) -> bool:
    """Whether point ``t`` (2,) meets the conditions of :func:`segment_pieces`."""
    if np.any(t < lo_b) or np.any(t > hi_b):
        return False
    if own and np.any(Ax[own] @ t + Bx[own] > TOL):
        return False
    return all(np.max(Ax[part_axes[p]] @ t + Bx[part_axes[p]]) >= -TOL for p in others)


def crossing_point(A2, B2, Ax, Bx, own, others, lo_b, hi_b, part_axes):
    """Where two (or three) lines of different axes cross, under the slice's conditions."""
    if abs(np.linalg.det(A2[:2])) < 1e-9 * np.linalg.norm(A2[0]) * np.linalg.norm(A2[1]):
        return None  # parallel lines
    t = np.linalg.solve(A2[:2], -B2[:2])
    if len(A2) > 2 and np.max(np.abs(A2 @ t + B2)) > TOL:
        return None  # three lines, not concurrent
    if not point_ok(t, Ax, Bx, own, others, lo_b, hi_b, part_axes):
        return None
    return t[None], t[None]


def distinct_lines(A: np.ndarray, B: np.ndarray, rows: list[int]) -> list[int] | None:
    """The rows of the lines ``A[r] . t + B[r] = 0`` without repeats (two parallel lines within
    :data:`TOL` of each other are one; a face flush on a face carries both its contacts' lines); None
    when two are parallel and apart."""
    out: list[int] = []
    for r in rows:
        a, b = A[r] / np.linalg.norm(A[r]), B[r] / np.linalg.norm(A[r])
        for o in out:
            ao, bo = A[o] / np.linalg.norm(A[o]), B[o] / np.linalg.norm(A[o])
            if abs(a[0] * ao[1] - a[1] * ao[0]) < 1e-9:  # parallel
                sign = 1.0 if a @ ao > 0 else -1.0
                if abs(b - sign * bo) > TOL:
                    return None
                break
        else:
            out.append(r)
    return out


def distinct_turns(thetas: list[float], lattice: np.ndarray, tol: float = 1e-12) -> list[float]:
    """The turns ``thetas`` without repeats (within ``tol``) and off the lattice's slices."""
    out: list[float] = []
    for th in sorted(thetas):
        if (not out or th - out[-1] > tol) and np.min(np.abs(lattice - th)) > tol:
            out.append(th)
    return out


def segments_meet_boxes(T: np.ndarray, P0: np.ndarray, P1: np.ndarray, U: np.ndarray) -> np.ndarray:
    """(c,) whether each box ``T[i] ± U`` (T (c, d)) meets some segment ``[P0[j], P1[j]]`` (p, d).

    >>> T = np.array([[0.0, 0.0], [3.5, 0.0]])
    >>> segments_meet_boxes(T, np.array([[-2.0, 1.5]]), np.array([[2.0, 0.5]]), np.ones(2)).tolist()
    [True, False]
    """
    z0 = (P0[None] - T[:, None]) / U  # (c, p, d)
    d = ((P1 - P0) / U)[None]
    lo = np.zeros(z0.shape[:2])
    hi = np.ones(z0.shape[:2])
    one = 1.0 + BOX_TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(z0.shape[2]):
            zi, di = z0[..., i], np.broadcast_to(d[..., i], z0.shape[:2])
            flat = np.abs(di) < 1e-15
            s1, s2 = (-one - zi) / di, (one - zi) / di
            lo = np.where(flat, np.where(np.abs(zi) <= one, lo, np.inf), np.maximum(lo, np.minimum(s1, s2)))
            hi = np.where(flat, hi, np.minimum(hi, np.maximum(s1, s2)))
    return np.any(lo <= hi, axis=1)


def clipped_mean(pieces: list, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
    """The mean ``(t, theta)`` (3,) of segments clipped to the box ``[lo, hi]`` in the translations, each
    weighted by its clipped length (points, when every clipped piece is one, by count); ``pieces`` holds
    ``(theta, P0, P1)`` per slice, P0 and P1 (p, 2) segment ends. None when nothing lies in the box.

    >>> ends = lambda *p: np.array([p])
    >>> clipped_mean([(0.0, ends(-1.0, 0.0), ends(3.0, 0.0)), (1.0, ends(0.0, 0.0), ends(1.0, 0.0))],
    ...              np.zeros(2), np.array([2.0, 1.0])).tolist()
    [0.8333333333333334, 0.0, 0.3333333333333333]
    """
    mids, weights = [], []
    for theta, P0, P1 in pieces:
        d = P1 - P0
        s_lo, s_hi = np.zeros(len(P0)), np.ones(len(P0))
        with np.errstate(divide="ignore", invalid="ignore"):
            for i in range(2):
                flat = np.abs(d[:, i]) < 1e-15
                a, b = (lo[i] - P0[:, i]) / d[:, i], (hi[i] - P0[:, i]) / d[:, i]
                inside = (P0[:, i] >= lo[i] - TOL) & (P0[:, i] <= hi[i] + TOL)
                s_lo = np.where(flat, np.where(inside, s_lo, np.inf), np.maximum(s_lo, np.minimum(a, b)))
                s_hi = np.where(flat, s_hi, np.minimum(s_hi, np.maximum(a, b)))
        keep = s_lo <= s_hi
        for p0, dd, u, v in zip(P0[keep], d[keep], s_lo[keep], s_hi[keep]):
            mids.append(np.r_[p0 + 0.5 * (u + v) * dd, theta])
            weights.append(float(np.linalg.norm((v - u) * dd)))
    if not mids:
        return None
    w = np.asarray(weights)
    w = w if w.sum() > 0 else np.ones(len(w))
    return np.average(np.asarray(mids), axis=0, weights=w)


def lexicographic_order(keys: list[tuple], tol: float) -> list[int]:
    """Indices that sort ``keys`` (tuples of floats) lexicographically, two entries within ``tol`` counting
    as equal (the next entry decides: a tie in exact terms is not left to rounding).

    >>> lexicographic_order([(1.0, 2.0), (1.0 + 1e-15, 1.0), (0.5, 9.0)], 1e-9)
    [2, 1, 0]
    """
    from functools import cmp_to_key

    def cmp(i: int, j: int) -> int:
        for a, b in zip(keys[i], keys[j]):
            if abs(a - b) > tol:
                return -1 if a < b else 1
        return 0

    return sorted(range(len(keys)), key=cmp_to_key(cmp))
