"""The task's parts as FCL collision objects, and the collision queries on them: the FCL contact oracle.

:class:`Scene` implements :class:`~pfplan.oracle.ContactOracle` (batched yes/no collisions,
penetration depths, contacts with their features, certified clearances); the parts' shapes
come from :mod:`pfplan.geometry`, the poses from :mod:`pfplan.kinematics`.

FCL pitfalls (shared/DEPENDENCIES.md): signed distance on touching shapes aborts the
process, so this module only ever calls ``fcl.collide`` (and never asks for signed
distance); boundaries are found by bisection with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

from pfplan.bases import hull_triangles
from pfplan.box_overlap import box_pair_decisions
from pfplan.dofs import world_axes
from pfplan.errors import GeometryError
from pfplan.geometry import part_pieces, part_polytope, shape_pose
from pfplan.kinematics import full_configurations, pose_from_q, rotations_rpy
from pfplan.spec import Part, Task


def _fcl_geometries(part: Part, tolerance: float) -> list:
    """The FCL shapes of a part, in its shape frame: one, or one ``Convex`` per mesh piece."""
    if part.shape == "box":
        return [fcl.Box(*part.size)]
    if part.shape == "cylinder":
        r, length = part.size
        return [fcl.Cylinder(r, length)]
    if part.shape == "convex":
        return [convex_from_points(np.asarray(part.vertices, dtype=float))]
    return [convex_from_points(p) for p in part_pieces(part, tolerance)]


def convex_from_points(points: np.ndarray):
    """An ``fcl.Convex`` hull of points (faces from scipy's Qhull, outward-wound)."""
    tris = hull_triangles(points)
    faces = np.column_stack([np.full(len(tris), 3), tris]).ravel()
    return fcl.Convex(points.astype(float), len(tris), faces.astype(np.int32))


#: certified clearances are shrunk by this much (m), so that a point they settle is one FCL's
#: ``collide`` (exact for boxes, to its GJK tolerance for convex shapes) classifies the same way
CLEARANCE_MARGIN = 1e-6


@dataclass
class Scene:
    """The task's parts as FCL collision objects: the FCL :class:`~pfplan.oracle.ContactOracle`.

    The moving object's transform is set per query; environment objects are fixed,
    optionally shifted by ``offset_W`` (a world translation, for perturbed trials). An
    environment part is a list of objects: one, or one per convex piece of a mesh
    (:mod:`pfplan.meshes`); a query about a part asks each of its pieces, so the part is
    their union. So is the moving part: a non-convex moving mesh is its convex pieces, all
    placed at the same pose, and a query asks every (moving piece, environment piece) pair.
    """

    task: Task
    moving: list[fcl.CollisionObject]  #: the moving part's pieces (one unless it is a non-convex mesh)
    environment: list[list[fcl.CollisionObject]]  #: per environment part: its pieces
    X_MS: np.ndarray  # moving shape in the moving part frame
    polytopes: dict  #: part index (``features.MOVING`` for the moving part) -> its (piecewise) polytope
    queries: int = 0  #: FCL calls made
    decided: int = 0  #: yes/no queries settled without FCL (:mod:`pfplan.box_overlap`)

    def __post_init__(self):
        self._bool_request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
        # an environment part's support feature along a contact normal, by (part, normal bytes):
        # box contacts meet the same few normals again and again (:meth:`contacts`)
        self._env_support: dict = {}
        self._axes = None
        self._boxes = None
        # the side lengths of the parts that are one FCL box (``fcl.Box(*size)``), else None
        self._moving_side = np.asarray(self.task.moving.size, dtype=float) if self.task.moving.shape == "box" else None
        self._box_sides = [np.asarray(p.size, dtype=float) if p.shape == "box" else None for p in self.task.environment]
        if not any(self.task.rotational):
            from pfplan.features import PiecewisePolytope

            self._axes = world_axes(self.task.dofs)
            for obj in self.moving:
                obj.setRotation(self.X_MS[:3, :3])
            # translations only: world boxes of the moving shape (at q = 0) and of every piece, so a
            # query skips the pieces whose box the moving part's box does not reach
            from pfplan.features import MOVING

            mov = self.polytopes[MOVING].vertices
            pad = 0.02 * float(np.ptp(mov)) if self.task.moving.shape == "cylinder" else 1e-9
            self._moving_box = np.stack([mov.min(axis=0) - pad, mov.max(axis=0) + pad])
            self._boxes = [[_aabb(piece) for piece in poly.pieces] if isinstance(poly, PiecewisePolytope)
                           else [np.array([[-np.inf] * 3, [np.inf] * 3])]
                           for i, poly in sorted(self.polytopes.items()) if i != MOVING]

    @classmethod
    def from_task(cls, task: Task, offset_W: np.ndarray | None = None) -> "Scene":
        """Build the FCL objects of a task.

        Raises
        ------
        GeometryError
            A shape FCL or Qhull refuses, or a mesh that cannot be read or split within
            ``planning.mesh_tolerance``.
        """
        from pfplan.features import MOVING

        tol = task.planning.mesh_tolerance
        try:
            moving = [fcl.CollisionObject(g, fcl.Transform()) for g in _fcl_geometries(task.moving, tol)]
            env = []
            for part in task.environment:
                X = shape_pose(part)
                if offset_W is not None:
                    X[:3, 3] += offset_W
                env.append([fcl.CollisionObject(g, fcl.Transform(X[:3, :3], X[:3, 3]))
                            for g in _fcl_geometries(part, tol)])
            shift = np.zeros(3) if offset_W is None else np.asarray(offset_W, dtype=float)
            polytopes = {MOVING: part_polytope(task.moving, tol)}
            polytopes.update({i: part_polytope(p, tol, shift) for i, p in enumerate(task.environment)})
        except GeometryError:
            raise
        except Exception as exc:  # qhull or FCL refusing a degenerate shape
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise GeometryError(f"cannot build the parts' geometry: {first}") from None
        return cls(task=task, moving=moving, environment=env, X_MS=shape_pose(task.moving), polytopes=polytopes)

    def _place(self, q: np.ndarray, X_WM: np.ndarray | None = None) -> None:
        """Put the moving objects at ``q`` (``X_WM``: its pose, when the caller has it already)."""
        if self._axes is not None:  # translations only: the rotation never changes
            p = self.X_MS[:3, 3].copy()
            p[self._axes] += q
            for obj in self.moving:
                obj.setTranslation(p)
            return
        X = (pose_from_q(self.task.dofs, q) if X_WM is None else X_WM) @ self.X_MS
        for obj in self.moving:
            obj.setTransform(fcl.Transform(X[:3, :3], X[:3, 3]))

    def _colliding(self, part: int | None, near: list | None = None) -> bool:
        parts = range(len(self.environment)) if part is None else [part]
        for i in parts:
            for j, obj in enumerate(self.environment[i]):
                if near is not None and not near[i][j]:
                    continue
                for mov in self.moving:
                    self.queries += 1
                    if fcl.collide(mov, obj, self._bool_request, fcl.CollisionResult()):
                        return True
        return False

    def _near(self, Q: np.ndarray) -> list | None:
        """Translations only: per part, per piece, (k,) whether the boxes overlap at each ``Q[i]``."""
        if self._boxes is None:
            return None
        shift = np.zeros((len(Q), 3))
        shift[:, self._axes] = Q
        lo, hi = self._moving_box[0] + shift, self._moving_box[1] + shift
        return [[np.all((lo <= b[1]) & (hi >= b[0]), axis=1) for b in boxes] for boxes in self._boxes]

    def _shape_poses(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the moving shape at configurations ``Q`` (k, n): rotations (k, 3, 3), translations (k, 3)."""
        full = full_configurations(self.task.dofs, Q)
        R_WM = rotations_rpy(full[:, 3:])
        R = R_WM @ self.X_MS[:3, :3]
        t = R_WM @ self.X_MS[:3, 3] + full[:, :3]
        return R, t

    def colliding_by_fcl_alone(self, Q: np.ndarray, part: int | None = None) -> np.ndarray:
        """:meth:`colliding_many` with every pair asked of FCL, in order, stopping at the first hit: the
        reference the box-pair decisions (:mod:`pfplan.box_overlap`) are checked against. Not counted
        in :attr:`queries`."""
        R, t = self._shape_poses(Q)
        request = self._bool_request
        envs = range(len(self.environment)) if part is None else [part]
        objs = [obj for i in envs for obj in self.environment[i]]
        out = np.zeros(len(Q), dtype=bool)
        for k in range(len(Q)):
            for mov in self.moving:
                mov.setRotation(R[k])
                mov.setTranslation(t[k])
            out[k] = any(fcl.collide(m, o, request, fcl.CollisionResult()) for o in objs for m in self.moving)
        return out

    def colliding_many(self, Q: np.ndarray, part: int | None = None) -> np.ndarray:
        """(k,) bool: whether the moving part overlaps any (or one) environment part at each ``Q[i]``.

        A plain yes/no ``collide``, stopping at the first part hit (the fast path for sampling);
        with translations only, pieces whose bounding box is out of reach are not asked. With
        rotations the poses are computed for all of ``Q`` at once, and a pair of boxes is asked
        only where its separating-axis values leave FCL's answer open (:meth:`_colliding_turned`).
        """
        Q = np.asarray(Q, dtype=float)
        out = np.empty(len(Q), dtype=bool)
        if self._axes is None:
            return self._colliding_turned(Q, part)
        near = self._near(Q)
        for k, q in enumerate(Q):
            self._place(q)
            out[k] = self._colliding(part, None if near is None else [[m[k] for m in row] for row in near])
        return out

    def _colliding_turned(self, Q: np.ndarray, part: int | None) -> np.ndarray:
        """:meth:`colliding_many` with rotations: pair by pair, FCL asked only where a box pair's
        separating-axis values leave the answer open (:func:`pfplan.box_overlap.box_pair_decisions`;
        every other pair, e.g. a convex piece, is asked at every configuration not hit yet)."""
        R, t = self._shape_poses(Q)
        hit = np.zeros(len(Q), dtype=bool)
        request, collide, result = self._bool_request, fcl.collide, fcl.CollisionResult
        for i in range(len(self.environment)) if part is None else [part]:
            for obj in self.environment[i]:
                for mov in self.moving:
                    rows = np.flatnonzero(~hit)
                    if not len(rows):
                        return hit
                    if self._moving_side is not None and self._box_sides[i] is not None:
                        apart, overlapping = box_pair_decisions(R[rows], t[rows], self._moving_side, obj.getRotation(),
                                                                obj.getTranslation(), self._box_sides[i])
                        hit[rows[overlapping]] = True
                        self.decided += len(rows) - int((~apart & ~overlapping).sum())
                        rows = rows[~apart & ~overlapping]
                    self.queries += len(rows)
                    for k in rows:
                        mov.setRotation(R[k])
                        mov.setTranslation(t[k])
                        if collide(mov, obj, request, result()):
                            hit[k] = True
        return hit

    def clearance_many(self, Q: np.ndarray, part: int) -> np.ndarray:
        """(k,) a certified clearance (m) of the moving part from environment part ``part`` at each ``Q[i]``.

        ``c > 0``: the parts are at least ``c`` apart; ``c < 0``: they overlap, and every motion
        that moves no point of the moving part by ``-c`` or more keeps them overlapping; 0:
        touching, or nothing certified. From separating axes of the parts' polytopes
        (:func:`pfplan.separation.separation_many`), not from FCL (whose box distance can
        overestimate), shrunk by ``CLEARANCE_MARGIN`` so that FCL's ``collide`` agrees.
        Certified for boxes, convex parts and mesh pieces; a cylinder (a prism here, a true
        cylinder in FCL) gives 0 everywhere.
        """
        from pfplan.features import MOVING, PiecewisePolytope
        from pfplan.separation import separation_many

        Q = np.asarray(Q, dtype=float)
        if "cylinder" in (self.task.moving.shape, self.task.environment[part].shape):
            return np.zeros(len(Q))
        full = full_configurations(self.task.dofs, Q)
        R, t = rotations_rpy(full[:, 3:]), full[:, :3]  # the moving polytope is in the part frame
        env, mov = self.polytopes[part], self.polytopes[MOVING]
        pieces = env.pieces if isinstance(env, PiecewisePolytope) else (env,)
        movers = mov.pieces if isinstance(mov, PiecewisePolytope) else (mov,)
        # the unions' clearance: the least over the pairs of pieces (apart: the nearest pair; overlapping:
        # the deepest pair, which stays overlapping under any smaller motion)
        c = np.min([separation_many(m, R, t, piece) for piece in pieces for m in movers], axis=0)
        return np.where(np.abs(c) > CLEARANCE_MARGIN, c - np.sign(c) * CLEARANCE_MARGIN, 0.0)

    @property
    def motion_radius(self) -> float:
        """A bound (m) on how far a point of the moving shape lies from the part frame's origin.

        A change ``dq`` of the configuration moves no point of the shape farther than
        ``|dq_translations| + motion_radius * sum |dq_rotations|`` (rotations turn about
        world axes through the frame's origin, and roll-pitch-yaw angles turn the frame by at
        most the sum of their changes).
        """
        from pfplan.features import MOVING

        return float(np.max(np.linalg.norm(self.polytopes[MOVING].vertices, axis=1)))

    def penetration_many(self, Q: np.ndarray) -> np.ndarray:
        """(k, parts) penetration depth (m) of the moving part into each environment part; 0 if apart.

        For a part of several pieces, the deepest penetration into one of them.
        """
        out = np.zeros((len(Q), len(self.environment)))
        for k, q in enumerate(Q):
            self._place(q)
            for i, pieces in enumerate(self.environment):
                for obj in pieces:
                    for mov in self.moving:
                        req = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
                        res = fcl.CollisionResult()
                        self.queries += 1
                        if fcl.collide(mov, obj, req, res):
                            out[k, i] = max(out[k, i], max((c.penetration_depth for c in res.contacts), default=0.0))
        return out

    def contacts(self, q: np.ndarray, part: int | None = None) -> list:
        """FCL contacts (:class:`~pfplan.oracle.Contact`) with every (or one) environment part at ``q``.

        FCL's normal points from the first object (moving) to the second; it is flipped here
        so that it points out of the environment, onto the moving part (DESIGN.md §2). The
        features are the support features along the normal (``Polytope.support`` of each side, the moving
        part's along the normal turned into its frame),
        for a mesh found on the piece touched and named as the part's features.
        """
        from pfplan.features import MOVING, PiecewisePolytope
        from pfplan.oracle import Contact

        X_WM = pose_from_q(self.task.dofs, q)
        self._place(q, X_WM)
        R_WM = X_WM[:3, :3]
        moving = self.polytopes[MOVING]
        out = []
        for i in range(len(self.environment)) if part is None else [part]:
            env = self.polytopes[i]
            for j, obj in enumerate(self.environment[i]):
                for m, mov in enumerate(self.moving):
                    req = fcl.CollisionRequest(num_max_contacts=8, enable_contact=True)
                    res = fcl.CollisionResult()
                    self.queries += 1
                    fcl.collide(mov, obj, req, res)
                    pairs: dict[bytes, tuple | None] = {}
                    for c in res.contacts:
                        n_W = -np.array(c.normal)
                        key = n_W.tobytes()
                        if key not in pairs:
                            d_M = R_WM.T @ -n_W
                            if isinstance(env, PiecewisePolytope):
                                f_env = env.support_on(j, n_W, i)
                            else:  # kept: box contacts meet the same few normals again and again
                                if (i, key) not in self._env_support:
                                    self._env_support[(i, key)] = env.support(n_W, i)
                                f_env = self._env_support[(i, key)]
                            f_mov = (moving.support_on(m, d_M, MOVING) if isinstance(moving, PiecewisePolytope)
                                     else moving.support(d_M, MOVING))
                            pairs[key] = None if f_env is None or f_mov is None else (f_mov, f_env)
                        out.append(Contact(p_W=np.array(c.pos), n_W=n_W, depth=float(c.penetration_depth), part=i,
                                           features=pairs[key]))
        return out

    def polytope(self, part: int):
        """The :class:`~pfplan.features.Polytope` of a part (``features.MOVING``: the moving part, frame M)."""
        return self.polytopes[part]


def _aabb(piece, pad: float = 1e-9) -> np.ndarray:
    """(2, 3) world bounding box of a convex piece (a ``Polytope`` in the world frame), padded (m)."""
    return np.stack([piece.vertices.min(axis=0) - pad, piece.vertices.max(axis=0) + pad])


def check_start(task: Task, scene: Scene | None = None) -> None:
    """Refuse a start configuration inside an obstacle.

    Raises
    ------
    GeometryError
        Naming the part the start penetrates and by how much.
    """
    scene = scene or Scene.from_task(task)
    depth = scene.penetration_many(np.asarray(task.start.configuration, dtype=float)[None])[0]
    if np.any(depth > 1e-6):
        i = int(np.argmax(depth))
        raise GeometryError(
            (f"{task.source}: " if task.source else "")
            + f"start.configuration: {list(task.start.configuration)} puts {task.moving.name!r} "
            f"{depth[i] * 1000:.3g} mm inside {task.environment[i].name!r}; move the start into free space"
            + _unit_hint(task, scene))


#: a part larger than this (m) in a fine-motion task was almost surely written in millimetres
HUGE_PART = 1.0


def _unit_hint(task: Task, scene: Scene) -> str:
    """A clause naming the parts bigger than :data:`HUGE_PART` (sizes are in metres), or ``""``."""
    from pfplan.features import MOVING

    names = [task.moving.name if i == MOVING else task.environment[i].name for i, poly in scene.polytopes.items()
             if float(np.ptp(np.asarray(poly.vertices, float), axis=0).max()) > HUGE_PART]
    if not names:
        return ""
    return (f" (part {', '.join(repr(n) for n in names)} spans more than {HUGE_PART:g} m: sizes, positions and "
            "vertices are in metres, e.g. size: [0.008, 0.02, 0.01] for 8 x 20 x 10 mm)")
