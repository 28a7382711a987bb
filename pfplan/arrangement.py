"""Arrangements of circles on the unit sphere: vertices, arcs, faces, and locating points in them.

A circle is ``{d : |d| = 1, d . c = cos r}`` (centre ``c``, angular radius ``0 < r <= pi/2``);
its *inside* is the cap ``d . c > cos r``. The arrangement of a set of circles splits the
sphere into faces. It is kept as a half-edge structure:

* vertices: the pairwise intersections of the circles (tangent circles meet in one point),
  merged within :data:`TOL`;
* arcs: the pieces of each circle between consecutive vertices; arc ``a`` has two half-edges,
  ``2a`` running counter-clockwise around its centre (seen from outside the sphere, its
  left side is the inside) and ``2a + 1`` the other way;
* faces: the cycles of the half-edges' ``next`` map (at the end vertex, the outgoing
  half-edge just clockwise of the twin). When the circles' union is not connected, great
  circles through a fixed point and one centre per piece are added (*connectors*), so that
  every face is a disc bounded by one cycle.

Every half-edge carries a *witness*: the midpoint of its arc moved off the circle to the
half-edge's left by less than half the distance to every other circle, so it lies in that
half-edge's face. :func:`locate` finds the face of any direction by following a great circle
from it to the first circle it meets. All of this is 3-D (the sphere of 3-dof directions).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

#: angular tolerance (rad) for merging circles and vertices, and for incidence
TOL = 1e-9
#: a generic point all connectors pass through
_HUB = np.array([0.2871, 0.5147, 0.8079]) / np.linalg.norm([0.2871, 0.5147, 0.8079])


@dataclass(frozen=True)
class Arrangement:
    """The half-edge structure of an arrangement of circles on the unit sphere."""

    centres: np.ndarray  #: (C, 3) unit centres
    radii: np.ndarray  #: (C,) angular radii in (0, pi/2]
    connectors: int  #: how many of the last circles are connectors (not boundaries)
    frames: np.ndarray  #: (C, 2, 3) orthonormal (e1, e2) with e1 x e2 = centre
    vertices: np.ndarray  #: (V, 3) unit vertices
    arc_circle: np.ndarray  #: (A,) circle of each arc
    arc_theta: np.ndarray  #: (A, 2) start and end angle around the circle (end > start)
    arc_vertex: np.ndarray  #: (A, 2) start and end vertex
    face: np.ndarray  #: (2A,) face on the left of each half-edge
    faces: int  #: number of faces
    witness: np.ndarray  #: (2A, 3) a direction inside the face of each half-edge
    clearance: np.ndarray  #: (2A,) the witness's angular distance from its arc

    def face_witnesses(self) -> np.ndarray:
        """(faces, 3): for each face, the witness of its half-edges that is farthest from any circle."""
        best = np.full(self.faces, -1)
        order = np.lexsort((np.arange(len(self.face)), -self.clearance))
        for e in order:  # the first met per face is the clearest
            if best[self.face[e]] < 0:
                best[self.face[e]] = e
        return self.witness[best]


def canonical_circles(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same circles with radii <= pi/2 (``(c, r)`` and ``(-c, pi - r)`` are one circle), merged within TOL.

    Circles of radius within TOL of 0 or pi (points) are dropped. The first of a merged
    group is kept, in input order.
    """
    c = np.asarray(centres, dtype=float).reshape(-1, 3)
    r = np.asarray(radii, dtype=float).reshape(-1)
    c = c / np.linalg.norm(c, axis=1, keepdims=True)
    flip = r > np.pi / 2
    c = np.where(flip[:, None], -c, c)
    r = np.where(flip, np.pi - r, r)
    ok = r > TOL
    c, r = c[ok], r[ok]
    if len(c) == 0:
        return c, r
    # a great circle is the same for c and -c: make its centre's first non-zero coordinate positive
    great = np.abs(r - np.pi / 2) <= TOL
    lead = c[np.arange(len(c)), np.argmax(np.abs(c) > 1e-12, axis=1)]
    c = np.where((great & (lead < 0))[:, None], -c, c)
    keep = np.ones(len(c), bool)
    for i, j in sorted(cKDTree(np.column_stack([c, r])).query_pairs(10 * TOL)):
        if keep[i]:
            keep[j] = False
    return c[keep], r[keep]


def _frames(c: np.ndarray) -> np.ndarray:
    axis = np.eye(3)[np.argmin(np.abs(c), axis=1)]
    e1 = np.cross(c, axis)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(c, e1)
    return np.stack([e1, e2], axis=1)


def _intersections(c: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairwise intersection points (P, 3) of the circles, the pair (P, 2) each comes from, and
    whether the pair only touches there (P,)."""
    i, j = np.triu_indices(len(c), 1)
    if len(i) == 0:
        return np.zeros((0, 3)), np.zeros((0, 2), int), np.zeros(0, bool)
    k = np.sum(c[i] * c[j], axis=1)
    h1, h2 = np.cos(r[i]), np.cos(r[j])
    den = 1.0 - k**2
    ok = den > 1e-14  # equal or opposite centres: merged circles, or disjoint
    den = np.where(ok, den, 1.0)
    a = (h1 - h2 * k) / den
    b = (h2 - h1 * k) / den
    t2 = 1.0 - (a**2 + b**2 + 2 * a * b * k)  # along the unit axis c_i x c_j / |c_i x c_j|
    ok &= t2 >= -1e-12
    t = np.sqrt(np.maximum(t2, 0.0))
    axis = np.cross(c[i], c[j]) / np.sqrt(den)[:, None]
    base = a[:, None] * c[i] + b[:, None] * c[j]
    touch = t2 <= 1e-12  # tangent circles: one point, where they touch without crossing
    t = np.where(touch, 0.0, t)
    pts, pairs, touching = [], [], []
    for sign in (1.0, -1.0):
        use = ok if sign > 0 else ok & ~touch
        p = base[use] + sign * t[use, None] * axis[use]
        pts.append(p / np.linalg.norm(p, axis=1, keepdims=True))
        pairs.append(np.stack([i[use], j[use]], axis=1))
        touching.append(touch[use])
    return np.vstack(pts), np.vstack(pairs), np.concatenate(touching)


def _vertices(p: np.ndarray, pairs: np.ndarray, touch: np.ndarray, circles: int):
    """Merge intersection points within TOL.

    Returns the vertices (V, 3), which circles pass through each (V, C) bool, and the
    set of ``(vertex, i, j)`` where circles ``i < j`` touch without crossing. A vertex is
    on the circles whose intersections were merged into it (three circles through one
    point give one vertex on all three), so incidence and merging agree.
    """
    if len(p) == 0:
        return p, np.zeros((0, circles), bool), set()
    parent = np.arange(len(p))

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in sorted(cKDTree(p).query_pairs(TOL)):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(x) for x in range(len(p))])
    keep, group = np.unique(roots, return_inverse=True)
    inc = np.zeros((len(keep), circles), bool)
    inc[group, pairs[:, 0]] = True
    inc[group, pairs[:, 1]] = True
    touching = {(int(group[k]), int(pairs[k, 0]), int(pairs[k, 1])) for k in np.flatnonzero(touch)}
    return p[keep], inc, touching


def _components(inc: np.ndarray) -> np.ndarray:
    """Connected component of each circle, circles joined by a shared vertex."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    C = inc.shape[1]
    m = csr_matrix(inc.astype(np.int8))
    g = (m.T @ m) > 0
    _, lab = connected_components(g, directed=False)
    return lab[:C]


def build_arrangement(centres: np.ndarray, radii: np.ndarray) -> Arrangement:
    """The arrangement of the given circles (merged, canonical, see :func:`canonical_circles`).

    Parameters
    ----------
    centres : (C, 3) circle centres (any length, non-zero).
    radii : (C,) angular radii (rad) in (0, pi).

    Raises
    ------
    ValueError
        No circle.
    """
    c, r = canonical_circles(centres, radii)
    if len(c) == 0:
        raise ValueError("arrangement: no circle")
    base = len(c)
    v, inc, touching = _vertices(*_intersections(c, r), len(c))
    comp = _components(inc) if len(v) else np.arange(len(c))
    lonely = ~inc.any(axis=0)
    if len(np.unique(comp)) > 1 or lonely.any():
        extra = []
        for k in np.unique(comp):
            centre = c[np.flatnonzero(comp == k)[0]]
            normal = np.cross(_HUB, centre)
            if np.linalg.norm(normal) < 1e-6:  # the centre is the hub: any great circle through it
                normal = np.cross(_HUB, _HUB[[1, 2, 0]])
            extra.append(normal / np.linalg.norm(normal))
        ec, er = canonical_circles(np.array(extra), np.full(len(extra), np.pi / 2))
        c, r = np.vstack([c, ec]), np.r_[r, er]
        c, r = canonical_circles(c, r)  # a connector may repeat a great circle already there
        v, inc, touching = _vertices(*_intersections(c, r), len(c))
    connectors = len(c) - base
    frames = _frames(c)

    # arcs: consecutive vertices around each circle
    arc_circle, arc_theta, arc_vertex = [], [], []
    for i in range(len(c)):
        on = np.flatnonzero(inc[:, i])
        th = np.arctan2(v[on] @ frames[i, 1], v[on] @ frames[i, 0])
        order = np.argsort(th, kind="stable")
        on, th = on[order], th[order]
        for k in range(len(on)):
            nxt = (k + 1) % len(on)
            end = th[nxt] if nxt > k else th[nxt] + 2 * np.pi
            arc_circle.append(i)
            arc_theta.append((th[k], end))
            arc_vertex.append((on[k], on[nxt]))
    arc_circle = np.array(arc_circle, dtype=int)
    arc_theta = np.array(arc_theta, dtype=float)
    arc_vertex = np.array(arc_vertex, dtype=int)
    A = len(arc_circle)

    # half-edges 2a (counter-clockwise about the centre) and 2a+1; the start vertex of each
    start = np.empty(2 * A, dtype=int)
    start[0::2], start[1::2] = arc_vertex[:, 0], arc_vertex[:, 1]
    end = np.empty(2 * A, dtype=int)
    end[0::2], end[1::2] = arc_vertex[:, 1], arc_vertex[:, 0]
    ci = np.repeat(arc_circle, 2)
    sign = np.tile([1.0, -1.0], A)
    p0 = v[start]
    tangent = sign[:, None] * np.cross(c[ci], p0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    with np.errstate(divide="ignore"):
        curvature = sign / np.tan(r[ci])  # signed geodesic curvature: > 0 turns left
    curvature = np.where(np.abs(r[ci] - np.pi / 2) <= TOL, 0.0, curvature)

    # cyclic order of the outgoing half-edges at each vertex (counter-clockwise seen from outside)
    vb = _frames(v)
    phi = np.arctan2(np.sum(tangent * vb[start, 1], axis=1), np.sum(tangent * vb[start, 0], axis=1))
    position = np.empty(2 * A, dtype=int)
    ring: dict[int, np.ndarray] = {}
    by_vertex = np.argsort(start, kind="stable")
    bounds = np.searchsorted(start[by_vertex], np.arange(len(v) + 1))
    for w in range(len(v)):
        out = by_vertex[bounds[w]:bounds[w + 1]]
        if len(out) == 0:
            continue
        ang = phi[out].copy()
        # circles touching here leave in one tangent direction: the one turning more left is later
        for x in range(len(out)):
            for y in range(x):
                i, j = sorted((ci[out[x]], ci[out[y]]))
                if (w, i, j) in touching and tangent[out[x]] @ tangent[out[y]] > 0:
                    ang[x] = ang[y]
        order = np.lexsort((curvature[out], ang))
        out = out[order]
        ring[w] = out
        position[out] = np.arange(len(out))
    nxt = np.empty(2 * A, dtype=int)
    for e in range(2 * A):
        out = ring[end[e]]
        nxt[e] = out[(position[e ^ 1] - 1) % len(out)]
    face = -np.ones(2 * A, dtype=int)
    faces = 0
    for e in range(2 * A):
        if face[e] >= 0:
            continue
        x = e
        while face[x] < 0:
            face[x] = faces
            x = nxt[x]
        faces += 1

    # witnesses: arc midpoints moved to each side
    mid_theta = arc_theta.mean(axis=1)
    f = frames[arc_circle]
    u = np.cos(mid_theta)[:, None] * f[:, 0] + np.sin(mid_theta)[:, None] * f[:, 1]
    rr = r[arc_circle]
    mid = np.cos(rr)[:, None] * c[arc_circle] + np.sin(rr)[:, None] * u
    dist = np.abs(np.arccos(np.clip(mid @ c.T, -1, 1)) - r[None, :])
    dist[np.arange(A), arc_circle] = np.inf
    eps = np.minimum.reduce([0.5 * dist.min(axis=1) if len(c) > 1 else np.full(A, np.inf),
                             np.full(A, 0.01), 0.5 * rr, 0.5 * (np.pi - rr)])
    witness = np.empty((2 * A, 3))
    for side, k in ((-1.0, 0), (1.0, 1)):  # the left of 2a is the inside: a smaller radius
        rad = rr + side * eps
        witness[k::2] = np.cos(rad)[:, None] * c[arc_circle] + np.sin(rad)[:, None] * u
    return Arrangement(centres=c, radii=r, connectors=connectors, frames=frames, vertices=v, arc_circle=arc_circle,
                       arc_theta=arc_theta, arc_vertex=arc_vertex, face=face, faces=faces, witness=witness,
                       clearance=np.repeat(eps, 2))


def locate(arr: Arrangement, points: np.ndarray) -> np.ndarray:
    """The face (P,) of each unit direction in ``points`` (P, 3).

    From each point a great circle is followed towards the midpoint of a nearby arc (so it
    meets a circle) up to the first circle it crosses; the point is in the face of the
    half-edge on its side of that arc. Points within TOL of a circle go to one of the
    faces beside it.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    out = -np.ones(len(p), dtype=int)
    mids = arr.witness[0::2] + arr.witness[1::2]
    mids /= np.linalg.norm(mids, axis=1, keepdims=True)
    rank = np.argsort(-(p @ mids.T), axis=1)  # nearest arc midpoints first
    todo = np.arange(len(p))
    for attempt in range(min(8, rank.shape[1])):
        if len(todo) == 0:
            break
        q = p[todo]
        target = mids[rank[todo, attempt]]
        t = target - np.sum(target * q, axis=1, keepdims=True) * q
        norm = np.linalg.norm(t, axis=1)
        bad = norm < 1e-9
        t = t / np.where(bad, 1.0, norm)[:, None]
        A_ = q @ arr.centres.T
        B_ = t @ arr.centres.T
        K = np.cos(arr.radii)[None, :]
        R = np.hypot(A_, B_)
        hit = R >= np.abs(K) + 1e-15
        base = np.arctan2(B_, A_)
        half = np.arccos(np.clip(K / np.where(hit, R, 1.0), -1, 1))
        s = np.stack([(base + half) % (2 * np.pi), (base - half) % (2 * np.pi)], axis=2)
        s = np.where(hit[:, :, None] & (s > 1e-12), s, np.inf)
        flat = s.reshape(len(q), -1)
        order = np.argsort(flat, axis=1)[:, :2]
        first = np.take_along_axis(flat, order[:, :1], axis=1)[:, 0]
        second = np.take_along_axis(flat, order[:, 1:2], axis=1)[:, 0]
        j = order[:, 0] // 2
        with np.errstate(invalid="ignore"):  # rows without a crossing (first = inf) are masked by ok
            x = np.cos(first)[:, None] * q + np.sin(first)[:, None] * t
            # entering the cap (d.c growing) means the point was outside: the half-edge 2a+1's face
            rate = -A_[np.arange(len(q)), j] * np.sin(first) + B_[np.arange(len(q)), j] * np.cos(first)
            f = arr.frames[j]
            theta = np.arctan2(np.sum(x * f[:, 1], axis=1), np.sum(x * f[:, 0], axis=1))
            arc, near_vertex = _arc_of(arr, j, theta)
            ok = ~bad & np.isfinite(first) & (np.abs(rate) > 1e-9) & ~near_vertex & (second - first > 1e-9)
        last = attempt == min(8, rank.shape[1]) - 1
        take = ok | (last & np.isfinite(first))
        e = 2 * arc + (rate > 0)
        out[todo[take]] = arr.face[e[take]]
        todo = todo[~take]
    if len(todo):  # no clean crossing found (cannot happen: the great circle meets its target's circle)
        out[todo] = arr.face[np.argmax(p[todo] @ arr.witness.T, axis=1)]
    return out


def _arc_of(arr: Arrangement, circle: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The arc of ``circle`` holding angle ``theta`` (both (P,)), and whether it is within TOL of a vertex."""
    arc = np.empty(len(circle), dtype=int)
    near = np.zeros(len(circle), bool)
    starts = np.searchsorted(arr.arc_circle, np.arange(len(arr.radii) + 1))
    for i in np.unique(circle):
        rows = np.flatnonzero(circle == i)
        lo, hi = starts[i], starts[i + 1]
        th0 = arr.arc_theta[lo:hi, 0]
        rel = (theta[rows] - th0[0]) % (2 * np.pi) + th0[0]
        k = np.searchsorted(th0, rel, side="right") - 1
        arc[rows] = lo + k
        gap = np.minimum(rel - th0[k], arr.arc_theta[lo + k, 1] - rel) * np.sin(arr.radii[i])
        near[rows] = gap < 100 * TOL
    return arc, near
