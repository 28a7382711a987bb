"""SP labels with one rotational dof (DESIGN.md §3, §11), decided slice by slice in the turn.

With the turn ``theta`` held fixed every basic contact's constraint ``g_k`` (m;
:meth:`pfplan.features.BasicContact.g`) is affine in the translations: ``g_k = A_k(theta) . t +
B_k(theta)`` (exact: the world normal and the lever depend on the turn only). For convex parts the
C-obstacle of a part at that turn is then the convex polygon ``{G_a(t) < 0 for every axis a}``, where
an *axis* is one separating direction (a face of either part, or an edge pair) and ``G_a = min g_j``
over the contacts ``j`` of that axis (a turning face of the environment carries one contact per vertex
of the moving part, all with the same gradient in ``t``: the deepest one is the axis's separation). So,
in one slice:

* a surface ``k`` (axis ``a``) is the segment ``{g_k = 0}`` where ``k`` is the deepest contact of
  ``a``, the other axes of its part have ``G_b <= 0``, minus the open polygons of the other parts; a
  contact whose moving (or environment) side is an edge or a face holds only where all its vertices'
  contacts do (*flush*);
* a formation is where its surfaces' lines meet under the same conditions: a point where two cross;
  a segment where they are one line (two contacts of one axis at once, or a face flush on a face).

The sets that exist at one turn only (a flush contact, two contacts of one axis, two axes of one part
turning parallel, three lines concurrent) are found as roots in the turn (``brentq`` between lattice
slices) and get slices of their own. Hypotheses whose pieces are equal in every slice are one contact
formation of all their contacts (:meth:`SliceModel._merge`): a contact formation is the set of contacts
that hold together.

``h in P(q_hat)`` when some slice ``theta`` in ``theta_hat ± U_theta`` has a piece of ``h`` meeting the
translational box ``t_hat ± U_t`` (a closed-form segment/box test, vectorised over cells). The slices
are a lattice of :data:`SUB` per grid cell in the turn, aligned so that both ends of every grid cell's
box are slices, plus the special turns; all are rebuilt when discovery finds a new contact. Between
slices the sets move by at most the part's lever times half a slice's turn (a formation's point faster
where its surfaces are nearly parallel): that is the method's one approximation
(``tests/test_on_demand_rotation.py`` halves the slices and compares the labels).

No LP is solved: every piece is one-dimensional in the slice. Only tasks of two translations and one
turn are handled (every shipped 3-dof task with a rotation).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np
from scipy.optimize import brentq

from pfplan.errors import UnsupportedTaskError
from pfplan.features import MOVING
from pfplan.on_demand.discovery import Contact, Discovery
from pfplan.on_demand.slice_geometry import (TOL, clipped_mean, crossing_point, distinct_lines, distinct_turns,
                                            lexicographic_order, segment_pieces, segments_meet_boxes)
from pfplan.on_demand.slice_labels import SliceLabels

#: slices per grid cell in the turn
SUB = 8
#: the pieces are bounded by the domain widened by this many U (beyond any box a label asks about)
BOUND = 4.0
#: two surfaces' mean configurations within this (m, rad) in one dof tie there; the next dof orders them
TIE = 1e-9


@dataclass
class SliceHypothesis:
    """A contact hypothesis: its surfaces (indices into the model's ``surfaces``) and contact keys."""

    surfaces: tuple[int, ...]
    keys: tuple
    points: np.ndarray | None = None  #: (k, n) configurations of ``C_h`` (filled by :meth:`SliceModel.finish`)
    middle: np.ndarray | None = None  #: (n,) a configuration of ``C_h`` inside the domain
    pieces: tuple = ()  #: none: the interface of :class:`pfplan.on_demand.labelling.HypothesisModel`
    parts: frozenset = frozenset()  #: the environment parts its surfaces touch
    axes: frozenset = frozenset()  #: its surfaces' axes (indices into the model's ``axes``)


class SliceModel(SliceLabels):
    """The hypotheses of what discovery found, slice by slice in the turn, and the label queries
    (:class:`~pfplan.on_demand.slice_labels.SliceLabels`).

    Parameters
    ----------
    discovery : the contacts found so far (the model rebuilds when it finds more).
    domain : (n, 2) the box whose C-surfaces make hypotheses (the workspace widened by 1.5 U).
    origin, cell : (n,) the measurement grid's cell 0 centre and cell size (the slices are aligned to it).
    sub : slices per grid cell in the turn.

    Raises
    ------
    UnsupportedTaskError
        Not two translations and one turn.
    """

    def __init__(self, discovery: Discovery, domain: np.ndarray, origin: np.ndarray, cell: np.ndarray,
                 sub: int = SUB):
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
        self.sub = int(sub)
        self.delta = float(cell[self.r]) / self.sub
        self.theta0 = float(origin[self.r] - self.U[self.r])  # lattice slice k is at theta0 + k delta
        self.lp_solves = 0  #: none are solved; kept for the exploration's statistics
        self.slices_built = 0  #: slices computed (a cost measure)
        self._built = None
        self.surfaces: list[Contact] = []
        self.hypotheses: list[SliceHypothesis] = []
        self.order: list[int] = []
        self.special: list[float] = []  #: turns off the lattice where some hypothesis exists only
        self.special_set: set = set()  #: the turns of a flush contact or two contacts of one axis (found first)

    # ---------------------------------------------------------------- forms and axes

    def forms(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``A`` (m, J, 2) and ``B`` (m, J) of ``g_j = A . t + B`` at turns ``thetas`` (m,), for the
        surfaces and then the vertices of their flush features (:attr:`rows`)."""
        thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
        m, n = len(thetas), len(self.U)
        Q = np.zeros((m, 3, n))
        Q[:, :, self.r] = thetas[:, None]
        Q[:, 1, self.t[0]] = 1.0
        Q[:, 2, self.t[1]] = 1.0
        Q = Q.reshape(-1, n)
        G = np.stack([c.g_many(Q).reshape(m, 3) for c in self.rows], axis=1)  # (m, J, 3)
        return G[:, :, 1:] - G[:, :, :1], G[:, :, 0]

    def _axis_key(self, c: Contact) -> tuple:
        if c.contact.kind == "face-env":
            return (c.part, "env", c.key[2])
        if c.contact.kind == "face-moving":
            return (c.part, "moving", c.key[1])
        return (c.part, "edges", c.key[1], c.key[2])

    def _vertex_rows(self, c: Contact) -> list:
        """The contacts of each vertex of a surface's edge or face (the side that is not the face):
        a flush contact holds where all of them do."""
        bc = c.contact
        if bc.kind == "face-env":
            poly, feat, field = self.discovery.oracle.polytope(MOVING), bc.moving, "p_M"
        elif bc.kind == "face-moving":
            poly, feat, field = self.discovery.oracle.polytope(c.part), bc.env, "p_E"
        else:
            return []
        if feat.kind == "vertex":
            return []
        ids = poly.edges[feat.index] if feat.kind == "edge" else poly.faces[feat.index]
        return [replace(bc, **{field: poly.vertices[i]}) for i in ids]

    def _axis_vertex_rows(self, every: list[Contact], keys: list[tuple]) -> list[tuple]:
        """``(contact, axis)`` for every vertex of the other side of each face axis (a face of a part: the
        moving part's vertices; a face of the moving part: the part's): an axis's separation ``G_a`` is the
        least ``g`` over all of them, also over the vertices of which discovery found no contact (the peg's
        far corner below the rim's top face, over the hole, when the peg turns)."""
        out = []
        for a, key in enumerate(self.axes):
            if key[1] == "edges":
                continue
            c = every[keys.index(key)]
            side, field = ((self.discovery.oracle.polytope(MOVING), "p_M") if key[1] == "env"
                           else (self.discovery.oracle.polytope(c.part), "p_E"))
            out += [(replace(c.contact, **{field: v}), a) for v in side.vertices]
        return out

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = self.domain[self.t, 0] - BOUND * self.U[self.t]
        hi = self.domain[self.t, 1] + BOUND * self.U[self.t]
        return lo, hi

    # ---------------------------------------------------------------- one slice

    def _slice(self, A: np.ndarray, B: np.ndarray, hyps: list[SliceHypothesis]) -> list:
        """Per hypothesis, its pieces in one slice: (P0, P1) arrays (p, 2) of segment ends (a point: equal)."""
        J = len(self.surfaces)
        bmin = np.full(len(self.axes), np.inf)
        np.minimum.at(bmin, self.row_axis, B)
        deep = np.array([int(np.flatnonzero((self.row_axis == a) & (B == bmin[a]))[0]) for a in range(len(self.axes))])
        Ax, Bx = A[deep], bmin  # each axis's row
        extreme = B[:J] <= bmin[self.row_axis[:J]] + TOL
        for j, rows in self.flush.items():
            extreme[j] &= bool(np.ptp(B[rows]) <= TOL)
        lo_b, hi_b = self._bounds()
        out = []
        for hyp in hyps:
            members = hyp.surfaces
            if not all(extreme[k] for k in members):
                out.append(None)
                continue
            own = [a for a in range(len(self.axes)) if self.axis_part[a] in hyp.parts and a not in hyp.axes]
            others = [p for p in self.parts if p not in hyp.parts]
            lines = distinct_lines(A, B, list({int(self.row_axis[k]): k for k in members}.values()))
            if lines is None:
                out.append(None)  # parallel lines apart
            elif len(lines) == 1:
                out.append(segment_pieces(A[lines[0]], B[lines[0]], Ax, Bx, own, others, lo_b, hi_b, self.part_axes))
            else:
                out.append(crossing_point(A[lines], B[lines], Ax, Bx, own, others, lo_b, hi_b, self.part_axes))
        return out

    # ---------------------------------------------------------------- building

    def _theta_range(self) -> tuple[int, int]:
        """The lattice slices covering the domain's turns widened by U (every box a label asks about)."""
        lo = self.domain[self.r, 0] - self.U[self.r]
        hi = self.domain[self.r, 1] + self.U[self.r]
        return int(np.floor((lo - self.theta0) / self.delta)), int(np.ceil((hi - self.theta0) / self.delta))

    def _compute(self, thetas, hyps) -> dict:
        thetas = np.asarray(thetas, dtype=float)
        if not len(thetas):
            return {}
        A, B = self.forms(thetas)
        self.slices_built += len(thetas)
        return {float(th): self._slice(A[i], B[i], hyps) for i, th in enumerate(thetas)}

    def _roots(self, f, lattice: np.ndarray, values: np.ndarray) -> list[float]:
        """Turns where ``f`` (sampled as ``values`` on ``lattice``) changes sign, by brentq."""
        if np.max(np.abs(values)) <= TOL:
            return []  # the same function: no turn of its own
        out = []
        for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
            out.append(float(brentq(f, lattice[i], lattice[i + 1], xtol=1e-15)))
        out += [float(lattice[i]) for i in np.flatnonzero(values == 0.0)]
        return out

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
        self.rows = [c.contact for c in every]
        row_axis = [self.axes.index(k) for k in keys]
        self.flush = {}
        for j, c in enumerate(every):
            vs = self._vertex_rows(c)
            if vs:
                self.flush[j] = [j] + list(range(len(self.rows), len(self.rows) + len(vs)))
                self.rows += vs
                row_axis += [row_axis[j]] * len(vs)
        extra = self._axis_vertex_rows(every, keys)
        self.rows += [r for r, _ in extra]
        row_axis += [a for _, a in extra]
        self.row_axis = np.array(row_axis, dtype=int)
        self.axis_part = [a[0] for a in self.axes]
        self.parts = sorted(set(self.axis_part))
        self.part_axes = {p: np.array([a for a in range(len(self.axes)) if self.axis_part[a] == p]) for p in self.parts}
        k_lo, k_hi = self._theta_range()
        lattice = self.theta0 + np.arange(k_lo, k_hi + 1) * self.delta
        self.lattice = lattice
        self._stack = None
        if not every:
            self.hypotheses, self.order, self.slices, self.special = [], [], {}, []
            return True
        A, B = self.forms(lattice)

        def gap(r1, r2):
            return lambda th: float(np.diff(self.forms(th)[1][0, [r2, r1]])[0])

        # turns where a flush contact's vertices all touch, or two contacts of one axis do
        special = []
        for j, rows in self.flush.items():
            for r in rows[1:]:
                special += self._roots(gap(j, r), lattice, B[:, j] - B[:, r])
        def cross(r1, r2):
            def f(th):
                A1 = self.forms(th)[0][0]
                return float(A1[r1, 0] * A1[r2, 1] - A1[r1, 1] * A1[r2, 0])
            return f

        for j1, j2 in combinations(range(len(every)), 2):
            if row_axis[j1] == row_axis[j2]:
                special += self._roots(gap(j1, j2), lattice, B[:, j1] - B[:, j2])
            elif every[j1].part == every[j2].part:  # two axes of one part turning parallel: faces flush
                special += self._roots(cross(j1, j2), lattice, A[:, j1, 0] * A[:, j2, 1] - A[:, j1, 1] * A[:, j2, 0])
        # every contact as a candidate surface; keep those with a piece in the domain
        special = distinct_turns(special, lattice)
        self.special_set = set(special)
        singles = [self._hyp((j,)) for j in range(len(every))]
        thetas = np.unique(np.r_[lattice, special])
        slices = self._compute(thetas, singles)
        keep = [j for j in range(len(every)) if self._exists(slices, j)]
        means = [(every[j].part, *self._set_mean(slices, j)) for j in keep]
        order = [keep[i] for i in lexicographic_order(means, TIE)]
        self.order_of = {j: i for i, j in enumerate(order)}
        hyps = [self._hyp((j,)) for j in order]
        pairs = [self._hyp((order[i], order[j])) for i, j in combinations(range(len(order)), 2)]
        slices = self._compute(thetas, pairs)
        hyps += [h for i, h in enumerate(pairs) if self._exists(slices, i)]
        # three surfaces of which each two meet: the turns where their lines are concurrent too
        present = {frozenset(h.surfaces) for h in hyps if len(h.surfaces) == 2}
        triples = []
        for a, b, c in combinations(order, 3):
            if {frozenset((a, b)), frozenset((a, c)), frozenset((b, c))} <= present:
                triples.append(self._hyp((a, b, c)))
                rows = [a, b, c]

                def det(th, rows=rows):
                    A1, B1 = self.forms(th)
                    return float(np.linalg.det(np.c_[A1[0, rows], B1[0, rows]]))

                D = np.linalg.det(np.concatenate([A[:, rows], B[:, rows, None]], axis=2))
                special += self._roots(det, lattice, D)
        special = distinct_turns(special, lattice)
        thetas = np.unique(np.r_[lattice, special])
        slices = self._compute(thetas, triples)
        hyps += [h for i, h in enumerate(triples) if self._exists(slices, i)]
        slices = self._compute(thetas, hyps)
        hyps, slices = self._merge(hyps, slices)
        self.hypotheses = hyps
        self.order = order
        self.special = sorted(set(special))
        self.slices = slices
        return True

    def _merge(self, hyps: list[SliceHypothesis], slices: dict) -> tuple[list, dict]:
        """One hypothesis per set of configurations: hypotheses whose pieces are the same in every
        slice are one contact formation, of all their surfaces (a flush face and its two vertices'
        contacts hold on the same line; at a corner every contact holds at one configuration)."""
        thetas = sorted(slices)

        def same(h1, h2) -> bool:
            for th in thetas:
                p1, p2 = slices[th][h1], slices[th][h2]
                if (p1 is None) != (p2 is None):
                    return False
                if p1 is not None and (p1[0].shape != p2[0].shape or max(np.max(np.abs(p1[0] - p2[0])),
                                                                         np.max(np.abs(p1[1] - p2[1]))) > 1e-9):
                    return False
            return True

        groups: list[list[int]] = []
        for h in range(len(hyps)):
            for g in groups:
                if same(g[0], h):
                    g.append(h)
                    break
            else:
                groups.append([h])
        keep, merged = [], []
        for hs in groups:
            members = tuple(sorted({k for h in hs for k in hyps[h].surfaces}, key=self.order_of.__getitem__))
            keep.append(hs[0])
            merged.append(self._hyp(members))
        order = sorted(range(len(merged)), key=lambda i: (len(merged[i].surfaces) > 1, keep[i]))
        # sets with the same contacts (the same formation met in two places) are one hypothesis
        out, index = [], {}
        for i in order:
            index.setdefault(merged[i].surfaces, []).append(keep[i])
            if len(index[merged[i].surfaces]) == 1:
                out.append(merged[i])
        joined = {}
        for th, p in slices.items():
            row = []
            for hyp in out:
                got = [p[h] for h in index[hyp.surfaces] if p[h] is not None]
                row.append(None if not got else (np.vstack([g[0] for g in got]), np.vstack([g[1] for g in got])))
            joined[th] = row
        return out, joined

    def _hyp(self, members: tuple[int, ...]) -> SliceHypothesis:
        return SliceHypothesis(surfaces=tuple(members), keys=tuple(self.surfaces[k].key for k in members),
                               parts=frozenset(self.surfaces[k].part for k in members),
                               axes=frozenset(int(self.row_axis[k]) for k in members))

    def _set_mean(self, slices: dict, h: int) -> np.ndarray:
        """The mean configuration (n,) of hypothesis ``h``'s set in the domain (DESIGN.md §3's lettering: the
        dense method's is the mean of its samples there): over the lattice slices, or the special turns
        where it has none (a flush face), each segment weighted by its length in the domain."""
        lo, hi = self.domain[self.t, 0], self.domain[self.t, 1]
        inside = [th for th in sorted(slices) if slices[th][h] is not None
                  and self.domain[self.r, 0] - 1e-12 <= th <= self.domain[self.r, 1] + 1e-12]
        on_lattice = [th for th in inside if th not in self.special_set]
        pieces = [(th, *slices[th][h]) for th in (on_lattice or inside)]
        m = clipped_mean(pieces, lo, hi)
        if m is None:  # its pieces only touch the domain's edge: their unclipped mean
            m = clipped_mean(pieces, np.full(2, -np.inf), np.full(2, np.inf))
        out = np.zeros(len(self.U))
        out[self.t], out[self.r] = m[:2], m[2]
        return out

    def _exists(self, slices: dict, h: int) -> bool:
        """Whether hypothesis ``h`` has a piece in the domain in some slice of it."""
        lo, hi = self.domain[self.t, 0], self.domain[self.t, 1]
        centre, half = 0.5 * (lo + hi)[None], 0.5 * (hi - lo)
        for th, pieces in slices.items():
            if self.domain[self.r, 0] - 1e-12 <= th <= self.domain[self.r, 1] + 1e-12 and pieces[h] is not None:
                if segments_meet_boxes(centre, pieces[h][0], pieces[h][1], half)[0]:
                    return True
        return False
