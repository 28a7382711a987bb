"""PF-states: the paper's example exactly, the reference partition, observations, refinement."""

from __future__ import annotations

import json

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import REFERENCE, ROOT, analysis

PAPER_STATES = {"OO", "aO", "aA", "bO", "bB", "abO", "abA", "abB", "abAB"}
PAPER_EDGES = {("OO", "aO"), ("OO", "bO"), ("aO", "aA"), ("aO", "abO"), ("bO", "bB"), ("bO", "abO"),
               ("abO", "abA"), ("abO", "abB"), ("abO", "abAB"), ("aA", "abA"), ("bB", "abB"), ("abA", "abAB"),
               ("abB", "abAB")}


def _edges(g):
    return {tuple(sorted(e)) for e in g.edges()}


def test_block_corner_has_the_papers_nine_states_and_thirteen_edges(corner):
    assert set(corner.partition.names) == PAPER_STATES
    assert _edges(corner.cgraph) == {tuple(sorted(e)) for e in PAPER_EDGES}


def test_block_corner_surfaces_follow_the_task_file_order(corner):
    a, b = corner.cs.surfaces
    assert (a.letter, a.part_name) == ("a", "floor") and (b.letter, b.part_name) == ("b", "wall")
    assert np.allclose(a.normal, [0, 1], atol=1e-6) and np.allclose(b.normal, [1, 0], atol=1e-6)
    ab = corner.cs.hypotheses[corner.cs.index("ab")]
    assert not ab.convex  # the corner is concave: the block can sit in it
    assert np.allclose(ab.points[0], [0, 0], atol=1e-6)


def _signature(graph_states, edges):
    g = nx.Graph()
    for name, attrs in graph_states.items():
        g.add_node(name, **attrs)
    g.add_edges_from(edges)
    return g


def test_ramp_step_partition_matches_the_independent_reference():
    ref = json.loads((REFERENCE / "ramp_step_2d.expected.json").read_text())
    an = analysis(str(REFERENCE / "ramp_step_2d.yaml"))
    part = an.partition

    def attrs(null, hyps):
        return {"null": null, "k": len(hyps), "free": "free" in hyps}

    mine = _signature({s.name: attrs(s.null_force, part.hypothesis_names(s)) for s in part.states},
                      an.cgraph.edges())
    theirs = _signature({s["name"]: attrs(s["null_force"], s["hypotheses"]) for s in ref["states"]}, ref["cgraph"])
    assert len(mine) == len(theirs) == 15
    assert mine.number_of_edges() == theirs.number_of_edges() == 25
    match = lambda a, b: a == b  # noqa: E731
    assert nx.is_isomorphic(mine, theirs, node_match=match)
    kinds = {h.name: h.convex for h in an.cs.hypotheses if len(h.surfaces) > 1}
    assert sorted(kinds.values()) == [False, True]  # one concave and one convex vertex


def _independent_state(part, q_hat, f_hat):
    """Which states hold an observation, decided state by state (not via classify)."""
    label = int(part.cs.labels(q_hat[None])[0])
    if label == 0:
        return []
    sp = part.sp_of(q_hat, label)
    mag = np.linalg.norm(f_hat)
    holders = []
    for s in part.states:
        if s.sp != sp:
            continue
        if s.null_force and mag <= part.task.uncertainty.force_magnitude:
            holders.append(s)
        elif not s.null_force and mag > part.task.uncertainty.force_magnitude:
            d = f_hat / mag
            j = int(np.argmax(part.dirs.vectors @ d))
            if j in set(s.directions.tolist()):
                holders.append(s)
    return holders


@settings(max_examples=150, deadline=None, derandomize=True)
@given(task=st.sampled_from(["block_corner_2d.yaml", "peg_hole_2d.yaml"]), u=st.floats(0, 1), v=st.floats(0, 1),
       fx=st.floats(-3, 3), fy=st.floats(-3, 3))
def test_an_observation_lies_in_at_most_one_state_consistent_with_its_label(task, u, v, fx, fy):
    an = analysis(str(ROOT / "tasks" / task))
    part = an.partition
    ws = np.asarray(an.task.workspace)
    q_hat = ws[:, 0] + np.array([u, v]) * (ws[:, 1] - ws[:, 0])
    f_hat = np.array([fx, fy])
    s = part.classify(q_hat, f_hat, exact=True)
    fast = part.classify(q_hat, f_hat)
    assert (fast is None) == (s is None) and (fast is None or fast.index == s.index)
    holders = _independent_state(part, q_hat, f_hat)
    assert len(holders) <= 1
    assert (s is None) == (not holders)
    if s is None:
        return
    assert s.index == holders[0].index
    label_hyps = set(part.cs.hypotheses_of(int(part.cs.labels(q_hat[None])[0])))
    if s.null_force:
        assert set(s.hypotheses) == label_hyps
    else:
        # the force label: every hypothesis of the label whose cone is within U_phi of f
        d = f_hat / np.linalg.norm(f_hat)
        j = int(np.argmax(part.dirs.vectors @ d))
        expected = {h for h in label_hyps if h != 0 and part.angles[h, j] <= an.task.uncertainty.force_angle}
        assert set(s.hypotheses) == expected


def test_boxes_of_the_label_meet_the_sampled_c_surfaces(shipped):
    """Each hypothesis of a cell's label has a sample inside the cell's uncertainty box."""
    part = shipped.partition
    cs = shipped.cs
    rng = np.random.default_rng(3)
    centres = part.centres()
    for k in rng.choice(len(centres), size=300, replace=False):
        q = centres[k]
        label = int(part.label_grid.ravel()[k])
        for h in cs.hypotheses_of(label):
            if h == 0:
                continue
            inside = np.all(np.abs(cs.hypotheses[h].points - q) <= cs.U * (1 + 1e-9), axis=1)
            assert inside.any()
        for h in set(range(1, len(cs.hypotheses))) - set(cs.hypotheses_of(label)):
            inside = np.all(np.abs(cs.hypotheses[h].points - q) <= cs.U * (1 - 1e-9), axis=1)
            assert not inside.any()


def test_the_partition_does_not_change_when_the_resolution_is_refined():
    for name in ("block_corner_2d.yaml", "peg_hole_2d.yaml"):
        coarse = analysis(str(ROOT / "tasks" / name))
        fine = analysis(str(ROOT / "tasks" / name), 0.125)
        assert sorted(coarse.partition.names) == sorted(fine.partition.names)
        assert _edges(coarse.cgraph) == _edges(fine.cgraph)


def test_goal_states_touch_every_goal_part(shipped):
    """A contact goal: a state is a goal exactly when each of its hypotheses touches every goal part. A region goal
    (mesh_peg_hole: the peg's tip depth, no contacts), which the contact rule would call every state: each goal
    state's SP lies in the region widened by what a measured cell can be off (U, half a cell, the sampling step),
    and some state is not a goal."""
    cs, part, task = shipped.cs, shipped.partition, shipped.task
    goals = [s for s in part.states if s.goal]
    assert goals
    if task.goal.region is None:
        goal = set(task.goal.contacts)
        for s in part.states:
            assert s.goal == all(goal <= cs.hypotheses[h].parts for h in s.hypotheses)
        return
    region = np.asarray(task.goal.region, dtype=float)
    widen = cs.U + 0.5 * part.cell + cs.step
    for s in goals:
        q = part.sp_cells(s.sp)
        assert np.all(q >= region[:, 0] - widen) and np.all(q <= region[:, 1] + widen), s.name
    assert len(goals) < len(part.states)


def test_classify_names_a_wrong_shape(corner):
    import pytest

    with pytest.raises(ValueError, match=r"measured force: expected shape \(2,\), got \(3,\)"):
        corner.partition.classify(np.array([0.1, 0.03]), np.zeros(3))


def test_the_partition_does_not_change_with_a_finer_c_obstacle_sampling():
    import dataclasses

    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / "peg_hole_2d.yaml")
    fine = analyse(dataclasses.replace(task, planning=dataclasses.replace(task.planning, surface_step=0.25)))
    coarse = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    assert fine.cs.fcl_queries > 2 * coarse.cs.fcl_queries  # it did sample more finely
    assert sorted(fine.partition.names) == sorted(coarse.partition.names)
    assert _edges(fine.cgraph) == _edges(coarse.cgraph)
