"""BoxIndex: the points in a box from bucketed points, against the box test on all of them."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.box_index import BoxIndex


def _brute(points, lo, hi):
    return np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))


@settings(max_examples=80, deadline=None)
@given(n=st.integers(1, 3), seed=st.integers(0, 2**31 - 1), width=st.floats(0.01, 3.0))
def test_rows_in_equal_the_box_test_on_every_point(n, seed, width):
    """Random points on a coarse lattice (many ties, points on bucket edges and on the boxes' faces),
    random boxes, some beyond the points or empty: the same rows, in order."""
    rng = np.random.default_rng(seed)
    points = rng.integers(-20, 20, (int(rng.integers(0, 300)), n)) * 0.1 * rng.uniform(0.5, 2.0, n)
    index = BoxIndex(points, np.full(n, width) * rng.uniform(0.5, 2.0, n))
    for _ in range(20):
        if len(points) and rng.uniform() < 0.5:  # faces through sample points
            lo, hi = points[rng.integers(len(points))], points[rng.integers(len(points))]
        else:
            lo, hi = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
        lo, hi = np.minimum(lo, hi) if rng.uniform() < 0.9 else hi, np.maximum(lo, hi) if rng.uniform() < 0.9 else lo
        got = index.rows_in(lo, hi)
        assert np.array_equal(got, _brute(points, lo, hi))


def test_a_point_on_a_bucket_edge_and_on_the_box_face_is_found():
    points = np.array([[1.0, 1.0], [0.999999999, 1.0], [2.0, 0.0]])
    index = BoxIndex(points, np.array([1.0, 1.0]))
    assert index.rows_in(np.array([1.0, 1.0]), np.array([1.0, 1.0])).tolist() == [0]
    assert index.rows_in(np.array([0.5, 0.0]), np.array([2.0, 1.0])).tolist() == [0, 1, 2]
    assert index.rows_in(np.array([2.5, 0.0]), np.array([3.0, 1.0])).tolist() == []
