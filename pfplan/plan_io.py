"""The plan file (DESIGN.md §9): a JSON document, written deterministically.

Numbers are rounded to 9 significant digits and keys kept in a fixed order, so the same
task and seed give a byte-identical file.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.errors import PlanFileError
from pfplan.geometry import scale_length
from pfplan.operators import arcs_deg
from pfplan.pipeline import Analysis
from pfplan.planner import Solution

FORMAT = "pfplan.plan/1"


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


def plan_document(an: Analysis, sol: Solution, seed: int = 0) -> dict:
    """The plan file's content as a dict."""
    part, cs, task = an.partition, an.cs, an.task
    dirs = part.dirs

    def op_doc(op, state=None):
        doc = {"directions": _r(dirs.vectors[op.mask]), "central": _r(op.central),
               "margin_deg": _r(np.degrees(op.margin))}
        if task.n == 2:
            doc["arcs_deg"] = _r(arcs_deg(dirs, op.mask))
        if state is not None:
            doc["specs"] = _r(specs_for(part, state, op.central))
        return doc

    states = []
    for s in part.states:
        entry = {"name": s.name, "sp": part.sps[s.sp].name or "O", "hypotheses": part.hypothesis_names(s),
                 "null_force": s.null_force, "goal": s.goal}
        if not s.null_force and task.n == 2:
            mask = np.zeros(len(dirs), bool)
            mask[s.directions] = True
            entry["force_arcs_deg"] = _r(arcs_deg(dirs, mask))
        states.append(entry)
    return {
        "format": FORMAT,
        "task": task.name,
        "task_file": task.source,
        "task_sha256": task_digest(task.source),
        "seed": seed,
        "dofs": list(task.dofs),
        "scale_length": _r(scale_length(task)),
        "uncertainty": {"position": _r(task.uncertainty.position), "force_magnitude": _r(task.uncertainty.force_magnitude),
                        "force_angle": _r(task.uncertainty.force_angle)},
        "resolution": _r(part.cell / cs.U)[0],
        "surfaces": {s.letter: {"part": s.part_name, "normal": _r(s.normal), "samples": len(s.points)}
                     for s in cs.surfaces},
        "formations": {h.name: {"surfaces": [cs.surfaces[k].letter for k in h.surfaces],
                                "kind": "convex" if h.convex else "concave", "point": _r(h.points[0])}
                       for h in cs.hypotheses if len(h.surfaces) > 1},
        "states": states,
        "cgraph": sorted([sorted(e) for e in an.cgraph.edges()]),
        "initial": sol.initial,
        "solution": {
            "states": sol.states,
            "goals": sol.goals,
            "transitions": [list(t) for t in sol.transitions],
            "operators": {name: op_doc(op, part.state(name)) for name, op in sol.operators.items()},
            "loops": [{"states": lp.states, "kind": lp.kind, "component": lp.component,
                       **({"reason": lp.reason} if lp.reason else {})} for lp in sol.loops],
            "common": op_doc(sol.common) if sol.common is not None else None,
        },
    }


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


def read_plan(path: str | Path) -> dict:
    """Read a plan file.

    Raises
    ------
    PlanFileError
        Unreadable, not JSON, or not a pfplan plan.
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
    return doc
