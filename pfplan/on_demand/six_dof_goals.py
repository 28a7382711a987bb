"""Goal states of a six-dof partition with a ``goal.region`` (DESIGN.md §3, §8; :mod:`pfplan.on_demand.six_dof`).

DESIGN.md §8: a PF-state is a goal state when every configuration its hypotheses allow satisfies the
goal (the parts touched, and the true configuration inside the region). :func:`pfplan.goals.goal_rule`
decides the region for the dense method from the samples of ``C_h`` within ``U + cell/2`` of the SP's
cell centres, with a slack of one sampling step. The merged six-dof hypotheses carry no samples; what
they carry is exact on the rotation slices (:mod:`pfplan.on_demand.rotation_slices`): at each slice a
feature-pair hypothesis is a set of convex pieces (polygons, segments, points) in translation. So here

    a merged hypothesis ``h`` satisfies the region in SP ``S`` when, for every cell ``c`` of ``S``, every
    feature-pair hypothesis merged into ``h`` that the cell's own feature-pair label holds, and every
    lattice slice inside the cell's box ``c +- U``, each corner of each of its pieces clipped to the box's
    translations lies in the region: translations by the corner, rotations by the slice's rotation.

No slack is added (the pieces lie on the C-surfaces exactly, where the dense samples lie within a step of
them); what lies between slices is not checked (the slices' one approximation). The region is convex (a
box), so the corners of a convex piece in it put the whole piece in it. A hypothesis with no piece
found in the boxes is not shown to be in the region, so it is not (a goal must be shown). ``free`` allows
any configuration of the boxes: the boxes of all the SP's cells must lie in the region, as in the dense
rule. Only force states are goals (:func:`pfplan.partition_build.partition_from_labels` asks this rule for them).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from pfplan.on_demand.pieces import clip_to_box
from pfplan.spec import Task


def region_allows(cs, h: int, centres: np.ndarray, region: np.ndarray) -> bool:
    """Whether every configuration of merged hypothesis ``h`` (of ``cs``, a
    :class:`~pfplan.on_demand.six_dof_space.SixDofContactSpace`) in the boxes of the cells centred at
    ``centres`` (k, 6) lies in ``region`` (6, 2) (module docstring); False when none is found."""
    slices = cs.slices
    members = cs.rows_of_pair[h]
    U = cs.U
    t, r = slices.t, slices.r
    found = False
    for c in np.atleast_2d(centres):
        k = tuple(np.round((c - cs.origin) / cs.cell).astype(int))
        here = [p for p in cs.pair_labels[int(cs.pair_grid[k])] if int(p) in members] if cs.pair_grid[k] > 0 else []
        if not here:
            continue
        lo, hi = c[t] - U[t], c[t] + U[t]
        ks, _ = slices.slices_of(c[None])
        for key in ks:
            sl = slices.slice(tuple(key))
            rot_ok = bool(np.all(sl.rotation >= region[r, 0]) and np.all(sl.rotation <= region[r, 1]))
            for j in np.flatnonzero(np.isin(sl.hyp, here)):
                corners = clip_to_box(sl.pieces[j], lo, hi)
                if not len(corners):
                    continue
                found = True
                if not rot_ok or np.any(corners < region[t, 0]) or np.any(corners > region[t, 1]):
                    return False
    return found


def six_dof_goal_rule(task: Task, cs, sp_grid: np.ndarray, origin: np.ndarray,
                      cell: np.ndarray) -> Callable[[int, tuple[int, ...]], bool]:
    """A function ``(sp index, hypotheses) -> bool``: whether a force state of a six-dof partition is a goal
    state (module docstring); the arguments as :func:`pfplan.goals.goal_rule`'s."""
    parts = set(task.goal.contacts)
    region = None if task.goal.region is None else np.asarray(task.goal.region, dtype=float)
    allowed: dict[tuple[int, int], bool] = {}

    def inside(h: int, sp: int) -> bool:
        if (h, sp) not in allowed:
            centres = origin + np.argwhere(sp_grid == sp) * cell
            if cs.hypotheses[h].is_free:
                lo, hi = centres.min(axis=0) - cs.U, centres.max(axis=0) + cs.U
                allowed[(h, sp)] = bool(np.all(lo >= region[:, 0]) and np.all(hi <= region[:, 1]))
            else:
                allowed[(h, sp)] = region_allows(cs, h, centres, region)
        return allowed[(h, sp)]

    def is_goal(sp: int, hyps: tuple[int, ...]) -> bool:
        if parts and not all(parts <= cs.hypotheses[h].parts for h in hyps):
            return False
        return region is None or all(inside(h, sp) for h in hyps)

    return is_goal
