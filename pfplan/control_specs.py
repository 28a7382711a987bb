"""Operators as control specs (DESIGN.md §6): pure data for the three control modes.

Every vector is in scaled coordinates (DESIGN.md §2). The gains come from the task's
``control`` section.
"""

from __future__ import annotations

import numpy as np

from pfplan.bases import orthonormal_basis

from pfplan.pfstates import Partition, PFState


def force_basis(part: Partition, s: PFState) -> np.ndarray:
    """Orthonormal basis (k, n) of the normals a force state is sure to press on (:func:`force_normals`)."""
    return orthonormal_basis(force_normals(part, s), part.task.n)


def force_normals(part: Partition, s: PFState) -> np.ndarray:
    """The generalized normals (k, n; unit, scaled, in surface order) a force state is sure to press on.

    These are the normals of its single-surface hypotheses (the upper-case letters of its
    name), or, when it has none, those of the surfaces every one of its formations has (else,
    when they have none in common, those of all their surfaces). The mesh peg pressed on two
    chamfers (``abcefgAF``: formations ``af``, ``abf``, ``acf``) had all four surfaces' normals
    force-controlled: a basis of every dof, with ``F_d`` held along a Gram-Schmidt vector that no
    contact can push, so the part rose off the chamfers and looped. A formation that
    is only possible (``abA``: on the floor ``a``, maybe at the edge ``ab``) does not get
    force control along its other normal, which would push away from the one surface the
    part surely touches. Vectors keep the orientation of their normals (Gram-Schmidt in
    surface order), so pushing along ``-b`` presses the part onto the surfaces. The normals
    are those of the state's hypotheses at a configuration of its SP.
    """
    if s.null_force:
        return np.zeros((0, part.task.n))
    cs = part.cs
    q_hat = part.sp_configuration(s.sp)
    normal: dict[int, np.ndarray] = {}  # surface -> its normal
    for h in s.hypotheses:
        for k, nrm in zip(cs.hypotheses[h].surfaces, cs.normals_near(h, q_hat)):
            normal.setdefault(k, nrm)
    singles = {k for h in s.hypotheses if len(cs.hypotheses[h].surfaces) == 1 for k in cs.hypotheses[h].surfaces}
    common = set.intersection(*(set(cs.hypotheses[h].surfaces) for h in s.hypotheses)) if s.hypotheses else set()
    surf = sorted(singles or common or set(normal))
    return np.array([normal[k] for k in surf]).reshape(-1, part.task.n)


def specs_for(part: Partition, s: PFState, central: np.ndarray) -> dict:
    """The damping, stiffness and hybrid spec of the operator ``central`` in state ``s``."""
    c = part.task.control
    d = [float(x) for x in central]
    B = force_basis(part, s)
    tangential = central - (B.T @ (B @ central) if len(B) else 0.0)
    norm = float(np.linalg.norm(tangential))
    # the controller projects the velocity off the force subspace itself; when nothing is
    # left (delta inside the span of the normals) it only regulates force
    vdir = (tangential / norm).tolist() if norm > 1e-6 else d
    return {
        "damping": {"direction": d, "speed": c.speed, "admittance": c.admittance},
        "stiffness": {"direction": d, "stiffness": c.stiffness, "lead": c.lead},
        "hybrid": {"force_basis": B.tolist(), "force": c.force, "velocity_direction": vdir,
                   "speed": c.speed},
    }
