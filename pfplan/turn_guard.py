"""The turn guard (DESIGN.md §7): a commanded turn that takes the part further outside the goal's turns.

With a rotational dof, when the measured turn lies outside the goal's turn range
(:func:`goal_turn_range`) and the planned direction turns it further out, the turn is reversed
(else left compliant, zeroed) where the model has that neither jam nor leave the workspace
(rotation first: a peg tilted past c/mu wedges, or pressed at the bottom turns further than the
rigid parts allow and no state holds it). :class:`TurnGuard` answers for the executor's commands.
In six dofs the range comes from the rotation slices (:mod:`pfplan.six_dof_turns`), and every rotational dof
measured outside it is turned back, whatever the planned direction turns (a zero turn included) and whatever
the model says of the result: a turn left compliant is turned on by the contact's torque (damping trials 20,
26, 64, 84, 90 of seed 1 on the peg left the workspace so, under commands that did not turn), and the
merged hypotheses' model calls most directions of the peg's states in the hole bad.
In fewer dofs a turn measured past the workspace's turns (:func:`workspace_turns`) is turned back the six-dof way
too, whatever the model says: where the goal's turn range spans the whole sampled domain (the generated pegs of
:mod:`pfplan.rotating_families` whose short walls let the peg touch the bottom at any turn) the model-checked rule
acts only past the workspace's turn, where the model calls both guarded directions bad, and the turn ran on out
of the workspace (peg-rz-004, peg-rz-006, peg-ry-001 of seed 1, BENCHMARKS.md, branch ``turn8``). A planned
direction that turns the part further out there does not move it as the model has it (the model has no
direction of a set leave the workspace), so the executor re-plans from the state with that set forbidden
(:meth:`TurnGuard.turns_out_past_workspace`, :meth:`pfplan.loop_escapes.LoopEscapes._replan_without`): held at the workspace's turn, a peg
pressed into the hole's wall with a turn share stayed there, the guard turning it back and forth, to the timeout.
"""

from __future__ import annotations

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.pipeline import Analysis
from pfplan.plan_model import ControlSpecs
from pfplan.six_dof_turns import is_six_dof, six_dof_turn_range

#: guard the commanded turn by the goal's turn range (:meth:`TurnGuard.command`, :func:`goal_turn_range`)
TURN_GUARD = True
#: six dofs: the least turn back (share of the unit direction, before it is normalised again) commanded along a
#: rotational dof measured outside the goal's turn range (:meth:`TurnGuard._six_dof_command`)
TURN_BACK = 0.5
#: fewer dofs: a turn measured past the workspace's turns is turned back as in six dofs (:meth:`TurnGuard.command`)
WORKSPACE_GUARD = True


def workspace_turns(an: Analysis):
    """``(dofs, lo, hi)``: the rotational dofs and the task's workspace range of each (rad); ``None``
    without a rotational dof. The plan's states lie within about 1.5 U of it (the sampled domain) and a
    trial ends 3 U past it (``models.trial.WORKSPACE_MARGIN``)."""
    rot = np.flatnonzero(an.task.rotational)
    if not len(rot):
        return None
    ws = np.asarray(an.task.workspace, dtype=float)
    return rot, ws[rot, 0], ws[rot, 1]


def goal_turn_range(an: Analysis):
    """``(dofs, lo, hi)``: the rotational dofs and, per dof, the range of turns (rad) of the sampled
    configurations of the hypotheses that touch every goal part, narrowed to the goal region where
    it bounds that dof; ``None`` without a rotational dof or without such a hypothesis. A six-dof
    analysis gets the range its rotation slices give (:func:`pfplan.six_dof_turns.six_dof_turn_range`):
    its merged hypotheses carry one witness configuration each, not samples, and their min/max was
    a range of almost no width (the reduced cube's: one turn, -0.0119 rad about each axis).

    A part measured outside this range (by more than U) cannot be at the goal, and a tilt past it is
    what wedges a peg in its hole (Whitney: beyond c/mu); commanding the turn further out only loads
    the contacts (peg_tilt_3dof, BENCHMARKS.md)."""
    task, cs = an.task, an.cs
    rot = np.flatnonzero(task.rotational)
    if not len(rot) or not task.goal.contacts:
        return None
    if is_six_dof(an):
        return six_dof_turn_range(an)  # merged six-dof hypotheses: one witness each, not samples; the slices
    need = set(task.goal.contacts)
    pts = [h.points for h in cs.hypotheses if h.surfaces and need <= set(h.parts) and len(h.points)]
    if not pts:
        return None
    P = np.concatenate(pts)[:, rot]
    lo, hi = P.min(axis=0), P.max(axis=0)
    if task.goal.region is not None:
        region = np.asarray(task.goal.region, dtype=float)
        lo, hi = np.maximum(lo, region[rot, 0]), np.minimum(hi, region[rot, 1])
    return rot, lo, hi


class TurnGuard:
    """The guarded commands of one trial: per state, planned direction and dofs turned back, found once."""

    def __init__(self, an: Analysis):
        self.an = an
        self.range = goal_turn_range(an)  #: ``(dofs, lo, hi)`` or None (:func:`goal_turn_range`)
        #: six dofs: a dof outside the range is always turned back (:meth:`_six_dof_command`; the merged
        #: hypotheses' model calls many directions of the peg's states in the hole bad: hybrid trials 0 and 1
        #: of seed 1 turned out of the workspace past the range, the guard standing aside; a jam may be
        #: escaped by a replan, leaving the workspace ends the run)
        self.hard = is_six_dof(an)
        #: fewer dofs: the workspace's turns (:func:`workspace_turns`); a turn measured past them is turned back
        #: whatever the model says (:meth:`command`)
        self.bound = None if self.hard else workspace_turns(an)
        #: (state, dofs turned back, direction; six dofs and past the workspace: state, sides, direction, tagged)
        #: -> guarded command
        self._guarded: dict[tuple, tuple | None] = {}
        self._turned_out: set[tuple] = set()  #: (state, planned direction) found turning out past the workspace

    def command(self, name: str, d: np.ndarray, q_hat: np.ndarray):
        """``(direction, specs)`` for the planned direction ``d`` of ``name`` at the measured
        ``q_hat``: with the measured turn outside the goal's turn range and ``d`` turning it further
        out, ``d`` with that turn reversed, else zeroed (:meth:`_turned_back`); ``None``: as planned
        (inside the range, turning back, no rotational dof, :data:`TURN_GUARD` off, or no guarded
        direction that the model has neither jam nor leave the workspace). Six dofs, and in fewer dofs a
        turn measured past the workspace's turns (:attr:`bound`, :data:`WORKSPACE_GUARD`): turned back by at
        least :data:`TURN_BACK` whatever the model says (:meth:`_six_dof_command`)."""
        if self.range is None or not TURN_GUARD:
            return None
        if self.hard:
            return self._six_dof_command(name, d, *self.toward(q_hat))
        if self.bound is not None and WORKSPACE_GUARD:
            rot, toward = _toward(q_hat, *self.bound)
            if toward.any():
                return self._six_dof_command(name, d, rot, toward, tag="workspace")
        rot, lo, hi = self.range
        turn, q = d[rot], q_hat[rot]
        away = ((q < lo) & (turn < 0)) | ((q > hi) & (turn > 0))
        if not away.any():
            return None
        key = (name, away.tobytes(), d.tobytes())  # a replan or loop escape changes a state's command
        if key not in self._guarded:
            self._guarded[key] = self._turned_back(name, d, rot[away])
        return self._guarded[key]

    def turns_out_past_workspace(self, name: str, d: np.ndarray, q_hat: np.ndarray) -> bool:
        """Fewer dofs: whether, with the measured turn past the workspace's turns (:attr:`bound`), the planned
        direction ``d`` of ``name`` turns the part further out; the first time per state and direction only (the
        executor re-plans then without the state's set)."""
        if self.bound is None or self.range is None or not (TURN_GUARD and WORKSPACE_GUARD):
            return False
        rot, toward = _toward(q_hat, *self.bound)
        key = (name, d.tobytes())
        if not (toward * d[rot] < 0).any() or key in self._turned_out:
            return False
        self._turned_out.add(key)
        return True

    def toward(self, q_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(dofs, toward)``: the range's rotational dofs and, per dof, the way back into the range of the
        measured turn (+1 below it, -1 above, 0 inside); requires :attr:`range`. In fewer dofs a turn past the
        workspace's turns (:attr:`bound`) counts as outside too."""
        rot, toward = _toward(q_hat, *self.range)
        if self.bound is not None and WORKSPACE_GUARD:
            _, past = _toward(q_hat, *self.bound)
            toward = np.where(toward != 0, toward, past)
        return rot, toward

    def _six_dof_command(self, name: str, d: np.ndarray, rot: np.ndarray, toward: np.ndarray, tag: str = ""):
        """Six dofs: ``(direction, specs)`` with every rotational dof measured outside the range (``toward``
        +1 below it, -1 above, 0 inside) turned back towards it by at least :data:`TURN_BACK` (the planned
        turn reversed where it turns further out and is larger), the translation and the other turns as
        planned; ``None`` where every such dof already turns back by that much (or none is outside).

        A command that does not turn (or turns back by a little) leaves the rotational dofs compliant, and in
        damping or stiffness the contact's torque about the part's frame then turns the part on: the peg
        pushed along y onto a chamfer, its bottom edge 6 mm from the tip with 1-3 N up, turned about x at
        0.2-0.3 rad/s past the range and out of the workspace in 0.5 s (damping trials 20, 26, 64, 84, 90 of
        seed 1; torques of 0.5-1.3 N scaled, so ``A |tau| <= 0.26 s``). A direction that does not turn gets a turn back
        of ``0.5 / sqrt(1.25) = 0.45`` of the speed about one axis, and it kept the peg's turn at the range there."""
        back = toward != 0
        short = back & (toward * d[rot] < TURN_BACK)
        if not short.any():
            return None
        key = (tag, name, toward.astype(np.int8).tobytes(), d.tobytes())  # a replan or escape changes the command
        if key not in self._guarded:
            g = d.copy()
            g[rot[short]] = toward[short] * np.maximum(np.abs(d[rot[short]]), TURN_BACK)
            g = g / float(np.linalg.norm(g))
            part = self.an.partition
            self._guarded[key] = g, ControlSpecs.from_dict(specs_for(part, part.state(name), g))
        return self._guarded[key]

    def _turned_back(self, name: str, d: np.ndarray, dofs: np.ndarray):
        """``(direction, specs)``: ``d`` with its turn along ``dofs`` reversed, else zeroed; the first
        the planner's model neither jams nor leaves the workspace with in ``name``; None if neither."""
        part, space = self.an.partition, self.an.space
        bad = space.bad(name)
        for factor in (-1.0, 0.0):
            g = d.copy()
            g[dofs] *= factor
            norm = float(np.linalg.norm(g))
            if norm < 1e-9:
                continue
            g = g / norm
            if bad[int(part.dirs.nearest(g)[0])]:
                continue
            return g, ControlSpecs.from_dict(specs_for(part, part.state(name), g))
        return None


def _toward(q_hat: np.ndarray, rot: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(rot, toward)``: per dof of ``rot``, the way back into ``[lo, hi]`` of the measured turn (+1 below, -1 above,
    0 inside)."""
    q = np.asarray(q_hat, dtype=float)[rot]
    return rot, np.where(q > hi, -1, np.where(q < lo, 1, 0))
