"""The executor's run-time shortcuts give numpy's values bit for bit (issue 11, item 7).

At each decision the executor checks and measures one pose and one force; the shortcuts skip
numpy's per-call dispatch (``getvector``'s check on a float vector, the force's norm
(:func:`pfplan.arrays.norm`), ``Directions.nearest`` on one vector). Each is compared here
with the numpy expression it replaced, on random vectors, NaN and infinities included.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pfplan.arrays import getvector, norm
from pfplan.directions import Directions, sphere

FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)
FINITE = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False, width=64)


def _slow_getvector(value, dim, name):
    """``getvector`` by its general path (numpy's conversion and reductions): a list is not an array,
    so the run-time shortcut does not apply."""
    return getvector(list(value), dim, name)


def _outcome(fn, *args):
    try:
        return "ok", fn(*args).tolist()
    except ValueError as exc:
        return "error", str(exc)


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, st.integers(1, 6), elements=FLOATS), st.integers(1, 6))
def test_getvector_fast_path_equals_numpy(value, dim):
    assert _outcome(getvector, value, dim, "measured force") == _outcome(_slow_getvector, value, dim,
                                                                         "measured force")


def test_getvector_fast_path_refuses_a_nan_in_one_line():
    with pytest.raises(ValueError, match=r"^measured configuration: expected finite numbers, got \[0.0, nan\]$"):
        getvector(np.array([0.0, np.nan]), 2, "measured configuration")


@settings(max_examples=500, deadline=None)
@given(arrays(np.float64, st.integers(1, 6), elements=FINITE))
def test_norm_is_numpy_norm_bit_for_bit(f):
    assert norm(f) == float(np.linalg.norm(f))


@pytest.mark.parametrize("n", [2, 3, 6])
def test_nearest_of_one_vector_is_the_old_expression(n):
    dirs: Directions = sphere(n, 400 if n == 6 else 64)
    rng = np.random.default_rng(5)
    v = rng.standard_normal((200, n))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for row in v:
        got = dirs.nearest(row)
        assert got.shape == (1,)
        assert int(got[0]) == int(np.argmax(np.atleast_2d(row) @ dirs.vectors.T, axis=1)[0])
        assert int(got[0]) == int(np.argmax(dirs.vectors @ row))  # the best cosine
    assert np.array_equal(dirs.nearest(v[:3]), np.argmax(v[:3] @ dirs.vectors.T, axis=1))  # rows unchanged


def _numpy_still(tol, duration, scales, steps):
    """``StillWatch.update`` by its numpy expression alone (the general path), for each ``(t, q)`` of ``steps``."""
    from pfplan.stillness import StillWatch

    w, out = StillWatch(tol=tol, duration=duration, scales=scales), []
    for t, q in steps:
        s = 1.0 if w.scales is None else w.scales
        if w.since is None or np.max(np.abs(q - w.q) * s) > w.tol:
            w.since, w.q = t, np.asarray(q, float).copy()
            out.append((False, w.since, w.q.tolist()))
        else:
            out.append((t - w.since >= w.duration, w.since, w.q.tolist()))
    return out


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    st.lists(arrays(np.float64, n, elements=st.one_of(FINITE, FLOATS, st.just(0.0))), min_size=1, max_size=12),
    st.one_of(st.none(), arrays(np.float64, n, elements=st.floats(0.0, 10.0))),
    st.floats(0.0, 1e3))))
def test_stillness_fast_path_equals_numpy(case):
    """The watch's run-time path (Python numbers) answers as numpy's expression at each step, with the same
    settling time and pose: NaN (which Python's ``max`` and numpy's place differently) and infinities included."""
    from pfplan.stillness import StillWatch

    poses, scales, tol = case
    steps = [(0.1 * i, q) for i, q in enumerate(poses)]
    w, got = StillWatch(tol=tol, duration=0.25, scales=scales), []
    for t, q in steps:
        got.append((w.update(t, q), w.since, w.q.tolist()))
    assert repr(got) == repr(_numpy_still(tol, 0.25, scales, steps))


@pytest.mark.parametrize("m", [720, 64, 8])
def test_nearest_one_on_a_ring_is_numpys_argmax(m):
    """``Directions.nearest_one`` (Python numbers on a ring) gives numpy's index: random vectors of every size, and
    vectors on the midpoints between two directions, just off them and on the directions (near-ties, which it leaves
    to numpy)."""
    from pfplan.directions import _TURN, ring

    dirs = ring(m)
    rng = np.random.default_rng(9)
    v = rng.standard_normal((4000, 2)) * 10.0 ** rng.uniform(-200, 200, (4000, 1))
    v[::3] /= np.linalg.norm(v[::3], axis=1, keepdims=True)
    a = (np.repeat(np.arange(m), 5) + np.tile([0.5, 0.0, 1e-13, 0.5 + 1e-13, 0.5 - 1e-13], m) + _TURN) * 2 * np.pi / m
    v = np.vstack([v, np.stack([np.cos(a), np.sin(a)], axis=1), [[0.0, 0.0], [np.nan, 1.0], [np.inf, 0.0]]])
    with np.errstate(invalid="ignore"):  # the NaN row
        for row in v:
            want = int(np.argmax(np.atleast_2d(row) @ dirs.vectors.T, axis=1)[0])
            assert dirs.nearest_one(row) == want == dirs.nearest_one(row.tolist())


def test_nearest_one_off_a_ring_is_nearest():
    """Directions that are not exactly a ring (a sphere's; a ring extended by more) take numpy's path."""
    from pfplan.directions import ring

    rng = np.random.default_rng(4)
    for dirs in (sphere(3, 64), ring(720).extended(np.array([[0.6, 0.8]]))):
        assert dirs._ring is None
        for row in rng.standard_normal((50, dirs.n)):
            assert dirs.nearest_one(row) == int(dirs.nearest(row)[0])
