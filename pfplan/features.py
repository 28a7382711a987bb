"""Polytope features and basic contacts (DESIGN.md §3): what touches what, and its constraint.

A part's shape is used as a convex polytope (boxes and convex parts exactly; a cylinder by
the 32-sided prism of :func:`pfplan.geometry.part_vertices`), or, for a mesh, as the union of
its convex pieces (:mod:`pfplan.meshes`): a :class:`PiecewisePolytope`, whose features are
the part's, not the pieces' (coplanar piece faces are one face, collinear edges one edge), so
a face split between two pieces is one C-surface. A *feature* is one of its vertices, edges
or faces, named by part and index.

For two convex bodies in contact with normal ``n_W`` (out of the environment part, onto
the moving part), the touching features are the *support features*: the environment's
feature farthest along ``n_W`` and the moving part's farthest along ``-n_W``. That is
exact and does not depend on where FCL puts its contact points, so a contact is named by
this pair. A :class:`BasicContact` is such a pair with one side a face (vertex-face,
face-vertex, edge-face, face-face) or two edges (3-D); its constraint ``g(q) >= 0`` and
its generalized normal ``n(q) = J(q)^T n_W`` follow DESIGN.md §2-§3.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pfplan.arrays import norm
from pfplan.kinematics import ChainAt, chain_at, cross3, full_configurations, point_jacobian, pose_from_q, rotations_rpy

#: the part index of the moving part in a :class:`Feature` (environment parts count from 0)
MOVING = -1


@dataclass(frozen=True, order=True)
class Feature:
    """A vertex, edge or face of one part's polytope."""

    part: int  #: environment part index, or :data:`MOVING`
    kind: str  #: "vertex", "edge" or "face"
    index: int  #: index among the polytope's features of that kind


@dataclass(frozen=True)
class Polytope:
    """A convex polytope in its part's frame: vertices, edges, and faces with outward normals."""

    vertices: np.ndarray  #: (k, 3) corner points (m)
    edges: tuple[tuple[int, int], ...]  #: vertex index pairs
    faces: tuple[tuple[int, ...], ...]  #: vertex indices of each face
    normals: np.ndarray  #: (f, 3) outward unit normal of each face
    diameter: float  #: largest distance between two vertices (m)

    @classmethod
    def from_points(cls, points: np.ndarray) -> "Polytope":
        """The convex hull of ``points`` (k, 3), with coplanar hull facets merged into faces."""
        from scipy.spatial import ConvexHull

        pts = np.asarray(points, dtype=float)
        hull = ConvexHull(pts)
        used = np.unique(hull.simplices)
        pts = pts[used]
        diameter = float(np.max(np.linalg.norm(pts[:, None] - pts[None], axis=2)))
        tol = 1e-9 * max(diameter, 1e-12)
        faces, normals = [], []
        for eq in hull.equations:
            if any(abs(eq[:3] @ m - 1.0) < 1e-9 for m in normals):
                continue
            ids = tuple(int(i) for i in np.flatnonzero(np.abs(pts @ eq[:3] + eq[3]) <= tol))
            faces.append(ids)
            normals.append(eq[:3] / np.linalg.norm(eq[:3]))
        edges = sorted({(a, b) for a in range(len(pts)) for b in range(a + 1, len(pts))
                        if sum(a in f and b in f for f in faces) >= 2})
        return cls(vertices=pts, edges=tuple(edges), faces=tuple(faces), normals=np.asarray(normals),
                   diameter=diameter)

    def support(self, direction: np.ndarray, part: int, angle_tol: float = 1e-6) -> Feature | None:
        """The feature farthest along ``direction`` (part frame), or ``None`` if none fits.

        Vertices within ``angle_tol * diameter`` of the farthest one form the feature: one
        vertex, the two ends of an edge, or all the vertices of a face.

        >>> box = Polytope.from_points(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]))
        >>> box.support(np.array([0.0, 1.0, 0.0]), part=0).kind
        'face'
        >>> box.support(np.array([1.0, 1.0, 0.0]), part=0).kind
        'edge'
        """
        h = self.vertices @ np.asarray(direction, dtype=float)
        top = (h >= h.max() - angle_tol * self.diameter).nonzero()[0].tolist()
        return self.feature_with_vertices(top, part)

    def feature_with_vertices(self, ids, part: int) -> Feature | None:
        """The vertex, else the first edge, else the first face whose vertices are exactly ``ids``; None
        if there is none."""
        ids = frozenset(ids)
        if len(ids) == 1:
            return Feature(part, "vertex", next(iter(ids)))
        found = self._feature_of_vertices.get(ids)
        return None if found is None else Feature(part, *found)

    @cached_property
    def _feature_of_vertices(self) -> dict:
        """The first edge, else the first face, with each vertex set: ``frozenset -> (kind, index)``."""
        out: dict = {}
        for kind, features in (("edge", self.edges), ("face", self.faces)):
            for i, ids in enumerate(features):
                out.setdefault(frozenset(ids), (kind, i))
        return out

    def point(self, feature: Feature) -> np.ndarray:
        """A point of a feature (its first vertex), part frame (m)."""
        if feature.kind == "vertex":
            return self.vertices[feature.index]
        ids = self.edges[feature.index] if feature.kind == "edge" else self.faces[feature.index]
        return self.vertices[ids[0]]

    def edge_direction(self, index: int) -> np.ndarray:
        """Unit direction of an edge, part frame."""
        a, b = self.edges[index]
        d = self.vertices[b] - self.vertices[a]
        return d / np.linalg.norm(d)


@dataclass(frozen=True)
class PiecewisePolytope:
    """A part made of convex pieces, its features merged over the pieces (module docstring).

    It offers what :class:`BasicContact` reads of a :class:`Polytope` (``vertices``, ``edges``,
    ``faces``, ``normals``, ``point``, ``edge_direction``); a contact's features are found on the
    piece FCL reports (:meth:`support_on`) and renamed to the part's.
    """

    pieces: tuple[Polytope, ...]
    vertices: np.ndarray  #: (k, 3) distinct vertices of all pieces (m)
    edges: tuple[tuple[int, int], ...]  #: per merged line: its two extreme vertices
    faces: tuple[tuple[int, ...], ...]  #: per merged plane: the vertices of the piece faces on it
    normals: np.ndarray  #: (f, 3) outward unit normal of each merged face
    diameter: float
    maps: tuple[dict, ...] = ()  #: per piece: {("vertex"|"edge"|"face", piece index): part index}

    @classmethod
    def from_pieces(cls, pieces: list[np.ndarray], tol: float = 1e-9) -> "PiecewisePolytope":
        """Merge the features of convex pieces (each (k_i, 3) points); ``tol`` relative to the diameter."""
        polys = [Polytope.from_points(p) for p in pieces]
        allv = np.vstack([p.vertices for p in polys])
        diameter = float(np.linalg.norm(np.ptp(allv, axis=0)))
        eps = tol * diameter * 10
        verts: list[np.ndarray] = []
        vmaps = []
        for p in polys:
            ids = []
            for v in p.vertices:
                for k, w in enumerate(verts):
                    if np.max(np.abs(v - w)) <= eps:
                        ids.append(k)
                        break
                else:
                    verts.append(v)
                    ids.append(len(verts) - 1)
            vmaps.append(ids)
        V = np.asarray(verts)
        planes: list[tuple[np.ndarray, float]] = []
        face_sets: list[set] = []
        lines: list[tuple[np.ndarray, np.ndarray]] = []
        line_sets: list[set] = []
        maps = []
        for p, ids in zip(polys, vmaps):
            m = {("vertex", i): ids[i] for i in range(len(p.vertices))}
            for i, (face, n) in enumerate(zip(p.faces, p.normals)):
                d = float(n @ p.vertices[face[0]])
                for k, (m_n, m_d) in enumerate(planes):
                    if abs(n @ m_n - 1.0) < 1e-7 and abs(d - m_d) <= eps:
                        break
                else:
                    planes.append((n, d))
                    face_sets.append(set())
                    k = len(planes) - 1
                face_sets[k].update(ids[j] for j in face)
                m[("face", i)] = k
            for i, (a, b) in enumerate(p.edges):
                u = p.vertices[b] - p.vertices[a]
                u = u / np.linalg.norm(u)
                x0 = p.vertices[a] - (p.vertices[a] @ u) * u  # the line's point nearest the origin
                for k, (m_u, m_x) in enumerate(lines):
                    if abs(abs(u @ m_u) - 1.0) < 1e-7 and np.max(np.abs(x0 - m_x)) <= eps:
                        break
                else:
                    lines.append((u, x0))
                    line_sets.append(set())
                    k = len(lines) - 1
                line_sets[k].update((ids[a], ids[b]))
                m[("edge", i)] = k
            maps.append(m)
        edges = []
        for (u, _), members in zip(lines, line_sets):
            ms = sorted(members)
            t = V[ms] @ u
            edges.append((ms[int(np.argmin(t))], ms[int(np.argmax(t))]))
        return cls(pieces=tuple(polys), vertices=V, edges=tuple(edges),
                   faces=tuple(tuple(sorted(f)) for f in face_sets), normals=np.asarray([n for n, _ in planes]),
                   diameter=diameter, maps=tuple(maps))

    def support_on(self, piece: int, direction: np.ndarray, part: int, angle_tol: float = 1e-6) -> Feature | None:
        """The part's feature that is piece ``piece``'s support feature along ``direction``."""
        f = self.pieces[piece].support(direction, part, angle_tol)
        return None if f is None else Feature(part, f.kind, self.maps[piece][(f.kind, f.index)])

    def inner_point(self, kind: str, index: int) -> np.ndarray:
        """The centroid of the vertices of a piece that carries the part's feature ``(kind, index)`` (m):
        a point on the material's side of it, which the part's centroid need not be (an L-shape)."""
        for piece, m in zip(self.pieces, self.maps):
            if any(k == kind and v == index for (k, _), v in m.items()):
                return piece.vertices.mean(axis=0)
        return self.vertices.mean(axis=0)

    point = Polytope.point
    edge_direction = Polytope.edge_direction


@dataclass(frozen=True)
class BasicContact:
    """A basic contact: a pair of features that can touch, with its constraint and normal.

    Built by :meth:`from_features`; the geometry is kept in the parts' frames (moving part
    frame M, world W for the environment), so ``g`` and ``n`` can be evaluated at any ``q``.
    """

    moving: Feature
    env: Feature
    dofs: tuple[str, ...]
    scales: np.ndarray  #: (n,) dof units -> scaled coordinates (DESIGN.md §2)
    kind: str  #: "face-env" (the face is the environment's), "face-moving", or "edge-edge"
    p_M: np.ndarray  #: (3,) the moving feature's point, frame M (m)
    p_E: np.ndarray  #: (3,) the environment feature's point, frame W (m)
    axis_M: np.ndarray  #: (3,) face-moving: the face's outward normal; edge-edge: the edge; frame M
    axis_E: np.ndarray  #: (3,) face-env: the face's outward normal; edge-edge: the edge; frame W
    sign: float = 1.0  #: edge-edge: orientation of ``axis_M x axis_E`` out of the environment

    @classmethod
    def from_features(cls, dofs: tuple[str, ...], scales: np.ndarray, moving: Polytope, env: Polytope,
                      pair: tuple[Feature, Feature], q: np.ndarray) -> "BasicContact":
        """The basic contact of a feature pair met at configuration ``q`` (which orients edge-edge).

        Raises
        ------
        ValueError
            Neither feature is a face, and they are not two edges that cross.
        """
        f_mov, f_env = pair
        p_M, p_E = moving.point(f_mov), env.point(f_env)
        z = np.zeros(3)
        if f_env.kind == "face":
            return cls(f_mov, f_env, dofs, scales, "face-env", p_M, p_E, z, env.normals[f_env.index])
        if f_mov.kind == "face":
            return cls(f_mov, f_env, dofs, scales, "face-moving", p_M, p_E, moving.normals[f_mov.index], z)
        if f_mov.kind == f_env.kind == "edge":
            e_M, e_E = moving.edge_direction(f_mov.index), env.edge_direction(f_env.index)
            R = pose_from_q(dofs, q)[:3, :3]
            n = np.cross(R @ e_M, e_E)
            if np.linalg.norm(n) > 1e-9:  # oriented so that the moving part lies on the positive side
                inside = (moving.inner_point("edge", f_mov.index) if isinstance(moving, PiecewisePolytope)
                          else moving.vertices.mean(axis=0))  # a point of the (convex) material at the edge
                sign = 1.0 if n @ (R @ (inside - p_M)) > 0 else -1.0
                return cls(f_mov, f_env, dofs, scales, "edge-edge", p_M, p_E, e_M, e_E, sign)
        raise ValueError(f"features {f_mov} and {f_env} do not make a basic contact (no face, not two edges "
                         "that cross)")

    def _frame(self, q: np.ndarray, X: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World contact normal ``n_W`` (out of the environment), contact point, moving point (``X``:
        ``pose_from_q(dofs, q)`` when the caller has it)."""
        if X is None:
            X = pose_from_q(self.dofs, q)
        R, t = X[:3, :3], X[:3, 3]
        p_mov = R @ self.p_M + t
        if self.kind == "face-env":
            return self.axis_E, p_mov, p_mov
        if self.kind == "face-moving":
            return -(R @ self.axis_M), self.p_E, p_mov
        d_M = R @ self.axis_M
        n = np.array(cross3(d_M, self.axis_E)) * self.sign  # np.cross's bits, without its set-up
        # the contact point: the moving edge's line at its closest to the environment edge's line
        w, b = p_mov - self.p_E, d_M @ self.axis_E
        s = (b * (self.axis_E @ w) - d_M @ w) / (1.0 - b * b)
        return n / norm(n), p_mov + s * d_M, p_mov

    def g(self, q: np.ndarray) -> float:
        """The constraint ``n_W . (p_moving - p_env)`` (m): 0 on the C-surface, > 0 apart.

        >>> from pfplan.features import Feature as F
        >>> c = BasicContact(F(-1, "vertex", 0), F(0, "face", 0), ("x", "y"), np.ones(2), "face-env", np.zeros(3),
        ...                  np.zeros(3), np.zeros(3), np.array([0.0, 1.0, 0.0]))
        >>> c.g(np.array([0.3, 0.2]))
        0.2
        """
        n_W, _, p_mov = self._frame(q)
        return float(n_W @ (p_mov - self.p_E))

    def g_many(self, Q: np.ndarray) -> np.ndarray:
        """:meth:`g` at many configurations ``Q`` (k, n) at once (m), shape (k,).

        >>> from pfplan.features import Feature as F
        >>> c = BasicContact(F(-1, "vertex", 0), F(0, "face", 0), ("x", "rz"), np.ones(2), "face-env",
        ...                  np.array([0.1, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.array([0.0, 1.0, 0.0]))
        >>> bool(np.allclose(c.g_many(np.array([[0.0, 0.3], [0.2, -0.1]])),
        ...                  [c.g(np.array([0.0, 0.3])), c.g(np.array([0.2, -0.1]))], atol=1e-15, rtol=0))
        True
        """
        full = full_configurations(self.dofs, Q)
        R = rotations_rpy(full[:, 3:])
        p_mov = R @ self.p_M + full[:, :3]
        if self.kind == "face-env":
            n = np.broadcast_to(self.axis_E, p_mov.shape)
        elif self.kind == "face-moving":
            n = -(R @ self.axis_M)
        else:
            n = np.cross(R @ self.axis_M, self.axis_E) * self.sign
            n = n / np.linalg.norm(n, axis=1, keepdims=True)
        return np.einsum("ki,ki->k", n, p_mov - self.p_E)

    def normal_at(self, q: np.ndarray, chain: ChainAt | None = None) -> np.ndarray:
        """Unit generalized normal ``J(q)^T n_W`` in scaled coordinates (DESIGN.md §2), shape (n,).

        ``J`` is taken at the contact point (the moving vertex, the environment's vertex for
        a face of the moving part, the closest point of two edges); this is the direction of
        the gradient of :meth:`g`. ``chain``: ``chain_at(dofs, q)`` when the caller has it (the
        same value, bit for bit; :func:`normals_at`).
        """
        n_W, p_contact, _ = self._frame(q, None if chain is None else chain.X)
        v = point_jacobian(self.dofs, q, p_contact, chain).T @ n_W / self.scales
        size = norm(v)
        return v / size if size > 1e-12 else v


def normals_at(contacts, q: np.ndarray) -> np.ndarray:
    """(m, n) the :meth:`BasicContact.normal_at` of each of ``contacts`` (of one task) at one configuration
    ``q``, the pose and the chain's axes computed once for all of them (:func:`pfplan.kinematics.chain_at`):
    the same rows, bit for bit, as ``np.stack([c.normal_at(q) for c in contacts])``."""
    chain = chain_at(contacts[0].dofs, q)
    return np.stack([c.normal_at(q, chain) for c in contacts])
