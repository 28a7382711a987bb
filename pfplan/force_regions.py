"""The force-direction regions of an SP (DESIGN.md §3), from the geometry of the normal cones.

For each contact hypothesis ``h`` of an SP's label the measured force direction may be in

    R_h = {d : |d| = 1, angle(d, N_h) <= alpha},   alpha = U_phi + atan(mu),

the directions within ``alpha`` of the cone ``N_h = cone(G_h)`` of its generators ``G_h``
(k, n) (the friction widening of :mod:`pfplan.cones`). The force label of ``d`` is
``{h : d in R_h}``, and an SP's force states are the connected regions of one non-empty label.

In 3 dof ``R_h`` is a cap (one generator), a band round an arc (two) or a widened spherical
polygon (three or more). The point of ``N_h`` nearest to a boundary point of ``R_h`` is an
extreme generator ``g`` or lies on a face ``cone(g_i, g_j)``, so the boundary is made of arcs
of the circles ``{d : angle(d, g) = alpha}`` and ``{d : d . m = sin alpha}`` with ``m`` the
outward unit normal of a face (:func:`boundary_circles`). The regions are then exact: the
faces of the circles' arrangement (:mod:`pfplan.arrangement`) each carry one label; faces
joined across an arc with the same label on both sides are one region; a region meets
another along an arc (contiguity), never only at a vertex. The candidate directions are
only located in those regions. :func:`witness_directions` gives a direction inside every
face of the arrangement of several SPs' circles together, so that once they are added to
the candidate set every region has directions, and two regions of different SPs that
overlap share one.

In 2 dof the regions are arcs of the circle of directions, and a dense ring is exact up to
its spacing: the candidate directions are labelled and their runs taken (the same in more
than 3 dof, where the sphere sampling is all there is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.arrangement import build_arrangement, locate
from pfplan.cones import angle_to_cone, angle_to_cone_all, near_cone
from pfplan.directions import Directions

#: generators closer than this (rad) are one
_SAME = 1e-9


@dataclass(frozen=True)
class ForceRegions:
    """The force regions of one SP over a set of candidate directions."""

    labels: np.ndarray  #: (M,) force-label bit mask of each candidate direction (bit h: hypothesis h)
    regions: tuple[tuple[int, np.ndarray], ...]  #: (label, direction indices), by label then first index
    contiguous: frozenset[tuple[int, int]]  #: pairs (i < j) of regions that share a boundary arc (2 dof: an end)
    exact: bool  #: from the cones' geometry (3 dof), not from the sampled directions
    unwitnessed: int = 0  #: exact: regions of a non-empty label holding no candidate direction


def inside(d: np.ndarray, generators: np.ndarray, u_phi: float, mu_angle: float) -> np.ndarray:
    """(k,) bool: unit directions ``d`` (k, n) within ``u_phi`` of the friction-widened cone of ``generators``."""
    ang = np.maximum(0.0, angle_to_cone(d, generators) - mu_angle)
    return ang <= u_phi


def boundary_circles(generators: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Circles (centres (C, 3), radii (C,)) whose arcs make the boundary of ``{angle(d, cone) <= alpha}``.

    A circle of radius ``alpha`` round each generator, and for each pair of generators whose
    plane bounds the cone (every other generator on one side) the circle at ``alpha`` from
    that plane on the outer side (on both sides when the cone is flat). Extra circles are
    harmless: an arc with the same label on both sides joins its faces.

    >>> c, r = boundary_circles(np.array([[0.0, 0.0, 1.0]]), 0.1)
    >>> c.tolist(), r.tolist()
    ([[0.0, 0.0, 1.0]], [0.1])
    """
    g = np.asarray(generators, dtype=float).reshape(-1, 3)
    g = g / np.linalg.norm(g, axis=1, keepdims=True)
    keep = []
    for k in range(len(g)):
        if all(np.arccos(np.clip(g[k] @ g[j], -1, 1)) > _SAME for j in keep):
            keep.append(k)
    g = g[keep]
    centres, radii = [g], [np.full(len(g), alpha)]
    for i in range(len(g)):
        for j in range(i + 1, len(g)):
            m = np.cross(g[i], g[j])
            norm = np.linalg.norm(m)
            if norm < 1e-9:
                continue  # opposite generators: no plane of their own
            m /= norm
            side = g @ m
            for sign in (1.0, -1.0):
                if np.all(sign * side <= 1e-9):  # the cone lies on the -sign*m side: offset towards sign*m
                    centres.append((sign * m)[None])
                    radii.append(np.array([np.pi / 2 - alpha]))
    return np.vstack(centres), np.concatenate(radii)


def _exact_ok(n: int, u_phi: float, mu_angle: float) -> bool:
    alpha = u_phi + mu_angle
    return n == 3 and 1e-6 < alpha < np.pi / 2 - 1e-6


def _circles(generators: dict[int, np.ndarray], alpha: float) -> tuple[np.ndarray, np.ndarray]:
    parts = [boundary_circles(g, alpha) for _, g in sorted(generators.items()) if len(g)]
    if not parts:
        return np.zeros((0, 3)), np.zeros(0)
    return np.vstack([c for c, _ in parts]), np.concatenate([r for _, r in parts])


def witness_directions(generator_sets: list[dict[int, np.ndarray]], u_phi: float, mu_angle: float) -> np.ndarray:
    """Directions (W, 3), one inside each face of the arrangement of all the given SPs' circles.

    Each face of one SP's arrangement, and each overlap of two SPs' regions, holds at least
    one of them. Empty outside 3 dof (or for a widening angle not in (0, pi/2)). Sorted
    lexicographically, so the result depends only on the circles.
    """
    if not generator_sets:
        return np.zeros((0, 0))
    n = next((g.shape[1] for gens in generator_sets for g in gens.values() if len(g)), 0)
    if not _exact_ok(n, u_phi, mu_angle):
        return np.zeros((0, n))
    if not shared_cones(generator_sets):
        return np.zeros((0, n))
    alpha = u_phi + mu_angle
    parts = [_circles(g, alpha) for g in generator_sets]
    centres = np.vstack([c for c, _ in parts])
    radii = np.concatenate([r for _, r in parts])
    if len(centres) == 0:
        return np.zeros((0, 3))
    w = build_arrangement(centres, radii).face_witnesses()
    return w[np.lexsort(w.T[::-1])]


def shared_cones(generator_sets: list[dict[int, np.ndarray]]) -> bool:
    """Whether every hypothesis has the same generators in every SP it is in (translations only)."""
    seen: dict[int, bytes] = {}
    for gens in generator_sets:
        for h, g in gens.items():
            key = np.asarray(g, dtype=float).tobytes()
            if seen.setdefault(h, key) != key:
                return False
    return True


def force_regions(generators: dict[int, np.ndarray], u_phi: float, mu_angle: float, dirs: Directions,
                  memo: dict | None = None, exact: bool = True) -> ForceRegions:
    """The force regions of one SP, located on the candidate directions.

    Parameters
    ----------
    generators : for each contact hypothesis ``h`` of the SP label (not ``free``), the (k, n)
        generators of its normal cone in scaled coordinates (the cone may vary per SP).
    u_phi : the force-angle uncertainty ``U_phi`` (rad).
    mu_angle : the friction angle ``atan(mu)`` (rad) that widens every cone.
    dirs : the candidate directions (M, n); in 3 dof they should include
        :func:`witness_directions` of this SP, or regions without directions are dropped
        (counted in :attr:`ForceRegions.unwitnessed`).
    memo : optional dict the caller keeps across the SPs of one ``dirs``: which of its
        directions lie in a cone, by the cone's generators (a cone met in several SPs is
        tested once).
    exact : whether to compute the regions from the cones' geometry (3 dof). ``False`` when
        the cones vary from SP to SP (rotational dofs): the overlay of every SP's circles
        that makes exact regions meet across SPs is then too large (tens of thousands of
        witness directions on a peg in a hole with rotation), and the regions are the
        connected runs of the candidate directions, as in more than 3 dof.

    Returns
    -------
    ForceRegions
    """
    memo = {} if memo is None else memo

    def within(points: np.ndarray, g: np.ndarray, cached: bool) -> np.ndarray:
        k = (g.shape, g.tobytes()) if cached else None
        if k is not None and k in memo:
            return memo[k]
        if exact:
            out = inside(points, g, u_phi, mu_angle)
        else:  # past 3 dof with many generators the subsets of angle_to_cone_all are too many: NNLS per direction
            if points.shape[1] > 3 and len(g) > points.shape[1]:  # the NNLS where no certificate decides
                out = near_cone(points, g, mu_angle, u_phi)
            else:
                ang = angle_to_cone_all(points, g, subsets=memo.setdefault("subsets", {}) if cached else None)
                out = np.maximum(0.0, ang - mu_angle) <= u_phi
        if k is not None:
            memo[k] = out
        return out

    def label_of(points: np.ndarray, cached: bool) -> np.ndarray:
        lab = np.zeros(len(points), dtype=np.int64)
        for h, g in sorted(generators.items()):
            if len(g):
                lab |= within(points, np.asarray(g, dtype=float), cached).astype(np.int64) << h
        return lab

    if not exact or not _exact_ok(dirs.n, u_phi, mu_angle) or not any(len(g) for g in generators.values()):
        return _sampled(label_of(dirs.vectors, True), dirs)

    arr = build_arrangement(*_circles(generators, u_phi + mu_angle))
    face_label = label_of(arr.face_witnesses(), False)
    # join faces across arcs with one label on both sides
    parent = np.arange(arr.faces)

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    left, right = arr.face[0::2], arr.face[1::2]
    for a, b in zip(left, right):
        if face_label[a] == face_label[b]:
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
    region_of_face = np.array([root(x) for x in range(arr.faces)])
    where = region_of_face[locate(arr, dirs.vectors)]
    labels = face_label[where]
    found = {}
    for r in np.unique(region_of_face):
        if face_label[r] == 0:
            continue
        idx = np.flatnonzero(where == r)
        if len(idx):
            found[r] = idx
    unwitnessed = sum(1 for r in np.unique(region_of_face) if face_label[r] != 0 and r not in found)
    order = sorted(found, key=lambda r: (int(face_label[r]), int(found[r][0])))
    position = {r: k for k, r in enumerate(order)}
    pairs = set()
    for a, b in zip(left, right):
        ra, rb = region_of_face[a], region_of_face[b]
        if ra != rb and ra in position and rb in position:
            pairs.add((min(position[ra], position[rb]), max(position[ra], position[rb])))
    return ForceRegions(labels=labels, regions=tuple((int(face_label[r]), found[r]) for r in order),
                        contiguous=frozenset(pairs), exact=True, unwitnessed=unwitnessed)


def _sampled(labels: np.ndarray, dirs: Directions) -> ForceRegions:
    """Regions as runs of same-label candidate directions over the neighbour graph of ``dirs``."""
    regions = []
    for value in np.unique(labels):
        if value == 0:
            continue
        for idx in dirs.components(labels == value):
            regions.append((int(value), idx))
    member = -np.ones(len(dirs), dtype=int)
    for k, (_, idx) in enumerate(regions):
        member[idx] = k
    a, b = member[dirs.edges[:, 0]], member[dirs.edges[:, 1]]
    keep = (a >= 0) & (b >= 0) & (a != b)
    pairs = frozenset((int(min(x, y)), int(max(x, y))) for x, y in zip(a[keep], b[keep]))
    return ForceRegions(labels=labels, regions=tuple(regions), contiguous=pairs, exact=False)
