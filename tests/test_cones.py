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
def test_angle_to_cone_is_zero_inside_and_positive_outside(a, b, d):
    N = np.stack([_unit(a), _unit(b)])
    x = _unit(d)
    ang = float(angle_to_cone(x[None], N)[0])
    inside = np.allclose(project_cone(x, N), x, atol=1e-9)
    assert (ang <= 1e-6) == inside or abs(ang) < 1e-4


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
