"""The actuators' servo gains and the inertia they drive, per task dof (DESIGN.md §2 scaled coordinates).

Each actuator of the hand's chain (:mod:`models.scene`) runs the plant's implicit PD; these are its
gains for each control mode, the inertia of the hand and part it moves, and the admittance loop's gain
through the F/T sensor's inertial load.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.geometry import dof_scales, scale_length
from pfplan.spec import Task

#: mass of the hand body (kg); it carries the part, and dominates its inertia
HAND_MASS = 0.3
#: mass of the moving part (kg); small against the hand so the F/T inertial load is small
PART_MASS = 0.05


@dataclass(frozen=True)
class ServoGains:
    """Joint-space PD gains of the actuators, per task dof in dof units.

    Translations: ``kp`` in N/m, ``kd`` in N s/m; rotations: N m/rad and N m s/rad.
    """

    kp: np.ndarray  #: shape (n,)
    kd: np.ndarray  #: shape (n,)


def servo_gains(task: Task, mode: str = "damping") -> ServoGains:
    """The actuator PD gains used for a control mode.

    Velocity-type modes (damping, hybrid, and ``stop``) use a stiff position servo that
    tracks an integrated velocity reference (1e4 N/m, critically damped on the hand
    mass). The stiffness mode uses the task's impedance ``K = task.control.stiffness``,
    critically damped. Gains are chosen in scaled coordinates (DESIGN.md §2) and mapped to
    dof units: a rotational dof's ``kp`` is the translational one times ``L**2`` (the same
    stiffness in N/m of arc), and its ``kd`` critically damps the hand's and part's rotational
    inertia seen in scaled coordinates (:func:`scaled_inertia`), times ``L**2``.
    """
    k = float(task.control.stiffness) if mode == "stiffness" else 1e4
    s2 = dof_scales(task) ** 2
    d = 2.0 * np.sqrt(k * scaled_inertia(task))
    return ServoGains(kp=k * s2, kd=d * s2)


def scaled_inertia(task: Task, part_only: bool = False) -> np.ndarray:
    """Inertia each actuator drives, per dof in scaled coordinates (kg), shape (n,).

    A translation moves the hand and the part (``HAND_MASS + PART_MASS``); a rotation turns
    them about the part frame's origin (solid spheres of radius ``max(L, 1 mm)``, moment
    ``0.4 m r²``), which in scaled coordinates (angle times ``L``, torque over ``L``) is the
    moment over ``L²``. ``part_only``: the part's share, the inertial load the F/T sensor reads.
    """
    L = scale_length(task)
    r = max(L, 1e-3)
    mass = PART_MASS if part_only else HAND_MASS + PART_MASS
    return np.array([0.4 * mass * r * r / (L * L) if rot else mass for rot in task.rotational])


def admittance_loop_gain(task: Task, admittance: float, mode: str = "damping") -> np.ndarray:
    """The F/T-inertia loop gain ``A·Kd·m_part/M`` of a velocity-servo mode, per dof (n,).

    The F/T reading carries the part's inertial load, so an admittance law ``v = A·f̂``
    feeds the servo's acceleration back into its own reference (shared/DEPENDENCIES.md);
    above 1 it diverges. All in scaled coordinates, so the same bound holds for rotations.
    """
    kd = servo_gains(task, mode).kd / dof_scales(task) ** 2
    return float(admittance) * kd * scaled_inertia(task, part_only=True) / scaled_inertia(task)
