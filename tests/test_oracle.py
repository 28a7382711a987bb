"""The contact oracle: the FCL scene and the analytic half-space fake answer alike."""

from __future__ import annotations

import numpy as np

from conftest import ROOT
from pfplan.features import MOVING, BasicContact, Feature
from pfplan.geometry import Scene
from pfplan.oracle import ContactOracle, HalfSpaceOracle
from pfplan.spec import load_task


def _corner():
    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    scene = Scene.from_task(task)
    # the floor's top (y >= 0) and the wall's right side (x >= 0), as half-spaces
    fake = HalfSpaceOracle(task.dofs, scene.polytope(MOVING), np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
                           np.zeros(2))
    return task, scene, fake


def test_both_implement_the_protocol():
    _, scene, fake = _corner()
    assert isinstance(scene, ContactOracle) and isinstance(fake, ContactOracle)


def test_the_half_space_fake_agrees_with_fcl_on_a_box_in_a_corner():
    _, scene, fake = _corner()
    rng = np.random.default_rng(3)
    Q = rng.uniform(-0.006, 0.03, size=(300, 2))
    for part in (None, 0, 1):
        assert np.array_equal(fake.colliding_many(Q, part), scene.colliding_many(Q, part))
    assert np.allclose(fake.penetration_many(Q), scene.penetration_many(Q), atol=1e-9)
    hits = 0
    for q in Q[np.any(Q < 0, axis=1)][:40]:
        ours, theirs = fake.contacts(q), scene.contacts(q)
        for part in (0, 1):
            a = [c for c in ours if c.part == part]
            b = [c for c in theirs if c.part == part]
            assert bool(a) == bool(b)
            if not a:
                continue
            hits += 1
            # the same moving feature on the same plane (a half-space has one face, a box six)
            (mine,), (fcls,) = {c.features for c in a}, {c.features for c in b}
            assert mine[0] == fcls[0] and mine[1].kind == fcls[1].kind == "face"
            assert np.allclose(scene.polytope(part).normals[fcls[1].index], fake.normals[part])
            assert all(np.allclose(c.n_W, a[0].n_W, atol=1e-9) for c in b)
            assert abs(max(c.depth for c in a) - max(c.depth for c in b)) < 1e-9
    assert hits > 20


def test_a_block_flat_on_the_floor_touches_face_to_face():
    _, scene, fake = _corner()
    q = np.array([0.05, -0.001])
    (pair,) = {c.features for c in scene.contacts(q)}
    mov, env = pair
    assert (mov.part, mov.kind, env.part, env.kind) == (MOVING, "face", 0, "face")
    assert np.allclose(scene.polytope(MOVING).normals[mov.index], [0, -1, 0])
    assert np.allclose(scene.polytope(0).normals[env.index], [0, 1, 0])
    assert {c.features for c in fake.contacts(q)} == {(mov, Feature(0, "face", 0))}


def test_the_fake_gives_exact_depths_under_rotation():
    cube = Scene.from_task(load_task(ROOT / "tasks" / "block_corner_2d.yaml")).polytope(MOVING)  # [0, 0.04]^2 x z
    fake = HalfSpaceOracle(("x", "y", "rz"), cube, np.array([[0.0, 1.0, 0.0]]), np.array([0.0]))
    a = 0.3
    # turned by -a about its corner at the origin, its corner (0.04, 0) dips by 0.04 sin(a)
    q = np.array([0.0, 0.005, -a])
    depth = 0.04 * np.sin(a) - 0.005
    assert np.isclose(fake.penetration_many(q[None])[0, 0], depth, atol=1e-15)
    (c,) = {(c.features, round(c.depth, 12)) for c in fake.contacts(q)}
    assert c[0][0].kind == "edge" and np.isclose(c[1], depth)  # the cube's edge along z, two vertices deep


def test_a_basic_contact_normal_is_the_gradient_of_its_constraint_under_rotation():
    """``n(q) = J^T n_W`` (scaled) points along ``grad g`` for vertex-face and face-vertex contacts."""
    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    scene = Scene.from_task(task)
    mov, env = scene.polytope(MOVING), scene.polytope(0)
    dofs, scales = ("x", "y", "rz"), np.array([1.0, 1.0, 0.03])
    vertex_face = BasicContact.from_features(dofs, scales, mov, env, (Feature(MOVING, "vertex", 1),
                                                                      env.support(np.array([0, 1.0, 0]), 0)),
                                             np.zeros(3))
    face_vertex = BasicContact.from_features(dofs, scales, mov, env, (mov.support(np.array([0, -1.0, 0]), MOVING),
                                                                      Feature(0, "vertex", 3)), np.zeros(3))
    rng = np.random.default_rng(5)
    for contact in (vertex_face, face_vertex):
        for _ in range(10):
            q = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-1, 1)])
            eps = 1e-7
            grad = np.array([(contact.g(q + eps * e) - contact.g(q - eps * e)) / (2 * eps) for e in np.eye(3)])
            grad = grad / scales
            assert np.allclose(contact.normal_at(q), grad / np.linalg.norm(grad), atol=1e-6)
