"""SOLGraph (DESIGN.md §5): the plan's states, transitions and operator sets, and its soundness check.

:func:`pfplan.planner.plan` returns a :class:`Solution`; :func:`soundness` checks one against the
task's PF-states (every non-goal state has an operator that neither jams nor leaves the workspace,
whose possible successors are in SOLGraph, with a goal reachable).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from pfplan.loops import Loop
from pfplan.state_space import StateSpace


@dataclass
class Operator:
    """A transition operator set: a mask over the candidate directions."""

    mask: np.ndarray  #: (M,) bool
    central: np.ndarray  #: (n,) the direction with the largest margin
    margin: float  #: that margin (rad)


@dataclass
class Solution:
    """SOLGraph with its operators."""

    initial: list[str]
    states: list[str]
    transitions: list[tuple[str, str]]
    operators: dict[str, Operator]
    loops: list[Loop]
    common: Operator | None
    goals: list[str] = field(default_factory=list)

    def graph(self) -> nx.DiGraph:
        g = nx.DiGraph()
        g.add_nodes_from(self.states)
        g.add_edges_from(self.transitions)
        return g


def soundness(space: StateSpace, sol: Solution) -> list[str]:
    """Problems with a solution (DESIGN.md §5, 'Soundness'); an empty list when it is sound."""
    problems = []
    goals = space.goal_states()
    states = set(sol.states)
    g = sol.graph()
    for s in sol.states:
        if s in goals:
            continue
        op = sol.operators.get(s)
        if op is None or not op.mask.any():
            problems.append(f"{s}: no operator")
            continue
        if np.any(op.mask & space.bad(s)):
            problems.append(f"{s}: its operator may jam or leave the workspace")
        extra = space.successor_set(s, op.mask) - states
        if extra:
            problems.append(f"{s}: successors outside SOLGraph: {sorted(extra)}")
        if not any(nx.has_path(g, s, t) for t in goals & states):
            problems.append(f"{s}: no goal state reachable")
    return problems
