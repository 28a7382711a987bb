"""Execution with rotational dofs (issue 8, item 5): the rotated environment of a trial, the F/T
sensor's torques, the three control modes turning the part in contact, and a replay that shows it.

The fixtures are tests/data/rotation/peg_slot_rz.yaml (x, y, rz) and peg_slot_ry.yaml (x, z, ry):
the IndustReal rectangular 8 mm peg (7.964 mm wide) above an 8.1444 mm slot, part frame at the
peg's bottom centre. Both are the same picture in their own plane, so every test runs on each:
index 1 is "up" (y or z), index 2 the turn, and a positive turn lowers the corner ``CORNER_M``.
"""

from __future__ import annotations

import base64
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.systems.analysis import Simulator  # noqa: E402

from controllers.command import Command, constant_policy  # noqa: E402
from models.scene import build_scene  # noqa: E402
from models.servo import admittance_loop_gain  # noqa: E402
from models.trial import run_trial  # noqa: E402
from pfplan.fcl_scene import Scene  # noqa: E402
from pfplan.geometry import dof_scales  # noqa: E402
from pfplan.kinematics import point_jacobian, pose_from_q  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.trials import configuration_of_pose, draw_trial, environment_pose, true_configuration  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "rotation"
WIDTH = 0.007964  #: the peg's width across the slot (m)
#: per fixture: the peg's corner (part frame) that a positive turn lowers, and the world "up"
CORNER_M = {"rz": np.array([-WIDTH / 2, 0.0, 0.0]), "ry": np.array([WIDTH / 2, 0.0, 0.0])}
UP_W = {"rz": np.array([0.0, 1.0, 0.0]), "ry": np.array([0.0, 0.0, 1.0])}
DOWN = np.array([0.0, -1.0, 0.0])  #: in task dofs: (x, up, turn)
#: above the top of the right-hand block, which spans x in [4.07, 24.07] mm with its top at 0
OVER_BLOCK = 0.010
#: the side of the slot the end-to-end run starts on: the mirror image in ry, whose positive turn
#: leans the peg's top towards +x where rz's leans it towards −x
SIDE = {"rz": 1.0, "ry": -1.0}


@pytest.fixture(scope="module", params=["rz", "ry"])
def fixture(request):
    return request.param, load_task(DATA / f"peg_slot_{request.param}.yaml")


def _tilted(theta: float, gap: float, x: float = OVER_BLOCK) -> np.ndarray:
    """The configuration with the peg turned by ``theta`` and its low corner ``gap`` above y (z) = 0."""
    return np.array([x, gap + WIDTH / 2 * np.sin(theta), theta])


def _corner_normal(which: str, task, q: np.ndarray) -> np.ndarray:
    """The generalized normal ``Jᵀn`` (scaled, not unit) of the low corner on a face whose normal is up."""
    X = pose_from_q(task.dofs, q)
    p_W = X[:3, :3] @ CORNER_M[which] + X[:3, 3]
    return point_jacobian(task.dofs, q, p_W).T @ UP_W[which] / dof_scales(task)


# ----------------------------------------------------------------------------- the trial's environment


def test_rotational_offsets_are_drawn_inside_U_reproducibly(fixture):
    _, task = fixture
    U = np.asarray(task.uncertainty.position)
    a = [draw_trial(task, 3, i) for i in range(300)]
    b = [draw_trial(task, 3, i) for i in range(300)]
    assert all(np.array_equal(x.offset, y.offset) and np.array_equal(x.X_WE, y.X_WE)
               and np.array_equal(x.q0, y.q0) for x, y in zip(a, b))
    offs = np.array([d.offset for d in a])
    assert np.all(np.abs(offs) <= U) and np.all(offs.max(axis=0) > 0.8 * U) and np.all(offs.min(axis=0) < -0.8 * U)
    starts = np.array([d.q0 for d in a]) - task.start.configuration
    spread = np.asarray(task.start.spread)
    assert np.all(np.abs(starts) <= spread) and np.all(np.abs(starts).max(axis=0) > 0.8 * spread)


def test_measured_minus_true_configuration_is_the_offset_at_the_rotation_centre(fixture):
    which, task = fixture
    offset = np.array([0.0004, -0.0003, 0.015])
    X_WE = environment_pose(task, offset)
    # the workspace's centre is the slot's mouth, where the part frame sits at (0, 0, 0) + t
    q_hat = np.array([offset[0], offset[1], 0.3])
    assert np.allclose(q_hat - true_configuration(task, q_hat, X_WE), offset, atol=1e-12)
    # elsewhere the turn's error is exact and the translation's differs by at most |phi| * r
    for q_hat in ([0.010, 0.004, -0.1], [-0.012, -0.009, 0.2]):
        err = np.asarray(q_hat) - true_configuration(task, q_hat, X_WE)
        r = np.linalg.norm(np.asarray(q_hat[:2]) - offset[:2])
        assert err[2] == pytest.approx(offset[2], abs=1e-12)
        assert np.linalg.norm(err[:2] - offset[:2]) <= abs(offset[2]) * r * (1 + 1e-9)
    # and the pose maps invert each other
    q = np.array([0.003, -0.002, 0.07])
    assert np.allclose(configuration_of_pose(task.dofs, pose_from_q(task.dofs, q)), q, atol=1e-14)


def test_drake_environment_sits_where_the_true_configuration_says(fixture):
    """The part at measured q̂ in Drake's displaced environment penetrates the blocks as FCL says
    it does at the true configuration in the nominal one."""
    which, task = fixture
    offset = np.array([0.0003, 0.0002, 0.0175])
    X_WE = environment_pose(task, offset)
    q_true = _tilted(0.05, -0.0002)  # the low corner 0.2 mm into the block's top
    q_hat = configuration_of_pose(task.dofs, X_WE @ pose_from_q(task.dofs, q_true))
    assert np.allclose(true_configuration(task, q_hat, X_WE), q_true, atol=1e-12)
    fcl_depth = Scene.from_task(task).penetration_many(q_true[None])[0]
    scene = build_scene(task, X_WE=X_WE)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q_hat)
    query = scene.plant.get_geometry_query_input_port().Eval(scene.plant_context(ctx))
    depth = {name: 0.0 for name in scene.environment_geometry.values()}
    for pair in query.ComputePointPairPenetration():
        other = pair.id_B if pair.id_A == scene.moving_geometry else pair.id_A
        depth[scene.environment_geometry[other]] = max(depth[scene.environment_geometry[other]], pair.depth)
    names = [p.name for p in task.environment]
    assert depth["right"] == pytest.approx(fcl_depth[names.index("right")], abs=1e-6)
    assert depth["right"] == pytest.approx(0.0002, abs=2e-5)
    assert depth["left"] == depth["bottom"] == 0.0
    # without the displacement the same q̂ would be 0.2 mm + t_up + lever·phi deeper or shallower
    assert abs(np.max(Scene.from_task(task).penetration_many(q_hat[None])[0]) - depth["right"]) > 2e-5


def test_a_peg_pressed_on_a_turned_block_lies_flat_on_it(fixture):
    """The damper turns the peg flat on the block's top; the block is turned by the trial's offset,
    so the measured turn ends at the offset's and the true one at zero."""
    _, task = fixture
    c = task.control
    offset = np.array([0.0003, -0.0002, 0.0175])
    X_WE = environment_pose(task, offset)
    q0 = _tilted(0.1, 0.0015)
    log = run_trial(task, constant_policy(Command.damping(DOWN, c.speed, c.admittance)), "damping", q0,
                    X_WE=X_WE, duration=2.0)
    assert log.fault is None and np.allclose(log.X_WE, X_WE)
    assert log.q[-1, 2] == pytest.approx(offset[2], abs=0.003)
    assert true_configuration(task, log.q[-1], X_WE)[2] == pytest.approx(0.0, abs=0.003)
    assert log.contacts == ["right"]


# ----------------------------------------------------------------------------- the F/T sensor


def test_sensor_axes_are_the_hand_chains_jacobian():
    """The sensor's wrench → dof map (:func:`models.ft_sensor.dof_axes_W`) is Drake's spatial
    velocity Jacobian of the part on the six-joint chain, at random poses."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from models.ft_sensor import dof_axes_W
    from pfplan.spec import task_from_dict

    dofs = ["z", "rx", "x", "rz", "y", "ry"]  # an order unlike the chain's
    task = task_from_dict({
        "name": "six", "dofs": dofs,
        "moving": {"name": "peg", "shape": "box", "size": [0.01, 0.01, 0.03], "position": [0.0, 0.0, 0.015]},
        "environment": [{"name": "base", "shape": "box", "size": [0.2, 0.2, 0.02], "position": [0, 0, -0.05]}],
        "start": {"configuration": [0.0] * 6}, "goal": {"contacts": ["base"]},
        "uncertainty": {"position": [0.001] * 6, "force_magnitude": 0.5, "force_angle": 0.17}})
    scene = build_scene(task)
    ctx = scene.diagram.CreateDefaultContext()
    pc = scene.plant_context(ctx)
    rng = np.random.default_rng(4)
    rot = np.array(task.rotational)
    for _ in range(5):
        q = np.where(rot, rng.uniform(-1.2, 1.2, 6), rng.uniform(-0.05, 0.05, 6))
        scene.set_configuration(ctx, q)
        J = scene.plant.CalcJacobianSpatialVelocity(pc, JacobianWrtVariable.kV,
                                                    scene.plant.GetBodyByName("peg").body_frame(), np.zeros(3),
                                                    scene.plant.world_frame(), scene.plant.world_frame())
        tau_W, f_W = rng.normal(size=3), rng.normal(size=3)
        drake = (J.T @ np.concatenate([tau_W, f_W]))[scene.perm]
        axes = dof_axes_W(task.dofs, q)
        assert np.allclose(np.where(rot, axes @ tau_W, axes @ f_W), drake, atol=1e-12)


def test_ft_sensor_reports_the_generalized_force_with_its_torque(fixture):
    """A tilted peg held by a fixed setpoint 0.5 mm below a flat top: one corner bears on it. The
    reading is Jᵀn·|f| of the corner (DESIGN.md §2, scaled), the torque's lever within the contact
    patch of the compliant part (about 1 mm here), and the plant's contact results agree."""
    which, task = fixture
    task = replace(task, friction=0.0)
    q0 = _tilted(0.2, 0.0)
    scene = build_scene(task)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q0)
    scene.diagram.GetInputPort("desired_state").FixValue(ctx, np.concatenate([q0 + [0, -0.0005, 0], np.zeros(3)]))
    Simulator(scene.diagram, ctx).AdvanceTo(0.5)
    q = scene.diagram.GetOutputPort("configuration").Eval(ctx)
    f = scene.diagram.GetOutputPort("generalized_force").Eval(ctx)
    f_true = scene.diagram.GetOutputPort("true_generalized_force").Eval(ctx)
    predicted = _corner_normal(which, task, q) * f[1]  # |f| = the normal force, along "up"
    assert f[1] > 1.0 and abs(f[0]) < 1e-3 * f[1]
    assert f == pytest.approx(f_true, abs=0.005 * f[1])
    assert predicted[2] < 0 and f[2] < 0  # the floor's push at the low corner turns the peg back
    L = dof_scales(task)[2]
    lever, corner_lever = -f[2] * L / f[1], -predicted[2] * L / f[1]
    assert corner_lever - 0.0015 < lever <= corner_lever + 1e-4


# ----------------------------------------------------------------------------- the modes, in contact


def _settled(log, last: int = 10) -> np.ndarray:
    assert log.fault is None, log.fault
    assert np.all(np.isfinite(log.q)) and np.all(np.isfinite(log.f_true))
    return log.f_meas[-last:].mean(axis=0)


def test_rotational_loop_gain_is_below_one(fixture):
    _, task = fixture
    g = admittance_loop_gain(task, task.control.admittance)
    assert np.all(g < 1.0) and g[2] <= g[0] + 1e-12


def test_damping_turns_a_tilted_peg_flat_with_the_steady_push(fixture):
    """Pushed straight down on a corner, the damper accommodates the torque: the peg turns flat
    and the steady reading is s/A along "up" with no torque left."""
    _, task = fixture
    c = task.control
    log = run_trial(task, constant_policy(Command.damping(DOWN, c.speed, c.admittance)), "damping",
                    _tilted(0.1, 0.001), duration=2.0)
    f = _settled(log)
    assert abs(log.q[-1, 2]) < 0.005
    assert f[1] == pytest.approx(c.speed / c.admittance, rel=0.03)
    assert abs(f[2]) < 0.01 * f[1] and abs(f[0]) < 0.02 * f[1]


def test_stiffness_presses_with_K_times_lead_in_scaled_norm_torque_included(fixture):
    """The setpoint's lead is bounded by ℓ (scaled norm), so the reading's scaled norm, torque over
    L included, is K·ℓ in contact; the peg turns towards flat on the way."""
    _, task = fixture
    c = task.control
    log = run_trial(task, constant_policy(Command.stiffness(DOWN, c.stiffness, c.lead)), "stiffness",
                    _tilted(0.1, 0.001), duration=2.0)
    _settled(log)
    contact = np.linalg.norm(log.f_true, axis=1) > 1.0
    norms = np.linalg.norm(log.f_meas[contact][5:], axis=1)
    assert np.all(np.abs(norms - c.stiffness * c.lead) < 0.03 * c.stiffness * c.lead)
    torque_share = np.abs(log.f_meas[contact][5:15, 2]) / norms[:10]
    assert np.all(torque_share > 0.05)  # early on the torque is a real part of that norm
    assert log.q[-1, 2] < 0.02


def test_hybrid_holds_the_force_along_a_normal_with_a_torque_component(fixture):
    """Force control along the corner's generalized normal (its torque component about 0.19):
    the reading along it settles at F_d and the peg stays put."""
    which, task = fixture
    c = task.control
    q0 = _tilted(0.2, 0.0002)
    n = _corner_normal(which, task, q0)
    n /= np.linalg.norm(n)
    assert abs(n[2]) > 0.15
    log = run_trial(task, constant_policy(Command.hybrid([n], c.force, -n, c.speed)), "hybrid", q0, duration=1.5)
    f = _settled(log)
    assert f @ n == pytest.approx(c.force, rel=0.03)
    assert np.ptp(log.q[-20:], axis=0).max() < 1e-4
    assert abs(log.q[-1, 2] - 0.2) < 0.02


# ----------------------------------------------------------------------------- a run end to end


def _run_sequence(which: str, task, mode: str, record=None, duration: float = 2.0):
    """The hand-made sequence of bench/sim_rtf_rotation.py: straight down until the F/T reads a contact, then
    - damping, stiffness: slide towards the slot while pressing (it tips in and turns on the edge);
    - hybrid: hold F_d along "up" and turn towards flat (velocity along −turn), then just hold."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("sim_rtf_rotation", ROOT / "bench" / "sim_rtf_rotation.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    policy, q0, touched = bench.sequence(which, task, mode)
    assert np.allclose(q0, _tilted(0.1, 0.001, x=0.009 * SIDE[which]))
    log = run_trial(task, policy, mode, q0, duration=duration, record=record)
    return log, touched


@pytest.mark.parametrize("mode", ["damping", "stiffness", "hybrid"])
def test_a_tilted_peg_turns_in_contact_and_the_run_stays_finite(fixture, mode):
    which, task = fixture
    log, touched = _run_sequence(which, task, mode)
    _settled(log)
    assert touched, "never touched"
    contact = np.linalg.norm(log.f_true, axis=1) > 0.5
    turn = log.q[contact, 2]
    assert np.ptp(turn) > 0.08  # from 0.1 rad to about flat, while in contact
    assert log.peak_force < 20.0
    assert abs(log.q[-1, 2]) < 0.02
    if mode != "hybrid":  # tipped into the slot, down to its bottom
        assert "bottom" in log.contacts and log.q[-1, 1] < -0.008


def _blobs(html: str) -> list[bytes]:
    return [base64.b64decode(m.group(1))
            for m in re.finditer(r'fetch\("data:[^;]*;base64,([A-Za-z0-9+/=]+)"\)', html)]


def test_replay_of_a_rotating_run_turns_the_part(fixture, tmp_path):
    msgpack = pytest.importorskip("msgpack")
    which, task = fixture
    path = tmp_path / "run.html"
    log, _ = _run_sequence(which, task, "damping", record=path, duration=1.5)
    assert path.stat().st_size > 100_000
    anim = [b for b in _blobs(path.read_text()) if b"set_animation" in b]
    assert len(anim) == 1
    message = msgpack.unpackb(anim[0], raw=False, strict_map_key=False)
    track = next(a for a in message["animations"] if a["path"] == "/drake/visualizer/hand/peg")
    keys = next(t for t in track["clip"]["tracks"] if t["name"] == ".quaternion")["keys"]
    axis = {"rz": 2, "ry": 1}[which]
    quat = np.array([k["value"] for k in keys])  # three.js order x, y, z, w
    angle = 2.0 * np.arctan2(quat[:, axis], quat[:, 3])
    others = np.delete(quat[:, :3], axis, axis=1)
    assert len(keys) > 40 and np.allclose(others, 0.0, atol=1e-9)
    assert angle.max() == pytest.approx(log.q[:, 2].max(), abs=0.01)
    assert angle[0] == pytest.approx(0.1, abs=1e-3) and abs(angle[-1]) < 0.03


def test_the_replay_of_a_planned_trial_turns_the_block_with_the_trial(tmp_path):
    """``pfplan simulate --record`` (models.campaign.run_campaign) on tests/data/rotation/block_corner_rz.yaml:
    the recorded pose of the block turns about z only, from the trial's drawn start turn towards the turn
    of the environment (the trial's offset) it ends pressed against, as the executor turns it."""
    msgpack = pytest.importorskip("msgpack")
    from conftest import analysis
    from models.campaign import run_campaign
    from pfplan.run_operators import Operators
    from pfplan.pipeline import solve

    an = analysis(str(DATA / "block_corner_rz.yaml"))
    path = tmp_path / "run.html"
    doc = run_campaign(an, Operators.from_solution(an, solve(an)), "damping", 1, 1, record=str(path), quiet=True)
    run = doc["runs"][0]
    assert doc["recorded_trial"] == 0 and run["success"], run["reason"]
    anim = [b for b in _blobs(path.read_text()) if b"set_animation" in b]
    assert len(anim) == 1
    message = msgpack.unpackb(anim[0], raw=False, strict_map_key=False)
    track = next(a for a in message["animations"] if a["path"] == "/drake/visualizer/hand/block")
    keys = next(t for t in track["clip"]["tracks"] if t["name"] == ".quaternion")["keys"]
    quat = np.array([k["value"] for k in keys])  # three.js order x, y, z, w
    angle = 2.0 * np.arctan2(quat[:, 2], quat[:, 3])
    assert len(keys) > 40 and np.allclose(quat[:, :2], 0.0, atol=1e-9)
    assert abs(run["offset"][2]) > 0.01 and abs(run["start"][2]) > 0.001  # the draw turned both
    assert angle[0] == pytest.approx(run["start"][2], abs=1e-3)
    # it turns towards the environment's turn; it need not end flat against it (pressed into the
    # corner with a vertex on one wall is the goal too, and the executor may claim it there)
    # (the net turn depends on the plan: 4.6 mrad since the filtering's MIN_WIDTH rule, more before); the replay
    # shows it turning by more than 0.01 rad on the way
    towards = np.sign(run["offset"][2] - run["start"][2])
    assert towards * (angle[-1] - angle[0]) > 0.002
    assert np.ptp(angle) > 0.01
