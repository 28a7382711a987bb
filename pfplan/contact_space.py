"""Contact space (DESIGN.md §3): the C-surfaces and contact hypotheses of a task, and the label query.

:class:`ContactSpace` holds what :func:`pfplan.contact_sampling.build_contact_space` found by
sampling (its C-surfaces, :class:`Surface`, and its hypotheses, :class:`Hypothesis`: free, one
C-surface, or a contact formation of several), with a k-d tree of each hypothesis's samples in
``q / U``. It answers the SP label of measured configurations (:meth:`ContactSpace.labels`:
which hypotheses the uncertainty box meets), a certified margin of that label, and the
generalized normals of a hypothesis near a configuration or over a region.

These classes are pickled in the analysis cache (:mod:`pfplan.cache`): their module path is
part of every cached entry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from pfplan.box_index import BoxIndex
from pfplan.cell_lattice import CellLattice
from pfplan.exact_cones import friction_rays_at
from pfplan.features import BasicContact, normals_at
from pfplan.label_cells import CellLabels
from pfplan.on_demand.cone_rays import extreme_rays_by_nnls
from pfplan.oracle import ContactOracle

FREE = "free"

#: digits to which normals spanning a cone over a region are rounded (about 0.06 degrees)
NORMAL_DIGITS = 3
#: kept off a label's certified margin (:meth:`ContactSpace.label_margin`, in units of U) for the
#: rounding of the distances it rests on (about 1e-14 at the workspace's scale)
MARGIN_SAFETY = 1e-9
#: :meth:`ContactSpace.label_margin` answers from its exact run-time cell table (:mod:`pfplan.label_cells`);
#: False: the full computation each time (tests compare the two)
RUNTIME_MEMO = True


@dataclass(frozen=True)
class Surface:
    """One C-surface: a basic contact between the moving part and one environment part."""

    letter: str  #: its name: a, b, c, ...
    part: int  #: index of the environment part in the task file
    part_name: str  #: that part's name
    normal: np.ndarray  #: unit generalized normal in scaled coordinates, shape (n,)
    points: np.ndarray  #: sampled configurations on it (dof units), shape (k, n)
    contact_W: np.ndarray  #: world normal of the touching faces (from the environment), shape (3,)
    contact: BasicContact  #: the feature pair that touches on it, with its constraint and normal


@dataclass(frozen=True)
class Hypothesis:
    """A contact hypothesis: ``free``, one C-surface, or a contact formation of several."""

    name: str  #: ``free``, a surface letter, or the sorted letters of a formation
    surfaces: tuple[int, ...]  #: indices into :attr:`ContactSpace.surfaces` (empty for free)
    points: np.ndarray  #: sampled configurations of C_h (dof units), shape (k, n); empty for free
    normals: np.ndarray  #: generalized normals sampled on its surfaces (scaled, unit), shape (m, n)
    convex: bool = False  #: formations: the free space near it is the union of half-spaces
    parts: frozenset = frozenset()  #: names of the environment parts it touches
    contacts: tuple[BasicContact, ...] = ()  #: its basic contacts, one per surface
    rotates: bool = False  #: the task has rotational dofs (normals vary along C-surfaces)

    @property
    def is_free(self) -> bool:
        return not self.surfaces

    def normals_at(self, q: np.ndarray) -> np.ndarray:
        """Generalized normals ``J(q)^T n_W`` of its basic contacts at configuration ``q`` (dof units).

        Returns (m, n) unit vectors in scaled coordinates, one per surface. With translations
        only, ``J`` and ``n_W`` are constant along each C-surface, so the normals sampled on
        the surfaces (:attr:`normals`) are the value at every ``q`` and are returned as such.
        """
        if not self.rotates or not self.contacts:
            return self.normals
        return normals_at(self.contacts, q)


#: the residual below which a friction ray lies in the cone of the others (:meth:`ContactSpace.friction_rays_over`)
EXTREME_TOL = 1e-9


@dataclass(frozen=True)
class ContactSpace:
    """C-surfaces and hypotheses of a task, with the label query of DESIGN.md §3."""

    dofs: tuple[str, ...]
    scales: np.ndarray  #: dof units -> scaled coordinates, shape (n,)
    U: np.ndarray  #: position uncertainty half-widths (dof units), shape (n,)
    domain: np.ndarray  #: sampled true-configuration box (dof units), shape (n, 2)
    surfaces: tuple[Surface, ...]
    hypotheses: tuple[Hypothesis, ...]  #: free first, then surfaces, then formations
    step: np.ndarray  #: sampling grid step (dof units), shape (n,)
    trees: tuple = field(repr=False, compare=False)  #: per hypothesis: k-d tree of ``points / U`` (None: free)
    oracle: ContactOracle | None = field(default=None, repr=False, compare=False)  #: for free-space queries
    fcl_queries: int = 0

    def index(self, name: str) -> int:
        """Index of the hypothesis called ``name``."""
        return [h.name for h in self.hypotheses].index(name)

    def box_distance(self, q_hat: np.ndarray, h: int, bound: float = 1.5) -> np.ndarray:
        """For points ``q_hat`` (k, n): the smallest ``max_i |q_i - p_i| / U_i`` over p in C_h.

        A value <= 1 means the uncertainty box of ``q_hat`` meets C_h; values beyond
        ``bound`` are returned as ``inf`` (the query is much faster with a bound).
        """
        return self.box_nearest(q_hat, h, bound)[0]

    def box_nearest(self, q_hat: np.ndarray, h: int, bound: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`box_distance` (k,) and, per point, the index into ``h``'s points of a sample at that
        distance (``len(points)`` where the distance is beyond ``bound``; -1 for ``free``)."""
        tree = self._distance_trees[h]
        q_hat = np.atleast_2d(q_hat)
        if tree is None:
            return np.zeros(len(q_hat)), np.full(len(q_hat), -1)
        return tree.query(q_hat / self.U, p=np.inf, distance_upper_bound=bound)

    def labels(self, q_hat: np.ndarray, free_mask: np.ndarray | None = None) -> np.ndarray:
        """SP labels of measured configurations, as bit masks (bit j: hypothesis j).

        ``P(q_hat) = {h : (q_hat ± U) meets C_h}``; ``free`` is in it when the box meets any
        C-surface (it then touches free space) or ``q_hat`` itself is free.

        Parameters
        ----------
        q_hat : (k, n) array of measured configurations (dof units).
        free_mask : (k,) bool array, optional
            Whether each ``q_hat`` is collision-free; asked of the oracle when omitted.
        """
        q_hat = np.atleast_2d(np.asarray(q_hat, dtype=float))
        out = np.zeros(len(q_hat), dtype=np.int64)
        # a hypothesis is queried only for the points whose box meets its samples' bounding box
        lo, hi = self._sample_bounds
        x = q_hat / self.U
        near = np.max(np.maximum(lo[None] - x[:, None], x[:, None] - hi[None]), axis=2) <= 1.0  # (k, H)
        bound = 1.0 + 1e-9  # only "within 1" is asked (the tree keeps distances below its bound)
        for j in np.flatnonzero(near.any(axis=0)):
            rows = near[:, j]
            if rows.all():
                out |= (self.box_distance(q_hat, j, bound) <= 1.0).astype(np.int64) << j
            else:
                out[rows] |= (self.box_distance(q_hat[rows], j, bound) <= 1.0).astype(np.int64) << j
        if free_mask is None:
            # only points with no contact bit need the oracle (the others have free anyway)
            free_mask = np.zeros(len(q_hat), bool)
            unknown = out == 0
            if self.oracle and unknown.any():
                free_mask[unknown] = ~self.oracle.colliding_many(q_hat[unknown])
        out |= ((out != 0) | free_mask).astype(np.int64)  # bit 0: free
        return out

    def keep_labels(self, Q: np.ndarray) -> None:
        """Configurations (k, n) whose labels :meth:`label_margin` is about to be asked one by one (the
        executor's identification steps a pose round an impossible reading): a contact space that
        labels many configurations at once for less than one by one computes and keeps them here.
        This one does not (its :meth:`label_margin` is the fast path)."""

    def label_margin(self, q_hat: np.ndarray) -> tuple[int, float]:
        """The label of one measured configuration ``q_hat`` (n,), as :meth:`labels` gives it, and a
        margin: every configuration ``q`` with ``max_i |q_i - q_hat_i| / U_i < margin`` has the
        same label. The margin is 0 (nothing certified) when the label has no contact bit (free
        space is then asked of the oracle) or a box meets a C-surface exactly at its edge.

        Each contact bit compares a Chebyshev distance in ``q / U`` with 1 (the box distance to the
        hypothesis's samples, or to their bounding box when that is already beyond 1), and such a
        distance moves by at most the step: the margin is the least ``|distance - 1|``, less
        :data:`MARGIN_SAFETY` for rounding (distances beyond ``box_distance``'s bound count as 1.5).
        """
        q_hat = np.asarray(q_hat, dtype=float).reshape(-1)
        xl = ([a / u for a, u in zip(q_hat.tolist(), self.U.tolist())] if q_hat.shape == self.U.shape
              else (q_hat / self.U).tolist())  # q / U in Python numbers on the run-time path: numpy's quotients
        found = self._label_cells.label_margin_of(xl) if RUNTIME_MEMO else None
        out, margin = found if found is not None else self._contact_bits(np.array(xl))
        if out == 0:
            free = not bool(self.oracle.colliding_many(q_hat[None])[0]) if self.oracle else False
            return int(free), 0.0
        return out | 1, max(margin - MARGIN_SAFETY, 0.0)

    def _contact_bits(self, x: np.ndarray) -> tuple[int, float]:
        """The contact bits of the label at ``x`` (n,), ``q / U``, and the least gap of a bit's distance to 1:
        :meth:`label_margin`'s full computation."""
        lo, hi = self._sample_bounds
        gap = np.maximum(lo - x, x - hi).max(axis=1)  # (H,), as labels() computes it
        out, margin = 0, np.inf
        for j, g in enumerate(gap.tolist()):
            if g > 1.0:  # not near: the samples' bounding box is beyond the box (inf for none)
                margin = min(margin, g - 1.0)
                continue
            d = self._chebyshev(x, j)
            if d <= 1.0:
                out |= 1 << j
            margin = min(margin, 0.5 if d == np.inf else abs(d - 1.0))
        return out, margin

    def _chebyshev(self, x: np.ndarray, h: int, bound: float = 1.5) -> float:
        """:meth:`box_distance` of one point ``x`` (n,), already in ``q / U``: the least
        ``max_i |x_i - p_i|`` over the samples p of ``h`` (the same values the k-d tree compares),
        ``inf`` beyond ``bound``; by brute force over the samples within ``bound`` along the first
        dof (faster than the tree for one point)."""
        first, points = self._samples_by_first[h]
        a, b = np.searchsorted(first, (x[0] - bound, x[0] + bound)).tolist()
        if a == b:
            return np.inf
        d = float(np.abs(points[a:b] - x).max(axis=1).min())
        return d if d <= bound else np.inf

    @cached_property
    def _label_cells(self) -> CellLabels:
        """The run-time cell table of :meth:`label_margin` (:mod:`pfplan.label_cells`)."""
        lo, hi = self._sample_bounds
        return CellLabels(lo, hi, self._samples_by_first, MARGIN_SAFETY)

    @cached_property
    def _samples_by_first(self) -> tuple:
        """Per hypothesis its samples in ``q / U`` sorted by the first dof, and that column: (k,), (k, n)."""
        out = []
        for h in self.hypotheses:
            scaled = h.points / self.U if len(h.points) else np.zeros((0, len(self.U)))
            order = np.argsort(scaled[:, 0], kind="stable")
            out.append((np.ascontiguousarray(scaled[order, 0]), scaled[order]))
        return tuple(out)

    @cached_property
    def _distance_trees(self) -> tuple:
        """Per hypothesis a k-d tree of ``points / U`` with large leaves, for :meth:`box_distance`.

        A Chebyshev nearest-sample query on a densified surface meets many near-ties, and
        :attr:`trees` (small leaves) visits many nodes for them; leaves of 256 points answer
        about twice as fast with the same distances. :attr:`trees` stays for the nearest
        sample's index (:meth:`normals_near`), where a tie could pick another sample.
        """
        return tuple(None if t is None else cKDTree(h.points / self.U, leafsize=256)
                     for h, t in zip(self.hypotheses, self.trees))

    @cached_property
    def _sample_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of each hypothesis's samples in ``points / U``: lo, hi of shape (H, n);
        empty for ``free`` and hypotheses without samples (lo = inf, hi = -inf: never near)."""
        H, n = len(self.hypotheses), len(self.U)
        lo, hi = np.full((H, n), np.inf), np.full((H, n), -np.inf)
        for j, h in enumerate(self.hypotheses):
            if j > 0 and len(h.points):
                scaled = h.points / self.U
                lo[j], hi[j] = scaled.min(axis=0), scaled.max(axis=0)
        return lo, hi

    @cached_property
    def _box_index(self) -> tuple:
        """Per hypothesis its samples bucketed by U (:class:`~pfplan.box_index.BoxIndex`), for
        :meth:`normals_over`'s box test."""
        return tuple(BoxIndex(h.points, self.U) for h in self.hypotheses)

    def normals_near(self, h: int, q_hat: np.ndarray) -> np.ndarray:
        """(m, n) generalized normals of hypothesis ``h`` at its sample nearest ``q_hat`` (dof units).

        DESIGN.md §3: a hypothesis's normal cone is taken near the measured configuration.
        With translations only the normals are the same everywhere on C_h and no search is made.
        """
        hyp = self.hypotheses[h]
        if not hyp.rotates or hyp.is_free:
            return hyp.normals
        q_hat = np.asarray(q_hat, dtype=float)
        key = (h, q_hat.shape, q_hat.tobytes())  # the operators and the planner ask again at each SP's configuration
        found = self._normals_near.get(key)
        if found is None:
            found = hyp.normals_at(self._nearest_sample(h, q_hat))
            found.setflags(write=False)  # shared by every caller that asks the same
            self._normals_near[key] = found
        return found

    @cached_property
    def _normals_near(self) -> dict:
        """:meth:`normals_near`'s answers so far, by ``(h, q_hat shape, q_hat bytes)``."""
        return {}

    def normals_over(self, h: int, q_hats: np.ndarray, cell: np.ndarray,
                     lattice: CellLattice | None = None) -> np.ndarray:
        """(m, n) generalized normals spanning hypothesis ``h``'s cone over a region of measured configurations.

        DESIGN.md §3: with rotations the normal cone of ``C_h`` is taken near the measured
        boxes. The region is the union of the cells centred at ``q_hats`` (k, n), each of size
        ``cell``, widened by U; the normals are those of ``h``'s contacts at its samples in it
        that lie farthest along each dof and at the one nearest the region's middle (the
        normal ``J(q)^T n`` varies smoothly, so these span its range), rounded to
        :data:`NORMAL_DIGITS` digits and deduplicated so that neighbouring SPs share their
        cones. With translations only the normals are constant and are returned as such.
        ``lattice``, when ``q_hats`` are the centres of the cells of a :class:`CellLattice`, answers which
        samples' boxes meet a cell from the lattice's cell counts, and the k-d tree of the centres only
        where that is too close to call (the same samples).
        """
        hyp = self.hypotheses[h]
        if not hyp.rotates or hyp.is_free:
            return hyp.normals
        q_hats = np.atleast_2d(q_hats)
        pts = self._region_samples(h, q_hats, cell, lattice)
        if len(pts) == 0:
            return self.normals_near(h, q_hats.mean(axis=0))
        G = np.vstack([hyp.normals_at(p) for p in pts])
        G = np.round(G, NORMAL_DIGITS)
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        return np.unique(G, axis=0)

    def friction_rays_over(self, h: int, q_hats: np.ndarray, cell: np.ndarray, mu: float,
                           lattice: CellLattice | None = None) -> np.ndarray:
        """(k, n) unit rays spanning hypothesis ``h``'s exact friction cone over a region (issue 8).

        :meth:`normals_over`'s samples, and at each the rays ``N +- mu T`` of every contact of ``h``
        (:func:`pfplan.exact_cones.friction_rays_at`) in place of the normals ``N``; rounded to
        :data:`NORMAL_DIGITS` digits, deduplicated and kept to the cone's extreme rays. Where the
        region holds no sample, the sample nearest its middle (as :meth:`normals_near`).
        """
        hyp = self.hypotheses[h]
        q_hats = np.atleast_2d(q_hats)
        pts = self._region_samples(h, q_hats, cell, lattice)
        if len(pts) == 0:
            pts = self._nearest_sample(h, q_hats.mean(axis=0))[None]
        G = np.vstack([friction_rays_at(hyp.contacts, p, mu) for p in pts])
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        G = np.round(G, NORMAL_DIGITS)
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        return extreme_rays_by_nnls(np.unique(G, axis=0), EXTREME_TOL)

    def _nearest_sample(self, h: int, q_hat: np.ndarray) -> np.ndarray:
        """(n,) the sample of ``h`` nearest ``q_hat`` (dof units) in the max norm of ``q / U``."""
        _, k = self.trees[h].query(q_hat / self.U, p=np.inf)
        return self.hypotheses[h].points[k]

    def _region_samples(self, h: int, q_hats: np.ndarray, cell: np.ndarray,
                        lattice: CellLattice | None) -> np.ndarray:
        """(k, n) the samples of ``h`` whose normals span its cone over the region of :meth:`normals_over`:
        of its samples whose box meets a cell, those farthest along each dof and the one nearest the
        region's middle, in their order; empty when none meets a cell."""
        hyp = self.hypotheses[h]
        lo = q_hats.min(axis=0) - 0.5 * cell - self.U
        hi = q_hats.max(axis=0) + 0.5 * cell + self.U
        # the samples in the box [lo, hi], in their order (the box test on the samples of the buckets it meets)
        pts = hyp.points[self._box_index[h].rows_in(lo, hi)]
        if len(pts):  # of those in the bounding box, the ones whose box meets a cell's
            half = 0.5 * cell + self.U
            x = pts / half
            if lattice is None:
                ask, meets = np.ones(len(pts), bool), np.zeros(len(pts), bool)
            else:
                meets, ask = lattice.meets(x, half, 1.0 + 1e-9)
            if ask.any():
                tree = cKDTree(q_hats / half)
                d, _ = tree.query(x[ask], p=np.inf, distance_upper_bound=1.0 + 1e-9)
                meets[ask] = d <= 1.0 + 1e-9
            pts = pts[meets]
        if len(pts) == 0:
            return pts
        mid = q_hats.mean(axis=0)
        picks = {int(np.argmin(np.max(np.abs(pts - mid) / self.U, axis=1)))}
        for i in range(pts.shape[1]):
            picks |= {int(np.argmin(pts[:, i])), int(np.argmax(pts[:, i]))}
        return pts[sorted(picks)]

    def hypotheses_of(self, mask: int) -> list[int]:
        """Indices of the hypotheses in a label bit mask."""
        return [j for j in range(len(self.hypotheses)) if mask >> j & 1]
