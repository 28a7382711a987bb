"""Damping control (generalized damper / accommodation, DESIGN.md §6).

Velocity reference ``v = s·δ + A·f̂`` (scaled coordinates), executed by a stiff
velocity-tracking servo (:mod:`controllers.base`). Against a fixed surface of
generalized normal ``n`` the motion stops where ``(s·δ + A·f̂)·n = 0``: the steady
contact force is ``f = −s (δ·n) / A`` along ``n``.
"""

from __future__ import annotations

import numpy as np

from controllers.base import CommandController


class DampingController(CommandController):
    """Executes ``damping`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "damping"

    def parameters(self, spec):
        # v_ref = s·δ + A·f̂
        return self.velocity_terms(spec.speed * np.asarray(spec.direction, float), spec.admittance * np.eye(self._n))
