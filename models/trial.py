"""One simulated trial: a policy closing the loop through a controller on the Drake scene.

The measured configuration is the hand's joint position ``q``; the environment is shifted
by the trial's true offset ``offset_W`` (so the true relative configuration is
``q − offset``), or displaced by its true pose ``X_WE`` when the offset has rotations
(the true configuration is then :func:`pfplan.trials.true_configuration`). The F/T reading the policy sees carries a constant bias and Gaussian
noise. Logs are taken every :data:`LOG_PERIOD`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from controllers.base import ForceSensorModel
from controllers.command import Command, Policy
from controllers.registry import CONTROLLERS
from models.scene import TIME_STEP, build_scene, touching_parts
from pfplan.geometry import dof_scales
from pfplan.outcomes import Outcome
from pfplan.spec import Task

#: logging period (s)
LOG_PERIOD = 0.02
#: a measured pose this many U outside the workspace ends the run (``left the workspace``)
WORKSPACE_MARGIN = 3.0


@dataclass
class TrialLog:
    """What a trial did, sampled every :data:`LOG_PERIOD`.

    Arrays have one row per sample; forces are generalized forces in scaled coordinates (N).
    """

    mode: str
    t: np.ndarray  #: (k,) simulated time (s)
    q: np.ndarray  #: (k, n) measured configuration (joint positions, dof units)
    f_meas: np.ndarray  #: (k, n) F/T reading given to the policy (bias and noise included)
    f_true: np.ndarray  #: (k, n) true generalized contact force, from the plant's contact results
    states: list  #: (k,) PF-state name reported by the policy (None when it reports none)
    directions: np.ndarray  #: (k, n) commanded direction (scaled; NaN for stop)
    contacts: list[str]  #: environment parts the part truly touches at the end
    outcome: Outcome | None  #: the policy's verdict, ``stopped`` (stop_fn), or None (ran the full duration)
    sim_time: float  #: simulated seconds
    wall_time: float  #: wall-clock seconds of the simulation loop
    offset_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
    X_WE: np.ndarray = field(default_factory=lambda: np.eye(4))  #: (4, 4) the environment's true pose
    fault: str | None = None  #: why the simulation was cut short (diverged, solver failure, left the workspace)
    push_applied: bool = False  #: whether a push was given and its pulse began before the run ended
    cpu_time: float = 0.0  #: CPU seconds of the process during the simulation loop (less load-dependent than wall)

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time (> 1: faster than real time)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def peak_force(self) -> float:
        """Largest true contact force magnitude seen (N, scaled)."""
        return float(np.max(np.linalg.norm(self.f_true, axis=1))) if len(self.t) else 0.0


def run_trial(task: Task, policy: Policy, mode: str, q0, offset_W=np.zeros(3), ft_bias=None,
              ft_noise_std: float = 0.0, rng: np.random.Generator | None = None, duration: float | None = None,
              meshcat=None, record: str | Path | None = None,
              stop_fn: Callable[[float, np.ndarray, np.ndarray], bool] | None = None,
              state_names=(), realtime: bool = False, push=None, X_WE: np.ndarray | None = None,
              single_periods: bool = False) -> TrialLog:
    """Simulate one trial.

    Parameters
    ----------
    task : the task.
    policy : ``policy(t, q_meas, f_meas) -> Command``, called every controller period (controllers.base.PERIOD).
    mode : ``"damping"``, ``"stiffness"`` or ``"hybrid"``: the controller (and its servo gains).
    q0 : shape (n,), start configuration (joint positions, dof units).
    offset_W : shape (3,), the true environment offset (m, world).
    ft_bias : shape (n,), constant F/T bias (scaled N); default zero.
    ft_noise_std : standard deviation of the F/T noise (N), per component and sample.
    rng : source of the noise (default ``np.random.default_rng(0)``).
    duration : simulated seconds at most (default ``task.control.timeout``).
    meshcat : a ``pydrake.geometry.Meshcat`` to show the run in.
    record : path of a self-contained HTML replay to write (needs ``meshcat``; one is made
        when omitted).
    stop_fn : ``stop_fn(t, q_meas, f_meas) -> bool``; True ends the run (outcome "stopped").
    state_names : PF-state names for the recording's markers (created before the run).
    realtime : pace the simulation to wall-clock time (for a live Meshcat view).
    push : a :class:`models.scene.Push` pulse on the part (default none).
    X_WE : shape (4, 4), the environment's true pose (:func:`pfplan.trials.environment_pose`),
        when the offset turns it; replaces ``offset_W``.
    single_periods : one Drake event per controller period instead of one per pair
        (``plant_step`` of :class:`controllers.base.CommandController`): the same run, slower;
        for tests.

    A run that diverges is cut short and reported in :attr:`TrialLog.fault`, never raised:
    a non-finite pose or force (``diverged``), the simulator failing (``solver failure``),
    or the measured pose leaving the workspace by more than :data:`WORKSPACE_MARGIN` times
    U (``left the workspace``).

    Returns
    -------
    TrialLog
    """
    if mode not in CONTROLLERS:
        raise ValueError(f"mode: expected one of {', '.join(CONTROLLERS)}, got {mode!r}")
    n = task.n
    q0 = np.asarray(q0, float).reshape(n)
    rng = rng if rng is not None else np.random.default_rng(0)
    duration = float(task.control.timeout if duration is None else duration)
    if record is not None and meshcat is None:
        from models.recording import quiet_meshcat

        meshcat = quiet_meshcat()

    scene = build_scene(task, offset_W=offset_W, meshcat=meshcat, mode=mode, push=push, X_WE=X_WE)
    sensor = ForceSensorModel(bias=np.zeros(n) if ft_bias is None else np.asarray(ft_bias, float),
                              std=float(ft_noise_std), rng=rng)
    ctrl_cls = CONTROLLERS[mode]
    controller = ctrl_cls(policy, dof_scales(task), scene.gains.kp, task.control.speed, sensor=sensor, q0=q0,
                          force_gain=task.control.force_gain, plant_step=None if single_periods else TIME_STEP)
    builder = DiagramBuilder()
    sub = builder.AddSystem(scene.diagram)
    builder.AddSystem(controller)
    builder.Connect(sub.GetOutputPort("state"), controller.state_port)
    builder.Connect(sub.GetOutputPort("generalized_force"), controller.force_port)
    builder.Connect(controller.GetOutputPort("desired_state"), sub.GetInputPort("desired_state"))
    diagram = builder.Build()

    simulator = Simulator(diagram)
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    root = simulator.get_mutable_context()
    scene.set_configuration(root, q0)
    controller.reset(controller.GetMyMutableContextFromRoot(root), q0)
    simulator.Initialize()

    markers = None
    if meshcat is not None:
        from models.recording import TrialMarkers

        markers = TrialMarkers(meshcat, task, state_names)
        if record is not None:
            scene.visualizer.StartRecording(set_transforms_while_recording=False)

    ctrl_ctx = controller.GetMyContextFromRoot(root)
    sub_ctx = sub.GetMyContextFromRoot(root)
    configuration_port = sub.GetOutputPort("configuration")
    true_force_port = sub.GetOutputPort("true_generalized_force")
    t_log, q_log, fm_log, ft_log, st_log, d_log = [], [], [], [], [], []
    outcome = None
    fault = None
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    t = 0.0
    ws = np.asarray(task.workspace, float)
    margin = WORKSPACE_MARGIN * np.asarray(task.uncertainty.position, float)
    steps = int(round(duration / LOG_PERIOD))
    for k in range(1, steps + 1):
        try:
            simulator.AdvanceTo(k * LOG_PERIOD)
        except Exception as exc:  # a fault of the run, or a bug: told apart by the state
            t = root.get_time()
            x = sub.GetOutputPort("state").Eval(sub_ctx)
            if not np.all(np.isfinite(x)):
                fault = f"diverged at t = {t:.2f} s (non-finite state)"
            elif isinstance(exc, RuntimeError):
                fault = f"solver failure at t = {t:.2f} s: {(str(exc).strip().splitlines() or [''])[0][:160]}"
            else:
                raise
            break
        t = root.get_time()
        q = configuration_port.Eval(sub_ctx).copy()
        f_true = true_force_port.Eval(sub_ctx).copy()
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(f_true))):
            fault = f"diverged at t = {t:.2f} s (non-finite pose or force)"
            break
        out = (q < ws[:, 0] - margin) | (q > ws[:, 1] + margin)
        if np.any(out):
            i = int(np.argmax(out))
            fault = (f"left the workspace at t = {t:.2f} s ({task.dofs[i]} = {q[i]:.4g}, workspace "
                     f"[{ws[i, 0]:g}, {ws[i, 1]:g}])")
            break
        f_meas = controller.measured_force(ctrl_ctx)
        cmd: Command = controller.command(ctrl_ctx)
        d = cmd.direction
        t_log.append(t)
        q_log.append(q)
        fm_log.append(f_meas)
        ft_log.append(f_true)
        st_log.append(cmd.state)
        d_log.append(np.full(n, np.nan) if d is None else d)
        if markers is not None:
            markers.update(t, q, d, cmd.state, recording=record is not None)
        if cmd.outcome is not None:
            outcome = cmd.outcome
            break
        if stop_fn is not None and stop_fn(t, q, f_meas):
            outcome = Outcome.STOPPED
            break
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    try:
        contacts = touching_parts(scene, root) if fault is None else []
    except Exception:  # the contact results of a diverged state may not evaluate
        contacts = []

    if record is not None:
        from models.recording import save_static_html

        scene.visualizer.StopRecording()
        scene.visualizer.PublishRecording()
        save_static_html(meshcat, record)

    return TrialLog(mode=mode, t=np.asarray(t_log), q=np.asarray(q_log).reshape(-1, n),
                    f_meas=np.asarray(fm_log).reshape(-1, n), f_true=np.asarray(ft_log).reshape(-1, n),
                    states=st_log, directions=np.asarray(d_log).reshape(-1, n), contacts=contacts,
                    outcome=outcome, sim_time=t, wall_time=wall, offset_W=scene.offset_W, X_WE=scene.X_WE, fault=fault,
                    push_applied=bool(push is not None and push.newtons > 0 and push.start < t), cpu_time=cpu)
