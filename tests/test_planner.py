"""Planner: the paper's SOLGraph and common operator, soundness, determinism."""

from __future__ import annotations

import numpy as np

from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_document
from pfplan.planner import find_loops, goal_directions, noise_edges, plan, soundness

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
    assert soundness(shipped.model, sol) == []
    assert sol.goals
    for name, op in sol.operators.items():
        assert op.mask.any()
        assert not np.any(op.mask & shipped.model.bad(name))


def test_soundness_catches_a_broken_plan(corner):
    """The checker is not vacuous: drop an operator or add a jamming direction and it says so."""
    sol = solve(corner, "aO")
    del sol.operators["aA"]
    assert any("aA: no operator" in p for p in soundness(corner.model, sol))
    sol = solve(corner, "aO")
    jam = corner.model.jam["abA"]
    sol.operators["abA"].mask = sol.operators["abA"].mask | jam
    assert any("abA" in p for p in soundness(corner.model, sol))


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


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(2, 7).flatmap(lambda n: st.tuples(
    st.just(n),
    st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=3 * n),
    st.lists(st.sampled_from([0.0, 45.0, 80.0, 100.0, 180.0, 270.0]), min_size=n, max_size=n))))
def test_loop_findings_agree_with_enumerating_every_cycle(graph):
    n, edges, angles = graph
    names = [f"s{k}" for k in range(n)]
    edges = [(names[a], names[b]) for a, b in edges]
    central = {names[k]: _unit(a) for k, a in enumerate(angles)}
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


def test_a_part_at_rest_by_a_frontier_links_the_states_on_both_sides(corner):
    """In abA (on the floor, maybe at the corner) a command into the corner stops the part
    there (the damper of hypothesis ab gives no motion), by the frontier with aA's SP, which
    noise alone can then cross: the two force states are linked both ways. Commanded away
    from the wall the part moves on, and nothing is linked."""
    into, away = _unit(225.0), _unit(0.0)
    edges = noise_edges(corner.model, ["aA", "abA", "abAB"], {"aA": into, "abA": into})
    assert ("abA", "aA") in edges and ("aA", "abA") in edges
    assert noise_edges(corner.model, ["aA", "abA", "abAB"], {"aA": into, "abA": away}) == []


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
    g.add_edges_from(noise_edges(shipped.model, sol.states, {s: op.central for s, op in sol.operators.items()}))
    noisy = {frozenset(c) for c in nx.strongly_connected_components(g) if len(c) > 1}
    for lp in sol.loops:  # repetitive: with the noise links; pseudo: of the transitions alone
        assert frozenset(lp.component) in (noisy if lp.kind == "repetitive" else plain)
    held = [set(lp.component) for lp in sol.loops]
    assert all(any(c <= h for h in held) for c in plain)  # every loop of the plan is reported
    for lp in sol.loops:
        C = np.stack([sol.operators[s].central for s in lp.component if s in sol.operators])
        assert (lp.kind == "repetitive") == bool(np.min(C @ C.T) < -1e-9)
        assert (lp.reason is not None) == (lp.kind == "repetitive")


def test_the_chamfered_slot_plan_has_no_opposite_commands_above_the_slot():
    """The case of issue 7: with the earlier rule (fewest successors first) the null states
    over the chamfers commanded opposite motions (abeO 355 deg, befO 184 deg here), a
    repetitive loop the runs chattered in; goal-ward commands remove it."""
    an = analysis(str(ROOT / "tasks" / "chamfer_slot_2d.yaml"))
    old = plan(an.model, goal_ward=False, avoid_loops=False)
    free = [s.name for s in an.partition.states if s.null_force and "free" in an.partition.hypothesis_names(s)]

    def opposite_loop(sol):
        return [lp for lp in sol.loops if lp.kind == "repetitive" and
                any(a in free and b in free and sol.operators[a].central @ sol.operators[b].central < 0
                    for a in lp.component for b in lp.component if a in sol.operators and b in sol.operators)]

    assert opposite_loop(old)  # the case is reproduced
    new = solve(an)
    assert soundness(an.model, new) == []
    assert not opposite_loop(new)
    goals = {s.name for s in an.partition.states if s.goal}
    above = goal_directions(an.partition, goals)  # the states outside the goal's SPs
    for s in free:  # every free-space state over the slot commands within 90 degrees of down
        if s in new.operators and s in above:
            assert new.operators[s].central[1] < 0, s


def test_where_progress_is_guaranteed_every_transition_gets_closer_to_the_goal():
    """The 3-D corner has a guaranteed (acyclic) way to the goal from every state: the plan
    must keep to it, so no loop, and each transition lowers the worst-case steps to go."""
    from pfplan.planner import _strong_steps

    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    goals = {s.name for s in an.partition.states if s.goal}
    V = _strong_steps(an.model, goals, set())
    assert all(np.isfinite(v) for v in V.values())
    sol = solve(an)
    assert sol.loops == [] and soundness(an.model, sol) == []
    for a, b in sol.transitions:
        assert V[b] < V[a], (a, b)
