"""The executor, fed synthetic observations (no Drake): identification, operators, outcomes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pfplan.executor import Executor
from pfplan.plan_model import DampingSpec, HybridSpec, StiffnessSpec
from pfplan.pipeline import solve
from pfplan.run_operators import Operators

UP, RIGHT = np.array([0.0, 4.0]), np.array([4.0, 0.0])


def _ex(an, from_state=None, mode="damping"):
    return Executor(an, Operators.from_solution(an, solve(an, from_state)), mode)


def test_free_start_applies_the_operator_into_the_corner(corner):
    ex = _ex(corner)
    d = ex.decide(0.0, np.array([0.10, 0.03]), np.zeros(2))
    assert d.state == "OO" and d.outcome is None
    assert abs(np.degrees(np.arctan2(d.direction[1], d.direction[0])) % 360 - 225) < 1.0
    assert d.spec.direction == tuple(d.direction)


def test_the_corner_pressed_from_both_walls_is_success(corner):
    ex = _ex(corner)
    ex.decide(0.0, np.array([0.10, 0.03]), np.zeros(2))
    q, f = np.array([0.0005, 0.0005]), np.array([3.0, 3.0])
    for k in range(3):  # a new state must be confirmed
        d = ex.decide(0.01 * (k + 1), q, f)
    assert d.state == "abAB" and d.outcome == "success"
    assert [s for _, s in ex.sequence] == ["OO", "abAB"]


def test_a_light_goal_reading_is_no_success_until_it_is_firm(corner):
    """Just above U_M the F/T bias can turn a reading's direction past U_phi: a part sliding
    along a wall then reads as pressed into the goal corner. Success needs a firm reading."""
    um = corner.task.uncertainty.force_magnitude
    ex = _ex(corner)
    ex.decide(0.0, np.array([0.10, 0.03]), np.zeros(2))
    q = np.array([0.0005, 0.0005])
    light = 1.2 * um * np.array([1.0, 1.0]) / np.sqrt(2)  # into the corner, just above U_M
    for k in range(10):
        d = ex.decide(0.01 * (k + 1), q, light)
    assert d.state == "abAB" and d.outcome is None and d.spec is None  # the last command goes on
    d = ex.decide(0.2, q, np.array([3.0, 3.0]))
    assert d.outcome == "success"


def test_one_noisy_sample_does_not_switch_state(corner):
    ex = _ex(corner)
    ex.decide(0.0, np.array([0.08, 0.0005]), UP)  # aA: on the floor, pressed
    ex.decide(0.01, np.array([0.08, 0.0005]), UP)
    assert ex.state == "aA"
    d = ex.decide(0.02, np.array([0.08, 0.0005]), np.zeros(2))  # one reading below U_M
    assert d.state == "aA"
    d = ex.decide(0.03, np.array([0.08, 0.0005]), np.zeros(2))
    assert d.state == "aO"


def test_readings_that_never_name_one_state_twice_still_leave_a_stale_state(corner):
    """A part crossing thin states at about one U a decision: the readings disagree with the held
    state but never name one state twice in a row. After ``STALE`` of them the last one's state is
    entered (before, the held state's command went on: peg-rz-005 of the seed-2 rotating family left the
    workspace so); fewer leave the held state alone."""
    from pfplan.executor import STALE

    ex = _ex(corner)
    ex.decide(0.0, *ON_FLOOR)
    ex.decide(0.01, *ON_FLOOR)
    assert ex.state == "aA"
    readings = [FREE_ABOVE, (np.array([0.10, 0.03]), np.zeros(2))]  # aO and OO by turns
    names = []
    for k in range(STALE):
        ex.decide(0.02 + 0.01 * k, *readings[k % 2])
        names.append(ex.state)
    assert names[:-1] == ["aA"] * (STALE - 1)
    assert names[-1] == ("aO", "OO")[(STALE - 1) % 2]


def test_readings_flickering_about_a_part_that_stays_put_leave_the_held_state_alone(corner):
    """The same readings, never one state twice, at one pose: the part has not moved on, so however many
    of them come the held state stays (a slow six-dof peg's readings flicker so among its states)."""
    from pfplan.executor import STALE

    ex = _ex(corner)
    q = np.array([0.0005, 0.0005])
    ex.decide(0.0, q, np.zeros(2))
    ex.decide(0.01, q, np.zeros(2))
    assert ex.state == "abO"
    for k in range(3 * STALE):
        ex.decide(0.02 + 0.01 * k, q, (UP, RIGHT)[k % 2])  # abA and abB by turns
        assert ex.state == "abO"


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
    from pfplan.errors import NoPlanError

    peg = analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))
    ops = Operators.from_solution(peg, solve(peg, "aO"))
    before = dict(ops.specs)
    goals = {s.name for s in peg.partition.states if s.goal}
    scenario = None
    for s in peg.partition.names:  # a state outside the plan, whose own plan meets the plan's states
        if s in before or s in goals:
            continue
        try:
            fresh = Operators.from_solution(peg, solve(peg, s))
        except NoPlanError:
            continue
        shared = sorted(t for t in fresh.specs if t in before)
        if shared:
            scenario = (s, fresh, shared)
            break
    assert scenario is not None  # the scenario exists
    s, fresh, shared = scenario
    for t in shared:  # a plan made from scratch may pick other operators for them
        old = fresh.specs[t]
        fresh.specs[t] = replace(old, damping=replace(old.damping, direction=(0.0, 1.0)),
                                 stiffness=replace(old.stiffness, direction=(0.0, 1.0)))
        fresh.central[t] = np.array([0.0, 1.0])
    ops.merge(fresh)
    assert all(np.allclose(ops.central[t], Operators.from_solution(peg, solve(peg, "aO")).central[t]) for t in shared)
    assert all(ops.specs[t] == before[t] for t in before)
    assert s in ops.specs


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


def _alternate(ex, a, b, rounds=60):
    """Feed observations that switch between the two given (q, f) pairs; the outcome."""
    outcome, t = None, 0.0
    for _ in range(rounds):
        for q, f in (a, b):
            t += 0.01
            outcome = ex.decide(t, q, f).outcome
            if outcome:
                return outcome
    return outcome


FREE_ABOVE = (np.array([0.08, 0.002]), np.zeros(2))  # aO: just above the floor, no force
ON_FLOOR = (np.array([0.08, 0.0005]), UP)  # aA: on the floor, pressed


def test_a_loop_met_at_run_time_is_escaped_by_replanning_without_its_operators(corner):
    ex = Executor(corner, Operators.from_solution(corner, solve(corner)), "damping", confirm=1)
    old = {s: ex.ops.masks[s].copy() for s in ("aO", "aA")}
    limit = corner.task.control.loop_limit
    for k in range(limit + 1):  # aO -> aA -> aO ... until aO is entered limit + 1 times
        ex.decide(0.02 * k, *FREE_ABOVE)
        if ex.escapes:
            break
        ex.decide(0.02 * k + 0.01, *ON_FLOOR)
    assert ex.outcome is None and ex.replans == 1
    assert set(ex.escapes[0]) == {"aO", "aA"}
    # the re-plan starts where the loop closed and avoids every direction of the looping sets
    assert not np.any(ex.ops.masks["aO"] & old["aO"])
    assert not any(np.any(ex.ops.masks[s] & old[s]) for s in ("aO", "aA") if not np.array_equal(ex.ops.masks[s], old[s]))


def test_a_loop_that_goes_on_after_every_escape_ends_the_run(corner):
    import pfplan.loop_escapes as loop_escapes

    ex = Executor(corner, Operators.from_solution(corner, solve(corner)), "damping", confirm=1)
    assert _alternate(ex, FREE_ABOVE, ON_FLOOR) == "loop limit"
    assert 1 <= len(ex.escapes) <= loop_escapes.MAX_ESCAPES
    assert max(ex.visits.values()) == corner.task.control.loop_limit + 1


def test_each_mode_gets_its_own_spec(corner):
    for mode, kind in (("damping", DampingSpec), ("stiffness", StiffnessSpec), ("hybrid", HybridSpec)):
        d = _ex(corner, mode=mode).decide(0.0, np.array([0.08, 0.0005]), UP)
        assert type(d.spec) is kind
    d = _ex(corner, mode="hybrid").decide(0.0, np.array([0.08, 0.0005]), UP)
    assert np.allclose(d.spec.force_basis, [[0.0, 1.0]], atol=1e-6)  # aA: force along the floor normal only


def test_an_observation_just_outside_the_uncertainty_is_snapped_to_the_nearest_state(corner):
    """Contact compliance can put the measured pose a hair outside U: not 'impossible'."""
    U = corner.cs.U
    q = np.array([0.5 * U[0], -1.01 * U[1]])  # the corner, pressed, with the floor 1% beyond U
    f = np.array([3.0, 3.0])
    assert corner.space.classify(q, f) is None
    ex = _ex(corner)
    for k in range(3):
        d = ex.decide(0.01 * k, q, f)
    assert d.state == "abAB" and d.outcome == "success"


def test_a_pressed_pose_sunk_past_the_uncertainty_is_read_back_along_its_force(corner):
    """A vertex pressed on a face sinks into it (0.5 mm under 5 N in the simulated contact):
    the measured pose is then beyond U, where no state is, and the executor must read it
    back along the measured reaction force, not as impossible (or along any other way)."""
    U = corner.cs.U
    q = np.array([0.08, -U[1] - 4e-4])  # on the floor, sunk 0.4 mm past the box's reach
    assert corner.space.classify(q, UP) is None
    ex = _ex(corner)
    for k in range(3):
        d = ex.decide(0.01 * k, q, UP)
    assert d.state == "aA"
    ex = _ex(corner)
    for k in range(3):  # pulled away from the floor instead: no force to read it back by
        d = ex.decide(0.01 * k, q, np.zeros(2))
    assert d.state is None


def test_a_loop_with_no_plan_out_of_it_is_commanded_alike(corner, monkeypatch):
    """When no re-plan exists from a loop met at run time (every escape's forbidding leaves no
    plan), its states get one command that jams or leaves the workspace in none of them, and
    the run goes on, instead of ending in ``loop limit`` (the mesh peg chattered between null
    states above the block this way)."""
    import pfplan.run_operators as run_operators
    from pfplan.errors import NoPlanError

    ex = Executor(corner, Operators.from_solution(corner, solve(corner)), "damping", confirm=1)

    def no_plan(*args, **kwargs):
        raise NoPlanError("no plan (test)")

    monkeypatch.setattr(run_operators, "solve", no_plan)
    limit = corner.task.control.loop_limit
    for k in range(limit + 1):
        ex.decide(0.02 * k, *FREE_ABOVE)
        if ex.escapes:
            break
        ex.decide(0.02 * k + 0.01, *ON_FLOOR)
    assert ex.escapes and ex.outcome is None
    a, b = ex.ops.central["aO"], ex.ops.central["aA"]
    assert np.allclose(a, b)
    j = int(corner.partition.dirs.nearest(a)[0])
    assert not corner.space.bad("aO")[j] and not corner.space.bad("aA")[j]


def test_run_time_plans_are_made_once_for_all_copies_of_the_operators(corner, monkeypatch):
    """The trials of a campaign share their run-time plans: a second trial entering the same
    state outside the plan looks the plan up, and gets the same operators as the first."""
    import pfplan.run_operators as run_operators

    calls = []

    def counting(*args, **kwargs):
        calls.append(args[1:])
        return solve(*args, **kwargs)

    monkeypatch.setattr(run_operators, "solve", counting)
    ops = Operators.from_solution(corner, solve(corner, "aO"))
    assert "bB" not in ops.specs
    centrals = []
    for _ in range(2):  # two trials, each on its own copy
        ex = Executor(corner, ops.copy(), "damping")
        for t in (0.0, 0.01):
            ex.decide(t, np.array([0.0005, 0.08]), RIGHT)  # bB: against the wall
        assert ex.replans == 1 and "bB" in ex.ops.specs
        centrals.append(ex.ops.central["bB"])
    assert calls == [("bB",)]
    assert "bB" not in ops.specs  # the trials' replans did not leak into the plan
    assert np.allclose(centrals[0], centrals[1])
    assert np.allclose(centrals[0], Operators.from_solution(corner, solve(corner, "bB")).central["bB"])


def test_a_command_the_turn_guard_takes_over_again_and_again_is_replanned_without_its_set(corner, monkeypatch):
    """A turn reversed at the goal's turn bound brings the part back in, the planned turn takes it out again: after
    ``SWINGS`` take-overs of the held state's command in one hold its set is re-planned without, the new set disjoint
    from the old, and a new set that swings too is re-planned without as well. The guard is stood in for (the corner has no turn): it takes over every other decision."""
    from pfplan.executor import SWINGS
    from pfplan.turn_guard import TurnGuard

    ex = _ex(corner)
    calls = []

    def alternating(self, name, d, q_hat):
        calls.append(name)
        return (-d, ex.ops.specs[name]) if len(calls) % 2 else None

    monkeypatch.setattr(TurnGuard, "command", alternating)
    q, f = ON_FLOOR
    ex.decide(0.0, q, f)  # enters aA (the first reading), guarded: take-over 1
    old = ex.ops.masks["aA"].copy()
    directions = [ex.decide(0.01 * k, q, f).direction for k in range(1, 2 * SWINGS - 2)]
    assert ex.state == "aA" and ex.replans == 0
    d = ex.decide(0.01 * (2 * SWINGS - 2), q, f).direction  # take-over SWINGS: re-planned
    assert ex.replans == 1 and not np.any(ex.ops.masks["aA"] & old)
    assert not np.allclose(d, directions[1]) and not np.allclose(d, -directions[1])
    seen, replans = [old, ex.ops.masks["aA"].copy()], ex.replans
    for k in range(2 * SWINGS - 1, 12 * SWINGS):  # the new set's take-overs are counted afresh: it swings, so again
        ex.decide(0.01 * k, q, f)
        if ex.replans > replans and not np.array_equal(ex.ops.masks["aA"], seen[-1]):
            replans = ex.replans  # each new set avoids the sets that swung before it as well
            assert not any(np.any(ex.ops.masks["aA"] & m) for m in seen)
            seen.append(ex.ops.masks["aA"].copy())
    assert len(seen) >= 3 and ex.outcome is None and ex.replans <= len(seen) + 1
