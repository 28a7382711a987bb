"""Planner: the paper's SOLGraph and common operator, soundness, determinism."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_document
from pfplan.solution import soundness

FIG11_STATES = {"aO", "aA", "abO", "abA", "abB", "abAB"}
FIG11_TRANSITIONS = {("aO", "aA"), ("aO", "abO"), ("aA", "abA"), ("abO", "abA"), ("abO", "abB"), ("abO", "abAB"),
                     ("abA", "abAB"), ("abB", "abAB")}


def test_planning_from_aO_gives_the_papers_solgraph(corner):
    sol = solve(corner, "aO")
    assert set(sol.states) == FIG11_STATES
    assert set(sol.transitions) == FIG11_TRANSITIONS
    assert not sol.loops


def test_the_common_operator_points_into_the_corner_u_phi_from_both_walls(corner):
    sol = solve(corner, "aO")
    assert sol.common is not None
    dirs = corner.partition.dirs
    ang = dirs.angles_deg()
    u = np.degrees(corner.task.uncertainty.force_angle)
    sp = np.degrees(dirs.spacing)
    inside = ang[sol.common.mask]
    assert inside.min() >= 180 + u - sp and inside.max() <= 270 - u + sp
    must = (ang >= 180 + u + sp) & (ang <= 270 - u - sp)
    assert np.all(sol.common.mask[must])
    assert abs(np.degrees(np.arctan2(sol.common.central[1], sol.common.central[0])) % 360 - 225) <= sp


def test_every_shipped_task_has_a_sound_plan_from_its_start(shipped):
    sol = solve(shipped)
    assert soundness(shipped.space, sol) == []
    assert sol.goals
    for name, op in sol.operators.items():
        assert op.mask.any()
        assert not np.any(op.mask & shipped.space.bad(name))


def test_soundness_catches_a_broken_plan(corner):
    """The checker is not vacuous: drop an operator or add a jamming direction and it says so."""
    sol = solve(corner, "aO")
    del sol.operators["aA"]
    assert any("aA: no operator" in p for p in soundness(corner.space, sol))
    sol = solve(corner, "aO")
    jam = corner.model.jam["abA"]
    sol.operators["abA"].mask = sol.operators["abA"].mask | jam
    assert any("abA" in p for p in soundness(corner.space, sol))


def test_the_same_task_and_seed_give_a_byte_identical_plan_file(tmp_path):
    """Two processes with different hash seeds (set iteration order) write the same bytes."""
    import os
    import subprocess
    import sys

    path = str(ROOT / "tasks" / "peg_hole_2d.yaml")
    outs = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"plan{hash_seed}.json"
        env = dict(os.environ, PYTHONHASHSEED=hash_seed)
        r = subprocess.run([sys.executable, "-m", "pfplan.cli", "plan", path, "-o", str(out), "--seed", "7"],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    in_process = dumps(plan_document(analysis(path), solve(analysis(path)), seed=7)).encode()
    assert in_process == outs[0]


def test_where_progress_is_guaranteed_every_transition_gets_closer_to_the_goal():
    """The 3-D corner has a guaranteed (acyclic) way to the goal from every state: the plan
    must keep to it, so no loop, and each transition lowers the worst-case steps to go."""
    from pfplan.goal_distance import strong_steps

    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    goals = {s.name for s in an.partition.states if s.goal}
    V = strong_steps(an.space, goals, set())
    assert all(np.isfinite(v) for v in V.values())
    sol = solve(an)
    assert sol.loops == [] and soundness(an.space, sol) == []
    for a, b in sol.transitions:
        assert V[b] < V[a], (a, b)


def test_shortest_to_gives_networkx_dijkstra_paths_to_the_best_end():
    """The planner's path search (numbered nodes, early stop) against networkx's Dijkstra on random
    graphs with many equal weights: the same end (least dist + depth, then name) and the same path."""
    import networkx as nx

    from pfplan.goal_distance import adjacency, shortest_to

    rng = np.random.default_rng(5)
    for trial in range(40):
        n = int(rng.integers(5, 40))
        names = [f"s{i:02d}" for i in rng.permutation(n)]
        g = nx.DiGraph()
        g.add_nodes_from(names)
        for _ in range(3 * n):
            a, b = rng.choice(n, 2, replace=False)
            g.add_edge(names[a], names[b], weight=float(rng.choice([1.0, 1.001, 1.5, 2.5])))
        depth = {names[k]: int(rng.integers(0, 4)) for k in rng.choice(n, max(1, n // 5), replace=False)}
        s0 = names[int(rng.integers(n))]
        excluded = {v for v in names if v != s0 and rng.random() < 0.15}
        sub = g.subgraph([v for v in names if v not in excluded])
        dist, paths = nx.single_source_dijkstra(sub, s0)
        ends = [(dist[t] + depth[t], t) for t in dist if t in depth and t != s0]
        got = shortest_to(adjacency(g), s0, depth, excluded)
        if not ends:
            assert got is None
            continue
        assert got == paths[min(ends)[1]], trial


@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), low=st.booleans())
def test_pruned_path_search_equals_the_full_one_over_a_run_of_calls(seed, low):
    """The pruned search (lower bounds kept on one adjacency across calls while ``depth`` gains
    ends and changes their depths, up and down, as the planner's passes do) gives, call after call,
    the path the unpruned search and networkx's Dijkstra give: random graphs with many tied
    weights (some below 1 with ``low``), random excluded states."""
    import networkx as nx

    from pfplan.goal_distance import adjacency, shortest_to

    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 60))
    names = [f"s{i:02d}" for i in rng.permutation(n)]
    g = nx.DiGraph()
    g.add_nodes_from(names)
    weights = [0.5, 1.0, 1.001] if low else [1.0, 1.001, 1.5, 2.5, 2.001]
    for _ in range(int(rng.integers(n, 4 * n))):
        a, b = rng.choice(n, 2, replace=False)
        g.add_edge(names[a], names[b], weight=float(rng.choice(weights)))
    adj = adjacency(g)  # kept over the calls, as in one planner pass
    depth = {names[k]: 0 for k in rng.choice(n, 1 + n // 10, replace=False)}
    for call in range(12):
        s0 = names[int(rng.integers(n))]
        excluded = {v for v in names if v != s0 and rng.random() < 0.2} if rng.random() < 0.5 else set()
        got = shortest_to(adj, s0, depth, excluded)
        assert got == shortest_to(adjacency(g), s0, depth, excluded, prune=False), call
        sub = g.subgraph([v for v in names if v not in excluded])
        dist, paths = nx.single_source_dijkstra(sub, s0)
        ends = [(dist[t] + depth[t], t) for t in dist if t in depth and t != s0]
        assert got == (paths[min(ends)[1]] if ends else None), call
        for k in rng.choice(n, int(rng.integers(1, 4)), replace=False):  # new ends, and depths moved
            depth[names[k]] = int(rng.integers(0, 6))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1))
def test_lower_bounds_from_the_depths_log_equal_those_from_the_whole_dict(seed):
    """Adjacency.lower_bounds reading only the keys a Depths logged since its last call (the planner's
    depth) gives, call after call, the bounds it gives when it compares the whole dict: ends added,
    depths set again to the same value, lowered and raised, between calls or several times in one."""
    import networkx as nx

    from pfplan.goal_distance import Depths, adjacency

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 40))
    names = [f"s{i:02d}" for i in range(n)]
    g = nx.DiGraph()
    g.add_nodes_from(names)
    for _ in range(int(rng.integers(n, 4 * n))):
        a, b = rng.choice(n, 2, replace=False)
        g.add_edge(names[a], names[b], weight=float(rng.choice([0.5, 1.0, 2.0])))
    start = {names[k]: 0 for k in rng.choice(n, 1 + n // 10, replace=False)}
    logged, plain = Depths(start), dict(start)
    by_log, by_dict = adjacency(g), adjacency(g)
    for call in range(15):
        assert by_log.lower_bounds(logged) == by_dict.lower_bounds(plain), call
        for _ in range(int(rng.integers(0, 5))):
            k = names[int(rng.integers(n))]
            v = plain.get(k, 0) if rng.random() < 0.3 else int(rng.integers(0, 8))
            logged[k] = plain[k] = v


def test_steps_to_goal_over_edge_lists_is_the_graph_breadth_first_count():
    from pfplan.goal_distance import feasible_edges, feasible_graph, steps_to_goal, strong_steps

    import networkx as nx

    an = analysis(str(ROOT / "tasks/peg_hole_2d.yaml"))
    goals = an.space.goal_states()
    strong = strong_steps(an.space, goals, set())
    g = feasible_graph(an.space, goals, set(), strong)
    edges = feasible_edges(an.space, goals, set(), strong)
    assert [(a, c) for a in edges for c, _ in edges[a]] == list(g.edges)
    togo = steps_to_goal(edges, goals)
    rev = g.reverse()
    expected: dict[str, int] = {}
    for gname in goals:  # one search per goal, the least count kept
        for v, k in nx.single_source_shortest_path_length(rev, gname).items():
            expected[v] = min(expected.get(v, k), k)
    assert togo == expected and max(togo.values()) >= 2


@settings(max_examples=15, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_memos_kept_across_passes_give_the_fresh_graphs(seed):
    """``strong_steps`` and ``feasible_edges`` with the memos one ``plan()`` keeps across its passes,
    asked in turn under different forbidden directions and dead states (as the loop repairs and the
    cut-off branches change them), give what a fresh call gives each time."""
    from pfplan.goal_distance import feasible_edges, goal_directions, strong_steps
    from pfplan.planner import _Forbidding

    an = analysis(str(ROOT / "tasks/peg_hole_2d.yaml"))
    space, goals = an.space, an.space.goal_states()
    goalward = goal_directions(space, goals)
    names = [s.name for s in space.states if s.name not in goals]
    rng = np.random.default_rng(seed)
    edge_memo, succ_memo = {}, {}
    changed = 0
    for _ in range(4):
        forbid = {}  # in a few states, the directions that may lead to one of their successors
        for k in rng.choice(len(names), 6, replace=False):
            succ = space.successors(names[k])
            if succ:
                forbid[names[k]] = succ[sorted(succ)[int(rng.integers(len(succ)))]].copy()
        dead = {names[k] for k in rng.choice(len(names), int(rng.integers(0, 3)), replace=False)}
        view = _Forbidding(space, forbid)
        strong = strong_steps(view, goals, dead, succ_memo)
        assert strong == strong_steps(view, goals, dead)
        edges = feasible_edges(view, goals, dead, strong, goalward, edge_memo)
        assert edges == feasible_edges(view, goals, dead, strong, goalward)
        changed += edges != feasible_edges(space, goals, set(), strong_steps(space, goals, set()), goalward)
    assert changed  # the forbids and dead states do change the graphs the memos must follow
