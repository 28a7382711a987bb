"""SP labels with one rotational dof (DESIGN.md §3, §11), decided slice by slice in the turn.

With the turn ``theta`` held fixed every basic contact's constraint ``g_k`` (m;
:meth:`pfplan.features.BasicContact.g`) is affine in the translations: ``g_k = A_k(theta) . t +
B_k(theta)`` (exact: the world normal and the lever depend on the turn only). For convex parts the
C-obstacle of a part at that turn is then the convex polygon ``{G_a(t) < 0 for every axis a}``, where
an *axis* is one separating direction (a face of either part, or an edge pair) and ``G_a = min g_j``
over the contacts ``j`` of that axis (a turning face of the environment carries one contact per vertex
of the moving part, all with the same gradient in ``t``: the deepest one is the axis's separation). So,
in the slice:

* a surface ``k`` (axis ``a``) is the segment ``{g_k = 0}`` where ``k`` is the deepest contact of
  ``a``, the other axes of its part have ``G_b <= 0``, minus the open polygons of the other parts;
* a formation of two surfaces is the point where their lines cross, kept under the same conditions;
* three surfaces (in 3 dofs, two translations and the turn) meet at isolated configurations: the
  turns where their three lines are concurrent (a root of a 3x3 determinant, by ``brentq`` between
  slices), each checked as a pair is.

``h in P(q_hat)`` when some slice ``theta`` in ``theta_hat ± U_theta`` has ``h``'s segments or points
within the translational box ``t_hat ± U_t`` (a closed-form segment/box test, vectorised over cells),
and for a triple when one of its configurations lies in the whole box. The slices are a lattice of
:data:`SUB` per grid cell in the turn, aligned so that both ends of every grid cell's box are
slices, and cached until discovery finds a new contact. Between slices the sets move by at most the
part's lever times half a slice's turn (a formation's point faster where its surfaces are nearly
parallel): that is the method's one approximation (``tests/test_on_demand_slices.py`` halves the
slice and compares the labels).

No LP is solved: every piece is one-dimensional in the slice. Only tasks of two translations and one
turn are handled (every shipped 3-dof task with a rotation).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy.optimize import brentq

from pfplan.errors import UnsupportedTaskError
from pfplan.on_demand.discovery import Contact, Discovery

#: slices per grid cell in the turn
SUB = 8
#: slack (m) of the exact inequality checks in a slice
TOL = 1e-10
#: slack (in U) of the box tests
BOX_TOL = 1e-9
#: the pieces are bounded by the domain widened by this many U (beyond any box a label asks about)
BOUND = 4.0


@dataclass
class SliceHypothesis:
    """A contact hypothesis: its surfaces (indices into the model's ``surfaces``) and contact keys."""

    surfaces: tuple[int, ...]
    keys: tuple
    points: np.ndarray | None = None  #: (k, n) configurations of ``C_h`` (filled by :meth:`SliceModel.finish`)
    middle: np.ndarray | None = None  #: (n,) a configuration of ``C_h`` inside the domain
    pieces: tuple = ()  #: none: the interface of :class:`pfplan.on_demand.labelling.HypothesisModel`


class SliceModel:
    """The hypotheses of what discovery found, slice by slice in the turn, and the label queries.

    Parameters
    ----------
    discovery : the contacts found so far (the model rebuilds when it finds more).
    domain : (n, 2) the box whose C-surfaces make hypotheses (the workspace widened by 1.5 U).
    origin, cell : (n,) the measurement grid's cell 0 centre and cell size (the slices are aligned to it).

    Raises
    ------
    UnsupportedTaskError
        Not two translations and one turn.
    """

    def __init__(self, discovery: Discovery, domain: np.ndarray, origin: np.ndarray, cell: np.ndarray):
        task = discovery.task
        rot = [i for i, r in enumerate(task.rotational) if r]
        if len(rot) != 1 or task.n != 3:
            raise UnsupportedTaskError(f"dofs: {list(task.dofs)}; on-demand with a rotation handles two "
                                       "translations and one turn so far")
        self.discovery = discovery
        self.domain = np.asarray(domain, dtype=float)
        self.U = discovery.U
        self.r = rot[0]
        self.t = [i for i in range(task.n) if i != self.r]
        self.delta = float(cell[self.r]) / SUB
        self.theta0 = float(origin[self.r] - self.U[self.r])  # slice k is at theta0 + k delta
        self.lp_solves = 0  #: none are solved; kept for the exploration's statistics
        self.slices_built = 0  #: slices computed (a cost measure)
        self._built = None
        self.surfaces: list[Contact] = []
        self.hypotheses: list[SliceHypothesis] = []
        self.order: list[int] = []

    # ---------------------------------------------------------------- forms and axes

    def _forms(self, thetas: np.ndarray, contacts: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """``A`` (m, J, 2) and ``B`` (m, J) of ``g_j = A . t + B`` at turns ``thetas`` (m,)."""
        m, n = len(thetas), len(self.U)
        Q = np.zeros((m, 3, n))
        Q[:, :, self.r] = thetas[:, None]
        Q[:, 1, self.t[0]] = 1.0
        Q[:, 2, self.t[1]] = 1.0
        Q = Q.reshape(-1, n)
        G = np.stack([self.surfaces[j].contact.g_many(Q).reshape(m, 3) for j in contacts], axis=1)  # (m, J, 3)
        return G[:, :, 1:] - G[:, :, :1], G[:, :, 0]

    def _axis_key(self, c: Contact) -> tuple:
        if c.contact.kind == "face-env":
            return (c.part, "env", c.key[2])
        if c.contact.kind == "face-moving":
            return (c.part, "moving", c.key[1])
        return (c.part, "edges", c.key[1], c.key[2])

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = self.domain[self.t, 0] - BOUND * self.U[self.t]
        hi = self.domain[self.t, 1] + BOUND * self.U[self.t]
        return lo, hi

    # ---------------------------------------------------------------- one slice

    def _slice(self, A: np.ndarray, B: np.ndarray) -> list:
        """Per hypothesis, its pieces in one slice: (P0, P1) arrays (p, 2) of segment ends (a point: equal)."""
        J = len(self.surfaces)
        bmin = np.full(len(self.axes), np.inf)
        np.minimum.at(bmin, self.axis_of, B)
        deep = np.array([int(np.flatnonzero((self.axis_of == a) & (B == bmin[a]))[0]) for a in range(len(self.axes))])
        Ax, Bx = A[deep], bmin  # each axis's row
        extreme = B <= bmin[self.axis_of] + TOL
        lo_b, hi_b = self._bounds()
        out = []
        for hyp in self.hypotheses:
            members = hyp.surfaces
            if not all(extreme[k] for k in members):
                out.append(None)
                continue
            own = [a for a in range(len(self.axes)) if self.axis_part[a] in hyp.parts and a not in hyp.axes]
            others = [p for p in self.parts if p not in hyp.parts]
            if len(members) == 1:
                out.append(self._segment(A[members[0]], B[members[0]], Ax, Bx, own, others, lo_b, hi_b))
            elif len(members) == 2:
                out.append(self._point(A[list(members)], B[list(members)], Ax, Bx, own, others, lo_b, hi_b))
            else:
                out.append(None)  # triples: isolated turns (:meth:`_triples`)
        return out

    def _segment(self, a, b, Ax, Bx, own, others, lo_b, hi_b):
        na = float(np.linalg.norm(a))
        if na < 1e-12:
            return None
        t0 = -b * a / na ** 2
        d = np.array([-a[1], a[0]]) / na
        lo, hi = -np.inf, np.inf
        alpha = np.r_[Ax[own] @ d if own else np.zeros(0), d, -d]
        rhs = np.r_[-(Ax[own] @ t0 + Bx[own]) if own else np.zeros(0), hi_b - t0, t0 - lo_b]
        flat = np.abs(alpha) < 1e-12
        if np.any(rhs[flat] < -TOL):
            return None
        pos, neg = alpha > 1e-12, alpha < -1e-12
        if pos.any():
            hi = float(np.min((rhs[pos] + TOL) / alpha[pos]))
        if neg.any():
            lo = float(np.max((rhs[neg] + TOL) / alpha[neg]))
        if lo > hi:
            return None
        pieces = [(lo, hi)]
        for part in others:  # minus the part's open polygon
            ax = self.part_axes[part]
            al, rh = Ax[ax] @ d, -(Ax[ax] @ t0 + Bx[ax])
            fl = np.abs(al) < 1e-12
            if np.any(rh[fl] <= TOL):
                continue  # the line never enters it
            p, q = al > 1e-12, al < -1e-12
            olo = float(np.max((rh[q] - TOL) / al[q])) if q.any() else -np.inf
            ohi = float(np.min((rh[p] - TOL) / al[p])) if p.any() else np.inf
            if olo >= ohi:
                continue
            cut = []
            for u, v in pieces:
                if min(v, olo) >= u:
                    cut.append((u, min(v, olo)))
                if v >= max(u, ohi):
                    cut.append((max(u, ohi), v))
            pieces = cut
        if not pieces:
            return None
        s = np.asarray(pieces)
        return t0 + s[:, :1] * d, t0 + s[:, 1:] * d

    def _point_ok(self, t, Ax, Bx, own, others, lo_b, hi_b) -> bool:
        if np.any(t < lo_b) or np.any(t > hi_b):
            return False
        if own and np.any(Ax[own] @ t + Bx[own] > TOL):
            return False
        return all(np.max(Ax[self.part_axes[p]] @ t + Bx[self.part_axes[p]]) >= -TOL for p in others)

    def _point(self, A2, B2, Ax, Bx, own, others, lo_b, hi_b):
        if abs(np.linalg.det(A2)) < 1e-9 * np.linalg.norm(A2[0]) * np.linalg.norm(A2[1]):
            return None  # parallel lines
        t = np.linalg.solve(A2, -B2)
        if not self._point_ok(t, Ax, Bx, own, others, lo_b, hi_b):
            return None
        return t[None], t[None]

    # ---------------------------------------------------------------- building

    def _theta_range(self) -> tuple[int, int]:
        """The slice indices covering the domain's turns widened by U (every box a label asks about)."""
        lo = self.domain[self.r, 0] - self.U[self.r]
        hi = self.domain[self.r, 1] + self.U[self.r]
        return int(np.floor((lo - self.theta0) / self.delta)), int(np.ceil((hi - self.theta0) / self.delta))

    def _compute(self, ks: np.ndarray) -> dict:
        thetas = self.theta0 + ks * self.delta
        A, B = self._forms(thetas, list(range(len(self.surfaces))))
        self.slices_built += len(ks)
        return {int(k): self._slice(A[i], B[i]) for i, k in enumerate(ks)}

    def refresh(self) -> bool:
        """Rebuild the hypotheses and slices if discovery found more since; whether it did."""
        stamp = self.discovery.version
        if stamp == self._built:
            return False
        self._built = stamp
        every = self.discovery.surfaces()
        self.surfaces = every
        keys = [self._axis_key(c) for c in every]
        self.axes = sorted(set(keys))
        self.axis_of = np.array([self.axes.index(k) for k in keys], dtype=int)
        self.axis_part = [a[0] for a in self.axes]
        self.parts = sorted(set(self.axis_part))
        self.part_axes = {p: np.array([a for a in range(len(self.axes)) if self.axis_part[a] == p]) for p in self.parts}
        k_lo, k_hi = self._theta_range()
        ks = np.arange(k_lo, k_hi + 1)
        self._stack = None
        if not every:
            self.hypotheses, self.order, self.slices = [], [], {int(k): [] for k in ks}
            return True
        # every contact as a candidate surface, then keep those with a piece in the domain
        self.hypotheses = [self._hyp((j,)) for j in range(len(every))]
        slices = self._compute(ks)
        inside = self._inside_ks(ks)
        keep = [j for j in range(len(every)) if any(self._in_domain(slices[k][j]) for k in ks[inside])]
        mean = {j: np.mean(np.asarray(every[j].samples), axis=0) for j in keep}
        order = sorted(keep, key=lambda j: (every[j].part, *mean[j]))
        hyps = [self._hyp((j,)) for j in order]
        self.hypotheses = hyps + [self._hyp((order[i], order[j])) for i, j in combinations(range(len(order)), 2)]
        slices = self._compute(ks)
        pairs = [h for h in range(len(hyps), len(self.hypotheses))
                 if any(self._in_domain(slices[k][h]) for k in ks[inside])]
        self.hypotheses = hyps + [self.hypotheses[h] for h in pairs]
        self.slices = {k: [s[h] for h in list(range(len(hyps))) + pairs] for k, s in slices.items()}
        # triples: three pairs of them, meeting at isolated turns
        present = {frozenset(h.surfaces) for h in self.hypotheses if len(h.surfaces) == 2}
        for a, b, c in combinations(order, 3):
            if {frozenset((a, b)), frozenset((a, c)), frozenset((b, c))} <= present:
                hyp = self._hyp((a, b, c))
                hyp.points = self._triples(hyp, ks)
                if len(hyp.points) and np.any(np.all((hyp.points >= self.domain[:, 0]) &
                                                      (hyp.points <= self.domain[:, 1]), axis=1)):
                    self.hypotheses.append(hyp)
                    for k in self.slices:
                        self.slices[k].append(None)
        self.order = order
        self._stack = None
        return True

    def _hyp(self, members: tuple[int, ...]) -> SliceHypothesis:
        hyp = SliceHypothesis(surfaces=tuple(members), keys=tuple(self.surfaces[k].key for k in members))
        hyp.parts = {self.surfaces[k].part for k in members}
        hyp.axes = {int(self.axis_of[k]) for k in members}
        return hyp

    def _inside_ks(self, ks: np.ndarray) -> np.ndarray:
        th = self.theta0 + ks * self.delta
        return (th >= self.domain[self.r, 0] - 1e-12) & (th <= self.domain[self.r, 1] + 1e-12)

    def _in_domain(self, piece) -> bool:
        """Whether a slice's pieces reach the domain's translations."""
        if piece is None:
            return False
        P0, P1 = piece
        lo, hi = self.domain[self.t, 0], self.domain[self.t, 1]
        return bool(np.any(_segments_meet_boxes(0.5 * (lo + hi)[None], P0, P1, 0.5 * (hi - lo))))

    def _triples(self, hyp: SliceHypothesis, ks: np.ndarray) -> np.ndarray:
        """(p, n) the configurations where three surfaces meet: roots in the turn of the determinant
        of their three lines, between consecutive slices where each is its axis's deepest contact."""
        members = list(hyp.surfaces)
        every = list(range(len(self.surfaces)))
        thetas = self.theta0 + ks * self.delta

        def det(th):
            A, B = self._forms(np.atleast_1d(th), every)
            return float(np.linalg.det(np.c_[A[0, members], B[0, members]]))

        A, B = self._forms(thetas, every)
        D = np.linalg.det(np.concatenate([A[:, members], B[:, members, None]], axis=2))
        bmin = np.full((len(ks), len(self.axes)), np.inf)
        for a in range(len(self.axes)):
            bmin[:, a] = B[:, self.axis_of == a].min(axis=1)
        ok = np.all(B[:, members] <= bmin[:, self.axis_of[members]] + TOL, axis=1)
        out = []
        for i in np.flatnonzero((np.sign(D[:-1]) != np.sign(D[1:])) & ok[:-1] & ok[1:]):
            th = brentq(det, thetas[i], thetas[i + 1], xtol=1e-14) if D[i] != 0 else thetas[i]
            A1, B1 = self._forms(np.array([th]), every)
            t, *_ = np.linalg.lstsq(A1[0, members], -B1[0, members], rcond=None)
            bm = np.array([B1[0, self.axis_of == a].min() for a in range(len(self.axes))])
            deep = np.array([int(np.flatnonzero((self.axis_of == a) & (B1[0] == bm[a]))[0]) for a in range(len(self.axes))])
            own = [a for a in range(len(self.axes)) if self.axis_part[a] in hyp.parts and a not in hyp.axes]
            others = [p for p in self.parts if p not in hyp.parts]
            lo_b, hi_b = self._bounds()
            if (np.max(np.abs(A1[0, members] @ t + B1[0, members])) < 1e-9
                    and self._point_ok(t, A1[0][deep], bm, own, others, lo_b, hi_b)):
                q = np.zeros(len(self.U))
                q[self.t], q[self.r] = t, th
                out.append(q)
        return np.asarray(out).reshape(-1, len(self.U))

    # ---------------------------------------------------------------- queries

    def _stacked(self):
        """Per hypothesis: the slice index of every piece and the pieces' ends, sorted by slice."""
        if self._stack is None:
            stack = []
            ks = sorted(self.slices)
            for h in range(len(self.hypotheses)):
                kk, P0, P1 = [], [], []
                for k in ks:
                    p = self.slices[k][h]
                    if p is not None:
                        kk.append(np.full(len(p[0]), k))
                        P0.append(p[0])
                        P1.append(p[1])
                if kk:
                    stack.append((np.concatenate(kk), np.vstack(P0), np.vstack(P1)))
                else:
                    stack.append((np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 2))))
            self._stack = stack
        return self._stack

    def labels(self, Q: np.ndarray) -> np.ndarray:
        """(k, H) bool: whether the box ``Q[i] ± U`` meets each hypothesis.

        Raises
        ------
        ValueError
            A configuration whose box in the turn is not on the slices' lattice (boxes of the
            measurement grid's cells are) or outside the domain widened by U.
        """
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        out = np.zeros((len(Q), len(self.hypotheses)), dtype=bool)
        lo = (Q[:, self.r] - self.U[self.r] - self.theta0) / self.delta
        hi = (Q[:, self.r] + self.U[self.r] - self.theta0) / self.delta
        k_lo, k_hi = np.round(lo).astype(int), np.round(hi).astype(int)
        if np.any(np.abs(lo - k_lo) > 1e-6) or np.any(np.abs(hi - k_hi) > 1e-6):
            raise ValueError("slices: a box whose turn is off the slices' lattice (only grid cells are labelled)")
        k0, k1 = self._theta_range()
        if np.any(k_lo < k0) or np.any(k_hi > k1):
            raise ValueError("slices: a box beyond the domain widened by U")
        T = Q[:, self.t]
        Ut = self.U[self.t]
        stack = self._stacked()
        groups = {}
        for i, key in enumerate(zip(k_lo.tolist(), k_hi.tolist())):
            groups.setdefault(key, []).append(i)
        for h, hyp in enumerate(self.hypotheses):
            if len(hyp.surfaces) == 3:
                P = hyp.points
                out[:, h] = np.any(np.all(np.abs(Q[:, None] - P[None]) <= self.U * (1 + BOX_TOL), axis=2), axis=1)
                continue
            kk, P0, P1 = stack[h]
            if not len(kk):
                continue
            for (a, b), rows in groups.items():
                i0, i1 = np.searchsorted(kk, a, "left"), np.searchsorted(kk, b, "right")
                if i1 > i0:
                    rows = np.asarray(rows)
                    out[rows, h] = _segments_meet_boxes(T[rows], P0[i0:i1], P1[i0:i1], Ut)
        return out

    def meets(self, q_hat: np.ndarray, h: int) -> bool:
        """Whether the box ``q_hat ± U`` meets hypothesis ``h``."""
        return bool(self.labels(np.asarray(q_hat, dtype=float)[None])[0, h])

    # ---------------------------------------------------------------- the hypotheses' points

    def finish(self, step: np.ndarray) -> None:
        """Fill each hypothesis's ``points`` (configurations of ``C_h`` in the domain, the pieces'
        ends and points along them at most ``step`` apart, one slice in ``SUB / 2``) and ``middle``."""
        lo, hi = self.domain[:, 0], self.domain[:, 1]
        ks = [k for k in sorted(self.slices) if k % max(1, SUB // 2) == 0]
        st = float(np.min(step[self.t]))
        for h, hyp in enumerate(self.hypotheses):
            if len(hyp.surfaces) == 3:
                pts = hyp.points
            else:
                rows = []
                for k in ks:
                    p = self.slices[k][h]
                    if p is None:
                        continue
                    for a, b in zip(*p):
                        m = max(1, int(np.ceil(np.linalg.norm(b - a) / st)))
                        s = np.linspace(0.0, 1.0, m + 1)[:, None]
                        q = np.zeros((m + 1, len(self.U)))
                        q[:, self.t] = a + s * (b - a)
                        q[:, self.r] = self.theta0 + k * self.delta
                        rows.append(q)
                pts = np.vstack(rows) if rows else np.zeros((0, len(self.U)))
                if len(hyp.surfaces) == 1:
                    pts = np.vstack([np.asarray(self.surfaces[hyp.surfaces[0]].samples), pts])
            inside = np.all((pts >= lo - 1e-12) & (pts <= hi + 1e-12), axis=1)
            hyp.points = pts[inside] if inside.any() else pts
            hyp.middle = hyp.points[len(hyp.points) // 2] if len(hyp.points) else None


def _segments_meet_boxes(T: np.ndarray, P0: np.ndarray, P1: np.ndarray, U: np.ndarray) -> np.ndarray:
    """(c,) whether each box ``T[i] ± U`` (T (c, d)) meets some segment ``[P0[j], P1[j]]`` (p, d).

    >>> T = np.array([[0.0, 0.0], [3.0, 0.0]])
    >>> _segments_meet_boxes(T, np.array([[-2.0, 1.5]]), np.array([[2.0, 0.5]]), np.ones(2)).tolist()
    [True, False]
    """
    z0 = (P0[None] - T[:, None]) / U  # (c, p, d)
    d = ((P1 - P0) / U)[None]
    lo = np.zeros(z0.shape[:2])
    hi = np.ones(z0.shape[:2])
    one = 1.0 + BOX_TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(z0.shape[2]):
            zi, di = z0[..., i], np.broadcast_to(d[..., i], z0.shape[:2])
            flat = np.abs(di) < 1e-15
            s1, s2 = (-one - zi) / di, (one - zi) / di
            lo = np.where(flat, np.where(np.abs(zi) <= one, lo, np.inf), np.maximum(lo, np.minimum(s1, s2)))
            hi = np.where(flat, hi, np.minimum(hi, np.maximum(s1, s2)))
    return np.any(lo <= hi, axis=1)
