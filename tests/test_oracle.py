"""The contact oracle: the FCL scene and the analytic half-space fake answer alike."""

from __future__ import annotations

import numpy as np

from conftest import ROOT
from pfplan.fcl_scene import Scene
from pfplan.features import MOVING, BasicContact, Feature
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
    """``n(q) = J^T n_W`` (scaled) points along ``grad g`` for vertex-face, face-vertex and edge-edge."""
    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    scene = Scene.from_task(task)
    mov, env = scene.polytope(MOVING), scene.polytope(0)
    dofs, scales = ("x", "y", "rz"), np.array([1.0, 1.0, 0.03])
    vertex_face = BasicContact.from_features(dofs, scales, mov, env, (Feature(MOVING, "vertex", 1),
                                                                      env.support(np.array([0, 1.0, 0]), 0)),
                                             np.zeros(3))
    face_vertex = BasicContact.from_features(dofs, scales, mov, env, (mov.support(np.array([0, -1.0, 0]), MOVING),
                                                                      Feature(0, "vertex", 3)), np.zeros(3))
    dofs6, scales6 = ("x", "y", "z", "rx", "ry", "rz"), np.array([1, 1, 1, 0.03, 0.03, 0.03])
    q0 = np.array([0.0, 0.0, 0.0, 0.2, -0.3, 0.4])  # turned, so that edges cross
    e_mov = mov.support(np.array([1.0, 1.0, 0.0]), MOVING)
    e_env = env.support(np.array([0.0, 1.0, 1.0]), 0)
    edge_edge = BasicContact.from_features(dofs6, scales6, mov, env, (e_mov, e_env), q0)
    assert edge_edge.kind == "edge-edge"
    rng = np.random.default_rng(5)
    for contact, moves, turns in ((vertex_face, 2, 1), (face_vertex, 2, 1), (edge_edge, 3, 3)):
        n = moves + turns
        for _ in range(10):
            q = np.r_[rng.uniform(-0.05, 0.05, moves), rng.uniform(-1, 1, turns)]
            eps = 1e-7
            grad = np.array([(contact.g(q + eps * e) - contact.g(q - eps * e)) / (2 * eps) for e in np.eye(n)])
            grad = grad / contact.scales
            assert np.allclose(contact.normal_at(q), grad / np.linalg.norm(grad), atol=1e-6)


def test_a_rotating_block_on_a_floor_has_one_curved_surface_per_touching_edge():
    """Dofs x, y, rz against the analytic fake: C-surfaces keyed by feature pair, not normal.

    Turned one way the block stands on one bottom edge, turned the other way on the other;
    each edge on the floor is one C-surface whose generalized normal varies along it."""
    from pfplan.contact_sampling import build_contact_space
    from pfplan.spec import task_from_dict

    task = task_from_dict({
        "name": "block-on-floor-rz", "dofs": ["x", "y", "rz"],
        "moving": {"name": "block", "shape": "box", "size": [0.04, 0.04, 0.04], "position": [0.02, 0.02, 0.0]},
        "environment": [{"name": "floor", "shape": "box", "size": [0.3, 0.05, 0.1], "position": [0.1, -0.025, 0.0]}],
        "workspace": {"x": [0.0, 0.02], "y": [0.0, 0.006], "rz": [-0.1, 0.1]},
        "start": {"configuration": [0.01, 0.005, 0.0]}, "goal": {"contacts": ["floor"]},
        "uncertainty": {"position": [0.002, 0.002, 0.02], "force_magnitude": 0.5, "force_angle": 0.17},
        "planning": {"resolution": 1.0, "surface_step": 1.0},
    })
    cube = Scene.from_task(task).polytope(MOVING)
    fake = HalfSpaceOracle(task.dofs, cube, np.array([[0.0, 1.0, 0.0]]), np.zeros(1))
    cs = build_contact_space(task, oracle=fake)
    assert len(cs.surfaces) == 2
    edges = {tuple(np.round(cube.vertices[list(cube.edges[s.contact.moving.index])][0, :2], 6)) for s in cs.surfaces}
    assert edges == {(0.0, 0.0), (0.04, 0.0)} and all(s.contact.env == Feature(0, "face", 0) for s in cs.surfaces)
    L = cs.scales[2]  # the block's bounding radius about its frame's origin
    for s in cs.surfaces:
        assert np.all(np.abs([s.contact.g(q) for q in s.points]) < 1e-3 * float(np.max(cs.step)))
        h = cs.index(s.letter)
        p_M = cube.vertices[cube.edges[s.contact.moving.index][0]]
        for q in s.points[::5]:
            # J^T n_W with n_W = +y: (0, 1, lever arm along x), the rz entry scaled by 1/L
            lever_x = np.cos(q[2]) * p_M[0] - np.sin(q[2]) * p_M[1]
            expected = np.array([0.0, 1.0, lever_x / L])
            assert np.allclose(cs.normals_near(h, q)[0], expected / np.linalg.norm(expected), atol=1e-9)
