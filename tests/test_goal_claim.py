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


# --- six dofs, hybrid: the press's force loop must have settled on the goal parts (issue 9, branch claim9) ---

#: square-peg-003 of the six-dof family, hybrid trial 12 of seed 1, recorded on main 87f388a from the start: the
#: run claimed ``abcdeCDE_2`` at 0.53 s with the peg wedged on the south and west walls 1.1 mm above the floor
#: (true z -6.98 mm, the floor at -8.1), its reading (1.8, 1.7, 0.8) N, 0.8 N of F_d = 2 N along the floor's row
WEDGED = READINGS / "square_peg_003_hybrid_12.json"


def _stub_analysis(force: float = 2.0):
    from types import SimpleNamespace

    return SimpleNamespace(task=SimpleNamespace(n=6, control=SimpleNamespace(force=force)))


@pytest.mark.parametrize("reading, settled", [
    ((-2.0, -2.0, 2.0, 0, 0, 0), True),   # F_d along the east, north and floor rows: the floor carries the press
    ((-2.0, -2.0, 2.6, 0, 0, 0), True),   # more than F_d along the floor: pressed home
    ((-2.0, -2.0, 1.6, 0, 0, 0), True),   # 0.4 N short: within SETTLED_SPEED * F_d = 0.5 N
    ((-2.0, -2.0, 1.0, 0, 0, 0), False),  # the wedged pegs: 1 N short, the loop still drives it down at k_f * 1 N
    ((-1.0, -1.0, 1.0, 0, 0, 0), False),
    ((0.0, 0.0, 0.0, 0, 0, 0), False),
])
def test_a_hybrid_press_is_settled_once_its_loop_no_longer_drives_into_the_goal(monkeypatch, reading, settled):
    """:func:`pfplan.goal_claim.force_loop_settled` on a press (0, 0, -1) with force rows east (-x), north (-y) and
    floor (+z): the loop's approach along the floor's normal is ``k_f (F_d - f.z)``, allowed up to SETTLED_SPEED of
    its full pace ``k_f F_d``, whatever the walls' rows read."""
    rows = np.array([[-1.0, 0, 0, 0, 0, 0], [0, -1.0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]])
    monkeypatch.setattr(goal_claim, "part_normals", lambda an, state: rows)
    monkeypatch.setattr(goal_claim, "press_direction", lambda an, state: np.array([0, 0, -1.0, 0, 0, 0]))
    assert goal_claim.force_loop_settled(_stub_analysis(), "s", np.array(reading)) == settled


def test_a_hybrid_press_without_force_rows_or_press_is_settled(monkeypatch):
    monkeypatch.setattr(goal_claim, "part_normals", lambda an, state: np.zeros((0, 6)))
    monkeypatch.setattr(goal_claim, "press_direction", lambda an, state: np.array([0, 0, -1.0, 0, 0, 0]))
    assert goal_claim.force_loop_settled(_stub_analysis(), "s", np.zeros(6))
    monkeypatch.setattr(goal_claim, "press_direction", lambda an, state: None)
    assert goal_claim.force_loop_settled(_stub_analysis(), "s", np.zeros(6))


@pytest.fixture(scope="module")
def member003():
    from pfplan.six_dof_families import family

    an = analyse(task_from_dict(family(1, 8)[3]))
    return an, Operators.from_solution(an, solve(an))


def _replay_6dof(an, ops, doc):
    """Feed a six-dof recording's readings (t, q, f, true pose) to a fresh executor: (index of the outcome, the
    executor), or (None, executor) when no reading ends the run."""
    ex = Executor(an, ops.copy(), doc["mode"])
    for k, row in enumerate(doc["readings"]):
        if ex.decide(row[0], np.asarray(row[1:7]), np.asarray(row[7:13])).outcome is not None:
            return k, ex
    return None, ex


@pytest.mark.slow
def test_a_peg_wedged_above_the_floor_is_not_claimed_in_hybrid(member003, monkeypatch):
    """The wedged peg's readings end in no claim: the press's loop is 0.6-0.7 of F_d short along the floor at every
    reading in the goal state. With the loop's check off (main) the same readings end in the recorded false claim,
    at the last reading, the peg 1.1 mm above the floor."""
    an, ops = member003
    doc = json.loads(WEDGED.read_text())
    k, ex = _replay_6dof(an, ops, doc)
    assert k is None and ex.outcome is None
    assert ex.state in an.space.goal_states()  # the press goes on in the goal state the run claimed
    monkeypatch.setattr(goal_claim, "force_loop_settled", lambda an, state, f: True)
    import pfplan.executor as executor

    monkeypatch.setattr(executor, "force_loop_settled", lambda an, state, f: True)
    k, ex = _replay_6dof(an, ops, doc)
    assert ex.outcome == Outcome.SUCCESS and k >= len(doc["readings"]) - 2
    assert doc["readings"][k][15] > -0.0075  # true z: more than 0.6 mm above the floor (-8.1 mm)


# --- with a turn below six dofs: the goal's press in damping and stiffness (issue 8, branch press17) ---

def test_a_rotating_goal_is_claimed_only_under_a_press_onto_the_goal_parts(monkeypatch):
    """tests/data/rotation/block_corner_rz.yaml (x, y, rz): in damping and stiffness a goal state's command presses
    straight onto the goal parts (into the corner: both translations negative, no turn) and a firm reading of a
    resting part ends the run only once that press has acted for PRESS_TIME; hybrid keeps the last command (its
    run-time specs, pfplan/rotating_hybrid.py). Fails without the press: the run ended on the second reading, under
    the last operator's command (a peg wedged on a rim's corner read as a goal state: peg-ry-001 damping trial 3
    and peg-ry-002 stiffness trial 0 of the rotating family of seed 3)."""
    from conftest import analysis
    import pfplan.executor as executor
    from pfplan.goal_claim import PRESS_TIME, press_direction

    an = analysis(str(Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"))
    sol = solve(an)
    goal = next(s for s in an.partition.states if s.goal)
    press = press_direction(an, goal.name)
    assert press is not None and np.all(press[:2] < -0.3) and press[2] == 0.0
    monkeypatch.setattr(executor, "classify_reading", lambda an_, q, f: goal)
    q = np.zeros(3)
    f = -5.0 * an.task.uncertainty.force_magnitude * press  # a firm reading, the part at rest
    times = np.arange(0.0, 0.2, 0.01)
    for mode in ("damping", "stiffness", "hybrid"):
        ex = executor.Executor(an, Operators.from_solution(an, sol), mode)
        decisions = [ex.decide(float(t), q, f) for t in times]
        ended = [t for t, d in zip(times, decisions) if d.outcome is not None]
        assert ended and decisions[-1].outcome == Outcome.SUCCESS, mode
        if mode == "hybrid":
            assert ended[0] < PRESS_TIME and decisions[0].direction is None, mode
            continue
        assert ended[0] >= PRESS_TIME - 1e-9, mode
        first = decisions[0]
        assert first.outcome is None and np.allclose(first.direction, press), mode
        assert np.allclose(first.spec.direction, press), mode
