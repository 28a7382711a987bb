"""Leaving the workspace (pfplan/operators.py): the 1-degree rule and its fallback, the axis gap.

Found on the generated rotating pegs (bench/rotating_families.py): with no shoulder, free space
touches the workspace on both sides in x and in the turn and at the top, so only a motion
straight down stays inside; the 3-dof golden-spiral sphere has no direction within 1 degree of
that axis, and every such task was refused ("no plan from initial state OO").
"""

from __future__ import annotations

import numpy as np
import pytest

import pfplan.operators as operators
from pfplan.directions import candidate_directions
from pfplan.pipeline import analyse, solve
from pfplan.solution import soundness
from pfplan.spec import task_from_dict

#: a box above a floor, free space touching both x faces, both rz faces and the top
BOX_OVER_FLOOR = {
    "name": "box-over-floor", "dofs": ["x", "y", "rz"],
    "moving": {"name": "box", "shape": "box", "size": [0.01, 0.01, 0.01], "position": [0, 0.005, 0]},
    "environment": [{"name": "floor", "shape": "box", "size": [0.1, 0.01, 0.02], "position": [0, -0.005, 0]}],
    "workspace": {"x": [-0.004, 0.004], "y": [-0.002, 0.008], "rz": [-0.05, 0.05]},
    "start": {"configuration": [0, 0.004, 0], "spread": [0.0005, 0.0005, 0.005]},
    "goal": {"contacts": ["floor"]},
    "uncertainty": {"position": [0.002, 0.002, 0.02], "force_magnitude": 0.5, "force_angle": 0.15},
    "friction": 0.2, "scale_length": 0.01, "planning": {"directions": 360},
}


def test_the_axis_gap_of_the_candidate_sets():
    assert operators.axis_gap_deg(candidate_directions(2, 720).vectors) < 0.01  # the ring: on the axes
    gap = operators.axis_gap_deg(candidate_directions(3, 360).vectors)
    assert operators.EXIT_TOLERANCE_DEG < gap < 3.0  # the sphere: none within 1 degree of some axis


@pytest.fixture(scope="module")
def box_over_floor():
    return analyse(task_from_dict(BOX_OVER_FLOOR))


def test_free_space_between_workspace_walls_can_still_move_down(box_over_floor):
    an = box_over_floor
    D = an.partition.dirs.vectors
    ok = ~an.space.bad("OO")
    assert ok.any()  # with the 1-degree rule alone every direction of OO left the workspace
    gap = np.sin(np.radians(operators.axis_gap_deg(D) + 1e-3))
    # what is kept stays inside every face free space touches: down, and along no other axis
    assert np.all(D[ok, 1] < -0.99) and np.all(np.abs(D[ok][:, [0, 2]]) <= gap)
    sol = solve(an)
    assert soundness(an.space, sol) == []
    assert sol.operators["OO"].central[1] < -0.99


def test_the_fallback_changes_only_states_the_one_degree_rule_left_no_direction(box_over_floor, monkeypatch):
    an = box_over_floor
    monkeypatch.setattr(operators, "axis_gap_deg", lambda D: 0.0)
    narrow = operators.build_transitions(an.partition, an.cgraph, an.frontiers)
    changed = [s.name for s in an.partition.states
               if not np.array_equal(narrow.exit[s.name], an.model.exit[s.name])]
    assert "OO" in changed
    for name in changed:
        assert narrow.bad(name).all()  # no direction at all under the 1-degree rule
        assert not (an.model.exit[name] & ~narrow.exit[name]).any()  # the fallback only narrows the exits


def test_a_refusal_names_the_goal_states_as_the_goal_states(box_over_floor, monkeypatch):
    """Without the fallback the task has no plan, and the message says which states are the goals
    (it once listed them bare after "states that cannot reach a goal state", as if they were those)."""
    import dataclasses

    from pfplan.errors import NoPlanError
    from pfplan.state_space import DenseStateSpace

    an = box_over_floor
    monkeypatch.setattr(operators, "axis_gap_deg", lambda D: 0.0)
    narrow = operators.build_transitions(an.partition, an.cgraph, an.frontiers)
    refused = dataclasses.replace(an, model=narrow,
                                  space=DenseStateSpace(an.partition, an.cgraph, an.frontiers, narrow))
    with pytest.raises(NoPlanError) as err:
        solve(refused)
    message = str(err.value)
    assert message.startswith("no plan from initial state OO")
    listed = message.split("(the goal states: ")[1].rstrip(")").split(" and ")[0].split(", ")
    goals = sorted(an.space.goal_states())
    assert goals and listed == goals[:8]
