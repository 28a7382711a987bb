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


def orthonormal_basis(vectors, n: int, tol: float = 1e-6) -> np.ndarray:
    """Gram–Schmidt rows of ``vectors`` (shape (k, n)), in order, keeping their orientation.

    Each output row has a positive dot product with its input vector (the sign matters:
    the force along it is regulated to a positive ``F_d``); vectors dependent on the
    previous ones are dropped. Returns shape (m, n), m ≤ k; (0, n) when there are none.
    """
    out: list[np.ndarray] = []
    for v in np.asarray(vectors, float).reshape(-1, n):
        w = v - sum((v @ b) * b for b in out) if out else v.copy()
        norm = np.linalg.norm(w)
        if norm > tol * max(np.linalg.norm(v), 1.0):
            out.append(w / norm)
    return np.array(out).reshape(-1, n)


class HybridController(CommandController):
    """Executes ``hybrid`` (and ``stop``) commands; see :class:`CommandController`."""

    MODE = "hybrid"

    def law(self, cmd: Command, q, v, f, r, dt):
        spec = cmd.spec
        n = len(q)
        B = orthonormal_basis(spec["force_basis"], n)
        delta = np.asarray(spec["velocity_direction"], float)
        v_ref = spec["speed"] * (delta - B.T @ (B @ delta))
        if B.shape[0]:
            # each basis vector b: the force along b is f·b; drive it to F_d
            err = spec["force"] - B @ f
            v_ref = v_ref - self._force_gain * (B.T @ err)
        return self.velocity_reference(r, q, v_ref, dt)
