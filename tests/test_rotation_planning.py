"""Planning with a rotational dof (issue 8, items 1-2): cones taken near each SP, a sound plan, a run.

The fixture is tests/data/rotation/block_corner_rz.yaml: the 2-dof block in a corner with its
turn rz as a third dof, small enough to analyse in the default run. The shipped 3-dof tasks
with rotation (tasks/peg_hole_3dof.yaml) take minutes and are planned by the ``slow`` tests.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, TASKS, analysis, rotates
from pfplan.features import BasicContact
from pfplan.pipeline import solve
from pfplan.solution import soundness

FIXTURE = str(Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml")


@pytest.fixture(scope="module")
def turned():
    return analysis(FIXTURE)


def test_a_block_that_turns_has_a_sound_plan_into_the_corner(turned):
    sol = solve(turned)
    assert soundness(turned.space, sol) == []
    assert sol.goals
    for name, op in sol.operators.items():
        assert op.mask.any() and not np.any(op.mask & turned.space.bad(name))


def test_each_corner_of_the_block_is_its_own_c_surface(turned):
    """Under rotation the block's bottom face on the floor is two vertex-face contacts (its two
    corners), told apart by the feature pair, not one face-face contact as with translations."""
    floor = [s for s in turned.cs.surfaces if s.part_name == "floor"]
    kinds = {(s.contact.moving.kind, s.contact.env.kind) for s in floor}
    assert len(floor) >= 2
    assert ("vertex", "face") in kinds or ("edge", "face") in kinds
    assert len({s.contact.moving for s in floor}) == len(floor)  # one moving feature each


def test_the_generalized_normal_is_the_gradient_of_the_contact_constraint(turned):
    """``J(q)^T n`` (scaled) points along the gradient of g(q) at the surface's samples, rz included."""
    scales = turned.cs.scales
    for s in turned.cs.surfaces:
        c: BasicContact = s.contact
        for q in s.points[:: max(1, len(s.points) // 5)]:
            grad = np.array([(c.g(q + e) - c.g(q - e)) / 2e-7 for e in np.eye(len(q)) * 1e-7]) / scales
            n = c.normal_at(q)
            assert np.dot(grad / np.linalg.norm(grad), n) > 1 - 1e-6


def test_cones_are_taken_near_each_sp_and_differ_where_the_lever_arm_does(turned):
    """A corner of the block on the floor pushes up with a torque whose lever turns with rz: the SPs
    of one hypothesis that lie at different turns get different cones; with translations only the
    cone is the same everywhere (the shipped 2-dof and 3-dof tasks: checked by their golden plans)."""
    part, cs = turned.partition, turned.cs
    varies = False
    for h in range(1, len(cs.hypotheses)):
        cones = []
        for sp in part.sps:
            if h in sp.hypotheses:
                cones.append(cs.normals_over(h, part.sp_cells(sp.index), part.cell))
        if len(cones) > 1 and any(c.shape != cones[0].shape or not np.allclose(c, cones[0]) for c in cones):
            varies = True
    assert varies
    # the translational corner: one cone per hypothesis, the sampled normals themselves
    flat = analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))
    for h in range(1, len(flat.cs.hypotheses)):
        q = flat.partition.origin + np.argwhere(flat.partition.sp_grid >= 0) * flat.partition.cell
        assert flat.cs.normals_over(h, q, flat.partition.cell) is flat.cs.hypotheses[h].normals


@pytest.mark.parametrize("mode", ["damping", "stiffness", "hybrid"])
def test_the_turning_block_reaches_the_corner_in_drake(turned, mode):
    pytest.importorskip("pydrake")
    from models.runner import run_one
    from pfplan.run_operators import Operators
    from pfplan.trials import draw_trial

    ops = Operators.from_solution(turned, solve(turned))
    rec, _ = run_one(turned, ops, mode, draw_trial(turned.task, 1, 0))
    assert rec["success"], rec["reason"]
    assert rec["offset"][2] != 0.0  # the trial turned the environment too


ROTATING = [p.name for p in TASKS if rotates(p)]


#: every (task, mode) pair: the first two draws (seed 1) reach the goal; BENCHMARKS.md has 30 and 100
#: trials per mode ("Tasks with a rotational dof"). The xfail marks of peg_hole_ry/damping and
#: peg_tilt_3dof/damping and stiffness went with the turn-sparing central direction and the
#: executor's allowance for a pressed part's tilt (trials 0 and 1 succeed in all three).
SHORT_RUNS = [(t, m) for t in ROTATING for m in ("damping", "stiffness", "hybrid")]


@pytest.mark.slow
@pytest.mark.parametrize("task, mode", SHORT_RUNS)
def test_a_short_run_of_each_shipped_task_with_rotation_reaches_the_goal(task, mode):
    """Minutes per task (the analysis): ``make test-all``. The benchmark runs 30 trials per mode."""
    pytest.importorskip("pydrake")
    from models.runner import run_one
    from pfplan.run_operators import Operators
    from pfplan.trials import draw_trial

    an = analysis(str(ROOT / "tasks" / task))
    ops = Operators.from_solution(an, solve(an))
    ok = [run_one(an, ops, mode, draw_trial(an.task, 1, i))[0]["success"] for i in range(2)]
    assert all(ok), ok


def test_a_pressed_reading_spanned_only_by_goal_contacts_is_taken_as_the_goal(turned):
    """The executor's allowance for a part seated in its goal in a way the sampled contact space
    misses: a reading spanned by a floor and a wall contact together (45 degrees from each, far
    outside U_phi of either) is the goal state of the SP, because every pair of contacts that
    explains it touches both goal parts; a reading along one floor contact's normal is not (the
    floor alone does not touch the wall)."""
    from pfplan.identification import pressed_into_goal

    cs = turned.cs
    q = np.array([0.0005, 0.0005, 0.0])  # the block in the corner, within U of both faces
    label = turned.partition.sps[turned.partition.sp_of(q)].hypotheses
    floor = [h for h in label if cs.hypotheses[h].parts == {"floor"} and len(cs.hypotheses[h].surfaces) == 1]
    wall = [h for h in label if cs.hypotheses[h].parts == {"wall"} and len(cs.hypotheses[h].surfaces) == 1]
    assert floor and wall
    n_floor, n_wall = cs.normals_near(floor[0], q)[0], cs.normals_near(wall[0], q)[0]
    both = n_floor + n_wall
    s = pressed_into_goal(turned, q, 5.0 * both / np.linalg.norm(both))
    assert s is not None and s.goal and not s.null_force
    assert pressed_into_goal(turned, q, 5.0 * n_floor) is None


def test_the_goal_allowance_is_asked_at_the_turns_of_goal_turn_then_along_the_force(turned, monkeypatch):
    """The executor asks the goal allowance of a pressed reading that no state holds at the measured
    pose first, then at the turns moved back by ``GOAL_TURN`` (fractions of U), then at the pose moved
    back along the reading by each ``COMPLIANCE`` depth, and nowhere else; ``GOAL_TURN = (0.0,)``
    drops the turns."""
    import pfplan.identification as identification

    U = turned.cs.U
    q = np.array([0.02, 0.02, 0.0])  # the start, clear of both faces: no state holds a pressed reading
    f = np.array([0.0, 5.0, 0.0])
    assert turned.space.classify(q, f) is None
    asked = []
    monkeypatch.setattr(identification, "pressed_into_goal", lambda an, q_, f_: asked.append(q_ - q))
    assert identification.classify_reading(turned, q, f) is None
    depths = len(identification.COMPLIANCE)
    turned_asks, along = asked[:-depths], asked[-depths:]
    turns = sorted({round(float(dq[2] / U[2]), 6) for dq in turned_asks})
    assert np.allclose(asked[0], 0.0)
    assert turns == sorted({0.0} | {s * t for t in identification.TURN_COMPLIANCE for s in (-1, 1)})
    assert all(np.allclose(dq[:2], 0.0) for dq in turned_asks)
    out = f / np.linalg.norm(f) / turned.cs.scales  # along the reading, in dof units: straight up here
    assert np.allclose(along, [depth * out for depth in identification.COMPLIANCE])
    asked.clear()
    monkeypatch.setattr(identification, "GOAL_TURN", (0.0,))
    assert identification.classify_reading(turned, q, f) is None
    assert len(asked) == 1 + depths and np.allclose(asked[0], 0.0)


def test_the_goal_turn_range_holds_every_goal_state(turned):
    """``goal_turn_range`` bounds the turns of the configurations that touch every goal part, so no
    goal state lies more than U (and a cell) outside it: a part measured farther out is not at the
    goal. The block's corner formations reach about +-3.5 degrees (the block tilted in the corner)."""
    from pfplan.turn_guard import goal_turn_range

    rot, lo, hi = goal_turn_range(turned)
    assert list(rot) == [2] and lo[0] < 0.0 < hi[0]
    assert np.degrees(hi[0] - lo[0]) > 5.0  # tilted both ways, not only flush
    part, U = turned.partition, turned.cs.U
    goals = [s for s in part.states if s.goal]
    assert goals
    for s in goals:
        turns = part.sp_cells(s.sp)[:, 2]
        assert np.all(turns >= lo[0] - U[2] - part.cell[2]) and np.all(turns <= hi[0] + U[2] + part.cell[2]), s.name


def test_a_command_never_turns_the_part_further_outside_the_goal_turn(turned, monkeypatch):
    """The executor's turn guard: with the measured turn outside the goal's turn range, a planned
    command that turns it further out is applied with its turn reversed (the translation kept), in the
    mode's spec too; where the model has that direction jam or leave the workspace, with the turn
    zeroed; where both are bad, as planned. A command that turns back, or any command inside the
    range, is applied as planned; ``TURN_GUARD = False`` applies every command as planned."""
    import pfplan.executor as executor
    import pfplan.run_operators as run_operators
    import pfplan.turn_guard as turn_guard

    sol = solve(turned)
    name = "OO"
    out_turn = np.array([-0.6, -0.6, 0.52915])  # unit, turning positive
    rev = out_turn * np.array([1.0, 1.0, -1.0])
    flat = np.array([-0.6, -0.6, 0.0]) / np.linalg.norm([0.6, 0.6])
    dirs = turned.partition.dirs

    def executor_with(bad_dirs):
        ops = run_operators.Operators.from_solution(turned, sol)
        ops.central[name] = out_turn
        bad = np.zeros(len(dirs), bool)
        for d in bad_dirs:
            bad[dirs.nearest(d)] = True
        monkeypatch.setattr(turned.space, "bad", lambda s: bad)
        ex = executor.Executor(turned, ops, "damping")
        monkeypatch.setattr(ex._turn_guard, "range", (np.array([2]), np.array([-0.01]), np.array([0.01])))
        return ex

    q_out, q_in, q_back = np.array([0.02, 0.02, 0.02]), np.array([0.02, 0.02, 0.0]), np.array([0.02, 0.02, -0.02])
    ex = executor_with([])
    d = ex._command(name, q_out)
    assert np.allclose(d.direction, rev) and np.allclose(d.spec.direction, rev)
    assert np.array_equal(ex._command(name, q_in).direction, out_turn)
    assert np.array_equal(ex._command(name, q_back).direction, out_turn)  # it turns back already
    d = executor_with([rev])._command(name, q_out)
    assert np.allclose(d.direction, flat) and np.allclose(d.spec.direction, flat)
    assert np.array_equal(executor_with([rev, flat])._command(name, q_out).direction, out_turn)
    monkeypatch.setattr(turn_guard, "TURN_GUARD", False)
    assert np.array_equal(executor_with([])._command(name, q_out).direction, out_turn)


def test_a_replanned_direction_is_guarded_afresh_not_from_the_memo(turned, monkeypatch):
    """The guard's memo is per state, dofs turned back *and* planned direction: after a replan or a
    loop escape gives the state another direction that turns out the same way, the guarded command is
    that direction's (its translation kept), not the earlier direction's."""
    import pfplan.turn_guard as turn_guard

    monkeypatch.setattr(turned.space, "bad", lambda s: np.zeros(len(turned.partition.dirs), bool))
    guard = turn_guard.TurnGuard(turned)
    guard.range = (np.array([2]), np.array([-0.01]), np.array([0.01]))
    q_out = np.array([0.02, 0.02, 0.02])
    first = np.array([-0.6, -0.6, 0.52915])
    second = np.array([0.6, -0.6, 0.52915])  # another translation, the same turn out
    g1, _ = guard.command("OO", first, q_out)
    g2, _ = guard.command("OO", second, q_out)
    assert np.allclose(g1, first * [1, 1, -1])
    assert np.allclose(g2, second * [1, 1, -1])


def test_a_turn_past_the_workspace_is_turned_back_whatever_the_model_says(turned, monkeypatch):
    """Fewer than six dofs: where the goal's turn range is wider than the workspace's turns (the generated
    pegs whose short walls let the peg touch the bottom at any turn), a measured turn past the workspace's
    turns and a command turning further out get the turn reversed by at least ``TURN_BACK`` (the
    translation kept, the mode's spec too), even where the model calls every guarded direction bad;
    inside the workspace's turns, the command as planned. ``WORKSPACE_GUARD = False``: as planned."""
    import pfplan.executor as executor
    import pfplan.run_operators as run_operators
    import pfplan.turn_guard as turn_guard

    sol = solve(turned)
    name = "OO"
    out_turn = np.array([-0.6, -0.6, 0.2])
    out_turn = out_turn / np.linalg.norm(out_turn)
    back = np.array([out_turn[0], out_turn[1], -turn_guard.TURN_BACK])
    back = back / np.linalg.norm(back)
    monkeypatch.setattr(turned.space, "bad", lambda s: np.ones(len(turned.partition.dirs), bool))

    def executor_with():
        ops = run_operators.Operators.from_solution(turned, sol)
        ops.central[name] = out_turn
        ex = executor.Executor(turned, ops, "damping")
        monkeypatch.setattr(ex._turn_guard, "range", (np.array([2]), np.array([-1.0]), np.array([1.0])))
        monkeypatch.setattr(ex._turn_guard, "bound", (np.array([2]), np.array([-0.01]), np.array([0.01])))
        return ex

    q_past, q_in = np.array([0.02, 0.02, 0.02]), np.array([0.02, 0.02, 0.005])
    ex = executor_with()
    d = ex._command(name, q_past)
    assert np.allclose(d.direction, back) and np.allclose(d.spec.direction, back)
    assert np.array_equal(ex._command(name, q_in).direction, out_turn)
    lo = np.array([0.02, 0.02, -0.02])  # past the low side: the planned turn (positive) turns back already by 0.2
    up = ex._command(name, lo).direction
    assert up[2] > 0 and np.isclose(up[2] / np.linalg.norm(up[:2]), turn_guard.TURN_BACK / np.linalg.norm(out_turn[:2]))
    assert turn_guard.workspace_turns(turned)[0].tolist() == [2]
    monkeypatch.setattr(turn_guard, "WORKSPACE_GUARD", False)
    assert np.array_equal(executor_with()._command(name, q_past).direction, out_turn)


def test_a_direction_turning_out_past_the_workspace_is_replanned_without_its_set(turned, monkeypatch):
    """Past the workspace's turns, a planned direction that turns the part further out does not move it as the
    model has it: the executor re-plans from the state with that state's set forbidden (the run's forbidden
    map keeps it), once per state and direction; a direction turning back, or a turn inside the workspace's,
    is not re-planned."""
    import pfplan.executor as executor
    import pfplan.run_operators as run_operators

    sol = solve(turned)
    name = "OO"
    out_turn = np.array([-0.6, -0.6, 0.2]) / np.linalg.norm([0.6, 0.6, 0.2])
    asked = []

    def fake_plan(an, state, forbid=None):
        asked.append((state, {s: m.copy() for s, m in (forbid or {}).items()}))
        new = run_operators.Operators.from_solution(turned, sol)
        new.central[state] = np.array([-0.6, -0.6, -0.2]) / np.linalg.norm([0.6, 0.6, 0.2])
        return new

    ops = run_operators.Operators.from_solution(turned, sol)
    ops.central[name] = out_turn
    monkeypatch.setattr(ops.plan_memo, "operators", fake_plan)
    ex = executor.Executor(turned, ops, "damping")
    monkeypatch.setattr(ex._turn_guard, "range", (np.array([2]), np.array([-1.0]), np.array([1.0])))
    monkeypatch.setattr(ex._turn_guard, "bound", (np.array([2]), np.array([-0.01]), np.array([0.01])))
    mask = ops.masks[name].copy()
    ex._command(name, np.array([0.02, 0.02, 0.005]))  # inside the workspace's turns
    ex._command(name, np.array([0.02, 0.02, -0.02]))  # past the low side: the planned turn turns back
    assert asked == [] and ex.replans == 0
    d = ex._command(name, np.array([0.02, 0.02, 0.02]))
    assert [s for s, _ in asked] == [name] and np.array_equal(asked[0][1][name], mask)
    assert ex.replans == 1 and np.array_equal(ex._forbidden[name], mask)
    assert d.direction[2] < 0 and ex.ops.central[name][2] < 0  # the new plan's direction, turning back
    ex.ops.central[name] = out_turn  # the same direction met again: not re-planned again
    ex._command(name, np.array([0.02, 0.02, 0.02]))
    assert ex.replans == 1
