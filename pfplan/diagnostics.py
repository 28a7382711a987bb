"""Warnings for analyses that plan badly without saying so, and the reason behind a missing goal.

Two silent cases are named here (issue 12):

* a goal C-surface or formation lying within U of a face of the workspace: measured
  poses near the goal then fall outside the workspace, the planner must exclude the
  directions that might leave it, and plans loop or point away from the goal;
* a contact too small for the sampling grid: the contact space keeps only C-surfaces of
  at least 3 boundary samples, so at a coarse resolution a narrow slot's bottom vanishes
  and the planner reports that no PF-state is a goal. :func:`lost_at` finds what a finer
  resolution samples that this one lost, and the resolution that resolves it.

Pure: functions take an analysis and return sentences.
"""

from __future__ import annotations

import numpy as np

from pfplan.dofs import ROTATIONAL
from pfplan.errors import NoPlanError, PfplanError

#: a C-surface with fewer samples than this is reported as barely resolved
FEW_SAMPLES = 3
#: a normal counts as along a dof axis above this cosine
AXIS_COS = 0.99


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:+.2f}" for x in v) + ")"


def _amount(dof: str, x: float) -> str:
    """A distance along ``dof`` in its user unit: mm for a translation, degrees for a turn."""
    return f"{np.degrees(x):.2f}°" if dof in ROTATIONAL else f"{x * 1e3:.2f} mm"


def _resolution(an) -> float:
    return float(np.round(an.partition.cell[0] / an.cs.U[0], 6))


def goal_near_workspace(an) -> list[str]:
    """Goal C-surfaces and formations within U of a workspace face, one sentence each."""
    task, cs = an.task, an.cs
    goal = set(task.goal.contacts)
    ws = np.asarray(task.workspace, float)
    U = np.asarray(task.uncertainty.position, float)
    out, warned = [], set()
    for s in cs.surfaces:
        if s.part_name not in goal or not len(s.points):  # six dofs: surfaces have no samples
            continue
        for i, d in enumerate(task.dofs):
            if abs(s.normal[i]) < AXIS_COS:
                continue
            level = float(np.mean(s.points[:, i]))
            for side, bound in (("low", ws[i, 0]), ("high", ws[i, 1])):
                gap = abs(level - bound)
                if gap < U[i]:
                    warned.add((i, side))
                    wider = level - 1.5 * U[i] if side == "low" else level + 1.5 * U[i]
                    out.append(f"goal surface {s.letter} ({s.part_name}) lies {_amount(d, gap)} from the workspace "
                               f"face {d} = {bound:g}, closer than U = {_amount(d, U[i])}: measured poses at the goal "
                               f"fall outside the workspace and the plan may loop; move workspace.{d} {side} "
                               f"to {wider:.4g} or beyond")
    for h in cs.hypotheses:
        if len(h.surfaces) < 2 or not (h.parts & goal) or not len(h.points):
            continue
        if task.n == 6:  # a merged six-dof hypothesis carries one witness configuration, not its extent
            continue
        for i, d in enumerate(task.dofs):
            if np.ptp(h.points[:, i]) > U[i]:
                continue  # the formation runs along this dof (an edge in 3 dof)
            level = float(np.mean(h.points[:, i]))
            for side, bound in (("low", ws[i, 0]), ("high", ws[i, 1])):
                gap = abs(level - bound)
                if gap < U[i] and (i, side) not in warned:
                    warned.add((i, side))
                    wider = level - 1.5 * U[i] if side == "low" else level + 1.5 * U[i]
                    out.append(f"goal formation {h.name} lies {_amount(d, gap)} from the workspace face "
                               f"{d} = {bound:g}, closer than U = {_amount(d, U[i])}: the plan may loop; move "
                               f"workspace.{d} {side} to {wider:.4g} or beyond")
    return out


def untouched_parts(an) -> list[str]:
    """Environment parts without any C-surface at this resolution, one sentence each."""
    have = {s.part_name for s in an.cs.surfaces}
    res = _resolution(an)
    return [f"environment part {p.name!r} has no C-surface at resolution {res:g}: the part is never touched in "
            "the workspace, or its contact is too small for the sampling grid (a finer --resolution or "
            "planning.resolution samples it)"
            for p in an.task.environment if p.name not in have]


def warnings_for(an) -> list[str]:
    """Everything worth a warning about an analysis (empty for the shipped tasks)."""
    return goal_near_workspace(an) + untouched_parts(an)


def _surface_keys(cs) -> dict:
    return {(s.part_name, tuple(np.round(s.normal, 2))): s for s in cs.surfaces}


def _formation_keys(cs) -> dict:
    keys = {}
    for h in cs.hypotheses:
        if len(h.surfaces) > 1:
            members = tuple(sorted((cs.surfaces[k].part_name, tuple(np.round(cs.surfaces[k].normal, 2)))
                                   for k in h.surfaces))
            keys[members] = h
    return keys


def lost_at(an, finer: float) -> list[str]:
    """What a contact space at resolution ``finer`` samples that ``an``'s resolution loses.

    One sentence per C-surface or formation present at ``finer`` only (matched by part
    and normal), with its number of samples there.
    """
    from pfplan.contact_sampling import build_contact_space

    fine = build_contact_space(an.task, finer)
    here_s, here_f = _surface_keys(an.cs), _formation_keys(an.cs)
    out = []
    lost_surfaces = set()
    for key, s in _surface_keys(fine).items():
        if key not in here_s:
            lost_surfaces.add(key)
            out.append(f"the C-surface of {s.part_name!r} with normal {_fmt(s.normal)} ({len(s.points)} samples at "
                       f"resolution {finer:g})")
    for key, h in _formation_keys(fine).items():
        if key not in here_f and not (set(key) & lost_surfaces):
            parts = "/".join(sorted(h.parts))
            out.append(f"the formation of {parts} where normals {' and '.join(_fmt(n) for n in h.normals)} meet")
    return out


def explain_no_plan(an, exc: PfplanError) -> str | None:
    """Why a plan failed, when the resolution is to blame: the lost surfaces and a resolution that resolves them.

    Tries the task's own resolution (when finer than the one used) and half the one used;
    ``None`` when neither samples anything this one lost, and for six dofs: their grid is fixed
    (``pfplan plan`` refuses ``--resolution`` there) and a sampled six-dof contact space at a finer
    cell would not fit in memory (square-peg-005 of the six-dof family, seed 1: killed at 23 GB).
    """
    if not isinstance(exc, NoPlanError) or an.task.n == 6:
        return None
    from pfplan.pipeline import MAX_CELLS

    res = _resolution(an)
    ws = np.asarray(an.task.workspace, float)
    U = np.asarray(an.task.uncertainty.position, float)
    tries = sorted({r for r in (an.task.planning.resolution, round(res / 2, 6)) if r < res - 1e-9}, reverse=True)
    for finer in tries:
        cells = int(np.prod(np.ceil((ws[:, 1] - ws[:, 0]) / (finer * U))))
        if cells > MAX_CELLS:
            continue
        try:
            lost = lost_at(an, finer)
        except PfplanError:
            continue
        if lost:
            return (f"at resolution {res:g} the sampling grid (step {an.cs.step[0] * 1e3:.3g} mm) loses "
                    + "; ".join(lost) + f": plan with --resolution {finer:g} (or set planning.resolution)")
    return None
