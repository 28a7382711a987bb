"""How far each PF-state is from the goal, and which way the goal lies (DESIGN.md §5).

The planner's measures of progress: the worst-case number of transitions to a goal under
the best directions (:func:`strong_steps`, an AND-OR value iteration), the graph of
transitions some non-failing direction can make with its costs (:func:`feasible_graph`),
shortest paths over it, and the direction from a state's SP towards the nearest goal SP
(:func:`goal_directions`) with the bands of directions near it (:func:`goal_band`).
"""

from __future__ import annotations

from heapq import heappop, heappush

import networkx as nx
import numpy as np

from pfplan.state_space import StateSpace


def progress(space: StateSpace, name: str, strong: dict[str, float] | None) -> np.ndarray:
    """Directions that neither fail nor may lead away from the goal: every possible
    successor needs fewer worst-case steps than ``name`` (all directions that do not fail
    when ``name`` has no such guarantee, ``strong[name]`` infinite)."""
    ok = ~space.bad(name)
    if strong is None or not np.isfinite(strong.get(name, np.inf)):
        return ok
    v = strong[name]
    for c, m in space.successors(name).items():
        if not strong.get(c, np.inf) < v:
            ok = ok & ~m
    return ok


#: extra cost of a transition, where progress is not guaranteed, that only directions more
#: than 45 (first) or 90 degrees (second) from the goal direction can make
AWAY_COST = (0.5, 1.5)


def feasible_graph(space: StateSpace, goals: set[str], dead: set[str],
                    strong: dict[str, float] | None = None,
                    goalward: dict[str, np.ndarray] | None = None) -> nx.DiGraph:
    """The transitions some non-failing direction of progress can make, weighted
    (:func:`feasible_edges`), as a graph whose nodes are all the states."""
    g = nx.DiGraph()
    for s in space.states:
        g.add_node(s.name, force=not s.null_force)
    for a, out in feasible_edges(space, goals, dead, strong, goalward).items():
        for c, w in out:
            g.add_edge(a, c, weight=w)
    return g


def feasible_edges(space: StateSpace, goals: set[str], dead: set[str],
                   strong: dict[str, float] | None = None,
                   goalward: dict[str, np.ndarray] | None = None,
                   memo: dict | None = None) -> dict[str, list[tuple[str, float]]]:
    """:func:`feasible_graph`'s out-edges ``(successor, weight)`` of every state, in its order.

    ``memo`` (a dict kept by the caller for one ``goalward``) holds each state's out-edges by what
    they depend on: its failing directions, its ``strong`` value and its successors' (and which of
    them are dead); the planner's passes, which differ in a few states' forbidden directions, find
    most states' edges there.
    """
    force = {s.name: not s.null_force for s in space.states}
    edges: dict[str, list[tuple[str, float]]] = {s.name: [] for s in space.states}
    for s in space.states:
        if s.name in goals or s.name in dead:
            continue
        key = None
        if memo is not None:
            succ = space.successors(s.name)
            key = (s.name, space.bad(s.name).tobytes(), None if strong is None else strong.get(s.name, np.inf),
                   None if strong is None else tuple(strong.get(c, np.inf) for c in succ),
                   tuple(c in dead for c in succ))
            if key in memo:
                edges[s.name] = list(memo[key])
                continue
        ok = progress(space, s.name, strong)
        band = goal_band(space, s.name, strong, goalward)
        out = edges[s.name]
        for c, m in space.successors(s.name).items():
            if c not in dead:
                both = m & ok
                if both.any():
                    # entering a force state costs a little more: fewest states, then fewest force states
                    w = 1.0 + (1e-3 if force[c] else 0.0)
                    if band is not None:  # the best band among the directions making it
                        w += (0.0, *AWAY_COST)[int(band[both].min())]
                    out.append((c, w))
        if key is not None:
            memo[key] = tuple(out)
    return edges


def goal_band(space, name: str, strong: dict[str, float] | None,
               goalward: dict[str, np.ndarray] | None) -> np.ndarray | None:
    """(M,) 0, 1 or 2 per direction: within 45 degrees of the goal direction of ``name``,
    within 90, or farther; ``None`` where the rule does not apply (progress guaranteed by
    ``strong``, or no goal direction). Commanding towards the goal avoids opposite commands
    in neighbouring states, the source of repetitive loops."""
    if goalward is None or name not in goalward:
        return None
    if strong is not None and np.isfinite(strong.get(name, np.inf)):
        return None
    cos = space.dirs.vectors @ goalward[name]
    return np.where(cos >= np.cos(np.pi / 4) - 1e-9, 0, np.where(cos >= -1e-9, 1, 2))


def goal_directions(space: StateSpace, goals: set[str]) -> dict[str, np.ndarray]:
    """For each state, the unit direction (scaled) from the centre of its SP to the nearest
    centre of a goal state's SP (:meth:`StateSpace.sp_centres`); states of a goal SP get none."""
    centre = space.sp_centres()
    targets = np.array([centre[space.state(gname).sp] for gname in sorted(goals)
                        if space.state(gname).sp in centre])
    out = {}
    if not len(targets):
        return out
    for s in space.states:
        if s.sp not in centre:
            continue
        d = targets - centre[s.sp]
        dist = np.linalg.norm(d, axis=1)
        k = int(np.argmin(dist))
        if dist[k] > 1e-12:
            out[s.name] = d[k] / dist[k]
    return out


def strong_steps(space: StateSpace, goals: set[str], dead: set[str], memo: dict | None = None) -> dict[str, float]:
    """Worst-case transitions to a goal from each state, choosing the best direction there.

    AND-OR value iteration: ``V(goal) = 0``, ``V(s) = 1 + min over non-failing directions of
    the max of V over that direction's possible successors``; ``inf`` where no direction
    guarantees progress (only loops can then reach the goal). ``memo`` (kept by the caller
    for one state space) holds each state's successor masks between calls.
    """
    names = [s.name for s in space.states]
    V = {n: (0.0 if n in goals else np.inf) for n in names}
    memo = {} if memo is None else memo
    succ, S, blocked = {}, {}, {}  # per state: its successors, their (K, M) masks, the failing directions
    for s in names:
        if s not in goals and s not in dead and space.successors(s):
            if s not in memo:
                order = sorted(space.successors(s))
                masks = np.stack([space.successors(s)[c] for c in order])
                memo[s] = (order, masks, ~masks.any(axis=0))
            succ[s], S[s], none = memo[s]
            blocked[s] = none | space.bad(s)
    # a state is evaluated again only when a successor's value changed since its last turn (its
    # value could not change otherwise): the same updates as every state every sweep
    changed_at = {n: 0 for n in names}
    seen_at: dict[str, int] = {}
    clock = 0
    for _ in range(len(names)):
        changed = False
        for s in succ:
            if s in seen_at and max(changed_at[c] for c in succ[s]) < seen_at[s]:
                continue
            clock += 1
            seen_at[s] = clock
            vals = np.array([np.inf if c in dead else V[c] for c in succ[s]])[:, None]
            worst = np.max(np.where(S[s], vals, -np.inf), axis=0)
            worst[blocked[s]] = np.inf
            best = 1.0 + float(worst.min())
            if best < V[s]:
                V[s], changed = best, True
                clock += 1
                changed_at[s] = clock
        if not changed:
            break
    return V


def steps_to_goal(g, goals: set[str]) -> dict[str, int]:
    """Fewest transitions from each state to any goal state, over a graph or
    :func:`feasible_edges` (a breadth-first search back from all the goals at once)."""
    edges = g if isinstance(g, dict) else {v: list(g.adj[v]) for v in g}
    into: dict[str, list[str]] = {}
    for a, out in edges.items():
        for c in out:
            into.setdefault(c[0] if isinstance(c, tuple) else c, []).append(a)
    out_: dict[str, int] = {gname: 0 for gname in goals if gname in edges}
    frontier = list(out_)
    d = 0
    while frontier:
        d += 1
        nxt = []
        for v in frontier:
            for a in into.get(v, ()):
                if a not in out_:
                    out_[a] = d
                    nxt.append(a)
        frontier = nxt
    return out_


#: how much (in path cost) the search's sums may be off by rounding: :func:`shortest_to` prunes a
#: node only when its lower bound exceeds the best end found by more than this
BOUND_SLACK = 1e-6


_NONE = object()


class Depths(dict):
    """The planner's ``depth`` (state -> steps to a goal along the plan), a dict that logs every key
    set with ``d[key] = value`` (:attr:`changed`), so that :meth:`Adjacency.lower_bounds` reads only
    the entries set since its last call instead of comparing the whole dict (the same entries: one
    unchanged is skipped either way). Set its entries by item assignment only."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.changed: list = list(self)  #: the keys, in the order they were set (again)

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self.changed.append(key)


class Adjacency:
    """A graph's out-edges by node number, for :func:`shortest_to` (made once per graph: the
    planner asks for many paths over one graph); from a graph or :func:`feasible_edges`."""

    def __init__(self, g):
        edges = g if isinstance(g, dict) else {v: [(u, e["weight"]) for u, e in g.adj[v].items()] for v in g}
        self.names: list[str] = list(edges)  #: node number -> name, in the graph's order
        self.index: dict[str, int] = {v: i for i, v in enumerate(self.names)}
        #: per node, its out-edges ``(successor number, weight)`` in the graph's order
        self.out: list[list[tuple[int, float]]] = [[(self.index[u], w) for u, w in edges[v]] for v in self.names]
        self._into: list[list[int]] = [[] for _ in self.names]  # per node, the nodes with an edge into it
        for v, row in enumerate(self.out):
            for u, _ in row:
                self._into[u].append(v)
        weights = [w for row in self.out for _, w in row]
        self._unit = min(1.0, min(weights, default=1.0))  # no edge costs less; hops times it bound a path's cost
        self._hops: list[float] = [np.inf] * len(self.names)
        self._depth: dict[str, int] = {}  # the depths the bounds were last brought up to
        self._log: list | None = None  # the :class:`Depths` log read last, and how far
        self._cursor = 0

    def lower_bounds(self, depth: dict[str, int]) -> list[float]:
        """Per node, a lower bound of ``min over t of (dist(node, t) + depth[t])`` (t a node of
        ``depth``): ``unit * min over t of (hops(node, t) + depth[t])``, hops counted along edges
        and ``unit`` the least edge weight (at most 1). It is consistent (``h(v) <= w(v, u) +
        h(u)`` on every edge). Kept between calls: when ``depth`` gains an end or lowers one's
        depth, the change is carried back along the edges; a depth that grows leaves the old,
        lower, bound (still a lower bound, still consistent)."""
        H, into, fringe = self._hops, self._into, []
        log = getattr(depth, "changed", None)  # a :class:`Depths` says which keys were set since
        keys = log[self._cursor:] if log is not None and log is self._log else list(depth)
        if log is not None:
            self._log, self._cursor = log, len(log)
        for t in keys:  # the entries new or changed since the last call
            d = depth[t]
            if self._depth.get(t, _NONE) == d:
                continue
            self._depth[t] = d
            k = self.index.get(t)
            if k is not None and d < H[k]:
                H[k] = d
                heappush(fringe, (d, k))
        while fringe:  # a Dijkstra backwards with unit steps from the lowered ends
            d, k = heappop(fringe)
            if d > H[k]:
                continue
            for p in into[k]:
                if d + 1 < H[p]:
                    H[p] = d + 1
                    heappush(fringe, (d + 1, p))
        return H if self._unit == 1.0 else [self._unit * x for x in H]


def adjacency(g) -> Adjacency:
    """Each node's out-edges ``(successor, weight)`` in the graph's order (:class:`Adjacency`)."""
    return Adjacency(g)


def shortest_to(adj: Adjacency, s0: str, depth: dict[str, int],
                excluded: set[str] = frozenset(), prune: bool = True) -> list[str] | None:
    """Shortest path to a goal, or to a solved state counting its own way to the goal.

    Dijkstra from ``s0`` over ``adj`` (:func:`adjacency`) without the ``excluded`` nodes; the
    path ends at the ``t`` of ``depth`` (not ``s0``) with the least ``(dist[t] + depth[t], t)``.
    Ties between equally short paths go as in networkx's ``single_source_dijkstra`` (the
    fringe ordered by distance, then by push order; a node's path changes only when a
    strictly shorter one is found), so the paths are the ones it gives. As ``depth`` is not
    negative, the search stops once the nearest unsettled node is farther than the best
    ``dist[t] + depth[t]`` found.

    Pruned, with the same result (``prune=False`` searches without): a node from which no end
    can be reached is not pushed, nor, once an end is found, a node whose distance plus its lower
    bound ``h`` (:meth:`Adjacency.lower_bounds`, over the whole graph) exceeds the best end's
    value by more than :data:`BOUND_SLACK`. As ``h``
    is consistent, a node whose shortest distance comes over an edge from a pruned node is pruned
    too; so the kept nodes are settled in the same relative order from the same predecessors,
    and every end as good as the best, with its path, is kept.
    """
    i0 = adj.index.get(s0)
    if i0 is None or s0 in excluded:
        return None
    names, out = adj.names, adj.out
    done = bytearray(len(names))  # settled, or excluded (never pushed)
    for x in excluded:
        k = adj.index.get(x)
        if k is not None:
            done[k] = 1
    seen = [np.inf] * len(names)
    seen[i0] = 0
    pred = [-1] * len(names)
    h = adj.lower_bounds(depth) if prune else [0.0] * len(names)
    if h[i0] == np.inf:  # no end is reached even over the whole graph
        return None
    pushed = 0  # push order, the fringe's tie-break
    fringe = [(0, 0, i0)]
    best: tuple[float, str] | None = None
    bound = np.inf  # best[0]
    limit = np.finfo(float).max  # bound + BOUND_SLACK; till an end is found, only nodes that reach none are pruned
    end = -1
    while fringe:
        d, _, v = heappop(fringe)
        if done[v]:
            continue
        if d > bound:
            break
        done[v] = 1
        name = names[v]
        if v != i0 and name in depth:
            cand = (d + depth[name], name)
            if best is None or cand < best:
                best, bound, end = cand, cand[0], v
                limit = bound + BOUND_SLACK
        for u, w in out[v]:
            if done[u]:
                continue
            du = d + w
            if du < seen[u] and du + h[u] <= limit:
                seen[u], pred[u] = du, v
                pushed += 1
                heappush(fringe, (du, pushed, u))
    if best is None:
        return None
    path = [end]
    while pred[path[-1]] >= 0:
        path.append(pred[path[-1]])
    return [names[k] for k in reversed(path)]
