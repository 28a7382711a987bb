"""Shared machinery of the three controllers: the law in Drake, its terms set by a policy at the decision rate.

Every controller writes its law as a desired state ``[q_d, v_d]`` for the plant's
implicit PD actuators (``u = Kp (q_d - q) + Kd (v_d - v)``, evaluated implicitly by the
discrete solver; an explicit Python PD diverges when stiff, shared/DEPENDENCIES.md):

- velocity laws (damping, hybrid) integrate a reference ``r ← r + v_ref dt`` and send
  ``[r, v_ref]``; with a stiff servo the hand then moves at ``v_ref``, and in contact the
  force grows until the law's own equilibrium (``v_ref = 0`` along the normal). The lead
  ``r − q`` is bounded in norm (:data:`VELOCITY_LEAD`) so the force is bounded by ``Kp·lead``;
- the stiffness law sends a setpoint (see :mod:`controllers.stiffness`);
- ``stop`` holds the configuration measured when it began.

The law runs at every plant step (:data:`PERIOD`), in C++: one Drake diagram for all modes
(:mod:`controllers.law`) whose terms are parameters. Python runs only at the policy's rate
(:data:`DECISION_PERIOD`): :class:`CommandController` calls the policy and, when the command
changes, writes the new terms. The F/T reading the law and the policy see is ``f + bias +
noise``, built in the trial's diagram (:func:`models.trial.add_reading`).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from controllers.command import Command, Policy
from controllers.law import PARAMETER_PARTS, pack, parameter_parts, stop_parameters

#: the law's period (s): one evaluation per plant step (models.scene.TIME_STEP)
PERIOD = 4e-3
#: the policy's period (s): the executor decides at this rate
DECISION_PERIOD = 1e-2
#: bound of the velocity reference's lead over the measured pose (m, scaled)
VELOCITY_LEAD = 0.005


class CommandController(LeafSystem):
    """Base of the mode controllers: the policy's side of the loop, at :data:`DECISION_PERIOD`.

    Input: ``observation`` (3n): ``[q, f, r]``, the measured pose, the F/T reading given to the
    policy (scaled) and the law's reference (held by a verdict), one port so that a decision reads
    its inputs in one call (:func:`observation_input`). Outputs: the law's terms (:mod:`controllers.law`)
    as their three parts ``velocity_terms``, ``lead`` and ``terms`` (:data:`controllers.law.PARAMETER_PARTS`),
    state outputs (no Python runs to evaluate them) for the law's inputs (:func:`controllers.law.add_law`
    with ``split_parameters``); ``parameters``, the three as one vector (Python, for benchmarks and tests).

    State: the three parts of the terms and ``status`` ``[holding, command]`` (also an output, for logs); the
    command is an index into the controller's table of the :class:`Command` objects the policy has
    returned, each entered when it is not the one before (:meth:`command`). A periodic discrete
    update calls the policy and writes the state only when something changed. Drake computes it
    after the unrestricted updates due at the same time (the plant's step, the law's memory): a
    decision at a time the plant steps reads the stepped state, and the step took the terms before.
    The decision keeps its own copy of ``status`` and of the terms it wrote last (it writes every
    change, and :meth:`reset` sets both), so it reads no state from the context: one controller
    serves one simulation at a time.

    Parameters
    ----------
    policy : ``policy(t, q_meas, f_meas) -> Command``, called every ``period``.
    scales : shape (n,), dof units → scaled coordinates (:func:`pfplan.geometry.dof_scales`).
    kp : shape (n,), the actuators' proportional gains (dof units).
    speed : the task's ``control.speed`` (stiffness setpoints advance at it).
    q0 : shape (n,), the start configuration (the first hold point).
    force_gain : the hybrid force loop's gain (m/s/N).
    velocity_lead : bound of a velocity law's lead (m, scaled).
    period : the policy's period (s).
    """

    MODE = ""

    def __init__(self, policy: Policy, scales: np.ndarray, kp: np.ndarray, speed: float,
                 q0: np.ndarray | None = None, force_gain: float = 0.002, velocity_lead: float = VELOCITY_LEAD,
                 period: float = DECISION_PERIOD):
        super().__init__()
        self._policy = policy
        self._scales = np.asarray(scales, float)
        self._kp = np.asarray(kp, float)
        self._speed = float(speed)
        self._force_gain = float(force_gain)
        self._lead = float(velocity_lead)
        n = self._n = len(self._scales)
        q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
        self.observation_port = self.DeclareVectorInputPort("observation", 3 * n)
        self._commands: list[Command] = [Command.stop()]  #: the policy's commands in turn; ``status`` indexes it
        self._terms: dict = {}  #: memo of :meth:`terms` and :meth:`_parts_of`, by spec
        self._kept_parts: tuple = ({}, {}, {})  #: per part of the terms, the arrays met, by their bytes
        self._velocity_tail = None  #: :meth:`velocity_terms`' constant tail (made once)
        #: the law's terms as their three parts (controllers.law.PARAMETER_PARTS), one state group and state output
        #: each, so the law needs no demultiplexer at each plant step; where each part starts and ends
        sizes = parameter_parts(n)
        self._bounds = [(a, a + k) for a, k in zip(np.cumsum((0,) + sizes[:-1]).tolist(), sizes)]
        p0 = stop_parameters(q0)
        self._parts = [self.DeclareDiscreteState(p0[a:b]) for a, b in self._bounds]
        #: the arrays last written into the parts' states (as ``status``, the decision's own copy; reset sets it)
        self._written = list(self._split(p0))
        self._status = self.DeclareDiscreteState([1.0, 0.0])
        self._status_now = [1.0, 0]  #: the decision's copy of ``status``: [holding, command index]
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._decide)
        for name, group in zip(PARAMETER_PARTS, self._parts):
            self.DeclareStateOutputPort(name, group)
        self.DeclareVectorOutputPort("parameters", sum(sizes), self._calc_parameters,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareStateOutputPort("status", self._status)
        #: ``watch(t, q, f, cmd) -> bool``, asked after each decision: True ends the simulation
        #: (the event returns ``ReachedTermination``); None: never
        self.watch = None

    def reset(self, context, q0: np.ndarray) -> None:
        """Set the controller's state for a start at ``q0`` (stopped, holding ``q0``)."""
        parts = self._split(stop_parameters(np.asarray(q0, float)))
        for group, part in zip(self._parts, parts):
            context.get_mutable_discrete_state(group).SetFromVector(part)
        context.get_mutable_discrete_state(self._status).SetFromVector([1.0, 0.0])
        self._status_now = [1.0, 0]
        self._written = list(parts)

    def _calc_parameters(self, context, output) -> None:
        """The ``parameters`` output: the three parts' states as one vector (for benchmarks and tests; a trial
        connects the parts)."""
        output.SetFromVector(np.concatenate([context.get_discrete_state(g).get_value() for g in self._parts]))

    def _split(self, p: np.ndarray) -> tuple:
        """The three parts of the law's terms ``p`` (:func:`controllers.law.pack`)."""
        return tuple(p[a:b] for a, b in self._bounds)

    def _write_parameters(self, discrete_state, parts: tuple) -> None:
        """Write the parts of the law's terms (:meth:`_split`, or :meth:`_parts_of` a spec) into their states, each
        only when it is not the array written last (a part equal to it in value is kept as the same array by
        :meth:`_parts_of`, so a spiral's new spec each decision writes its velocity terms alone)."""
        for i, part in enumerate(parts):
            if part is not self._written[i]:
                discrete_state.set_value(self._parts[i], part)
                self._written[i] = part

    @property
    def commands(self) -> list:
        """The policy's commands in turn (``status`` indexes them)."""
        return self._commands

    def command(self, context) -> Command:
        """The latest command of the policy."""
        return self._commands[int(context.get_discrete_state(self._status).get_value()[1])]

    def to_dofs(self, v_scaled: np.ndarray) -> np.ndarray:
        """Scaled coordinates → dof units (rotations divided by ``L``)."""
        return np.asarray(v_scaled, float) / self._scales

    def terms(self, spec) -> np.ndarray:
        """The law's parameters of a spec of this mode (:meth:`parameters`), computed once per spec."""
        return self._terms_of(spec)[0]

    def _parts_of(self, spec) -> tuple:
        """:meth:`terms` in its three parts (:meth:`_split`), each part equal in value to one met before that very array."""
        return self._terms_of(spec)[1]

    def _terms_of(self, spec) -> tuple:
        found = self._terms.get(spec)
        if found is None:
            p = self.parameters(spec)
            parts = tuple(kept.setdefault(part.tobytes(), part) for kept, part in zip(self._kept_parts, self._split(p)))
            found = self._terms[spec] = (p, parts)
        return found

    def velocity_terms(self, v_scaled: np.ndarray, gain_scaled: np.ndarray) -> np.ndarray:
        """A velocity law ``v_ref = v + K f̂`` (scaled; ``K`` (n, n)) sent as ``[r, v_ref]`` (dof units),
        its lead bounded by the controller's ``velocity_lead``: :func:`controllers.law.pack` of ``c``, ``G``, the
        lead, ``h = 0`` and ``m = ρ = ν = 1``, its constant tail made once."""
        n = self._n
        if self._velocity_tail is None:
            ones = np.ones(n)
            self._velocity_tail = pack(n, lead=self._lead, m=ones, rho=ones, nu=ones)[n + n * n:]
        G = np.asarray(gain_scaled, float).reshape(n, n) / self._scales[:, None]
        return np.concatenate([self.to_dofs(v_scaled).reshape(n), G.reshape(n * n), self._velocity_tail])

    # ------------------------------------------------------------------ to override
    def parameters(self, spec) -> np.ndarray:
        """The law's parameter vector (:func:`controllers.law.pack`) for a spec of this mode."""
        raise NotImplementedError

    # ------------------------------------------------------------------ Drake callback
    def _decide(self, context, discrete_state) -> None:
        """One decision at the context's time: the policy's command, and the law's terms when they change."""
        n = self._n
        observed = self.observation_port.Eval(context)  # a new array at each call
        q, f = observed[:n], observed[n:2 * n]
        holding, index = self._status_now
        prev = self._commands[index]
        t = context.get_time()
        cmd = self._policy(t, q, f)
        if cmd is not prev:
            if not isinstance(cmd, Command):
                raise TypeError(f"policy must return a Command, got {type(cmd).__name__}")
            index = len(self._commands)
            self._commands.append(cmd)
        if cmd.mode == "stop" or cmd.outcome is not None:
            if holding < 0.5:
                # a plain stop holds the measured pose; a verdict holds the reference, so a part
                # pressed into its goal stays pressed (and its true contacts can be checked)
                hold = observed[2 * n:].copy() if cmd.outcome is not None else q
                self._write_parameters(discrete_state, self._split(stop_parameters(hold)))
                holding = 1.0
        else:
            if cmd.mode != self.MODE:
                raise ValueError(f"{type(self).__name__} executes {self.MODE!r} and 'stop' commands, "
                                 f"got {cmd.mode!r}")
            if holding > 0.5 or cmd.spec is not prev.spec:
                self._write_parameters(discrete_state, self._parts_of(cmd.spec))
            holding = 0.0
        if [holding, index] != self._status_now:
            self._status_now = [holding, index]
            discrete_state.set_value(self._status, [holding, float(index)])
        if self.watch is not None and self.watch(t, q, f, cmd):
            return EventStatus.ReachedTermination(self, "the run ended")
        return EventStatus.Succeeded()


def observation_input(builder, controller: CommandController, configuration, reading, reference) -> None:
    """Connect ``[q, f, r]`` (three output ports of n each) to the controller's ``observation``
    input, through a ``Multiplexer`` (C++, evaluated only when a decision reads it)."""
    from pydrake.systems.primitives import Multiplexer

    n = controller._n
    mux = builder.AddSystem(Multiplexer([n, n, n]))
    mux.set_name("observation")
    for i, port in enumerate((configuration, reading, reference)):
        builder.Connect(port, mux.get_input_port(i))
    builder.Connect(mux.get_output_port(), controller.observation_port)
