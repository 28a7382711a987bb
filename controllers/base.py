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

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from controllers.command import Command, Policy

#: controller period (s)
PERIOD = 2e-3
#: bound of the velocity reference's lead over the measured pose (m, scaled)
VELOCITY_LEAD = 0.005


@dataclass
class ForceSensorModel:
    """Errors of the F/T reading: a constant bias plus white Gaussian noise.

    ``bias`` shape (n,) in scaled N; ``std`` scalar or (n,) in N; ``rng`` a numpy Generator.
    """

    bias: np.ndarray
    std: np.ndarray | float
    rng: np.random.Generator

    def __call__(self, f: np.ndarray) -> np.ndarray:
        std = np.asarray(self.std, float)
        noise = self.rng.standard_normal(f.shape) * std if np.any(std > 0) else 0.0
        return f + np.asarray(self.bias, float) + noise


class CommandController(LeafSystem):
    """Base of the mode controllers.

    Inputs: ``state`` (2n, the plant's ``[q, v]``; ``q`` is the measured configuration)
    and ``generalized_force`` (n, the F/T sensor, scaled). Outputs: ``desired_state``
    (2n, to the plant's PD input) and ``measured_force`` (n, the reading given to the
    policy). The latest :class:`Command` is kept in an abstract state (:meth:`command`).

    Parameters
    ----------
    policy : ``policy(t, q_meas, f_meas) -> Command``, called every period.
    scales : shape (n,), dof units → scaled coordinates (:func:`pfplan.geometry.dof_scales`).
    kp : shape (n,), the actuators' proportional gains (dof units).
    speed : the task's ``control.speed`` (stiffness setpoints advance at it).
    sensor : errors added to the F/T reading, or None for a perfect sensor.
    q0 : shape (n,), the start configuration (initial reference and hold point).
    """

    MODE = ""

    def __init__(self, policy: Policy, scales: np.ndarray, kp: np.ndarray, speed: float,
                 sensor: ForceSensorModel | None = None, q0: np.ndarray | None = None,
                 force_gain: float = 0.002, velocity_lead: float = VELOCITY_LEAD):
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
        # discrete state: [q_d (n), v_d (n), reference r (n), f_meas (n), hold q (n), holding flag]
        self._x0 = np.concatenate([q0, np.zeros(n), q0, np.zeros(n), q0, [0.0]])
        self._xi = self.DeclareDiscreteState(self._x0)
        self._ci = self.DeclareAbstractState(AbstractValue.Make(Command.stop()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._update)
        self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc_desired,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("measured_force", n, self._calc_force,
                                     prerequisites_of_calc={self.xd_ticket()})

    # ------------------------------------------------------------------ helpers
    def reset(self, context, q0: np.ndarray) -> None:
        """Set the controller's state for a start at ``q0`` (reference and hold at ``q0``)."""
        n = self._n
        x = self._x0.copy()
        x[0:n] = x[2 * n:3 * n] = x[4 * n:5 * n] = q0
        context.get_mutable_discrete_state(self._xi).SetFromVector(x)

    def command(self, context) -> Command:
        """The latest command of the policy."""
        return context.get_abstract_state(self._ci).get_value()

    def measured_force(self, context) -> np.ndarray:
        n = self._n
        return context.get_discrete_state(self._xi).get_value()[3 * n:4 * n].copy()

    def to_dofs(self, v_scaled: np.ndarray) -> np.ndarray:
        """Scaled coordinates → dof units (rotations divided by ``L``)."""
        return np.asarray(v_scaled, float) / self._scales

    def clamp_lead(self, r: np.ndarray, q: np.ndarray, bound: float) -> np.ndarray:
        """``r`` moved towards ``q`` so that ``|r − q|`` (scaled) is at most ``bound``."""
        d = (r - q) * self._scales
        norm = np.linalg.norm(d)
        if norm > bound:
            d *= bound / norm
        return q + d / self._scales

    def velocity_reference(self, r: np.ndarray, q: np.ndarray, v_ref_scaled: np.ndarray, dt: float):
        """Integrate a scaled velocity reference into ``(q_d, v_d, r)``."""
        v = self.to_dofs(v_ref_scaled)
        r = self.clamp_lead(r + v * dt, q, self._lead)
        return r, v, r

    # ------------------------------------------------------------------ to override
    def law(self, cmd: Command, q: np.ndarray, v: np.ndarray, f: np.ndarray, r: np.ndarray, dt: float):
        """The mode's law: return ``(q_d, v_d, r)`` in dof units."""
        raise NotImplementedError

    def on_new_command(self, cmd: Command, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        """The reference when a command of this mode starts (default: keep it)."""
        return r

    # ------------------------------------------------------------------ Drake callbacks
    def _update(self, context, state) -> None:
        n = self._n
        x = context.get_discrete_state(self._xi).get_value().copy()
        s = self.state_port.Eval(context)
        q, v = s[:n].copy(), s[n:].copy()
        f_true = self.force_port.Eval(context).copy()
        f = self._sensor(f_true) if self._sensor is not None else f_true
        t = context.get_time()
        prev: Command = context.get_abstract_state(self._ci).get_value()
        cmd = self._policy(t, q, f)
        if not isinstance(cmd, Command):
            raise TypeError(f"policy must return a Command, got {type(cmd).__name__}")
        r = x[2 * n:3 * n]
        holding = x[5 * n] > 0.5
        if cmd.mode == "stop" or cmd.outcome is not None:
            if not holding:
                # a plain stop holds the measured pose; a verdict holds the reference, so a part
                # pressed into its goal stays pressed (and its true contacts can be checked)
                x[4 * n:5 * n] = r if cmd.outcome is not None else q
                x[5 * n] = 1.0
            q_d, v_d, r = x[4 * n:5 * n].copy(), np.zeros(n), q.copy()
        else:
            if cmd.mode != self.MODE:
                raise ValueError(f"{type(self).__name__} executes {self.MODE!r} and 'stop' commands, "
                                 f"got {cmd.mode!r}")
            if holding or prev.mode != cmd.mode or prev.spec != cmd.spec:
                r = self.on_new_command(cmd, q, q.copy() if holding else r)
            x[5 * n] = 0.0
            q_d, v_d, r = self.law(cmd, q, v, f, r, PERIOD)
        x[0:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:4 * n] = q_d, v_d, r, f
        state.get_mutable_discrete_state(self._xi).SetFromVector(x)
        state.get_mutable_abstract_state(self._ci).set_value(cmd)

    def _calc_desired(self, context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._xi).get_value()
        output.SetFromVector(x[:2 * self._n])

    def _calc_force(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.measured_force(context))
