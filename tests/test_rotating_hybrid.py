"""The run-time hybrid specs of rotating tasks up to three dofs (pfplan/rotating_hybrid.py, issue 8).

The plan's spec rescales the direction's part off the force basis to the full speed, so a direction mostly
in the basis turns far faster than planned; the run-time spec keeps the planned turn, rescales only the
translational remainder, leaves the rows' turns out and lets the turns (only) yield to the torque reading.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.bases import orthonormal_basis
from pfplan.rotating_hybrid import applies, hybrid_motion
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = str(ROOT / "tests" / "data" / "rotation" / "block_corner_rz.yaml")
TURN = (False, False, True)  #: x, y, rz


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _plan_motion(rows, d) -> np.ndarray:
    """The plan's hybrid motion (pfplan.control_specs.specs_for): the remainder rescaled to unit speed."""
    B = orthonormal_basis(rows, len(d))
    t = d - B.T @ (B @ d)
    return t / np.linalg.norm(t)


def test_peg_rz_006s_press_on_rim_and_wall_turns_as_planned_not_at_full_speed():
    """BENCHMARKS.md's trace: ``cdjmCD``'s direction (0.00, 0.99, 0.12) pressed on the rim and a wall. The
    plan's spec moves at (0.01, 0.33, 0.94), 0.94 of the speed about z; the run-time one turns at the
    planned 0.12 and, both translations being force-controlled, moves along nothing else."""
    rows = [_unit([0.03, 0.94, -0.33]), _unit([1.00, -0.03, 0.0])]
    d = _unit([0.0, 0.99, 0.12])
    assert _plan_motion(rows, d)[2] > 0.9  # the defect this module removes
    B, v = hybrid_motion(rows, d, TURN)
    assert B.shape == (2, 3) and np.allclose(B[:, 2], 0.0)
    assert v == pytest.approx([0.0, 0.0, d[2]], abs=1e-12)


def test_a_press_on_both_walls_keeps_moving_down_at_the_planned_translational_speed():
    """peg_hole_3dof's ``fgFG`` (both walls of the hole, normals ±x with opposite lever arms): the direction
    mostly along the walls' normals still moves down (-y) at its whole translational share, where the
    six-dof rule (no rescaling) commanded almost nothing and the part crept up the walls."""
    rows = [_unit([1.0, 0.0, 0.4]), _unit([-1.0, 0.0, 0.4])]
    d = _unit([0.8, -0.15, 0.3])
    B, v = hybrid_motion(rows, d, TURN)
    assert B.tolist() == [[1.0, 0.0, 0.0]]
    assert v[1] == pytest.approx(-np.hypot(d[0], d[1]))  # translation: down at |d_T|
    assert v[2] == pytest.approx(d[2]) and v[0] == 0.0


def test_two_contacts_on_one_wall_give_one_row_not_a_row_across_the_wall():
    """peg_hole_3dof's ``fgFG`` as planned: a corner and a face on the shoulder wall, their normals
    (-0.972, 0.023, 0.233) and (-1, 0, 0). Their translational parts are 1.3 degrees apart, and Gram-Schmidt
    made a second row along y that no contact pushes (``F_d`` along it moved the peg up the hole at
    ``k_f F_d``, 4 mm/s, out of the workspace: 24 of 100 hybrid trials); within U_phi = 0.15 rad of the
    first, the second row is dropped and the press goes down the wall at the translational share."""
    normals = [[-0.972, 0.023, 0.233], [-1.0, 0.0, 0.0]]
    d = np.array([0.535, -0.774, -0.338])
    B, _ = hybrid_motion(normals, d, TURN)
    assert len(B) == 2  # without the tolerance: a row across the wall
    B, v = hybrid_motion(normals, d, TURN, apart=0.15)
    assert len(B) == 1 and B[0] @ _unit([-1.0, 0.023, 0.0]) == pytest.approx(1.0)
    assert v[1] < -0.9 and v[2] == pytest.approx(d[2])


unit3 = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=300, deadline=None)
@given(rows=st.lists(unit3, min_size=0, max_size=3), d=unit3, which=st.integers(0, 2), apart=st.floats(0.0, 0.3))
def test_the_motion_never_turns_faster_than_planned_and_keeps_the_translational_speed(rows, d, which, apart):
    rot = tuple(i == which for i in range(3))
    d = _unit(d)
    B, v = hybrid_motion(np.array(rows).reshape(-1, 3), d, rot, apart)
    assert np.allclose(B[:, which], 0.0)  # the rows' turns left out
    assert np.allclose(B @ B.T, np.eye(len(B)), atol=1e-9)
    for r in rows:  # every row's translational part is within ``apart`` of the basis (dropped or kept)
        t = np.where(rot, 0.0, r)
        if np.linalg.norm(t) > 1e-9:
            t = t / np.linalg.norm(t)
            assert np.linalg.norm(t - B.T @ (B @ t)) <= max(np.sin(apart), 1e-6) + 1e-9
    assert np.allclose(B @ v, 0.0, atol=1e-9)  # the motion lies off the force rows
    assert v[which] == pytest.approx(d[which], abs=1e-12)  # the planned turn, never rescaled
    assert np.linalg.norm(v) <= 1.0 + 1e-9
    keep = np.array([i != which for i in range(3)])
    rest = d * keep - B.T @ (B @ (d * keep)) if len(B) else d * keep
    if np.linalg.norm(rest) > 1e-6:
        assert np.linalg.norm(v[keep]) == pytest.approx(np.linalg.norm(d[keep]), rel=1e-9)
        assert float(v @ rest) > 0.0  # along the remainder, not against it
    else:
        assert np.allclose(v[keep], 0.0)


def test_only_rotating_tasks_of_fewer_than_six_dofs_take_run_time_specs(monkeypatch):
    import pfplan.rotating_hybrid as rh

    def of(name):
        return SimpleNamespace(task=load_task(ROOT / "tasks" / name))

    assert applies(of("peg_hole_3dof.yaml")) and applies(of("peg_hole_ry.yaml"))
    for name in ("block_corner_2d.yaml", "peg_hole_2d.yaml", "block_corner_3d.yaml", "peg_hole_6dof.yaml"):
        assert not applies(of(name)), name
    monkeypatch.setattr(rh, "RUN_TIME_HYBRID", False)
    assert not applies(of("peg_hole_3dof.yaml"))


def test_the_executor_commands_every_planned_state_of_a_rotating_fixture_without_a_rescaled_turn():
    """On tests/data/rotation/block_corner_rz.yaml (x, y, rz) the executor's hybrid specs of every SOLGraph
    state: rows without turns, the planned turn, yielding to torques only. The plan's specs turn faster than
    planned in some of those states (checked here, so the test would fail on them)."""
    from conftest import analysis
    from pfplan.executor import Executor
    from pfplan.pipeline import solve
    from pfplan.plan_model import AccommodatingHybridSpec
    from pfplan.run_operators import Operators

    an = analysis(FIXTURE)
    ops = Operators.from_solution(an, solve(an))
    ex = Executor(an, ops, "hybrid")
    q_inside = np.asarray(an.task.start.configuration, dtype=float)
    q_inside[2] = 0.0  # a turn inside the goal's range: nothing held but the translations
    faster = 0
    for name, d in ops.central.items():
        spec = ex._command(name, q_inside).spec
        assert isinstance(spec, AccommodatingHybridSpec), name
        v = np.array(spec.velocity_direction)
        assert np.allclose(np.array(spec.force_basis).reshape(-1, 3)[:, 2], 0.0), name
        assert abs(v[2]) <= abs(d[2]) + 1e-9, name
        assert spec.held == (0, 1) and spec.admittance == an.task.control.admittance
        plan_v = np.array(ops.specs[name].hybrid.velocity_direction)
        faster += abs(plan_v[2]) > abs(d[2]) + 0.05
    assert faster > 0
    assert isinstance(Executor(an, ops, "damping")._command(next(iter(ops.central)), q_inside).spec,
                      type(ops.specs[next(iter(ops.central))].damping))


def test_the_controller_turn_yields_to_a_torque_and_the_translation_does_not():
    """The law's terms of a run-time spec (controllers/hybrid.py): a torque reading changes only the turn's
    velocity, by the admittance; a force off the rows changes nothing."""
    pytest.importorskip("pydrake")
    from controllers.hybrid import HybridController
    from controllers.command import constant_policy, Command
    from controllers.law import evaluate
    from pfplan.plan_model import AccommodatingHybridSpec

    spec = AccommodatingHybridSpec(((1.0, 0.0, 0.0),), 5.0, (0.0, -0.6, 0.3), 0.03, admittance=0.006, held=(0, 1))
    scales = np.array([1.0, 1.0, 0.02])
    ctl = HybridController(constant_policy(Command("hybrid", spec)), scales, np.ones(3), 0.03, force_gain=0.002)
    p = ctl.terms(spec)
    q = np.zeros(3)

    def velocity(f):
        _, state = evaluate(scales, 4e-3, p, q, q, np.asarray(f, float), np.asarray(f, float))
        return state[3:] * scales  # scaled

    base = velocity([5.0, 0.0, 0.0])  # the row's force at F_d: nothing from the force loop
    assert base == pytest.approx([0.0, -0.018, 0.009], abs=1e-12)
    assert velocity([5.0, 2.0, 0.0]) == pytest.approx(base, abs=1e-12)  # the translation does not yield
    assert velocity([5.0, 0.0, 0.5]) - base == pytest.approx([0.0, 0.0, 0.006 * 0.5], abs=1e-12)
