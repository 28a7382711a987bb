"""Hybrid control specs of rotating tasks up to three dofs, built at run time (DESIGN.md §6, §7; issue 8).

The plan's hybrid spec (:func:`pfplan.control_specs.specs_for`) regulates ``F_d`` along an orthonormal basis
of the generalized normals a force state surely presses and moves along the direction's part off that
basis, rescaled to the full speed. With a rotational dof three things in it turned generated pegs out of
the workspace (hybrid 189 of 200 trials over the family of seed 1, every failure "left the workspace";
BENCHMARKS.md, "The two refusals and hybrid's exits traced"):

- *the remainder rescaled*: a direction mostly along the basis leaves a small remainder whose turn, scaled
  up to the full speed, is far faster than planned: peg-rz-006's ``cdjmCD`` direction (0.00, 0.99, 0.12),
  pressed on the rim and a wall, became the velocity (0.01, 0.33, 0.94), 1.4 rad/s about z;
- *a planned turn pressed through a contact*: the hybrid motion does not yield to a torque reading (the
  damping law does), and peg-rz-007's ``bcfiI`` turned past the goal's turn range against 5 N;
- *rows with turns*: ``F_d`` regulated along a Gram-Schmidt row mostly about z that no contact pushes drifts
  the turn at ``k_f F_d`` (peg-rz-003's ``bdfhijlHIJL``, 0.2 rad/s).

The six-dof rules (:mod:`pfplan.six_dof_hybrid`: no rescaling at all) fixed those but let a press that makes
no progress creep: on peg_hole_3dof ``fgFG``, pressed on both walls of the hole, the direction lies almost in
the basis, and unscaled it commanded almost nothing while ``F_d`` pushed the peg up the walls out of the
workspace (hybrid 23 of 30). So here (:func:`hybrid_motion`):

- the rows are the translational parts of the normals the plan's basis is made of (their torque left
  out), made orthonormal, a row within the force-direction uncertainty ``U_phi`` of the earlier ones dropped (the sensor
  cannot tell a force along it from theirs): the force loop regulates forces, and the turn follows the
  direction alone;
- the translational remainder (off those rows) is rescaled to the direction's translational share, so a
  press keeps moving along what is left at the planned speed (``fgFG`` goes down the hole as on main), and
  the turn is the planned one, never scaled up: the commanded velocity's norm is the speed, its turn at
  most the direction's;
- the turns yield to the torque reading by the damping law's admittance
  (:class:`~pfplan.plan_model.AccommodatingHybridSpec`; the translations do not: they are ``held``), but a
  turn measured past the goal's turn range does not (the executor's ``held`` dofs), as in six dofs.

Translational tasks keep the plan's specs (nothing here applies), so 2-dof and 3-dof translational hybrid
runs are unchanged. :data:`RUN_TIME_HYBRID` off gives the plan's specs back (for paired benchmarks).
"""

from __future__ import annotations

import numpy as np

from pfplan.bases import orthonormal_basis
from pfplan.control_specs import force_normals
from pfplan.pipeline import Analysis
from pfplan.plan_model import AccommodatingHybridSpec

#: build the hybrid specs of rotating tasks (up to three dofs) at run time (False: the plan's specs)
RUN_TIME_HYBRID = True


def applies(an: Analysis) -> bool:
    """Whether a hybrid run of ``an`` takes its specs from :func:`hybrid_spec`: a task with a rotational dof
    and fewer than six dofs, with :data:`RUN_TIME_HYBRID` on."""
    return RUN_TIME_HYBRID and an.task.n < 6 and any(an.task.rotational)


def hybrid_motion(rows: np.ndarray, direction: np.ndarray, rotational,
                  apart: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(basis, velocity)`` of moving along the unit ``direction`` (n,) against force rows ``rows`` (k, n)
    (scaled coordinates; ``rotational`` the mask of the turning dofs): the basis is the rows' translational
    parts made orthonormal, a row whose translational part lies within ``apart`` (rad) of the earlier rows'
    span dropped (two contacts on one wall, their normals' forces 1.3 degrees apart, would give a row
    across the wall that no contact pushes: peg_hole_3dof's ``fgFG`` crept up the hole along it at
    ``k_f F_d``); the velocity (unit speed) is the direction's translational part off that basis rescaled
    to the direction's translational norm plus the direction's turn as it is; only the turn when no
    translation is left (module docstring)."""
    d = np.asarray(direction, dtype=float)
    rot = np.asarray(rotational, dtype=bool)
    n = len(d)
    flat = np.where(rot, 0.0, np.asarray(rows, dtype=float).reshape(-1, n))
    units = [r / np.linalg.norm(r) for r in flat if np.linalg.norm(r) > 1e-9]
    B = orthonormal_basis(units, n, tol=max(float(np.sin(apart)), 1e-6))
    d_T = np.where(rot, 0.0, d)
    rest = d_T - (B.T @ (B @ d_T) if len(B) else 0.0)
    size = float(np.linalg.norm(rest))
    v = np.where(rot, d, 0.0)
    if size > 1e-6:
        v = v + rest * (float(np.linalg.norm(d_T)) / size)
    return B, v


def hybrid_spec(an: Analysis, name: str, direction: np.ndarray, held: tuple = ()) -> AccommodatingHybridSpec:
    """The run-time hybrid spec of moving along ``direction`` (scaled, unit) in PF-state ``name``:
    :func:`hybrid_motion` on the normals the plan's force basis is made of
    (:func:`pfplan.control_specs.force_normals`; rows within ``U_phi`` of the earlier ones dropped), the turns
    yielding to the reading by the task's admittance but along ``held`` (rotational dofs measured past the
    goal's turn range), the translations never."""
    c, part = an.task.control, an.partition
    rot = np.asarray(an.task.rotational, dtype=bool)
    B, v = hybrid_motion(force_normals(part, part.state(name)), direction, rot, an.task.uncertainty.force_angle)
    stiff = tuple(int(i) for i in np.flatnonzero(~rot)) + tuple(int(i) for i in held)
    return AccommodatingHybridSpec.of_motion(B, v, c, sorted(set(stiff)))
