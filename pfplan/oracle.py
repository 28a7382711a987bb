"""The contact oracle: the collision queries the contact space and the partition make.

:class:`ContactOracle` is what the planner asks of the geometry; the FCL scene
(:class:`pfplan.fcl_scene.Scene`) implements it, and so does :class:`HalfSpaceOracle`, an
analytic fake (a moving polytope against planes) with which unit tests check exact
values fast and without FCL.

Conventions: configurations ``q`` in dof units (DESIGN.md §2); environment parts are
numbered in task-file order; a contact normal ``n_W`` points out of the environment part,
onto the moving part; depths are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from pfplan.features import MOVING, Feature, Polytope
from pfplan.kinematics import pose_from_q


@dataclass(frozen=True)
class Contact:
    """One contact point between the moving part and an environment part."""

    p_W: np.ndarray  #: (3,) contact point, world frame (m)
    n_W: np.ndarray  #: (3,) unit normal out of the environment part, onto the moving part
    depth: float  #: penetration depth (m)
    part: int  #: the environment part's index
    features: tuple[Feature, Feature] | None  #: (moving, environment) features touching; None: not identified


@runtime_checkable
class ContactOracle(Protocol):
    """Collision and contact queries at configurations of the moving part.

    An oracle may also offer ``clearance_many(Q, part)`` (certified clearances, m) and
    ``motion_radius`` (m), as :class:`pfplan.fcl_scene.Scene` does; with them the contact
    space classifies its grid coarse to fine under rotation (:func:`pfplan.boundary_search.classify_grid`).
    """

    queries: int  #: number of queries answered so far (a cost measure)

    def colliding_many(self, Q: np.ndarray, part: int | None = None) -> np.ndarray:
        """(k,) bool: whether the moving part overlaps any (or one) environment part at each ``Q[i]``."""

    def penetration_many(self, Q: np.ndarray) -> np.ndarray:
        """(k, parts) penetration depth (m) into each environment part; 0 where apart."""

    def contacts(self, q: np.ndarray, part: int | None = None) -> list[Contact]:
        """The contacts at one configuration with every (or one) environment part."""

    def polytope(self, part: int) -> Polytope:
        """The polytope its features index: the moving part's (:data:`~pfplan.features.MOVING`) in
        the part frame, an environment part's in the world frame."""


@dataclass
class HalfSpaceOracle:
    """An analytic contact oracle: a moving polytope against half-spaces.

    Environment part ``i`` is the half-space ``{x : normals[i] . x <= offsets[i]}`` (its
    outward unit normal points into free space). The moving polytope penetrates part ``i``
    when one of its vertices lies strictly inside; the depth is that of its deepest vertex,
    and each vertex inside gives one contact at the vertex, with the plane's normal.

    >>> from pfplan.features import Polytope
    >>> cube = Polytope.from_points(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]) * 0.04)
    >>> floor = HalfSpaceOracle(("x", "y"), cube, np.array([[0.0, 1.0, 0.0]]), np.array([0.0]))
    >>> floor.colliding_many(np.array([[0.0, 0.01], [0.0, -0.01]])).tolist()
    [False, True]
    >>> [round(c.depth, 6) for c in floor.contacts(np.array([0.0, -0.01]))]
    [0.01, 0.01, 0.01, 0.01]
    """

    dofs: tuple[str, ...]
    moving: Polytope  #: the moving part's polytope, part frame
    normals: np.ndarray  #: (parts, 3) outward unit normals of the planes
    offsets: np.ndarray  #: (parts,) plane offsets (m)
    queries: int = 0

    def _depths(self, q: np.ndarray) -> np.ndarray:
        """(parts, vertices) how far each moving vertex lies inside each half-space (m)."""
        X = pose_from_q(self.dofs, q)
        p_W = self.moving.vertices @ X[:3, :3].T + X[:3, 3]
        return self.offsets[:, None] - self.normals @ p_W.T

    def colliding_many(self, Q: np.ndarray, part: int | None = None) -> np.ndarray:
        Q = np.atleast_2d(Q)
        self.queries += len(Q) * (len(self.offsets) if part is None else 1)
        rows = slice(None) if part is None else [part]
        return np.array([bool(np.any(self._depths(q)[rows] > 0)) for q in Q], dtype=bool)

    def penetration_many(self, Q: np.ndarray) -> np.ndarray:
        Q = np.atleast_2d(Q)
        self.queries += len(Q) * len(self.offsets)
        return np.array([np.maximum(self._depths(q).max(axis=1), 0.0) for q in Q]).reshape(len(Q), -1)

    def contacts(self, q: np.ndarray, part: int | None = None) -> list[Contact]:
        parts = range(len(self.offsets)) if part is None else [part]
        depths = self._depths(q)
        X = pose_from_q(self.dofs, q)
        out = []
        for i in parts:
            self.queries += 1
            n_W = self.normals[i]
            mov = self.moving.support(X[:3, :3].T @ -n_W, MOVING)
            pair = (mov, Feature(i, "face", 0)) if mov is not None else None
            for k in np.flatnonzero(depths[i] > 0):
                p_W = X[:3, :3] @ self.moving.vertices[k] + X[:3, 3]
                out.append(Contact(p_W=p_W, n_W=n_W.copy(), depth=float(depths[i, k]), part=i, features=pair))
        return out

    def polytope(self, part: int) -> Polytope:
        if part == MOVING:
            return self.moving
        point = self.normals[part] * self.offsets[part]
        return Polytope(vertices=point[None], edges=(), faces=((0,),), normals=self.normals[part][None],
                        diameter=0.0)
