"""One simulated trial: a policy closing the loop through a controller on the Drake scene.

The measured configuration is the hand's joint position ``q``; the environment is shifted
by the trial's true offset ``offset_W`` (so the true relative configuration is
``q − offset``), or displaced by its true pose ``X_WE`` when the offset has rotations
(the true configuration is then :func:`pfplan.trials.true_configuration`). The F/T reading the
policy and the law see carries a constant bias and Gaussian noise (:func:`add_reading`). The
loop: the scene, the law (:func:`controllers.law.add_law`, C++, each plant step) and the mode's
controller (the policy, Python, every :data:`controllers.base.DECISION_PERIOD`). Logs are taken
every :data:`LOG_PERIOD`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.primitives import (Adder, ConstantVectorSource, LogVectorOutput, MatrixGain, Multiplexer,
                                        RandomSource)

from controllers.base import DECISION_PERIOD, PERIOD, observation_input
from controllers.command import Command, Policy
from controllers.law import PARAMETER_PARTS, add_law, start_memory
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
    desired: np.ndarray | None = None  #: (plant_steps, 2n) the desired state each plant step took (``record_desired``)
    #: the plant's steps taken (a run ended by a decision at t has taken the step at t if one was due)
    plant_steps: int = 0

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time (> 1: faster than real time)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def peak_force(self) -> float:
        """Largest true contact force magnitude seen (N, scaled)."""
        return float(np.max(np.linalg.norm(self.f_true, axis=1))) if len(self.t) else 0.0


def add_reading(builder: DiagramBuilder, force_ports, bias, std, n: int):
    """The F/T reading ``f + bias + noise`` (n,), scaled N, added to ``builder`` from the sensor's terms
    ``force_ports`` (a sequence of ports whose sum is ``f``: :attr:`models.scene.SceneHandles.reading_terms`),
    a constant ``bias`` (n,) and white Gaussian noise of standard deviation ``std`` (N; scalar or (n,)), one
    draw per plant step, from Drake's ``RandomSource`` (C++; seed it with :func:`seed_noise`). The terms are
    summed in the same adder, first and in order, which is the same sum as the sensor's own adder then this
    one (an adder's sum starts at +0, so a running sum is never -0 and adding it to +0 changes nothing), one
    system fewer at each step. Returns the adder (its output is the reading) and the noise source (None
    when ``std`` is zero)."""
    bias = np.asarray(bias, float).reshape(n)
    std = np.broadcast_to(np.asarray(std, float), (n,))
    terms = list(force_ports) + [builder.AddSystem(ConstantVectorSource(bias)).get_output_port()]
    noise = None
    if (std > 0).any():
        noise = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, n, TIME_STEP))
        noise.set_name("ft_noise")
        gain = builder.AddSystem(MatrixGain(np.diag(std)))
        builder.Connect(noise.get_output_port(), gain.get_input_port())
        terms.append(gain.get_output_port())
    reading = builder.AddSystem(Adder(len(terms), n))
    reading.set_name("ft_reading_with_errors")
    for i, port in enumerate(terms):
        builder.Connect(port, reading.get_input_port(i))
    return reading, noise


def seed_noise(noise, root_context, rng: np.random.Generator) -> None:
    """Seed the noise source (:func:`add_reading`) in ``root_context`` from one draw of ``rng``."""
    if noise is not None:
        noise.SetRandomContext(noise.GetMyMutableContextFromRoot(root_context),
                               RandomGenerator(int(rng.integers(2 ** 32))))


def run_trial(task: Task, policy: Policy, mode: str, q0, offset_W=np.zeros(3), ft_bias=None,
              ft_noise_std: float = 0.0, rng: np.random.Generator | None = None, duration: float | None = None,
              meshcat=None, record: str | Path | None = None,
              stop_fn: Callable[[float, np.ndarray, np.ndarray], bool] | None = None,
              state_names=(), realtime: bool = False, push=None, X_WE: np.ndarray | None = None,
              policy_period: float = DECISION_PERIOD, record_desired: bool = False) -> TrialLog:
    """Simulate one trial.

    Parameters
    ----------
    task : the task.
    policy : ``policy(t, q_meas, f_meas) -> Command``, called every ``policy_period``.
    mode : ``"damping"``, ``"stiffness"`` or ``"hybrid"``: the controller (and its servo gains).
    q0 : shape (n,), start configuration (joint positions, dof units).
    offset_W : shape (3,), the true environment offset (m, world).
    ft_bias : shape (n,), constant F/T bias (scaled N); default zero.
    ft_noise_std : standard deviation of the F/T noise (N), per component and sample.
    rng : source of the noise's seed (default ``np.random.default_rng(0)``), drawn once at the start.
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
    policy_period : the policy's period (s; default :data:`controllers.base.DECISION_PERIOD`).
    record_desired : log the law's output at every plant step (:attr:`TrialLog.desired`; for the
        benchmarks' bare plant, :mod:`models.bare_plant`).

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

    if PERIOD != TIME_STEP:
        raise RuntimeError(f"the law's period {PERIOD} s must be the plant's step {TIME_STEP} s")
    scene = build_scene(task, offset_W=offset_W, meshcat=meshcat, mode=mode, push=push, X_WE=X_WE)
    scales = dof_scales(task)
    controller = CONTROLLERS[mode](policy, scales, scene.gains.kp, task.control.speed, q0=q0,
                                   force_gain=task.control.force_gain, period=policy_period)
    builder = DiagramBuilder()
    sub = builder.AddSystem(scene.diagram)
    # the law's systems in the trial's diagram (one level fewer), its terms in three parts (no demultiplexer)
    law = add_law(builder, scales, PERIOD, prefix="law.", split_parameters=True)
    builder.AddSystem(controller)
    reading, noise = add_reading(builder, [sub.GetOutputPort(name) for name in scene.reading_terms],
                                 np.zeros(n) if ft_bias is None else ft_bias, ft_noise_std, n)
    for port in law.configuration:
        builder.Connect(sub.GetOutputPort("configuration"), port)
    for port in law.reading:
        builder.Connect(reading.get_output_port(), port)
    observation_input(builder, controller, sub.GetOutputPort("configuration"), reading.get_output_port(),
                      law.reference)
    for name, port in zip(PARAMETER_PARTS, law.parameter_parts):
        builder.Connect(controller.GetOutputPort(name), port)
    builder.Connect(law.desired_state, sub.GetInputPort("desired_state"))
    # published at the end of each step: the context the next step's updates are computed from
    desired_sink = LogVectorOutput(law.desired_state, builder, TIME_STEP) if record_desired else None
    ports = (sub.GetOutputPort("configuration"), sub.GetOutputPort("true_generalized_force"), reading.get_output_port(),
             controller.GetOutputPort("status"))
    # one sink for the four (one periodic event instead of four), split again after the run
    widths = [port.size() for port in ports]
    logged = builder.AddSystem(Multiplexer(widths))
    logged.set_name("logged")
    for i, port in enumerate(ports):
        builder.Connect(port, logged.get_input_port(i))
    sink = LogVectorOutput(logged.get_output_port(), builder, LOG_PERIOD)
    diagram = builder.Build()

    simulator = Simulator(diagram)
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    root = simulator.get_mutable_context()
    scene.set_configuration(root, q0)
    controller.reset(controller.GetMyMutableContextFromRoot(root), q0)
    start_memory(law, root, q0)
    seed_noise(noise, root, rng)
    simulator.Initialize()

    def port_context(port):
        return port.get_system().GetMyContextFromRoot(root)

    markers = None
    if meshcat is not None:
        from models.recording import TrialMarkers

        markers = TrialMarkers(meshcat, task, state_names)
        if record is not None:
            scene.visualizer.StartRecording(set_transforms_while_recording=False)

    ended: dict = {}  # what ends the run early: "outcome" (and "until" when) or "fault"
    ws = np.asarray(task.workspace, float)
    margin = WORKSPACE_MARGIN * np.asarray(task.uncertainty.position, float)
    low, high = ws[:, 0] - margin, ws[:, 1] + margin
    low_list, high_list = low.tolist(), high.tolist()

    def watch(t: float, q: np.ndarray, f: np.ndarray, cmd: Command) -> bool:
        """At each decision: whether the run ends (a verdict, ``stop_fn``, a fault)."""
        # the common path in Python numbers (numpy's per-call cost exceeds the work on n numbers);
        # a comparison with NaN is False, so a non-finite pose is not inside
        inside = all(a <= x <= b for a, x, b in zip(low_list, q.tolist(), high_list))
        if not (inside and all(map(math.isfinite, f.tolist()))):
            if not (np.isfinite(q).all() and np.isfinite(f).all()):
                ended["fault"] = f"diverged at t = {t:.2f} s (non-finite pose or force)"
                return True
            out = (q < low) | (q > high)
            i = int(np.argmax(out))
            ended["fault"] = (f"left the workspace at t = {t:.2f} s ({task.dofs[i]} = {q[i]:.4g}, workspace "
                              f"[{ws[i, 0]:g}, {ws[i, 1]:g}])")
            return True
        if markers is not None and abs(t / LOG_PERIOD - round(t / LOG_PERIOD)) < 1e-6:
            markers.update(t, q, cmd.direction, cmd.state, recording=record is not None)
        if cmd.outcome is not None:
            # held (a verdict holds the reference) until the next log time, as when the loop stepped
            # by logs: the true contacts are those of the part kept pressed that long
            ended["outcome"] = cmd.outcome
            ended.setdefault("until", (np.floor(t / LOG_PERIOD + 1e-6) + 1) * LOG_PERIOD)
            return t >= ended["until"] - 1e-9
        if stop_fn is not None and stop_fn(t, q, f):
            ended["outcome"] = Outcome.STOPPED
            return True
        return False

    controller.watch = watch
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    try:
        simulator.AdvanceTo(duration)
    except Exception as exc:  # a fault of the run, or a bug: told apart by the state
        t = root.get_time()
        x = sub.GetOutputPort("state").Eval(sub.GetMyContextFromRoot(root))
        if not np.all(np.isfinite(x)):
            ended["fault"] = f"diverged at t = {t:.2f} s (non-finite state)"
        elif isinstance(exc, RuntimeError):
            ended["fault"] = f"solver failure at t = {t:.2f} s: {(str(exc).strip().splitlines() or [''])[0][:160]}"
        else:
            raise
    t = root.get_time()
    fault, outcome = ended.get("fault"), ended.get("outcome")
    # a decision that ends the run does so after the updates due with it, the plant's step included
    early = ("outcome" in ended or "fault" in ended) and t < duration - 1e-9
    plant_steps = int(np.floor(t / TIME_STEP + 1e-6)) + 1 if early else int(round(t / TIME_STEP))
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

    found = sink.FindLog(root)
    times, data = found.sample_times(), found.data()
    split = np.cumsum(widths)[:-1]
    # a sample at the time a decision ended the run was taken before that time's updates: replaced
    # by the state the run ended in
    keep = (times > LOG_PERIOD / 2) & (times < t - 1e-9 if early else times <= t + 1e-9)
    t_log, (q_log, ft_log, fm_log, index_log) = times[keep], [x.T[keep] for x in np.split(data, split)]
    if fault is None and (not len(t_log) or t_log[-1] < t - 1e-9):
        t_log = np.append(t_log, t)
        q_log, ft_log, fm_log, index_log = (np.vstack([x, port.Eval(port_context(port)).reshape(1, -1)])
                                            for x, port in zip((q_log, ft_log, fm_log, index_log), ports))
    if fault is None and not (np.isfinite(q_log).all() and np.isfinite(ft_log).all()):
        fault = f"diverged at t = {t:.2f} s (non-finite pose or force)"
    commands = [controller.commands[int(i)] for i in index_log[:, 1]]
    directions = [np.full(n, np.nan) if c.direction is None else c.direction for c in commands]
    return TrialLog(mode=mode, t=t_log, q=q_log.reshape(-1, n),
                    f_meas=fm_log.reshape(-1, n), f_true=ft_log.reshape(-1, n),
                    states=[c.state for c in commands], directions=np.asarray(directions).reshape(-1, n),
                    contacts=contacts, outcome=outcome, sim_time=t, wall_time=wall, offset_W=scene.offset_W, X_WE=scene.X_WE, fault=fault,
                    push_applied=bool(push is not None and push.newtons > 0 and push.start < t), cpu_time=cpu,
                    desired=None if desired_sink is None else desired_sink.FindLog(root).data().T[:plant_steps].copy(),
                    plant_steps=plant_steps)
