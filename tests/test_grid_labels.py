"""grid_labels: the labels of a whole grid by marking boxes, against ContactSpace.labels (k-d trees)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from pfplan.contact_space import ContactSpace, Hypothesis
from pfplan.grid_labels import _union_of_boxes, grid_labels


def _space(U: np.ndarray, point_sets: list[np.ndarray]) -> ContactSpace:
    n = len(U)
    hyps = [Hypothesis("free", (), np.zeros((0, n)), np.zeros((0, n)))]
    hyps += [Hypothesis(chr(ord("a") + j), (j,), pts, np.ones((1, n)) / np.sqrt(n)) for j, pts in enumerate(point_sets)]
    trees = tuple(None if h.is_free else cKDTree(h.points / U) for h in hyps)
    return ContactSpace(dofs=("x", "y", "z")[:n], scales=np.ones(n), U=U, domain=np.zeros((n, 2)), surfaces=(),
                        hypotheses=tuple(hyps), step=np.ones(n), trees=trees)


def _by_trees(cs: ContactSpace, origin, cell, shape) -> np.ndarray:
    idx = np.indices(shape).reshape(len(shape), -1).T
    centres = origin + idx * cell
    return cs.labels(centres, free_mask=np.zeros(len(centres), bool)).reshape(shape)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 3), seed=st.integers(0, 2**31 - 1), on_edge=st.floats(0.0, 1.0))
def test_grid_labels_equal_the_tree_labels(n, seed, on_edge):
    """Random grids and samples, a share of them put exactly one U from a cell centre along a dof (where
    the rounded test ``|x - p| <= 1`` decides either way): the same labels as the k-d tree query."""
    rng = np.random.default_rng(seed)
    U = rng.uniform(1e-4, 2e-3, n)
    cell = U * rng.choice([0.25, 0.3, 0.5, 1.0 / 3.0])
    shape = tuple(int(s) for s in rng.integers(2, 9, n))
    origin = rng.uniform(-0.02, 0.02, n) + 0.0173 * cell
    centres_x = [(origin[i] + np.arange(shape[i]) * cell[i]) / U[i] for i in range(n)]
    point_sets = []
    for _ in range(int(rng.integers(1, 5))):
        m = int(rng.integers(1, 40))
        span = np.array([shape[i] * cell[i] for i in range(n)])
        pts = origin - 1.5 * U + rng.uniform(0, 1, (m, n)) * (span + 3 * U)
        edge = rng.uniform(0, 1, m) < on_edge
        for k in np.flatnonzero(edge):  # exactly 1 (in q / U) from a centre along one dof, then back to q
            i = int(rng.integers(n))
            x = centres_x[i][int(rng.integers(shape[i]))]
            pts[k, i] = (x + rng.choice([-1.0, 1.0]) + rng.choice([-1, 0, 1]) * 1e-15 * abs(x)) * U[i]
        point_sets.append(pts)
    cs = _space(U, point_sets)
    assert np.array_equal(grid_labels(cs, origin, cell, shape), _by_trees(cs, origin, cell, shape))


def test_a_sample_exactly_one_U_away_is_within():
    """A sample whose ``x - p`` is exactly 1 in ``q / U`` gives its bit (``<=``, as the tree's test); a
    sample a rounding step farther does not."""
    U, cell, origin = np.array([1.0]), np.array([0.5]), np.array([0.0])
    near = _space(U, [np.array([[-1.0]])])
    far = _space(U, [np.array([[np.nextafter(-1.0, -2.0)]])])
    assert grid_labels(near, origin, cell, (3,)).tolist() == [3, 0, 0]
    assert grid_labels(far, origin, cell, (3,)).tolist() == [0, 0, 0]
    assert _by_trees(near, origin, cell, (3,)).tolist() == [3, 0, 0]


def test_union_of_boxes_equals_marking_each_box():
    rng = np.random.default_rng(4)
    shape = (5, 7, 4)
    lo = rng.integers(0, 4, (30, 3))
    hi = lo + rng.integers(1, 4, (30, 3))
    hi = np.minimum(hi, shape)
    want = np.zeros(shape, bool)
    for a, b in zip(lo, hi):
        want[a[0]:b[0], a[1]:b[1], a[2]:b[2]] = True
    assert np.array_equal(_union_of_boxes(lo, hi, shape), want)
