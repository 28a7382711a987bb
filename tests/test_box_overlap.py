"""Box pairs decided without FCL (pfplan/box_overlap.py) agree with FCL's collide, and the
rotating scene's yes/no queries equal a plain FCL loop."""

from __future__ import annotations

import fcl
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT
from pfplan.box_overlap import box_pair_decisions
from pfplan.fcl_scene import Scene
from pfplan.kinematics import rotations_rpy
from pfplan.spec import load_task

REQUEST = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)


def _fcl(side1, R1, T1, side2, R2, T2) -> np.ndarray:
    a = fcl.CollisionObject(fcl.Box(*side1))
    b = fcl.CollisionObject(fcl.Box(*side2), fcl.Transform(R2, T2))
    out = np.empty(len(T1), dtype=bool)
    for k in range(len(T1)):
        a.setRotation(R1[k])
        a.setTranslation(T1[k])
        out[k] = fcl.collide(a, b, REQUEST, fcl.CollisionResult()) > 0
    return out


def _touching(side1, R1, dirs, side2, R2, T2) -> np.ndarray:
    """Centres of box 1 (rotations ``R1``) where it just touches box 2, along directions ``dirs``
    from box 2's centre: bisected with FCL to 1e-15 m."""
    inside, outside = np.repeat(T2[None], len(dirs), 0), T2 + 10.0 * dirs * (np.max(side1) + np.max(side2))
    for _ in range(60):
        mid = 0.5 * (inside + outside)
        hit = _fcl(side1, R1, mid, side2, R2, T2)
        inside[hit], outside[~hit] = mid[hit], mid[~hit]
    return 0.5 * (inside + outside)


sides = st.lists(st.floats(0.001, 0.05), min_size=3, max_size=3).map(np.array)
angles = st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3).map(np.array)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(side1=sides, side2=sides, rpy2=angles, seed=st.integers(0, 2**32 - 1),
       axis_only=st.sampled_from([None, 0, 1, 2]))
def test_decisions_agree_with_fcl(side1, side2, rpy2, seed, axis_only):
    """Wherever a pose is decided, FCL gives that answer: random poses, and poses on, just off
    (1e-13 to 1e-6 m) and across the touching boundary; rotations about one world axis only
    (exact zeros in R, the degenerate edge axes) as well as general ones."""
    rng = np.random.default_rng(seed)
    k = 120
    rpy1 = rng.uniform(-np.pi, np.pi, (k, 3))
    if axis_only is not None:
        rpy1[:, [i for i in range(3) if i != axis_only]] = 0.0
        rpy2 = np.zeros(3)
    R1, R2 = rotations_rpy(rpy1), rotations_rpy(rpy2[None])[0]
    T2 = rng.uniform(-0.02, 0.02, 3)
    dirs = rng.normal(size=(k, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    edge = _touching(side1, R1, dirs, side2, R2, T2)
    offsets = np.array([0.0, 1e-13, -1e-13, 1e-9, -1e-9, 1e-6, -1e-6, 3e-3, -3e-3])
    T1 = np.concatenate([edge + o * dirs for o in offsets] + [T2 + rng.uniform(-0.05, 0.05, (k, 3))])
    R1 = np.tile(R1, (len(offsets) + 1, 1, 1))
    apart, overlapping = box_pair_decisions(R1, T1, side1, R2, T2, side2)
    truth = _fcl(side1, R1, T1, side2, R2, T2)
    assert not np.any(apart & overlapping)
    assert not np.any(apart & truth), "decided apart where FCL finds a collision"
    assert not np.any(overlapping & ~truth), "decided overlapping where FCL finds none"
    assert (apart | overlapping).mean() > 0.5  # the decisions do settle most poses (so the test means something)


def test_touching_poses_are_left_to_fcl():
    """Exactly at the boundary (face on face, within the margin) nothing is decided."""
    side = np.array([0.01, 0.01, 0.01])
    R = np.repeat(np.eye(3)[None], 3, 0)
    T1 = np.array([[0.01, 0.0, 0.0], [0.01 + 1e-13, 0.002, 0.0], [0.01 - 1e-13, 0.0, 0.003]])
    apart, overlapping = box_pair_decisions(R, T1, side, np.eye(3), np.zeros(3), side)
    assert not apart.any() and not overlapping.any()


def test_rotating_scene_queries_equal_plain_fcl():
    """``Scene.colliding_many`` of a shipped rotating task (three boxes) at random
    configurations and at configurations bisected onto each part's boundary equals asking
    FCL at every pair; it asks FCL far less often."""
    task = load_task(ROOT / "tasks" / "peg_hole_ry.yaml")
    scene = Scene.from_task(task)
    rng = np.random.default_rng(8)
    ws = np.asarray(task.workspace, dtype=float)
    Q = rng.uniform(ws[:, 0], ws[:, 1], (3000, task.n))
    for part in (None, 0, 1, 2):
        # onto the boundary along z (down into the parts), bisected with the plain loop
        # (30 halvings: about 1e-11 m from it, decided; 50 on a tenth of them: on it, left to FCL)
        lo, hi = Q.copy(), Q.copy()
        lo[:, 1], hi[:, 1] = ws[1, 0] - 0.01, ws[1, 1] + 0.01
        probe = [Q]
        for it in range(50):
            mid = 0.5 * (lo + hi)
            hit = scene.colliding_by_fcl_alone(mid, part)
            lo[hit], hi[~hit] = mid[hit], mid[~hit]
            if it == 29:
                probe += [lo.copy(), hi.copy()]
                lo, hi = lo[:300], hi[:300]
        probe = np.concatenate(probe + [lo, hi])
        before = scene.queries
        fast = scene.colliding_many(probe, part)
        asked = scene.queries - before
        assert np.array_equal(fast, scene.colliding_by_fcl_alone(probe, part))
        assert 0 < asked < 0.2 * len(probe)
