"""The Drake scene, its F/T sensor, trials and recordings (models/)."""

from __future__ import annotations

import base64
import re
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.systems.analysis import Simulator  # noqa: E402

from controllers.command import Command, constant_policy  # noqa: E402
from models.scene import build_scene, touching_parts  # noqa: E402
from models.trial import run_trial  # noqa: E402
from pfplan.geometry import scale_length  # noqa: E402
from pfplan.spec import load_task, task_from_dict  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "tasks"


@pytest.fixture(scope="module")
def corner():
    return load_task(TASKS / "block_corner_2d.yaml")


def _hold(task, q_d, duration=0.3, q0=None, offset_W=np.zeros(3)):
    """Simulate the bare scene with a fixed PD setpoint; return (scene, context)."""
    scene = build_scene(task, offset_W=offset_W)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q_d if q0 is None else q0)
    n = task.n
    scene.diagram.GetInputPort("desired_state").FixValue(ctx, np.concatenate([q_d, np.zeros(n)]))
    Simulator(scene.diagram, ctx).AdvanceTo(duration)
    return scene, ctx


def test_scene_builds_with_task_dofs(corner):
    scene = build_scene(corner)
    assert scene.joint_names == ("joint_x", "joint_y")
    assert scene.plant.num_positions() == 2 and scene.plant.num_actuators() == 2
    assert sorted(scene.environment_geometry.values()) == ["floor", "wall"]
    names = [p.get_name() for p in (scene.diagram.get_output_port(i) for i in range(scene.diagram.num_output_ports()))]
    for port in ("configuration", "velocity", "generalized_force", "true_generalized_force"):
        assert port in names


def test_free_part_reads_no_force(corner):
    scene, ctx = _hold(corner, np.array([0.10, 0.03]))
    f = scene.diagram.GetOutputPort("generalized_force").Eval(ctx)
    assert np.linalg.norm(f) < 1e-6
    assert touching_parts(scene, ctx) == []


def test_pd_push_on_floor_reads_upward_force(corner):
    # setpoint 0.5 mm below the floor: the servo (1e4 N/m) pushes down with about 5 N
    scene, ctx = _hold(corner, np.array([0.10, -0.0005]), q0=np.array([0.10, 0.0]))
    q = scene.diagram.GetOutputPort("configuration").Eval(ctx)
    f = scene.diagram.GetOutputPort("generalized_force").Eval(ctx)
    f_true = scene.diagram.GetOutputPort("true_generalized_force").Eval(ctx)
    expected = scene.gains.kp[1] * (-0.0005 - q[1]) * -1.0  # the servo's force, balanced by the floor
    assert f[1] > 0 and abs(f[0]) < 1e-3
    assert f[1] == pytest.approx(expected, rel=0.01)
    assert f == pytest.approx(f_true, abs=0.01 * expected)
    assert touching_parts(scene, ctx) == ["floor"]


def test_environment_offset_moves_the_contact(corner):
    # the setpoint y = 9 mm is free space for the nominal floor (top at 0), but 1 mm inside a
    # floor raised by 10 mm: the part rests on the shifted top and the servo presses ~10 N
    q_d = np.array([0.10, 0.009])
    scene, ctx = _hold(corner, q_d, q0=np.array([0.10, 0.012]))
    assert np.linalg.norm(scene.diagram.GetOutputPort("generalized_force").Eval(ctx)) < 1e-6
    scene, ctx = _hold(corner, q_d, q0=np.array([0.10, 0.012]), offset_W=np.array([0.0, 0.010, 0.0]))
    f = scene.diagram.GetOutputPort("generalized_force").Eval(ctx)
    q = scene.diagram.GetOutputPort("configuration").Eval(ctx)
    assert q[1] == pytest.approx(0.010, abs=5e-5)  # on the shifted floor top, 50 um of compliance
    assert f[1] == pytest.approx(scene.gains.kp[1] * (q[1] - q_d[1]), rel=0.01)
    assert touching_parts(scene, ctx) == ["floor"]


def test_rotational_dof_reads_torque_over_L(tmp_path):
    data = {
        "name": "block-xyrz", "dofs": ["x", "y", "rz"],
        "moving": {"name": "block", "shape": "box", "size": [0.04, 0.04, 0.04], "position": [0.02, 0.02, 0.0]},
        "environment": [{"name": "floor", "shape": "box", "size": [0.30, 0.05, 0.10],
                         "position": [0.12, -0.025, 0.0]}],
        "start": {"configuration": [0.10, 0.03, 0.0]}, "goal": {"contacts": ["floor"]},
        "uncertainty": {"position": [0.003, 0.003, 0.02], "force_magnitude": 0.5, "force_angle": 0.17},
    }
    task = task_from_dict(data)
    L = scale_length(task)
    scene, ctx = _hold(task, np.array([0.10, -0.0005, 0.0]), q0=np.array([0.10, 0.0, 0.0]), duration=0.5)
    f = scene.diagram.GetOutputPort("generalized_force").Eval(ctx)
    f_true = scene.diagram.GetOutputPort("true_generalized_force").Eval(ctx)
    # the floor pushes up at the bottom face, right of the part frame (its lower-left corner):
    # a positive torque about z, lever arm inside the face [0, 0.04] m
    assert f[1] > 1.0 and f[2] > 0
    assert 0.0 < f[2] * L / f[1] <= 0.04 + 1e-3
    # weld reaction (the F/T sensor) and the plant's contact results agree at rest
    assert f == pytest.approx(f_true, abs=0.02 * f[1])


def _fast(task, speed=0.04):
    """The task with a faster approach (same steady damping force s/A) to keep tests short."""
    c = task.control
    return replace(task, control=replace(c, speed=speed, admittance=c.admittance * speed / c.speed))


def test_trial_logs_and_contacts(corner):
    task = _fast(corner)
    c = task.control
    policy = constant_policy(Command.damping([0.0, -1.0], c.speed, c.admittance, state="aO"))
    log = run_trial(task, policy, "damping", [0.10, 0.01], duration=1.0, rng=np.random.default_rng(1),
                    ft_bias=[0.0, 1.0], ft_noise_std=0.05)
    from models.trial import LOG_PERIOD

    k = int(round(1.0 / LOG_PERIOD))
    assert len(log.t) == k and log.q.shape == (k, 2) and log.f_meas.shape == (k, 2)
    assert log.contacts == ["floor"]
    assert log.states[-1] == "aO" and np.allclose(log.directions[-1], [0.0, -1.0])
    # the law balances the *measured* force: s/A = f_true + bias
    assert log.f_true[-20:, 1].mean() == pytest.approx(c.speed / c.admittance - 1.0, rel=0.03)
    assert log.f_meas[-20:, 1].mean() == pytest.approx(c.speed / c.admittance, rel=0.03)
    assert np.std(log.f_meas[-20:, 1] - log.f_true[-20:, 1]) == pytest.approx(0.05, rel=0.5)
    assert log.real_time_factor > 0


def test_outcome_and_stop_fn_end_the_run(corner):
    policy = lambda t, q, f: Command.stop(outcome="success" if t > 0.1 else None)  # noqa: E731
    log = run_trial(corner, policy, "damping", [0.10, 0.03], duration=2.0)
    assert log.outcome == "success" and log.t[-1] < 0.2
    log = run_trial(corner, constant_policy(Command.stop()), "damping", [0.10, 0.03], duration=2.0,
                    stop_fn=lambda t, q, f: t >= 0.3)
    assert log.outcome == "stopped" and log.t[-1] == pytest.approx(0.3)
    assert np.allclose(log.q[-1], [0.10, 0.03], atol=1e-6)  # stop holds position


def _blobs(html: str) -> list[bytes]:
    return [base64.b64decode(m.group(1))
            for m in re.finditer(r'fetch\("data:[^;]*;base64,([A-Za-z0-9+/=]+)"\)', html)]


def test_recording_is_self_contained_with_animation(corner, tmp_path):
    task = _fast(corner)
    c = task.control
    policy = lambda t, q, f: Command.damping([-0.7071, -0.7071], c.speed, c.admittance,  # noqa: E731
                                             state="OO" if f[1] < 0.5 else "aA")
    path = tmp_path / "run.html"
    run_trial(task, policy, "damping", [0.10, 0.01], duration=0.8, record=path, state_names=["OO", "aA"])
    html = path.read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:200].lower()
    assert not re.search(r'<script[^>]+src=|<link[^>]+href="http', html)  # nothing fetched from the net
    blobs = _blobs(html)
    objects = {m.decode() for b in blobs if b"set_object" in b for m in re.findall(rb"/[\w/.-]+", b)[:1]}
    assert "/pfplan/arrow/shaft" in objects and "/pfplan/arrow/head" in objects
    for name in ("OO", "aA"):  # each state: a coloured cube and its name as a mesh
        assert f"/pfplan/state/{name}/cube" in objects and f"/pfplan/state/{name}/label" in objects
    assert any(o.startswith("/drake/visualizer/") and o.endswith("block") for o in objects)
    anim = [b for b in blobs if b"set_animation" in b]
    assert len(anim) == 1
    a = anim[0]
    for track in (b"/drake/visualizer/hand/block", b"/pfplan/arrow", b"/pfplan/state/aA"):
        assert track in a
    assert a.count(b"time") > 40  # keyframes over the 0.8 s run
    assert b"visible" in a


def test_six_dof_chain_matches_pose_from_q_and_all_shapes_build(tmp_path):
    from pfplan.kinematics import pose_from_q

    obj = tmp_path / "tet.obj"
    obj.write_text("v 0 0 0\nv 0.02 0 0\nv 0 0.02 0\nv 0 0 0.02\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    data = {
        "name": "shapes-6d", "dofs": ["x", "y", "z", "rx", "ry", "rz"],
        "moving": {"name": "peg", "shape": "cylinder", "size": [0.01, 0.04], "position": [0.0, 0.0, 0.02]},
        "environment": [
            {"name": "base", "shape": "box", "size": [0.2, 0.2, 0.02], "position": [0.0, 0.0, -0.01]},
            {"name": "wedge", "shape": "convex", "position": [0.05, 0.0, 0.0],
             "vertices": [[0, 0, 0], [0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]},
            {"name": "tet", "shape": "mesh", "file": str(obj), "position": [-0.05, 0.0, 0.0]},
        ],
        "start": {"configuration": [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]}, "goal": {"contacts": ["base"]},
        "uncertainty": {"position": [0.001] * 3 + [0.01] * 3, "force_magnitude": 0.5, "force_angle": 0.17},
    }
    task = task_from_dict(data, source=str(tmp_path / "t.yaml"))
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(tempfile, "tempdir", str(scratch))
        scene = build_scene(task, weld_sensor=True)
    assert list(scratch.iterdir()) == []  # convex and mesh shapes are held in memory: nothing left in /tmp
    assert scene.plant.num_positions() == 6
    assert sorted(scene.environment_geometry.values()) == ["base", "tet", "wedge"]
    ctx = scene.diagram.CreateDefaultContext()
    q = np.array([0.01, -0.02, 0.05, 0.3, -0.4, 0.5])
    scene.set_configuration(ctx, q)
    pc = scene.plant_context(ctx)
    X = scene.plant.EvalBodyPoseInWorld(pc, scene.plant.GetBodyByName("peg")).GetAsMatrix4()
    assert np.allclose(X, pose_from_q(task.dofs, q), atol=1e-12)
    assert np.allclose(scene.diagram.GetOutputPort("configuration").Eval(ctx), q)
    assert np.allclose(scene.diagram.GetOutputPort("generalized_force").Eval(ctx), 0.0)
    # the wrench → generalized force map is the rpy Jacobian of DESIGN §2, torques over L:
    # rz turns about e_z, ry about Rz e_y, rx about Rz Ry e_x (fixed axes, x then y then z)
    from pfplan.kinematics import rot_rpy

    tau_W, f_W = np.array([0.3, -0.2, 0.5]), np.array([1.0, 2.0, -3.0])
    Q = scene.sensor._map(scene.sensor.GetMyContextFromRoot(ctx), tau_W, f_W)
    rx, ry, rz = q[3:]
    axes = [rot_rpy(0, 0, rz) @ rot_rpy(0, ry, 0) @ [1, 0, 0], rot_rpy(0, 0, rz) @ [0, 1, 0], [0, 0, 1]]
    L = scale_length(task)
    assert np.allclose(Q[:3], f_W)
    assert np.allclose(Q[3:], [tau_W @ a / L for a in axes])
