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
from controllers.law import pack


class StiffnessController(CommandController):
    """Executes ``stiffness`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "stiffness"

    def parameters(self, spec):
        velocity = self.to_dofs(self._speed * np.asarray(spec.direction, float))  # the setpoint's
        ratio = spec.stiffness / (self._kp / self._scales ** 2)  # K/Kp
        return pack(self._n, c=velocity, lead=spec.lead, m=np.ones(self._n), rho=ratio)
