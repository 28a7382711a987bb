"""Loops (pfplan/loops.py): components against enumerating every cycle, noise links, the
findings of the shipped plans."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.loops import find_loops, noise_edges, reversals
from pfplan.pipeline import solve


def _unit(deg):
    a = np.radians(deg)
    return np.array([np.cos(a), np.sin(a)])


def _brute_force_loops(edges, central):
    """Every simple cycle (exponential), merged where cycles share a state: the components;
    repetitive where two states of one component command more than 90 degrees apart."""
    import networkx as nx

    g = nx.DiGraph(edges)
    comps = []
    for cyc in nx.simple_cycles(g):
        merged = set(cyc)
        rest = []
        for c in comps:
            if c & merged:
                merged |= c
            else:
                rest.append(c)
        comps = rest + [merged]
    out = {}
    for c in comps:
        cmd = [s for s in c if s in central]
        rep = any(central[a] @ central[b] < -1e-9 for a in cmd for b in cmd)
        out[frozenset(c)] = "repetitive" if rep else "pseudo"
    return out


#: graphs of 2-7 states: (n, edges as index pairs, each state's command as an angle in degrees)
small_graphs = st.integers(2, 7).flatmap(lambda n: st.tuples(
    st.just(n),
    st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=3 * n),
    st.lists(st.sampled_from([0.0, 45.0, 80.0, 100.0, 180.0, 270.0]), min_size=n, max_size=n)))


def _named(graph):
    """A drawn graph as state names, edges by name and each state's unit command."""
    n, edges, angles = graph
    names = [f"s{k}" for k in range(n)]
    return names, [(names[a], names[b]) for a, b in edges], {names[k]: _unit(a) for k, a in enumerate(angles)}


@settings(max_examples=60, deadline=None, derandomize=True)
@given(small_graphs)
def test_loop_findings_agree_with_enumerating_every_cycle(graph):
    names, edges, central = _named(graph)
    order = {s: k for k, s in enumerate(names)}
    found = find_loops(edges, central, order)
    assert {frozenset(lp.component): lp.kind for lp in found} == _brute_force_loops(edges, central)
    es = set(edges)
    for lp in found:  # each witness is a closed walk of the graph inside its component
        walk = lp.states + lp.states[:1]
        assert set(lp.states) <= set(lp.component)
        assert all((a, b) in es for a, b in zip(walk[:-1], walk[1:])) or (len(lp.states) == 1 and (
            lp.states[0], lp.states[0]) in es)
        if lp.kind == "repetitive":  # through two states that command opposite motions
            C = np.stack([central[s] for s in lp.states])
            assert np.min(C @ C.T) < 0


@settings(max_examples=60, deadline=None, derandomize=True)
@given(small_graphs)
def test_the_two_state_reversals_are_the_repetitive_cycles_of_two_states(graph):
    """Each pair :func:`reversals` gives is a cycle of two states whose commands are more than 90 degrees
    apart, inside a component :func:`find_loops` calls repetitive; every such cycle of the graph is given,
    once, whichever way round."""
    names, edges, central = _named(graph)
    found = reversals(edges, central)
    kinds = {s: lp.kind for lp in find_loops(edges, central, {s: k for k, s in enumerate(names)})
             for s in lp.component}
    es = set(edges)
    for a, b in found:
        assert a < b and (a, b) in es and (b, a) in es
        assert central[a] @ central[b] < 0
        assert kinds[a] == kinds[b] == "repetitive"
    every = {frozenset((a, b)) for a, b in es if a != b and (b, a) in es
             and np.degrees(np.arccos(np.clip(central[a] @ central[b], -1, 1))) > 90.0 + 1e-6}
    assert {frozenset(p) for p in found} == every and len(found) == len(every)


def test_a_part_at_rest_by_a_frontier_links_the_states_on_both_sides(corner):
    """In abA (on the floor, maybe at the corner) a command into the corner stops the part
    there (the damper of hypothesis ab gives no motion), by the frontier with aA's SP, which
    noise alone can then cross: the two force states are linked both ways. Commanded away
    from the wall the part moves on, and nothing is linked."""
    into, away = _unit(225.0), _unit(0.0)
    edges = noise_edges(corner.space, ["aA", "abA", "abAB"], {"aA": into, "abA": into})
    assert ("abA", "aA") in edges and ("aA", "abA") in edges
    assert noise_edges(corner.space, ["aA", "abA", "abAB"], {"aA": into, "abA": away}) == []


def test_loop_findings_do_not_enumerate_cycles():
    """A complete graph of 40 states has more simple cycles than can be listed (about 10^47);
    the components give one finding, with a witness through the two opposite commands."""
    names = [f"s{k}" for k in range(40)]
    edges = [(a, b) for a in names for b in names if a != b]
    central = {s: _unit(0.0) for s in names}
    central["s17"] = _unit(180.0)
    found = find_loops(edges, central, {s: k for k, s in enumerate(names)})
    assert len(found) == 1 and found[0].kind == "repetitive"
    assert set(found[0].states) == {"s0", "s17"} and len(found[0].component) == 40


def test_the_loops_of_a_shipped_plan_are_its_strongly_connected_states(shipped):
    import networkx as nx

    sol = solve(shipped)
    g = sol.graph()
    plain = {frozenset(c) for c in nx.strongly_connected_components(g) if len(c) > 1}
    g.add_edges_from(noise_edges(shipped.space, sol.states, {s: op.central for s, op in sol.operators.items()}))
    noisy = {frozenset(c) for c in nx.strongly_connected_components(g) if len(c) > 1}
    for lp in sol.loops:  # repetitive: with the noise links; pseudo: of the transitions alone
        assert frozenset(lp.component) in (noisy if lp.kind == "repetitive" else plain)
    held = [set(lp.component) for lp in sol.loops]
    assert all(any(c <= h for h in held) for c in plain)  # every loop of the plan is reported
    for lp in sol.loops:
        C = np.stack([sol.operators[s].central for s in lp.component if s in sol.operators])
        assert (lp.kind == "repetitive") == bool(np.min(C @ C.T) < -1e-9)
        assert (lp.reason is not None) == (lp.kind == "repetitive")
