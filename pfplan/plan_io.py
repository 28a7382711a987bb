"""The plan file (DESIGN.md §9): a JSON document, written deterministically.

Numbers are rounded to 9 significant digits and keys kept in a fixed order, so the same
task and seed give a byte-identical file.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from types import MappingProxyType

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.errors import PlanFileError
from pfplan.geometry import scale_length
from pfplan.operator_sets import arcs_deg
from pfplan.pipeline import Analysis
from pfplan.solution import Solution
from pfplan.plan_model import (FORMAT, ControlSpecs, MalformedPlan, Plan, PlanFormation, PlanLoop, PlanOperator,
                               PlanSolution, PlanState, PlanSurface, PlanUncertainty)
from pfplan.plan_schema import plan_from_document
from pfplan.spec import Task

def _r(x) -> object:
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_r(v) for v in x]
    if isinstance(x, (float, np.floating)):
        v = float(f"{float(x):.9g}")
        return 0.0 if v == 0 else v
    if isinstance(x, np.integer):
        return int(x)
    return x


def task_digest(task_path: str | None) -> str | None:
    """SHA-256 of the task file's bytes (ties a plan to the task it was made from)."""
    if not task_path:
        return None
    return hashlib.sha256(Path(task_path).read_bytes()).hexdigest()


def plan_of(an: Analysis, sol: Solution, seed: int = 0) -> Plan:
    """The plan of a solution, its numbers rounded as they are written."""
    part, cs, task = an.partition, an.cs, an.task
    dirs = part.dirs

    def operator(op, state=None) -> PlanOperator:
        specs = specs_for(part, state, op.central) if state is not None else None  # written unrounded
        return PlanOperator(directions=tuple(map(tuple, _r(dirs.vectors[op.mask]))), central=tuple(_r(op.central)),
                            margin_deg=_r(np.degrees(op.margin)),
                            arcs_deg=_arcs(_r(arcs_deg(dirs, op.mask))) if task.n == 2 else None,
                            specs=ControlSpecs.from_dict(specs) if specs is not None else None)

    def force_arcs(s):
        if s.null_force or task.n != 2:
            return None
        mask = np.zeros(len(dirs), bool)
        mask[s.directions] = True
        return _arcs(_r(arcs_deg(dirs, mask)))

    states = tuple(PlanState(name=s.name, sp=part.sps[s.sp].name or "O", hypotheses=tuple(part.hypothesis_names(s)),
                             null_force=s.null_force, goal=s.goal, force_arcs_deg=force_arcs(s))
                   for s in part.states)
    u = task.uncertainty
    return Plan(
        task=task.name, task_file=task.source, task_sha256=task_digest(task.source), seed=seed, dofs=tuple(task.dofs),
        scale_length=_r(scale_length(task)),
        uncertainty=PlanUncertainty(position=tuple(_r(u.position)), force_magnitude=_r(u.force_magnitude),
                                    force_angle=_r(u.force_angle)),
        resolution=_r(part.cell / cs.U)[0],
        surfaces=tuple(PlanSurface(letter=s.letter, part=s.part_name, normal=tuple(_r(s.normal)), samples=len(s.points))
                       for s in cs.surfaces),
        formations=tuple(PlanFormation(name=h.name, surfaces=tuple(cs.surfaces[k].letter for k in h.surfaces),
                                       kind="convex" if h.convex else "concave", point=tuple(_r(h.points[0])))
                         for h in cs.hypotheses if len(h.surfaces) > 1),
        states=states,
        cgraph=tuple(tuple(e) for e in sorted([sorted(e) for e in an.cgraph.edges()])),
        initial=tuple(sol.initial),
        solution=PlanSolution(
            states=tuple(sol.states), goals=tuple(sol.goals), transitions=tuple(tuple(t) for t in sol.transitions),
            operators=MappingProxyType({name: operator(op, part.state(name)) for name, op in sol.operators.items()}),
            loops=tuple(PlanLoop(states=tuple(lp.states), kind=lp.kind, component=tuple(lp.component),
                                 reason=lp.reason) for lp in sol.loops),
            common=operator(sol.common) if sol.common is not None else None),
        method=None if an.method == "dense" else an.method,
        explored=MappingProxyType(dict(an.explored)) if an.method != "dense" and an.explored else None,
    )


def plan_document(an: Analysis, sol: Solution, seed: int = 0) -> dict:
    """The plan file's content as a dict."""
    return plan_of(an, sol, seed).to_document()


def _arcs(arcs) -> tuple:
    return tuple(tuple(a) for a in arcs)


def dumps(doc: dict) -> str:
    return json.dumps(doc, indent=1, sort_keys=False) + "\n"


def write_plan(doc: dict, path: str | Path) -> None:
    """Write a plan file (a new file, or one that is already a pfplan plan)."""
    path = Path(path)
    if path.exists():
        try:
            old = json.loads(path.read_text())
            ok = isinstance(old, dict) and old.get("format") == FORMAT
        except (OSError, ValueError):
            ok = False
        if not ok:
            raise PlanFileError(f"-o: {path} exists and is not a pfplan plan file; refusing to overwrite it")
    path.write_text(dumps(doc))


def read_plan(path: str | Path, task: Task) -> Plan:
    """Read the plan file of ``task``, checking it once: its kind, that it was made from this
    task file, and every field (:func:`pfplan.plan_schema.plan_from_document`).

    Raises
    ------
    PlanFileError
        Unreadable, not JSON, not a pfplan plan, a plan of another task or another version
        of its file, or malformed.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise PlanFileError(f"--plan: cannot read {path} ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise PlanFileError(f"--plan: {path} is not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PlanFileError(f"--plan: {path} is not a pfplan plan (format {FORMAT!r} expected)")
    if doc.get("task") != task.name:
        raise PlanFileError(f"--plan: {path} is a plan for task {doc.get('task')!r}, not {task.name!r}")
    digest = task_digest(task.source)
    if doc.get("task_sha256") and digest and doc["task_sha256"] != digest:
        raise PlanFileError(f"--plan: {path} was made from another version of {task.source}; plan again")
    try:
        return plan_from_document(doc, task.n)
    except MalformedPlan as exc:
        raise PlanFileError(f"--plan: {path}: {exc}; plan again") from None


def plan_resolution(task: Task, plan: Plan | None) -> float | None:
    """The resolution a plan file was made at, when it is not the task's (``plan --resolution``),
    so that it is executed on the partition it was planned on; ``None`` for the task's own."""
    if task.n == 6:
        return None  # the six-dof method's grid is its own (cell 2 U), whatever planning.resolution says
    if plan is None or abs(plan.resolution - task.planning.resolution) <= 1e-6 * task.planning.resolution:
        return None
    return float(plan.resolution)
