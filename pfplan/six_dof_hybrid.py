"""Hybrid control specs of six-dof states at run time (DESIGN.md §6, §7; issue 9).

The plan's hybrid spec regulates ``F_d`` along an orthonormal basis of the normals a force state is sure to
press (:func:`pfplan.control_specs.force_basis`): those of its single-surface hypotheses, else of the
surfaces all its hypotheses share, else of all their surfaces. A merged six-dof hypothesis is a whole
environment part, one surface per vertex contact (an east wall piece: its chamfer's, inner wall's and rim's,
25 of them), so no hypothesis has a single surface and the last rule takes every contact's normal: on the
peg the basis spans all six dofs (``abcdAB_13``, ``abcdC_12``: six rows). Nothing is then left to move
along, and ``F_d`` is regulated along Gram-Schmidt vectors that no contact pushes, so the part drifts
along them at ``k_f F_d``, turning (their rotational parts are as large as their translational ones):
every hybrid trial left the workspace by a turn (BENCHMARKS.md).

What a force state surely presses is the environment parts that every hypothesis of its force label
touches (``abcdAB_13``'s label ``ab``, ``abc``: the parts a and b), so here each such part gets one force
direction, its normal: the translational part of the mean of the generalized normals of the label's
contacts on that part at the state's SP configuration (a wall's mean is its inward normal tilted by its
chamfer and rim). Its torque part is left out: a basis vector with a rotational part turns the motion
off it (the complement's projection) where the direction does not turn at all: ``abcdBD_7``'s direction
(0, -0.93, 0, 0, 0, 0.37) moved at (0.01, -0.13, 0, -0.33, -0.01, 0.36) and turned the peg out about x
(hybrid trial 1 of seed 1), beyond what the turn guard sees (it guards the direction). So the force loop
regulates forces, the turns follow the direction alone, and the turn guard bounds them. The spec
regulates ``F_d`` along an orthonormal basis of these and moves along the rest as
:func:`~pfplan.control_specs.specs_for` does; a label with no part in common presses nothing surely and
is moved along its direction alone.

The motion subspace also yields to the reading, ``A·P⊥f̂`` with the damping law's admittance ``A``
(:class:`~pfplan.plan_model.AccommodatingHybridSpec`): the label's rows are the parts it surely presses, not
all it touches, and a velocity-controlled motion into a contact the rows do not hold (the floor under a
tilted peg read as ``abcdAD_7``) pressed it at the servo's lead bound, 28-53 N, until the turn crept out of
the workspace (9 hybrid trials of 100 on main); yielding, it stops near ``s/A`` (5 N), and the turns comply
with the walls' torques, which rights a peg tilted in the hole. A turn measured past the goal's turn range
does not yield (``held``): a wall's torque then turned a peg pushed on it further out, 0.25 rad/s.
"""

from __future__ import annotations

import numpy as np

from pfplan.arrays import norm
from pfplan.bases import orthonormal_basis
from pfplan.pipeline import Analysis
from pfplan.plan_model import AccommodatingHybridSpec


def part_normals(an: Analysis, name: str) -> np.ndarray:
    """(k, n) one unit normal per environment part that every hypothesis of state ``name``'s force label
    touches (the parts it surely presses, in the task's order): the translational part of the sum of the
    generalized normals (scaled) of the label's contacts on that part, at the state's SP configuration
    (module docstring); (0, n) for a null-force state or a label with no part in common."""
    cs, part = an.cs, an.partition
    s = part.state(name)
    hyps = [h for h in s.hypotheses if not cs.hypotheses[h].is_free]
    if s.null_force or not hyps:
        return np.zeros((0, an.task.n))
    sums = part_normal_sums(an, name, frozenset.intersection(*(cs.hypotheses[h].parts for h in hyps)))
    rot = np.asarray(an.task.rotational)
    rows = []
    for p in an.task.environment:
        if p.name in sums:
            v = np.where(rot, 0.0, sums[p.name])  # its force, not its torque (module docstring)
            if norm(v) > 1e-9:
                rows.append(v / norm(v))
    return np.array(rows).reshape(-1, an.task.n)


def part_normal_sums(an: Analysis, name: str, parts) -> dict[str, np.ndarray]:
    """Part name -> (n,) the sum of the generalized normals (scaled) of state ``name``'s contacts on that part, at
    the state's SP configuration, for each of ``parts`` (zero for a part no contact of the state touches)."""
    cs, part = an.cs, an.partition
    s = part.state(name)
    q = part.sp_configuration(s.sp)
    sums = {p: np.zeros(an.task.n) for p in parts}
    for h in s.hypotheses:
        if cs.hypotheses[h].is_free:
            continue
        for k, nrm in zip(cs.hypotheses[h].surfaces, cs.normals_near(h, q)):
            p = cs.surfaces[k].part_name
            if p in sums:
                sums[p] += nrm
    return sums


def hybrid_spec(an: Analysis, name: str, direction: np.ndarray, held: tuple = ()) -> AccommodatingHybridSpec:
    """The hybrid spec of moving along ``direction`` (scaled, unit) in state ``name`` of a six-dof analysis:
    ``F_d`` along the basis of :func:`part_normals`, the motion along the direction's part off it, not
    rescaled: a direction mostly along the basis is mostly force control (rescaling its remainder to the
    full speed, as the plan's specs do, turned ``abcdAC_2``'s push along -x, pressed on the east and west
    walls, into a turn about y at 0.94 of the speed, 1.9 rad/s)."""
    c = an.task.control
    d = np.asarray(direction, dtype=float)
    B = orthonormal_basis(part_normals(an, name), an.task.n)
    v = d - (B.T @ (B @ d) if len(B) else 0.0)
    return AccommodatingHybridSpec.of_motion(B, v, c, held)
