"""The SP frontiers of six-dof partitions (pfplan/on_demand/six_dof.py ``frontiers_on_faces``; DESIGN.md §5.1; issue 9).

Two SPs are contiguous where they share two cell faces (``pfplan.cgraph.MIN_FACES``), one where two leave the start
apart from the goal (``FRONTIER_FACES``), and one next to an SP of a single cell (``pfplan.cgraph.small_sps``, as on
the dense grids): a one-cell SP shares one face with each neighbour, so asked two it was an island (seed 2 of the
six-dof square-peg family: square-peg-006 refused from such a start state, 8 trials of 005 and 007 ``replan
failed`` in such states). The frontier tests moved here from tests/test_six_dof_plan.py.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from pfplan.pipeline import analyse, solve
from pfplan.solution import soundness


@pytest.fixture
def planned(reduced_cube_plan):
    return reduced_cube_plan


def test_six_dof_frontiers_keep_two_faces_where_the_start_meets_the_goal(planned):
    """The reduced cube's start meets its goal through SPs sharing two or more cell faces, so one shared face is
    no frontier there between SPs of two cells or more, as on the dense grids (``FRONTIER_FACES``)."""
    from pfplan.cgraph import MIN_FACES
    from pfplan.on_demand.six_dof import frontiers_on_faces, start_meets_goal

    an, _ = planned
    fr = frontiers_on_faces(an.partition)
    assert fr.min_faces == MIN_FACES == 2 and start_meets_goal(an.partition, fr)
    single = [pair for pair, k in fr.faces.items() if k == 1 and not set(pair) & set(fr.small)]
    assert single and not any(fr.adjacent(*pair) for pair in single)
    assert all(fr.adjacent(*pair) for pair in fr.faces if set(pair) & set(fr.small))


def test_six_dof_frontiers_take_one_face_where_two_leave_the_start_apart_from_the_goal(planned, monkeypatch):
    """Where the SPs met by two shared faces leave no goal state in the start's component, one shared face makes a
    frontier (square-peg-005 of the six-dof family, seed 1: the mouth and the hole, one 2 U cell across, in two
    CGraph components, so refused). A chain start 0 -(2 faces)- 1 -(1 face)- 2 (goal): apart with two, joined with
    one; the reduced cube's frontiers with the criterion forced false count every shared face."""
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


def test_a_one_cell_sp_meets_its_neighbours_by_one_face(monkeypatch):
    """An SP grid (3, 2, 1, 1, 1, 1): x = 0 is SP 0 (the start), x = 1 SP 1 (a goal), x = 2 the one-cell SPs 2 and 3.
    The start meets the goal by two faces, so two are asked; the one-cell SPs still meet SP 1 and each other by
    their one face (with two asked everywhere they were islands), and SPs 0 and 1 by their two."""
    import pfplan.on_demand.six_dof as six_dof

    grid = np.array([[0, 0], [1, 1], [2, 3]]).reshape(3, 2, 1, 1, 1, 1)
    part = SimpleNamespace(sp_grid=grid, states=[SimpleNamespace(sp=0, goal=False), SimpleNamespace(sp=1, goal=True),
                                                 SimpleNamespace(sp=2, goal=False), SimpleNamespace(sp=3, goal=False)])
    monkeypatch.setattr(six_dof, "start_sps", lambda p: [0])
    fr = six_dof.frontiers_on_faces(part)
    assert fr.faces == {(0, 1): 2, (1, 2): 1, (1, 3): 1, (2, 3): 1}
    assert fr.min_faces == 2 and fr.small == {2: 1, 3: 1}
    assert fr.adjacent(0, 1) and fr.adjacent(1, 2) and fr.adjacent(3, 1) and fr.adjacent(2, 3)
    assert not fr.adjacent(0, 2)


@pytest.mark.slow
def test_a_start_in_a_one_cell_sp_plans_soundly():
    """square-peg-006 of the six-dof family, seed 2 (a 12.85 mm peg into a 13.02 mm unchamfered hole 8.2 mm deep,
    U = 0.49 mm): its start region meets the one-cell SP of ``acdO_5``, refused when that SP was an island
    ("no plan from initial state acdO_5"). About a minute of planning."""
    from pfplan.cgraph import small_sps
    from pfplan.six_dof_families import family
    from pfplan.spec import task_from_dict

    task = task_from_dict(dict(family(2, 7)[6]))
    an = analyse(task)
    assert small_sps(an.partition.sp_grid)
    sol = solve(an)
    assert soundness(an.space, sol) == [] and set(sol.goals)
