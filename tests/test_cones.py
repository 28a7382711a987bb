"""Cones and the generalized damper: properties that hold for any normals and command."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.cones import angle_to_cone, damper, project_cone

angle = st.floats(0, 2 * np.pi, allow_nan=False)


def _unit(a):
    return np.array([np.cos(a), np.sin(a)])


@settings(max_examples=300, deadline=None, derandomize=True)
@given(a=angle, b=angle, c=angle)
def test_concave_damper_motion_is_feasible_and_force_is_in_the_cone(a, b, c):
    N = np.stack([_unit(a), _unit(b)])
    delta = _unit(c)
    v, f, active = damper(delta, N)
    assert np.all(N @ v >= -1e-7)  # never penetrates
    assert np.allclose(v - delta, f, atol=1e-9)
    assert abs(v @ f) <= 1e-7  # the motion does no work against the reaction
    if np.linalg.norm(f) > 1e-9:
        p = project_cone(f, N)
        assert np.allclose(p, f, atol=1e-7)  # f lies in cone(N)
        assert active


@settings(max_examples=300, deadline=None, derandomize=True)
@given(a=angle, b=angle, d=angle)
def test_angle_to_cone_is_the_angle_to_its_nearest_ray(a, b, d):
    """Against brute force: the least angle to the rays of the cone, at most 90 degrees."""
    N = np.stack([_unit(a), _unit(b)])
    x = _unit(d)
    ang = float(angle_to_cone(x[None], N)[0])
    inside = np.allclose(project_cone(x, N), x, atol=1e-9)
    assert (ang <= 1e-6) == inside or abs(ang) < 1e-4
    span = (b - a + np.pi) % (2 * np.pi) - np.pi  # the cone is the shorter arc from a to b
    if abs(abs(span) - np.pi) > 1e-6:
        rays = np.stack([_unit(a + s * span) for s in np.linspace(0, 1, 4001)])
        nearest = float(np.min(np.arccos(np.clip(rays @ x, -1, 1))))
        assert abs(ang - min(nearest, np.pi / 2)) < 1e-3


@settings(max_examples=200, deadline=None, derandomize=True)
@given(a=angle, b=angle, c=angle)
def test_convex_formation_slides_off_onto_one_face(a, b, c):
    N = np.stack([_unit(a), _unit(b)])
    delta = _unit(c)
    v, f, active = damper(delta, N, convex=True)
    assert np.any(N @ v >= -1e-9)  # on the free side of at least one face
    if np.any(N @ delta >= 0):
        assert np.allclose(v, delta) and not active
    else:
        assert len(active) == 1


@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 3))
def test_angle_to_cone_all_with_kept_subsets_equals_it_without(seed, n):
    """Cones that share generators (as neighbouring SPs' do), asked in turn with one ``subsets`` dict: the
    angles bit for bit those computed afresh, degenerate (repeated) generators included."""
    from pfplan.cones import angle_to_cone_all

    rng = np.random.default_rng(seed)
    pool = rng.normal(size=(6, n))
    pool /= np.linalg.norm(pool, axis=1, keepdims=True)
    d = rng.normal(size=(200, n))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    kept: dict = {}
    for _ in range(8):
        G = pool[rng.choice(len(pool), int(rng.integers(1, 5)), replace=True)]
        assert angle_to_cone_all(d, G, subsets=kept).tobytes() == angle_to_cone_all(d, G).tobytes()
    assert kept  # the subsets were kept, and met again
