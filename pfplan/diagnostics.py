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
    """Goal C-surfaces and formations within U plus one grid cell of a workspace face, one sentence each.

    The grid cell counts: the cells of an SP at the goal reach a cell beyond ``U`` from it, and the
    planner excludes the directions that may leave the workspace from them (a 23 x 17 x 31 mm box
    into a corner, U = 3.5 mm along y at resolution 0.5, the workspace 4 mm past the corner: the
    plan stepped away from the corner and every damping trial looped; 7 mm past it, 5 of 5 reached it).
    """
    task, cs = an.task, an.cs
    goal = set(task.goal.contacts)
    ws = np.asarray(task.workspace, float)
    U = np.asarray(task.uncertainty.position, float)
    cell = np.asarray(getattr(an.partition, "cell", np.zeros(task.n)), float)
    margin, wide = U + cell, 1.5 * U + cell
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
                if gap < margin[i]:
                    warned.add((i, side))
                    wider = level - wide[i] if side == "low" else level + wide[i]
                    out.append(f"goal surface {s.letter} ({s.part_name}) lies {_amount(d, gap)} from the workspace "
                               f"face {d} = {bound:g}, closer than U = {_amount(d, U[i])} plus a grid cell: measured "
                               f"poses at the goal fall outside the workspace and the plan may loop; move "
                               f"workspace.{d} {side} to {wider:.4g} or beyond")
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
                if gap < margin[i] and (i, side) not in warned:
                    warned.add((i, side))
                    wider = level - wide[i] if side == "low" else level + wide[i]
                    out.append(f"goal formation {h.name} lies {_amount(d, gap)} from the workspace face "
                               f"{d} = {bound:g}, closer than U = {_amount(d, U[i])} plus a grid cell: the plan may "
                               f"loop; move workspace.{d} {side} to {wider:.4g} or beyond")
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

    return _lost(an.cs, build_contact_space(an.task, finer), finer)


def _lost(cs, fine, finer: float) -> list[str]:
    """:func:`lost_at` between two contact spaces, ``fine`` at resolution ``finer``."""
    here_s, here_f = _surface_keys(cs), _formation_keys(cs)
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


#: how the planner's error begins when no PF-state is a goal, and the question it ends on (pfplan/planner.py)
NO_GOAL = "no PF-state is a goal"
GOAL_QUESTION = " (is the goal reachable inside the workspace?)"


def goal_hypotheses(task, cs) -> list:
    """The contact hypotheses of ``cs`` that may be at the goal: they touch every goal part and,
    with a goal region, some sample of theirs lies in it (within one sampling step)."""
    parts = set(task.goal.contacts)
    region = None if task.goal.region is None else np.asarray(task.goal.region, float)
    out = []
    for h in cs.hypotheses:
        if h.is_free or not len(h.points) or not parts <= h.parts:
            continue
        if region is not None and not np.any(np.all((h.points >= region[:, 0] - cs.step)
                                                    & (h.points <= region[:, 1] + cs.step), axis=1)):
            continue
        out.append(h)
    return out


def unreachable_goal(task, cs) -> str:
    """Why no contact of ``cs`` is at the goal (call when :func:`goal_hypotheses` is empty): one sentence."""
    from pfplan.goals import describe

    parts = list(task.goal.contacts)
    letters = {p: [s.letter for s in cs.surfaces if s.part_name == p] for p in parts}
    never = [p for p in parts if not letters[p]]
    if never:
        return (f"the goal cannot be reached: {', '.join(repr(p) for p in never)} "
                f"{'is' if len(never) == 1 else 'are'} never touched inside the workspace (no C-surface)")
    if len(parts) > 1 and not any(set(parts) <= h.parts for h in cs.hypotheses):
        return ("the goal cannot be reached: no contact formation inside the workspace touches "
                + " and ".join(repr(p) for p in parts) + " together ("
                + "; ".join(f"{p}: surface{'s' if len(letters[p]) > 1 else ''} {' '.join(letters[p])}"
                            for p in parts) + ")")
    return (f"the goal cannot be reached: no contact configuration inside the workspace satisfies it "
            f"({describe(task)})")


def sensing_too_coarse(task) -> str:
    """A sentence when the position uncertainty spans half the workspace or more along some dof, else ``""``."""
    ws = np.asarray(task.workspace, float)
    U = np.asarray(task.uncertainty.position, float)
    wide = [i for i in range(task.n) if 2.0 * U[i] >= ws[i, 1] - ws[i, 0]]
    if not wide:
        return ""
    said = ", ".join(f"{task.dofs[i]} (+-{_amount(task.dofs[i], U[i])} in a workspace "
                     f"{_amount(task.dofs[i], ws[i, 1] - ws[i, 0])} wide)" for i in wide)
    return (f"the position uncertainty spans half the workspace or more along {said}: a measured pose cannot "
            "tell the goal from the rest of the workspace; narrow uncertainty.position")


def _finer(an):
    """``(resolution, lost sentences, finer contact space)`` of the first finer resolution that samples
    what this one loses, or ``None``."""
    from pfplan.contact_sampling import build_contact_space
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
            fine = build_contact_space(an.task, finer)
        except PfplanError:
            continue
        lost = _lost(an.cs, fine, finer)
        if lost:
            return finer, lost, fine
    return None


def explain_no_plan(an, exc: PfplanError) -> str | None:
    """Why a plan failed, when the analysis can tell: one clause, or ``None``.

    When no PF-state is a goal: whether the position uncertainty spans the workspace
    (:func:`sensing_too_coarse`), whether any contact can be at the goal at all
    (:func:`goal_hypotheses`, else :func:`unreachable_goal`), and whether the resolution is to
    blame. Otherwise, when the resolution is to blame: the lost surfaces and a resolution that
    resolves them (the task's own resolution when finer than the one used, then half the one used).
    ``None`` when nothing is found, and for six dofs: their grid is fixed (``pfplan plan`` refuses
    ``--resolution`` there) and a sampled six-dof contact space at a finer cell would not fit in
    memory (square-peg-005 of the six-dof family, seed 1: killed at 23 GB).
    """
    if not isinstance(exc, NoPlanError) or an.task.n == 6:
        return None
    finer = _finer(an)
    hint = None
    if finer is not None:
        res, lost = finer[0], finer[1]
        hint = (f"at resolution {_resolution(an):g} the sampling grid (step {an.cs.step[0] * 1e3:.3g} mm) loses "
                + "; ".join(lost) + f": plan with --resolution {res:g} (or set planning.resolution)")
    if not str(exc).startswith(NO_GOAL):
        return hint
    sensing = sensing_too_coarse(an.task)
    reach = goal_hypotheses(an.task, an.cs)
    if reach:
        why = (f"the goal can be reached (by {', '.join(h.name for h in reach[:6])}"
               + (", ..." if len(reach) > 6 else "") + ") but not recognised: every PF-state that may be there "
               "may also be off the goal")
    elif finer is not None and goal_hypotheses(an.task, finer[2]):
        why = None
    else:
        why = unreachable_goal(an.task, an.cs) + f" (sampled at resolution {_resolution(an):g}" + (
            f" and {finer[0]:g})" if finer is not None else ")")
        hint = None
    if sensing:
        hint = None  # a finer grid does not make sensing finer
    parts = [x for x in (sensing, why, hint) if x]
    return "; ".join(parts) if parts else None


def no_plan_message(an, exc: PfplanError) -> str:
    """The planner's error with :func:`explain_no_plan`'s reason added (and its own question dropped
    once the reason answers it)."""
    text = str(exc)
    reason = explain_no_plan(an, exc)
    if not reason:
        return text
    if text.endswith(GOAL_QUESTION):
        text = text[: -len(GOAL_QUESTION)]
    return f"{text}; {reason}"
