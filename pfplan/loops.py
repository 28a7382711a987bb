"""Loops of a plan (DESIGN.md §5.5) and the forbidden directions that escape them.

A loop finding is a strongly connected component of SOLGraph's transitions (polynomial
time, :func:`find_loops`), taken together with the frontiers that measurement noise alone
can cross (:func:`noise_edges`). It is *repetitive* when two of its states command central
directions more than 90 degrees apart (the executor applies the central direction), else
*pseudo*; each finding carries one witness closed walk. The planner re-plans with
directions forbidden to avoid repetitive loops, the executor to escape one met at run time:
both build those masks with :func:`ways_into` and :func:`with_forbidden`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

#: two central directions closer than this (cosine) agree: a loop through them is pseudo
PSEUDO_COS = -1e-9


@dataclass
class Loop:
    """A loop finding: one strongly connected set of SOLGraph states (DESIGN.md §5.5)."""

    states: list[str]  #: a witness closed walk (the first state is not repeated at the end)
    kind: str  #: "pseudo" or "repetitive"
    component: list[str] = field(default_factory=list)  #: every state of the component
    reason: str | None = None  #: for a repetitive loop the planner could not avoid: why


def noise_edges(space, states, central: dict[str, np.ndarray]) -> list[tuple[str, str]]:
    """Frontiers measurement noise alone can cross, among ``states``: both ways between a
    force state where the part comes to rest under its command
    (:meth:`~pfplan.state_space.StateSpace.comes_to_rest`: pressed into a concave formation)
    and each of its CGraph neighbours that is a force state of another SP. Elsewhere the
    part moves, so noise does not keep it at a frontier; a null state moves freely."""
    inside = set(states)
    out = set()
    for a in sorted(inside, key=lambda n: space.state(n).index):
        sa = space.state(a)
        if sa.null_force or sa.goal or a not in central or not space.comes_to_rest(a, central[a]):
            continue
        for b in space.neighbours(a):
            sb = space.state(b)
            if b in inside and sb.sp != sa.sp and not sb.null_force:
                out |= {(a, b), (b, a)}
    return sorted(out, key=lambda e: (space.state(e[0]).index, space.state(e[1]).index))


def find_loops(transitions, central: dict[str, np.ndarray], order: dict[str, int],
               noise=()) -> list[Loop]:
    """Loop findings from the strongly connected components (polynomial time).

    Parameters
    ----------
    transitions : the SOLGraph's ``(from, to)`` pairs.
    central : the central direction (unit, scaled) each non-goal state commands.
    order : a rank per state, for deterministic output.
    noise : extra ``(from, to)`` pairs that noise alone may produce (:func:`noise_edges`).

    Returns
    -------
    One :class:`Loop` per component of more than one state (or a state with a self-loop),
    in order of its lowest state. ``kind`` is ``repetitive`` when two of its states'
    central directions differ by more than 90 degrees; the witness ``states`` is a closed
    walk through the two farthest apart (shortest paths both ways), else the shortest cycle
    through its lowest state.
    """
    g = nx.DiGraph()
    g.add_edges_from(transitions)
    g.add_edges_from(noise)
    out = []
    for comp in nx.strongly_connected_components(g):
        members = sorted(comp, key=order.get)
        if len(members) == 1 and not g.has_edge(members[0], members[0]):
            continue
        sub = g.subgraph(members)
        cmd = [m for m in members if m in central]
        worst, pair = 1.0, None
        if len(cmd) >= 2:
            C = np.stack([central[m] for m in cmd])
            dots = C @ C.T
            i, j = np.unravel_index(int(np.argmin(dots)), dots.shape)
            worst, pair = float(dots[i, j]), (cmd[min(i, j)], cmd[max(i, j)])
        if pair is not None and worst < PSEUDO_COS:
            a, b = pair
            walk = _path(sub, a, b, order)[:-1] + _path(sub, b, a, order)[:-1]
            out.append(Loop(states=walk, kind="repetitive", component=members))
        else:
            a = members[0]
            back = min((p for p in sub.predecessors(a)), key=order.get)
            walk = _path(sub, a, back, order) if back != a else [a]
            out.append(Loop(states=walk, kind="pseudo", component=members))
    out.sort(key=lambda lp: order[lp.component[0]])
    return out


def plan_loops(transitions, central, order, noise) -> list[Loop]:
    """The plan's loop findings: repetitive components of the transitions with the noise
    links, then the pseudo loops of the transitions alone that no repetitive one holds (a
    pseudo component made only by noise, the part resting by a frontier under one command,
    is no loop of the plan)."""
    rep = [lp for lp in find_loops(transitions, central, order, noise) if lp.kind == "repetitive"]
    held = set().union(*(lp.component for lp in rep)) if rep else set()
    out = rep + [lp for lp in find_loops(transitions, central, order)
                 if not set(lp.component) <= held]
    out.sort(key=lambda lp: order[lp.component[0]])
    return out


def reversals(transitions, central: dict[str, np.ndarray]) -> list[tuple[str, str]]:
    """The repetitive cycles of two states: pairs ``(a, b)``, ``a < b``, with a transition each
    way whose central directions are more than 90 degrees apart (the commands send the part
    back and forth, e.g. one state lifting off a rim and the other coming down onto it).

    A strongly connected component counts its cycles as one finding; a change of the plan
    inside a component that already is repetitive adds or removes such cycles unseen, so
    the planner counts them too (:func:`pfplan.planner.plan`).

    >>> up, down = np.array([0.0, 1.0]), np.array([0.0, -1.0])
    >>> reversals([("a", "b"), ("b", "a"), ("b", "c")], {"a": up, "b": down, "c": up})
    [('a', 'b')]
    """
    edges = set(transitions)
    out = [(a, b) for a, b in edges
           if a < b and (b, a) in edges and a in central and b in central
           and float(central[a] @ central[b]) < PSEUDO_COS]
    return sorted(out)


def _path(g: nx.DiGraph, a: str, b: str, order: dict[str, int]) -> list[str]:
    """A shortest path from ``a`` to ``b``, ties broken by state order (deterministic)."""
    if a == b:
        return [a]
    prev = {a: None}
    frontier = [a]
    while frontier and b not in prev:
        nxt = []
        for u in frontier:
            for v in sorted(g.successors(u), key=order.get):
                if v not in prev:
                    prev[v] = u
                    nxt.append(v)
        frontier = nxt
    path = [b]
    while prev[path[-1]] is not None:
        path.append(prev[path[-1]])
    return path[::-1]


def ways_into(space, state: str, targets) -> np.ndarray:
    """(M,) bool: the directions that may lead from ``state`` to any of ``targets`` (``space``
    a :class:`~pfplan.state_space.StateSpace`)."""
    out = np.zeros(len(space.dirs), bool)
    for c, m in space.successors(state).items():
        if c in targets and c != state:
            out |= m
    return out


def with_forbidden(forbid: dict[str, np.ndarray], more: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A new forbid map: ``forbid`` with the masks of ``more`` added, state by state."""
    out = dict(forbid)
    for s, m in more.items():
        out[s] = out[s] | m if s in out else m
    return out
