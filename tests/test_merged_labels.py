"""Merged six-dof hypotheses (pfplan/on_demand/merged_labels.py): what merging joins, and names past 26.

On tasks/cube_corner_6dof.yaml: the face-face contact the slices name at zero turn (the cube flush on the
floor) is, at the ``vertices`` level, exactly the set of vertex-face contacts its corners make at nearby
turns; merging a label grid joins two feature-pair hypotheses only when their merged names are equal and
never joins contacts with different parts at any level; the surface names round-trip through a state
name for any number of surfaces.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.fcl_scene import Scene
from pfplan.features import MOVING
from pfplan.kinematics import rot_rpy
from pfplan.on_demand.merged_labels import (LEVELS, merge, merged_contacts, split_names, surface_name,
                                            vertex_contacts)
from pfplan.on_demand.minkowski import obstacle_facets
from pfplan.on_demand.rotation_explore import LabelGrid
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
CUBE = ROOT / "tasks" / "cube_corner_6dof.yaml"
FLOOR = 0  # part index of the floor in the cube task


@pytest.fixture(scope="module")
def cube():
    task = load_task(CUBE)
    scene = Scene.from_task(task)
    env = [scene.polytopes[p] for p in range(len(task.environment))]
    return task, scene.polytopes[MOVING], env


def _floor_key(facets):
    """The floor's C-obstacle facet whose normal is +y (the cube's underside on the floor's top)."""
    up = [f for f in facets if f.normal[1] > 1 - 1e-9]
    assert len(up) == 1
    return up[0].key


def test_a_flush_face_is_the_formation_of_its_corners_contacts(cube):
    task, moving, env = cube
    flush = _floor_key(obstacle_facets(env[FLOOR], moving, FLOOR, np.eye(3)))
    assert flush[1].kind == "face" and flush[2].kind == "face"  # at zero turn a face on a face
    corners = set()
    for rot in [(a, 0.0, c) for a in (-0.02, 0.02) for c in (-0.02, 0.02)]:
        key = _floor_key(obstacle_facets(env[FLOOR], moving, FLOOR, rot_rpy(*rot)))
        assert key[1].kind == "vertex"  # turned, one corner is deepest
        corners.add(key)
    assert len(corners) == 4  # the four tilts bring down the four corners of that face
    assert vertex_contacts(flush, moving, env) == frozenset(corners)
    assert merged_contacts((flush,), "vertices", moving, env) == frozenset(corners)
    # a vertex contact is its own vertex contact
    for key in corners:
        assert vertex_contacts(key, moving, env) == frozenset({key})


def _grid_of(keys, seed, cells=200):
    """A random label grid over feature-pair hypotheses ``keys`` (labels: random subsets)."""
    rng = np.random.default_rng(seed)
    labels = [None] + [frozenset(np.flatnonzero(rng.random(len(keys)) < 0.3).tolist()) for _ in range(12)]
    ids = rng.integers(-1, len(labels), size=(cells,))
    return LabelGrid(ids=ids, labels=labels)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(LEVELS))
def test_merging_joins_only_hypotheses_of_one_merged_name(seed, level):
    task, _, _ = load_task(CUBE), None, None
    scene = Scene.from_task(task)
    moving, env = scene.polytopes[MOVING], [scene.polytopes[p] for p in range(len(task.environment))]
    keys = []
    rng = np.random.default_rng(seed)
    for _ in range(6):  # contacts of the cube on the three walls at random small turns, and their pairs
        rot = rng.uniform(-0.05, 0.05, 3)
        facets = [f for p in range(3) for f in obstacle_facets(env[p], moving, p, rot_rpy(*rot))]
        a, b = rng.choice(len(facets), 2, replace=False)
        keys += [(facets[a].key,), tuple(sorted((facets[a].key, facets[b].key)))]
    keys = list(dict.fromkeys(keys))
    grid = _grid_of(keys, seed)
    m = merge(grid, keys, level, moving, env)
    for h, k in enumerate(keys):
        for h2, k2 in enumerate(keys):
            same = m.of_pair[h] == m.of_pair[h2]
            assert same == (merged_contacts(k, level, moving, env) == merged_contacts(k2, level, moving, env))
            if same:  # at no level are contacts of different parts one
                assert {c[0] for c in k} == {c[0] for c in k2}
    # every cell's merged label is the image of its feature-pair label; unlabelled and empty cells stay so
    for i, lab in enumerate(grid.ids):
        if lab <= 0:
            assert m.grid.ids[i] == lab
        else:
            assert m.grid.labels[m.grid.ids[i]] == frozenset(int(m.of_pair[h]) for h in grid.labels[lab])


def test_an_unknown_level_is_refused(cube):
    _, moving, env = cube
    with pytest.raises(ValueError, match="merge level: 'surfaces'; one of pairs, vertices, features, parts"):
        merged_contacts((), "surfaces", moving, env)


@given(st.lists(st.integers(0, 400), min_size=1, max_size=12))
def test_surface_names_are_unique_and_split_back(indices):
    names = [surface_name(i) for i in indices]
    assert split_names("".join(names)) == names
    assert split_names("".join(names).upper()) == [n.upper() for n in names]
    assert len({surface_name(i) for i in range(600)}) == 600


PEG = ROOT / "tasks" / "peg_hole_6dof.yaml"


def test_an_edge_edge_contact_of_edges_parallel_at_zero_turn_is_the_contacts_at_its_ends():
    """The peg's vertical edge along the east piece's vertical edge, met at a small tilt: at zero turn the two
    edges are parallel, no basic contact can be built of the pair (it crashed the six-dof plan of the peg), and
    it is written as the vertex-face and face-vertex contacts at the ends of its edges, each a basic contact at
    zero turn; the pair's own normal where it is met lies in the cone of their normals."""
    from pfplan.cones import project_cone
    from pfplan.features import BasicContact
    from pfplan.geometry import dof_scales
    from pfplan.on_demand.merged_labels import parallel_edges

    task = load_task(PEG)
    scene = Scene.from_task(task)
    moving, env = scene.polytopes[MOVING], [scene.polytopes[p] for p in range(len(task.environment))]
    R = rot_rpy(0.01, 0.01, 0.0)
    found = [f for f in obstacle_facets(env[0], moving, 0, R) if parallel_edges(f.key, moving, env)]
    assert found, "the tilt meets an edge-edge pair of edges parallel at zero turn"
    scales, q0 = dof_scales(task), np.zeros(6)
    for f in found:
        _, f_mov, f_env = f.key
        assert f_mov.kind == f_env.kind == "edge"
        with pytest.raises(ValueError, match="do not make a basic contact"):
            BasicContact.from_features(task.dofs, scales, moving, env[0], (f_mov, f_env), q0)
        ends = vertex_contacts(f.key, moving, env)
        assert ends and all({k[1].kind, k[2].kind} == {"vertex", "face"} for k in ends)
        assert {k[1].index for k in ends if k[1].kind == "vertex"} == set(moving.edges[f_mov.index])
        assert {k[2].index for k in ends if k[2].kind == "vertex"} == set(env[0].edges[f_env.index])
        normals_W = []
        for part, a, b in ends:
            c = BasicContact.from_features(task.dofs, scales, moving, env[part], (a, b), q0)  # no ValueError
            normals_W.append(c.axis_E if c.kind == "face-env" else -(R @ c.axis_M))
        # the pair's world normal at the tilt where it was met is a reaction the end contacts can give
        G = np.array(normals_W)
        assert np.linalg.norm(project_cone(f.normal, G) - f.normal) < 1e-6, (f.normal, G)
    # a pair that is not parallel is its own vertex contact
    crossing = [f for f in obstacle_facets(env[0], moving, 0, R)
                if f.key[1].kind == f.key[2].kind == "edge" and not parallel_edges(f.key, moving, env)]
    for f in crossing:
        assert vertex_contacts(f.key, moving, env) == frozenset({f.key})
