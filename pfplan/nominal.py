"""A task's nominal goal and insertion direction from its geometry alone, without an analysis.

The baselines of ``pfplan compare`` (``position`` and ``spiral``, :mod:`models.baselines`) need a
nominal goal configuration and an insertion direction. With the planner's analysis they come from
its contact space (the goal hypotheses' samples, the goal parts' C-surface normals); a task the
planner cannot analyse yet (more than 3 dofs) gets them here, from the task file and FCL:

* the **insertion direction** ``e`` (unit, scaled coordinates, DESIGN.md §2) is
  ``control.spiral.direction`` when given; else, with a goal region, the direction from the start
  towards the region's box along the dofs the region bounds (the start's side of each bound); else
  the sum of the unit vectors from the part frame's origin at the start to the nearest point of each
  goal part's bounding box (translations only);
* the **nominal goal** is the first contact on the ray ``q0 + s·e`` from the nominal start: marched
  in steps of a quarter of the smallest translational uncertainty, then bisected to 1 µm
  (plain yes/no ``collide``; never a signed distance, shared/DEPENDENCIES.md).

For a peg above a hole whose clearance is positive this is the peg resting on the hole's floor; for
a block over a corner, the block in the corner.
"""

from __future__ import annotations

import numpy as np

from pfplan.dofs import ROTATIONAL, translation_W
from pfplan.errors import GeometryError, TaskError
from pfplan.fcl_scene import Scene
from pfplan.geometry import dof_scales, part_vertices
from pfplan.spec import Task

#: bisection tolerance of the first contact (m, scaled)
CONTACT_TOLERANCE = 1e-6


def insertion_direction(task: Task) -> np.ndarray:
    """The unit insertion direction (n,), scaled coordinates (see the module doc).

    Raises
    ------
    TaskError
        The goal gives no direction from the start (the start already inside the region along
        every bounded dof, or goal parts on all sides that cancel out): give
        ``control.spiral.direction``.
    """
    given = task.control.spiral.direction
    if given is not None:
        e = np.asarray(given, float)
        return e / np.linalg.norm(e)
    q0 = np.asarray(task.start.configuration, float)
    scales = dof_scales(task)
    e = np.zeros(task.n)
    if task.goal.region is not None:
        for i, (lo, hi) in enumerate(task.goal.region):
            if q0[i] > hi:
                e[i] = -1.0
            elif q0[i] < lo:
                e[i] = 1.0
        e *= scales
    elif task.goal.contacts:
        e = toward_goal_parts(task)
    if np.linalg.norm(e) < 1e-9:
        raise TaskError("control.spiral.direction: the goal gives no insertion direction from the start; "
                        f"give one (a list of {task.n} numbers, scaled dofs)")
    return e / np.linalg.norm(e)


def toward_goal_parts(task: Task) -> np.ndarray:
    """(n,) the sum of the unit vectors from the start's position to the nearest point of each goal
    part's bounding box (translational dofs; 0 in the turns; not normalised, 0 when the start lies in
    every box)."""
    q0 = np.asarray(task.start.configuration, float)
    p0 = translation_W(task.dofs, q0)
    toward = np.zeros(3)
    for name in task.goal.contacts:
        pts = part_vertices(task.part(name))  # environment part frames are the world's
        d = np.clip(p0, pts.min(axis=0), pts.max(axis=0)) - p0
        if np.linalg.norm(d) > 0:
            toward += d / np.linalg.norm(d)
    e = np.zeros(task.n)
    for i, dof in enumerate(task.dofs):
        if dof not in ROTATIONAL:
            e[i] = toward["xyz".index(dof)]
    return e


def first_contact(task: Task, e: np.ndarray, scene: Scene | None = None) -> np.ndarray:
    """The configuration (n,) of the first contact on the ray from the nominal start along ``e``
    (unit, scaled), within :data:`CONTACT_TOLERANCE` short of touching.

    Raises
    ------
    GeometryError
        The start collides, or the ray leaves the workspace (widened by 3·U) without a contact.
    """
    scene = scene or Scene.from_task(task)
    scales = dof_scales(task)
    q0 = np.asarray(task.start.configuration, float)
    direction = np.asarray(e, float) / scales  # dof units per scaled metre
    if scene.colliding_many(q0[None])[0]:
        raise GeometryError(f"start.configuration: {list(task.start.configuration)} is in contact")
    U = np.asarray(task.uncertainty.position, float)
    translational = [i for i, d in enumerate(task.dofs) if d not in ROTATIONAL]
    step = 0.25 * float(np.min(U[translational])) if translational else 0.25 * float(np.min(U * scales))
    ws = np.asarray(task.workspace, float)
    lo, hi = ws[:, 0] - 3 * U, ws[:, 1] + 3 * U
    free, s = 0.0, step
    while True:
        q = q0 + s * direction
        if np.any(q < lo) or np.any(q > hi):
            raise GeometryError(f"goal: no contact along the insertion direction {np.round(e, 4).tolist()} "
                                "from the start inside the workspace; give control.spiral.direction")
        if scene.colliding_many(q[None])[0]:
            break
        free, s = s, s + step
    hit = s
    while hit - free > CONTACT_TOLERANCE:
        mid = 0.5 * (free + hit)
        if scene.colliding_many((q0 + mid * direction)[None])[0]:
            hit = mid
        else:
            free = mid
    return q0 + free * direction


def nominal_goal(task: Task, scene: Scene | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(goal configuration (n,), insertion direction (n,) unit scaled)`` of a task, from its
    geometry (see the module doc).

    >>> from pfplan.spec import task_from_dict
    >>> task = task_from_dict({"name": "t", "dofs": ["x", "y"],
    ...     "moving": {"name": "m", "shape": "box", "size": [0.01, 0.01, 0.01], "position": [0, 0.005, 0]},
    ...     "environment": [{"name": "floor", "shape": "box", "size": [0.1, 0.01, 0.01], "position": [0, -0.005, 0]}],
    ...     "start": {"configuration": [0.0, 0.004]}, "goal": {"contacts": ["floor"]},
    ...     "uncertainty": {"position": [0.001, 0.001], "force_magnitude": 0.5, "force_angle": 0.1}})
    >>> q, e = nominal_goal(task)
    >>> e.tolist(), bool(abs(q[1]) < 2e-6)
    ([0.0, -1.0], True)
    """
    e = insertion_direction(task)
    return first_contact(task, e, scene), e
