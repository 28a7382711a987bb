"""SP labels with three turns (six dofs), decided slice by slice in rotation (DESIGN.md §3, §11).

At a fixed rotation ``R`` every basic contact's constraint is affine in the translation ``t`` (m), and
each convex environment part's C-obstacle is the convex polytope of :mod:`pfplan.on_demand.minkowski`
(exact; its faces are the basic contacts, named by feature pairs). So a *slice* (one rotation) is a
translational problem, solved as :mod:`pfplan.on_demand.labelling` solves one:

* a C-surface in the slice is a face of its part's C-obstacle, minus the other parts' open C-obstacles
  (convex pieces: :func:`pfplan.on_demand.pieces.subtract`);
* a formation of two contacts is where two faces meet (an edge of one C-obstacle, or where the faces
  of two parts' C-obstacles cross), of three a point where such a segment ends on a third face, under
  the same subtraction;
* the box ``t_hat ± U_t`` meets a piece by the separating-axis test (the grown set's half-spaces).

``h in P(q_hat)`` when some slice of the rotation *lattice* inside the rotation box ``r_hat ± U_r`` has
a piece of ``h`` meeting the translational box. The lattice is ``theta0 + k delta`` per rotation dof,
``delta = cell / sub`` (``cell`` the measurement grid's cell, ``theta0`` the lower end of cell 0's box),
so when ``sub / resolution`` is a whole number both ends of every grid cell's rotation box are slices.
That is the method's one approximation: a set that exists between slices only (a face flush on a face
holds at isolated rotations; a formation whose piece moves through the box between slices) is missed;
``tests/test_rotation_slices.py`` and ``bench/rotation_slices.py`` measure it by halving ``delta``
(BENCHMARKS.md: 2 % of surface labels, 13-24 % of formation labels change at one slice per cell). Slices are built when a
label asks for them and kept. Hypotheses are numbered as they are first met; their names (the sorted
contact keys) are the same in every slice.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations, product

import numpy as np

from pfplan.errors import UnsupportedTaskError
from pfplan.features import MOVING, BasicContact
from pfplan.geometry import dof_scales
from pfplan.kinematics import rot_rpy
from pfplan.on_demand.minkowski import obstacle_facets
from pfplan.on_demand.piece_index import PieceIndex
from pfplan.on_demand.slice_memo import SliceMemo
from pfplan.on_demand.pieces import (TOL, axes_and_extents_many, boxes_meet, clip, clip_to_box, segment_on_plane,
                                     subtract)
from pfplan.spec import Task

#: :meth:`RotationSlices.slices_of`'s lattice offsets of each span, made once (read only)
_OFFSETS: dict = {}
#: pieces are kept within the workspace's translations widened by this many U (a box of a measured
#: configuration up to 1.5 U outside the workspace reaches 2.5 U)
BOUND = 3.0
#: (m) a piece whose corners' values on a face, all in one product, are at most this is inside that face for
#: :func:`~pfplan.on_demand.pieces.clip` too (TOL less a margin far above the products' rounding)
INSIDE = TOL - 1e-13
#: boxes per slice asked from which :meth:`RotationSlices.labels` tests slice by slice (below, by the piece index)
BOXES_PER_SLICE = 32
#: boxes tested against one slice at a time (bounds the (boxes, pieces) prefilter's memory)
CELLS_AT_ONCE = 20_000
#: (box, slice) pairs whose candidate pieces from the piece index are tested at once (bounds their memory)
PAIRS_AT_ONCE = 2_000


def _bounds(piece: np.ndarray) -> tuple[list, list]:
    """A piece's least and greatest corner coordinates, as lists of Python floats (``piece.min(axis=0)``,
    ``piece.max(axis=0)``: the same numbers)."""
    rows = piece.tolist()
    return [min(c) for c in zip(*rows)], [max(c) for c in zip(*rows)]


@dataclass
class Slice:
    """The pieces of every hypothesis met at one rotation, as arrays for the box test."""

    rotation: np.ndarray  #: (3,) rx ry rz (rad)
    hyp: np.ndarray  #: (p,) hypothesis index of each piece
    pieces: list  #: (k, 3) corners of each piece (m)
    axes: np.ndarray  #: (p, A, 3) separating axes (:func:`~pfplan.on_demand.pieces.axes_and_extents`)
    lo: np.ndarray  #: (p, A)
    hi: np.ndarray  #: (p, A)
    box_lo: np.ndarray  #: (p, 3) each piece's bounding box
    box_hi: np.ndarray  #: (p, 3)


class RotationSlices:
    """Labels of a six-dof task from slices of a rotation lattice (module docstring).

    Parameters
    ----------
    task : a task with all six dofs; box and convex parts.
    polytopes : part index -> polytope (``features.MOVING``: the moving part, frame M), as
        :attr:`pfplan.fcl_scene.Scene.polytopes`.
    origin, cell : (6,) the measurement grid's cell 0 centre and cell size (dof units).
    sub : slices per grid cell along each rotation dof.

    Raises
    ------
    UnsupportedTaskError
        Not all six dofs.
    """

    def __init__(self, task: Task, polytopes: dict, origin: np.ndarray, cell: np.ndarray, sub: int = 1,
                 domain: np.ndarray | None = None):
        if task.n != 6 or sorted(task.dofs) != sorted(("x", "y", "z", "rx", "ry", "rz")):
            raise UnsupportedTaskError(f"dofs: {list(task.dofs)}; rotation slices need all six dofs")
        self.task = task
        self.t = [task.dofs.index(d) for d in ("x", "y", "z")]
        self.r = [task.dofs.index(d) for d in ("rx", "ry", "rz")]
        self.U = np.asarray(task.uncertainty.position, dtype=float)
        self.sub = int(sub)
        self.delta = np.asarray(cell, dtype=float)[self.r] / self.sub
        self.theta0 = np.asarray(origin, dtype=float)[self.r] - self.U[self.r]
        self.moving = polytopes[MOVING]
        self.env = [polytopes[p] for p in range(len(task.environment))]
        self.scales = dof_scales(task)
        ws = np.asarray(task.workspace, dtype=float) if domain is None else np.asarray(domain, dtype=float)
        reach = BOUND * self.U[self.t]
        self.bound = np.c_[ws[self.t, 0] - reach, ws[self.t, 1] + reach]  #: (3, 2) translations pieces are kept in
        self.slices: dict[tuple, Slice] = {}
        self.keys: list[tuple] = []  #: per hypothesis: its contact keys, sorted
        self.index: dict[tuple, int] = {}
        self.contacts: dict[tuple, BasicContact] = {}  #: contact key -> its constraint and normal
        self.slices_built = 0

    def __getstate__(self) -> dict:
        """Pickled without the pieces kept end to end (:meth:`_index`: the slices' own arrays again), which
        :meth:`labels` builds again on first use."""
        state = dict(self.__dict__)
        state.pop("_pieces", None)
        state.pop("_kept_tests", None)
        return state

    # ---------------------------------------------------------------- one slice

    def rotation(self, k) -> np.ndarray:
        """(3,) rx ry rz of lattice slice ``k`` (3 ints)."""
        return self.theta0 + np.asarray(k, dtype=float) * self.delta

    def configuration(self, t: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """(6,) the task configuration of translation ``t`` and rotation ``rx ry rz``."""
        q = np.zeros(6)
        q[self.t], q[self.r] = t, rotation
        return q

    def _hypothesis(self, keys: tuple) -> int:
        keys = tuple(sorted(keys))
        if keys not in self.index:
            self.index[keys] = len(self.keys)
            self.keys.append(keys)
        return self.index[keys]

    def _contact(self, key: tuple, q: np.ndarray) -> None:
        if key not in self.contacts:
            part, f_mov, f_env = key
            self.contacts[key] = BasicContact.from_features(self.task.dofs, self.scales, self.moving, self.env[part],
                                                            (f_mov, f_env), q)

    def slice(self, k: tuple) -> Slice:
        """Lattice slice ``k`` (3 ints), built on first use."""
        k = tuple(int(v) for v in k)
        if k not in self.slices:
            self.slices[k] = self._build(self.rotation(k))
        return self.slices[k]

    def _bounded(self, facets: list) -> list:
        """The facets with their polygons clipped to :attr:`bound` (those outside it dropped)."""
        out = []
        for f in facets:
            poly = clip_to_box(f.polygon, self.bound[:, 0], self.bound[:, 1])
            if len(poly) >= 3:
                out.append(replace(f, polygon=poly))
        return out

    def _build(self, rotation: np.ndarray) -> Slice:
        self.slices_built += 1
        R = rot_rpy(*rotation)
        facets = [self._bounded(obstacle_facets(env, self.moving, p, R, outside=self.bound))
                  for p, env in enumerate(self.env)]
        N = [np.array([f.normal for f in fs]) for fs in facets]
        D = [np.array([f.offset for f in fs]) for fs in facets]
        hull_lo = [np.min(np.vstack([f.polygon for f in fs]), axis=0) for fs in facets]
        hull_hi = [np.max(np.vstack([f.polygon for f in fs]), axis=0) for fs in facets]
        parts = range(len(facets))

        reach = [((lo - TOL).tolist(), (hi + TOL).tolist()) for lo, hi in zip(hull_lo, hull_hi)]  # each hull's box

        def minus_others(pieces, mine):
            boxes = [_bounds(x) for x in pieces]  # each piece's bounding box, found once for every part
            for p in parts:
                if p in mine or not pieces:
                    continue
                lo_p, hi_p = reach[p]
                near, far, far_boxes = [], [], []  # the pieces whose bounding box meets part p's hull's, and the others
                for x, (x_lo, x_hi) in zip(pieces, boxes):
                    if all(a >= b for a, b in zip(x_hi, lo_p)) and all(a <= b for a, b in zip(x_lo, hi_p)):
                        near.append(x)
                    else:
                        far.append(x)
                        far_boxes.append((x_lo, x_hi))
                if near:
                    cut = subtract(near, N[p], D[p])
                    pieces, boxes = far + cut, far_boxes + [_bounds(x) for x in cut]
            return pieces

        found: list[tuple[tuple, np.ndarray]] = []  # (contact keys, piece)
        for p in parts:
            for f in facets[p]:
                for piece in minus_others([f.polygon], {p}):
                    found.append(((f.key,), piece))
        segments = []  # (facet a, facet b, segment) of two contacts
        for p in parts:
            for i, j in combinations(range(len(facets[p])), 2):  # edges of one C-obstacle
                fi, fj = facets[p][i], facets[p][j]
                if abs(fi.normal @ fj.normal) > 1 - 1e-9:
                    continue
                g = fi.polygon @ fj.normal + fj.offset
                on = np.abs(g) <= TOL
                if on.sum() >= 2:
                    segments.append((fi, fj, fi.polygon[on][[0, -1]], {p}))
        for p, q in combinations(parts, 2):  # faces of two C-obstacles crossing
            if np.any(hull_hi[p] < hull_lo[q] - TOL) or np.any(hull_hi[q] < hull_lo[p] - TOL):
                continue
            for fi in facets[p]:
                g = fi.polygon @ N[q].T + D[q]
                for j in np.flatnonzero((g.min(axis=0) <= TOL) & (g.max(axis=0) >= -TOL)):
                    fj = facets[q][j]
                    if abs(fi.normal @ fj.normal) > 1 - 1e-9:
                        continue
                    seg = segment_on_plane(fi.polygon, fj.normal, fj.offset)
                    G = None  # the segment's values on every face of q, while it is unchanged
                    for jj in range(len(facets[q])):
                        if jj == j or not len(seg):
                            continue
                        if G is None:
                            G = seg @ N[q].T + D[q]
                        if (G[:, jj] <= INSIDE).all():
                            continue  # inside that face: clip would return it as it is
                        cut = clip(seg, N[q][jj], D[q][jj], outside=False)
                        if cut is not seg:
                            seg, G = cut, None
                    if len(seg):
                        segments.append((fi, fj, seg, {p, q}))
        every = [f for p in parts for f in facets[p]]
        N_all, D_all = np.vstack(N), np.concatenate(D)
        for fi, fj, seg, mine in segments:
            for piece in minus_others([seg], mine):
                found.append(((fi.key, fj.key), piece))
                for end in piece:  # a third face through an end: a formation of three
                    for k in np.flatnonzero(np.abs(end @ N_all.T + D_all) <= TOL):
                        fk = every[k]
                        if fk.key in (fi.key, fj.key) or np.any(N[fk.part] @ end + D[fk.part] > TOL):
                            continue  # its own faces, or on the plane of a face but off the face
                        if minus_others([end[None]], mine | {fk.part}):
                            found.append(((fi.key, fj.key, fk.key), end[None]))
        return self._assemble(rotation, found)

    def _assemble(self, rotation: np.ndarray, found: list, kept: Slice | None = None) -> Slice:
        """The slice at ``rotation`` of its pieces ``found``, ``[(contact keys, (k, 3) piece)]`` in the order
        they were found; numbers the hypotheses first met and makes the contacts first met, as it goes.
        ``kept``: the same slice made elsewhere (:meth:`export`), whose pieces' separating axes and extents
        are taken instead of computed again (the same numbers)."""
        for keys, piece in found:
            q = self.configuration(piece.mean(axis=0), rotation)
            for key in keys:
                self._contact(key, q)
        hyp = np.array([self._hypothesis(keys) for keys, _ in found], dtype=int)
        pieces = [piece for _, piece in found]
        if kept is not None:
            return replace(kept, rotation=rotation, hyp=hyp, pieces=pieces)
        if not found:
            z = np.zeros((0, 3))
            return Slice(rotation, hyp, [], np.zeros((0, 0, 3)), np.zeros((0, 0)), np.zeros((0, 0)), z, z)
        axes, lo, hi = axes_and_extents_many(pieces)
        return Slice(rotation=rotation, hyp=hyp, pieces=pieces, axes=axes, lo=lo, hi=hi,
                     box_lo=np.array([x.min(axis=0) for x in pieces]), box_hi=np.array([x.max(axis=0) for x in pieces]))

    def export(self, k: tuple) -> tuple[list, Slice]:
        """Kept slice ``k`` for another process (:mod:`pfplan.run_store`): its pieces as :meth:`_assemble` takes
        them (contact keys and corners, in order) and the slice (its hypothesis numbers are this set's)."""
        sl = self.slices[k]
        return [(self.keys[int(h)], piece) for h, piece in zip(sl.hyp, sl.pieces)], sl

    def absorb(self, k: tuple, exported: tuple[list, Slice]) -> None:
        """Keep lattice slice ``k`` (3 ints) as :meth:`export` gave it (of the same task and lattice) unless it is
        kept already: the slice :meth:`slice` would build, its hypotheses numbered here."""
        k = tuple(int(v) for v in k)
        if k not in self.slices:
            found, kept = exported
            self.slices[k] = self._assemble(self.rotation(k), found, kept)

    # ---------------------------------------------------------------- queries

    def lattice_range(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k, 3) each: the least and greatest lattice index per rotation dof inside each box's rotations."""
        a = (Q[:, self.r] - self.U[self.r] - self.theta0) / self.delta
        b = (Q[:, self.r] + self.U[self.r] - self.theta0) / self.delta
        return np.ceil(a - 1e-9).astype(int), np.floor(b + 1e-9).astype(int)

    def slices_of(self, Q: np.ndarray, ranges: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The lattice slices inside each box's rotations: (pairs, 3) slice indices and (pairs,) rows of ``Q``.
        ``ranges``: ``Q``'s :meth:`lattice_range` when the caller has it."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        lo, hi = self.lattice_range(Q) if ranges is None else ranges
        span = int(np.max(hi - lo)) + 1 if len(Q) else 0
        off = _OFFSETS.get(span)
        if off is None:
            off = _OFFSETS[span] = np.array(list(product(range(span), repeat=3)), dtype=int)
            off.setflags(write=False)
        ks = lo[:, None, :] + off[None]
        ok = np.all(ks <= hi[:, None, :], axis=2)
        rows = np.broadcast_to(np.arange(len(Q))[:, None], ok.shape)[ok]
        return ks[ok], rows

    def labels(self, Q: np.ndarray, run_time: bool = False) -> np.ndarray:
        """(k, H) bool: whether the box ``Q[i] ± U`` meets each hypothesis (H: those met so far, in the
        order :attr:`keys` numbers them) in some lattice slice inside its rotations.

        Where the boxes are few for their slices (the executor's poses), the pieces a box may meet in its slices
        are found at once for all boxes from the slices' bucket grid (:class:`~pfplan.on_demand.piece_index.
        PieceIndex`, which loses none) and tested in groups of :data:`PAIRS_AT_ONCE` (box, slice) pairs; where
        they are many (:data:`BOXES_PER_SLICE`: an exploration's wave), each slice's pieces are tested against
        its boxes. Both make the same comparisons, pair by pair. ``run_time`` (the executor's few boxes): each
        (box, slice) pair is answered by :class:`~pfplan.on_demand.slice_memo.SliceMemo`, which makes those
        comparisons again only where the translation has left the radius certified at one it kept."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if run_time:
            return self._memo().labels(self, Q)
        ks, rows = self.slices_of(Q)
        if not len(ks):
            return np.zeros((len(Q), len(self.keys)), dtype=bool)
        uniq, inv = np.unique(ks, axis=0, return_inverse=True)
        for k in uniq:
            self.slice(tuple(k))
        out = np.zeros((len(Q), len(self.keys)), dtype=bool)
        Ut = self.U[self.t]
        T = Q[:, self.t]
        if len(ks) >= BOXES_PER_SLICE * len(uniq):  # many boxes per slice (an exploration's wave): slice by slice
            inv = np.ravel(inv)
            for s, k in enumerate(uniq):
                sl = self.slices[tuple(int(v) for v in k)]
                cells = rows[inv == s]
                for c0 in range(0, len(cells) if len(sl.hyp) else 0, CELLS_AT_ONCE):
                    cs = cells[c0:c0 + CELLS_AT_ONCE]
                    Tc = T[cs]
                    near = np.all((Tc[:, None] + Ut >= sl.box_lo[None] - TOL)
                                  & (Tc[:, None] - Ut <= sl.box_hi[None] + TOL), axis=2)
                    ii, jj = np.nonzero(near)
                    hit = boxes_meet(Tc[ii], Ut, sl.axes[jj], sl.lo[jj], sl.hi[jj])
                    out[cs[ii[hit]], sl.hyp[jj[hit]]] = True
            return out
        index = self._index()
        if not index.n:
            return out
        serials = np.array([index.serial[tuple(int(v) for v in k)] for k in uniq], dtype=np.int64)[np.ravel(inv)]
        box_lo, box_hi, axes, lo, hi, hyp = (index.rows(name) for name in index.FIELDS)
        for p0 in range(0, len(ks), PAIRS_AT_ONCE):
            row, piece = index.pairs(serials[p0:p0 + PAIRS_AT_ONCE], rows[p0:p0 + PAIRS_AT_ONCE], T, Ut)
            Tr = T[row]
            near = np.all((Tr + Ut >= box_lo[piece] - TOL) & (Tr - Ut <= box_hi[piece] + TOL), axis=1)
            piece, row = piece[near], row[near]
            hit = boxes_meet(T[row], Ut, axes[piece], lo[piece], hi[piece])
            out[row[hit], hyp[piece[hit]]] = True
        return out

    def _memo(self) -> SliceMemo:
        """The run-time memo of the slices' box tests (not pickled with the slices)."""
        memo = self.__dict__.get("_kept_tests")
        if memo is None:
            memo = self.__dict__["_kept_tests"] = SliceMemo(self.U[self.t])
        return memo

    def _index(self) -> PieceIndex:
        """The pieces of every slice built so far (extended as slices are built)."""
        index = self.__dict__.get("_pieces")
        if index is None:
            index = self.__dict__["_pieces"] = PieceIndex(self.U[self.t], self.bound)
        if len(index) < len(self.slices):
            index.extend([(k, sl) for k, sl in self.slices.items() if k not in index.serial])
        return index

    def witness(self, q_hat: np.ndarray, h: int) -> np.ndarray | None:
        """A configuration (6,) of hypothesis ``h`` in the box ``q_hat ± U`` on one of its lattice slices
        (a corner's mean of a piece clipped to the box), or None."""
        q_hat = np.asarray(q_hat, dtype=float)
        ks, _ = self.slices_of(q_hat[None])
        lo, hi = q_hat[self.t] - self.U[self.t], q_hat[self.t] + self.U[self.t]
        for k in ks:
            sl = self.slice(tuple(k))
            for j in np.flatnonzero(sl.hyp == h):
                piece = clip_to_box(sl.pieces[j], lo, hi)
                if len(piece):
                    return self.configuration(piece.mean(axis=0), sl.rotation)
        return None
