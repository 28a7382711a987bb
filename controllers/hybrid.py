"""Hybrid force/velocity control (Mason's constraints, Raibert–Craig; DESIGN.md §6).

Along an orthonormal basis ``B`` of the spec's ``force_basis`` (unit generalized normals,
pointing out of the environment onto the part), the measured force is regulated to
``F_d``: velocity ``−k_f (F_d − f̂·b) b`` for each ``b`` (``k_f`` the task's
``control.force_gain``, m/s/N); along the complement the part moves at ``s·P⊥δ_t``.
The velocity reference is integrated by the servo (:mod:`controllers.base`), so the
force loop has integral action: the steady force along each ``b`` is ``F_d``.
Written as the law's terms: ``v_ref = (s·P⊥δ_t − k_f F_d Σ b) + k_f BᵀB f̂``. An
:class:`~pfplan.plan_model.AccommodatingHybridSpec` (six dofs, built at run time) adds ``A·P⊥f̂``: the
motion yields to contacts the basis does not hold, as the damping law does (its force stays near
``s/A`` instead of the servo's lead bound ``Kp·ℓ``), and the turns comply with the torques.
"""

from __future__ import annotations

import numpy as np

from controllers.base import CommandController
from pfplan.bases import orthonormal_basis
from pfplan.plan_model import AccommodatingHybridSpec


class HybridController(CommandController):
    """Executes ``hybrid`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "hybrid"

    def parameters(self, spec):
        n = self._n
        B = orthonormal_basis(spec.force_basis, n)
        delta = np.asarray(spec.velocity_direction, float)
        v = spec.speed * (delta - B.T @ (B @ delta))  # s·P⊥δ
        # an accommodating spec (six dofs at run time) also yields along the motion subspace: A·P⊥f̂
        A = spec.admittance if isinstance(spec, AccommodatingHybridSpec) else 0.0
        yielding = A * (np.eye(n) - B.T @ B) if A else np.zeros((n, n))
        if A and spec.held:
            yielding[list(spec.held)] = 0.0  # these dofs' velocity does not yield to the reading
        if not B.shape[0]:
            return self.velocity_terms(v, yielding)
        # each basis vector b: −k_f (F_d − f̂·b) b
        k = self._force_gain
        gain = k * (B.T @ B)
        return self.velocity_terms(v - k * spec.force * B.sum(axis=0), gain + yielding if A else gain)
