"""PF-states (DESIGN.md §3): SP labels, SPs, null-force and force states, goal states.

The dense method (exact up to the grid resolution, for up to 3 dof; built by :mod:`pfplan.partition_build`):

* a grid of measured configurations over the workspace, cell ``resolution * U``; each
  cell centre gets its SP label ``P(q_hat)`` exactly from the sampled C-surfaces
  (:meth:`ContactSpace.labels`);
* an SP is a face-connected component of cells with one and the same non-empty label;
* each SP has one null-force state and one force state per connected region of force
  directions with one and the same non-empty force label
  ``F(f) = {h in label, h != free : angle(f, N_h) <= U_phi}``; the regions come from
  :func:`pfplan.force_regions.force_regions` (in 3 dof exact, from the cones' geometry,
  with a witness direction of every region added to the candidate directions; in 2 dof
  runs of the dense ring), and a force state's directions are the candidates inside it. With
  friction and a turn (below six dofs) the cone of ``h`` is its exact friction cone (the rays
  ``N +- mu T`` of its contacts, :mod:`pfplan.exact_cones`) and ``F(f)`` asks ``angle(f, FC_h) <= U_phi``.

Names follow the paper: lower-case letters of the C-surfaces in the SP label, then ``O``
(null force) or the upper-case letters of the single-surface hypotheses of the force
label (when it has none, the surfaces of its smallest formations); free space alone is ``OO``.
A name met twice gets a suffix ``_2``, ``_3``, … in grid order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from operator import sub as minus

import numpy as np

from pfplan.arrays import getvector, norm
from pfplan.contact_space import ContactSpace
from pfplan.directions import Directions
from pfplan.spec import Task

#: labels with their margins kept by :meth:`Partition.label_of`
LABELS_KEPT = 4


@dataclass(frozen=True)
class SP:
    """A state position projection: a connected region of one SP label."""

    index: int
    name: str  #: the lower-case letters (empty for free space alone)
    label: int  #: bit mask of hypotheses
    hypotheses: tuple[int, ...]  #: indices into ``ContactSpace.hypotheses``
    cells: int  #: number of grid cells


@dataclass(frozen=True)
class PFState:
    """A PF-state: an SP times a set of force directions."""

    index: int
    name: str
    sp: int  #: index of its SP
    null_force: bool
    hypotheses: tuple[int, ...]  #: the null state: the SP label; a force state: its force label
    directions: np.ndarray  #: force states: indices of its force directions; null: empty
    goal: bool


@dataclass
class Partition:
    """The PF-states of a task and everything needed to classify an observation."""

    task: Task
    cs: ContactSpace
    dirs: Directions
    origin: np.ndarray  #: centre of cell 0 (dof units), shape (n,)
    cell: np.ndarray  #: cell size (dof units), shape (n,)
    sp_grid: np.ndarray  #: SP index of each cell, -1 outside the uncertain contact subspace
    label_grid: np.ndarray  #: label bit mask of each cell
    sps: list[SP]
    states: list[PFState]
    force_labels: dict[int, np.ndarray]  #: per SP: (M,) force-label bit mask of each direction
    null_of: dict[int, int]  #: SP index -> its null state's index
    angles: np.ndarray  #: (H, M) angle of each candidate direction to each hypothesis's cone
    #: pairs (i < j) of force states of one SP whose direction regions share a boundary
    #: (:attr:`pfplan.force_regions.ForceRegions.contiguous`)
    force_contiguous: frozenset[tuple[int, int]] = frozenset()
    #: per SP: hypothesis -> (k, n) generators of its cone over the SP's cells, those its force regions were
    #: made of (:meth:`ContactSpace.normals_over`; under a turn below six dofs the exact friction cone's rays,
    #: :meth:`ContactSpace.friction_rays_over`); kept for the run-time identification of six dofs
    generators: dict = field(default_factory=dict, repr=False, compare=False)
    #: (SPs, M) index of the force state holding each direction, -1 for none (from ``states``)
    force_table: np.ndarray = field(init=False, repr=False)
    #: run-time memos of :meth:`sp_of` (exact: same answers): the last labels asked, each with its
    #: certified margin (:meth:`ContactSpace.label_margin`), and the SP of each (label, grid cell)
    _labels_near: list = field(default_factory=list, init=False, repr=False, compare=False)
    _sp_of_cell: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    #: :meth:`_interior_sp` per grid cell, and the grid's origin and cell as lists (:meth:`_cell_index`)
    _interior_of_cell: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _grid_lists: tuple | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.force_table = -np.ones((len(self.sps), len(self.dirs)), dtype=int)
        for s in self.states:
            if not s.null_force:
                self.force_table[s.sp, s.directions] = s.index

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.states]

    def sp_cells(self, sp: int) -> np.ndarray:
        """(k, n) centres of the grid cells of SP ``sp`` (dof units)."""
        return cell_centres(self.origin, self.cell, self.sp_grid == sp)

    def sp_configuration(self, sp: int) -> np.ndarray:
        """A measured configuration inside SP ``sp`` (dof units): the centre of its first grid cell.

        The hypotheses of a state take their normals there (:meth:`ContactSpace.normals_near`).
        """
        k = int(np.argmax(self.sp_grid.ravel() == sp))
        return self.origin + np.array(np.unravel_index(k, self.sp_grid.shape)) * self.cell

    def contacts_held(self, sp: int, h: int) -> list[int] | None:
        """The positions (in hypothesis ``h``'s surfaces) of the contacts ``h`` may make in SP ``sp``; None: all
        of them (here always; a six-dof merged hypothesis holds contacts only some of its SPs meet)."""
        return None

    def state(self, name: str) -> PFState:
        """The state called ``name``.

        Raises
        ------
        KeyError
        """
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)

    def hypothesis_names(self, s: PFState) -> list[str]:
        return [self.cs.hypotheses[h].name for h in s.hypotheses]

    def centres(self) -> np.ndarray:
        """Cell centres (cells, n), in C order of the grid."""
        idx = np.indices(self.sp_grid.shape).reshape(self.cs.U.size, -1).T
        return self.origin + idx * self.cell

    # ------------------------------------------------------------ classification

    def label_of(self, q_hat: np.ndarray) -> int:
        """The SP label of one measured configuration (n,), as ``cs.labels`` gives it; a point within
        the certified margin of one of the last few asked takes its label (the executor asks
        points a few micrometres apart, 100 times a second)."""
        x = (q_hat / self.cs.U).tolist()
        for y, label, margin in self._labels_near:
            if max(map(abs, map(minus, x, y))) < margin:
                return label
        label, margin = self.cs.label_margin(q_hat)
        if margin > 0:
            self._labels_near.insert(0, (x, label, margin))
            del self._labels_near[LABELS_KEPT:]
        return label

    def sp_of(self, q_hat: np.ndarray, label: int | None = None) -> int | None:
        """The SP of a measured configuration, or ``None`` outside the uncertain contact subspace."""
        found = self._sps_of(q_hat, label)
        return found[0][0] if found else None

    def _sps_of(self, q_hat: np.ndarray, label: int | None = None,
                k: list[int] | None = None) -> tuple[tuple[int, bool], ...]:
        """The SPs a measured configuration may be classified in, best first, each with whether its label
        holds every hypothesis of the configuration's own (:meth:`_sp_of_cell_search`); empty outside the
        uncertain contact subspace. ``k``: its grid cell (:meth:`_cell_index`) when the caller has it."""
        q_hat = np.asarray(q_hat, dtype=float)
        if label is None:
            label = self.label_of(q_hat)
        if label == 0:
            return ()
        if k is None:
            k = self._cell_index(q_hat)  # the answer depends on the label and the cell only
        key = (label, tuple(k))
        if key not in self._sp_of_cell:
            self._sp_of_cell[key] = self._sp_of_cell_search(k, label)
        return self._sp_of_cell[key]

    def _sp_of_cell_search(self, k: list[int], label: int) -> tuple[tuple[int, bool], ...]:
        """The SP of label ``label`` most common in the smallest window round cell ``k`` holding it.

        Where no cell within 3 of ``k`` holds it, the label is a sliver thinner than a cell between cells of other
        labels (slot-001 of the seed-2 family: the box of a peg on the rim reaching the slot's far wall but not the
        step beyond it, ``abcd`` between ``ab`` and ``abcde``, 1 mm wide on a 1.5 mm grid; slot-025: the box
        reaching the rim and the bottom at once, ``abf``, 37 um between ``ab`` and ``bf``). The plan knows the
        grid's SPs there, so the candidates are the SPs of the cell and its neighbours: first those whose label
        holds every hypothesis of ``label`` (the smallest first), then the cell's own, then the rest by how many
        hypotheses their labels and ``label`` do not share; each with whether its label holds ``label``
        (:meth:`classify` takes no goal state of one that does not). The earlier rule took the one SP of that
        label anywhere in the grid (slot-001: ``abcd`` 8 mm below, at the slot's bottom, whose plan sent the peg
        on the rim back the way it came) and left the rest to the executor's snapping (slot-025: into the
        bottom's goal state ``bfF`` from the rim, "goal not confirmed"). A task with a turn keeps that rule: there a
        pressed part's measured pose lies outside the rigid model routinely, and the identification's compliance
        steps (:func:`pfplan.identification.classify_reading`) find its state where a label has no SP; the
        neighbour's superset SP pre-empted them on peg_tilt_3dof (damping trial 21 of seed 1: ``defghiDE_2`` held to
        the timeout where they found ``dfhD_3`` and the goal)."""
        shape = self.sp_grid.shape
        for radius in range(0, 4):
            win = tuple(slice(min(max(a - radius, 0), s - 1), min(max(a + radius, 0), s - 1) + 1)
                        for a, s in zip(k, shape))
            cand = self.sp_grid[win][self.label_grid[win] == label]
            cand = cand[cand >= 0]
            if len(cand):
                return ((int(np.bincount(cand).argmax()), True),)
        if any(self.task.rotational):  # the earlier rule (see the docstring)
            same = [sp.index for sp in self.sps if sp.label == label]
            return ((same[0], True),) if len(same) == 1 else ()
        cell = tuple(min(max(a, 0), s - 1) for a, s in zip(k, shape))
        win = tuple(slice(max(a - 1, 0), a + 2) for a in cell)
        near = [int(v) for v in np.unique(self.sp_grid[win]) if v >= 0]
        own = int(self.sp_grid[cell])

        def holds(sp: int) -> bool:
            return self.sps[sp].label & label == label

        def rank(sp: int) -> tuple:
            other = self.sps[sp].label
            return (not holds(sp), other.bit_count() if holds(sp) else 0, sp != own, (other ^ label).bit_count(), sp)

        return tuple((sp, holds(sp)) for sp in sorted(near, key=rank))

    def _cell_index(self, q_hat: np.ndarray) -> list[int]:
        """The grid cell holding one configuration, as a list of ints: in Python numbers (a run-time
        query on one point, where numpy's per-call cost dominated); round() rounds half to even as
        np.round does, so the cell is the same."""
        if self._grid_lists is None:
            self._grid_lists = (self.origin.tolist(), self.cell.tolist())
        return [round((x - o) / c) for x, o, c in zip(q_hat.tolist(), *self._grid_lists)]

    def _interior_sp(self, q_hat: np.ndarray, k: list[int] | None = None) -> int | None:
        """The SP of the cell holding ``q_hat`` when that cell and its face neighbours all
        belong to it (the point is then well inside it); ``None`` near a frontier. Found once per cell.
        ``k``: that cell (:meth:`_cell_index`) when the caller has it (left as it was)."""
        if k is None:
            k = self._cell_index(q_hat)
        key = tuple(k)
        found = self._interior_of_cell.get(key, -2)
        if found == -2:
            found = self._interior_of_cell[key] = self._interior_of(list(k))
        return found

    def _interior_of(self, k: list[int]) -> int | None:
        """:meth:`_interior_sp` of the cell ``k``."""
        grid = self.sp_grid
        if any(a < 1 or a >= s - 1 for a, s in zip(k, grid.shape)):
            return None
        v = int(grid[tuple(k)])
        if v < 0:
            return None
        for i, a in enumerate(k):  # the 2n face neighbours
            for b in (a + 1, a - 1):
                k[i] = b
                if grid[tuple(k)] != v:
                    return None
            k[i] = a
        return v

    def classify(self, q_hat: np.ndarray, f_hat: np.ndarray, exact: bool = False) -> PFState | None:
        """The PF-state of an observation: measured configuration and generalized force.

        Parameters
        ----------
        q_hat : (n,) measured configuration (dof units).
        f_hat : (n,) measured generalized reaction force, scaled coordinates (N).
        exact : always compute the SP label from the sampled C-surfaces; by default a
            point well inside an SP (its grid cell and their neighbours all in it) takes
            the cell's SP, which is what the exact label gives there (the run-time path).

        Returns
        -------
        The one PF-state holding the observation, or ``None`` when it lies outside the
        uncertain contact subspace (it cannot happen).

        Raises
        ------
        ValueError
            An observation of the wrong shape ("measured force: expected shape (2,), got (3,)").
        """
        n = self.task.n
        q_hat = getvector(q_hat, n, "measured configuration")
        f_hat = getvector(f_hat, n, "measured force")
        if exact:
            found = self._sps_of(q_hat)
        else:
            k = self._cell_index(q_hat)  # the cell found once for both
            sp = self._interior_sp(q_hat, k)
            found = ((sp, True),) if sp is not None else self._sps_of(q_hat, None, k)
        if not found:
            return None
        mag = norm(f_hat)
        if mag <= self.task.uncertainty.force_magnitude:
            return self.states[self.null_of[found[0][0]]]
        j = self.dirs.nearest_one([x / mag for x in f_hat.tolist()])  # f_hat / mag, divided as numpy divides
        # a goal state only from an SP holding every hypothesis of the configuration's label: a sliver's
        # neighbour that drops one (the rim of slot-025, next to the bottom) can claim a goal the label denies
        for sp, holds in found:
            k = int(self.force_table[sp, j])
            if k < 0 or holds or not self.states[k].goal:
                return self.states[k] if k >= 0 else None
        return None


def cell_centres(origin: np.ndarray, cell: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(k, n) centres of the grid cells where ``mask`` holds."""
    return origin + np.argwhere(mask) * cell
