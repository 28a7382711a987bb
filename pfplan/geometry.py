"""Parts' shapes in their frames: vertices, convex pieces, polytopes, and the scales of the dofs.

Conventions (DESIGN.md §2): a configuration ``q`` (one value per task dof) is the pose
``X_WM`` of the moving part's frame M in the world W: translation ``x y z`` and
roll-pitch-yaw ``rx ry rz`` about fixed axes, applied x then y then z
(``R_WM = Rz(rz) @ Ry(ry) @ Rx(rx)``). Dofs not in the task are 0; the poses and Jacobians
of the chain are in :mod:`pfplan.kinematics`. The parts as FCL collision objects, and the
collision queries on them, are :mod:`pfplan.fcl_scene`.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from pfplan.errors import GeometryError
from pfplan.kinematics import rot_rpy
from pfplan.spec import Part, Task


def shape_pose(part: Part) -> np.ndarray:
    """The 4x4 pose of a part's shape in the part frame (``position``, ``rpy``)."""
    X = np.eye(4)
    X[:3, :3] = rot_rpy(*part.rpy)
    X[:3, 3] = part.position
    return X


def part_vertices(part: Part) -> np.ndarray:
    """Corner points of a part's shape in the part frame, shape (k, 3).

    Boxes give 8 corners, convex parts their vertices, meshes their vertices (scaled to
    metres), and cylinders 2 rings of 32 points (used for bounding spheres and features only).
    """
    if part.shape == "box":
        h = np.asarray(part.size) / 2
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    elif part.shape == "convex":
        local = np.asarray(part.vertices, dtype=float)
    elif part.shape == "mesh":
        local = mesh_info(part).vertices
    else:
        r, length = part.size
        a = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        local = np.vstack([np.c_[ring, np.full(32, -length / 2)], np.c_[ring, np.full(32, length / 2)]])
    X = shape_pose(part)
    return local @ X[:3, :3].T + X[:3, 3]


def mesh_info(part: Part):
    """The :class:`~pfplan.meshes.MeshInfo` of a mesh part (read once per file, scale, fillet tolerance
    and bytes), its fillets merged into sharp edges (:mod:`pfplan.fillets`): the geometry the planner uses."""
    if part.file is None:
        raise GeometryError(f"{part.name}: mesh part without a file")
    stat = Path(part.file).stat() if Path(part.file).exists() else None
    return _mesh_info(part.file, part.scale, part.fillet_tolerance or 0.0, stat.st_mtime_ns if stat else 0,
                      stat.st_size if stat else 0)


@lru_cache(maxsize=32)
def _mesh_info(file: str, scale: float, fillet_tolerance: float, mtime: int, size: int):
    from pfplan.meshes import read_mesh

    return read_mesh(file, scale, fillet_tolerance)


def part_pieces(part: Part, tolerance: float = 1e-5) -> tuple[np.ndarray, ...]:
    """Convex pieces of a part's shape, each (k_i, 3) points in the shape frame (m).

    One piece for a box, a cylinder's prism or a convex part; a mesh's decomposition
    (:func:`pfplan.meshes.decompose`, cached on disk) otherwise.
    """
    if part.shape != "mesh":
        X = shape_pose(part)
        return ((part_vertices(part) - X[:3, 3]) @ X[:3, :3],)
    return mesh_decomposition(part, tolerance).pieces


def mesh_decomposition(part: Part, tolerance: float = 1e-5):
    """The checked :class:`~pfplan.meshes.Decomposition` of a mesh part (on-disk cache by file hash)."""
    from pfplan.meshes import mesh_key

    mesh_info(part)  # refuses a missing, empty or unreadable file first
    return _decomposition(part, tolerance, mesh_key(part.file, part.scale, tolerance, part.fillet_tolerance or 0.0))


@lru_cache(maxsize=32)
def _decomposition(part: Part, tolerance: float, key: str):
    from pfplan.meshes import decompose

    return decompose(mesh_info(part), tolerance, key)


def bounding_radius(part: Part) -> float:
    """Radius of the smallest sphere about the part frame's origin that holds the shape (m)."""
    return float(np.max(np.linalg.norm(part_vertices(part), axis=1)))


def scale_length(task: Task) -> float:
    """The characteristic length ``L`` of DESIGN.md §2 (m)."""
    return task.scale_length if task.scale_length is not None else bounding_radius(task.moving)


def dof_scales(task: Task) -> np.ndarray:
    """Per-dof factors from dof units to scaled coordinates: 1 for translations, ``L`` for rotations."""
    L = scale_length(task)
    return np.array([L if r else 1.0 for r in task.rotational])

def part_polytope(part: Part, tolerance: float = 1e-5, shift: np.ndarray | None = None):
    """The features of a part in its part frame (plus ``shift``): a ``Polytope``, or for a mesh of
    several pieces a :class:`~pfplan.features.PiecewisePolytope`."""
    from pfplan.features import PiecewisePolytope, Polytope

    shift = np.zeros(3) if shift is None else np.asarray(shift, dtype=float)
    if part.shape != "mesh":
        return Polytope.from_points(part_vertices(part) + shift)
    X = shape_pose(part)
    pieces = [p @ X[:3, :3].T + X[:3, 3] + shift for p in part_pieces(part, tolerance)]
    if len(pieces) == 1:
        return Polytope.from_points(pieces[0])
    return PiecewisePolytope.from_pieces(pieces)
