"""The rotation slices' building blocks give the same bits as the plainer code they replaced.

A six-dof plan spends half its CPU building rotation slices (``bench/slice_build.py``), so three steps were
made cheaper: a C-obstacle's faces wholly outside the kept translations are skipped before they are ordered
and named (:func:`~pfplan.on_demand.minkowski.obstacle_facets` with ``outside``), nearly parallel hull
facets are grouped by one product and union-find (:func:`~pfplan.on_demand.minkowski._faces`), and
:func:`~pfplan.on_demand.pieces.clip` works in Python floats. Each is checked here against a copy of the
code before (the ``_former`` functions), array for array and bit for bit, on the shipped six-dof parts at
random rotations, small tilts included (where flush faces split into nearly coplanar facets).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from conftest import ROOT, SIX_DOF_TASKS, six_dof_parts
from pfplan.arrays import norm
from pfplan.fcl_scene import Scene
from pfplan.kinematics import rot_rpy
from pfplan.on_demand import minkowski
from pfplan.on_demand.minkowski import _NEAR_SAME, _SAME_FACE, _faces, obstacle_facets
from pfplan.on_demand.pieces import TOL, _dedupe, clip, clip_to_box
from pfplan.spec import load_task


def _faces_former(hull: ConvexHull):
    """``minkowski._faces`` before: facet by facet, each joined to the groups of the earlier parallel ones."""
    group = np.empty(len(hull.equations), dtype=int)
    normals = np.empty((len(hull.equations), 3))
    for i, eq in enumerate(hull.equations):
        n = eq[:3] / norm(eq[:3])
        seen = normals[:i]
        dots = seen @ n
        if (np.abs(dots - _SAME_FACE) <= _NEAR_SAME).any():
            linked = np.array([j for j, m in enumerate(seen) if float(n @ m) > _SAME_FACE], dtype=int)
        else:
            linked = np.flatnonzero(dots > _SAME_FACE)
        if len(linked):
            first = int(group[linked].min())
            group[:i][np.isin(group[:i], group[linked])] = first
            group[i] = first
        else:
            group[i] = i
        normals[i] = n
    firsts = np.unique(group)
    return normals[firsts], [np.unique(hull.simplices[group == g]) for g in firsts]


def _clip_former(piece, n, d, outside):
    """``pieces.clip`` before: numpy reductions and numpy rows."""
    s = -1.0 if outside else 1.0
    v = s * (piece @ n + d)
    if (v <= TOL).all():
        return piece
    if (v > TOL).all():
        return piece[:0]
    k = len(piece)
    if k == 1:
        return piece[:0]
    vl = v.tolist()
    if k == 2:
        a, b = piece
        x = a + (vl[0] / (vl[0] - vl[1])) * (b - a)
        return np.vstack([a if vl[0] <= TOL else b, x])
    out = []
    for i in range(k):
        j = (i + 1) % k
        vi, vj = vl[i], vl[j]
        if vi <= TOL:
            out.append(piece[i])
        if (vi <= TOL) != (vj <= TOL) and abs(vi - vj) > 0:
            x = piece[i] + (vi / (vi - vj)) * (piece[j] - piece[i])
            if vi < -TOL or vj < -TOL:
                out.append(x)
    return _dedupe(np.asarray(out))


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


angles = st.floats(-0.03, 0.03, allow_nan=False)
tilts = st.sampled_from([0.0, 1e-10, 1e-9, 4e-9, 1e-7, 1e-6, 1e-5])


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(SIX_DOF_TASKS), rot=st.tuples(angles, angles, angles), tilt=tilts)
@example(name="peg_hole_6dof", rot=(0.0, 0.0, 0.0), tilt=4e-9)
def test_faces_grouped_by_union_find_are_the_facet_by_facet_groups(name, rot, tilt):
    moving, env = six_dof_parts(name)
    R = rot_rpy(rot[0] + tilt, rot[1], rot[2] - tilt)
    M = np.asarray(moving.vertices, float) @ R.T
    for _, poly in env:
        E = np.asarray(poly.vertices, float)
        hull = ConvexHull((E[:, None, :] - M[None, :, :]).reshape(-1, 3))
        normals, corners = _faces(hull)
        ref_normals, ref_corners = _faces_former(hull)
        assert _same(normals, ref_normals)
        assert len(corners) == len(ref_corners) and all(_same(a, b) for a, b in zip(corners, ref_corners))


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(SIX_DOF_TASKS), rot=st.tuples(angles, angles, angles), tilt=tilts,
       centre=st.tuples(*[st.floats(-0.02, 0.02)] * 3), half=st.floats(0.0005, 0.02))
def test_faces_outside_the_bound_are_the_ones_clipping_would_drop(name, rot, tilt, centre, half):
    """Skipped faces are exactly faces that clipping to the box empties: the faces kept after clipping are the
    same, in the same order, with the same bits, with and without ``outside``; and some are skipped."""
    moving, env = six_dof_parts(name)
    R = rot_rpy(rot[0] + tilt, rot[1], rot[2] - tilt)
    box = np.c_[np.asarray(centre) - half, np.asarray(centre) + half]

    def kept(facets):
        out = []
        for f in facets:
            poly = clip_to_box(f.polygon, box[:, 0], box[:, 1])
            if len(poly) >= 3:
                out.append((f.key, f.normal, f.offset, poly))
        return out

    for p, poly in env:
        every = obstacle_facets(poly, moving, p, R)
        fewer = obstacle_facets(poly, moving, p, R, outside=box)
        assert len(fewer) <= len(every)
        a, b = kept(every), kept(fewer)
        assert [k for k, *_ in a] == [k for k, *_ in b]
        for (_, n1, d1, p1), (_, n2, d2, p2) in zip(a, b):
            assert _same(n1, n2) and d1 == d2 and _same(p1, p2)


def test_a_bound_far_from_the_part_skips_every_face():
    moving, env = six_dof_parts("peg_hole_6dof")
    p, poly = env[0]
    far = np.array([[5.0, 5.1], [5.0, 5.1], [5.0, 5.1]])
    assert obstacle_facets(poly, moving, p, np.eye(3), outside=far) == []
    assert len(obstacle_facets(poly, moving, p, np.eye(3))) > 0


def test_the_margin_keeps_a_face_just_outside_the_bound():
    """A face a hair (less than the margin) beyond the box is not skipped: only clipping decides there."""
    moving, env = six_dof_parts("peg_hole_6dof")
    p, poly = env[0]
    faces = obstacle_facets(poly, moving, p, np.eye(3))
    top = max(faces, key=lambda f: f.polygon[:, 2].min())
    z = float(top.polygon[:, 2].min())
    box = np.array([[-1.0, 1.0], [-1.0, 1.0], [-1.0, z - 0.5 * minkowski.OUTSIDE_MARGIN]])
    keys = [f.key for f in obstacle_facets(poly, moving, p, np.eye(3), outside=box)]
    assert top.key in keys


polygons = st.integers(3, 8).flatmap(lambda k: st.tuples(
    st.lists(st.floats(0.0, 2 * np.pi), min_size=k, max_size=k, unique=True), st.floats(0.001, 0.01),
    st.tuples(*[st.floats(-0.01, 0.01)] * 3)))


@settings(max_examples=200, deadline=None)
@given(poly=polygons, n=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
       d=st.floats(-0.02, 0.02), outside=st.booleans(), points=st.integers(1, 3))
def test_clip_in_python_floats_is_the_numpy_clip(poly, n, d, outside, points):
    angles_, r, c = poly
    ring = np.array([[c[0] + r * np.cos(a), c[1] + r * np.sin(a), c[2] + 0.3 * r * np.cos(a)] for a in sorted(angles_)])
    piece = ring if points == 3 else ring[:points]
    n = np.asarray(n, float) / np.linalg.norm(n)
    assert _same(clip(piece, n, d, outside), _clip_former(piece, n, d, outside))


def _axes_former(piece):
    """``pieces.axes_and_extents`` before: one piece at a time, its own arrays."""
    from pfplan.arrays import norm as vector_norm
    from pfplan.on_demand.pieces import MAX_AXES, cross_rows
    eye = np.eye(3)
    rows = [eye]
    if len(piece) >= 2:
        edges = np.roll(piece, -1, axis=0) - piece if len(piece) > 2 else piece[1:] - piece[:1]
        if len(piece) > 2:
            n = cross_rows(piece[1] - piece[0], piece[2] - piece[0])
            rows.append(n[None] / max(vector_norm(n), 1e-300))
        rows.append(cross_rows(edges[:, None, :], eye[None]).reshape(-1, 3))
    ax = np.vstack(rows)
    norm_ = np.linalg.norm(ax, axis=1)
    ax = ax[norm_ > 1e-12] / norm_[norm_ > 1e-12, None]
    ax = ax[:MAX_AXES]
    proj = piece @ ax.T
    axes = np.zeros((MAX_AXES, 3))
    lo, hi = np.full(MAX_AXES, -np.inf), np.full(MAX_AXES, np.inf)
    axes[:len(ax)], lo[:len(ax)], hi[:len(ax)] = ax, proj.min(axis=0), proj.max(axis=0)
    return axes, lo, hi


@settings(max_examples=60, deadline=None)
@given(shapes=st.lists(st.tuples(polygons, st.integers(1, 3)), min_size=1, max_size=12))
def test_axes_of_many_pieces_are_each_pieces_own(shapes):
    from pfplan.on_demand.pieces import axes_and_extents_many
    pieces = []
    for (angles_, r, c), points in shapes:
        ring = np.array([[c[0] + r * np.cos(a), c[1] + r * np.sin(a), c[2] + 0.3 * r * np.sin(2 * a)]
                         for a in sorted(angles_)])
        pieces.append(ring if points == 3 else ring[:points])
    axes, lo, hi = axes_and_extents_many(pieces)
    for i, piece in enumerate(pieces):
        a, l, h = _axes_former(piece)
        assert _same(axes[i], a) and _same(lo[i], l) and _same(hi[i], h)


@lru_cache(maxsize=None)
def _lattice(name: str):
    from pfplan.partition_build import measurement_grid
    task = load_task(ROOT / "tasks" / f"{name}.yaml")
    scene = Scene.from_task(task)
    origin, cell, _ = measurement_grid(task, 2.0)
    return task, scene, origin, cell


@settings(max_examples=6, deadline=None)
@given(name=st.sampled_from(SIX_DOF_TASKS), k=st.tuples(*[st.integers(-3, 3)] * 3))
def test_a_slice_is_built_as_without_the_shortcuts(name, k):
    """A whole slice (pieces, axes, extents, hypotheses, contacts) is the same, bit for bit, with faces
    skipped outside the bound and segments not clipped by faces they lie inside, as without either."""
    import pfplan.on_demand.rotation_slices as rs
    task, scene, origin, cell = _lattice(name)
    fast_slices = rs.RotationSlices(task, scene.polytopes, origin, cell)
    fast = fast_slices.slice(k)
    inside, facets = rs.INSIDE, rs.obstacle_facets
    try:
        rs.INSIDE = -np.inf
        rs.obstacle_facets = lambda env, moving, part, R, outside=None: facets(env, moving, part, R)
        plain_slices = rs.RotationSlices(task, scene.polytopes, origin, cell)
        plain = plain_slices.slice(k)
    finally:
        rs.INSIDE, rs.obstacle_facets = inside, facets
    for field in ("rotation", "hyp", "axes", "lo", "hi", "box_lo", "box_hi"):
        assert _same(getattr(fast, field), getattr(plain, field)), field
    assert len(fast.pieces) == len(plain.pieces) and all(_same(a, b) for a, b in zip(fast.pieces, plain.pieces))
    assert fast_slices.keys == plain_slices.keys and list(fast_slices.contacts) == list(plain_slices.contacts)
    assert len(fast.pieces) > 0
