"""Stiffness (impedance) control (DESIGN.md §6).

A setpoint ``x_d`` advances along ``δ`` at the task's ``control.speed``; its lead over the
measured pose is bounded by ``ℓ`` (scaled norm), so the contact force stays below about
``K·ℓ``. The law ``τ = K (x_d − x) − D ẋ`` is the plant's implicit PD: with the servo built
for the stiffness mode (:func:`models.servo.servo_gains`, ``Kp = K``, ``Kd = D`` critically
damped) the desired state is ``[x_d, 0]``; a command whose ``K`` differs from ``Kp`` is
sent as ``q + (K/Kp)(x_d − q)``.
"""

from __future__ import annotations

import numpy as np

from controllers.base import CommandController
from controllers.command import Command


class StiffnessController(CommandController):
    """Executes ``stiffness`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "stiffness"

    def prepare(self, spec):
        velocity = self.to_dofs(self._speed * np.asarray(spec.direction, float))
        return velocity, spec.stiffness / (self._kp / self._scales ** 2)  # setpoint velocity, K/Kp

    def law(self, cmd: Command, q, v, f, r, dt):
        velocity, ratio = self.constants(cmd)
        x_d = self.clamp_lead(r + velocity * dt, q, cmd.spec.lead)
        q_d = q + ratio * (x_d - q)
        return q_d, self._zeros, x_d
