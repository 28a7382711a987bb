"""Loop avoidance in the planner (DESIGN.md §5.5): goal-ward commands above the chamfered slot, the loop repairs
and what a repair may trade (two-state cycles, in all and between null-force states), on shipped and generated
tasks and on fake passes."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, analysis
from pfplan.goal_distance import goal_directions
from pfplan.loops import reversals
from pfplan.pipeline import solve
from pfplan.planner import plan
from pfplan.solution import soundness


def test_the_chamfered_slot_plan_has_no_opposite_commands_above_the_slot():
    """The case of issue 7: with the earlier rule (fewest successors first) the null states
    over the chamfers commanded opposite motions (abeO 355 deg, befO 184 deg here), a
    repetitive loop the runs chattered in; goal-ward commands remove it."""
    an = analysis(str(ROOT / "tasks" / "chamfer_slot_2d.yaml"))
    old = plan(an.space, goal_ward=False, avoid_loops=False)
    free = [s.name for s in an.partition.states if s.null_force and "free" in an.partition.hypothesis_names(s)]

    def opposite_loop(sol):
        return [lp for lp in sol.loops if lp.kind == "repetitive" and
                any(a in free and b in free and sol.operators[a].central @ sol.operators[b].central < 0
                    for a in lp.component for b in lp.component if a in sol.operators and b in sol.operators)]

    assert opposite_loop(old)  # the case is reproduced
    new = solve(an)
    assert soundness(an.space, new) == []
    assert not opposite_loop(new)
    goals = {s.name for s in an.partition.states if s.goal}
    above = goal_directions(an.space, goals)  # the states outside the goal's SPs
    for s in free:  # every free-space state over the slot commands within 90 degrees of down
        if s in new.operators and s in above:
            assert new.operators[s].central[1] < 0, s


def _reversals(sol):
    return reversals(sol.transitions, {s: op.central for s, op in sol.operators.items()})


def test_the_loop_repairs_add_no_repetitive_cycle_of_two_states(shipped):
    """A repair of a repetitive loop is kept only when it leaves no more two-state cycles of opposite
    commands than the plan had (DESIGN.md §5.5: fewer repetitive loops, not a smaller component that
    holds more of them); the first pass is the plan without repairs."""
    first = plan(shipped.space, avoid_loops=False)
    final = plan(shipped.space)
    assert len(_reversals(final)) <= len(_reversals(first))


def _null_cycles(space, sol):
    return [(a, b) for a, b in _reversals(sol) if space.state(a).null_force and space.state(b).null_force]


def test_the_loop_repairs_break_two_state_cycles_in_free_space_first():
    """slot-013 of the 2-dof family of seed 2 (``pfplan.families.family(2, 26, 6)``; U = 7.49 mm against a 9.9 mm
    slot): its first plan has four two-state cycles between null-force states above the rim (``abcdeO`` -3 deg and
    ``cdeO`` 177 deg among them), which the runs repeated to their loop limit. Repairs in witness and state order
    spent the budget on the loop's other states and left all four; forbidding in each state of such a cycle the way
    to the other first leaves one, and no more cycles in all than the first plan."""
    from pfplan.families import family
    from pfplan.pipeline import analyse
    from pfplan.spec import task_from_dict

    an = analyse(task_from_dict({d["name"]: d for d in family(2, 26, 6)}["slot-013"]))
    first, final = plan(an.space, avoid_loops=False), plan(an.space)
    assert len(_null_cycles(an.space, first)) >= 4  # the case is reproduced
    assert len(_null_cycles(an.space, final)) <= 1
    assert ("abcdeO", "cdeO") not in _reversals(final)
    assert len(_reversals(final)) <= len(_reversals(first))


def _fake_solution(transitions, angles):
    from pfplan.loops import find_loops
    from pfplan.solution import Operator, Solution

    central = {s: np.array([np.cos(np.radians(a)), np.sin(np.radians(a))]) for s, a in angles.items()}
    ops = {s: Operator(mask=np.ones(4, bool), central=c, margin=0.1) for s, c in central.items()}
    order = {s: k for k, s in enumerate(sorted(angles))}
    return Solution(initial=["s0"], states=sorted(angles), transitions=sorted(transitions), operators=ops,
                    loops=find_loops(transitions, central, order), common=None)


class _NoSuccessors:
    """Just what :func:`pfplan.planner.plan` asks of a space when its passes are given."""

    dirs = range(4)
    task = type("Task", (), {"rotational": (False, False)})()  #: a 2-dof translational task

    def goal_states(self):
        return {"g"}

    def successors(self, name):
        return {}

    def state(self, name):
        """States named ``...O`` are null-force ones."""
        from types import SimpleNamespace

        return SimpleNamespace(null_force=name.endswith("O"))


def test_a_repair_that_shrinks_a_component_by_adding_a_two_state_reversal_is_not_kept(monkeypatch):
    """The first pass leaves a repetitive cycle of four states (up, right, down, left); a repair that
    leaves three states in the component is kept when they turn one way round (up, right, down), and not
    when two of them send the part back and forth (up and down, each the other's successor)."""
    import pfplan.planner as planner

    first = _fake_solution([("s0", "s1"), ("s1", "s2"), ("s2", "s3"), ("s3", "s0")],
                           {"s0": 90, "s1": 0, "s2": 270, "s3": 180})
    round_ = _fake_solution([("s0", "s1"), ("s1", "s2"), ("s2", "s0")], {"s0": 90, "s1": 0, "s2": 270})
    back_and_forth = _fake_solution([("s0", "s1"), ("s1", "s0"), ("s1", "s2"), ("s2", "s0")],
                                    {"s0": 90, "s1": 270, "s2": 0})
    assert [lp.kind for lp in first.loops + round_.loops + back_and_forth.loops] == ["repetitive"] * 3
    for repaired, kept in ((round_, True), (back_and_forth, False)):
        passes = iter([first] + [repaired] * planner.MAX_REPAIRS)
        monkeypatch.setattr(planner, "_plan_once", lambda *args, passes=passes: next(passes))
        out = planner.plan(_NoSuccessors(), goal_ward=False)
        assert (out is repaired) == kept and (out is first) == (not kept)


def test_a_repair_that_trades_a_two_state_cycle_in_contact_for_one_in_free_space_is_not_kept(monkeypatch):
    """The first pass has a repetitive component of five states with one two-state cycle in contact (``aA`` up,
    ``bB`` down); a repair that leaves four states with one two-state cycle as well is kept when that cycle is in
    contact, and not when it is between two null-force states (``cO``, ``dO``), where no force tells them apart."""
    import pfplan.planner as planner

    first = _fake_solution([("aA", "bB"), ("bB", "aA"), ("bB", "cO"), ("cO", "dO"), ("dO", "eO"), ("eO", "aA")],
                           {"aA": 90, "bB": 270, "cO": 0, "dO": 45, "eO": 180})
    in_contact = _fake_solution([("aA", "bB"), ("bB", "aA"), ("bB", "cO"), ("cO", "aA")],
                                {"aA": 90, "bB": 270, "cO": 0})
    in_free_space = _fake_solution([("cO", "dO"), ("dO", "cO"), ("dO", "aA"), ("aA", "cO")],
                                   {"aA": 90, "cO": 0, "dO": 180})
    assert len(_reversals(first)) == len(_reversals(in_contact)) == len(_reversals(in_free_space)) == 1
    for repaired, kept in ((in_contact, True), (in_free_space, False)):
        assert planner._badness(repaired) < planner._badness(first)
        passes = iter([first] + [repaired] * planner.MAX_REPAIRS)
        monkeypatch.setattr(planner, "_plan_once", lambda *args, passes=passes: next(passes))
        out = planner.plan(_NoSuccessors(), goal_ward=False)
        assert (out is repaired) == kept and (out is first) == (not kept)


@pytest.mark.parametrize("rotational", [(False, False), (False, False, True)], ids=["translations", "a turn"])
def test_the_null_force_cycles_are_repaired_first_on_translational_tasks_only(rotational):
    """A repetitive component ``aA -> cO -> dO -> cO``, ``dO -> aA`` holding the null-force two-state cycle ``cO <-> dO``:
    on a translational task the first candidate repairs forbid, in ``cO`` and in ``dO``, the way to the other (each
    direction's own bit); under a turn they are the witness's, as before (the rule was measured there with no gain)."""
    import pfplan.planner as planner

    sol = _fake_solution([("aA", "cO"), ("cO", "dO"), ("dO", "cO"), ("dO", "aA")], {"aA": 90, "cO": 0, "dO": 180})
    lp = next(lp for lp in sol.loops if lp.kind == "repetitive")
    bit = {name: np.eye(4, dtype=bool)[k] for k, name in enumerate(["aA", "cO", "dO"])}
    space = _NoSuccessors()
    space.task = type("Task", (), {"rotational": rotational})()
    space.successors = lambda name: {c: bit[c] for a, c in sol.transitions if a == name}
    first = [(x, tuple(m)) for x, m in list(planner._repairs(space, sol, lp))[:2]]
    null_first = [("cO", tuple(bit["dO"])), ("dO", tuple(bit["cO"]))]
    assert (first == null_first) == (not any(rotational))


@pytest.mark.slow
def test_the_six_dof_peg_does_not_lift_off_the_rim_it_came_down_on():
    """tasks/peg_hole_6dof.yaml: free space (``OO``) can only come down (-z: every other direction
    leaves the workspace); the repair that shrank the plan's one repetitive component by forbidding
    ``cdO``'s set (the peg measured over the west and south rims) gave it +z, straight back up to ``OO``,
    and 16 two-state cycles more than the plan without repairs. Analysis about 3 min."""
    an = analysis(str(ROOT / "tasks" / "peg_hole_6dof.yaml"))
    first = plan(an.space, avoid_loops=False)
    final = plan(an.space)
    assert soundness(an.space, final) == []
    assert len(_reversals(final)) <= len(_reversals(first))
    assert ("OO", "cdO") not in _reversals(final)
