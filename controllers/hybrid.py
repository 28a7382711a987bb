"""Hybrid force/velocity control (Mason's constraints, Raibert–Craig; DESIGN.md §6).

Along an orthonormal basis ``B`` of the spec's ``force_basis`` (unit generalized normals,
pointing out of the environment onto the part), the measured force is regulated to
``F_d``: velocity ``−k_f (F_d − f̂·b) b`` for each ``b`` (``k_f`` the task's
``control.force_gain``, m/s/N); along the complement the part moves at ``s·P⊥δ_t``.
The velocity reference is integrated by the servo (:mod:`controllers.base`), so the
force loop has integral action: the steady force along each ``b`` is ``F_d``.
Written as the law's terms: ``v_ref = (s·P⊥δ_t − k_f F_d Σ b) + k_f BᵀB f̂``.
"""

from __future__ import annotations

import numpy as np

from controllers.base import CommandController
from pfplan.bases import orthonormal_basis


class HybridController(CommandController):
    """Executes ``hybrid`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "hybrid"

    def parameters(self, spec):
        n = self._n
        B = orthonormal_basis(spec.force_basis, n)
        delta = np.asarray(spec.velocity_direction, float)
        v = spec.speed * (delta - B.T @ (B @ delta))  # s·P⊥δ
        if not B.shape[0]:
            return self.velocity_terms(v, np.zeros((n, n)))
        # each basis vector b: −k_f (F_d − f̂·b) b
        k = self._force_gain
        return self.velocity_terms(v - k * spec.force * B.sum(axis=0), k * (B.T @ B))
