"""Parts as FCL objects, configurations as poses, and the collision queries built on them.

Conventions (DESIGN.md §2): a configuration ``q`` (one value per task dof) is the pose
``X_WM`` of the moving part's frame M in the world W: translation ``x y z`` and
roll-pitch-yaw ``rx ry rz`` about fixed axes, applied x then y then z
(``R_WM = Rz(rz) @ Ry(ry) @ Rx(rx)``). Dofs not in the task are 0.

FCL pitfalls (shared/DEPENDENCIES.md): signed distance on touching shapes aborts the
process, so this module only ever calls ``fcl.collide`` (and never asks for signed
distance); boundaries are found by bisection with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np

from pfplan.errors import GeometryError
from pfplan.spec import ALL_DOFS, Part, Task


def rot_rpy(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rotation matrix of fixed-axis roll-pitch-yaw: ``Rz(rz) @ Ry(ry) @ Rx(rx)``."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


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


def shape_pose(part: Part) -> np.ndarray:
    """The 4x4 pose of a part's shape in the part frame (``position``, ``rpy``)."""
    X = np.eye(4)
    X[:3, :3] = rot_rpy(*part.rpy)
    X[:3, 3] = part.position
    return X


def part_vertices(part: Part) -> np.ndarray:
    """Corner points of a part's shape in the part frame, shape (k, 3).

    Boxes give 8 corners, convex parts their vertices, meshes their OBJ vertices, and
    cylinders 2 rings of 32 points (used for bounding spheres and features only).
    """
    if part.shape == "box":
        h = np.asarray(part.size) / 2
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    elif part.shape == "convex":
        local = np.asarray(part.vertices, dtype=float)
    elif part.shape == "mesh":
        local = read_obj_vertices(part.file)
    else:
        r, length = part.size
        a = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        local = np.vstack([np.c_[ring, np.full(32, -length / 2)], np.c_[ring, np.full(32, length / 2)]])
    X = shape_pose(part)
    return local @ X[:3, :3].T + X[:3, 3]


def read_obj_vertices(path: str | None) -> np.ndarray:
    """The ``v`` lines of an OBJ file as an (k, 3) array (meshes are used by their convex hull)."""
    if path is None:
        raise GeometryError("mesh part without a file")
    pts = [list(map(float, line.split()[1:4])) for line in Path(path).read_text().splitlines()
           if line.startswith("v ")]
    if len(pts) < 4:
        raise GeometryError(f"{path}: a mesh needs at least 4 vertices, found {len(pts)}")
    return np.asarray(pts)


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


def _fcl_geometry(part: Part):
    if part.shape == "box":
        return fcl.Box(*part.size)
    if part.shape == "cylinder":
        r, length = part.size
        return fcl.Cylinder(r, length)
    pts = np.asarray(part.vertices if part.shape == "convex" else read_obj_vertices(part.file), dtype=float)
    return convex_from_points(pts)


def convex_from_points(points: np.ndarray):
    """An ``fcl.Convex`` hull of points (faces from scipy's Qhull, outward-wound)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    faces = []
    for simplex, eq in zip(hull.simplices, hull.equations):
        a, b, c = points[simplex]
        if np.dot(np.cross(b - a, c - a), eq[:3]) < 0:
            simplex = simplex[[0, 2, 1]]
        faces.append([3, *simplex])
    return fcl.Convex(points.astype(float), len(faces), np.concatenate(faces).astype(np.int32))


@dataclass
class Scene:
    """The task's parts as FCL collision objects, ready for configuration queries.

    The moving object's transform is set per query; environment objects are fixed,
    optionally shifted by ``offset_W`` (a world translation, for perturbed trials).
    """

    task: Task
    moving: fcl.CollisionObject
    environment: list[fcl.CollisionObject]
    X_MS: np.ndarray  # moving shape in the moving part frame
    queries: int = 0

    def __post_init__(self):
        self._bool_request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
        self._axes = None
        if not any(self.task.rotational):
            self._axes = np.array(["xyz".index(d) for d in self.task.dofs])
            self.moving.setRotation(self.X_MS[:3, :3])

    @classmethod
    def from_task(cls, task: Task, offset_W: np.ndarray | None = None) -> "Scene":
        try:
            moving = fcl.CollisionObject(_fcl_geometry(task.moving), fcl.Transform())
            env = []
            for part in task.environment:
                X = shape_pose(part)
                if offset_W is not None:
                    X[:3, 3] += offset_W
                env.append(fcl.CollisionObject(_fcl_geometry(part), fcl.Transform(X[:3, :3], X[:3, 3])))
        except GeometryError:
            raise
        except Exception as exc:  # qhull or FCL refusing a degenerate shape
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise GeometryError(f"cannot build the parts' geometry: {first}") from None
        return cls(task=task, moving=moving, environment=env, X_MS=shape_pose(task.moving))

    def _place(self, q: np.ndarray) -> None:
        if self._axes is not None:  # translations only: the rotation never changes
            p = self.X_MS[:3, 3].copy()
            p[self._axes] += q
            self.moving.setTranslation(p)
            return
        X = pose_from_q(self.task.dofs, q) @ self.X_MS
        self.moving.setTransform(fcl.Transform(X[:3, :3], X[:3, 3]))

    def penetration(self, q: np.ndarray) -> np.ndarray:
        """Penetration depth (m) of the moving part into each environment part at ``q``; 0 if apart."""
        self._place(q)
        out = np.zeros(len(self.environment))
        for i, obj in enumerate(self.environment):
            req = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
            res = fcl.CollisionResult()
            self.queries += 1
            if fcl.collide(self.moving, obj, req, res):
                out[i] = max((c.penetration_depth for c in res.contacts), default=0.0)
        return out

    def colliding(self, q: np.ndarray, part: int | None = None, depth: float | None = None) -> bool:
        """Whether the moving part overlaps any (or one) environment part at ``q``.

        With ``depth`` it must penetrate deeper than that (m), so touching is not colliding;
        without it a plain yes/no ``collide`` is used (the fast path for sampling).
        """
        self._place(q)
        objs = self.environment if part is None else [self.environment[part]]
        for obj in objs:
            self.queries += 1
            if depth is None:
                if fcl.collide(self.moving, obj, self._bool_request, fcl.CollisionResult()):
                    return True
                continue
            req = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
            res = fcl.CollisionResult()
            if fcl.collide(self.moving, obj, req, res):
                if max((c.penetration_depth for c in res.contacts), default=depth + 1) > depth:
                    return True
        return False

    def contacts(self, q: np.ndarray, part: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """FCL contacts with one environment part: ``(p_W, n_W, depth)``, ``n_W`` from the part onto M.

        FCL's normal points from the first object (moving) to the second; it is flipped here
        so that it points out of the environment, onto the moving part (DESIGN.md §2).
        """
        self._place(q)
        req = fcl.CollisionRequest(num_max_contacts=8, enable_contact=True)
        res = fcl.CollisionResult()
        self.queries += 1
        fcl.collide(self.moving, self.environment[part], req, res)
        return [(np.array(c.pos), -np.array(c.normal), float(c.penetration_depth)) for c in res.contacts]


def check_start(task: Task, scene: Scene | None = None) -> None:
    """Refuse a start configuration inside an obstacle.

    Raises
    ------
    GeometryError
        Naming the part the start penetrates and by how much.
    """
    scene = scene or Scene.from_task(task)
    depth = scene.penetration(np.asarray(task.start.configuration))
    if np.any(depth > 1e-6):
        i = int(np.argmax(depth))
        raise GeometryError(
            f"start.configuration: {list(task.start.configuration)} puts {task.moving.name!r} "
            f"{depth[i] * 1000:.3g} mm inside {task.environment[i].name!r}; move the start into free space")
