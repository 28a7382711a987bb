"""The six-dof square-peg family (pfplan/six_dof_families.py): documents that parse, walls that leave the
drawn hole, starts clear of every part. Planning and trials of members are ``bench/six_dof_families.py``
(minutes a member), not tests."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from pfplan.fcl_scene import Scene, check_start
from pfplan.six_dof_families import WALLS, family, square_peg_document, square_peg_task
from pfplan.spec import task_from_dict

TOL = 2e-7  # the documents' rounding (0.1 um) and a little


def _walls(doc):
    return {p["name"]: np.array(p["vertices"]) for p in doc["environment"] if p["shape"] == "convex"}


def _half_width(doc):
    """Half the hole's width as the walls leave it: each piece's nearest vertex along its axis."""
    walls = _walls(doc)
    return [float(np.min(sign * walls[name][:, axis])) for name, axis, sign in WALLS]


def _depth(doc):
    return -min(v[2] for verts in _walls(doc).values() for v in verts)


def _check_walls(doc, half_width):
    walls = _walls(doc)
    assert sorted(walls) == sorted(n for n, _, _ in WALLS)
    for name, axis, sign in WALLS:
        v = walls[name]
        # convex as drawn: every vertex a vertex of the hull (none inside, none on a face between others)
        assert len(ConvexHull(v).vertices) == len(v), name
        # mitred along the diagonals: within |across| <= along, so the four pieces do not overlap
        along, across = sign * v[:, axis], v[:, 1 - axis]
        assert np.all(np.abs(across) <= along + TOL), name
    assert _half_width(doc) == pytest.approx([half_width] * 4, abs=TOL)


@settings(max_examples=12, deadline=None)
@given(side=st.floats(0.008, 0.016), clearance=st.floats(1e-4, 5e-4), depth=st.floats(0.006, 0.012),
       chamfer=st.one_of(st.just(0.0), st.floats(0.0005, 0.0015)))
def test_the_walls_are_convex_and_leave_the_hole_the_drawn_width(side, clearance, depth, chamfer):
    doc = square_peg_document(side=side, length=0.02, clearance=clearance, depth=depth, chamfer=chamfer,
                              u_position=min(3 * clearance, 0.001), u_rotation=0.015, friction=0.3,
                              start_height=0.002)
    task_from_dict(doc)
    _check_walls(doc, (side + clearance) / 2)
    scene = Scene.from_task(task_from_dict(doc))
    # the peg upright on the floor, centred, touches no wall; moved sideways by more than half the
    # clearance it is inside the wall it moved into (so the hole is no wider than drawn either)
    inside = np.array([0.0, 0.0, -depth + 1e-4, 0.0, 0.0, 0.0])
    assert np.all(scene.penetration_many(inside[None])[0][:4] <= 1e-9)
    names = [p.name for p in task_from_dict(doc).environment]
    for name, axis, sign in WALLS:
        q = inside.copy()
        q[axis] = sign * (clearance / 2 + 5e-5)
        depths = scene.penetration_many(q[None])[0]
        assert depths[names.index(name)] > 0, name


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), index=st.integers(0, 50))
def test_every_member_parses_within_its_ranges_and_starts_clear_of_every_part(seed, index):
    doc = square_peg_task(np.random.default_rng([seed, 2, index]), index)
    task = task_from_dict(doc)
    assert task.n == 6 and task.goal.contacts == ("floor",)
    side = task.moving.size[0]
    half_width = _half_width(doc)[0]
    clearance = 2 * half_width - side
    assert 1e-4 - TOL <= clearance <= 5e-4 + TOL
    assert 0.008 <= side <= 0.016 and 0.015 <= task.moving.size[2] <= 0.030
    depth = _depth(doc)
    assert 0.006 - TOL <= depth <= 0.012 + TOL
    _check_walls(doc, half_width)
    # U is three clearances, at most 1 mm; the goal region at least 2/3 of the depth in
    u = task.uncertainty.position
    assert u[0] == pytest.approx(min(3 * clearance, 0.001), abs=1e-6)
    assert np.radians(0.5) - 1e-7 <= u[3] <= np.radians(1.0) + 1e-7
    z_hi = dict(zip(task.dofs, task.goal.region))["z"][1]
    assert z_hi <= -2 * depth / 3 + TOL
    # the start box (the start +- its spread, every corner) is clear of every part, above the mouth
    scene = Scene.from_task(task)
    check_start(task, scene)
    q0, spread = np.array(task.start.configuration), np.array(task.start.spread)
    corners = np.array([q0 + spread * np.array(s) for s in itertools.product((-1, 1), repeat=6)])
    assert np.all(scene.penetration_many(corners) == 0)
    assert 0.001 - TOL <= q0[2] <= 0.003 + TOL


def test_members_come_from_their_own_streams():
    assert family(1, 3)[:2] == family(1, 2)
    assert family(1, 2) == family(1, 2)
    assert family(1, 2)[1] != family(2, 2)[1]
    assert family(1, 1)[0] == square_peg_task(np.random.default_rng([1, 2, 0]), 0)


@pytest.mark.slow
def test_the_twisted_peg_member_plans_soundly():
    """square-peg-003 of the seed-1 family (a 13.4 mm peg, 0.115 mm a side, U 0.68 mm and 0.86°): its peg can
    twist in the hole onto opposite walls at diagonal corners. The merged two-wall hypothesis holds the
    contacts of both twist senses; their friction cones together stick every push, so the planner found
    every direction jamming there and refused the task. The operators now take only the contacts the SP's
    own cells hold (:meth:`pfplan.on_demand.six_dof_space.SixDofPartition.contacts_held`): it plans, soundly,
    and the twisted states' operators exist."""
    from pfplan.pipeline import analyse, solve
    from pfplan.solution import soundness

    doc = family(1, 4)[3]
    assert doc["name"] == "square-peg-003"
    an = analyse(task_from_dict(doc))
    part, cs = an.partition, an.cs
    cut = [(sp, h) for sp in range(len(part.sps)) for h in part.sps[sp].hypotheses
           if part.contacts_held(sp, h) is not None]
    assert cut  # some SP holds only some of a hypothesis's contacts
    for sp, h in cut:
        rows = part.contacts_held(sp, h)
        assert rows == sorted(set(rows)) and 0 < len(rows) < len(cs.hypotheses[h].contacts)
    sol = solve(an)
    assert soundness(an.space, sol) == []
    assert an.space.goal_states() & set(sol.states)
