"""Shared machinery of the three controllers: a 500 Hz LeafSystem (PERIOD) calling a policy.

Every controller writes its law as a desired state ``[q_d, v_d]`` for the plant's
implicit PD actuators (``u = Kp (q_d - q) + Kd (v_d - v)``, evaluated implicitly by the
discrete solver; an explicit Python PD diverges when stiff, shared/DEPENDENCIES.md):

- velocity laws (damping, hybrid) integrate a reference ``r ← r + v_ref dt`` and send
  ``[r, v_ref]``; with a stiff servo the hand then moves at ``v_ref``, and in contact the
  force grows until the law's own equilibrium (``v_ref = 0`` along the normal). The lead
  ``r − q`` is bounded (:data:`VELOCITY_LEAD`) so the force is bounded by ``Kp·lead``;
- the stiffness law sends a setpoint (see :mod:`controllers.stiffness`);
- ``stop`` holds the configuration measured when it began.

The F/T reading the law and the policy see is ``f + bias + noise`` (:class:`ForceSensorModel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem

from controllers.command import Command, Policy

#: controller period (s)
PERIOD = 2e-3
#: bound of the velocity reference's lead over the measured pose (m, scaled)
VELOCITY_LEAD = 0.005
#: F/T noise readings drawn at once (:class:`ForceSensorModel`)
NOISE_BLOCK = 256


@dataclass
class ForceSensorModel:
    """Errors of the F/T reading: a constant bias plus white Gaussian noise.

    ``bias`` shape (n,) in scaled N; ``std`` scalar or (n,) in N; ``rng`` a numpy Generator.
    The noise is drawn from ``rng`` :data:`NOISE_BLOCK` readings at a time (the same values, in
    the same order, as one draw per reading: ``standard_normal`` fills its output in sequence),
    so ``rng`` ends further on than the readings used; give the model a generator of its own.
    """

    bias: np.ndarray
    std: np.ndarray | float
    rng: np.random.Generator

    def __post_init__(self) -> None:
        self.bias = np.asarray(self.bias, float)
        self.std = np.asarray(self.std, float)
        self._noisy = bool((self.std > 0).any())
        self._block: list = []  #: noise of the readings to come, in reverse order (pop from the end)

    def __call__(self, f: np.ndarray) -> np.ndarray:
        if not self._noisy:
            return f + self.bias + 0.0
        if not self._block:
            self._block = list((self.rng.standard_normal((NOISE_BLOCK, *f.shape)) * self.std)[::-1])
        return f + self.bias + self._block.pop()


class CommandController(LeafSystem):
    """Base of the mode controllers.

    Inputs: ``state`` (2n, the plant's ``[q, v]``; ``q`` is the measured configuration)
    and ``generalized_force`` (n, the F/T sensor, scaled). Outputs: ``desired_state``
    (2n, to the plant's PD input) and ``measured_force`` (n, the reading given to the
    policy).

    State: three discrete groups, written by a periodic unrestricted update: ``desired``
    ``[q_d, v_d]`` and ``reading`` (the two outputs, exposed as they are: no Python runs
    to evaluate them), and ``memory`` (5n + 2), the law's own: the reference ``r`` (n),
    ``hold`` (n, where a stop holds), ``holding`` (0 or 1), ``command`` and ``pending``
    (3n, the inputs kept for the next period when periods run in pairs, see ``plant_step``),
    in one group so that an update reads and writes it once. The command is an index
    into the controller's table of the :class:`Command` objects the policy has returned,
    each entered when it is not the one before (:meth:`command`), rather than an abstract
    state, whose value Drake copies through Python twice an update. The plant steps as an
    unrestricted update too, from the same context: at a time both are due, the plant
    steps with the desired state of the period before.

    Parameters
    ----------
    policy : ``policy(t, q_meas, f_meas) -> Command``, called every period.
    scales : shape (n,), dof units → scaled coordinates (:func:`pfplan.geometry.dof_scales`).
    kp : shape (n,), the actuators' proportional gains (dof units).
    speed : the task's ``control.speed`` (stiffness setpoints advance at it).
    sensor : errors added to the F/T reading, or None for a perfect sensor.
    q0 : shape (n,), the start configuration (initial reference and hold point).
    plant_step : the plant's time step (s), when the plant steps (as an unrestricted update,
        from the same context as the controller's) at the multiples of it. At
        ``2 * PERIOD`` the periods run in pairs, one event every two periods: the period at
        ``2k·PERIOD`` reads the plant as the one before it did (the plant steps only after
        both) and its output is never stepped with (the plant at ``2k·PERIOD`` takes the
        output of the period before), so it runs at the start of the next event, at
        ``(2k+1)·PERIOD``, from the inputs kept; each period keeps its own time, the order
        of the policy's calls and of the noise draws is the same, and at a time ``2k·PERIOD``
        the state is that of the period before, as with one event a period.
    """

    MODE = ""

    def __init__(self, policy: Policy, scales: np.ndarray, kp: np.ndarray, speed: float,
                 sensor: ForceSensorModel | None = None, q0: np.ndarray | None = None,
                 force_gain: float = 0.002, velocity_lead: float = VELOCITY_LEAD, plant_step: float | None = None):
        super().__init__()
        self._policy = policy
        self._scales = np.asarray(scales, float)
        self._kp = np.asarray(kp, float)
        self._speed = float(speed)
        self._sensor = sensor
        self._force_gain = float(force_gain)
        self._lead = float(velocity_lead)
        n = self._n = len(self._scales)
        q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
        self.state_port = self.DeclareVectorInputPort("state", 2 * n)
        self.force_port = self.DeclareVectorInputPort("generalized_force", n)
        self._zeros = np.zeros(n)
        self._commands: list[Command] = [Command.stop()]  #: the policy's commands in turn; the memory's command indexes it
        self._constants: dict = {}  #: memo of :meth:`constants`, by spec
        self._last: tuple = (None, None)  #: the last command given to :meth:`constants` and its terms
        self._desired = self.DeclareDiscreteState(np.concatenate([q0, self._zeros]))
        self._reading = self.DeclareDiscreteState(np.zeros(n))
        self._memory = self.DeclareDiscreteState(self._initial_memory(q0))
        if plant_step is not None and plant_step == 2 * PERIOD:
            self.DeclareInitializationUnrestrictedUpdateEvent(self._capture)
            self.DeclarePeriodicUnrestrictedUpdateEvent(2 * PERIOD, PERIOD, self._update_pair)
        else:
            self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareStateOutputPort("measured_force", self._reading)

    # ------------------------------------------------------------------ helpers
    def _initial_memory(self, q0: np.ndarray) -> np.ndarray:
        """The memory group at a start at ``q0``: ``[r, hold, holding, command, pending]``, stopped."""
        return np.concatenate([q0, q0, [0.0, 0.0], np.zeros(3 * self._n)])

    def reset(self, context, q0: np.ndarray) -> None:
        """Set the controller's state for a start at ``q0`` (reference and hold at ``q0``, stopped)."""
        q0 = np.asarray(q0, float)
        for group, value in ((self._desired, np.concatenate([q0, self._zeros])), (self._reading, self._zeros),
                             (self._memory, self._initial_memory(q0))):
            context.get_mutable_discrete_state(group).SetFromVector(value)

    def command(self, context) -> Command:
        """The latest command of the policy."""
        return self._commands[int(context.get_discrete_state(self._memory).get_value()[2 * self._n + 1])]

    def measured_force(self, context) -> np.ndarray:
        """The F/T reading (n,) last given to the policy (scaled N)."""
        return context.get_discrete_state(self._reading).get_value().copy()

    def to_dofs(self, v_scaled: np.ndarray) -> np.ndarray:
        """Scaled coordinates → dof units (rotations divided by ``L``)."""
        return np.asarray(v_scaled, float) / self._scales

    def clamp_lead(self, r: np.ndarray, q: np.ndarray, bound: float) -> np.ndarray:
        """``r`` moved towards ``q`` so that ``|r − q|`` (scaled) is at most ``bound``."""
        d = (r - q) * self._scales
        norm = math.sqrt(d @ d)  # np.linalg.norm(d), as it computes it
        if norm > bound:
            d *= bound / norm
        return q + d / self._scales

    def velocity_reference(self, r: np.ndarray, q: np.ndarray, v_ref_scaled: np.ndarray, dt: float):
        """Integrate a scaled velocity reference into ``(q_d, v_d, r)``."""
        v = self.to_dofs(v_ref_scaled)
        r = self.clamp_lead(r + v * dt, q, self._lead)
        return r, v, r

    def constants(self, cmd: Command):
        """The terms of a command's law that depend on its spec alone, computed once per spec
        (:meth:`prepare`); the policy repeats a command (the same object) for many periods."""
        last, c = self._last
        if cmd is last:
            return c
        c = self._constants.get(cmd.spec)
        if c is None:
            c = self._constants[cmd.spec] = self.prepare(cmd.spec)
        self._last = (cmd, c)
        return c

    # ------------------------------------------------------------------ to override
    def prepare(self, spec):
        """The spec's constant terms for :meth:`law` (default: none)."""
        return None

    def law(self, cmd: Command, q: np.ndarray, v: np.ndarray, f: np.ndarray, r: np.ndarray, dt: float):
        """The mode's law: return ``(q_d, v_d, r)`` in dof units."""
        raise NotImplementedError

    def on_new_command(self, cmd: Command, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        """The reference when a command of this mode starts (default: keep it)."""
        return r

    # ------------------------------------------------------------------ Drake callbacks
    def _inputs(self, context) -> np.ndarray:
        """``[q, v, f_true]`` (3n,) from the input ports."""
        return np.concatenate([self.state_port.Eval(context), self.force_port.Eval(context)])

    def _capture(self, context, state) -> None:
        """At initialization (paired periods): the inputs of the period at t = 0."""
        memory = context.get_discrete_state(self._memory).get_value().copy()
        memory[2 * self._n + 2:] = self._inputs(context)
        state.get_mutable_discrete_state(self._memory).SetFromVector(memory)

    def _update(self, context, state) -> None:
        """One period, at the context's time."""
        memory = self._memory_of(context)
        desired, reading = self._period(context.get_time(), self._inputs(context), memory)
        self._write(context, state, memory, desired, reading)

    def _update_pair(self, context, state) -> None:
        """Two periods (paired, at t = (2k+1)·PERIOD): the one due at 2k·PERIOD, from the inputs
        kept when the last pair ran (the plant has not stepped since), then this one."""
        j = int(round(context.get_time() / PERIOD))
        memory = self._memory_of(context)
        self._period((j - 1) * PERIOD, memory[4], memory)
        inputs = self._inputs(context)
        desired, reading = self._period(j * PERIOD, inputs, memory)
        memory[4] = inputs
        self._write(context, state, memory, desired, reading)

    def _memory_of(self, context) -> list:
        """``[r, hold, holding, command index, pending inputs]`` from the state."""
        n = self._n
        m = context.get_discrete_state(self._memory).get_value().copy()
        return [m[:n], m[n:2 * n], bool(m[2 * n] > 0.5), int(m[2 * n + 1]), m[2 * n + 2:]]

    def _write(self, context, state, memory: list, desired: np.ndarray, reading: np.ndarray) -> None:
        r, hold, holding, index, pending = memory
        state.get_mutable_discrete_state(self._desired).SetFromVector(desired)
        state.get_mutable_discrete_state(self._reading).SetFromVector(reading)
        state.get_mutable_discrete_state(self._memory).SetFromVector(
            np.concatenate([r, hold, (float(holding), float(index)), pending]))

    def _period(self, t: float, inputs: np.ndarray, memory: list) -> tuple[np.ndarray, np.ndarray]:
        """The law of one period at time ``t`` from ``inputs`` ``[q, v, f_true]``; updates
        ``memory`` (:meth:`_memory_of`) in place and returns the desired state (2n,) and the
        reading given to the policy (n,)."""
        n = self._n
        # views: the law makes new arrays (``inputs`` is kept as it is for the next period)
        q, v, f_true = inputs[:n].copy(), inputs[n:2 * n], inputs[2 * n:]
        f = self._sensor(f_true) if self._sensor is not None else f_true.copy()
        r, hold, holding, index, pending = memory
        prev = self._commands[index]
        cmd = self._policy(t, q, f)
        if cmd is not prev:
            if not isinstance(cmd, Command):
                raise TypeError(f"policy must return a Command, got {type(cmd).__name__}")
            index = len(self._commands)
            self._commands.append(cmd)
        if cmd.mode == "stop" or cmd.outcome is not None:
            if not holding:
                # a plain stop holds the measured pose; a verdict holds the reference, so a part
                # pressed into its goal stays pressed (and its true contacts can be checked)
                hold = r.copy() if cmd.outcome is not None else q
                holding = True
            q_d, v_d, r = hold, self._zeros, q
        else:
            if cmd.mode != self.MODE:
                raise ValueError(f"{type(self).__name__} executes {self.MODE!r} and 'stop' commands, "
                                 f"got {cmd.mode!r}")
            if holding or (cmd is not prev and (prev.mode != cmd.mode or prev.spec != cmd.spec)):
                r = self.on_new_command(cmd, q, q.copy() if holding else r)
            holding = False
            q_d, v_d, r = self.law(cmd, q, v, f, r, PERIOD)
        memory[:] = [r, hold, holding, index, pending]
        return np.concatenate([q_d, v_d]), f
