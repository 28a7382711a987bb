"""Loops met at run time (DESIGN.md §5.5): the executor's escapes.

When a state is entered more than the task's ``control.loop_limit`` times, the states entered since its
previous entry are a loop met at run time. :class:`LoopEscapes` re-plans from there with every direction
that may lead from one of those states to another forbidden (else only their operator sets, else only the
set of the state where it closed), together with what its earlier escapes forbade (the paper's "different
strategy"); the new plan's operators replace the old ones. A loop that shares a state with one escaped
before gets one command for all its states instead (:meth:`LoopEscapes._command_alike`), as does a loop
from which no re-plan exists; ``loop limit`` ends the run only when neither exists, or after
``MAX_ESCAPES`` escapes. The same re-plan without a forbidden map (:meth:`LoopEscapes._replan_without`)
serves the turn guard's turning-out sets.

A mixin of :class:`pfplan.executor.Executor`: it reads and writes the executor's run state (``sequence``,
``visits``, ``ops``, ``outcome``, ...), which the executor owns.
"""

from __future__ import annotations

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.errors import NoPlanError
from pfplan.goal_distance import goal_directions
from pfplan.loops import ways_into, with_forbidden
from pfplan.outcomes import Outcome
from pfplan.plan_model import ControlSpecs
from pfplan.six_dof_slide import rim_slide
from pfplan.six_dof_turns import is_six_dof

#: loops escaped by re-planning in one run before ``loop limit`` ends it
MAX_ESCAPES = 5


class LoopEscapes:
    """The executor's loop escapes (a mixin: the run state is the executor's)."""

    def loop_at(self, name: str) -> list[str]:
        """The states entered since the previous entry of ``name`` (the loop just closed)."""
        seq = [s for _, s in self.sequence[self._since:]]
        prev = len(seq) - 2 - seq[-2::-1].index(name) if name in seq[:-1] else 0
        return list(dict.fromkeys(seq[prev:]))

    def _escape(self, name: str) -> None:
        """A loop met at run time: re-plan from ``name`` with its states' sets forbidden."""
        loop = self.loop_at(name)
        if len(self.escapes) >= MAX_ESCAPES:
            self.outcome = Outcome.LOOP_LIMIT
            return
        again = any(set(loop) & set(earlier) for earlier in self.escapes)
        self.escapes.append(loop)
        self.replans += 1
        if again and self._command_alike(loop):
            self._count_visits_from(name)
            return
        # the sets of earlier escapes stay forbidden, so each escape is a new strategy; first
        # try without every way from one loop state to another, then without the loop's sets,
        # last without the set of the state where it closed
        sets = with_forbidden(self._forbidden, {s: self.ops.masks[s] for s in loop if s in self.ops.masks})
        ways_back = with_forbidden(sets, {s: ways_into(self.an.space, s, loop) for s in loop})
        here = with_forbidden(self._forbidden, {s: self.ops.masks[s] for s in (name,) if s in self.ops.masks})
        if not self._replan_without(name, (ways_back, sets, here)):
            # no other strategy exists from here: command the loop's states alike, as for a
            # loop met again, before giving up
            if self._command_alike(loop):
                self._count_visits_from(name)
            else:
                self.outcome = Outcome.LOOP_LIMIT
            return
        self._count_visits_from(name)

    def _replan_without(self, name: str, forbids) -> bool:
        """Re-plan from ``name`` with the first of ``forbids`` (forbidden maps, each holding what the run forbids
        already) from which a plan exists: apply it and keep that map as the run's; ``False`` when none has one."""
        for forbid in forbids:
            try:
                new = self.ops.plan_memo.operators(self.an, name, forbid)
            except NoPlanError:
                continue
            self._forbidden = forbid
            self.ops.override(new)
            return True
        return False

    def _count_visits_from(self, name: str) -> None:
        """After an escape: count loop visits afresh from this entry of ``name``."""
        self.visits = {name: 1}
        self._since = len(self.sequence) - 1

    def _command_alike(self, loop: list[str]) -> bool:
        """A loop met again after re-planning: command its states alike (the strategy that
        keeps the part moving one way through a region whose states the sensors cannot tell
        apart, e.g. a rim either side of a slot within U). The direction is the command under
        which the run first entered a state of the loop (the part keeps its way), else the one among
        the loop states' commands and goal directions nearest the goal directions of all of
        them (the worst cosine); it must jam or leave the workspace in none of them.
        ``False`` when no such direction exists."""
        space, part = self.an.space, self.an.partition
        if self._goalward is None:
            self._goalward = goal_directions(space, self.goals)
        states = [s for s in loop if s not in self.goals]
        aims = [self._goalward[s] for s in states if s in self._goalward]
        if len(states) < 2 or not aims:
            return False

        def safe(d: np.ndarray) -> bool:
            j = int(part.dirs.nearest(d)[0])
            return not any(space.bad(s)[j] for s in states)

        entry = self._entry_command(set(loop))
        slide = rim_slide(self.an, states, aims) if is_six_dof(self.an) else None
        if slide is not None:
            best = slide
        elif entry is not None and safe(entry):
            best = entry
        else:
            candidates = [d for d in [self.ops.central[s] for s in states if s in self.ops.central] + aims if safe(d)]
            if not candidates:
                return False
            best = max(candidates, key=lambda d: min(float(d @ a) for a in aims))
        mask = np.zeros(len(part.dirs), bool)
        mask[part.dirs.nearest(best)] = True
        for s in states:
            self.ops.central[s] = best
            self.ops.specs[s] = ControlSpecs.from_dict(specs_for(part, part.state(s), best))
            self.ops.masks[s] = mask.copy()
        return True

    def _entry_command(self, loop: set[str]) -> np.ndarray | None:
        """The command under which the run first entered a state of ``loop``: the way the part
        was moving when it came into the loop's region, before any looping there."""
        first = next(k for k, (_, s) in enumerate(self.sequence) if s in loop)
        return self._came_with[first]
