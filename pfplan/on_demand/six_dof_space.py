"""The contact space and partition of merged six-dof labels (DESIGN.md §3, §11; :mod:`pfplan.on_demand.six_dof`).

:class:`SixDofContactSpace` is a :class:`~pfplan.contact_space.ContactSpace` whose hypotheses are the merged
ones of :mod:`pfplan.on_demand.merged_labels` (each the formation of all the vertex contacts it merges, one
*surface* per contact), whose labels come from the rotation slices, and whose cones over an SP are spanned
by the normals of the contacts that SP's own feature-pair labels hold. :class:`SixDofPartition` tells force
states apart by the measured force's label; :func:`named_by_parts` names SPs and states by the
environment parts touched, as the paper names the corner's.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from itertools import product

import numpy as np

from pfplan.arrays import getvector, norm
from pfplan.cones import cone_shape, near_cone_one
from pfplan.contact_space import FREE, ContactSpace, Hypothesis, Surface
from pfplan.fcl_scene import Scene
from pfplan.features import BasicContact
from pfplan.geometry import dof_scales
from pfplan.kinematics import chain_at
from pfplan.naming import unique_names
from pfplan.on_demand.cone_rays import extreme_rays
from pfplan.on_demand.merged_labels import MergedLabels, merged_contacts, surface_name, vertex_contacts
from pfplan.on_demand.rotation_explore import LabelGrid
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.pfstates import Partition, PFState
from pfplan.spec import Task

#: answers :meth:`SixDofContactSpace.normals_near` keeps (about 2 kB each)
NORMALS_KEPT = 20_000
#: configurations :meth:`SixDofContactSpace.label_margin` keeps with their labels (more than one call of
#: :func:`pfplan.identification.classify_reading` asks)
LABELS_KEPT = 256
#: box corners :meth:`SixDofContactSpace.normals_over` keeps its contacts' normals at (emptied when full)
CORNERS_KEPT = 4096


@dataclass(frozen=True)
class SixDofContactSpace(ContactSpace):
    """A :class:`ContactSpace` over merged six-dof labels (module docstring)."""

    slices: RotationSlices | None = field(default=None, repr=False, compare=False)
    merged: MergedLabels | None = field(default=None, repr=False, compare=False)
    #: merged hypothesis index -> its hypothesis index here (free is 0)
    index_of: dict = field(default_factory=dict, repr=False, compare=False)
    #: per hypothesis here: feature-pair hypothesis index -> positions (in its ``contacts``) of its vertex contacts
    rows_of_pair: tuple = field(default=(), repr=False, compare=False)
    pair_grid: np.ndarray | None = field(default=None, repr=False, compare=False)  #: feature-pair label ids per cell
    pair_labels: list = field(default_factory=list, repr=False, compare=False)
    origin: np.ndarray | None = field(default=None, repr=False, compare=False)
    cell: np.ndarray | None = field(default=None, repr=False, compare=False)

    def labels(self, q_hat: np.ndarray, free_mask: np.ndarray | None = None, run_time: bool = False) -> np.ndarray:
        """SP label bit masks (bit 0 free, bit ``j`` hypothesis ``j``) of measured configurations (k, 6), from
        the slices (feature-pair hypotheses first met here, not merged into a hypothesis of the
        partition, are left out). ``run_time`` (:meth:`label_margin`, :meth:`keep_labels`): the slices' run-time
        memo answers, and FCL is asked only for rows with no contact bit (the free bit is set for the others either
        way); off, every row is asked, as the analysis counts its queries."""
        q_hat = np.atleast_2d(np.asarray(q_hat, dtype=float))
        hit = self.slices.labels(q_hat, run_time=run_time)
        out = np.zeros(len(q_hat), dtype=np.int64)
        met = np.flatnonzero(hit.any(axis=0))
        if len(met):
            bits = np.array([self._bit_of(int(h)) for h in met], dtype=np.int64)
            out = np.bitwise_or.reduce(np.where(hit[:, met], bits, np.int64(0)), axis=1)
        if free_mask is None:
            ask = np.flatnonzero(out == 0) if run_time else np.arange(len(q_hat))
            free_mask = np.ones(len(q_hat), dtype=bool)
            free_mask[ask] = ~self.oracle.colliding_many(q_hat[ask]) if len(ask) else True
        return out | ((out != 0) | free_mask).astype(np.int64)

    @cached_property
    def _merged_index(self) -> dict:
        """Merged hypothesis name -> its index in ``merged.hypotheses`` (built once: :meth:`labels` asks it
        at every call)."""
        return {name: j for j, name in enumerate(self.merged.hypotheses)}

    def _bit_of(self, h: int) -> int:
        """The bit of the hypothesis here that slice hypothesis ``h`` is merged into (0: none, a feature-pair
        hypothesis first met at run time and merged into no hypothesis of the partition); found once per
        ``h`` (its contact keys do not change)."""
        memo = self._bits
        if h not in memo:
            name = merged_contacts(self.slices.keys[h], self.merged.level, self.slices.moving, self.slices.env)
            j = self._merged_index.get(name)
            memo[h] = 0 if j is None else 1 << self.index_of[j]
        return memo[h]

    @cached_property
    def _bits(self) -> dict:
        """:meth:`_bit_of`'s answers so far."""
        return {}

    def label_margin(self, q_hat: np.ndarray) -> tuple[int, float]:
        """:meth:`labels` of one configuration; no margin is certified (0). The last :data:`LABELS_KEPT`
        configurations asked (or given to :meth:`keep_labels`) are kept with their labels (the executor's
        identification asks the same pose again when a force state falls back to the nearest direction's)."""
        q_hat = np.asarray(q_hat, dtype=float)
        key = q_hat.tobytes()
        memo = self._labels_kept
        label = memo.get(key)
        if label is None:
            label = int(self.labels(q_hat[None], run_time=True)[0])
            if len(memo) >= LABELS_KEPT:
                del memo[next(iter(memo))]  # the oldest
            memo[key] = label
        return label, 0.0

    def keep_labels(self, Q: np.ndarray) -> None:
        """The labels of configurations ``Q`` (k, 6) not kept yet, computed in one :meth:`labels` call (a row's
        label does not depend on the others asked with it) and kept for :meth:`label_margin`."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        memo = self._labels_kept
        keys = [q.tobytes() for q in Q]
        new = [i for i, key in enumerate(keys) if key not in memo]
        if not new:
            return
        for i, label in zip(new, self.labels(Q[new], run_time=True).tolist()):
            if len(memo) >= LABELS_KEPT:
                del memo[next(iter(memo))]
            memo[keys[i]] = int(label)

    @cached_property
    def _labels_kept(self) -> dict:
        """:meth:`label_margin`'s last answers, by the configuration's bytes, oldest first."""
        return {}

    def normals_near(self, h: int, q_hat: np.ndarray) -> np.ndarray:
        """(m, 6) the normals of all of ``h``'s contacts at ``q_hat`` (one row per surface of ``h``), read-only.

        Kept by ``(h, q_hat)``: the operators, the planner and the executor's re-plans ask them again at
        each SP's configuration (:meth:`~pfplan.pfstates.Partition.sp_configuration`); the memo is emptied
        when it holds :data:`NORMALS_KEPT` answers (the executor also asks at every measured pose)."""
        hyp = self.hypotheses[h]
        if hyp.is_free:
            return hyp.normals
        q_hat = np.asarray(q_hat, dtype=float)
        key = (h, q_hat.shape, q_hat.tobytes())
        memo = self._normals_near
        found = memo.get(key)
        if found is None:
            found = hyp.normals_at(q_hat)
            found.setflags(write=False)  # shared by every caller that asks the same
            if len(memo) >= NORMALS_KEPT:
                memo.clear()
            memo[key] = found
        return found

    def rows_held(self, h: int, q_hats: np.ndarray) -> list[int]:
        """The positions (in ``h``'s contacts, sorted) of the vertex contacts that the feature-pair labels of
        the cells centred at ``q_hats`` (k, 6) hold for ``h``: the contacts ``h`` may make there. A merged
        hypothesis holds the contacts of every formation merged into it, of the peg twisted one way and the
        other among them; a cell's boxes meet only some. All of them when the cells hold none (a
        hypothesis met at run time)."""
        k = np.round((np.atleast_2d(q_hats) - self.origin) / self.cell).astype(int)
        ids = np.unique(self.pair_grid[tuple(k.T)])
        rows: set = set()
        for i in ids[ids > 0]:
            for p in self.pair_labels[i]:
                rows |= set(self.rows_of_pair[h].get(int(p), ()))
        return sorted(rows) if rows else list(range(len(self.hypotheses[h].contacts)))

    def normals_over(self, h: int, q_hats: np.ndarray, cell: np.ndarray, lattice=None) -> np.ndarray:
        """(m, 6) generators of ``h``'s cone over the cells centred at ``q_hats`` (module docstring, 3)."""
        hyp = self.hypotheses[h]
        if hyp.is_free:
            return hyp.normals
        q_hats = np.atleast_2d(np.asarray(q_hats, dtype=float))
        rows = self.rows_held(h, q_hats)
        lo = q_hats.min(axis=0) - 0.5 * cell - self.U
        hi = q_hats.max(axis=0) + 0.5 * cell + self.U
        corners = np.array([np.where(c, hi, lo) for c in product((False, True), repeat=len(lo))])
        G = np.vstack([self._normals_at_corner(h, rows, q) for q in corners])
        G = np.round(G, 3)
        G /= np.linalg.norm(G, axis=1, keepdims=True)
        return extreme_rays(np.unique(G, axis=0))

    def _normals_at_corner(self, h: int, rows: list[int], q: np.ndarray) -> np.ndarray:
        """``normals_at([h's contacts at rows], q)``, each contact's row kept by its surface and ``q``, with the
        chain at ``q``: the hypotheses of one SP share their surfaces' contacts and the SP's box corners
        (:meth:`normals_over`). A row depends only on its contact and ``q`` (``normals_at`` stacks
        ``normal_at(q, chain_at(dofs, q))`` contact by contact), so the stack is the same bits."""
        hyp = self.hypotheses[h]
        memo = self._corner_normals
        key = q.tobytes()
        if key not in memo:
            if len(memo) >= CORNERS_KEPT:
                memo.clear()
            memo[key] = (chain_at(self.dofs, q), {})
        chain, found = memo[key]  # found: surface index -> its contact's normal at q
        for r in rows:
            if hyp.surfaces[r] not in found:
                found[hyp.surfaces[r]] = hyp.contacts[r].normal_at(q, chain)
        return np.stack([found[hyp.surfaces[r]] for r in rows])

    @cached_property
    def _corner_normals(self) -> dict:
        """:meth:`_normals_at_corner`'s rows so far, by the corner's bytes."""
        return {}


@dataclass
class SixDofPartition(Partition):
    """A :class:`~pfplan.pfstates.Partition` whose force states are told apart by the force label itself.

    The dense method takes the force state of the candidate direction nearest a measured force; with a
    few hundred directions on the 5-sphere the nearest may lie tens of degrees off and in another
    region. Here the force label of the measured direction is computed from the SP's cones (the
    generators its force regions were made of, :meth:`SixDofContactSpace.normals_over`), and the state
    is the SP's force state of that label (of several, the one holding the nearest candidate among
    theirs); a label no force state has falls back to the nearest candidate.
    """

    _cones: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _held: dict = field(default_factory=dict, init=False, repr=False, compare=False)  #: (sp, h) -> contacts_held

    def cones(self, sp: int) -> dict:
        """Hypothesis -> (k, 6) generators of its cone in SP ``sp`` (contact hypotheses of its label): those the
        partition made its force regions of (:attr:`generators`), else computed the same way."""
        if sp not in self._cones:
            kept = self.generators.get(sp)
            if kept is None:
                q = self.sp_cells(sp)
                kept = {h: self.cs.normals_over(h, q, self.cell) for h in self.sps[sp].hypotheses if h != 0}
            self._cones[sp] = kept
        return self._cones[sp]

    def contacts_held(self, sp: int, h: int) -> list[int] | None:
        """The contacts of ``h`` that the feature-pair labels of SP ``sp``'s cells hold
        (:meth:`SixDofContactSpace.rows_held`): the operators' dampers take only those, as the cones do. A
        merged hypothesis of two opposite walls holds the contacts of the peg twisted either way, and
        their friction cones together hold every push; in one SP the peg is twisted one way."""
        if (sp, h) not in self._held:  # asked for every damper, state and neighbour of the SP
            rows = self.cs.rows_held(h, self.sp_cells(sp))
            self._held[(sp, h)] = None if len(rows) == len(self.cs.hypotheses[h].contacts) else rows
        return self._held[(sp, h)]

    def classify(self, q_hat: np.ndarray, f_hat: np.ndarray, exact: bool = False) -> PFState | None:
        q_hat = getvector(q_hat, self.task.n, "measured configuration")
        f_hat = getvector(f_hat, self.task.n, "measured force")
        mag = norm(f_hat)  # np.linalg.norm's bits
        if mag <= self.task.uncertainty.force_magnitude:
            return super().classify(q_hat, f_hat, exact)
        k = None if exact else self._cell_index(q_hat)  # the cell found once for both
        sp = None if exact else self._interior_sp(q_hat, k)
        if sp is None:
            found = self._sps_of(q_hat, None, k)  # sp_of
            sp = found[0][0] if found else None
        if sp is None:
            return None
        # the rest depends on the SP and the reading only (so does the fallback): kept per SP for the last reading
        memo = self.__dict__.get("_by_reading")
        key = (f_hat.tobytes(), exact)
        if memo is None or memo[0] != key:
            memo = self.__dict__["_by_reading"] = (key, {})
        if sp not in memo[1]:
            memo[1][sp] = self._pressed_state(sp, q_hat, f_hat, mag, exact)
        return memo[1][sp]

    def _pressed_state(self, sp: int, q_hat: np.ndarray, f_hat: np.ndarray, mag: float, exact: bool) -> PFState | None:
        """:meth:`classify` of a pressed reading ``f_hat`` (``|f_hat| = mag``) at ``q_hat``, in SP ``sp``."""
        d = f_hat / mag
        mu_angle = float(np.arctan(self.task.friction))
        shapes = self.__dict__.setdefault("_shapes_of_sp", {})  # per SP, each cone's cone_shape: found once
        shape = shapes.get(sp) or shapes.setdefault(sp, {h: cone_shape(g) for h, g in self.cones(sp).items()})
        label = frozenset(h for h, g in self.cones(sp).items()
                          if near_cone_one(d, g, mu_angle, self.task.uncertainty.force_angle, shape[h]))
        same = [st for st, hyps in self._force_states(sp) if hyps == label]
        if not same:
            return super().classify(q_hat, f_hat, exact)
        if len(same) == 1:
            return same[0]
        return max(same, key=lambda st: float(np.max(self.dirs.vectors[st.directions] @ d)))

    def _force_states(self, sp: int) -> list:
        """The force states of SP ``sp`` with their hypotheses as a frozenset, in state order; found once."""
        index = self.__dict__.get("_force_of_sp")
        if index is None:
            index = self.__dict__["_force_of_sp"] = {}
            for st in self.states:
                if not st.null_force:
                    index.setdefault(st.sp, []).append((st, frozenset(st.hypotheses)))
        return index.get(sp, [])


def contact_space(task: Task, scene: Scene, slices: RotationSlices, pairs: LabelGrid, merged: MergedLabels,
                  origin: np.ndarray, cell: np.ndarray) -> SixDofContactSpace:
    """The :class:`SixDofContactSpace` of merged labels (the hypotheses met in a label, in order)."""
    used = sorted({j for lab in merged.grid.labels[1:] for j in lab})
    scales = dof_scales(task)
    q0 = np.asarray(task.start.configuration, dtype=float)
    q_mid = np.r_[q0[:3], np.zeros(3)]
    contacts: dict = {}  # vertex contact key -> surface index
    built: list = []
    hyps = [Hypothesis(name=FREE, surfaces=(), points=np.zeros((0, 6)), normals=np.zeros((0, 6)))]
    index_of, rows_of_pair = {}, [{}]
    for j in used:
        members = np.flatnonzero(merged.of_pair == j)
        keys, per_pair = [], {}
        for p in members:
            vk = sorted(vertex_contacts_of(slices, int(p)), key=repr)
            per_pair[int(p)] = vk
            keys += [k for k in vk if k not in keys]
        for key in keys:
            if key not in contacts:
                part, f_mov, f_env = key
                c = BasicContact.from_features(task.dofs, scales, slices.moving, slices.env[part], (f_mov, f_env), q_mid)
                contacts[key] = len(built)
                built.append((key, c))
        surf = tuple(contacts[k] for k in keys)
        position = {k: i for i, k in enumerate(keys)}
        rows_of_pair.append({p: tuple(position[k] for k in vk) for p, vk in per_pair.items()})
        cs_contacts = tuple(built[s][1] for s in surf)
        index_of[j] = len(hyps)
        parts = frozenset(task.environment[k[0]].name for k in keys)
        hyps.append(Hypothesis(name=part_letters(task, parts), surfaces=surf,
                               points=witness_of(slices, pairs, origin, cell, members),
                               normals=np.stack([c.normal_at(q_mid) for c in cs_contacts]), convex=False,
                               parts=parts, contacts=cs_contacts, rotates=True))
    surfaces = []
    count: dict = {}
    for key, c in built:
        part = key[0]
        count[part] = count.get(part, 0) + 1
        n_W, _, _ = c._frame(q_mid)
        surfaces.append(Surface(letter=f"{surface_name(part)}{count[part]}", part=part, part_name=task.environment[part].name,
                                normal=c.normal_at(q_mid), points=np.zeros((0, 6)), contact_W=n_W, contact=c))
    U = np.asarray(task.uncertainty.position, dtype=float)
    ws = np.asarray(task.workspace, dtype=float)
    return SixDofContactSpace(dofs=task.dofs, scales=scales, U=U, domain=np.c_[ws[:, 0] - 1.5 * U, ws[:, 1] + 1.5 * U],
                              surfaces=tuple(surfaces), hypotheses=tuple(hyps), step=0.5 * U, trees=(None,) * len(hyps),
                              oracle=scene, fcl_queries=scene.queries, slices=slices, merged=merged, index_of=index_of,
                              rows_of_pair=tuple(rows_of_pair), pair_grid=pairs.ids, pair_labels=pairs.labels,
                              origin=origin, cell=cell)


def witness_of(slices: RotationSlices, pairs: LabelGrid, origin: np.ndarray, cell: np.ndarray,
               members: np.ndarray) -> np.ndarray:
    """(1, 6) a configuration of one of the feature-pair hypotheses ``members`` (indices), found in the
    first explored cell whose label holds one (:meth:`RotationSlices.witness`); (0, 6) if none is found."""
    members = set(int(m) for m in members)
    for k, lab in enumerate(pairs.labels):
        if k == 0 or not members & lab:
            continue
        where = np.argwhere(pairs.ids == k)
        if not len(where):
            continue
        q_hat = origin + where[0] * cell
        for h in sorted(members & lab):
            w = slices.witness(q_hat, h)
            if w is not None:
                return w[None]
    return np.zeros((0, 6))


def vertex_contacts_of(slices: RotationSlices, pair: int) -> frozenset:
    """The vertex contacts of feature-pair hypothesis ``pair`` (the union over its contact keys)."""
    return frozenset().union(*(vertex_contacts(k, slices.moving, slices.env) for k in slices.keys[pair]))


def label_grid(merged: MergedLabels, cs: SixDofContactSpace) -> np.ndarray:
    """The bit-mask label of every cell (0: not labelled or empty), for :func:`partition_from_labels`."""
    lut = np.zeros(len(merged.grid.labels), dtype=np.int64)
    for k, lab in enumerate(merged.grid.labels):
        if k == 0:
            continue
        mask = np.int64(1)  # free: every box of a contact label touches free space; a free cell is free
        for j in lab:
            mask |= np.int64(1) << cs.index_of[j]
        lut[k] = mask
    ids = merged.grid.ids
    return np.where(ids > 0, lut[np.maximum(ids, 0)], 0)


def part_letters(task: Task, parts) -> str:
    """The sorted letters (:func:`surface_name` of the part's index in the task) of environment parts, by name."""
    index = {p.name: i for i, p in enumerate(task.environment)}
    return "".join(surface_name(i) for i in sorted(index[p] for p in parts))


def named_by_parts(part: Partition) -> Partition:
    """The partition with its SPs and states named as the paper names them, by the environment parts touched:
    an SP by the letters of the parts of its label's hypotheses (``a`` the task's first environment part),
    a force state by the upper-case letters of the one-part hypotheses of its force label (when it has
    none, of its hypotheses touching fewest parts), a null state by ``O``; repeats get ``_2``, ``_3``."""
    task, cs = part.task, part.cs
    parts_of = [h.parts for h in cs.hypotheses]
    sp_names = [part_letters(task, set().union(*(parts_of[h] for h in sp.hypotheses))) for sp in part.sps]
    names = []
    for st in part.states:
        base = sp_names[st.sp] or "O"
        if st.null_force:
            names.append(base + "O")
            continue
        hyps = [h for h in st.hypotheses if parts_of[h]]
        singles = [h for h in hyps if len(parts_of[h]) == 1]
        if not singles:
            least = min(len(parts_of[h]) for h in hyps)
            singles = [h for h in hyps if len(parts_of[h]) == least]
        names.append(base + part_letters(task, set().union(*(parts_of[h] for h in singles))).upper())
    names = unique_names(names)
    sps = [replace(sp, name=name) for sp, name in zip(part.sps, sp_names)]
    states = [replace(st, name=name) for st, name in zip(part.states, names)]
    return replace(part, sps=sps, states=states)
