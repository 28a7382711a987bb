"""Hybrid force/velocity control (Mason's constraints, Raibert–Craig; DESIGN.md §6).

Along an orthonormal basis ``B`` of the spec's ``force_basis`` (unit generalized normals,
pointing out of the environment onto the part), the measured force is regulated to
``F_d``: velocity ``−k_f (F_d − f̂·b) b`` for each ``b`` (``k_f`` the task's
``control.force_gain``, m/s/N); along the complement the part moves at ``s·P⊥δ_t``.
The velocity reference is integrated by the servo (:mod:`controllers.base`), so the
force loop has integral action: the steady force along each ``b`` is ``F_d``.
"""

from __future__ import annotations

import numpy as np

from controllers.base import CommandController
from controllers.command import Command
from pfplan.bases import orthonormal_basis


class HybridController(CommandController):
    """Executes ``hybrid`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "hybrid"

    def prepare(self, spec):
        B = orthonormal_basis(spec.force_basis, len(self._scales))
        delta = np.asarray(spec.velocity_direction, float)
        return B, spec.speed * (delta - B.T @ (B @ delta))  # the basis, and s·P⊥δ

    def law(self, cmd: Command, q, v, f, r, dt):
        B, v_ref = self.constants(cmd)
        if B.shape[0]:
            # each basis vector b: the force along b is f·b; drive it to F_d
            err = cmd.spec.force - B @ f
            v_ref = v_ref - self._force_gain * (B.T @ err)
        return self.velocity_reference(r, q, v_ref, dt)
