"""Six dofs: a goal claimed under a press straight onto the goal parts (DESIGN.md §7, §8; issue 9).

The executor ends a run with ``success`` in a goal state on a firm reading taken while the part rests
(:mod:`pfplan.executor`); until then the last command goes on. On the peg that last command was often the
operator of a state on the walls, mostly sideways (``abcdeB_3``: (-0.59, 0.59, -0.55, ...), ``abcdeB_8``:
(-0.43, 0.90, 0, ...)), and under it the peg stopped on two walls short of the floor, held by their friction
(0.36 mm up in damping trial 20 of branch ``peg6w``, touching north and west only): in damping a part at rest
reads the negated command, ``f = -s delta / A``, and its reading, with the walls' friction pushing up, fell
in a goal state (``abcdeBCE_12``, whose label is the one merged hypothesis floor + north + west): "goal not
confirmed" (damping trials 20, 77, 97 and stiffness trials 0, 7, 10 of seed 1).

So in six dofs a goal state's command is :func:`press_direction`, straight onto the goal parts (the peg's
(0, 0, -1)), and a claim needs a firm reading taken while the part rests after that press has acted for
:data:`PRESS_TIME`: a part held by friction on walls slides on when the sideways push that made the friction
ends (trial 20: on the floor 40 ms after the press began, the reading then 4.3 N straight up, 4.9 N after
90 ms), and one on the goal reads the press's reaction along the goal's normal.
"""

from __future__ import annotations

import numpy as np

from pfplan.pipeline import Analysis
from pfplan.six_dof_hybrid import part_normal_sums

#: seconds a press onto the goal acts before a reading under it may end the run (module docstring)
PRESS_TIME = 0.1


def press_direction(an: Analysis, state: str) -> np.ndarray | None:
    """(n,) unit, scaled: the direction that presses the part straight onto the goal parts in ``state``, minus
    the translational part of the sum of the generalized normals of the state's contacts on the goal parts at
    its SP configuration (the peg's: (0, 0, -1), onto the floor); ``None`` when the state has none."""
    task = an.task
    total = sum(part_normal_sums(an, state, task.goal.contacts).values(), np.zeros(task.n))
    total[np.asarray(task.rotational, dtype=bool)] = 0.0
    size = float(np.linalg.norm(total))
    return None if size < 1e-9 else -total / size
