"""A C-obstacle's faces at a fixed rotation (pfplan/on_demand/minkowski.py), at small tilts especially.

At a tilt of 1e-9 to 1e-6 rad a part's flush faces become nearly coplanar hull facets (normals within
the 1.4e-6 rad that :func:`~pfplan.on_demand.minkowski.obstacle_facets` takes as one face). The faces must
still cover the hull and lie on it: their polygons' areas sum to at least the hull's surface area, each hull
facet lies in a nearly parallel face's polygon, each polygon lies on the hull's surface (within 1e-6 m), and no
hull point lies outside a face's plane (the offsets are support planes). On main before 2026-12-24 a merged face kept only the points near its first
facet's plane: at a 4e-9 rad tilt the peg's floor C-obstacle lost 29 % of its surface area, and a face whose
support set was not a feature (a face tilted so that one corner fell just past the tolerance) was dropped.
"""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from conftest import SIX_DOF_TASKS, six_dof_parts
from pfplan.kinematics import rot_rpy
from pfplan.on_demand.minkowski import REL_TOL, obstacle_facets


def _plane_axes(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _area(polygon: np.ndarray, n: np.ndarray) -> float:
    """The area (m^2) of a polygon (k, 3) in order round it, projected on the plane of normal ``n``."""
    u, v = _plane_axes(n)
    x, y = polygon @ u, polygon @ v
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _past_edges(points: np.ndarray, polygon: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(k,) how far (m) each point lies past the polygon's farthest edge, in the plane of ``n`` (<= 0: inside)."""
    u, v = _plane_axes(n)
    P, Q = np.c_[polygon @ u, polygon @ v], np.c_[points @ u, points @ v]
    edges = np.roll(P, -1, axis=0) - P
    outward = np.c_[edges[:, 1], -edges[:, 0]] / np.linalg.norm(edges, axis=1)[:, None]
    if np.mean(((P.mean(axis=0) - P) * outward).sum(axis=1)) > 0:
        outward = -outward
    return ((Q[:, None, :] - P[None]) * outward[None]).sum(axis=2).max(axis=1)


def _hull(env, moving, R):
    pts = (np.asarray(env.vertices, float)[:, None, :] - (np.asarray(moving.vertices, float) @ R.T)[None]).reshape(-1, 3)
    return pts, ConvexHull(pts), REL_TOL * float(np.max(np.ptp(pts, axis=0)))


def _check_cover(name: str, R: np.ndarray) -> None:
    moving, parts = six_dof_parts(name)
    for p, env in parts:
        pts, hull, tol = _hull(env, moving, R)
        faces = obstacle_facets(env, moving, p, R)
        # nothing lost: the polygons' areas sum to at least the hull's surface area (more where merged faces'
        # polygons overlap their nearly coplanar neighbours: up to 1e-7 m off the hull, seen up to 2.3 % of it)
        total = sum(_area(f.polygon, f.normal) for f in faces)
        assert total >= hull.area * (1 - 1e-9), (name, p, total, hull.area)
        # ... and each hull facet's centre is in the polygon of a face nearly parallel to it (normals within
        # 1e-5 rad, the facet within 1e-6 m of the face's plane)
        for simplex, eq in zip(hull.simplices, hull.equations):
            n, corners = eq[:3] / np.linalg.norm(eq[:3]), pts[simplex]
            assert any(f.normal @ n > 1 - 5e-11 and np.abs(corners @ f.normal + f.offset).max() <= 1e-6
                       and _past_edges(corners.mean(axis=0)[None], f.polygon, f.normal)[0] <= tol
                       for f in faces), (name, p, corners)
        planes = hull.equations / np.linalg.norm(hull.equations[:, :3], axis=1)[:, None]
        for f in faces:
            assert (pts @ f.normal + f.offset).max() <= 0.0, (name, p, f.key)  # a support plane: no point outside
            # nothing added: the polygon lies on the hull's surface (its centre and the midpoints of its centre
            # and corners, within 1e-6 m: the largest of the hull's plane functions is the distance outside)
            c = f.polygon.mean(axis=0)
            probes = np.vstack([c, 0.5 * (c + f.polygon)])
            assert np.abs((probes @ planes[:, :3].T + planes[:, 3]).max(axis=1)).max() <= 1e-6, (name, p, f.key)


def test_a_tilt_of_four_nanoradians_keeps_the_floors_top_whole():
    """The case found by the CI dry run: the peg over the floor tilted 4e-9 rad about x. The floor's
    C-obstacle top is the floor's top (40 mm square: its x and y extents from the hull) grown by the peg's
    12 mm square: 52 mm wide, not 12 mm."""
    moving, parts = six_dof_parts("peg_hole_6dof")
    R = rot_rpy(4e-9, 0.0, 0.0)
    p, floor = parts[-1]
    pts, _, _ = _hull(floor, moving, R)
    top = max(obstacle_facets(floor, moving, p, R), key=lambda f: f.normal[2])
    assert top.normal[2] > 1 - 1e-12
    width = np.ptp(top.polygon, axis=0)[:2]
    assert np.allclose(width, np.ptp(pts, axis=0)[:2], atol=1e-9), width
    _check_cover("peg_hole_6dof", R)


axes = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(SIX_DOF_TASKS), axes, st.floats(-10.0, -5.0), st.booleans())
def test_the_faces_cover_the_hull_at_small_tilts(name, axis, log_turn, principal):
    """A turn of 1e-10 to 1e-5 rad about a random axis (or the principal axis nearest it): the polygons'
    areas sum to at least the hull's surface area, each hull facet lies in a face's polygon, and each polygon
    lies on the hull."""
    a = np.asarray(axis, float)
    if principal:
        a = np.where(np.abs(a) == np.abs(a).max(), np.sign(a), 0.0)
    _check_cover(name, rot_rpy(*(10.0 ** log_turn * a / np.linalg.norm(a))))


@pytest.mark.parametrize("name", SIX_DOF_TASKS)
def test_the_faces_cover_the_hull_at_zero_and_at_a_few_degrees(name):
    for rot in [(0.0, 0.0, 0.0), (0.03, -0.02, 0.01), (-0.05, 0.05, -0.05)]:
        _check_cover(name, rot_rpy(*rot))
