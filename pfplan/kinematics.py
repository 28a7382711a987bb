"""Kinematics of a task's configuration (DESIGN.md §2): poses and point Jacobians of the dof chain.

A configuration ``q`` (one value per task dof) is the pose ``X_WM`` of the moving part's frame M
in the world W: translation ``x y z`` and roll-pitch-yaw ``rx ry rz`` about fixed axes
(``R_WM = Rz(rz) @ Ry(ry) @ Rx(rx)``). Dofs not in the task are 0. Pure numpy, no FCL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.dofs import world_axis
from pfplan.spec import ALL_DOFS


def rot_rpy(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rotation matrix of fixed-axis roll-pitch-yaw: ``Rz(rz) @ Ry(ry) @ Rx(rx)``."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def rotations_rpy(C: np.ndarray) -> np.ndarray:
    """Rotation matrices (k, 3, 3) of roll-pitch-yaw rows ``C`` (k, 3): each ``Rz @ Ry @ Rx`` (:func:`rot_rpy`).

    >>> C = np.array([[0.1, -0.2, 0.3], [0.0, 0.0, 1.0]])
    >>> bool(np.allclose(rotations_rpy(C)[0], rot_rpy(0.1, -0.2, 0.3), atol=1e-15, rtol=0))
    True
    """
    C = np.atleast_2d(np.asarray(C, dtype=float))
    c, s = np.cos(C), np.sin(C)
    k = len(C)
    one, zero = np.ones(k), np.zeros(k)
    Rx = np.stack([one, zero, zero, zero, c[:, 0], -s[:, 0], zero, s[:, 0], c[:, 0]], axis=1).reshape(k, 3, 3)
    Ry = np.stack([c[:, 1], zero, s[:, 1], zero, one, zero, -s[:, 1], zero, c[:, 1]], axis=1).reshape(k, 3, 3)
    Rz = np.stack([c[:, 2], -s[:, 2], zero, s[:, 2], c[:, 2], zero, zero, zero, one], axis=1).reshape(k, 3, 3)
    return Rz @ Ry @ Rx


def full_configurations(dofs: tuple[str, ...], Q: np.ndarray) -> np.ndarray:
    """The rows ``[x y z rx ry rz]`` (k, 6) of task configurations ``Q`` (k, n); missing dofs are 0."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    full = np.zeros((len(Q), 6))
    full[:, [ALL_DOFS.index(name) for name in dofs]] = Q
    return full


def full_configuration(dofs: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """The 6-vector ``[x y z rx ry rz]`` of a task configuration ``q`` (missing dofs are 0)."""
    full = np.zeros(6)
    for name, value in zip(dofs, q):
        full[ALL_DOFS.index(name)] = value
    return full


def pose_from_q(dofs: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """The 4x4 pose ``X_WM`` of the moving part frame for configuration ``q``."""
    c = full_configuration(dofs, q)
    X = np.eye(4)
    X[:3, :3] = rot_rpy(*c[3:])
    X[:3, 3] = c[:3]
    return X


@dataclass(frozen=True)
class ChainAt:
    """What the pose and the point Jacobians of the dof chain take from a configuration alone, computed
    once for the many points asked at one configuration (:func:`chain_at`; a hypothesis's normals at
    one ``q``: :func:`pfplan.features.normals_at`). :func:`pose_from_q` and :func:`point_jacobian` give
    the same values, bit for bit, with it and without it."""

    X: np.ndarray  #: (4, 4) ``X_WM`` (:func:`pose_from_q`)
    origin: np.ndarray  #: (3,) ``p_WM``, the frame's origin (m)
    axes: dict  #: rotational dof name -> its world axis at ``q`` (3,)


def chain_at(dofs: tuple[str, ...], q: np.ndarray) -> ChainAt:
    """The :class:`ChainAt` of configuration ``q`` (dof units).

    >>> c = chain_at(("x", "rz"), np.array([0.1, 0.5]))
    >>> bool(np.array_equal(c.X, pose_from_q(("x", "rz"), np.array([0.1, 0.5])))), c.origin.tolist()
    (True, [0.1, 0.0, 0.0])
    """
    c = full_configuration(dofs, q)
    return ChainAt(X=pose_from_q(dofs, q), origin=c[:3], axes=_turn_axes(c))


def _turn_axes(c: np.ndarray) -> dict:
    """The world axes of the turns at the full configuration ``c`` (6,): with ``R_WM = Rz Ry Rx``,
    ``Rz Ry e_x`` for ``rx``, ``Rz e_y`` for ``ry``, ``e_z`` for ``rz``."""
    eye = np.eye(3)
    Rz = rot_rpy(0.0, 0.0, c[5])
    return {"rx": Rz @ rot_rpy(0.0, c[4], 0.0) @ eye[0], "ry": Rz @ eye[1], "rz": eye[2]}


def point_jacobian(dofs: tuple[str, ...], q: np.ndarray, p_W: np.ndarray, chain: ChainAt | None = None) -> np.ndarray:
    """``J = dp_W/dq`` (3, n) of a point fixed in the moving frame, analytic.

    A translational dof moves the point along its world axis. A rotational dof turns it
    about its world axis through the frame's origin ``p_WM``, so its column is
    ``axis_W x (p_W - p_WM)``; with ``R_WM = Rz Ry Rx`` (:func:`pose_from_q`) the axes are
    ``Rz Ry e_x`` for ``rx``, ``Rz e_y`` for ``ry`` and ``e_z`` for ``rz``.

    Parameters
    ----------
    dofs : the task's dof names, in order.
    q : (n,) configuration (dof units: m, rad).
    p_W : (3,) the point in the world frame at ``q`` (m).
    chain : ``chain_at(dofs, q)``, when the caller has it (the same result, without recomputing it).

    Returns
    -------
    (3, n) array, m per dof unit (1 for translations, m/rad for rotations).

    >>> J = point_jacobian(("x", "rz"), np.array([0.1, 0.0]), np.array([0.1, 0.2, 0.0]))
    >>> J.round(12).tolist()
    [[1.0, -0.2], [0.0, 0.0], [0.0, 0.0]]
    """
    if chain is None:
        c = full_configuration(dofs, q)
        origin, axes = c[:3], _turn_axes(c)
    else:
        origin, axes = chain.origin, chain.axes
    lever = np.asarray(p_W, dtype=float) - origin
    # the columns as Python floats, stacked and transposed into a C-ordered (3, n) array: the values and
    # the layout of the former np.zeros filled column by column, without its per-column assignments
    return np.array([cross3(axes[d], lever) if d in axes else _UNIT_COLUMNS[d] for d in dofs]).T.copy()


_EYE = np.eye(3)
_EYE.setflags(write=False)
#: a translational dof's column of :func:`point_jacobian`, its world axis (Python floats)
_UNIT_COLUMNS = {d: _EYE[world_axis(d)].tolist() for d in ("x", "y", "z")}


def cross3(a: np.ndarray, b: np.ndarray) -> list[float]:
    """The cross product of two 3-vectors, as ``np.cross(a, b)`` computes it bit for bit (each
    component one rounded product less another, ``a1 b2 - a2 b1``, ...) without its array set-up.

    >>> cross3(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    [0.0, 0.0, 1.0]
    """
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]
