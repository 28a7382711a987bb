"""SP labels from the contact constraints (DESIGN.md §3, §11): ``h in P(q_hat)`` decided exactly.

With translational dofs every basic contact's constraint is affine, ``g_k(q) = a_k . q + b_k``
(m; 0 on the C-surface, > 0 apart), so every set below is a polyhedron:

* environment part ``P``'s C-obstacle is ``{q : g_j(q) < 0 for all contacts j of P}`` (two
  convex parts overlap when no basic contact's plane separates them);
* a hypothesis ``h`` (one C-surface, or a formation of several) is
  ``C_h = {g_k = 0 (k in h), g_j <= 0 (the other contacts j of the parts h touches)}``
  minus the other parts' C-obstacles: for each other part ``Q`` whose C-obstacle it enters,
  some contact ``j`` of ``Q`` has ``g_j >= 0``. So ``C_h`` is a union of convex *pieces*,
  one per choice of those ``j``;
* ``h in P(q_hat)`` when a piece meets the box ``q_hat ± U``: a small LP
  (:meth:`ContactModel.meets`, scipy's HiGHS). For many configurations at once the same
  question is a half-space test: each piece grown by the box (the convex hull of its
  vertices plus the box corners, :meth:`ContactModel.labels`); both give the same answer,
  and a test checks so.

The constraints come from the contacts discovery found (:mod:`pfplan.on_demand.discovery`);
a label of ``q_hat`` is asked only once the blocks within 2 U of it (U beyond its box) were
sampled, so every contact whose constraint can matter there is known (an assumption: a C-surface
that comes within U of the box without a lattice sample there would be missed). The pieces are bounded by the domain widened by
``BOUND`` U (labels are asked for inside the workspace only).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, product

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from pfplan.on_demand.discovery import Contact, Discovery

#: the pieces are bounded by the domain widened by this many U (beyond any box a label asks about)
BOUND = 4.0
#: slack (m) of the half-space tests and of the vertex enumeration's feasibility
TOL = 1e-10


@dataclass(frozen=True)
class Piece:
    """A convex piece of ``C_h``: ``A_eq q = b_eq``, ``A_ub q <= b_ub`` (q in dof units)."""

    A_eq: np.ndarray  #: (e, n)
    b_eq: np.ndarray  #: (e,)
    A_ub: np.ndarray  #: (u, n); the bounding box of the sampled region included
    b_ub: np.ndarray  #: (u,)
    vertices: np.ndarray  #: (v, n) its vertices (empty: the piece is empty)
    grown_A: np.ndarray  #: (f, n) the piece grown by the box ``± U``: ``grown_A q + grown_b <= 0``
    grown_b: np.ndarray  #: (f,)


@dataclass(frozen=True)
class HypothesisModel:
    """A contact hypothesis as constraints: its surfaces (indices into the model's ``surfaces``)."""

    surfaces: tuple[int, ...]
    pieces: tuple[Piece, ...]
    keys: tuple = ()  #: the surfaces' contact keys (stable as discovery goes on)
    middle: np.ndarray | None = None  #: (n,) the mean vertex of its first piece within the domain


def affine(contact: Contact, n: int, eps: float = 1e-4) -> tuple[np.ndarray, float]:
    """``(a, b)`` with ``g(q) = a . q + b`` for a contact of a translational task (a by central
    differences, exact for an affine ``g``).

    Raises
    ------
    ValueError
        ``g`` is not affine (a rotational dof).
    """
    q0 = np.asarray(contact.samples[0], dtype=float)
    g = contact.contact.g
    a = np.array([(g(q0 + eps * e) - g(q0 - eps * e)) / (2 * eps) for e in np.eye(n)])
    b = g(q0) - a @ q0
    q1 = q0 + 0.01 * np.arange(1, n + 1)
    if abs(g(q1) - (a @ q1 + b)) > 1e-9:
        raise ValueError("contact constraint is not affine: the task has a rotational dof")
    return a, float(b)


def _vertices(A_eq, b_eq, A_ub, b_ub) -> np.ndarray:
    """Vertices of ``{A_eq q = b_eq, A_ub q <= b_ub}`` by enumeration (meant for n <= 3)."""
    n = A_ub.shape[1]
    rank = np.linalg.matrix_rank(A_eq) if len(A_eq) else 0
    if rank < len(A_eq):
        return np.zeros((0, n))  # dependent equalities: parallel surfaces never meet
    need = n - rank
    out = []
    for rows in combinations(range(len(A_ub)), need):
        M = np.vstack([A_eq, A_ub[list(rows)]]) if need else A_eq
        r = np.concatenate([b_eq, b_ub[list(rows)]]) if need else b_eq
        if abs(np.linalg.det(M)) < 1e-14:
            continue
        q = np.linalg.solve(M, r)
        if np.all(A_ub @ q <= b_ub + TOL * (1 + np.abs(b_ub))):
            out.append(q)
    if not out:
        return np.zeros((0, n))
    return np.unique(np.round(np.asarray(out), 12), axis=0)


def _grown(vertices: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array(list(product(*[(-u, u) for u in U])))
    pts = (vertices[:, None, :] + corners[None]).reshape(-1, len(U))
    hull = ConvexHull(pts)
    return hull.equations[:, :-1], hull.equations[:, -1]


class ContactModel:
    """The hypotheses of what discovery found, as constraints, and the label queries on them.

    Parameters
    ----------
    discovery : the contacts found so far (the model rebuilds when it finds more).
    domain : (n, 2) the box whose C-surfaces make hypotheses (the workspace widened by 1.5 U,
        as the dense method samples); constraints come from every contact found.
    """

    def __init__(self, discovery: Discovery, domain: np.ndarray):
        self.discovery = discovery
        self.domain = np.asarray(domain, dtype=float)
        self.U = discovery.U
        self.lp_solves = 0  #: LPs solved so far (a cost measure)
        self._built: tuple | None = None
        self.surfaces: list[Contact] = []
        self.hypotheses: list[HypothesisModel] = []

    # ---------------------------------------------------------------- building

    def refresh(self) -> bool:
        """Rebuild the hypotheses if discovery found more since; whether it did."""
        stamp = self.discovery.version
        if stamp == self._built:
            return False
        self._built = stamp
        n = len(self.U)
        every = self.discovery.surfaces()
        forms = [affine(c, n) for c in every]
        box_A = np.vstack([np.eye(n), -np.eye(n)])
        lo, hi = self.domain[:, 0] - BOUND * self.U, self.domain[:, 1] + BOUND * self.U
        box_b = np.concatenate([hi, -lo])
        dom_A, dom_b = box_A, np.concatenate([self.domain[:, 1], -self.domain[:, 0]])
        parts = sorted({c.part for c in every})

        def pieces(members: tuple[int, ...], bound_A, bound_b) -> list[Piece]:
            A_eq = np.array([forms[k][0] for k in members])
            b_eq = np.array([-forms[k][1] for k in members])
            mine = {every[k].part for k in members}
            sib = [j for j, c in enumerate(every) if c.part in mine and j not in members]
            A_ub = np.vstack([bound_A] + [forms[j][0][None] for j in sib])
            b_ub = np.concatenate([bound_b, [-forms[j][1] for j in sib]])
            choices = []
            for part in parts:
                if part in mine:
                    continue
                js = [j for j, c in enumerate(every) if c.part == part]
                if self._enters(A_eq, b_eq, A_ub, b_ub, [forms[j] for j in js]):
                    choices.append(js)
            out = []
            for pick in product(*choices):
                A = np.vstack([A_ub] + [-forms[j][0][None] for j in pick]) if pick else A_ub
                b = np.concatenate([b_ub, [forms[j][1] for j in pick]]) if pick else b_ub
                V = _vertices(A_eq, b_eq, A, b)
                if len(V):
                    gA, gb = _grown(V, self.U)
                    out.append(Piece(A_eq, b_eq, A, b, V, gA, gb))
            return out

        # C-surfaces: the contacts whose set meets the domain, lettered by part, then by the
        # mean of their vertices there (first dof first), as the dense method letters them
        keep, middle = [], {}
        for k, c in enumerate(every):
            inside = pieces((k,), dom_A, dom_b)
            if inside:
                mean = np.vstack([p.vertices for p in inside]).mean(axis=0)
                keep.append((c.part, *mean, k))
                middle[k] = inside[0].vertices.mean(axis=0)
        keep.sort()
        order = [int(t[-1]) for t in keep]
        hyps = [HypothesisModel((k,), tuple(pieces((k,), box_A, box_b)), (every[k].key,), middle[k]) for k in order]
        normals = {k: every[k].contact.normal_at(every[k].samples[0]) for k in order}
        pairs = []
        for i, j in combinations(range(len(order)), 2):
            ki, kj = order[i], order[j]
            if abs(normals[ki] @ normals[kj]) > 1 - 1e-6:
                continue
            inner = pieces((ki, kj), dom_A, dom_b)
            if inner:
                pairs.append((i, j))
                hyps.append(HypothesisModel((ki, kj), tuple(pieces((ki, kj), box_A, box_b)),
                                            (every[ki].key, every[kj].key), inner[0].vertices.mean(axis=0)))
        if n >= 3:
            edges = set(pairs)
            for i, j, k in combinations(range(len(order)), 3):
                if not {(i, j), (i, k), (j, k)} <= edges:
                    continue
                members = (order[i], order[j], order[k])
                if abs(np.linalg.det(np.stack([normals[m] for m in members]))) < 1e-6:
                    continue
                inner = pieces(members, dom_A, dom_b)
                if inner:
                    hyps.append(HypothesisModel(members, tuple(pieces(members, box_A, box_b)),
                                                tuple(every[m].key for m in members), inner[0].vertices.mean(axis=0)))
        self.surfaces = every
        self.order = order  #: surface index (into ``surfaces``) of each lettered C-surface
        self.hypotheses = hyps
        return True

    def _enters(self, A_eq, b_eq, A_ub, b_ub, forms) -> bool:
        """Whether ``{A_eq q = b_eq, A_ub q <= b_ub}`` enters the open set ``{g_j < 0 for all j}``."""
        n = A_ub.shape[1]
        c = np.zeros(n + 1)
        c[-1] = -1.0  # maximise t with g_j + t <= 0
        A = [np.c_[A_ub, np.zeros(len(A_ub))]] + [np.r_[a, 1.0][None] for a, _ in forms]
        b = list(b_ub) + [-bb for _, bb in forms]
        bounds = [(None, None)] * n + [(None, 1.0)]
        self.lp_solves += 1
        res = linprog(c, A_ub=np.vstack(A), b_ub=np.array(b), A_eq=np.c_[A_eq, np.zeros(len(A_eq))],
                      b_eq=b_eq, bounds=bounds, method="highs")
        return res.status == 0 and -res.fun > 1e-9

    # ---------------------------------------------------------------- queries

    def labels(self, Q: np.ndarray) -> np.ndarray:
        """(k, H) bool: whether the box ``Q[i] ± U`` meets each hypothesis (half-space tests)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        out = np.zeros((len(Q), len(self.hypotheses)), dtype=bool)
        for h, hyp in enumerate(self.hypotheses):
            for p in hyp.pieces:
                out[:, h] |= np.all(Q @ p.grown_A.T + p.grown_b <= TOL, axis=1)
        return out

    def _in_box_units(self, q_hat: np.ndarray, p: Piece):
        """A piece's constraints in ``z = (q - q_hat) / U`` (the box is ``|z_i| <= 1``), rows of unit
        norm, so that the LP solver's tolerances (about 1e-7) are fractions of U, not metres."""
        def rows(A, b):
            A2, b2 = A * self.U, b - A @ q_hat
            norm = np.maximum(np.linalg.norm(A2, axis=1), 1e-300)
            return A2 / norm[:, None], b2 / norm
        return rows(p.A_ub, p.b_ub) + rows(p.A_eq, p.b_eq)

    def meets(self, q_hat: np.ndarray, h: int) -> bool:
        """Whether the box ``q_hat ± U`` meets hypothesis ``h``: one LP per piece (HiGHS), in
        units of U (its answer may differ from :meth:`labels` within about 1e-7 U of the box's
        boundary)."""
        q_hat = np.asarray(q_hat, dtype=float)
        n = len(q_hat)
        for p in self.hypotheses[h].pieces:
            A_ub, b_ub, A_eq, b_eq = self._in_box_units(q_hat, p)
            self.lp_solves += 1
            res = linprog(np.zeros(n), A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=[(-1.0, 1.0)] * n,
                          method="highs")
            if res.status == 0:
                return True
        return False

    def box_distance(self, q_hat: np.ndarray, h: int) -> float:
        """The least ``s`` such that the box ``q_hat ± s U`` meets hypothesis ``h`` (an LP per piece,
        in units of U); ``h in P(q_hat)`` exactly when it is <= 1."""
        q_hat = np.asarray(q_hat, dtype=float)
        n = len(q_hat)
        c = np.r_[np.zeros(n), 1.0]
        best = np.inf
        box = np.vstack([np.c_[np.eye(n), -np.ones(n)], np.c_[-np.eye(n), -np.ones(n)]])  # |z_i| <= s
        for p in self.hypotheses[h].pieces:
            A_ub, b_ub, A_eq, b_eq = self._in_box_units(q_hat, p)
            self.lp_solves += 1
            res = linprog(c, A_ub=np.vstack([np.c_[A_ub, np.zeros(len(A_ub))], box]),
                          b_ub=np.r_[b_ub, np.zeros(2 * n)], A_eq=np.c_[A_eq, np.zeros(len(A_eq))], b_eq=b_eq,
                          bounds=[(None, None)] * n + [(0, None)], method="highs")
            if res.status == 0:
                best = min(best, float(res.fun))
        return best
