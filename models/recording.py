"""Meshcat markers and offline recordings of a trial.

A recording holds transforms and properties over time, not new objects, so every marker
is created before the run: an arrow (a line and a cone, along its local +x) placed at the
moving part and turned to the commanded direction, and one small coloured cube per PF-state
name under ``/pfplan/state/<name>`` with the name written beside it (a triangle mesh, as
Drake's Meshcat has no text object), of which only the current state's is ``visible``.
Sizes follow the scene (:func:`scene_extent`), and the camera is set to frame the workspace.

The arrow shows the translational part of the command (the task's x, y, z components);
a command that is purely rotational hides it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from models.meshcat_text import text_mesh
from pfplan.dofs import translation_W
from pfplan.geometry import shape_pose
from pfplan.kinematics import pose_from_q
from pfplan.spec import Task

ROOT = "/pfplan"
ARROW = f"{ROOT}/arrow"
STATES = f"{ROOT}/state"
#: arrow length, state cube and label height, as fractions of the scene's extent
ARROW_FRACTION, CUBE_FRACTION, LABEL_FRACTION = 0.25, 0.03, 0.07


def scene_extent(task: Task) -> float:
    """The size of what a trial shows (m): the translational workspace and the moving part."""
    from pfplan.geometry import part_vertices

    spans = [hi - lo for d, (lo, hi) in zip(task.dofs, task.workspace) if d in ("x", "y", "z")]
    part = float(np.max(np.ptp(part_vertices(task.moving), axis=0)))
    return max(spans + [0.0]) + part


def frame_camera(meshcat, task: Task) -> None:
    """Point the camera at the workspace's centre from in front (+z); hide grid and axes.

    The camera sits a little below the centre line: with Meshcat's camera up along +z, a
    view from straight in front or from above turns the picture upside down.
    """
    centre = translation_W(task.dofs, [0.5 * (lo + hi) for lo, hi in task.workspace])
    D = 1.6 * scene_extent(task)
    meshcat.SetCameraPose(centre + [0.0, -0.08 * D, D], centre)
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)

_PALETTE = [(0.9, 0.2, 0.2), (0.2, 0.6, 0.9), (0.2, 0.8, 0.3), (0.95, 0.7, 0.1), (0.6, 0.3, 0.8),
            (0.1, 0.8, 0.8), (0.9, 0.4, 0.7), (0.5, 0.5, 0.5), (0.4, 0.25, 0.1)]


def _rotation_x_to(d: np.ndarray) -> np.ndarray:
    """A rotation taking +x to the unit vector ``d``."""
    x = np.array([1.0, 0.0, 0.0])
    c = float(np.dot(x, d))
    axis = np.cross(x, d)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([-1.0, -1.0, 1.0])
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


class TrialMarkers:
    """The arrow and PF-state markers of a trial in a Meshcat.

    Parameters
    ----------
    meshcat : ``pydrake.geometry.Meshcat``.
    task : the task (for dof names and the moving part's shape pose).
    state_names : PF-state names to create markers for up front; others are added when
        first reported (they then exist in a saved page but cannot be animated before).
    """

    def __init__(self, meshcat, task: Task, state_names=()):
        from pydrake.geometry import Box, MeshcatCone, Rgba
        from pydrake.math import RigidTransform

        self._meshcat = meshcat
        self._task = task
        self._names: list[str] = []
        self._visible: str | None = None
        self._arrow_on: bool | None = None
        extent = scene_extent(task)
        from pfplan.geometry import part_vertices

        top = float(np.max(part_vertices(task.moving)[:, 1] - shape_pose(task.moving)[1, 3]))
        self._lift = np.array([0.0, top + 0.05 * extent, 0.3 * extent])  # above the part, toward the camera
        self._started = False
        front = float(np.max(part_vertices(task.moving)[:, 2] - shape_pose(task.moving)[2, 3]))
        self._front = np.array([0.0, 0.0, front + 0.01 * extent])  # the arrow is drawn in front of the part
        L = ARROW_FRACTION * extent
        meshcat.SetLine(f"{ARROW}/shaft", np.array([[0.0, 0.8 * L], [0.0, 0.0], [0.0, 0.0]]), 3.0,
                        Rgba(0.9, 0.1, 0.1, 1.0))
        # MeshcatCone's apex is at its origin, opening along +z; turn it to point along +x.
        meshcat.SetObject(f"{ARROW}/head", MeshcatCone(0.2 * L, 0.05 * L, 0.05 * L), Rgba(0.9, 0.1, 0.1, 1.0))
        from pydrake.math import RotationMatrix
        meshcat.SetTransform(f"{ARROW}/head", RigidTransform(RotationMatrix.MakeYRotation(-np.pi / 2), [L, 0, 0]))
        c = CUBE_FRACTION * extent
        self._box = Box(c, c, c)
        self._label_height = LABEL_FRACTION * extent
        self._rgba = Rgba
        frame_camera(meshcat, task)
        for name in state_names:
            self._add_state(name)

    def _add_state(self, name: str) -> None:
        from pydrake.math import RigidTransform

        k = len(self._names)
        r, g, b = _PALETTE[k % len(_PALETTE)]
        path = f"{STATES}/{name}"
        self._meshcat.SetObject(f"{path}/cube", self._box, self._rgba(r, g, b, 1.0))
        verts, faces = text_mesh(name, self._label_height)
        self._meshcat.SetTriangleMesh(f"{path}/label", verts, faces, self._rgba(0.05, 0.05, 0.05, 1.0))
        self._meshcat.SetTransform(f"{path}/label", RigidTransform([0.8 * self._box.width(), 0.0, 0.0]))
        self._meshcat.SetTransform(path, RigidTransform([0.0, 0.0, 0.0]))
        self._show(name, False, None)
        self._names.append(name)

    def _show(self, name: str, on: bool, when: float | None) -> None:
        # recordings animate the visibility of objects, not of the groups holding them
        for leaf in ("cube", "label"):
            self._meshcat.SetProperty(f"{STATES}/{name}/{leaf}", "visible", on, time_in_recording=when)

    def state_paths(self) -> list[str]:
        return [f"{STATES}/{n}" for n in self._names]

    def update(self, t: float, q: np.ndarray, direction: np.ndarray | None, state: str | None,
               recording: bool = False) -> None:
        """Show the command at time ``t`` (s): the arrow at the part, the state's marker."""
        from pydrake.math import RigidTransform

        when = t if recording else None
        if recording and not self._started:
            # a recorded track holds its first value before its first key: hide everything at 0
            for name in self._names:
                self._show(name, False, 0.0)
            self._meshcat.SetProperty(ARROW, "visible", False, time_in_recording=0.0)
            self._started = True
        task = self._task
        X_WM = pose_from_q(task.dofs, q)
        p_W = (X_WM @ shape_pose(task.moving))[:3, 3]
        d_W = translation_W(task.dofs, direction) if direction is not None else np.zeros(3)
        on = bool(np.linalg.norm(d_W) > 1e-9)
        if on:
            R = _rotation_x_to(d_W / np.linalg.norm(d_W))
            self._meshcat.SetTransform(ARROW, RigidTransform(_rotation(R), p_W + self._front), time_in_recording=when)
        if on != self._arrow_on:
            self._meshcat.SetProperty(ARROW, "visible", on, time_in_recording=when)
            self._arrow_on = on
        if state != self._visible:
            if state is not None and state not in self._names:
                self._add_state(state)
            if self._visible is not None:
                self._show(self._visible, False, when)
            if state is not None:
                path = f"{STATES}/{state}"
                # the state marker hovers above the part
                self._meshcat.SetTransform(path, RigidTransform(p_W + self._lift), time_in_recording=when)
                self._show(state, True, when)
            self._visible = state
        elif state is not None:
            self._meshcat.SetTransform(f"{STATES}/{state}", RigidTransform(p_W + self._lift),
                                       time_in_recording=when)


def _rotation(R: np.ndarray):
    from pydrake.math import RotationMatrix

    return RotationMatrix(R)


def save_static_html(meshcat, path: str | Path) -> Path:
    """Write ``meshcat.StaticHtml()`` (a self-contained offline replay) to ``path``."""
    from pfplan.outputs import atomic_write

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, meshcat.StaticHtml())
    return path


def quiet_meshcat():
    """A Meshcat on a free localhost port, made without Drake's "Meshcat listening" log line
    (for recording only: nobody is meant to connect)."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams

    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat(MeshcatParams(host="localhost", port=0))
    finally:
        logger.setLevel(level)
