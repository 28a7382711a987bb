"""Geometry: the dof chain's analytic Jacobian and the polytopes of the parts."""

from __future__ import annotations

import numpy as np
import pytest

from pfplan.features import Polytope
from pfplan.kinematics import point_jacobian, pose_from_q

CHAINS = [("x", "y"), ("x", "y", "rz"), ("x", "z", "ry"), ("rx",), ("x", "y", "z", "rx", "ry", "rz"),
          ("rz", "ry", "rx", "x"), ("y", "rx", "rz")]


def _numeric_jacobian(dofs, q, p_M, eps=1e-6):
    """Central differences of ``X_WM(q) p_M`` (m per dof unit)."""
    J = np.zeros((3, len(q)))
    for i in range(len(q)):
        dq = np.zeros(len(q))
        dq[i] = eps
        Xp, Xm = pose_from_q(dofs, q + dq), pose_from_q(dofs, q - dq)
        J[:, i] = ((Xp[:3, :3] @ p_M + Xp[:3, 3]) - (Xm[:3, :3] @ p_M + Xm[:3, 3])) / (2 * eps)
    return J


@pytest.mark.parametrize("dofs", CHAINS)
def test_the_analytic_jacobian_matches_finite_differences(dofs):
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = np.array([rng.uniform(-0.1, 0.1) if d in "xyz" else rng.uniform(-np.pi, np.pi) for d in dofs])
        p_M = rng.uniform(-0.05, 0.05, 3)
        X = pose_from_q(dofs, q)
        p_W = X[:3, :3] @ p_M + X[:3, 3]
        J = point_jacobian(dofs, q, p_W)
        assert J.shape == (3, len(dofs))
        assert np.allclose(J, _numeric_jacobian(dofs, q, p_M), atol=1e-8)


def test_a_rotation_moves_a_point_along_axis_cross_lever_arm():
    # rz by 90 degrees at x = 0.1: a point 0.2 above the frame origin moves in -x when rz grows
    J = point_jacobian(("x", "rz"), np.array([0.1, np.pi / 2]), np.array([0.1, 0.2, 0.0]))
    assert np.allclose(J, [[1.0, -0.2], [0.0, 0.0], [0.0, 0.0]])


def test_a_box_polytope_has_the_features_of_a_box():
    box = Polytope.from_points(np.array([[x, y, z] for x in (0, 2) for y in (0, 1) for z in (0, 1)], float))
    assert (len(box.vertices), len(box.edges), len(box.faces)) == (8, 12, 6)
    assert all(len(f) == 4 for f in box.faces)
    face = box.support(np.array([0.0, 0.0, -1.0]), part=3)
    assert face.kind == "face" and face.part == 3 and np.allclose(box.normals[face.index], [0, 0, -1])
    edge = box.support(np.array([1.0, -1.0, 0.0]), part=3)
    assert edge.kind == "edge" and np.allclose(np.abs(box.edge_direction(edge.index)), [0, 0, 1])
    assert box.support(np.array([1.0, 1.0, 1.0]), part=3).kind == "vertex"
    # within the tolerance a face stays a face; past it the support is an edge
    assert box.support(np.array([1e-8, 1.0, 0.0]), part=3).kind == "face"
    assert box.support(np.array([1e-3, 1.0, 0.0]), part=3).kind == "edge"
