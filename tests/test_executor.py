"""The executor, fed synthetic observations (no Drake): identification, operators, outcomes."""

from __future__ import annotations

import numpy as np

from pfplan.executor import Executor, Operators
from pfplan.pipeline import solve

UP, RIGHT = np.array([0.0, 4.0]), np.array([4.0, 0.0])


def _ex(an, from_state=None, mode="damping"):
    return Executor(an, Operators.from_solution(an, solve(an, from_state)), mode)


def test_free_start_applies_the_operator_into_the_corner(corner):
    ex = _ex(corner)
    d = ex.decide(0.0, np.array([0.10, 0.03]), np.zeros(2))
    assert d.state == "OO" and d.outcome is None
    assert abs(np.degrees(np.arctan2(d.direction[1], d.direction[0])) % 360 - 225) < 1.0
    assert d.spec["direction"] == list(d.direction)


def test_the_corner_pressed_from_both_walls_is_success(corner):
    ex = _ex(corner)
    ex.decide(0.0, np.array([0.10, 0.03]), np.zeros(2))
    q, f = np.array([0.0005, 0.0005]), np.array([3.0, 3.0])
    for k in range(3):  # a new state must be confirmed
        d = ex.decide(0.01 * (k + 1), q, f)
    assert d.state == "abAB" and d.outcome == "success"
    assert [s for _, s in ex.sequence] == ["OO", "abAB"]


def test_one_noisy_sample_does_not_switch_state(corner):
    ex = _ex(corner)
    ex.decide(0.0, np.array([0.08, 0.0005]), UP)  # aA: on the floor, pressed
    ex.decide(0.01, np.array([0.08, 0.0005]), UP)
    assert ex.state == "aA"
    d = ex.decide(0.02, np.array([0.08, 0.0005]), np.zeros(2))  # one reading below U_M
    assert d.state == "aA"
    d = ex.decide(0.03, np.array([0.08, 0.0005]), np.zeros(2))
    assert d.state == "aO"


def test_a_state_outside_the_solgraph_is_replanned(corner):
    ex = _ex(corner, "aO")
    assert "bB" not in ex.ops.specs
    ex.decide(0.0, np.array([0.0005, 0.08]), RIGHT)  # bB: against the wall
    d = ex.decide(0.01, np.array([0.0005, 0.08]), RIGHT)
    assert d.state == "bB" and ex.replans == 1 and d.spec is not None
    assert "bB" in ex.ops.specs


def test_replanning_adds_operators_and_keeps_the_plans_own():
    """A replan from a new state must not change the operators of states already planned:
    a plan made from scratch may pick others for them, and mixing both looped in the peg
    hole (abA <-> abcA until the loop limit, seen in a hybrid trial)."""
    from conftest import ROOT, analysis

    peg = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    ops = Operators.from_solution(peg, solve(peg))
    assert "abcAB" not in ops.specs  # the state the trial fell into
    before = {s: dict(spec) for s, spec in ops.specs.items()}
    fresh = Operators.from_solution(peg, solve(peg, "abcAB"))
    assert any(s in before and fresh.specs[s] != before[s] for s in fresh.specs)  # the scenario exists
    ops.merge(fresh)
    assert all(ops.specs[s] == before[s] for s in before)
    assert "abcAB" in ops.specs


def test_holding_still_in_a_force_state_is_a_jam(corner):
    ex = _ex(corner)
    q = np.array([0.08, 0.0005])
    outcome = None
    for k in range(200):
        outcome = ex.decide(0.01 * k, q, UP).outcome
        if outcome:
            break
    assert outcome == "jam"
    assert 0.01 * k >= corner.task.control.jam_time


def test_too_many_visits_of_a_repetitive_loop_stop_the_run(corner):
    ops = Operators.from_solution(corner, solve(corner))
    ops.repetitive = {"aO", "aA"}
    ex = Executor(corner, ops, "damping", confirm=1)
    outcome, t = None, 0.0
    for k in range(50):
        for q, f in ((np.array([0.08, 0.002]), np.zeros(2)), (np.array([0.08, 0.0005]), UP)):
            t += 0.01
            outcome = ex.decide(t, q, f).outcome
        if outcome:
            break
    assert outcome == "loop limit"
    assert max(ex.visits.values()) == corner.task.control.loop_limit + 1


def test_each_mode_gets_its_own_spec(corner):
    for mode, keys in (("damping", {"direction", "speed", "admittance"}), ("stiffness", {"direction", "stiffness", "lead"}),
                       ("hybrid", {"force_basis", "force", "velocity_direction", "speed"})):
        d = _ex(corner, mode=mode).decide(0.0, np.array([0.08, 0.0005]), UP)
        assert set(d.spec) == keys
    d = _ex(corner, mode="hybrid").decide(0.0, np.array([0.08, 0.0005]), UP)
    assert np.allclose(d.spec["force_basis"], [[0.0, 1.0]], atol=1e-6)  # aA: force along the floor normal only


def test_an_observation_just_outside_the_uncertainty_is_snapped_to_the_nearest_state(corner):
    """Contact compliance can put the measured pose a hair outside U: not 'impossible'."""
    U = corner.cs.U
    q = np.array([0.5 * U[0], -1.01 * U[1]])  # the corner, pressed, with the floor 1% beyond U
    f = np.array([3.0, 3.0])
    assert corner.partition.classify(q, f) is None
    ex = _ex(corner)
    for k in range(3):
        d = ex.decide(0.01 * k, q, f)
    assert d.state == "abAB" and d.outcome == "success"
