"""The executor's goal claim: a goal state is success only while the part rests on its contacts.

slot-015 of the seed-1 family (an 11.9 mm peg, 0.22 mm clearance, 30-degree chamfers, U = 0.59
mm) ended 11 of 60 damping trials in ``goal not confirmed``: sliding down the left wall past the
chamfer's edge, the compliant contact turned the reaction 8-17 degrees up from the wall's normal,
into the cone of the bottom-left corner ``cg``, while the measured pose (the offset down by up to
U) lay within U of the bottom, so ``cgCG`` (a goal state) was named 0.5 mm above the bottom. The
recordings in ``tests/data/readings`` are the executor's inputs in two such trials
(``tests/data/record_readings.py``).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pfplan.goal_claim as goal_claim
from pfplan.executor import Executor
from pfplan.goal_claim import SETTLED_SPEED
from pfplan.families import family
from pfplan.outcomes import Outcome
from pfplan.pipeline import analyse, solve
from pfplan.run_operators import Operators
from pfplan.spec import task_from_dict

READINGS = Path(__file__).resolve().parent / "data" / "readings"
RECORDINGS = ["slot015_damping_3.json", "slot015_stiffness_10.json"]
#: the bottom's C-surface in slot-015: the peg's bottom at the slot's floor (m)
BOTTOM_Y = -0.0041333


@pytest.fixture(scope="module")
def slot015():
    doc = next(d for d in family(1, 26, 6) if d["name"] == "slot-015")
    an = analyse(task_from_dict(doc))
    return an, Operators.from_solution(an, solve(an))


def replay(an, ops, recording: dict):
    """Feed a recording's readings to a fresh executor; (index of the success, its true pose, the
    executor) or (None, None, executor) when no reading ends the run."""
    ex = Executor(an, ops.copy(), recording["mode"])
    offset = np.asarray(recording["offset"])
    n = an.task.n
    for k, row in enumerate(recording["readings"]):
        t, q, f = row[0], np.asarray(row[1:1 + n]), np.asarray(row[1 + n:])
        d = ex.decide(t, q, f)
        if d.outcome is not None:
            return k, q - offset, ex
    return None, None, ex


@pytest.mark.parametrize("name", RECORDINGS)
def test_a_reading_turned_into_the_corner_is_not_the_goal_while_sliding(slot015, name):
    an, ops = slot015
    rec = json.loads((READINGS / name).read_text())
    k, q_true, ex = replay(an, ops, rec)
    assert ex.outcome == Outcome.SUCCESS
    assert k == len(rec["readings"]) - 1  # the run it was recorded from ended here too
    # claimed with the peg on the bottom (its compliant contact sunk by at most 0.1 mm), not above it
    assert abs(q_true[1] - BOTTOM_Y) < 1e-4
    assert ex.state in an.space.goal_states()


@pytest.mark.parametrize("name", RECORDINGS)
def test_without_the_rest_check_the_recording_names_a_false_goal(slot015, name, monkeypatch):
    """The recordings still hold the false goal: with any approach speed allowed (the executor
    before this check) the run ends half a millimetre above the bottom, where the simulator's
    contacts touch the left wall only."""
    an, ops = slot015
    rec = json.loads((READINGS / name).read_text())
    monkeypatch.setattr(goal_claim, "SETTLED_SPEED", float("inf"))
    k, q_true, ex = replay(an, ops, rec)
    assert ex.outcome == Outcome.SUCCESS and k < len(rec["readings"]) - 1
    assert q_true[1] - BOTTOM_Y > 3e-4


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(dx=st.floats(-3e-5, 3e-5), dy=st.floats(-3e-5, 3e-5), dt=st.floats(1e-3, 2e-2),
       angle=st.floats(15.0, 75.0))
def test_a_firm_goal_reading_is_success_exactly_when_no_contact_is_approached(slot015, dx, dy, dt, angle):
    """Two decisions in ``cgCG`` (the bottom-left corner: normals +x and +y) with a firm reading:
    success exactly when the pose moved into neither wall faster than SETTLED_SPEED * speed."""
    an, ops = slot015
    f = 3.0 * np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
    q0 = np.array([-0.58e-3, -3.9e-3])
    q1 = q0 + [dx, dy]
    assert an.space.classify(q0, f).name == "cgCG"
    assume(an.space.classify(q1, f).name == "cgCG")
    ex = Executor(an, ops.copy(), "damping")
    assert ex.decide(0.5, q0, f).outcome is None  # no pose before: no motion known yet
    approach = -min(dx, dy) / dt  # speed into the nearer-approached wall (m/s)
    limit = SETTLED_SPEED * an.task.control.speed
    assume(abs(approach - limit) > 1e-6 * limit)
    d = ex.decide(0.5 + dt, q1, f)
    assert (d.outcome == Outcome.SUCCESS) == (approach <= limit)


def test_slot015_trials_that_named_a_false_goal_reach_the_bottom_in_drake(slot015):
    """Damping trial 3 and stiffness trial 10 (seed 1) ended in ``goal not confirmed`` before the
    rest check; they now succeed, the simulator's contacts touching the bottom."""
    from models.runner import run_one
    from pfplan.trials import draw_trial

    an, ops = slot015
    for mode, trial in (("damping", 3), ("stiffness", 10)):
        rec, _ = run_one(an, ops, mode, draw_trial(an.task, 1, trial))
        assert rec["success"], (mode, trial, rec["reason"])
        assert "bottom" in rec["contacts"]
