"""Six dofs (issue 9, the execution side): the two 6-dof task files, the trial draws in all six dofs,
the Drake hand chain x→y→z→rz→ry→rx, its F/T sensor with torques about all three axes, the three
control modes driven by a fixed command on the 6-dof peg, and the baselines without an analysis.

The planner does not plan 6-dof tasks yet (`pfplan plan` exits 4); these tests run the execution
side with hand-made commands, as tests/test_rotation_execution.py does with three dofs, and check
physical outcomes that a mishandled dof would change: the sign of a torque, the axis of a turn, a
lateral offset taken up by the chamfer, a force held along a normal with a torque component.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from pfplan.cli import main
from pfplan.fcl_scene import Scene
from pfplan.geometry import dof_scales
from pfplan.kinematics import point_jacobian, pose_from_q, rot_rpy
from pfplan.nominal import nominal_goal
from pfplan.spec import load_task
from pfplan.trials import draw_trial, environment_pose, rotation_centre, true_configuration

ROOT = Path(__file__).resolve().parents[1]
PEG = ROOT / "tasks" / "peg_hole_6dof.yaml"
CUBE = ROOT / "tasks" / "cube_corner_6dof.yaml"
HALF_PEG = 0.006  #: half the peg's width (m)
HALF_HOLE = 0.00615  #: half the hole's width (m): 0.15 mm clearance per side
TOP_FACE = 0.00715  #: where the rim's flat top begins, past the 1 mm chamfer (m)
FLOOR = -0.010  #: the hole's floor (m)


@pytest.fixture(scope="module")
def peg():
    return load_task(PEG)


# ----------------------------------------------------------------------------- the task files


@pytest.mark.parametrize("path", [PEG, CUBE], ids=lambda p: p.stem)
def test_six_dof_tasks_pass_check(path, capsys):
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "dofs        x y z rx ry rz" in out and "ok:" in out


def _dense(path: Path, tmp_path: Path) -> Path:
    """The task at ``path`` with ``planning.method: dense``, which refuses six dofs."""
    doc = yaml.safe_load(path.read_text())
    doc["planning"] = {"method": "dense"}
    out = tmp_path / path.name
    out.write_text(yaml.safe_dump(doc))
    return out


def test_plan_refuses_the_six_dof_peg_by_the_dense_method_with_exit_4(tmp_path, capsys):
    """Six dofs plan on demand (pfplan/on_demand/six_dof.py; the peg with its goal region, the cube:
    tests/test_six_dof_plan.py); the dense partition handles up to 3 dofs and says so in one line."""
    assert main(["plan", str(_dense(PEG, tmp_path))]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "planning.method: dense" in err[0] and "up to 3" in err[0], err


def test_the_peg_task_has_the_stated_clearance_chamfer_and_uncertainty(peg):
    """The hole's walls are where the comments say: the peg fits with 0.15 mm a side, not with 0.2;
    a turn of the peg past what the clearance allows at depth touches a wall; U ≥ 3 × clearance."""
    scene = Scene.from_task(peg)
    inside = np.array([[x, y, -0.005, 0, 0, 0] for x, y in [(0.00014, 0), (0, -0.00014), (0, 0)]])
    assert not scene.colliding_many(inside).any()
    assert scene.colliding_many(np.array([[0.00016, 0, -0.005, 0, 0, 0], [0, 0.00016, -0.005, 0, 0, 0]])).all()
    # the chamfer: at the top (z = 0) the hole is 1 mm wider a side than at depth 1 mm
    assert not scene.colliding_many(np.array([[TOP_FACE - HALF_PEG - 1e-5, 0, 1e-6, 0, 0, 0]]))[0]
    assert scene.colliding_many(np.array([[TOP_FACE - HALF_PEG - 1e-5, 0, -0.0005, 0, 0, 0]]))[0]
    # 0.15 mm over the 5 mm of the peg inside the hole: a turn of 0.04 rad about x or y touches a wall
    assert scene.colliding_many(np.array([[0, 0, -0.005, 0.04, 0, 0], [0, 0, -0.005, 0, 0.04, 0]])).all()
    clearance = 2 * (HALF_HOLE - HALF_PEG)
    U = np.asarray(peg.uncertainty.position)
    assert np.all(U[:3] >= 3 * clearance) and np.allclose(U[3:], np.radians(1.0), rtol=0.01)
    assert peg.friction == 0.3


def test_nominal_goal_is_the_first_contact_along_the_insertion():
    """Without an analysis, the baselines' goal: the peg on the hole's floor, the cube in the corner."""
    for path, goal, e in ((PEG, [0, 0, FLOOR, 0, 0, 0], [0, 0, -1, 0, 0, 0]),
                          (CUBE, [0, 0, 0, 0, 0, 0], -np.r_[np.ones(3), np.zeros(3)] / np.sqrt(3))):
        task = load_task(path)
        q, d = nominal_goal(task)
        assert np.allclose(d, e, atol=1e-12) and np.allclose(q, goal, atol=2e-6)
        scene = Scene.from_task(task)
        assert not scene.colliding_many(q[None])[0]
        assert scene.colliding_many((q + 3e-6 * d / dof_scales(task))[None])[0]


# ----------------------------------------------------------------------------- the trial's draws


def test_trial_draws_cover_all_six_dofs_inside_U(peg):
    U = np.asarray(peg.uncertainty.position)
    draws = [draw_trial(peg, 5, i) for i in range(300)]
    assert all(np.array_equal(a.offset, b.offset) for a, b in zip(draws, [draw_trial(peg, 5, i) for i in range(300)]))
    offs = np.array([d.offset for d in draws])
    assert np.all(np.abs(offs) <= U)
    assert np.all(offs.max(axis=0) > 0.8 * U) and np.all(offs.min(axis=0) < -0.8 * U)
    for d in draws[:20]:
        R = d.X_WE[:3, :3]
        assert np.allclose(R, rot_rpy(*d.offset[3:]), atol=1e-15)
        c = rotation_centre(peg)
        assert np.allclose(d.X_WE[:3, 3], d.offset[:3] + c - R @ c, atol=1e-15)


def test_measured_minus_true_configuration_is_the_offset_to_second_order(peg):
    """With three rotations the errors do not add exactly (the turns do not commute); at the
    rotation centre the difference is the offset to second order in the angles."""
    c = rotation_centre(peg)
    for i in range(10):
        d = draw_trial(peg, 2, i)
        q_hat = np.r_[c + d.offset[:3], 0.02, -0.03, 0.01]
        err = q_hat - true_configuration(peg, q_hat, d.X_WE)
        assert np.allclose(err[:3], d.offset[:3], atol=1e-12)
        assert np.allclose(err[3:], d.offset[3:], atol=2 * 0.04 * 0.0175)
        assert np.linalg.norm(err[3:] - d.offset[3:]) < 0.2 * np.linalg.norm(d.offset[3:])


# ----------------------------------------------------------------------------- Drake


@pytest.fixture(scope="module")
def sim():
    pytest.importorskip("pydrake")
    from models.scene import build_scene
    from models.trial import run_trial

    return build_scene, run_trial


def test_the_chain_places_the_part_at_pose_from_q_with_the_six_joints(peg, sim):
    build_scene, _ = sim
    scene = build_scene(peg)
    assert scene.joint_names == tuple(f"joint_{d}" for d in peg.dofs)
    ctx = scene.diagram.CreateDefaultContext()
    pc = scene.plant_context(ctx)
    body = scene.plant.GetBodyByName("peg")
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = np.r_[rng.uniform(-0.01, 0.01, 3), rng.uniform(-0.8, 0.8, 3)]
        scene.set_configuration(ctx, q)
        X = scene.plant.EvalBodyPoseInWorld(pc, body).GetAsMatrix4()
        assert np.allclose(X, pose_from_q(peg.dofs, q), atol=1e-12)


def test_drake_environment_sits_where_the_true_configuration_says(peg, sim):
    """The peg at the measured q̂ in Drake's turned and shifted hole penetrates the floor and a wall as
    FCL says it does at the true configuration in the nominal hole."""
    build_scene, _ = sim
    offset = np.array([0.0006, -0.0004, 0.0003, 0.012, -0.015, 0.017])
    X_WE = environment_pose(peg, offset)
    q_true = np.array([0.0, 0.0, FLOOR + 0.0002, 0.0, 0.06, 0.0])  # the +x edge 0.16 mm into the floor
    from pfplan.trials import configuration_of_pose

    q_hat = configuration_of_pose(peg.dofs, X_WE @ pose_from_q(peg.dofs, q_true))
    assert np.allclose(true_configuration(peg, q_hat, X_WE), q_true, atol=1e-12)
    names = [p.name for p in peg.environment]
    fcl_depth = dict(zip(names, Scene.from_task(peg).penetration_many(q_true[None])[0]))
    scene = build_scene(peg, X_WE=X_WE)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q_hat)
    query = scene.plant.get_geometry_query_input_port().Eval(scene.plant_context(ctx))
    depth = dict.fromkeys(names, 0.0)
    for pair in query.ComputePointPairPenetration():
        other = pair.id_B if pair.id_A == scene.moving_geometry else pair.id_A
        name = scene.environment_geometry[other]
        depth[name] = max(depth[name], pair.depth)
    expected = HALF_PEG * np.sin(0.06) - 0.0002
    assert fcl_depth["floor"] == pytest.approx(expected, abs=2e-6)
    assert depth["floor"] == pytest.approx(fcl_depth["floor"], abs=2e-6)
    # the turn (0.6 mm over the peg's 10 mm inside the hole) also leans it into the east wall
    assert depth["east"] > 1e-4 and depth["east"] == pytest.approx(fcl_depth["east"], abs=2e-6)
    assert depth["west"] == depth["north"] == depth["south"] == 0.0
    # at q̂ in the nominal hole the peg would be elsewhere: the offset matters
    assert abs(Scene.from_task(peg).penetration_many(q_hat[None])[0].max() - depth["floor"]) > 5e-5


def _press(peg, sim, q0, down=0.0005, duration=0.4, delta=None):
    """Hold the servos' setpoint ``down`` below ``q0`` (or ``q0 + delta``; no controller): the settled
    readings."""
    from pydrake.systems.analysis import Simulator

    build_scene, _ = sim
    import dataclasses

    task = dataclasses.replace(peg, friction=0.0)
    scene = build_scene(task)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q0)
    q_d = np.asarray(q0, float) + ([0, 0, -down, 0, 0, 0] if delta is None else np.asarray(delta, float))
    scene.diagram.GetInputPort("desired_state").FixValue(ctx, np.r_[q_d, np.zeros(6)])
    Simulator(scene.diagram, ctx).AdvanceTo(duration)
    out = {k: scene.diagram.GetOutputPort(k).Eval(ctx).copy()
           for k in ("configuration", "generalized_force", "true_generalized_force")}
    return task, out


@pytest.mark.parametrize("side", ["east", "west", "north", "south"])
def test_pressing_on_a_rim_reads_a_push_up_and_the_torque_of_its_generalized_normal(peg, sim, side):
    """The peg 2.5 mm off the hole's centre towards one side is pressed down on that side's rim (the
    flat top past the chamfer, 7.15 mm out). The reading pushes along +z (and a little towards the
hole), with the torque Jᵀn gives
    a contact on that rim: about y for east/west, about x for north/south, of opposite signs across
    the hole; its lever (torque / force) lies on the rim under the peg."""
    u = {"east": (1, 0), "west": (-1, 0), "north": (0, 1), "south": (0, -1)}[side]
    off = 0.0025
    q0 = np.array([u[0] * off, u[1] * off, 0.0, 0.0, 0.0, 0.0])
    task, out = _press(peg, sim, q0)
    q, f, f_true = out["configuration"], out["generalized_force"], out["true_generalized_force"]
    assert f[2] > 2.0
    # the compliant peg sinks 0.2 mm onto the rim's inner edge, whose chamfer pushes it towards the hole
    across = f[0] if u[0] else f[1]
    assert np.sign(across) == -(u[0] or u[1]) and abs(across) < 0.15 * f[2]
    assert abs(f[1] if u[0] else f[0]) < 1e-3 * f[2]
    assert f == pytest.approx(f_true, abs=0.01 * f[2])
    # the generalized normal of a contact on the rim at the peg's edge, and at the rim's inner edge
    L = dof_scales(task)[3]
    normals = []
    for reach in (HALF_PEG, TOP_FACE - off):
        p_M = np.array([u[0] * reach, u[1] * reach, 0.0])
        X = pose_from_q(task.dofs, q)
        n = point_jacobian(task.dofs, q, X[:3, :3] @ p_M + X[:3, 3]).T @ [0, 0, 1] / dof_scales(task)
        normals.append(n)
    turn = 4 if u[0] else 3  # ry for east/west, rx for north/south
    other = 3 if u[0] else 4
    sign = -u[0] if u[0] else u[1]  # Jᵀn: −x for a contact at +x about y, +y about x
    assert all(np.sign(n[turn]) == sign for n in normals)
    assert np.sign(f[turn]) == sign and abs(f[turn]) > 0.2 * f[2]
    assert abs(f[other]) < 0.05 * abs(f[turn]) and abs(f[5]) < 0.05 * abs(f[turn])
    lever = abs(f[turn]) * L / f[2]
    assert TOP_FACE - off - 2e-4 < lever < HALF_PEG + 1e-4
    # the torque turned the compliant servo the way it pushes (the pressed side up)
    assert np.sign(q[turn]) == sign


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_twist_in_the_hole_reads_the_walls_torque_about_z(peg, sim, sign):
    """Inside the hole, the servos' setpoint turned 0.05 rad about z: the square peg turns until its
    four corners meet the walls (at about 0.025 rad for 0.15 mm a side), sink into them (the compliant
    contact) and stop short of the setpoint.
    The walls' torque about z opposes the twist and balances the servo's; the corners' forces cancel."""
    from models.servo import servo_gains

    q0 = np.array([0.0, 0.0, -0.005, 0.0, 0.0, 0.0])
    task, out = _press(peg, sim, q0, delta=[0, 0, 0, 0, 0, sign * 0.05])
    q, f = out["configuration"], out["generalized_force"]
    assert 0.025 < sign * q[5] < 0.048  # blocked by the (compliant) walls, short of 0.05
    L = dof_scales(task)[5]
    servo = servo_gains(task).kp[5] * (sign * 0.05 - q[5]) / L  # the servo's push, scaled N
    assert np.sign(f[5]) == -sign and f[5] == pytest.approx(-servo, rel=0.05)
    assert np.abs(f[:5]).max() < 0.05 * abs(f[5])
    assert f == pytest.approx(out["true_generalized_force"], abs=0.01 * abs(f[5]))


@pytest.mark.parametrize("axis", ["rx", "ry", "rz"])
def test_damping_turns_the_peg_in_free_space_about_the_commanded_axis(peg, sim, axis):
    """A damping command along one rotational dof, 2 mm above the hole: the peg turns about that
    axis at s/L rad/s, the other five dofs stay, and nothing is felt."""
    _, run_trial = sim
    from controllers.command import Command, constant_policy

    c = peg.control
    i = peg.dofs.index(axis)
    speed = 0.003  # 0.2 rad/s at L = 15 mm
    direction = np.eye(6)[i]
    log = run_trial(peg, constant_policy(Command.damping(direction, speed, c.admittance)), "damping",
                    np.array([0, 0, 0.002, 0, 0, 0]), duration=0.3)
    assert log.fault is None and log.contacts == []
    late = log.t > 0.1
    rate = np.polyfit(log.t[late], log.q[late, i], 1)[0]
    assert rate == pytest.approx(speed / dof_scales(peg)[i], rel=0.05)
    others = np.delete(log.q[-1], i) - [0, 0, 0.002, 0, 0]
    assert np.abs(others).max() < 1e-4 * max(1.0, abs(log.q[-1, i]))
    assert np.abs(log.f_true).max() == 0.0 and np.abs(log.f_meas).max() < 0.05


def _offset_hole(peg):
    offset = np.array([0.0008, -0.0006, 0.0003, 0.010, -0.012, 0.015])
    return offset, environment_pose(peg, offset)


@pytest.mark.parametrize("mode", ["stiffness", "damping"])
def test_pressing_down_on_the_chamfer_takes_up_a_lateral_offset(peg, sim, mode):
    """The hole 0.8 mm and −0.6 mm off (and turned about 1° about each axis); the peg starts over the
    nominal hole and is commanded straight down. The chamfer pushes it across: it ends on the floor
    of the true hole, its measured x, y moved by the offset, and turned with the hole enough to fit."""
    _, run_trial = sim
    from controllers.command import Command, constant_policy

    c = peg.control
    offset, X_WE = _offset_hole(peg)
    down = np.array([0, 0, -1.0, 0, 0, 0])
    cmd = (Command.stiffness(down, c.stiffness, c.lead) if mode == "stiffness"
           else Command.damping(down, c.speed, c.admittance))
    log = run_trial(peg, constant_policy(cmd), mode, np.array([0, 0, 0.002, 0, 0, 0]), X_WE=X_WE, duration=2.0)
    assert log.fault is None
    q_true = true_configuration(peg, log.q[-1], X_WE)
    assert "floor" in log.contacts
    assert q_true[2] == pytest.approx(FLOOR, abs=3e-4)
    assert np.abs(q_true[:2]).max() < HALF_HOLE - HALF_PEG + 1e-4  # inside the true hole
    assert np.abs(log.q[-1, :2] - offset[:2]).max() < 2.5e-4  # the measured pose took up the offset
    # each of the peg's turns relative to the hole leaves it within the clearance over the depth
    assert np.abs(q_true[3:5]).max() < 0.04


def test_hybrid_holds_the_force_along_a_normal_with_a_torque_component(peg, sim):
    """In the hole, turned 0.01 rad about y so that its +x bottom edge is lowest: force control along
    that edge's generalized normal on the floor (a torque about y of 0.4 of it) holds F_d along it;
    the part settles, having moved mostly along the normal (into the compliant contact)."""
    _, run_trial = sim
    from controllers.command import Command, constant_policy

    c = peg.control
    q0 = np.array([0.0, 0.0, FLOOR + 0.00002 + HALF_PEG * np.sin(0.01), 0.0, 0.01, 0.0])
    X = pose_from_q(peg.dofs, q0)
    n = np.zeros(6)
    for y in (-HALF_PEG, HALF_PEG):  # the edge: its two corners
        p_W = X[:3, :3] @ [HALF_PEG, y, 0.0] + X[:3, 3]
        n += point_jacobian(peg.dofs, q0, p_W).T @ [0, 0, 1] / dof_scales(peg)
    n /= np.linalg.norm(n)
    assert n[4] < -0.3 and abs(n[3]) < 1e-9
    log = run_trial(peg, constant_policy(Command.hybrid([n], c.force, -n, c.speed)), "hybrid", q0, duration=1.0)
    assert log.fault is None and log.contacts == ["floor"]
    f = log.f_meas[-10:].mean(axis=0)
    assert f @ n == pytest.approx(c.force, rel=0.05)
    assert f[4] < -0.2 * f[2] < 0  # the floor's push at the +x edge turns the peg back
    assert np.ptp(log.q[-20:], axis=0).max() < 2e-5
    # it moved mostly along n, into the compliant contact, down and turning further; across n the
    # stiff servo yields only to the part of the contact force off n (the patch spreads in from the edge)
    dq = (log.q[-1] - q0) * dof_scales(peg)
    assert dq @ n < -3e-5 and np.linalg.norm(dq - (dq @ n) * n) < 0.5 * abs(dq @ n)
    assert log.q[-1, 4] > 0.01


def test_the_spiral_baseline_runs_on_the_six_dof_peg(peg, sim):
    """No analysis: the goal and the insertion from the geometry. A trial whose offset puts the hole
    0.9 mm off in y succeeds, on the true floor."""
    from models.baselines import BaselineTarget, run_spiral

    target = BaselineTarget.of(peg)
    draw = draw_trial(peg, 1, 0)
    assert abs(draw.offset[1]) > 0.8e-3
    rec = run_spiral(target, draw)
    assert rec["success"], rec["reason"]
    assert "floor" in rec["contacts"] and rec["phase"] in ("insert", "descend")


@pytest.mark.parametrize("path", [PEG, CUBE], ids=lambda p: p.stem)
def test_the_admittance_loop_stays_stable_about_every_axis(path):
    """The F/T reading carries the part's inertial load; with the damping mode's admittance the loop
    gain A·Kd·m_part/M stays below 1 about the rotations too (scaled coordinates), for the peg's
    L = 15 mm and the cube's 69 mm."""
    pytest.importorskip("pydrake")
    from models.servo import admittance_loop_gain, servo_gains

    task = load_task(path)
    g = admittance_loop_gain(task, task.control.admittance)
    assert g.shape == (6,) and np.all(g < 1.0)
    # the rotational servo is as stiff, in N per metre of arc, as the translational one
    s = servo_gains(task, "stiffness")
    L = dof_scales(task)[3]
    assert np.allclose(s.kp[3:] / L ** 2, s.kp[:3]) and np.allclose(s.kp[:3], task.control.stiffness)


def test_compare_runs_the_baselines_alone_on_a_task_the_planner_refuses(tmp_path, capsys):
    """`pfplan compare --modes spiral,position` on the 6-dof peg under the dense method (which refuses six
    dofs): no analysis, the baselines on the task's geometry, the usual document; a planner mode among them
    is refused (exit 4) with the hint."""
    pytest.importorskip("pydrake")
    import json

    out = tmp_path / "cmp.json"
    refused = _dense(PEG, tmp_path)
    assert main(["compare", str(refused), "--modes", "spiral,position", "--trials", "1", "--seed", "1", "--jobs", "1",
                 "--json", str(out), "--quiet"]) == 0
    doc = json.loads(out.read_text())
    rows = {r["mode"]: r for r in doc["rows"]}
    assert set(rows) == {"spiral", "position"} and doc["no_plan"] == []
    assert rows["spiral"]["successes"] == 1  # trial 0 of seed 1: the spiral finds the hole 0.9 mm off
    capsys.readouterr()
    assert main(["compare", str(refused), "--modes", "damping,spiral", "--trials", "1", "--quiet"]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--modes position,spiral runs the baselines alone" in err[0]
