"""pfplan/bases.py: Gram–Schmidt keeps orientation; hull faces are wound outwards."""

import doctest

import numpy as np

import pfplan.bases
from pfplan.bases import hull_triangles, orthonormal_basis


def test_examples():
    assert doctest.testmod(pfplan.bases).failed == 0


def test_orthonormal_basis_keeps_orientation():
    B = orthonormal_basis([[0.0, 2.0], [1.0, 1.0], [3.0, 3.0]], 2)
    assert B.shape == (2, 2)
    assert np.allclose(B @ B.T, np.eye(2))
    assert np.allclose(B[0], [0, 1]) and np.allclose(B[1], [1, 0])  # not flipped
    assert orthonormal_basis([], 3).shape == (0, 3)


def test_hull_faces_point_away_from_the_centre():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(40, 3)) + [5.0, -2.0, 1.0]
    faces = hull_triangles(points)
    centre = points.mean(axis=0)
    a, b, c = (points[faces[:, k]] for k in range(3))
    outward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre)
    assert len(faces) >= 4 and np.all(outward > 0)
