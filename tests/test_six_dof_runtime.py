"""Six dofs at run time, on the reduced cube's plan (tests/conftest.py's ``reduced_cube_plan``; issue 9).

The turn guard's range in six dofs is the rotation slices' (pfplan/six_dof_turns.py), a reading turned past it
gets a command that turns back (a planned direction that does not turn included); a goal is claimed only
under a press onto the goal parts (pfplan/goal_claim.py); the run-time hybrid specs
(pfplan/six_dof_hybrid.py) force-control only the parts a state surely presses and hold the turns measured
past the goal's range.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


@pytest.fixture
def planned(reduced_cube_plan):
    return reduced_cube_plan


def test_the_six_dof_guard_takes_its_range_from_the_slices_within_the_workspace(planned):
    """The guard's range of a six-dof analysis is the slices' (a corner is touched at every turn, so the whole
    reach past the workspace), not the min/max of the merged hypotheses' witnesses (one turn each: no width),
    narrowed to the workspace's rotation range: a range reaching the run's exit let the guard act only as the
    run ended (family member square-peg-002 of seed 1, goal tilt +-0.087 rad in a +-0.042 rad workspace, left
    the workspace in 25 of 45 trials; BENCHMARKS.md)."""
    from pfplan.six_dof_turns import slice_turn_range
    from pfplan.turn_guard import goal_turn_range

    an, _ = planned
    rot, lo, hi = goal_turn_range(an)
    assert list(rot) == [3, 4, 5]
    found = slice_turn_range(an)
    ws = np.asarray(an.task.workspace)[rot]
    assert np.all(found[0] < ws[:, 0]) and np.all(found[1] > ws[:, 1])  # the slices reach past the workspace
    assert np.array_equal(lo, np.maximum(found[0], ws[:, 0])) and np.array_equal(hi, np.minimum(found[1], ws[:, 1]))
    assert np.array_equal(lo, ws[:, 0]) and np.array_equal(hi, ws[:, 1])


def _guarded_command(an, sol, monkeypatch, mode, name, planned, q, bad_dirs=(), everything_bad=False):
    """The executor's command in ``name`` for the planned direction ``planned`` at the measured ``q``, the turn
    range set to +-0.01 rad about each axis, the model's bad directions as given."""
    import pfplan.executor as executor
    from pfplan.run_operators import Operators

    dirs = an.partition.dirs
    bad = np.full(len(dirs), everything_bad)
    for d in bad_dirs:
        bad[dirs.nearest(d)] = True
    monkeypatch.setattr(an.space, "bad", lambda s: bad)
    ops = Operators.from_solution(an, sol)
    ops.central[name] = planned
    ex = executor.Executor(an, ops, mode)
    monkeypatch.setattr(ex._turn_guard, "range", (np.array([3, 4, 5]), np.full(3, -0.01), np.full(3, 0.01)))
    return ex._command(name, q)


def test_a_six_dof_reading_turned_past_the_range_gets_a_command_that_turns_back(planned, monkeypatch):
    """With the measured turn about x past the range and the planned direction turning it further, the command
    turns it back by at least TURN_BACK (the translation and the other turns kept, in proportion), in every
    mode, even where the model has the turned-back direction jam or leave the workspace (or everything: the
    zeroed turn of the first six-dof guard left the turn to the contact's torque); inside the range, as
    planned. ``TURN_GUARD = False``: as planned."""
    import pfplan.turn_guard as turn_guard

    an, sol = planned
    name = next(s for s in sol.states if s in sol.operators and not an.partition.state(s).goal)
    out = np.array([-0.6, -0.6, -0.4, 0.3, 0.1, 0.0])
    out /= np.linalg.norm(out)
    back = out * np.r_[1, 1, 1, 0, 1, 1]
    back[3] = -turn_guard.TURN_BACK
    back /= np.linalg.norm(back)

    def command(*a, **k):
        return _guarded_command(an, sol, monkeypatch, *a, **k)

    past, inside = np.array([0.008, 0.008, 0.008, 0.02, 0.0, 0.0]), np.array([0.008, 0.008, 0.008, 0.0, 0.0, 0.0])
    for mode in ("damping", "stiffness", "hybrid"):
        d = command(mode, name, out, past)
        assert np.allclose(d.direction, back), mode
        if mode != "hybrid":
            assert np.allclose(d.spec.direction, d.direction), mode
        assert np.allclose(command(mode, name, out, past, bad_dirs=[back]).direction, back), mode
        assert np.allclose(command(mode, name, out, past, everything_bad=True).direction, back), mode
        assert np.array_equal(command(mode, name, out, inside).direction, out), mode
    monkeypatch.setattr(turn_guard, "TURN_GUARD", False)
    assert np.array_equal(command("damping", name, out, past).direction, out)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(*[st.floats(-1.0, 1.0)] * 6).filter(lambda v: np.linalg.norm(v[:3]) > 0.1),
       st.tuples(*[st.sampled_from([-0.03, -0.015, 0.0, 0.015, 0.03])] * 3),
       st.sampled_from(["damping", "stiffness", "hybrid"]))
def test_a_six_dof_command_turns_back_every_dof_measured_outside_the_range(planned, monkeypatch, planned_dir,
                                                                           turn, mode):
    """Whatever the planned direction turns (a pure translation included: the damped peg on the chamfer was
    turned out of the workspace by the contact's torque under such commands, trials 20, 26, 64, 84, 90 of seed
    1), the command turns every rotational dof measured outside the range back towards it by at least
    TURN_BACK / |the direction before normalising|, is a unit vector, keeps the planned translation's direction
    and the turns of the dofs inside the range in proportion to it, and is the planned one when no dof is
    outside the range or each already turns back by TURN_BACK. Fails on the first six-dof guard, which left
    a zero or back-turning planned turn as planned."""
    import pfplan.turn_guard as turn_guard

    an, sol = planned
    name = next(s for s in sol.states if s in sol.operators and not an.partition.state(s).goal)
    d = np.array(planned_dir)
    d /= np.linalg.norm(d)
    q = np.array([0.008, 0.008, 0.008, *turn])
    got = _guarded_command(an, sol, monkeypatch, mode, name, d, q).direction
    toward = -np.sign(q[3:])  # +-0.015 and +-0.03 lie outside +-0.01
    short = (toward != 0) & (toward * d[3:] < turn_guard.TURN_BACK)
    if not short.any():
        assert np.array_equal(got, d)
        return
    assert np.isclose(np.linalg.norm(got), 1.0)
    raw = d.copy()
    raw[3:][short] = toward[short] * np.maximum(np.abs(d[3:][short]), turn_guard.TURN_BACK)
    scale = 1.0 / np.linalg.norm(raw)
    assert np.all(toward[short] * got[3:][short] >= turn_guard.TURN_BACK * scale - 1e-12)
    assert np.allclose(got[:3], scale * d[:3]) and np.allclose(got[3:][~short], scale * d[3:][~short])


def test_a_six_dof_goal_is_claimed_only_under_a_press_onto_the_goal_parts(planned, monkeypatch):
    """In every mode a goal state's command presses straight onto the goal parts (into the cube's corner: every
    translation negative; measured at the middle of the turn range, no turn) and a firm reading of a resting
    part ends the run only once that press has acted for PRESS_TIME (the peg held on two walls by the friction
    of a sideways push read as pressed on the floor: "goal not confirmed"). Fails without the press: the run
    ended on the second reading, under the last operator's command."""
    import pfplan.executor as executor
    from pfplan.goal_claim import PRESS_TIME, press_direction
    from pfplan.outcomes import Outcome
    from pfplan.run_operators import Operators
    from pfplan.turn_guard import goal_turn_range

    an, sol = planned
    part = an.partition
    goal = next(s for s in part.states if s.goal)
    press = press_direction(an, goal.name)
    assert press is not None and np.isclose(np.linalg.norm(press), 1.0)
    assert np.all(press[:3] < -0.3) and np.all(press[3:] == 0.0)
    monkeypatch.setattr(executor, "classify_reading", lambda an_, q, f: goal)
    rot, lo, hi = goal_turn_range(an)
    q = np.zeros(6)
    q[rot] = 0.5 * (lo + hi)
    f = -5.0 * press  # a firm reading (10 U_M), the part at rest
    for mode in ("damping", "stiffness", "hybrid"):
        ex = executor.Executor(an, Operators.from_solution(an, sol), mode)
        times = np.arange(0.0, 0.2, 0.01)
        decisions = [ex.decide(float(t), q, f) for t in times]
        ended = [t for t, d in zip(times, decisions) if d.outcome is not None]
        assert ended and ended[0] >= PRESS_TIME - 1e-9 and decisions[-1].outcome == Outcome.SUCCESS, mode
        first = decisions[0]
        assert first.outcome is None and np.allclose(first.direction, press), mode
        if mode == "hybrid":  # the run-time spec of the press (pfplan/six_dof_hybrid.py), not the last command's
            from pfplan.six_dof_hybrid import hybrid_spec

            assert first.spec == hybrid_spec(an, goal.name, press, ()), mode
        else:
            assert np.allclose(first.spec.direction, press), mode


def test_six_dof_hybrid_specs_force_control_only_the_parts_surely_pressed(planned):
    """The plan's hybrid basis of a six-dof state takes every contact's normal (no merged hypothesis has one
    surface); the run-time spec has one row per part every hypothesis of the state's label touches, each
    the part's wall normal, a force without torque, and moves along the direction's part off them, its
    turns those of the direction (what the turn guard bounds)."""
    from pfplan.run_operators import Operators
    from pfplan.six_dof_hybrid import hybrid_spec, part_normals

    an, sol = planned
    cs, part = an.cs, an.partition
    ops = Operators.from_solution(an, sol)
    wall_axis = {"floor": 1, "wall": 0, "back": 2}  # the cube's corner: floor y = 0, wall x = 0, back z = 0
    checked = 0
    for name in ops.central:
        s = part.state(name)
        if s.null_force:
            continue
        hyps = [h for h in s.hypotheses if not cs.hypotheses[h].is_free]
        common = frozenset.intersection(*(cs.hypotheses[h].parts for h in hyps))
        d = np.asarray(ops.central[name])
        spec = hybrid_spec(an, name, d)
        B = np.array(spec.force_basis).reshape(-1, 6)
        assert len(B) == len(common) <= 3, name
        for p, row in zip([p.name for p in an.task.environment if p.name in common], part_normals(an, name)):
            assert np.argmax(np.abs(row[:3])) == wall_axis[p] and row[wall_axis[p]] > 0, (name, p, row)
            assert np.allclose(row[3:], 0.0), (name, p, row)
        v = np.array(spec.velocity_direction)
        assert np.allclose(B @ v, 0.0, atol=1e-9) and np.allclose(v + B.T @ (B @ d), d), name
        assert np.allclose(v[3:], d[3:]), name
        checked += 1
    assert checked
    spans = [len(ops.specs[n].hybrid.force_basis) for n in ops.central if not part.state(n).null_force]
    assert max(spans) > 3  # the plan's own bases span more dofs than there are parts to press


def test_a_six_dof_hybrid_turn_measured_past_the_range_does_not_yield_to_the_torques(planned, monkeypatch):
    """The run-time hybrid spec yields to the reading in every dof (``admittance`` the task's A) but the turns
    measured past the goal's turn range, which it holds (a wall's torque turned a peg pushed on it out of
    the workspace); inside the range nothing is held."""
    import pfplan.executor as executor
    from pfplan.run_operators import Operators

    an, sol = planned
    ops = Operators.from_solution(an, sol)
    name = next(s for s in sol.states if s in ops.central and not an.partition.state(s).goal)
    ex = executor.Executor(an, ops, "hybrid")
    monkeypatch.setattr(ex._turn_guard, "range", (np.array([3, 4, 5]), np.full(3, -0.01), np.full(3, 0.01)))
    past = np.array([0.008, 0.008, 0.008, 0.02, 0.0, -0.03])
    inside = np.array([0.008, 0.008, 0.008, 0.005, 0.0, -0.005])
    for q, held in ((past, (3, 5)), (inside, ())):
        spec = ex._command(name, q).spec
        assert spec.admittance == an.task.control.admittance and spec.held == held, (q, spec.held)


def test_a_six_dof_state_that_may_be_at_the_goal_presses_onto_it_once_held_for_the_jam_time(planned, monkeypatch):
    """A non-goal state with a hypothesis touching every goal part, held for ``control.jam_time``, presses onto the
    goal parts (pfplan/goal_claim.py; the reduced cube's corner): square-peg-000 of the six-dof family, seed 1, damping trials 0, 2, 3 rested
    on the floor pressed into the east wall in ``abcdeA_3`` (its label holds east alone beside east + floor), the
    operator's turn held back by the guard, and timed out. Before the jam time the plan's operator is applied; a
    state none of whose hypotheses touches every goal part keeps it (and jams); the jam watch starts afresh when the press begins.
    A press that brings no goal state within another jam time gives way to the operator (square-peg-003 hybrid 3: the
    press held to the timeout under readings no state explains). Fails without the press (the operator's direction
    all along), without the fresh jam watch (a jam at the press) and with the press kept on."""
    import pfplan.executor as executor
    from pfplan.goal_claim import may_be_at_goal, press_direction
    from pfplan.run_operators import Operators
    from pfplan.turn_guard import goal_turn_range

    an, sol = planned
    part, cs = an.partition, an.cs
    need = set(an.task.goal.contacts)
    maybe = [s for s in part.states if not s.goal and not s.null_force and s.name in sol.operators
             and may_be_at_goal(an, s.name) and press_direction(an, s.name) is not None]
    never = [s for s in part.states if not s.goal and not s.null_force and s.name in sol.operators
             and not may_be_at_goal(an, s.name)]
    assert maybe and never
    assert all(any(need <= set(cs.hypotheses[h].parts) for h in s.hypotheses) for s in maybe)
    assert not any(need <= set(cs.hypotheses[h].parts) for s in never for h in s.hypotheses)
    rot, lo, hi = goal_turn_range(an)
    q = np.zeros(6)
    q[rot] = 0.5 * (lo + hi)  # inside the turn range: the guard leaves every command as planned
    jam_time = an.task.control.jam_time
    times = np.arange(0.0, 2 * jam_time + 0.5, 0.01)
    for state, pressed in ((maybe[0], True), (never[0], False)):
        monkeypatch.setattr(executor, "classify_reading", lambda an_, q_, f_, s=state: s)
        for mode in ("damping", "stiffness", "hybrid"):
            ops = Operators.from_solution(an, sol)
            ex = executor.Executor(an, ops, mode)
            # the part still all along, its reading the operator's reaction: no state change, no progress
            decisions = [ex.decide(float(t), q, -5.0 * ops.central[state.name]) for t in times]
            early = [d for t, d in zip(times, decisions) if t < jam_time - 1e-6]
            late = [d for t, d in zip(times, decisions) if jam_time - 1e-6 <= t < 2 * jam_time - 1e-6]
            after = [d for t, d in zip(times, decisions) if t >= 2 * jam_time - 1e-6]
            assert all(d.outcome is None and np.allclose(d.direction, ops.central[state.name]) for d in early), mode
            if pressed:
                press = press_direction(an, state.name)
                # the press for another jam_time, the jam watch given another jam_time from there; then the
                # operator again, the jam watch afresh (no jam in the half second after)
                assert all(d.outcome is None and np.allclose(d.direction, press) for d in late), mode
                assert all(d.outcome is None and np.allclose(d.direction, ops.central[state.name]) for d in after), mode
            else:
                assert any(d.outcome is not None and d.outcome.value == "jam" for d in late), mode


def test_a_six_dof_loop_met_again_slides_along_its_contacts_towards_the_goal(planned):
    """``rim_slide`` (pfplan/six_dof_slide.py): the loop states' goal direction less its part along the mean normal
    of their SPs' force states, with a light press into them, translation only (square-peg-005 damping trial 13 of
    the six-dof family, seed 1: the peg on the east and south rim tops, lifted off and brought down at the same place
    until the loop limit). Fails with the press away from the contacts or the goal's part along the normal kept."""
    from pfplan.goal_distance import goal_directions
    from pfplan.six_dof_hybrid import part_normals
    from pfplan.six_dof_slide import PRESS, rim_slide

    an, _ = planned
    part = an.partition
    goalward = goal_directions(an.space, an.space.goal_states())
    rot = np.asarray(an.task.rotational, dtype=bool)
    checked = 0
    for s in part.states:
        if s.goal or not s.null_force or s.name not in goalward:
            continue
        rows = [r for st in part.states if st.sp == s.sp and not st.null_force for r in part_normals(an, st.name)]
        if not rows:
            continue
        normal = np.mean(rows, axis=0)
        normal /= np.linalg.norm(normal)
        aim = goalward[s.name].copy()
        aim[rot] = 0.0
        d = rim_slide(an, [s.name], [goalward[s.name]])
        if np.linalg.norm(aim - (aim @ normal) * normal) < 1e-3:
            continue
        assert d is not None and np.isclose(np.linalg.norm(d), 1.0) and np.all(d[rot] == 0.0), s.name
        assert np.isclose(d @ normal, -PRESS / np.hypot(1.0, PRESS)), s.name  # a light press into the contacts
        assert d @ aim > 0.0, s.name  # towards the goal
        assert rim_slide(an, [s.name], [normal]) is None, s.name  # the goal along the normal: nothing to slide
        checked += 1
    assert checked
