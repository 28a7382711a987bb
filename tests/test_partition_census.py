"""pfplan/partition_census.py: feature-pair names, closures of hypotheses, the merged CGraph."""

from __future__ import annotations

from pathlib import Path

import pytest

from pfplan.partition_census import closures, feature_name, quotient, same_graph

FIXTURE = Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"


@pytest.fixture(scope="module")
def turning_block():
    from pfplan.contact_sampling import build_contact_space
    from pfplan.fcl_scene import Scene
    from pfplan.spec import load_task

    task = load_task(FIXTURE)
    return build_contact_space(task, 0.5, Scene.from_task(task))


def test_a_flush_face_is_the_formation_of_its_corners(turning_block):
    """The block's bottom face flat on the floor holds only where both its corners touch the floor (turn 0,
    y = 0): its closure is the face and both corners; a corner's own surface (its set turned) holds no other
    contact throughout, although the flush face's constraint, written at one of its vertices, is 0 wherever
    that corner touches (the face's other vertex decides)."""
    cs = turning_block
    names = [feature_name(s) for s in cs.surfaces]
    closure = {h.name: {names[i] for i in c} for h, c in zip(cs.hypotheses, closures(cs))}
    single = {names[h.surfaces[0]]: h.name for h in cs.hypotheses if len(h.surfaces) == 1}
    floor = {"floor:face1-face4", "floor:edge0-face4", "floor:edge8-face4"}
    wall = {"wall:face3-face2", "wall:edge0-face2", "wall:edge5-face2"}
    assert closure[single["floor:face1-face4"]] == floor
    assert closure[single["wall:face3-face2"]] == wall
    for corner in sorted((floor | wall) - {"floor:face1-face4", "wall:face3-face2"}):
        assert closure[single[corner]] == {corner}


def _summary(states: dict, edges: list) -> dict:
    return {"states": states, "edges": edges}


def test_the_states_of_one_sp_and_force_label_are_one_node():
    def st(sp, force, goal=False):
        return {"sp": sp, "label": "LM"[sp % 2], "force": force, "goal": goal}

    split = _summary({"n": st(0, "null"), "f1": st(0, "a", True), "f2": st(0, "a"), "g": st(1, "b")},
                     [["n", "f1"], ["n", "f2"], ["f1", "f2"], ["f2", "g"]])
    g = quotient(split)
    assert sorted(g.nodes) == [(0, "a"), (0, "null"), (1, "b")]
    assert g.number_of_edges() == 2  # n-f (twice) is one edge; f1-f2 is none
    assert g.has_edge((0, "a"), (1, "b"))
    assert g.nodes[(0, "a")]["goal"] is False  # a goal only when all its states are
    whole = _summary({"n": st(4, "null"), "f": st(4, "a"), "g": st(7, "b")}, [["n", "f"], ["f", "g"]])
    assert same_graph(g, quotient(whole))  # the SP indices do not matter, the labels do
    other = _summary({"n": st(4, "null"), "f": st(4, "a"), "g": st(7, "c")}, [["n", "f"], ["f", "g"]])
    assert not same_graph(g, quotient(other))
    fewer = _summary({"n": st(4, "null"), "f": st(4, "a"), "g": st(7, "b")}, [["n", "f"]])
    moved = _summary({"n": st(4, "null"), "f": st(4, "a"), "g": st(8, "b")}, [["n", "f"], ["f", "g"]])
    assert not same_graph(g, quotient(moved))  # the same force label in an SP of another label
    assert not same_graph(g, quotient(fewer))
