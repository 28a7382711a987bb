"""The operators the executor applies (DESIGN.md §7), and the run-time plans of a campaign.

:class:`Operators` holds, per PF-state, the central direction, the control specs and the set
(over the candidate directions) of a plan's operator, from a :class:`~pfplan.solution.Solution` or
a plan file; the executor merges into it the plans made at run time (a state outside the plan)
and overrides it with those that escape a loop. :class:`ReplanMemo` keeps those run-time plans
for every trial of a campaign (the planner is deterministic, so the same arguments give the
same plan); :mod:`pfplan.run_store` keeps them on disk for later campaigns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.errors import NoPlanError
from pfplan.pipeline import Analysis, solve
from pfplan.plan_model import ControlSpecs, Plan
from pfplan.solution import Solution


@dataclass
class Operators:
    """Central directions and specs of the operators the executor may apply."""

    central: dict[str, np.ndarray]
    specs: dict[str, ControlSpecs]
    masks: dict[str, np.ndarray] = field(default_factory=dict)  #: the sets, over the candidate directions
    #: run-time plans already made, shared by every copy (the trials of one campaign): a plan from
    #: a state depends only on the analysis, the state and the directions forbidden, so a replan
    #: met again in a later trial is looked up, not planned afresh (minutes on the mesh task)
    plan_memo: "ReplanMemo" = field(default_factory=lambda: ReplanMemo(), repr=False, compare=False)

    @classmethod
    def from_solution(cls, an: Analysis, sol: Solution, specs_memo: dict | None = None) -> "Operators":
        """The operators of a solution on ``an``. ``specs_memo`` keeps each state's specs by its central
        direction's bytes (:func:`pfplan.control_specs.specs_for` depends only on the partition, the state
        and the direction; the run-time plans of a campaign give most states the same direction again)."""
        part = an.partition
        central = {s: op.central for s, op in sol.operators.items()}
        specs = {}
        for s, op in sol.operators.items():
            key = (s, op.central.tobytes())
            found = None if specs_memo is None else specs_memo.get(key)
            if found is None:
                found = ControlSpecs.from_dict(specs_for(part, part.state(s), op.central))
                if specs_memo is not None:
                    specs_memo[key] = found
            specs[s] = found
        masks = {s: op.mask.copy() for s, op in sol.operators.items()}
        return cls(central=central, specs=specs, masks=masks)

    @classmethod
    def from_plan(cls, an: Analysis, plan: Plan) -> "Operators":
        """The operators of a plan read from a file (its sets mapped onto the candidate
        directions of ``an``, the partition it was made on)."""
        ops = plan.solution.operators
        central = {s: np.asarray(o.central, float) for s, o in ops.items()}
        specs = {s: o.specs for s, o in ops.items()}
        dirs = an.partition.dirs
        masks = {}
        for s, o in ops.items():
            m = np.zeros(len(dirs), bool)
            if o.directions:
                m[dirs.nearest(np.asarray(o.directions, float))] = True
            masks[s] = m
        return cls(central=central, specs=specs, masks=masks)

    def copy(self) -> "Operators":
        """An independent copy (a trial's replans must not leak into the next trial); the memo of
        run-time plans is shared."""
        return Operators(dict(self.central), dict(self.specs), dict(self.masks), self.plan_memo)

    def merge(self, other: "Operators") -> None:
        """Add the operators of states this plan does not cover; keep its own.

        The result stays sound: the old plan is closed under its operators (its states lead
        only to its states and to goals), so a new state's way to the goal through an old
        state continues on the old plan.
        """
        for s in other.central:
            if s not in self.central:
                self.central[s] = other.central[s]
                self.specs[s] = other.specs[s]
                if s in other.masks:
                    self.masks[s] = other.masks[s]

    def override(self, other: "Operators") -> None:
        """Take the operators of ``other`` for every state it covers (a plan that escapes a
        loop: closed under its own operators, so it stays sound where it replaces ours)."""
        self.central.update(other.central)
        self.specs.update(other.specs)
        self.masks.update(other.masks)


class ReplanMemo:
    """The run-time plans of a campaign: :func:`pfplan.pipeline.solve` from a state with some
    directions forbidden, as operators, or the :class:`NoPlanError` it raised (the same
    arguments give the same plan: the planner is deterministic)."""

    def __init__(self) -> None:
        self._plans: dict[tuple, "Operators | NoPlanError"] = {}
        self._specs: dict[tuple, ControlSpecs] = {}  #: (state, central bytes) -> its specs (one analysis)

    def __len__(self) -> int:
        return len(self._plans)

    def entries(self) -> dict:
        """The plans kept, by their key: ``(central, specs, masks)`` dicts of the plan's operators, or the
        :class:`NoPlanError` (what :mod:`pfplan.run_store` keeps on disk; no memo inside)."""
        return {key: found if isinstance(found, NoPlanError) else (found.central, found.specs, found.masks)
                for key, found in self._plans.items()}

    def absorb(self, entries: dict) -> None:
        """Keep the plans of :meth:`entries` (of the same analysis) not kept already."""
        for key, found in entries.items():
            if key not in self._plans:
                self._plans[key] = found if isinstance(found, NoPlanError) else Operators(*found)

    def operators(self, an: Analysis, name: str, forbid: dict[str, np.ndarray] | None = None) -> "Operators":
        """The operators of the plan from ``name`` with ``forbid``; raises its NoPlanError."""
        key = (name, tuple(sorted((s, np.asarray(m, bool).tobytes()) for s, m in (forbid or {}).items())))
        if key not in self._plans:
            try:
                self._plans[key] = Operators.from_solution(an, solve(an, name, forbid=forbid), self._specs)
            except NoPlanError as exc:
                self._plans[key] = exc
        found = self._plans[key]
        if isinstance(found, NoPlanError):
            raise found
        return found.copy()
