"""Six dofs, and a turn below six dofs: a goal claimed under a press straight onto the goal parts (DESIGN.md §7,
§8; issues 8 and 9).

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

A part can also rest on the goal in a state that is not a goal state: on the floor and pressed into a wall,
its reading the command's reaction, mostly the wall's (square-peg-000 of ``pfplan.six_dof_families``, seed 1,
damping trials 0, 2, 3: true z 7.5 mm down, a corner on the floor, pressed +x on the east wall; the reading
(-3.4, 0.5, 0.5, ...) N fits ``abcdeA_3``, whose label holds ``a`` (east alone) beside ``ae``). That state's
operator made its way by a turn the turn guard held back at the range's edge, so the part turned to and fro
there, neither leaving the state nor still long enough for a jam, until the run timed out. So a state that
:func:`may_be_at_goal` and has held for ``control.jam_time`` (the executor's time without progress) gets the
goal's press too: on the goal its reading then turns onto the goal's normal and a goal state is claimed as
above; off it, the press moves the part towards the goal parts. A press that brings no goal state within another
``jam_time`` gives way to the state's operator for the rest of the hold (square-peg-003, hybrid trial 3: on the floor
against the west wall, every reading under the press fitting no state, the press held to the timeout where the
operator had gone on to a goal state).

In hybrid the press is force-controlled along the goal's normal (:mod:`pfplan.six_dof_hybrid`: ``F_d`` along each
part the state surely presses, the floor among them), so the part approaches the goal no faster than the force loop
drives it, ``k_f (F_d - f.b)``, at most ``k_f F_d`` (4 mm/s on the peg): under the rest check's ``SETTLED_SPEED``
times the speed (7.5 mm/s), which thus never held a hybrid claim back. A peg wedged on two walls short of the floor
slid down under the press at that loop's pace, its reading along the floor's row 0.6-1.2 N of ``F_d`` = 2 N, the
rest of it sideways, and was claimed (shipped peg, seed 1, hybrid trials 10, 81, 95: 0.45-1.1 mm above the floor;
square-peg-003 trial 12, square-peg-006 trial 0 of the family). So in hybrid a claim also needs the force loop to
have stopped driving the part into the goal parts (:func:`force_loop_settled`): on the goal, the goal parts carry
the press and the loop's error along their normal vanishes.

A rotating task of fewer dofs gets the same press in damping and stiffness (its hybrid keeps the last command: its
run-time specs, :mod:`pfplan.rotating_hybrid`, were not measured with the press). There a peg wedged tilted on the
hole's far rim, short of the bottom, read as a goal state under the last operator's command (the rotating family of
seed 3, ``peg-ry-001`` damping trial 3: ``gjqJQ``, the true contact the far rim only; ``peg-ry-002`` stiffness trial 0:
``cdfjFJ``, turning at about 1 rad/s): "goal not confirmed". Pressed straight down for ``PRESS_TIME``, both went on
to the bottom and were claimed there (true contacts the bottom and the far rim).
"""

from __future__ import annotations

import numpy as np

from pfplan.bases import orthonormal_basis
from pfplan.control_specs import specs_for
from pfplan.pipeline import Analysis
from pfplan.plan_model import ControlSpecs
from pfplan.six_dof_hybrid import part_normal_sums, part_normals

#: a goal state is success only while the part approaches none of its contacts faster than
#: SETTLED_SPEED * control.speed (measured between decisions; slot-015 of the seed-1 family:
#: false goals approached the bottom at 0.67-1.16 of the speed, claims made on the bottom at most 0.07)
SETTLED_SPEED = 0.25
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


def may_be_at_goal(an: Analysis, state: str) -> bool:
    """Whether some hypothesis of ``state`` touches every goal part (a goal state: every one does, DESIGN.md
    §3): the part may rest on the goal there, its reading explained by other contacts too."""
    need = set(an.task.goal.contacts)
    cs = an.cs
    return bool(need) and any(need <= set(cs.hypotheses[h].parts) for h in an.partition.state(state).hypotheses)


class HeldPress:
    """Six dofs: whether a held non-goal state presses onto the goal parts (module docstring): decided once it has
    held ``control.jam_time``, from the state alone (:func:`may_be_at_goal`, and a press it can make), then kept for
    at most another ``jam_time``; with no goal state by then the state's operator resumes for the rest of the hold."""

    def __init__(self, an: Analysis):
        self.an, self.jam_time = an, an.task.control.jam_time
        self.pressing: bool | None = None  #: None: not decided in this hold yet
        self.began = 0.0  #: the time the press began

    def enter(self) -> None:
        """A state entered: nothing decided for its hold."""
        self.pressing = None

    def step(self, t: float, entered: float, state: str, can_press) -> tuple[bool, bool]:
        """``(press now, the jam watch starts afresh)`` at time ``t`` in ``state``, held since ``entered``;
        ``can_press()``: whether the state has a press to make."""
        if self.pressing is None:
            if t - entered < self.jam_time - 1e-9:
                return False, False
            self.pressing = may_be_at_goal(self.an, state) and can_press()
            self.began = t
            return self.pressing, self.pressing
        if self.pressing and t - self.began >= self.jam_time - 1e-9:
            self.pressing = False
            return False, True
        return self.pressing, False


def press_command(an: Analysis, state: str, with_specs: bool = True) -> tuple | None:
    """``(direction, specs)``: :func:`press_direction` in ``state`` and its control specs (``None`` unless
    ``with_specs``: hybrid builds its spec at run time); ``None`` when the state has no goal contact to press."""
    d = press_direction(an, state)
    if d is None:
        return None
    part = an.partition
    return d, ControlSpecs.from_dict(specs_for(part, part.state(state), d)) if with_specs else None


def settled(an: Analysis, state: str, before: tuple[float, np.ndarray] | None, t: float, q_hat: np.ndarray) -> bool:
    """Whether the part rests on the contacts of goal state ``state``: since the last
    decision ``before`` (time, pose) it has moved into none of the contacts of the state's
    hypotheses faster than ``SETTLED_SPEED`` times the commanded speed (``N_k · v``, the
    generalized normals near ``q_hat``, scaled coordinates; DESIGN.md §2). The measured pose
    is off the true one by a constant offset, so its velocity is the part's. A part pressed
    on its goal contacts cannot move into them; one that does is still on its way (sliding
    down a wall whose compliant edge turns the reaction into the corner's cone, the bottom
    still ahead: slot-015 of the seed-1 family, "goal not confirmed"). ``False`` without a
    pose before (the first decision)."""
    if before is None or t <= before[0]:
        return False
    cs = an.cs
    velocity = (np.asarray(q_hat, dtype=float) - before[1]) * cs.scales / (t - before[0])
    hyps = [h for h in an.space.state(state).hypotheses if not cs.hypotheses[h].is_free]
    if not hyps:
        return True
    N = np.concatenate([cs.normals_near(h, q_hat) for h in hyps])
    return float(np.min(N @ velocity)) >= -SETTLED_SPEED * an.task.control.speed


def force_loop_settled(an: Analysis, state: str, f_hat: np.ndarray) -> bool:
    """Hybrid, six dofs, goal state ``state`` pressed (module docstring): whether the force loop drives the part
    into the goal parts no faster than ``SETTLED_SPEED`` times its full pace ``k_f F_d``. Along each row ``b`` of the
    press's force basis (:func:`pfplan.six_dof_hybrid.part_normals`, orthonormal) the loop moves the part at
    ``k_f (F_d - f.b)`` against ``b``, so its approach along the goal's normal ``-press_direction`` is
    ``k_f sum_b (F_d - f.b) (b . n)``; ``True`` when the state has no press or no force row."""
    d = press_direction(an, state)
    B = orthonormal_basis(part_normals(an, state), an.task.n)
    if d is None or not len(B):
        return True
    force = an.task.control.force
    approach = float((force - B @ np.asarray(f_hat, dtype=float)) @ (B @ -d))
    return approach <= SETTLED_SPEED * force
