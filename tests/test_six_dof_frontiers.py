"""The six-dof CGraph's frontiers on shared cell faces (:func:`pfplan.on_demand.six_dof.frontiers_on_faces`): when one
shared face is a frontier and when two are needed, on the reduced cube of tests/conftest.py."""

from __future__ import annotations

import pytest


@pytest.fixture
def planned(reduced_cube_plan):
    return reduced_cube_plan


def test_six_dof_frontiers_keep_two_faces_where_the_start_meets_the_goal(planned):
    """The reduced cube's start meets its goal through SPs sharing two or more cell faces, so one shared face is
    no frontier there, as on the dense grids (pfplan/on_demand/six_dof.py, ``FRONTIER_FACES``)."""
    from pfplan.cgraph import MIN_FACES
    from pfplan.on_demand.six_dof import frontiers_on_faces, start_meets_goal

    an, _ = planned
    fr = frontiers_on_faces(an.partition)
    assert fr.min_faces == MIN_FACES == 2 and start_meets_goal(an.partition, fr)
    single = [pair for pair, k in fr.faces.items() if k == 1]
    assert single and not any(fr.adjacent(*pair) for pair in single)


def test_six_dof_frontiers_take_one_face_where_two_leave_the_start_apart_from_the_goal(planned, monkeypatch):
    """Where the SPs met by two shared faces leave no goal state in the start's component, one shared face makes a
    frontier (square-peg-005 of the six-dof family, seed 1: the mouth and the hole, one 2 U cell across, in two
    CGraph components, so refused). A chain start 0 -(2 faces)- 1 -(1 face)- 2 (goal): apart with two, joined with
    one; the reduced cube's frontiers with the criterion forced false count every shared face."""
    from types import SimpleNamespace

    import pfplan.on_demand.six_dof as six_dof
    from pfplan.cgraph import Frontiers

    chain = SimpleNamespace(states=[SimpleNamespace(sp=0, goal=False), SimpleNamespace(sp=1, goal=False),
                                    SimpleNamespace(sp=2, goal=True)])
    monkeypatch.setattr(six_dof, "start_sps", lambda part: [0])
    assert not six_dof.start_meets_goal(chain, Frontiers(faces={(0, 1): 2, (1, 2): 1}, normals={}))
    assert six_dof.start_meets_goal(chain, Frontiers(faces={(0, 1): 2, (1, 2): 1}, normals={}, min_faces=1))
    assert six_dof.start_meets_goal(chain, Frontiers(faces={(0, 1): 2, (1, 2): 2}, normals={}))
    monkeypatch.undo()
    monkeypatch.setattr(six_dof, "start_meets_goal", lambda part, fr: False)
    an, _ = planned
    fr = six_dof.frontiers_on_faces(an.partition)
    assert fr.min_faces == 1 and all(fr.adjacent(*pair) for pair in fr.faces)
