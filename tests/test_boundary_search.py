"""The grid's remaining blocks enumerated at once (boundary_search.block_points) give the points the
block-by-block meshgrids gave, in the same order."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.boundary_search import block_points


@settings(max_examples=200, deadline=None, derandomize=True)
@given(shape=st.lists(st.integers(1, 9), min_size=1, max_size=4), size=st.integers(1, 4),
       seed=st.integers(0, 2**32 - 1), blocks=st.integers(1, 8))
def test_block_points_equal_one_meshgrid_per_block(shape, size, seed, blocks):
    rng = np.random.default_rng(seed)
    n = len(shape)
    lo = np.stack([rng.integers(0, s, blocks) for s in shape], axis=1)
    hi = np.minimum(lo + size, shape)
    expected = np.concatenate([np.stack(np.meshgrid(*[np.arange(lo[b, i], hi[b, i]) for i in range(n)],
                                                    indexing="ij"), axis=-1).reshape(-1, n) for b in range(blocks)])
    assert np.array_equal(block_points(lo, size, tuple(shape)), expected)
