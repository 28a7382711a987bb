"""Goal states (DESIGN.md §3, §8): which PF-states are goals, from sensing alone.

A task's goal names environment parts that must all be touched (``contacts``), a box of
true configurations (``region``: per dof ``[lo, hi]``, e.g. an inserted depth), or both. A
PF-state is a goal state when every configuration its hypotheses allow satisfies all of
them: each hypothesis touches the goal parts, and every true configuration that the
hypothesis allows where the state can be measured lies in the region.

The configurations a hypothesis ``h`` allows in a state of SP ``S`` are ``C_h`` within the
uncertainty box of a measurement in ``S``: the samples ``p`` of ``C_h`` with
``|p - c| <= U + cell/2`` (per dof) for some cell centre ``c`` of ``S``. ``free`` allows any
configuration of those boxes, so a state holding ``free`` is a goal only when the boxes of
all its cells lie in the region. Only force states are goals (a null reading confirms no
contact, DESIGN.md §7). Configurations are in dof units; the region is checked with a
slack of one sampling step (the samples lie within it of the C-surfaces).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from pfplan.contact_space import ContactSpace
from pfplan.spec import Task


def goal_rule(task: Task, cs: ContactSpace, sp_grid: np.ndarray, origin: np.ndarray,
              cell: np.ndarray) -> Callable[[int, tuple[int, ...]], bool]:
    """A function ``(sp index, hypotheses) -> bool``: whether a force state is a goal state.

    Parameters
    ----------
    task, cs : the task and its contact space.
    sp_grid : the partition's grid of SP indices (-1 outside the uncertain contact subspace).
    origin, cell : (n,) centre of cell 0 and the cell size (dof units).
    """
    parts = set(task.goal.contacts)
    region = None if task.goal.region is None else np.asarray(task.goal.region, dtype=float)
    U = cs.U
    reach = U + 0.5 * cell
    slack = cs.step
    trees: dict[int, tuple] = {}
    allowed: dict[tuple[int, int], bool] = {}

    def sp_cells(sp: int):
        if sp not in trees:
            centres = origin + np.argwhere(sp_grid == sp) * cell
            trees[sp] = (centres, cKDTree(centres / reach))
        return trees[sp]

    def inside(h: int, sp: int) -> bool:
        if (h, sp) in allowed:
            return allowed[(h, sp)]
        centres, tree = sp_cells(sp)
        hyp = cs.hypotheses[h]
        if hyp.is_free:
            lo, hi = centres.min(axis=0) - U, centres.max(axis=0) + U
            ok = bool(np.all(lo >= region[:, 0] - slack) and np.all(hi <= region[:, 1] + slack))
        else:
            d, _ = tree.query(hyp.points / reach, p=np.inf, distance_upper_bound=1.0 + 1e-9)
            near = hyp.points[np.isfinite(d)]
            ok = bool(np.all(near >= region[:, 0] - slack) and np.all(near <= region[:, 1] + slack))
        allowed[(h, sp)] = ok
        return ok

    def is_goal(sp: int, hyps: tuple[int, ...]) -> bool:
        if parts and not all(parts <= cs.hypotheses[h].parts for h in hyps):
            return False
        return region is None or all(inside(h, sp) for h in hyps)

    return is_goal


def region_holds(task: Task, q_true: np.ndarray, offset_W: np.ndarray | None = None) -> bool:
    """Whether a true configuration (dof units; or every row of an array of them) lies in the goal
    region (``True`` without one).

    ``offset_W`` (3,) is the environment's true world translation (a trial's offset, m): the
    region is attached to the environment, so it is checked at ``q_true`` less the offset
    along the translational dofs.
    """
    if task.goal.region is None:
        return True
    shift = np.zeros(task.n)
    if offset_W is not None:
        for i, d in enumerate(task.dofs):
            if d in ("x", "y", "z"):
                shift[i] = float(np.asarray(offset_W, dtype=float)[("x", "y", "z").index(d)])
    q = np.asarray(q_true, dtype=float) - shift
    region = np.asarray(task.goal.region, dtype=float)
    return bool(np.all(q >= region[:, 0]) and np.all(q <= region[:, 1]))


def describe(task: Task) -> str:
    """The goal in words, for summaries: ``touch floor, wall`` / ``z in [-0.012, -0.009]``."""
    words = []
    if task.goal.contacts:
        words.append(f"touch {', '.join(task.goal.contacts)}")
    if task.goal.region is not None:
        words += [f"{d} in [{lo:g}, {hi:g}]" for d, (lo, hi) in zip(task.dofs, task.goal.region)
                  if np.isfinite(lo) or np.isfinite(hi)]
    return "; ".join(words)
