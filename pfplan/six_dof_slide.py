"""Six dofs: a loop met again slides along its contacts towards the goal (DESIGN.md §5.5, §7; issue 9).

On the generated square pegs (:mod:`pfplan.six_dof_families`) whose position uncertainty exceeds what the hole's
chamfer catches, the peg lands on the flat rim tops beside the hole. The plan lifts it off there (square-peg-005's
``adO`` and ``adAD_3``, east and south rims: (0, 0, +0.87, +0.34, +0.34, 0)), free space brings it down again where
it was, and the executor's loop escapes commanded the loop's states alike with the most goal-ward direction the
model has neither jam nor leave the workspace: mostly up or straight down, the peg drifting along the rim, often
away from the hole (seed 1, damping trials 3 and 10 of member 002, 5, 10 and 13 of member 005: loop limit).

So in six dofs a loop met again gets :func:`rim_slide` when there is one: the translation of the mean goal
direction of its states (``pfplan.goal_distance.goal_directions``; its turns dropped) with its part along the mean
normal of the force states of their SPs removed (:func:`pfplan.six_dof_hybrid.part_normals`: on the rim a wall
piece's mean normal leans from the rim top towards the hole), plus a light press along that normal (:data:`PRESS`).
The normal is generalized: where it has turn components, removing the part along it and the press add a small
turn, so the slide is a translation only where the normal is. It is applied whatever the model says of it: the
merged hypotheses' model calls a press-and-slide along a rim top bad (``adAD_3``).
"""

from __future__ import annotations

import numpy as np

from pfplan.pipeline import Analysis
from pfplan.six_dof_hybrid import part_normals

#: the press into the contacts, as a share of the unit slide, before the sum is normalised
PRESS = 0.2


def rim_slide(an: Analysis, states, aims) -> np.ndarray | None:
    """(n,) unit, scaled: the slide of the module docstring for the loop ``states`` with goal directions ``aims``;
    ``None`` when their SPs have no force state with a part normal, or the goal lies along that normal."""
    part = an.partition
    sps = {part.state(s).sp for s in states}
    rows = [r for st in part.states if st.sp in sps and not st.null_force for r in part_normals(an, st.name)]
    if not rows or not len(aims):
        return None
    normal = np.mean(rows, axis=0)
    size = float(np.linalg.norm(normal))
    if size < 1e-9:
        return None
    normal = normal / size
    aim = np.mean(np.asarray(aims, dtype=float), axis=0)
    aim[np.asarray(an.task.rotational, dtype=bool)] = 0.0
    along = aim - float(aim @ normal) * normal
    if float(np.linalg.norm(along)) < 1e-6:
        return None
    d = along / float(np.linalg.norm(along)) - PRESS * normal
    return d / float(np.linalg.norm(d))
